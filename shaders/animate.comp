#version 450
// The frame's animation (`src/animation.rs` is the CPU's same arithmetic, `shaders/animate.wgsl`
// the wgpu renderer's): each invocation turns one object the scene keeps on the GPU into the
// frame's instance, its translation eye-relative from two-float parts and lifted by its jump at
// the frame's time. Every step is an f32 addition, subtraction or multiplication, which Vulkan
// rounds correctly, and `precise` forbids fusing them, so the instances are the CPU's to the bit.
//
// The Rust side is `ObjectData`, `InstanceData` and `AnimateConstants` in src/gpu_data.rs. The
// constants are data, not push constants, so that a recorded frame can be submitted again.

#include "instance.glsl"

layout(local_size_x = 128) in;

struct ObjectData {
    vec4 linear[3];     // columns of R·S
    vec4 normal[3];     // columns of its inverse transpose
    vec4 position_hi;   // the position in two floats
    vec4 position_lo;
    vec4 jump;          // base height, amplitude (0: fixed), phase
    vec4 base_color;
    vec4 material;
};

layout(std430, set = 0, binding = 0) readonly buffer Objects { ObjectData objects[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Instances { Instance instances[]; };

layout(std430, set = 0, binding = 2) readonly buffer Frame {
    vec4 eye_hi;        // the eye in two floats
    vec4 eye_lo;
    float time;
    uint first;         // the first object's instance: after the mirrors' quads
    uint count;
} frame;

// src/animation.rs: π in two parts, 1/π, and sin's odd Taylor terms to r¹³.
const float PI_HI = 3.140625;
const float PI_LO = 9.676536e-4;
const float INV_PI = 0.31830987;
const float SIN[6] = float[6](
    -1.6666667e-1, 8.333333e-3, -1.984127e-4, 2.755732e-6, -2.5052108e-8, 1.6059044e-10);

float abs_sin(float x) {
    precise float k = floor(x * INV_PI + 0.5);
    precise float r = (x - k * PI_HI) - k * PI_LO;
    precise float r2 = r * r;
    precise float p = SIN[5];
    for (int i = 4; i >= 0; --i) {
        p = p * r2 + SIN[i];
    }
    precise float s = r + r * (r2 * p);
    return abs(s);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= frame.count) {
        return;
    }
    ObjectData o = objects[i];
    precise vec3 t = (o.position_hi.xyz - frame.eye_hi.xyz) + (o.position_lo.xyz - frame.eye_lo.xyz);
    precise float lift = o.jump.x + o.jump.y * abs_sin(frame.time + o.jump.z);
    t.y = t.y + lift;
    instances[frame.first + i] = Instance(
        mat4(vec4(o.linear[0].xyz, 0.0), vec4(o.linear[1].xyz, 0.0), vec4(o.linear[2].xyz, 0.0),
             vec4(t, 1.0)),
        o.normal, o.base_color, o.material);
}
