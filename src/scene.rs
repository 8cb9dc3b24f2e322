//! The scene of the seed report, independent of any graphics API: camera, point light,
//! Blinn-Phong material, the reflector, the teapot and its jump. [`FrameState`] turns a scene at a
//! time into the matrices and uniforms every renderer draws with.

use glam::{DMat4, DVec3, DVec4, Mat4, Vec3, Vec4};

use crate::gpu_data::ShadingUniforms;
use crate::mirror;

/// Cornflower blue, the seed's clear colour.
pub const CLEAR_COLOR: [f32; 4] = [0.3921, 0.5843, 0.9294, 1.0];

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    pub fov_y_degrees: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.look_at, self.up)
    }

    /// Vulkan clip space: depth 0..1, y down.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        mirror::vulkan_perspective(self.fov_y_degrees.to_radians(), aspect, self.near, self.far)
    }

    /// The view's rotation alone, for a world re-centred on the eye (`V · T(eye)`).
    pub fn rotation_f64(&self) -> DMat4 {
        DMat4::look_at_rh(
            DVec3::ZERO,
            (self.look_at - self.eye).as_dvec3(),
            self.up.as_dvec3(),
        )
    }

    pub fn projection_f64(&self, aspect: f32) -> DMat4 {
        mirror::f64::vulkan_perspective(
            (self.fov_y_degrees as f64).to_radians(),
            aspect as f64,
            self.near as f64,
            self.far as f64,
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    /// Le, the emitted radiance scale.
    pub emitted: f32,
    /// La, the ambient scale.
    pub ambient: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub base_color: Vec3,
    pub kd: f32,
    pub ks: f32,
    pub shininess: f32,
}

/// The ground quad, which is the mirror: a parallelogram `origin + u·u_edge + v·v_edge` with
/// `u, v ∈ [0, 1]` as texture coordinates. Its reflecting side is the one `u_edge × v_edge`
/// points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflector {
    pub origin: Vec3,
    pub u_edge: Vec3,
    pub v_edge: Vec3,
    /// Ground alpha: the weight of the texture over the reflection.
    pub alpha: f32,
}

impl Reflector {
    /// The mirror plane `(n, d)`, `n` the unit front normal.
    pub fn plane(&self) -> Vec4 {
        mirror::plane_from_point_normal(self.origin, self.u_edge.cross(self.v_edge))
    }

    /// Maps the unit quad (u, 0, v) onto the reflector: columns `u_edge`, the unit normal,
    /// `v_edge` and `origin`.
    pub fn model(&self) -> Mat4 {
        let normal = self.plane().truncate();
        Mat4::from_cols(
            self.u_edge.extend(0.0),
            normal.extend(0.0),
            self.v_edge.extend(0.0),
            self.origin.extend(1.0),
        )
    }

    /// Corners in the order (0,0), (1,0), (1,1), (0,1) of texture space.
    pub fn corners(&self) -> [Vec3; 4] {
        [
            self.origin,
            self.origin + self.u_edge,
            self.origin + self.u_edge + self.v_edge,
            self.origin + self.v_edge,
        ]
    }
}

/// The teapot's vertical jump: `y(t) = base_y + amplitude·|sin t|`, frozen at `base_y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jump {
    pub base_y: f32,
    pub amplitude: f32,
    pub enabled: bool,
}

impl Jump {
    pub fn height(&self, time: f32) -> f32 {
        if self.enabled {
            self.base_y + self.amplitude * time.sin().abs()
        } else {
            self.base_y
        }
    }
}

/// The teapot: placed at `position` raised by the jump, uniformly scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Teapot {
    pub position: Vec3,
    pub scale: f32,
    pub jump: Jump,
}

impl Teapot {
    /// `M = T(x, y + y(t), z) · S(scale)`.
    pub fn model(&self, time: f32) -> Mat4 {
        self.model_f64(time).as_mat4()
    }

    /// The model matrix in f64: the jump is added to the position without f32 rounding, which
    /// matters far from the origin.
    pub fn model_f64(&self, time: f32) -> DMat4 {
        let translation =
            self.position.as_dvec3() + DVec3::new(0.0, self.jump.height(time) as f64, 0.0);
        DMat4::from_translation(translation) * DMat4::from_scale(DVec3::splat(self.scale as f64))
    }
}

/// How stage 4 keeps the reflection to the far side of the mirror.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipMethod {
    /// Lengyel's oblique near plane (the seed's technique).
    Oblique,
    /// `gl_ClipDistance` against the mirror plane, ordinary projection (`shaderClipDistance`).
    ClipDistance,
    /// A fragment `discard` behind the plane, ordinary projection.
    Discard,
    /// No clipping: submerged parts are mirrored above the floor, as in stage 3.
    None,
}

impl ClipMethod {
    pub fn name(self) -> &'static str {
        match self {
            ClipMethod::Oblique => "oblique near plane",
            ClipMethod::ClipDistance => "clip distance",
            ClipMethod::Discard => "fragment discard",
            ClipMethod::None => "none",
        }
    }
}

