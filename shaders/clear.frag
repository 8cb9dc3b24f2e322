#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

// The recursive frame's clear inside a mirror (src/plan/recursion.rs): the clear colour and the
// far depth where the stencil marks the mirror's region, so that the view through it starts as
// the seed's reflection pass does, from a cleared target.
layout(location = 0) out vec4 out_color;

void main() {
    out_color = world.background;
    gl_FragDepth = 1.0;
}
