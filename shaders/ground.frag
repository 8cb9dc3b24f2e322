#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(set = 0, binding = 1) uniform sampler2D ground_texture;
// The texture method's reflection: the reflected objects drawn from the same camera into their
// own target, so a fragment's screen position, scaled to 0..1, is where its reflection is.
layout(set = 0, binding = 3) uniform sampler2D reflection_texture;

layout(location = 0) in vec2 uv;
layout(location = 1) in vec3 world_position;
layout(location = 2) flat in vec3 normal;

layout(location = 0) out vec4 out_color;

// The texture method (a specialization constant): the ground is drawn opaque, mixing its
// texture over the reflection itself; otherwise it is blended over what lies beneath.
layout(constant_id = 0) const bool SAMPLE_REFLECTION = false;

// An alpha at least this is the clear colour's (ρ = 1): nothing reflected there.
const float NOTHING_REFLECTED = 0.998;

// The level of the reflection's pyramid that blurs by `sigma` level-0 texels (src/gloss.rs,
// `lod_for_sigma`).
float level_for(float sigma) {
    float last = float(textureQueryLevels(reflection_texture) - 1);
    return clamp(0.5 * log2((sigma * sigma + 0.25) / (5.0 / 12.0)), 0.0, last);
}

// What is reflected around `at` in the pyramid's level `k`: the bilinear weights of the 2 × 2
// texels around it that hold a reflection (each texel the least factor of its footprint) and
// their weighted factors, as (sum of weight × ρ, sum of weight). Each texel is read alone, not
// filtered with the others: a filter would mix the clear colour's 1 into the factors.
vec2 reflected_in(vec2 at, int k) {
    ivec2 size = textureSize(reflection_texture, k);
    vec2 p = at * vec2(size) - 0.5;
    ivec2 base = ivec2(floor(p));
    vec2 f = p - vec2(base);
    vec2 sum = vec2(0.0);
    for (int i = 0; i < 4; i++) {
        ivec2 corner = ivec2(i & 1, i >> 1);
        ivec2 texel = clamp(base + corner, ivec2(0), size - 1);
        // At a texel's centre and a whole level the linear filter reads that texel alone.
        vec2 centre = (vec2(texel) + 0.5) / vec2(size);
        float rho = textureLod(reflection_texture, centre, float(k)).a;
        vec2 w2 = mix(1.0 - f, f, vec2(corner));
        float w = w2.x * w2.y;
        // A texel at (almost) no weight counts as none: it would divide by (almost) zero.
        if (rho < NOTHING_REFLECTED && w > 1e-3) {
            sum += vec2(w * rho, w);
        }
    }
    return sum;
}

// The blur factor of the reflections nearest to `at`, where nothing is reflected at `at` itself:
// from the finest level that has a reflection among the texels around `at`, mixed toward the next
// coarser level as that reflection's weight falls to nothing, so that the factor changes
// smoothly from pixel to pixel; 1 if no level has one. That level is as coarse as the distance to
// the nearest reflection, so the factor is a local one, and footprints keep their least factor,
// which is what keeps a contact sharp from outside. Every pixel reads every level, each texel with
// textureLod at its centre (the README's "Rough reflections" says why not texelFetch).
float nearest_reflected(vec2 at) {
    int levels = textureQueryLevels(reflection_texture);
    float rho = 1.0;
    bool found = false;
    vec2 finer = vec2(0.0);
    for (int k = 0; k < levels; k++) {
        vec2 here = reflected_in(at, k);
        if (!found && finer.y > 0.0) {
            float next = here.y > 0.0 ? here.x / here.y : finer.x / finer.y;
            rho = mix(next, finer.x / finer.y, finer.y);
            found = true;
        }
        if (!found && here.y > 0.0) {
            finer = here;
        }
    }
    if (!found && finer.y > 0.0) {
        rho = finer.x / finer.y;
    }
    return rho;
}

// The reflection at `at` (0..1 across the texture): level 0 for a sharp mirror; for a rough one
// the level of a Gaussian of σθ·ρ·f texels (src/gloss.rs). ρ is the pixel's own blur factor
// where something is reflected; where nothing is, that of the reflections nearest to it, so that
// a reflection spreads over the clear colour as far as its own blur reaches, and no farther.
vec3 reflection_at(vec2 at) {
    if (world.lobe_angle <= 0.0) {
        return textureLod(reflection_texture, at, 0.0).rgb;
    }
    float focal = world.projection_y * 0.5 * float(textureSize(reflection_texture, 0).y);
    float texels = world.lobe_angle * focal;
    float rho = textureLod(reflection_texture, at, 0.0).a;
    if (rho >= NOTHING_REFLECTED) {
        rho = nearest_reflected(at);
    }
    return textureLod(reflection_texture, at, level_for(texels * rho)).rgb;
}

// The blur factor this mirror's fragment leaves in the reflection texture it is drawn into
// (src/gloss.rs): its own ρ_q, measured from that texture's mirror, where its reflection shows
// nothing; where it shows a point of blur factor ρ_r (measured from this mirror), the point's,
// measured from that texture's mirror along the same ray: 1 − (1 − ρ_r)(1 − ρ_q).
float seen_blur_factor(vec2 at) {
    float own = blur_factor(world_position);
    float seen = textureLod(reflection_texture, at, 0.0).a;
    return seen >= NOTHING_REFLECTED ? own : 1.0 - (1.0 - seen) * (1.0 - own);
}

// The ground is unlit: its texture colour with the ground alpha, blended over what lies beneath.
// With Fresnel weighting (src/fresnel.rs) the alpha is 1 − F(θ), Schlick's reflectance with
// F0 = 1 − alpha at the angle between the view ray and the normal.
// A quad seen through a mirror keeps only what lies behind that mirror's image, as the objects of
// its view do (the clip plane keeps everything in the real world). The texture is sampled before
// the discard, so that its implicit derivatives see the whole quad of fragments.
void main() {
    vec3 texel = texture(ground_texture, uv).rgb;
    if (dot(world.clip_plane, vec4(world_position, 1.0)) < 0.0) {
        discard;
    }
    float alpha = world.mirror_alpha;
    if (world.fresnel != 0u) {
        float cos_theta = min(abs(dot(normal, normalize(world_position))), 1.0);
        float f0 = 1.0 - alpha;
        alpha = 1.0 - (f0 + (1.0 - f0) * pow(1.0 - cos_theta, 5.0));
    }
    if (SAMPLE_REFLECTION) {
        vec2 at = gl_FragCoord.xy * world.target_size.zw;
        vec3 mirror = reflection_at(at);
        out_color = vec4(alpha * texel + (1.0 - alpha) * mirror, 1.0);
        if (world.writes_blur != 0u) {
            out_color.a = seen_blur_factor(at);
        }
    } else {
        out_color = vec4(texel, alpha);
    }
}
