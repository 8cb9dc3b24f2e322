//! One frame of a scene: every matrix and uniform a renderer draws with, computed once on the CPU
//! from the scene at a time, with no graphics API in it.
//!
//! Everything is composed in f64 in a world re-centred on the eye and rounded to f32 at the end:
//! far from the origin f32 positions would lose the reflection's precision long before the GPU
//! sees them. The GPU then computes `clip = clip_from_world · world_transform · model · p` per
//! vertex, where `world_transform` is the identity in the real world and the reflection `R` in the
//! mirror world, so one instance buffer serves the real and the reflected draws.

use std::sync::{Arc, OnceLock};

use glam::{DMat4, DVec3, DVec4, Mat4, Vec4};

use crate::animation::Split;
use crate::gpu_data::{InstanceData, WorldUniforms};
use crate::mirror;
use crate::scene::{ClipChoice, ClipMethod, Scene, Stage, OBLIQUE_CONDITION_LIMIT};
use crate::scene_objects::ResidentObjects;

#[derive(Clone, Debug, PartialEq)]
pub struct FrameState {
    pub stage: Stage,
    /// The scene's objects as the renderers keep them on the GPU, shared by every frame of the
    /// same objects: the renderers evaluate each frame's instances from it on the GPU
    /// (`crate::animation`), the CPU only where it needs them ([`FrameState::objects`]).
    pub resident: Arc<ResidentObjects>,
    /// The eye in two floats, and the time: what the animation needs besides the objects.
    pub eye: Split,
    pub time: f32,
    /// The instances, evaluated on the first call of [`FrameState::objects`].
    instances: Instances,
    /// The mesh (index into the scene's meshes) of each object.
    pub object_meshes: Arc<[u32]>,
    /// The mesh each object's reflection draws where `--lod auto` chose for the reflection on
    /// its own (see `view_lod`); `None`: the objects' own meshes.
    pub reflected_meshes: Option<Vec<u32>>,
    /// The real world: `P·V`, no world transform.
    pub real: WorldUniforms,
    /// The mirror world with the ordinary projection (stages 1–3, and the clip-distance and
    /// discard methods of stage 4).
    pub mirrored: WorldUniforms,
    /// The mirror world with the oblique projection `P′·V`; `None` where Lengyel's
    /// preconditions fail (the camera not in front of the mirror).
    pub mirrored_oblique: Option<WorldUniforms>,
    /// `P·V` in f64, eye-relative: culling and footprints use it.
    pub clip_from_world: DMat4,
    pub clear_color: [f32; 4],
    /// Draw the reflected objects at all (tests compare frames with and without them).
    pub reflection: bool,
    /// The camera is strictly on the mirror's reflecting side; otherwise stage 4 reflects
    /// nothing (a mirror seen from behind or edge-on).
    pub mirror_in_front: bool,
    /// `ρ = κ(P′)/κ(P)` (see [`OBLIQUE_CONDITION_LIMIT`]), where the oblique matrix exists.
    pub oblique_conditioning: Option<f64>,
    pub clip: ClipChoice,
    /// Every mirror of the scene, eye-relative; the first is the seed's reflector, the one the
    /// fields above (the mirrored worlds, `mirror_in_front`, the conditioning) describe.
    pub mirrors: Vec<MirrorView>,
    /// How many levels of reflection stage 4 draws (`--depth`): 1 is the seed's, mirrors seen in
    /// a mirror are then drawn without their own reflection.
    pub depth: u32,
    /// The camera's rotation (`V`, eye-relative) and projection `P`, for the virtual cameras of
    /// the recursion.
    pub view: DMat4,
    pub projection: DMat4,
    /// The light, eye-relative.
    pub light: DVec3,
    /// `--lod auto`'s table where it chose the meshes: the recursion picks each view's meshes
    /// with it.
    pub lod: Option<crate::lod::ViewLod>,
}

/// A frame's instances, evaluated once when first needed; frames are equal whether or not they
/// have evaluated them (the instances follow from the other fields).
#[derive(Clone, Debug, Default)]
struct Instances(OnceLock<Arc<[InstanceData]>>);

impl PartialEq for Instances {
    fn eq(&self, _: &Instances) -> bool {
        true
    }
}

