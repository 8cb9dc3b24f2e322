#version 450

// One level of the rough reflection's pyramid from the level above it (src/gloss.rs): the
// colour through the separable [1 3 3 1] / 8 kernel, four bilinear taps at ±0.75 texel of the
// finer level around this texel's centre; the alpha, each pixel's blur factor ρ, the least of the
// 4 × 4 texels beneath, gathered exactly (1, the clear colour's, where nothing is reflected).
layout(set = 0, binding = 0) uniform sampler2D finer;

layout(location = 0) out vec4 out_color;


void main() {
    vec2 size = vec2(textureSize(finer, 0));
    vec2 texel = 1.0 / size;
    vec2 at = gl_FragCoord.xy / max(floor(size * 0.5), vec2(1.0));
    vec3 color = vec3(0.0);
    float rho = 1.0;
    for (int i = 0; i < 4; i++) {
        vec2 side = vec2(float(i & 1), float(i >> 1)) * 2.0 - 1.0;
        color += textureLod(finer, at + 0.75 * side * texel, 0.0).rgb;
        vec4 four = textureGather(finer, at + side * texel, 3);
        rho = min(rho, min(min(four.x, four.y), min(four.z, four.w)));
    }
    out_color = vec4(color * 0.25, rho);
}
