// The GPU's culling for the wgpu renderer: shaders/cull.comp in WGSL, the same tests in the same
// order of operations. One workgroup per object draw of the plan (a group); each invocation takes
// one candidate of the group, picks its output (with `--lod auto` its level, by the view's rule)
// and tests it against its view's test with that output's bounds, in f32 with slack so that it
// keeps at least what the CPU's f64 test keeps (src/plan/view_test.rs). The survivors are
// compacted in order to the front of their output's range of `drawn` by a scan in workgroup
// memory, chunk after chunk, and each output's indirect command then draws them. A group's
// outputs (its levels) share its range of `drawn`, one slot a candidate: a first pass counts
// each level's survivors, so each knows where its own start.
//
// The Rust side is `CullTest`, `CullGroupData`, `CullOutputData` and `DrawCommand` in
// src/gpu_data.rs.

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
    lod_row_w: vec4<f32>,           // --lod auto: the camera's clip-space w row
    lod: vec4<f32>,                 // x: pixels per unit at depth 1, y: |lod_row_w.xyz|,
                                    // z: the budget
};

struct CullGroup {
    sphere: vec4<f32>,  // the objects' own mesh's bounding sphere: the LOD rule's
    test: u32,
    count: u32,
    candidates: u32,    // where its candidates start: in `candidates` (instance indices) where
    scene_base: u32,    // scene_base is NOT_SCENE, else in `order` (objects from scene_base)
    first_output: u32,  // its outputs, coarsest level first
    outputs: u32,
    unused0: u32,
    unused1: u32,
};

struct CullOutput {
    sphere: vec4<f32>,
    box_lo: vec4<f32>,
    box_hi: vec4<f32>,
    error: f32,
    index_count: u32,
    first_index: u32,
    vertex_offset: i32,
    first: u32,
    unused0: u32,
    unused1: u32,
    unused2: u32,
};

@group(0) @binding(0) var<storage, read> instances: array<Instance>;
@group(0) @binding(1) var<storage, read> candidates: array<u32>;
@group(0) @binding(2) var<storage, read> tests: array<CullTest>;
@group(0) @binding(3) var<storage, read> groups: array<CullGroup>;
@group(0) @binding(4) var<storage, read_write> drawn: array<u32>;
// Each output's indirect command (index count, instance count, first index, vertex offset,
// first instance), COMMAND_WORDS words apart. With BASE_IN_UNIFORM (the adapter has no
// indirect-first-instance: src/backend/wgpu/indirect.rs) the first instance is 0, the start
// is the word after it, and the commands start one slot in: slot 0 stays zero.
@group(0) @binding(5) var<storage, read_write> commands: array<u32>;
// The scene's objects in mesh order, kept on the GPU with them.
@group(0) @binding(6) var<storage, read> order: array<u32>;
@group(0) @binding(7) var<storage, read> outputs: array<CullOutput>;

const NOT_SCENE: u32 = 0xffffffffu;

// f32 rounding of the products below (shaders/cull.comp).
const ROUNDING: f32 = 1e-5;

// The largest singular value of m, bounded by Gershgorin's circles of mᵀm.
fn stretch(m: mat3x3<f32>) -> f32 {
    let g = transpose(m) * m;
    let rows = abs(g[0]) + abs(g[1]) + abs(g[2]);
    return sqrt(max(rows.x, max(rows.y, rows.z)));
}

