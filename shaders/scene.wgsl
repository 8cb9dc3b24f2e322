// The scene for the wgpu renderer: the interface and the shading of the GLSL shaders
// (common.glsl, mesh_vertex.glsl, mesh.frag, ground.vert, ground.frag) in WGSL, the same formulas
// in the same order of operations, so that on one device both backends compute the same bits.
// The Rust side is `WorldUniforms` and `InstanceData` in src/gpu_data.rs.
//
// WGSL has no combined image sampler, so the ground texture (binding 1) and its sampler
// (binding 3) are two bindings; the instances keep GLSL's binding 2. The wgpu renderer uploads
// each world block with row 1 of `clip_from_world` negated: WebGPU's clip space points y up,
// Vulkan's down, and the flip is exact, so the shaders here need not know.

struct World {
    clip_from_world: mat4x4<f32>,  // P·V, or P′·V for the oblique reflection (y flipped)
    world_transform: mat4x4<f32>,  // I, or R
    light_position: vec4<f32>,     // eye-relative, w = 1; the mirror world's is R·light
    light_emitted: f32,            // Le
    light_ambient: f32,            // La
    mirror_alpha: f32,             // the mirror's alpha (a mirror's surface block: that mirror's)
    fresnel: u32,                  // 1: the mirror's alpha is weighted by Schlick's Fresnel term
    clip_plane: vec4<f32>,         // the discard method keeps dot(clip_plane, p) >= 0
    target_size: vec4<f32>,        // width, height, 1/width, 1/height of the frame's target
    lobe_angle: f32,               // the rough reflection's lobe σθ in radians (0: sharp)
    projection_y: f32,             // the projection's P₁₁, for the blur's size in texels
    writes_blur: u32,              // 1: the objects write their blur factor ρ into alpha
    gloss_unused: f32,
    background: vec4<f32>,         // the clear colour (the recursive frame's clear in a mirror)
    blur_plane: vec4<f32>,         // a reflection texture's mirror plane, that ρ is measured from
};

// The blur factor ρ = h / (h + h_eye) of a point (shaders/common.glsl).
fn blur_factor(p: vec3<f32>) -> f32 {
    let h = max(dot(world.blur_plane, vec4<f32>(p, 1.0)), 0.0);
    return h / (h - world.blur_plane.w);
}

struct Instance {
    world_from_model: mat4x4<f32>,
    normal_from_model: array<vec4<f32>, 3>,  // columns of the inverse transpose (CPU)
    base_color: vec4<f32>,                   // rgb
    material: vec4<f32>,                     // x = kd, y = ks, z = shininess
};

@group(0) @binding(0) var<uniform> world: World;
@group(0) @binding(1) var ground_texture: texture_2d<f32>;
@group(0) @binding(2) var<storage, read> instances: array<Instance>;
@group(0) @binding(3) var ground_sampler: sampler;
// The texture method's reflection (GLSL's binding 3, split in two as the ground's is).
@group(0) @binding(4) var reflection_texture: texture_2d<f32>;
@group(0) @binding(5) var reflection_sampler: sampler;
// What a mesh draw's instance `i` draws: `instances[drawn[i]]` (shaders/common.glsl's binding 4):
// the CPU's list, or the survivors shaders/cull.wgsl compacted.
@group(0) @binding(6) var<storage, read> drawn: array<u32>;
// Where the adapter has no indirect-first-instance, a culled draw's survivors start at the
// word after its indirect command, which it binds here by dynamic offset (the CPU's draws bind
// the zero slot): src/backend/wgpu/indirect.rs.
struct DrawSlot {
    command: vec4<u32>,
    start: vec4<u32>,  // x: the command's first instance (0), y: the survivors' start
};
@group(0) @binding(7) var<uniform> draw_slot: DrawSlot;
override BASE_IN_UNIFORM: bool = false;

// The texture method: the ground drawn opaque, its texture mixed over the reflection itself.
override SAMPLE_REFLECTION: bool = false;

// The discard method, a pipeline-overridable constant as mesh.frag's specialization constant:
// the other pipelines keep early depth tests.
override DISCARD_BEHIND_PLANE: bool = false;

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) @interpolate(flat) base_color: vec3<f32>,
    @location(3) @interpolate(flat) material: vec4<f32>,
};

