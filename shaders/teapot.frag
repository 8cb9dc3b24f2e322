#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;

layout(location = 0) out vec4 out_color;

// The discard method: drop fragments behind the clip plane. A specialization constant, so the
// other pipelines keep early depth tests.
layout(constant_id = 0) const bool DISCARD_BEHIND_PLANE = false;

// Blinn-Phong in world space with the seed's terms:
// La·base + Le·(kd·max(N·L, 0)·base + ks·max(N·H, 0)^s), point light without attenuation.
void main() {
    if (DISCARD_BEHIND_PLANE && dot(shading.clip_plane, vec4(world_position, 1.0)) < 0.0) {
        discard;
    }
    vec3 n = normalize(world_normal);
    vec3 l = normalize(shading.light_position.xyz - world_position);
    vec3 v = normalize(shading.eye_position.xyz - world_position);
    vec3 h = normalize(l + v);
    float le = shading.light_terms.x;
    float la = shading.light_terms.y;
    float kd = shading.light_terms.z;
    float ks = shading.light_terms.w;
    float shininess = shading.surface_terms.x;
    vec3 base = shading.base_color.rgb;
    vec3 diffuse = kd * max(dot(n, l), 0.0) * base;
    vec3 specular = vec3(ks * pow(max(dot(n, h), 0.0), shininess));
    out_color = vec4(la * base + le * (diffuse + specular), 1.0);
}
