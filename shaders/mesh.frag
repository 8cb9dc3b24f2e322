#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) flat in vec3 base_color;
layout(location = 3) flat in vec4 material;

layout(location = 0) out vec4 out_color;

// The discard method: drop fragments behind the clip plane. A specialization constant, so the
// other pipelines keep early depth tests.
layout(constant_id = 0) const bool DISCARD_BEHIND_PLANE = false;

// Blinn-Phong in eye-relative world space (the eye at the origin) with the seed's terms:
// La·base + Le·(kd·max(N·L, 0)·base + ks·max(N·H, 0)^s·[N·L > 0]), point light without
// attenuation. The highlight needs the light in front of the surface: without the gate a side
// turned away from the light still shines where N·H > 0. Two-sided: the side the fragment shows
// (the teapot's inside) is shaded with the normal turned toward the viewer. The fragment shows
// the side the normal points to when it is front-facing, unless the object's placement mirrors
// it (det < 0, material.w = −1), which turns its winding on screen and not its normals; the
// mirrored pipelines count clockwise triangles as front faces, so this holds in the reflection.
void main() {
    if (DISCARD_BEHIND_PLANE && dot(world.clip_plane, vec4(world_position, 1.0)) < 0.0) {
        discard;
    }
    vec3 n = normalize(world_normal);
    bool outside = gl_FrontFacing == (material.w > 0.0);
    if (!outside) {
        n = -n;
    }
    vec3 l = normalize(world.light_position.xyz - world_position);
    vec3 v = normalize(-world_position);
    vec3 h = normalize(l + v);
    float le = world.light_emitted;
    float la = world.light_ambient;
    float kd = material.x;
    float ks = material.y;
    float shininess = material.z;
    float n_dot_l = dot(n, l);
    vec3 diffuse = kd * max(n_dot_l, 0.0) * base_color;
    vec3 specular = n_dot_l > 0.0 ? vec3(ks * pow(max(dot(n, h), 0.0), shininess)) : vec3(0.0);
    // The texture method's reflection keeps each pixel's blur factor ρ in alpha (src/gloss.rs).
    float rho = world.writes_blur != 0u ? blur_factor(world_position) : 1.0;
    out_color = vec4(la * base_color + le * (diffuse + specular), rho);
}