/// `--clip`: a method, or `Auto` (oblique unless ill-conditioned).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipChoice {
    Auto,
    Forced(ClipMethod),
}

/// The conditioning measure's limit: `ρ = κ(P′) / κ(P)`, the Frobenius condition number of the
/// oblique projection over that of the ordinary one, estimates by how much the oblique matrix
/// amplifies relative rounding; `log₂ ρ` bits of depth are lost. Past 2⁸, more than 8 of D24's 24
/// bits, `Auto` falls back to clipping with the ordinary projection. For the seed's view
/// ρ ≈ 0.15 (the oblique frustum is tighter); with the eye 10⁻³ above the mirror ρ ≈ 74, with
/// 10⁻⁵ ρ ≈ 7400.
pub const OBLIQUE_CONDITION_LIMIT: f64 = 256.0;

/// The seed's four parts, each adding one technique.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    /// Teapot and reflected teapot, no ground.
    Mirror = 1,
    /// Plus the blended ground; the reflection leaks outside the quad.
    Blend = 2,
    /// Plus the stencil mask, in one pass.
    Stencil = 3,
    /// Plus oblique near-plane clipping, in two passes with a depth clear between.
    Oblique = 4,
}

impl Stage {
    pub const ALL: [Stage; 4] = [Stage::Mirror, Stage::Blend, Stage::Stencil, Stage::Oblique];

    pub fn from_number(number: u32) -> Option<Stage> {
        Stage::ALL.get(number.checked_sub(1)? as usize).copied()
    }

    pub fn number(self) -> u32 {
        self as u32
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub light: PointLight,
    pub material: Material,
    pub reflector: Reflector,
    pub teapot: Teapot,
    pub clear_color: [f32; 4],
}

impl Default for Scene {
    /// The seed's scene (`REFERENCE.md`).
    fn default() -> Self {
        Scene {
            camera: Camera {
                eye: Vec3::new(0.0, 0.0, 1.0),
                look_at: Vec3::new(0.0, 0.0, -3.0),
                up: Vec3::Y,
                fov_y_degrees: 65.0,
                near: 0.1,
                far: 50.0,
            },
            light: PointLight {
                position: Vec3::new(2.0, 2.0, -2.0),
                emitted: 2.0,
                ambient: 0.2,
            },
            material: Material {
                base_color: Vec3::splat(0.9),
                kd: 1.0,
                ks: 0.5,
                shininess: 80.0,
            },
            reflector: Reflector {
                origin: Vec3::new(-2.0, -1.0, -1.0),
                u_edge: Vec3::new(4.0, 0.0, 0.0),
                v_edge: Vec3::new(0.0, 0.0, -4.0),
                alpha: 0.5,
            },
            teapot: Teapot {
                position: Vec3::new(0.0, 0.0, -3.0),
                scale: 0.25,
                jump: Jump {
                    base_y: -1.8,
                    amplitude: 1.8,
                    enabled: true,
                },
            },
            clear_color: CLEAR_COLOR,
        }
    }
}

/// A draw's two matrices (the push constants of every pipeline).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawTransform {
    pub clip_from_model: Mat4,
    pub world_from_model: Mat4,
}

/// Everything a renderer needs for one frame of a scene, computed once on the CPU.
///
/// The matrices are composed in f64 in a world re-centred on the eye (`world_from_model` maps to
/// eye-relative world coordinates, and the shading blocks hold the light relative to the eye),
/// then rounded to f32: far from the origin f32 positions would lose the reflection's precision
/// long before the GPU sees them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameState {
    pub stage: Stage,
    pub teapot: DrawTransform,
    /// The reflected teapot with the ordinary projection (stages 1–3, and the clip-distance and
    /// discard methods of stage 4).
    pub reflected_teapot: DrawTransform,
    /// The reflected teapot with the oblique projection; `None` where Lengyel's preconditions
    /// fail (the camera not in front of the mirror).
    pub reflected_teapot_oblique: Option<DrawTransform>,
    /// The ground quad (the unit quad mapped by `Reflector::model`).
    pub ground: DrawTransform,
    /// Shading of the real world and of the mirror world (light reflected through the plane).
    pub real_shading: ShadingUniforms,
    pub mirrored_shading: ShadingUniforms,
    pub clear_color: [f32; 4],
    /// Draw the reflected teapot at all (tests compare frames with and without it).
    pub reflection: bool,
    /// The camera is strictly on the mirror's reflecting side; otherwise stage 4 reflects
    /// nothing (a mirror seen from behind or edge-on).
    pub mirror_in_front: bool,
    /// `ρ = κ(P′)/κ(P)` (see [`OBLIQUE_CONDITION_LIMIT`]), where the oblique matrix exists.
    pub oblique_conditioning: Option<f64>,
    pub clip: ClipChoice,
}

