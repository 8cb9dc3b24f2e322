//! The scene of the seed report, independent of any graphics API: camera, point light,
//! Blinn-Phong material, the reflector, the teapot and its jump. [`FrameState`] turns a scene at a
//! time into the matrices and uniforms every renderer draws with.

use glam::{Mat4, Vec3, Vec4};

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

/// The teapot: placed at `position` (its y replaced by the jump), uniformly scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Teapot {
    pub position: Vec3,
    pub scale: f32,
    pub jump: Jump,
}

impl Teapot {
    /// `M = T(x, y(t), z) · S(scale)`.
    pub fn model(&self, time: f32) -> Mat4 {
        let translation = Vec3::new(self.position.x, self.jump.height(time), self.position.z);
        Mat4::from_translation(translation) * Mat4::from_scale(Vec3::splat(self.scale))
    }
}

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameState {
    pub stage: Stage,
    pub teapot: DrawTransform,
    /// The reflected teapot with the ordinary projection (stages 1–3).
    pub reflected_teapot: DrawTransform,
    /// The reflected teapot with the oblique projection (stage 4); `None` when the camera is not
    /// in front of the mirror, in which case nothing is reflected.
    pub reflected_teapot_oblique: Option<DrawTransform>,
    /// The ground quad (the unit quad mapped by `Reflector::model`).
    pub ground: DrawTransform,
    /// Shading of the real world and of the mirror world (light reflected through the plane).
    pub real_shading: ShadingUniforms,
    pub mirrored_shading: ShadingUniforms,
    pub clear_color: [f32; 4],
    /// Draw the reflected teapot at all (tests compare frames with and without it).
    pub reflection: bool,
}

impl FrameState {
    pub fn new(scene: &Scene, stage: Stage, time: f32, aspect: f32) -> FrameState {
        let view = scene.camera.view();
        let projection = scene.camera.projection(aspect);
        let view_projection = projection * view;
        let plane = scene.reflector.plane();
        let reflection = mirror::reflection_matrix(plane);
        let model = scene.teapot.model(time);
        let reflected_model = reflection * model;

        // Keep what lies behind the mirror: the negative side of its front-facing plane.
        let clip_plane_eye = mirror::transform_plane(view, -plane);
        let reflected_teapot_oblique =
            mirror::oblique_projection(projection, clip_plane_eye).map(|oblique| DrawTransform {
                clip_from_model: oblique * view * reflected_model,
                world_from_model: reflected_model,
            });

        let shading = |light_position: Vec3| ShadingUniforms::new(scene, light_position);
        FrameState {
            stage,
            teapot: DrawTransform {
                clip_from_model: view_projection * model,
                world_from_model: model,
            },
            reflected_teapot: DrawTransform {
                clip_from_model: view_projection * reflected_model,
                world_from_model: reflected_model,
            },
            reflected_teapot_oblique,
            ground: DrawTransform {
                clip_from_model: view_projection * scene.reflector.model(),
                world_from_model: scene.reflector.model(),
            },
            real_shading: shading(scene.light.position),
            mirrored_shading: shading(reflection.transform_point3(scene.light.position)),
            clear_color: scene.clear_color,
            reflection: true,
        }
    }

    /// The same frame without the reflected teapot.
    pub fn without_reflection(mut self) -> FrameState {
        self.reflection = false;
        self
    }

    /// The reflected teapot's draw for this stage, if any.
    pub fn reflected_draw(&self) -> Option<DrawTransform> {
        if !self.reflection {
            return None;
        }
        match self.stage {
            Stage::Oblique => self.reflected_teapot_oblique,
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
        let light = frame.mirrored_shading.light_position;
        assert!((light[1] + 4.0).abs() < 1e-6, "{light:?}");
        assert!(frame.reflected_teapot_oblique.is_some());
    }
}
