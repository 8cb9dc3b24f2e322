// The mesh vertex stage shared by teapot.vert and teapot_clip.vert.
#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;

vec3 mesh_vertex() {
    world_position = (draw.world_from_model * vec4(in_position, 1.0)).xyz;
    // Inverse transpose keeps normals perpendicular under any affine model matrix (--mesh files
    // may come with non-uniform scales); for the seed's uniform scale it is a multiple of M.
    world_normal = transpose(inverse(mat3(draw.world_from_model))) * in_normal;
    gl_Position = draw.clip_from_model * vec4(in_position, 1.0);
    return world_position;
}
