#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec2 in_uv;

layout(location = 0) out vec2 uv;
layout(location = 1) out vec3 world_position;
layout(location = 2) flat out vec3 normal;

// The mirrors' quads lead the frame's array, the ground (the first mirror) at 0. Each model maps
// the unit quad's y axis onto its mirror's unit normal. The world transform places a quad seen
// through mirrors (the recursive frame); it is the identity in the real world.
void main() {
    uv = in_uv;
    mat4 model = instances[gl_InstanceIndex].world_from_model;
    vec4 p = world.world_transform * (model * vec4(in_position, 1.0));
    world_position = p.xyz;
    normal = normalize(mat3(world.world_transform) * model[1].xyz);
    gl_Position = world.clip_from_world * p;
}