/// One mirror of the frame, eye-relative.
#[derive(Clone, Debug, PartialEq)]
pub struct MirrorView {
    /// `(n, d)`, `n` the unit front normal.
    pub plane: DVec4,
    /// In the order of `Reflector::corners`.
    pub corners: [DVec3; 4],
    /// The reflection through the plane.
    pub reflection: DMat4,
    /// Its quad, as an instance.
    pub ground: InstanceData,
    pub alpha: f32,
    pub fresnel: bool,
    /// Index into the scene's distinct mirror textures (`Scene::mirror_textures`).
    pub texture: u32,
    /// Its glossy lobe's σθ in radians (`crate::gloss`); 0 for a sharp mirror.
    pub lobe_angle: f32,
    /// How stage 4 draws its reflection; `None`: the frame's method (`PlanOptions::method`).
    pub method: Option<crate::scene::ReflectionMethod>,
    /// The texture method's target scale; `None`: the frame's.
    pub reflection_scale: Option<f32>,
}

/// The deepest recursion `--depth` takes. The stencil's four level bits would allow 14 (the
/// mirrors seen at the last level take one more level); 8 keeps a frame's views, which can grow
/// as (mirrors − 1)^depth, near what `plan::MAX_VIEWS` draws.
pub const MAX_DEPTH: u32 = 8;

/// How a view through a mirror is clipped: `choice`, given whether Lengyel's matrix exists for
/// it, its conditioning `ρ` and whether the device can use clip distances. `Auto` takes the
/// oblique plane unless `ρ` is past [`OBLIQUE_CONDITION_LIMIT`]; a forced oblique plane that does
/// not exist clips another way rather than not at all.
pub fn resolve_clip(
    choice: ClipChoice,
    oblique_exists: bool,
    conditioning: Option<f64>,
    clip_distance_supported: bool,
) -> ClipMethod {
    let fallback = if clip_distance_supported {
        ClipMethod::ClipDistance
    } else {
        ClipMethod::Discard
    };
    let well_conditioned = conditioning.is_some_and(|rho| rho <= OBLIQUE_CONDITION_LIMIT);
    match choice {
        ClipChoice::Auto if well_conditioned => ClipMethod::Oblique,
        ClipChoice::Auto => fallback,
        ClipChoice::Forced(ClipMethod::Oblique) if !oblique_exists => fallback,
        ClipChoice::Forced(ClipMethod::ClipDistance) => fallback,
        ClipChoice::Forced(method) => method,
    }
}

/// Lengyel's oblique projection of `projection` whose near plane is `keep` (world, eye-relative)
/// seen by the camera rotation `view`, and its conditioning `ρ = κ(P′)/κ(P)`; `None` where the
/// camera is not in front of the plane.
pub(crate) fn oblique_clip(
    projection: DMat4,
    view: DMat4,
    keep: DVec4,
) -> (Option<DMat4>, Option<f64>) {
    let clip_plane_eye = mirror::f64::transform_plane(view, keep);
    let oblique = mirror::f64::oblique_projection(projection, clip_plane_eye);
    let conditioning = oblique.map(|o| {
        mirror::f64::frobenius_condition(o) / mirror::f64::frobenius_condition(projection)
    });
    (oblique, conditioning)
}

/// The world block of a view through mirrors: the real world's, drawn by `clip_from_world`
/// after the reflections `transform`, its light reflected with it, clipped to `keep`'s positive
/// side.
pub(crate) fn world_through(
    real: &WorldUniforms,
    light: DVec3,
    transform: DMat4,
    clip_from_world: DMat4,
    keep: DVec4,
) -> WorldUniforms {
    WorldUniforms {
        clip_from_world: clip_from_world.as_mat4().to_cols_array(),
        world_transform: transform.as_mat4().to_cols_array(),
        light_position: transform
            .transform_point3(light)
            .as_vec3()
            .extend(1.0)
            .to_array(),
        clip_plane: keep.as_vec4().to_array(),
        ..*real
    }
}

impl MirrorView {
    /// A mirror of the scene, eye-relative for a camera at `eye`, with its texture's index.
    fn new(mirror: &crate::scene::Reflector, eye: DVec3, texture: u32) -> MirrorView {
        // Eye-relative from the f64 placement: no term at the placement's magnitude is rounded.
        let plane = mirror.plane_around(eye);
        let mut model = mirror.model();
        model.w_axis = (mirror.origin - eye).extend(1.0);
        MirrorView {
            plane,
            corners: mirror.corners().map(|c| c - eye),
            reflection: mirror::f64::reflection_matrix(plane),
            ground: InstanceData::new(model, &crate::scene::Material::SEED),
            alpha: mirror.alpha,
            fresnel: mirror.fresnel,
            texture,
            lobe_angle: crate::gloss::lobe_angle(mirror.roughness),
            method: mirror.method,
            reflection_scale: mirror.reflection_scale,
        }
    }
}

