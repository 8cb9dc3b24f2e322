#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(set = 0, binding = 1) uniform sampler2D ground_texture;

layout(location = 0) in vec2 uv;

layout(location = 0) out vec4 out_color;

// The ground is unlit: its texture colour with the ground alpha, blended over what lies beneath.
void main() {
    out_color = vec4(texture(ground_texture, uv).rgb, world.light_terms.z);
}