@vertex
fn vs_mesh(
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
) -> MeshOut {
    let start = select(0u, draw_slot.start.y, BASE_IN_UNIFORM);
    let object = instances[drawn[start + instance_index]];
    let p = world.world_transform * (object.world_from_model * vec4<f32>(position, 1.0));
    let normal_from_model = mat3x3<f32>(
        object.normal_from_model[0].xyz,
        object.normal_from_model[1].xyz,
        object.normal_from_model[2].xyz,
    );
    // GLSL's mat3(world.world_transform): the upper-left 3×3.
    let world_linear = mat3x3<f32>(
        world.world_transform[0].xyz,
        world.world_transform[1].xyz,
        world.world_transform[2].xyz,
    );
    var out: MeshOut;
    out.world_position = p.xyz;
    out.world_normal = world_linear * (normal_from_model * normal);
    out.base_color = object.base_color.rgb;
    out.material = object.material;
    out.clip = world.clip_from_world * p;
    return out;
}

// Blinn-Phong in eye-relative world space (the eye at the origin) with the seed's terms:
// La·base + Le·(kd·max(N·L, 0)·base + ks·max(N·H, 0)^s·[N·L > 0]), point light without
// attenuation, two-sided (shaders/mesh.frag says why).
@fragment
fn fs_mesh(in: MeshOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if (DISCARD_BEHIND_PLANE && dot(world.clip_plane, vec4<f32>(in.world_position, 1.0)) < 0.0) {
        discard;
    }
    var n = normalize(in.world_normal);
    let outside = front == (in.material.w > 0.0);
    if (!outside) {
        n = -n;
    }
    let l = normalize(world.light_position.xyz - in.world_position);
    let v = normalize(-in.world_position);
    let h = normalize(l + v);
    let le = world.light_emitted;
    let la = world.light_ambient;
    let kd = in.material.x;
    let ks = in.material.y;
    let shininess = in.material.z;
    let n_dot_l = dot(n, l);
    let diffuse = kd * max(n_dot_l, 0.0) * in.base_color;
    var specular = vec3<f32>(0.0);
    if (n_dot_l > 0.0) {
        specular = vec3<f32>(ks * pow(max(dot(n, h), 0.0), shininess));
    }
    // The texture method's reflection keeps the blur factor ρ in alpha (shaders/mesh.frag).
    var rho = 1.0;
    if (world.writes_blur != 0u) {
        rho = blur_factor(in.world_position);
    }
    return vec4<f32>(la * in.base_color + le * (diffuse + specular), rho);
}

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) world_position: vec3<f32>,
    @location(2) @interpolate(flat) normal: vec3<f32>,
};

// The mirrors' quads lead the frame's array, the ground at 0 (shaders/ground.vert); the world
// transform places a quad seen through mirrors, the identity in the real world.
@vertex
fn vs_ground(
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) uv: vec2<f32>,
) -> GroundOut {
    var out: GroundOut;
    let model = instances[instance_index].world_from_model;
    let p = world.world_transform * (model * vec4<f32>(position, 1.0));
    out.uv = uv;
    out.world_position = p.xyz;
    let transform = mat3x3<f32>(
        world.world_transform[0].xyz,
        world.world_transform[1].xyz,
        world.world_transform[2].xyz,
    );
    out.normal = normalize(transform * model[1].xyz);
    out.clip = world.clip_from_world * p;
    return out;
}

// An alpha at least this is the clear colour's (ρ = 1): nothing reflected there.
const NOTHING_REFLECTED: f32 = 0.998;

// The reflection's pyramid level for a blur of `sigma` level-0 texels (shaders/ground.frag).
fn level_for(sigma: f32) -> f32 {
    let last = f32(textureNumLevels(reflection_texture) - 1u);
    return clamp(0.5 * log2((sigma * sigma + 0.25) / (5.0 / 12.0)), 0.0, last);
}

