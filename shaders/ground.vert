#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec2 in_uv;

layout(location = 0) out vec2 uv;

void main() {
    uv = in_uv;
    gl_Position = draw.clip_from_model * vec4(in_position, 1.0);
}
