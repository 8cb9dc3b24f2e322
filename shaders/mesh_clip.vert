#version 450
#extension GL_GOOGLE_include_directive : require
#include "mesh_vertex.glsl"

// The clip-distance method: the rasterizer clips where the plane distance crosses zero, exactly at
// the mirror, with the ordinary projection's depth. Needs the shaderClipDistance feature.
// (gl_ClipDistance is sized by its use: one distance.)

void main() {
    vec3 p = mesh_vertex();
    gl_ClipDistance[0] = dot(world.clip_plane, vec4(p, 1.0));
}
