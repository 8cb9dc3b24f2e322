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

// The ground is unlit: its texture colour with the ground alpha, blended over what lies beneath.
// With Fresnel weighting (src/fresnel.rs) the alpha is 1 − F(θ), Schlick's reflectance with
// F0 = 1 − alpha at the angle between the view ray and the normal.
void main() {
    float alpha = world.light_terms.z;
    if (world.light_terms.w > 0.5) {
        float cos_theta = min(abs(dot(normal, normalize(world_position))), 1.0);
        float f0 = 1.0 - alpha;
        alpha = 1.0 - (f0 + (1.0 - f0) * pow(1.0 - cos_theta, 5.0));
    }
    vec3 texel = texture(ground_texture, uv).rgb;
    if (SAMPLE_REFLECTION) {
        vec3 mirror = texture(reflection_texture, gl_FragCoord.xy * world.target_size.zw).rgb;
        out_color = vec4(alpha * texel + (1.0 - alpha) * mirror, 1.0);
    } else {
        out_color = vec4(texel, alpha);
    }
}