/// Matrices in the layout of the uniform blocks.
fn world(clip_from_world: DMat4, world_transform: DMat4) -> WorldUniforms {
    WorldUniforms {
        clip_from_world: clip_from_world.as_mat4().to_cols_array(),
        world_transform: world_transform.as_mat4().to_cols_array(),
        light_position: [0.0, 0.0, 0.0, 1.0],
        light_emitted: 0.0,
        light_ambient: 0.0,
        mirror_alpha: 0.0,
        fresnel: 0,
        clip_plane: [0.0, 0.0, 0.0, 1.0],
        target_size: [0.0; 4],
        lobe_angle: 0.0,
        projection_y: 0.0,
        writes_blur: 0,
        gloss_unused: 0.0,
        background: [0.0; 4],
        blur_plane: [0.0, 0.0, 0.0, 1.0],
    }
}

impl FrameState {
    pub fn new(scene: &Scene, stage: Stage, time: f32, aspect: f32) -> FrameState {
        let eye = scene.camera.eye;
        let view = scene.camera.rotation_f64();
        let projection = scene.camera.projection_f64(aspect);
        let view_projection = projection * view;
        let texture_of = scene.mirror_textures().1;
        let mirrors: Vec<MirrorView> = scene
            .mirrors()
            .zip(texture_of)
            .map(|((m, _), texture)| MirrorView::new(m, eye, texture))
            .collect();
        // The seed's mirror, the first.
        let first = &mirrors[0];
        let (plane_relative, reflection) = (first.plane, first.reflection);

        // Keep what lies behind the mirror: the negative side of its front-facing plane.
        let keep_relative = -plane_relative;
        let (oblique, oblique_conditioning) = oblique_clip(projection, view, keep_relative);

        let light = scene.light.position - eye;
        let mut real = world(view_projection, DMat4::IDENTITY);
        real.light_position = light.as_vec3().extend(1.0).to_array();
        real.light_emitted = scene.light.emitted;
        real.light_ambient = scene.light.ambient;
        real.mirror_alpha = scene.reflector.alpha;
        real.fresnel = u32::from(scene.reflector.fresnel);
        // The lobe's angle is set by `with_roughness`.
        real.projection_y = projection.y_axis.y.abs() as f32;
        real.background = scene.clear_color;
        let mirror_world = |clip_from_world: DMat4| {
            world_through(&real, light, reflection, clip_from_world, keep_relative)
        };

        let resident = scene.objects.resident().clone();
        FrameState {
            stage,
            object_meshes: resident.meshes.clone(),
            resident,
            eye: Split::new(eye),
            time,
            instances: Instances::default(),
            reflected_meshes: None,
            real,
            mirrored: mirror_world(view_projection),
            mirrored_oblique: oblique.map(|o| mirror_world(o * view)),
            clip_from_world: view_projection,
            clear_color: scene.clear_color,
            reflection: true,
            mirror_in_front: plane_relative.w > 0.0,
            oblique_conditioning,
            clip: ClipChoice::Auto,
            mirrors,
            depth: 1,
            view,
            projection,
            light,
            lod: None,
        }
        .with_roughness(scene.reflector.roughness)
    }

    /// Every object's instance (eye-relative model, normal matrix, material), in the scene's
    /// order, as the GPU's animation pass evaluates them; computed on the first call.
    pub fn objects(&self) -> &Arc<[InstanceData]> {
        self.instances.0.get_or_init(|| {
            let (eye, time) = (self.eye, self.time);
            self.resident
                .data
                .iter()
                .map(|o| o.instance(eye, time))
                .collect()
        })
    }

    /// How many objects the frame has.
    pub fn object_count(&self) -> usize {
        self.resident.data.len()
    }

    /// The same frame without the reflected objects.
    pub fn without_reflection(mut self) -> FrameState {
        self.reflection = false;
        self
    }

    /// The same frame with the mirror's roughness `r` (`crate::gloss`).
    pub fn with_roughness(mut self, r: f32) -> FrameState {
        let angle = crate::gloss::lobe_angle(r);
        self.real.lobe_angle = angle;
        self.mirrored.lobe_angle = angle;
        if let Some(w) = &mut self.mirrored_oblique {
            w.lobe_angle = angle;
        }
        self.mirrors[0].lobe_angle = angle;
        self
    }

