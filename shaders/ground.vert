#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec2 in_uv;

layout(location = 0) out vec2 uv;

// The ground is instance 0 of the frame's array; it is drawn in the real world only.
void main() {
    uv = in_uv;
    gl_Position = world.clip_from_world
        * (instances[gl_InstanceIndex].world_from_model * vec4(in_position, 1.0));
}
