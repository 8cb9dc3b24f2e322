#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

// The recursive frame's clear inside a mirror: the clear colour (its depth is clear.vert's far
// plane), so that the view through the mirror starts as the seed's reflection pass does, from a
// cleared target.
layout(location = 0) out vec4 out_color;

void main() {
    out_color = world.background;
}
