// The scene for the wgpu renderer: the same interface and shading as the GLSL shaders
// (common.glsl, teapot.*, ground.*), in WGSL as the seed's WebGPU code has it. Push constants are
// not WebGPU, so each draw's matrices come from a uniform slice selected by a dynamic offset.

struct Shading {
    light_position: vec4<f32>,
    eye_position: vec4<f32>,
    base_color: vec4<f32>,
    light_terms: vec4<f32>,    // Le, La, kd, ks
    surface_terms: vec4<f32>,  // shininess, ground alpha
    clip_plane: vec4<f32>,     // the discard method keeps dot(clip_plane, p) >= 0
};

// The discard method, as a pipeline-overridable constant.
override DISCARD_BEHIND_PLANE: bool = false;

struct Draw {
    clip_from_model: mat4x4<f32>,
    world_from_model: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> shading: Shading;
@group(0) @binding(1) var ground_texture: texture_2d<f32>;
@group(0) @binding(2) var ground_sampler: sampler;
@group(1) @binding(0) var<uniform> draw: Draw;

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
};

fn inverse3(m: mat3x3<f32>) -> mat3x3<f32> {
    let a = m[0];
    let b = m[1];
    let c = m[2];
    let r0 = cross(b, c);
    let r1 = cross(c, a);
    let r2 = cross(a, b);
    let det = dot(a, r0);
    return transpose(mat3x3<f32>(r0, r1, r2)) * (1.0 / det);
}

@vertex
fn vs_mesh(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> MeshOut {
    var out: MeshOut;
    let world = draw.world_from_model * vec4<f32>(position, 1.0);
    out.world_position = world.xyz;
    let m = mat3x3<f32>(
        draw.world_from_model[0].xyz,
        draw.world_from_model[1].xyz,
        draw.world_from_model[2].xyz,
    );
    out.world_normal = transpose(inverse3(m)) * normal;
    out.clip = draw.clip_from_model * vec4<f32>(position, 1.0);
    return out;
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    if (DISCARD_BEHIND_PLANE && dot(shading.clip_plane, vec4<f32>(in.world_position, 1.0)) < 0.0) {
        discard;
    }
    let n = normalize(in.world_normal);
    let l = normalize(shading.light_position.xyz - in.world_position);
    let v = normalize(shading.eye_position.xyz - in.world_position);
    let h = normalize(l + v);
    let le = shading.light_terms.x;
    let la = shading.light_terms.y;
    let kd = shading.light_terms.z;
    let ks = shading.light_terms.w;
    let shininess = shading.surface_terms.x;
    let base = shading.base_color.rgb;
    let diffuse = kd * max(dot(n, l), 0.0) * base;
    let specular = vec3<f32>(ks * pow(max(dot(n, h), 0.0), shininess));
    return vec4<f32>(la * base + le * (diffuse + specular), 1.0);
}

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_ground(@location(0) position: vec3<f32>, @location(1) uv: vec2<f32>) -> GroundOut {
    var out: GroundOut;
    out.uv = uv;
    out.clip = draw.clip_from_model * vec4<f32>(position, 1.0);
    return out;
}

@fragment
fn fs_ground(in: GroundOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(ground_texture, ground_sampler, in.uv).rgb, shading.surface_terms.y);
}
