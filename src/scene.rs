//! The scene, independent of any graphics API: camera, point light, the reflector, and objects
//! (a mesh, a transform, a Blinn-Phong material, optionally the seed's jump). The seed's scene is
//! the default; `crate::frame::FrameState` turns a scene at a time into what renderers draw.

use std::path::PathBuf;

use glam::{DMat4, DVec3, DVec4, Mat4, Vec3};

use crate::mirror;
use crate::object::rotation_of;
pub use crate::object::{Jump, Material, Object};
pub use crate::scene_objects::Objects;

/// Cornflower blue, the seed's clear colour.
pub const CLEAR_COLOR: [f32; 4] = [0.3921, 0.5843, 0.9294, 1.0];

/// Positions in the scene are f64 (the camera's, the light's, the mirrors' origins and the
/// objects'): a scene may lie anywhere within 10⁷ of the origin, where f32 would round them by up
/// to half a unit, and every frame is composed around the eye from them (`crate::frame`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    pub look_at: DVec3,
    pub up: Vec3,
    pub fov_y_degrees: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// Vulkan clip space: depth 0..1, y down.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        mirror::vulkan_perspective(self.fov_y_degrees.to_radians(), aspect, self.near, self.far)
    }

    /// The view's rotation alone, for a world re-centred on the eye (`V · T(eye)`).
    pub fn rotation_f64(&self) -> DMat4 {
        DMat4::look_at_rh(DVec3::ZERO, self.look_at - self.eye, self.up.as_dvec3())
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
    pub position: DVec3,
    /// Le, the emitted radiance scale.
    pub emitted: f32,
    /// La, the ambient scale.
    pub ambient: f32,
}

/// How stage 4 composes the reflection.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ReflectionMethod {
    /// The seed's: the reflected objects into the frame where the stencil mask is, then the
    /// ground blended over them.
    #[default]
    Stencil,
    /// The engines': the reflected objects into a texture of their own, which the ground samples
    /// where each of its fragments is on screen.
    Texture,
}

/// The ground quad, which is the mirror: a parallelogram `origin + u·u_edge + v·v_edge` with
/// `u, v ∈ [0, 1]` as texture coordinates. Its reflecting side is the one `u_edge × v_edge`
/// points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflector {
    pub origin: DVec3,
    pub u_edge: Vec3,
    pub v_edge: Vec3,
    /// Ground alpha: the weight of the texture over the reflection (with `fresnel`, at normal
    /// incidence).
    pub alpha: f32,
    /// The reflection's weight follows Schlick's Fresnel approximation with `F0 = 1 − alpha`
    /// (`crate::fresnel`), growing toward glancing angles.
    pub fresnel: bool,
    /// Roughness in [0, 1] (`crate::gloss`): 0 a perfect mirror, more a wider glossy lobe.
    /// Rasterized by the texture method only.
    pub roughness: f32,
    /// How stage 4 draws this mirror's reflection; `None`: the frame's (`--method`).
    pub method: Option<ReflectionMethod>,
    /// The texture method's target scale for this mirror; `None`: the frame's
    /// (`--reflection-scale`).
    pub reflection_scale: Option<f32>,
}

impl Reflector {
    /// The unit front normal, `u_edge × v_edge` normalized in f64.
    pub fn normal(&self) -> DVec3 {
        self.u_edge
            .as_dvec3()
            .cross(self.v_edge.as_dvec3())
            .normalize()
    }

    /// The mirror plane `(n, d)`, `n` the unit front normal, in a world whose origin is
    /// `centre` (the eye, for a frame): computed from `origin − centre` in f64, so that it is
    /// as exact far from the origin as near it.
    pub fn plane_around(&self, centre: DVec3) -> DVec4 {
        mirror::f64::plane_from_point_normal(self.origin - centre, self.normal())
    }

    /// The mirror plane `(n, d)` in the scene's world.
    pub fn plane(&self) -> DVec4 {
        self.plane_around(DVec3::ZERO)
    }

    /// Maps the unit quad (u, 0, v) onto the reflector: columns `u_edge`, the unit normal,
    /// `v_edge` and `origin`.
    pub fn model(&self) -> DMat4 {
        DMat4::from_cols(
            self.u_edge.as_dvec3().extend(0.0),
            self.normal().extend(0.0),
            self.v_edge.as_dvec3().extend(0.0),
            self.origin.extend(1.0),
        )
    }

