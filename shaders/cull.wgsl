// The GPU's culling for the wgpu renderer: shaders/cull.comp in WGSL, the same tests in the same
// order of operations. One workgroup per object draw of the plan (a group); each invocation
// tests one candidate of the group against its view's test, in f32 with slack so that it keeps
// at least what the CPU's f64 test keeps (src/plan/view_test.rs), and the survivors are
// compacted in order to the front of the group's range of `drawn` by a scan in workgroup
// memory, chunk after chunk. The group's indirect command then draws them.
//
// The Rust side is `CullTest`, `CullGroupData` and `DrawCommand` in src/gpu_data.rs.

struct Instance {
    world_from_model: mat4x4<f32>,
    normal_from_model: array<vec4<f32>, 3>,
    base_color: vec4<f32>,
    material: vec4<f32>,
};

struct CullTest {
    transform: mat4x4<f32>,         // into the view's world: I, or the reflections of its path
    planes: array<vec4<f32>, 10>,   // the sphere must not lie wholly outside any
    clip_plane: vec4<f32>,          // with params.y = 1, the box must reach its front
    params: vec4<f32>,              // x: the transform's stretch, y: 1 where clip_plane applies,
                                    // z: the CPU's slack (culling::SLACK)
};

struct CullGroup {
    sphere: vec4<f32>,
    box_lo: vec4<f32>,
    box_hi: vec4<f32>,
    test: u32,
    first: u32,
    count: u32,
    index_count: u32,
    first_index: u32,
    vertex_offset: i32,
    candidates: u32,    // where its candidates start: in `candidates` (instance indices) where
    scene_base: u32,    // scene_base is NOT_SCENE, else in `order` (objects from scene_base)
};

struct DrawCommand {
    index_count: u32,
    instance_count: u32,
    first_index: u32,
    vertex_offset: i32,
    first_instance: u32,
};

@group(0) @binding(0) var<storage, read> instances: array<Instance>;
@group(0) @binding(1) var<storage, read> candidates: array<u32>;
@group(0) @binding(2) var<storage, read> tests: array<CullTest>;
@group(0) @binding(3) var<storage, read> groups: array<CullGroup>;
@group(0) @binding(4) var<storage, read_write> drawn: array<u32>;
@group(0) @binding(5) var<storage, read_write> commands: array<DrawCommand>;
// The scene's objects in mesh order, kept on the GPU with them.
@group(0) @binding(6) var<storage, read> order: array<u32>;

const NOT_SCENE: u32 = 0xffffffffu;

// f32 rounding of the products below (shaders/cull.comp).
const ROUNDING: f32 = 1e-5;

// The largest singular value of m, bounded by Gershgorin's circles of mᵀm.
fn stretch(m: mat3x3<f32>) -> f32 {
    let g = transpose(m) * m;
    let rows = abs(g[0]) + abs(g[1]) + abs(g[2]);
    return sqrt(max(rows.x, max(rows.y, rows.z)));
}

fn keeps(model: mat4x4<f32>, group: CullGroup, test: CullTest) -> bool {
    let centre = (test.transform * (model * vec4<f32>(group.sphere.xyz, 1.0))).xyz;
    let linear = mat3x3<f32>(model[0].xyz, model[1].xyz, model[2].xyz);
    // The CPU's slack (params.z, culling::SLACK) where its test adds it, then f32's rounding.
    let size = length(centre);
    let slack = test.params.z;
    let radius = group.sphere.w * stretch(linear) * test.params.x * (1.0 + slack)
        * (1.0 + ROUNDING) + 2e-3 * slack * size;
    for (var i = 0; i < 10; i++) {
        let p = test.planes[i];
        let n = length(p.xyz);
        if dot(p.xyz, centre) + p.w < -radius * n - ROUNDING * (n * size + abs(p.w)) {
            return false;
        }
    }
    if test.params.y > 0.5 {
        let n = test.clip_plane.xyz;
        let half_size = (group.box_hi.xyz - group.box_lo.xyz) * 0.5;
        let box_centre = (model * vec4<f32>((group.box_lo.xyz + group.box_hi.xyz) * 0.5, 1.0)).xyz;
        let reach = abs(dot(n, model[0].xyz)) * half_size.x
            + abs(dot(n, model[1].xyz)) * half_size.y
            + abs(dot(n, model[2].xyz)) * half_size.z;
        let along = dot(n, box_centre) + test.clip_plane.w;
        let rounding = ROUNDING * (abs(dot(n, box_centre)) + abs(test.clip_plane.w) + reach);
        if along + reach * (1.0 + slack) + slack + rounding <= 0.0 {
            return false;
        }
    }
    return true;
}

var<workgroup> sums: array<u32, 256>;
var<workgroup> count: u32;

@compute @workgroup_size(256)
fn cull(@builtin(workgroup_id) workgroup: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let group = groups[workgroup.x];
    let test = tests[group.test];
    if lane == 0u {
        count = group.count;
    }
    // The loop's bound, uniform across the workgroup as the barriers inside need.
    let candidates_count = workgroupUniformLoad(&count);
    var written = 0u;
    for (var base = 0u; base < candidates_count; base += 256u) {
        let k = base + lane;
        var keep = false;
        var instance = 0u;
        if k < candidates_count {
            let c = group.candidates + k;
            if (group.scene_base == NOT_SCENE) {
                instance = candidates[c];
            } else {
                instance = group.scene_base + order[c];
            }
            keep = keeps(instances[instance].world_from_model, group, test);
        }
        // Inclusive scan of the chunk's keeps (Hillis and Steele).
        sums[lane] = select(0u, 1u, keep);
        workgroupBarrier();
        for (var offset = 1u; offset < 256u; offset <<= 1u) {
            var before = 0u;
            if lane >= offset {
                before = sums[lane - offset];
            }
            workgroupBarrier();
            sums[lane] += before;
            workgroupBarrier();
        }
        if keep {
            drawn[group.first + written + sums[lane] - 1u] = instance;
        }
        written += workgroupUniformLoad(&sums[255]);
    }
    if lane == 0u {
        commands[workgroup.x] = DrawCommand(
            group.index_count, written, group.first_index, group.vertex_offset, group.first);
    }
}
