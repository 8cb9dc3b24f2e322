// The frame's animation for the wgpu renderer: shaders/animate.comp in WGSL, the same steps in
// the same order (src/animation.rs is the CPU's). Each invocation turns one object the scene keeps
// on the GPU into the frame's instance, its translation eye-relative from two-float parts and
// lifted by its jump at the frame's time. WGSL has no `precise`: where a compiler fuses a
// multiply and an add here, an instance differs from the CPU's by an ulp.
//
// The Rust side is `ObjectData`, `InstanceData` and `AnimateConstants` in src/gpu_data.rs.

struct Instance {
    world_from_model: mat4x4<f32>,
    normal_from_model: array<vec4<f32>, 3>,
    base_color: vec4<f32>,
    material: vec4<f32>,
};

struct ObjectData {
    linear: array<vec4<f32>, 3>,
    normal: array<vec4<f32>, 3>,
    position_hi: vec4<f32>,
    position_lo: vec4<f32>,
    jump: vec4<f32>,
    base_color: vec4<f32>,
    material: vec4<f32>,
};

struct Frame {
    eye_hi: vec4<f32>,
    eye_lo: vec4<f32>,
    time: f32,
    first: u32,
    count: u32,
    unused: u32,
};

@group(0) @binding(0) var<storage, read> objects: array<ObjectData>;
@group(0) @binding(1) var<storage, read_write> instances: array<Instance>;
@group(0) @binding(2) var<uniform> frame: Frame;

const PI_HI: f32 = 3.140625;
const PI_LO: f32 = 9.676536e-4;
const INV_PI: f32 = 0.31830987;

fn abs_sin(x: f32) -> f32 {
    let k = floor(x * INV_PI + 0.5);
    let r = (x - k * PI_HI) - k * PI_LO;
    let r2 = r * r;
    var p = 1.6059044e-10;
    p = p * r2 - 2.5052108e-8;
    p = p * r2 + 2.755732e-6;
    p = p * r2 - 1.984127e-4;
    p = p * r2 + 8.333333e-3;
    p = p * r2 - 1.6666667e-1;
    return abs(r + r * (r2 * p));
}

@compute @workgroup_size(128)
fn animate(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= frame.count) {
        return;
    }
    let o = objects[i];
    var t = (o.position_hi.xyz - frame.eye_hi.xyz) + (o.position_lo.xyz - frame.eye_lo.xyz);
    t.y = t.y + (o.jump.x + o.jump.y * abs_sin(frame.time + o.jump.z));
    instances[frame.first + i] = Instance(
        mat4x4<f32>(vec4(o.linear[0].xyz, 0.0), vec4(o.linear[1].xyz, 0.0),
                    vec4(o.linear[2].xyz, 0.0), vec4(t, 1.0)),
        o.normal, o.base_color, o.material);
}
