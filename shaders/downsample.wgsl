// One level of the rough reflection's pyramid from the level above it: shaders/downsample.vert
// and shaders/downsample.frag in WGSL (src/gloss.rs says what and why); and the blur factors'
// resolve before it, shaders/blur_resolve.frag.

@group(0) @binding(0) var finer: texture_2d<f32>;
@group(0) @binding(1) var finer_sampler: sampler;
// The blur resolve's own binding (fs_blur_resolve).
@group(0) @binding(2) var samples: texture_multisampled_2d<f32>;

// One triangle over the whole target.
@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
}

// The colour through [1 3 3 1] / 8 (four bilinear taps at ±0.75 texel), the alpha the least of
// the 4 × 4 texels beneath (shaders/downsample.frag).
@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(finer));
    let texel = 1.0 / size;
    let at = position.xy / max(floor(size * 0.5), vec2<f32>(1.0));
    var color = vec3<f32>(0.0);
    var rho = 1.0;
    for (var i = 0u; i < 4u; i++) {
        let side = vec2<f32>(f32(i & 1u), f32(i >> 1u)) * 2.0 - 1.0;
        color += textureSampleLevel(finer, finer_sampler, at + 0.75 * side * texel, 0.0).rgb;
        let four = textureGather(3, finer, finer_sampler, at + side * texel);
        rho = min(rho, min(min(four.x, four.y), min(four.z, four.w)));
    }
    return vec4<f32>(color * 0.25, rho);
}

// The least of each texel's samples' blur factors (shaders/blur_resolve.frag); the pipeline
// writes the alpha alone.
@fragment
fn fs_blur_resolve(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let at = vec2<i32>(position.xy);
    var rho = 1.0;
    for (var s = 0u; s < textureNumSamples(samples); s++) {
        rho = min(rho, textureLoad(samples, at, i32(s)).a);
    }
    return vec4<f32>(0.0, 0.0, 0.0, rho);
}
