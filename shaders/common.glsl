// Shared interface of every pipeline. The Rust side is `WorldUniforms` and `InstanceData` in
// src/gpu_data.rs; keep them in step (and shaders/scene.wgsl, the wgpu backend's copy).
//
// Positions are eye-relative world coordinates (the eye at the origin). A vertex of instance i
// lands at world_transform · instances[i].world_from_model · p and in clip space at
// clip_from_world times that: the real world has the identity as world_transform, the mirror world
// the reflection R, so the real and the reflected draws read the same instances.

layout(set = 0, binding = 0) uniform World {
    mat4 clip_from_world;  // P·V, or P′·V for the oblique reflection
    mat4 world_transform;  // I, or R
    vec4 light_position;   // eye-relative, w = 1; the mirror world's is R·light
    float light_emitted;   // Le
    float light_ambient;   // La
    float mirror_alpha;    // the mirror's alpha (a mirror's surface block: that mirror's)
    uint fresnel;          // 1: the mirror's alpha is weighted by Schlick's Fresnel term
    vec4 clip_plane;       // the clip-distance and discard methods keep dot(clip_plane, p) >= 0
    vec4 target_size;      // width, height, 1/width, 1/height of the frame's target
    float lobe_angle;      // the rough reflection's lobe σθ in radians (0: a sharp mirror)
    float projection_y;    // the projection's P₁₁, for the blur's size in texels
    uint writes_blur;      // 1: the objects write their blur factor ρ into alpha
    float gloss_unused;
    vec4 background;       // the clear colour (the recursive frame's clear inside a mirror)
    vec4 blur_plane;       // a reflection texture's mirror plane, that ρ is measured from
} world;

// The blur factor ρ = h / (h + h_eye) of a point (src/gloss.rs): h its distance behind the plane
// of the mirror whose reflection texture it is drawn into, h_eye the eye's in front of it.
float blur_factor(vec3 p) {
    float h = max(dot(world.blur_plane, vec4(p, 1.0)), 0.0);
    return h / (h - world.blur_plane.w);
}

#include "instance.glsl"

// The mirrors' quads, then the frame's objects, each once.
layout(std430, set = 0, binding = 2) readonly buffer Instances {
    Instance instances[];
};

// What a mesh draw's instance `i` draws: `instances[drawn[i]]`. The CPU lists it (culled on the
// CPU, or not at all); with `--cull gpu`, shaders/cull.comp compacts each draw's survivors.
layout(std430, set = 0, binding = 4) readonly buffer Drawn {
    uint drawn[];
};