    /// The frame's mirrors name textures a renderer of `textures` has (a frame of another scene
    /// than the renderer's assets is refused, not drawn with a wrong texture).
    pub fn check_textures(&self, textures: usize) -> crate::Result<()> {
        match self.mirrors.iter().find(|m| m.texture as usize >= textures) {
            Some(m) => Err(crate::Error::InvalidArgument(format!(
                "the frame's mirror texture {} is not among the renderer's {textures}: draw it \
                 with the assets of its own scene",
                m.texture + 1
            ))),
            None => Ok(()),
        }
    }

    /// The same frame drawn to `depth` levels of reflection (1 to [`MAX_DEPTH`]).
    pub fn with_depth(mut self, depth: u32) -> FrameState {
        self.depth = depth.clamp(1, MAX_DEPTH);
        self
    }

    /// Whether stage 4 draws the recursive frame: more than one mirror, or more than one level.
    pub fn recursive(&self) -> bool {
        self.mirrors.len() > 1 || self.depth > 1
    }

    pub fn with_clip(mut self, clip: ClipChoice) -> FrameState {
        self.clip = clip;
        self
    }

    /// The method stage 4 clips the reflection with, given whether the device can use clip
    /// distances; `None` when nothing is reflected (the mirror is not seen from the front).
    pub fn clip_method(&self, clip_distance_supported: bool) -> Option<ClipMethod> {
        if !self.mirror_in_front {
            return None;
        }
        Some(resolve_clip(
            self.clip,
            self.mirrored_oblique.is_some(),
            self.oblique_conditioning,
            clip_distance_supported,
        ))
    }

    /// Clip space from the ground quad's model space (the unit quad), in f32.
    pub fn clip_from_ground(&self) -> Mat4 {
        self.clip_from_world.as_mat4() * self.mirrors[0].ground.model()
    }

    /// Clip space from object `index`'s model space, in the real world.
    pub fn clip_from_object(&self, index: usize) -> Mat4 {
        self.clip_from_world.as_mat4() * self.objects()[index].model()
    }

    /// Clip space from object `index`'s model space, mirrored, with the ordinary projection.
    pub fn clip_from_reflected_object(&self, index: usize) -> Mat4 {
        (self.clip_from_world * self.mirrors[0].reflection).as_mat4()
            * self.objects()[index].model()
    }

    /// The mirror plane as an f32 `Vec4`, eye-relative.
    pub fn mirror_plane_f32(&self) -> Vec4 {
        self.mirrors[0].plane.as_vec4()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrored_light_is_below_the_floor() {
        let frame = FrameState::new(&Scene::default(), Stage::Oblique, 0.5, 1.6);
        // Eye-relative: the eye is at y = 0, the reflected light at y = −4.
        let light = frame.mirrored.light_position;
        assert!((light[1] + 4.0).abs() < 1e-6, "{light:?}");
        assert!(frame.mirrored_oblique.is_some());
        assert_eq!(frame.clip_method(true), Some(ClipMethod::Oblique));
    }

    #[test]
    fn the_reflected_object_is_the_mirror_image_of_the_real_one() {
        let scene = Scene::default();
        let frame = FrameState::new(&scene, Stage::Oblique, 0.5, 1.6);
        // A point of the teapot at height h above the floor y = −1 maps to −2 − y.
        let real = frame.objects()[0]
            .model()
            .transform_point3(glam::Vec3::ZERO);
        let mirrored = frame.mirrors[0]
            .reflection
            .transform_point3(real.as_dvec3())
            .as_vec3();
        let eye_y = scene.camera.eye.y as f32;
        assert!(((real.y + eye_y) + (mirrored.y + eye_y) + 2.0).abs() < 1e-5);
        assert_eq!((real.x, real.z), (mirrored.x, mirrored.z));
    }

    #[test]
    fn the_normal_matrix_is_the_inverse_transpose() {
        let mut scene = Scene::default();
        scene.objects[0].scale = glam::Vec3::new(1.0, 2.0, 4.0);
        scene.objects[0].rotation_degrees = glam::Vec3::new(10.0, 20.0, 30.0);
        let frame = FrameState::new(&scene, Stage::Oblique, 0.5, 1.6);
        let instance = &frame.objects()[0];
        let m = glam::Mat3::from_mat4(instance.model());
        let n = glam::Mat3::from_cols(
            glam::Vec4::from_array(instance.normal_from_model[0]).truncate(),
            glam::Vec4::from_array(instance.normal_from_model[1]).truncate(),
            glam::Vec4::from_array(instance.normal_from_model[2]).truncate(),
        );
        // Nᵀ·M = I: normals stay perpendicular to transformed tangents.
        let product = n.transpose() * m;
        assert!(product.abs_diff_eq(glam::Mat3::IDENTITY, 1e-5), "{product}");
    }
}
