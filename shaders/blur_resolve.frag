#version 450
#extension GL_EXT_samplerless_texture_functions : require

// A multisampled rough reflection's blur factors (src/plan/passes.rs, PassKind::BlurResolve):
// each texel of the texture's first level takes the least of its samples' ρ, the alpha the
// reflection pass wrote (1, the clear colour's, where nothing is reflected). The pipeline writes
// the alpha alone; the resolved colour stays. The resolve's mean would mix an edge texel's ρ
// with the clear's 1, and the pyramid's least of texels (shaders/downsample.frag) would carry
// that on to the coarser levels.
layout(set = 0, binding = 0) uniform texture2DMS samples;

layout(location = 0) out vec4 out_color;

void main() {
    ivec2 at = ivec2(gl_FragCoord.xy);
    float rho = 1.0;
    for (int s = 0; s < textureSamples(samples); s++) {
        rho = min(rho, texelFetch(samples, at, s).a);
    }
    out_color = vec4(0.0, 0.0, 0.0, rho);
}
