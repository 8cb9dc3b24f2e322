#version 450

// The recursive frame's clear inside a mirror (src/plan/recursion.rs): one triangle over the
// whole target at the far depth (z = w), which the scissor cuts to the mirror's rectangle and the
// stencil to the samples the mirror's enter marked. It needs no vertex buffer: the vertices are
// (-1, -1), (3, -1), (-1, 3) from the vertex index.
void main() {
    vec2 corner = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(corner * 2.0 - 1.0, 1.0, 1.0);
}