impl FrameState {
    pub fn new(scene: &Scene, stage: Stage, time: f32, aspect: f32) -> FrameState {
        let eye = scene.camera.eye.as_dvec3();
        // World → eye-relative world; every transform below ends in this frame.
        let recentre = DMat4::from_translation(-eye);
        let view = scene.camera.rotation_f64();
        let projection = scene.camera.projection_f64(aspect);
        let view_projection = projection * view;
        let plane = scene.reflector.plane().as_dvec4();
        let reflection = mirror::f64::reflection_matrix(plane);
        let model = recentre * scene.teapot.model_f64(time);
        let reflected_model = recentre * reflection * scene.teapot.model_f64(time);
        let ground_model = recentre * scene.reflector.model().as_dmat4();

        // Keep what lies behind the mirror: the negative side of its front-facing plane, here in
        // eye-relative world coordinates (n, d + n·eye).
        let keep = -plane;
        let keep_relative = DVec4::new(keep.x, keep.y, keep.z, keep.w + keep.truncate().dot(eye));
        let clip_plane_eye = mirror::f64::transform_plane(view, keep_relative);
        let oblique = mirror::f64::oblique_projection(projection, clip_plane_eye);
        let oblique_conditioning = oblique.map(|o| {
            mirror::f64::frobenius_condition(o) / mirror::f64::frobenius_condition(projection)
        });
        let draw = |clip: DMat4, world: DMat4| DrawTransform {
            clip_from_model: clip.as_mat4(),
            world_from_model: world.as_mat4(),
        };
        let light = scene.light.position.as_dvec3();
        let mut real_shading = ShadingUniforms::new(scene, (light - eye).as_vec3());
        real_shading.eye_position = [0.0, 0.0, 0.0, 1.0];
        let mut mirrored_shading =
            ShadingUniforms::new(scene, (reflection.transform_point3(light) - eye).as_vec3());
        mirrored_shading.eye_position = [0.0, 0.0, 0.0, 1.0];
        mirrored_shading.clip_plane = keep_relative.as_vec4().to_array();
        FrameState {
            stage,
            teapot: draw(view_projection * model, model),
            reflected_teapot: draw(view_projection * reflected_model, reflected_model),
            reflected_teapot_oblique: oblique
                .map(|o| draw(o * view * reflected_model, reflected_model)),
            ground: draw(view_projection * ground_model, ground_model),
            real_shading,
            mirrored_shading,
            clear_color: scene.clear_color,
            reflection: true,
            mirror_in_front: mirror::f64::signed_distance(plane, eye) > 0.0,
            oblique_conditioning,
            clip: ClipChoice::Auto,
        }
    }

    /// The same frame without the reflected teapot.
    pub fn without_reflection(mut self) -> FrameState {
        self.reflection = false;
        self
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
        let fallback = if clip_distance_supported {
            ClipMethod::ClipDistance
        } else {
            ClipMethod::Discard
        };
        let well_conditioned = self
            .oblique_conditioning
            .is_some_and(|rho| rho <= OBLIQUE_CONDITION_LIMIT);
        Some(match self.clip {
            ClipChoice::Auto if well_conditioned => ClipMethod::Oblique,
            ClipChoice::Auto => fallback,
            // Lengyel's matrix does not exist here: clip another way rather than not at all.
            ClipChoice::Forced(ClipMethod::Oblique) if self.reflected_teapot_oblique.is_none() => {
                fallback
            }
            ClipChoice::Forced(ClipMethod::ClipDistance) => fallback,
            ClipChoice::Forced(method) => method,
        })
    }

    /// The reflected teapot's draw for this stage and clip method, if any.
    pub fn reflected_draw(&self, method: Option<ClipMethod>) -> Option<DrawTransform> {
        if !self.reflection {
            return None;
        }
        match self.stage {
            Stage::Oblique => match method? {
                ClipMethod::Oblique => self.reflected_teapot_oblique,
                _ => Some(self.reflected_teapot),
            },
            _ => Some(self.reflected_teapot),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_seeds() {
        let scene = Scene::default();
        assert_eq!(scene.reflector.plane(), Vec4::new(0.0, 1.0, 0.0, 1.0));
        let corners = scene.reflector.corners();
        assert_eq!(corners[2], Vec3::new(2.0, -1.0, -5.0));
        assert!((scene.teapot.jump.height(0.0) + 1.8).abs() < 1e-6);
        assert!(scene.teapot.jump.height(std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn stage_numbers_round_trip() {
        for stage in Stage::ALL {
            assert_eq!(Stage::from_number(stage.number()), Some(stage));
        }
        assert_eq!(Stage::from_number(0), None);
        assert_eq!(Stage::from_number(5), None);
    }

    #[test]
    fn mirrored_light_is_below_the_floor() {
        let frame = FrameState::new(&Scene::default(), Stage::Oblique, 0.5, 1.6);
        // Eye-relative: the eye is at y = 0, the reflected light at y = −4.
        let light = frame.mirrored_shading.light_position;
        assert!((light[1] + 4.0).abs() < 1e-6, "{light:?}");
        assert!(frame.reflected_teapot_oblique.is_some());
        assert_eq!(frame.clip_method(true), Some(ClipMethod::Oblique));
    }
}