fn keeps(model: mat4x4<f32>, group: CullOutput, test: CullTest) -> bool {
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

// `--lod auto`'s rule, as shaders/cull.comp's `level_of`.
fn level_of(model: mat4x4<f32>, group: CullGroup, test: CullTest) -> u32 {
    let m = test.transform * model;
    let scale = max(length(m[0].xyz), max(length(m[1].xyz), length(m[2].xyz)));
    let centre = (m * vec4<f32>(group.sphere.xyz, 1.0)).xyz;
    let nearest = dot(test.lod_row_w, vec4<f32>(centre, 1.0)) - group.sphere.w * scale * test.lod.y;
    // At the eye, infinitely many pixels a unit: the finest level, but the coarsest for an
    // infinite budget (a view of weight 0), as the CPU's products with infinity give. (WGSL has
    // no infinite constant; the budget's infinity comes from the buffer.)
    if nearest <= 1e-6 {
        if test.lod.z > 3e38 {
            return 0u;
        }
        return group.outputs - 1u;
    }
    let per_unit = test.lod.x * scale / nearest;
    for (var k = 0u; k + 1u < group.outputs; k++) {
        if outputs[group.first_output + k].error * per_unit <= test.lod.z {
            return k;
        }
    }
    return group.outputs - 1u;
}

// The survivors' running counts per output, 16 bits each, eight outputs to a vec4 (a chunk keeps
// at most 256 of an output): `low` holds outputs 0 to 7, `high` 8 to 15.
var<workgroup> low_sums: array<vec4<u32>, 256>;
var<workgroup> high_sums: array<vec4<u32>, 256>;
var<workgroup> count: u32;

// Output `slot`'s 16-bit field of a pair of counts.
fn field(low: vec4<u32>, high: vec4<u32>, slot: u32) -> u32 {
    var word: u32;
    if slot < 8u {
        word = low[slot >> 1u];
    } else {
        word = high[(slot - 8u) >> 1u];
    }
    return (word >> ((slot & 1u) * 16u)) & 0xffffu;
}

// Candidate `k`'s instance and output: 16 where the view's test drops it.
fn slot_of(group: CullGroup, test: CullTest, k: u32, instance: ptr<function, u32>) -> u32 {
    let c = group.candidates + k;
    if (group.scene_base == NOT_SCENE) {
        *instance = candidates[c];
    } else {
        *instance = group.scene_base + order[c];
    }
    let model = instances[*instance].world_from_model;
    var level = 0u;
    if group.outputs > 1u {
        level = level_of(model, group, test);
    }
    if keeps(model, outputs[group.first_output + level], test) {
        return level;
    }
    return 16u;
}

// Each output's survivors, counted by a first pass where the group has several outputs.
override COMMAND_WORDS: u32 = 5u;
override BASE_IN_UNIFORM: bool = false;

var<workgroup> totals: array<atomic<u32>, 16>;
var<workgroup> outputs_count: u32;

@compute @workgroup_size(256)
fn cull(@builtin(workgroup_id) workgroup: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let group = groups[workgroup.x];
    let test = tests[group.test];
    if lane == 0u {
        count = group.count;
        outputs_count = group.outputs;
    }
    // The loops' bounds, uniform across the workgroup as the barriers inside need.
    let candidates_count = workgroupUniformLoad(&count);
    let outputs_n = workgroupUniformLoad(&outputs_count);
    // The group's outputs share its range, as long as its candidates: each output's survivors
    // start after those of the outputs before it, so a first pass counts them.
    var first: array<u32, 16>;
    var written: array<u32, 16>;
    if outputs_n > 1u {
        if lane < 16u {
            atomicStore(&totals[lane], 0u);
        }
        workgroupBarrier();
        for (var k = lane; k < candidates_count; k += 256u) {
            var instance = 0u;
            let slot = slot_of(group, test, k, &instance);
            if slot < 16u {
                atomicAdd(&totals[slot], 1u);
            }
        }
        workgroupBarrier();
        for (var o = 1u; o < outputs_n; o++) {
            first[o] = first[o - 1u] + atomicLoad(&totals[o - 1u]);
        }
    }
    for (var base = 0u; base < candidates_count; base += 256u) {
        let k = base + lane;
        var slot = 16u;
        var instance = 0u;
        if k < candidates_count {
            slot = slot_of(group, test, k, &instance);
        }
        // Inclusive scan of the chunk's survivors per output (Hillis and Steele).
        var low = vec4<u32>(0u);
        var high = vec4<u32>(0u);
        let bit = 1u << ((slot & 1u) * 16u);
        if slot < 8u {
            low[slot >> 1u] = bit;
        } else if slot < 16u {
            high[(slot - 8u) >> 1u] = bit;
        }
        low_sums[lane] = low;
        high_sums[lane] = high;
        workgroupBarrier();
        for (var offset = 1u; offset < 256u; offset <<= 1u) {
            var before_low = vec4<u32>(0u);
            var before_high = vec4<u32>(0u);
            if lane >= offset {
                before_low = low_sums[lane - offset];
                before_high = high_sums[lane - offset];
            }
            workgroupBarrier();
            low_sums[lane] += before_low;
            high_sums[lane] += before_high;
            workgroupBarrier();
        }
        if slot < 16u {
            let at = first[slot] + written[slot] + field(low_sums[lane], high_sums[lane], slot) - 1u;
            drawn[outputs[group.first_output + slot].first + at] = instance;
        }
        for (var o = 0u; o < outputs_n; o++) {
            written[o] += field(low_sums[255], high_sums[255], o);
        }
        workgroupBarrier();
    }
    if lane < outputs_n {
        let output = outputs[group.first_output + lane];
        let at = (group.first_output + lane + u32(BASE_IN_UNIFORM)) * COMMAND_WORDS;
        let start = output.first + first[lane];
        commands[at] = output.index_count;
        commands[at + 1u] = written[lane];
        commands[at + 2u] = output.first_index;
        commands[at + 3u] = bitcast<u32>(output.vertex_offset);
        commands[at + 4u] = select(start, 0u, BASE_IN_UNIFORM);
        if BASE_IN_UNIFORM {
            commands[at + 5u] = start;
        }
    }
}
