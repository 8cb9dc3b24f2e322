// Shared interface of every pipeline: one uniform block per world (the real one, and the mirror world
// seen through the reflector, selected with a dynamic offset) and one push-constant block per draw.
// The Rust side is `ShadingUniforms` and `DrawConstants` in src/gpu_data.rs; keep them in step.

layout(set = 0, binding = 0) uniform Shading {
    vec4 light_position;   // world space, w = 1
    vec4 eye_position;     // world space, w = 1
    vec4 base_color;       // rgb; a unused
    vec4 light_terms;      // x = Le, y = La, z = kd, w = ks
    vec4 surface_terms;    // x = shininess, y = ground alpha
    vec4 clip_plane;       // the clip-distance and discard methods keep dot(clip_plane, p) >= 0
} shading;

layout(push_constant) uniform Draw {
    // Clip space of the draw: P·V·M for the real teapot, P′·V·R·M for the reflected one.
    mat4 clip_from_model;
    // World transform of the draw, re-centred on the eye: M, or R·M for the reflected teapot,
    // which the mirror world's block lights with the light reflected through the plane (R·light).
    mat4 world_from_model;
} draw;