    /// Corners in the order (0,0), (1,0), (1,1), (0,1) of texture space.
    pub fn corners(&self) -> [DVec3; 4] {
        let (u, v) = (self.u_edge.as_dvec3(), self.v_edge.as_dvec3());
        [
            self.origin,
            self.origin + u,
            self.origin + u + v,
            self.origin + v,
        ]
    }
}

impl Reflector {
    /// A `width × height` mirror centred on `centre`, turned by `rotation_degrees` (about x,
    /// then y, then z, as objects are: `R = Rz·Ry·Rx`) from the unturned one, which stands in
    /// the xy plane facing +z with its u edge along +x and its v edge along +y. The seed's floor
    /// is the unturned mirror turned by −90° about x.
    pub fn placed(centre: DVec3, rotation_degrees: Vec3, size: [f32; 2]) -> Reflector {
        let rotation = glam::DMat3::from_mat4(rotation_of(rotation_degrees.as_dvec3()));
        let u_edge = (rotation * DVec3::X * size[0] as f64).as_vec3();
        let v_edge = (rotation * DVec3::Y * size[1] as f64).as_vec3();
        Reflector {
            origin: centre - 0.5 * (u_edge + v_edge).as_dvec3(),
            u_edge,
            v_edge,
            ..Scene::default().reflector
        }
    }

    pub fn centre(&self) -> DVec3 {
        self.origin + 0.5 * (self.u_edge + self.v_edge).as_dvec3()
    }
}

/// A mirror after the scene's first (its `reflector`), with its own texture.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    pub reflector: Reflector,
    /// `None` is `assets/ground.png`.
    pub texture: Option<PathBuf>,
}

/// Where a mesh of the scene comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSource {
    /// The project's Utah teapot, `assets/teapot.obj`.
    Teapot,
    /// An OBJ file; with `fit`, scaled and moved so that its bounds sit where the teapot's do.
    File { path: PathBuf, fit: bool },
}

/// The seed's scene and, in general, any scene of objects among any number of mirrors.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub light: PointLight,
    /// The first mirror (the seed's ground).
    pub reflector: Reflector,
    /// The first mirror's texture; `None` is `assets/ground.png`.
    pub ground_texture: Option<PathBuf>,
    /// Any further mirrors. With more than one mirror, or a recursion depth above 1, stage 4
    /// draws the recursive stencil frame (`crate::plan::recursion`).
    pub more_mirrors: Vec<Mirror>,
    /// Each mesh is loaded once and shared by the objects that name it.
    pub meshes: Vec<MeshSource>,
    /// Shared between clones of the scene until one changes them (`crate::scene_objects`).
    pub objects: Objects,
    pub clear_color: [f32; 4],
}

/// How far from the origin a position may lie: far past any scene's size (10⁷ is tested), and
/// near enough that f64 still resolves 10⁻⁷ there and no difference of positions overflows.
pub const MAX_COORDINATE: f64 = 1e9;

/// The most mirrors a scene holds: each draws its own stencil region, and every level of the
/// recursion visits each one.
pub const MAX_MIRRORS: usize = 16;

/// The most objects `--teapots` generates.
pub const MAX_TEAPOTS: usize = 100_000;

impl Scene {
    /// The seed's scene with its one teapot replaced by `count` teapots on a square grid over
    /// the reflector, each jumping with its own phase (golden-ratio steps, so no two neighbours
    /// move together) and scaled down to fit its cell once the grid is finer than the seed's
    /// teapot. The jump keeps the seed's proportions: fully under the floor at its lowest.
    pub fn teapots(count: usize) -> Scene {
        let mut scene = Scene::default();
        let side = (count as f64).sqrt().ceil().max(1.0) as usize;
        let reflector = scene.reflector;
        let cell = reflector.u_edge.length().min(reflector.v_edge.length()) / side as f32;
        // The seed's teapot is about 1.6 wide at scale 0.25.
        let scale = 0.25 * (cell / 1.8).min(1.0);
        let floor = reflector.origin.y as f32;
        let golden = 0.618_034_f32;
        scene.objects = (0..count)
            .map(|i| {
                let (u, v) = ((i % side) as f32 + 0.5, (i / side) as f32 + 0.5);
                let base = reflector.origin
                    + (reflector.u_edge * (u / side as f32)).as_dvec3()
                    + (reflector.v_edge * (v / side as f32)).as_dvec3();
                let mut object = Object::seed_teapot();
                object.position = DVec3::new(base.x, 0.0, base.z);
                object.scale = Vec3::splat(scale);
                object.jump = Some(Jump {
                    base_y: floor - 0.8 * scale / 0.25,
                    amplitude: 1.8 * scale / 0.25,
                    phase: (i as f32 * golden).fract() * std::f32::consts::PI,
                    enabled: true,
                });
                object
            })
            .collect();
        scene
    }

