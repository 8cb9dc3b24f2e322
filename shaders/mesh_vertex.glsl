// The mesh vertex stage shared by mesh.vert and mesh_clip.vert.
#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;
layout(location = 2) flat out vec3 base_color;
layout(location = 3) flat out vec4 material;

vec3 mesh_vertex() {
    Instance instance = instances[drawn[gl_InstanceIndex]];
    vec4 p = world.world_transform * (instance.world_from_model * vec4(in_position, 1.0));
    mat3 normal_from_model = mat3(
        instance.normal_from_model[0].xyz,
        instance.normal_from_model[1].xyz,
        instance.normal_from_model[2].xyz);
    world_position = p.xyz;
    world_normal = mat3(world.world_transform) * (normal_from_model * in_normal);
    base_color = instance.base_color.rgb;
    material = instance.material;
    gl_Position = world.clip_from_world * p;
    return world_position;
}
