#version 450
// The GPU's culling (`--cull gpu`, src/plan/view_test.rs is the CPU's): one workgroup per object
// draw of the frame's plan (a group). Each invocation takes one candidate instance of the group,
// picks its output (with `--lod auto` its level, by the view's rule; else the group's one), and
// tests it against its view's test with that output's bounds, in f32 with slack so that it
// keeps at least what the CPU's f64 test keeps. The survivors are compacted in order to the
// front of their output's range of `drawn` by a scan in shared memory, chunk after chunk, and
// each output's indirect draw command then draws them: the frame draws what the CPU-culled
// frame draws, in its order. A group's outputs (its levels) share its range of `drawn`, one slot
// a candidate: a first pass counts each level's survivors, so each knows where its own start.
//
// The Rust side is `CullTest`, `CullGroupData`, `CullOutputData` and `DrawCommand` in
// src/gpu_data.rs.

#include "instance.glsl"

layout(local_size_x = 256) in;

struct CullTest {
    mat4 transform;     // into the view's world: I, or the reflections of its path
    vec4 planes[10];    // the sphere must not lie wholly outside any; unused: (0, 0, 0, 1)
    vec4 clip_plane;    // with params.y = 1, the box must reach its front (real world)
    vec4 params;        // x: the transform's stretch, y: 1 where clip_plane applies, z: the
                        // CPU's slack (culling::SLACK)
    vec4 lod_row_w;     // --lod auto: the camera's clip-space w row (eye-relative world)
    vec4 lod;           // x: pixels per unit at depth 1, y: |lod_row_w.xyz|, z: the budget
};

struct CullGroup {
    vec4 sphere;        // the objects' own mesh's bounding sphere, model space: the LOD rule's
    uint test;
    uint count;         // its candidates
    uint candidates;    // where its candidates start: in `candidates` (instance indices) where
    uint scene_base;    // scene_base is NOT_SCENE, else in `order` (objects from scene_base)
    uint first_output;  // its outputs, coarsest level first: more than one where the GPU
    uint outputs;       // picks the levels
    uint unused0;
    uint unused1;
};