    /// How many mirrors the scene has (at least one: the reflector).
    pub fn mirror_count(&self) -> usize {
        1 + self.more_mirrors.len()
    }

    /// Mirror `index`: 0 the reflector, then the further mirrors in order.
    pub fn mirror(&self, index: usize) -> &Reflector {
        match index {
            0 => &self.reflector,
            i => &self.more_mirrors[i - 1].reflector,
        }
    }

    pub fn mirror_mut(&mut self, index: usize) -> &mut Reflector {
        match index {
            0 => &mut self.reflector,
            i => &mut self.more_mirrors[i - 1].reflector,
        }
    }

    /// Every mirror in order, with its texture (`None`: the project's ground texture).
    pub fn mirrors(&self) -> impl Iterator<Item = (&Reflector, Option<&PathBuf>)> {
        std::iter::once((&self.reflector, self.ground_texture.as_ref())).chain(
            self.more_mirrors
                .iter()
                .map(|m| (&m.reflector, m.texture.as_ref())),
        )
    }

    /// The distinct textures of the mirrors, in the order they first appear (`None`: the
    /// project's), and each mirror's index into them: a texture shared by mirrors is loaded once.
    pub fn mirror_textures(&self) -> (Vec<Option<&PathBuf>>, Vec<u32>) {
        let mut distinct: Vec<Option<&PathBuf>> = Vec::new();
        let indices = self
            .mirrors()
            .map(
                |(_, texture)| match distinct.iter().position(|&t| t == texture) {
                    Some(i) => i as u32,
                    None => {
                        distinct.push(texture);
                        distinct.len() as u32 - 1
                    }
                },
            )
            .collect();
        (distinct, indices)
    }

    /// Whether any object jumps.
    pub fn jumping(&self) -> bool {
        self.objects
            .iter()
            .any(|o| o.jump.is_some_and(|j| j.enabled))
    }

    /// Every object's jump on or off (the window's Space).
    pub fn set_jumps(&mut self, enabled: bool) {
        for jump in self.objects.iter_mut().filter_map(|o| o.jump.as_mut()) {
            jump.enabled = enabled;
        }
    }

    /// Moves everything (camera, light, reflector, objects) by `offset`.
    pub fn translate(&mut self, offset: DVec3) {
        self.camera.eye += offset;
        self.camera.look_at += offset;
        self.light.position += offset;
        self.reflector.origin += offset;
        for mirror in &mut self.more_mirrors {
            mirror.reflector.origin += offset;
        }
        for object in &mut self.objects {
            object.position += offset;
        }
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

impl Default for Scene {
    /// The seed's scene (`REFERENCE.md`).
    fn default() -> Self {
        Scene {
            camera: Camera {
                eye: DVec3::new(0.0, 0.0, 1.0),
                look_at: DVec3::new(0.0, 0.0, -3.0),
                up: Vec3::Y,
                fov_y_degrees: 65.0,
                near: 0.1,
                far: 50.0,
            },
            light: PointLight {
                position: DVec3::new(2.0, 2.0, -2.0),
                emitted: 2.0,
                ambient: 0.2,
            },
            reflector: Reflector {
                origin: DVec3::new(-2.0, -1.0, -1.0),
                u_edge: Vec3::new(4.0, 0.0, 0.0),
                v_edge: Vec3::new(0.0, 0.0, -4.0),
                alpha: 0.5,
                fresnel: false,
                roughness: 0.0,
                method: None,
                reflection_scale: None,
            },
            ground_texture: None,
            more_mirrors: Vec::new(),
            meshes: vec![MeshSource::Teapot],
            objects: vec![Object::seed_teapot()].into(),
            clear_color: CLEAR_COLOR,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_seeds() {
        let scene = Scene::default();
        assert_eq!(scene.reflector.plane(), DVec4::new(0.0, 1.0, 0.0, 1.0));
        let corners = scene.reflector.corners();
        assert_eq!(corners[2], DVec3::new(2.0, -1.0, -5.0));
        let jump = scene.objects[0].jump.unwrap();
        assert!((jump.height(0.0) + 1.8).abs() < 1e-6);
        assert!(jump.height(std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn stage_numbers_round_trip() {
        for stage in Stage::ALL {
            assert_eq!(Stage::from_number(stage.number()), Some(stage));
        }
        assert_eq!(Stage::from_number(0), None);
        assert_eq!(Stage::from_number(5), None);
    }
}