// What is reflected around `at` in level `k`: (sum of weight × ρ, sum of weight) over the 2 × 2
// texels that hold a reflection, each read alone at its centre (shaders/ground.frag).
fn reflected_in(at: vec2<f32>, k: u32) -> vec2<f32> {
    let size = vec2<i32>(textureDimensions(reflection_texture, k));
    let p = at * vec2<f32>(size) - 0.5;
    let base = vec2<i32>(floor(p));
    let f = p - vec2<f32>(base);
    var sum = vec2<f32>(0.0);
    for (var i = 0; i < 4; i++) {
        let corner = vec2<i32>(i & 1, i >> 1u);
        let texel = clamp(base + corner, vec2<i32>(0), size - 1);
        let centre = (vec2<f32>(texel) + 0.5) / vec2<f32>(size);
        let rho = textureSampleLevel(reflection_texture, reflection_sampler, centre, f32(k)).a;
        let w2 = mix(1.0 - f, f, vec2<f32>(corner));
        let w = w2.x * w2.y;
        if (rho < NOTHING_REFLECTED && w > 1e-3) {
            sum += vec2<f32>(w * rho, w);
        }
    }
    return sum;
}

// The blur factor of the reflections nearest to `at`, every level read by every pixel
// (shaders/ground.frag says why).
fn nearest_reflected(at: vec2<f32>) -> f32 {
    let levels = textureNumLevels(reflection_texture);
    var rho = 1.0;
    var found = false;
    var finer = vec2<f32>(0.0);
    for (var k = 0u; k < levels; k++) {
        let here = reflected_in(at, k);
        if (!found && finer.y > 0.0) {
            var next = finer.x / finer.y;
            if (here.y > 0.0) {
                next = here.x / here.y;
            }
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

// The reflection at `at`, sharp or blurred as a rough mirror's (shaders/ground.frag).
fn reflection_at(at: vec2<f32>) -> vec3<f32> {
    if (world.lobe_angle <= 0.0) {
        return textureSampleLevel(reflection_texture, reflection_sampler, at, 0.0).rgb;
    }
    let focal = world.projection_y * 0.5 * f32(textureDimensions(reflection_texture).y);
    let texels = world.lobe_angle * focal;
    var rho = textureSampleLevel(reflection_texture, reflection_sampler, at, 0.0).a;
    if (rho >= NOTHING_REFLECTED) {
        rho = nearest_reflected(at);
    }
    let level = level_for(texels * rho);
    return textureSampleLevel(reflection_texture, reflection_sampler, at, level).rgb;
}

// The blur factor a mirror's fragment leaves in the reflection texture it is drawn into
// (shaders/ground.frag).
fn seen_blur_factor(at: vec2<f32>, p: vec3<f32>) -> f32 {
    let own = blur_factor(p);
    let seen = textureSampleLevel(reflection_texture, reflection_sampler, at, 0.0).a;
    if (seen >= NOTHING_REFLECTED) {
        return own;
    }
    return 1.0 - (1.0 - seen) * (1.0 - own);
}

// The ground is unlit: its texture colour with the ground alpha, blended over what lies beneath.
// With Fresnel weighting (src/fresnel.rs) the alpha is 1 − F(θ), Schlick's reflectance with
// F0 = 1 − alpha at the angle between the view ray and the normal.
@fragment
fn fs_ground(in: GroundOut) -> @location(0) vec4<f32> {
    var alpha = world.mirror_alpha;
    if (world.fresnel != 0u) {
        let cos_theta = min(abs(dot(in.normal, normalize(in.world_position))), 1.0);
        let f0 = 1.0 - alpha;
        alpha = 1.0 - (f0 + (1.0 - f0) * pow(1.0 - cos_theta, 5.0));
    }
    let texel = textureSample(ground_texture, ground_sampler, in.uv).rgb;
    // A quad seen through a mirror keeps only what lies behind that mirror's image (after the
    // sample, which needs uniform control flow).
    if (dot(world.clip_plane, vec4<f32>(in.world_position, 1.0)) < 0.0) {
        discard;
    }
    // An override is uniform, so the sample may sit under it: the stencil method's ground
    // fetches no reflection texel.
    if (SAMPLE_REFLECTION) {
        let at = in.clip.xy * world.target_size.zw;
        let mirror = reflection_at(at);
        var rho = 1.0;
        if (world.writes_blur != 0u) {
            rho = seen_blur_factor(at, in.world_position);
        }
        return vec4<f32>(alpha * texel + (1.0 - alpha) * mirror, rho);
    }
    return vec4<f32>(texel, alpha);
}

// The recursive frame's clear inside a mirror (shaders/clear.vert, clear.frag): one triangle over
// the target at the far depth, cut by the scissor and the stencil, in the clear colour.
@vertex
fn vs_clear(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 1.0, 1.0);
}

@fragment
fn fs_clear() -> @location(0) vec4<f32> {
    return world.background;
}