struct CullOutput {
    vec4 sphere;        // the output mesh's bounds, model space
    vec4 box_lo;
    vec4 box_hi;
    float error;        // the level's geometric error, model units
    uint index_count;   // the mesh's index range
    uint first_index;
    int vertex_offset;
    uint first;         // the group's first instance: its outputs share its range, each
                        // output's survivors after those of the outputs before it
    uint unused0;
    uint unused1;
    uint unused2;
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
layout(std430, set = 0, binding = 7) readonly buffer Outputs { CullOutput outputs[]; };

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

bool keeps(mat4 model, CullOutput group, CullTest test) {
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

// `--lod auto`'s rule (src/view_lod.rs, `LodRule`): the coarsest of the group's outputs whose
// error, projected at the object's nearest depth in the view, is within the budget; else the
// finest. The CPU's arithmetic in f32: the same choice but where a product lies within f32's
// rounding of the budget.
uint level_of(mat4 model, CullGroup group, CullTest test) {
    mat4 m = test.transform * model;
    float scale = max(length(m[0].xyz), max(length(m[1].xyz), length(m[2].xyz)));
    vec3 centre = (m * vec4(group.sphere.xyz, 1.0)).xyz;
    float nearest = dot(test.lod_row_w, vec4(centre, 1.0)) - group.sphere.w * scale * test.lod.y;
    // At the eye, infinitely many pixels a unit: the finest level, but the coarsest for an
    // infinite budget (a view of weight 0), as the CPU's products with infinity give
    // (cull.wgsl, which has no infinite constant, does the same).
    if (nearest <= 1e-6) {
        return test.lod.z > 3e38 ? 0u : group.outputs - 1;
    }
    float per_unit = test.lod.x * scale / nearest;
    for (uint k = 0; k + 1 < group.outputs; ++k) {
        if (outputs[group.first_output + k].error * per_unit <= test.lod.z) {
            return k;
        }
    }
    return group.outputs - 1;
}

// The survivors' running counts per output, 16 bits each, eight outputs to a uvec4 (a chunk
// keeps at most 256 of an output).
shared uvec4 sums[256][2];

// `slot`'s one-hot count: 1 in its 16-bit field, nothing for slot 16 (not kept).
void one_hot(uint slot, out uvec4 low, out uvec4 high) {
    low = uvec4(0);
    high = uvec4(0);
    uint bit = 1u << ((slot & 1u) * 16u);
    if (slot < 8u) {
        low[slot >> 1] = bit;
    } else if (slot < 16u) {
        high[(slot - 8u) >> 1] = bit;
    }
}

uint field(uvec4 low, uvec4 high, uint slot) {
    uint word = slot < 8u ? low[slot >> 1] : high[(slot - 8u) >> 1];
    return (word >> ((slot & 1u) * 16u)) & 0xffffu;
}

// Candidate `k`'s instance and output: 16 where the view's test drops it.
uint slot_of(CullGroup group, CullTest test, uint k, out uint instance) {
    uint c = group.candidates + k;
    instance = group.scene_base == NOT_SCENE ? candidates[c] : group.scene_base + order[c];
    mat4 model = instances[instance].world_from_model;
    uint level = group.outputs > 1 ? level_of(model, group, test) : 0u;
    return keeps(model, outputs[group.first_output + level], test) ? level : 16u;
}

// Each output's survivors, counted by a first pass where the group has several outputs.
shared uint totals[16];

void main() {
    CullGroup group = groups[gl_WorkGroupID.x];
    CullTest test = tests[group.test];
    uint lane = gl_LocalInvocationID.x;
    // The group's outputs share its range, as long as its candidates: each output's survivors
    // start after those of the outputs before it, so a first pass counts them.
    uint first[16];
    uint written[16];
    for (uint o = 0; o < 16; ++o) {
        first[o] = 0;
        written[o] = 0;
    }
    if (group.outputs > 1) {
        if (lane < 16) {
            totals[lane] = 0;
        }
        barrier();
        for (uint k = lane; k < group.count; k += 256) {
            uint instance;
            uint slot = slot_of(group, test, k, instance);
            if (slot < 16u) {
                atomicAdd(totals[slot], 1u);
            }
        }
        barrier();
        for (uint o = 1; o < group.outputs; ++o) {
            first[o] = first[o - 1] + totals[o - 1];
        }
    }
    for (uint base = 0; base < group.count; base += 256) {
        uint k = base + lane;
        uint slot = 16u;
        uint instance = 0;
        if (k < group.count) {
            slot = slot_of(group, test, k, instance);
        }
        // Inclusive scan of the chunk's survivors per output (Hillis and Steele).
        uvec4 low;
        uvec4 high;
        one_hot(slot, low, high);
        sums[lane][0] = low;
        sums[lane][1] = high;
        barrier();
        for (uint offset = 1; offset < 256; offset <<= 1) {
            uvec4 before_low = lane >= offset ? sums[lane - offset][0] : uvec4(0);
            uvec4 before_high = lane >= offset ? sums[lane - offset][1] : uvec4(0);
            barrier();
            sums[lane][0] += before_low;
            sums[lane][1] += before_high;
            barrier();
        }
        if (slot < 16u) {
            uint at = first[slot] + written[slot] + field(sums[lane][0], sums[lane][1], slot) - 1;
            drawn[outputs[group.first_output + slot].first + at] = instance;
        }
        for (uint o = 0; o < group.outputs; ++o) {
            written[o] += field(sums[255][0], sums[255][1], o);
        }
        barrier();
    }
    if (lane < group.outputs) {
        CullOutput output_ = outputs[group.first_output + lane];
        commands[group.first_output + lane] = DrawCommand(output_.index_count, written[lane],
            output_.first_index, output_.vertex_offset, output_.first + first[lane]);
    }
}
