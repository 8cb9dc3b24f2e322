#version 450
// The GPU's culling (`--cull gpu`, src/plan/view_test.rs is the CPU's): one workgroup per object
// draw of the frame's plan (a group). Each invocation tests one candidate instance of the group
// against its view's test, in f32 with slack so that it keeps at least what the CPU's f64 test
// keeps, and the survivors are compacted in order to the front of the group's range of `drawn`
// by a scan in shared memory, chunk after chunk. The group's indirect draw command then draws
// them: the frame draws what the CPU-culled frame draws, in its order.
//
// The Rust side is `CullTest`, `CullGroup` and `DrawCommand` in src/gpu_data.rs.

#include "instance.glsl"

layout(local_size_x = 256) in;

struct CullTest {
    mat4 transform;     // into the view's world: I, or the reflections of its path
    vec4 planes[10];    // the sphere must not lie wholly outside any; unused: (0, 0, 0, 1)
    vec4 clip_plane;    // with params.y = 1, the box must reach its front (real world)
    vec4 params;        // x: the transform's stretch, y: 1 where clip_plane applies, z: the
                        // CPU's slack (culling::SLACK)
};

struct CullGroup {
    vec4 sphere;        // the mesh's bounding sphere, model space
    vec4 box_lo;        // the mesh's box, model space
    vec4 box_hi;
    uint test;
    uint first;         // the group's first instance
    uint count;         // its candidates
    uint index_count;   // the mesh's index range
    uint first_index;
    int vertex_offset;
    uint candidates;    // where its candidates start: in `candidates` (instance indices) where
    uint scene_base;    // scene_base is NOT_SCENE, else in `order` (objects from scene_base)
};

struct DrawCommand {
    uint index_count;
    uint instance_count;
    uint first_index;
    int vertex_offset;
    uint first_instance;
};

layout(std430, set = 0, binding = 0) readonly buffer Instances { Instance instances[]; };
layout(std430, set = 0, binding = 1) readonly buffer Candidates { uint candidates[]; };
layout(std430, set = 0, binding = 2) readonly buffer Tests { CullTest tests[]; };
layout(std430, set = 0, binding = 3) readonly buffer Groups { CullGroup groups[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Drawn { uint drawn[]; };
layout(std430, set = 0, binding = 5) writeonly buffer Commands { DrawCommand commands[]; };
// The scene's objects in mesh order, kept on the GPU with them.
layout(std430, set = 0, binding = 6) readonly buffer Order { uint order[]; };

const uint NOT_SCENE = 0xffffffffu;

// f32 rounding of the products below, relative to the magnitudes they sum: far above f32's
// 6e-8, so the GPU never drops what the CPU's f64 test keeps.
const float ROUNDING = 1e-5;

// The largest singular value of m, bounded by Gershgorin's circles of mᵀm: exact (the largest
// column length) for orthogonal columns, always at least the true stretch.
float stretch(mat3 m) {
    mat3 g = transpose(m) * m;
    vec3 rows = abs(g[0]) + abs(g[1]) + abs(g[2]);
    return sqrt(max(rows.x, max(rows.y, rows.z)));
}

bool keeps(mat4 model, CullGroup group, CullTest test) {
    vec3 centre = (test.transform * (model * vec4(group.sphere.xyz, 1.0))).xyz;
    // The CPU's slack (params.z, culling::SLACK) where its test adds it, then f32's rounding.
    float size = length(centre);
    float slack = test.params.z;
    float radius = group.sphere.w * stretch(mat3(model)) * test.params.x * (1.0 + slack)
        * (1.0 + ROUNDING) + 2e-3 * slack * size;
    for (int i = 0; i < 10; ++i) {
        vec4 p = test.planes[i];
        float n = length(p.xyz);
        if (dot(p.xyz, centre) + p.w < -radius * n - ROUNDING * (n * size + abs(p.w))) {
            return false;
        }
    }
    if (test.params.y > 0.5) {
        vec3 n = test.clip_plane.xyz;
        vec3 half_size = (group.box_hi.xyz - group.box_lo.xyz) * 0.5;
        vec3 box_centre = (model * vec4((group.box_lo.xyz + group.box_hi.xyz) * 0.5, 1.0)).xyz;
        float reach = abs(dot(n, model[0].xyz)) * half_size.x
            + abs(dot(n, model[1].xyz)) * half_size.y
            + abs(dot(n, model[2].xyz)) * half_size.z;
        float along = dot(n, box_centre) + test.clip_plane.w;
        float rounding = ROUNDING * (abs(dot(n, box_centre)) + abs(test.clip_plane.w) + reach);
        if (along + reach * (1.0 + slack) + slack + rounding <= 0.0) {
            return false;
        }
    }
    return true;
}

shared uint sums[256];

void main() {
    CullGroup group = groups[gl_WorkGroupID.x];
    CullTest test = tests[group.test];
    uint lane = gl_LocalInvocationID.x;
    uint written = 0;
    for (uint base = 0; base < group.count; base += 256) {
        uint k = base + lane;
        bool keep = false;
        uint instance = 0;
        if (k < group.count) {
            uint c = group.candidates + k;
            instance = group.scene_base == NOT_SCENE ? candidates[c] : group.scene_base + order[c];
            keep = keeps(instances[instance].world_from_model, group, test);
        }
        // Inclusive scan of the chunk's keeps (Hillis and Steele).
        sums[lane] = keep ? 1u : 0u;
        barrier();
        for (uint offset = 1; offset < 256; offset <<= 1) {
            uint before = lane >= offset ? sums[lane - offset] : 0u;
            barrier();
            sums[lane] += before;
            barrier();
        }
        if (keep) {
            drawn[group.first + written + sums[lane] - 1] = instance;
        }
        written += sums[255];
        barrier();
    }
    if (lane == 0) {
        commands[gl_WorkGroupID.x] = DrawCommand(
            group.index_count, written, group.first_index, group.vertex_offset, group.first);
    }
}
