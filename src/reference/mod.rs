//! The reference renderer: a CPU ray tracer of the scene model that the four rasterized
//! techniques approximate, the ground truth that `compare --against reference` and
//! `bench` measure every setting's error against.
//!
//! What it computes, per sample of a stratified n × n grid in each pixel (box filter, as MSAA's
//! resolve):
//! - a primary ray from the eye through the sample, between the near and the far plane;
//! - the nearest of the objects (the teapot as its exact Bezier surface: triangles of
//!   [`DEFAULT_LEVEL`] found through a BVH, normals from the patches; other meshes as given) and
//!   the ground rectangle;
//! - an object: the seed's Blinn-Phong, clamped as an 8-bit target clamps;
//! - the ground: `alpha·texture + (1 − alpha)·mirror` (alpha Fresnel-weighted per ray with
//!   `--fresnel`, `crate::fresnel`), the texture bilinear at the hit, and the
//!   mirror one bounce off the plane onto the objects (ideal, or for a rough mirror scattered
//!   by the glossy lobe, `crate::gloss::scatter`, one stratified lobe sample per pixel sample;
//!   the clear colour where it meets none, or where the camera is behind the mirror). What lies beyond the ground stays hidden,
//!   as the composition pass's depth test hides it.
//!
//! No shadows, no interreflection between objects, no light through the ground: the rasterizer
//! has none of them, and the reference measures its approximations (tessellation, sampling,
//! texture filtering, depth precision), not a different scene.

pub mod geometry;
mod mirrors;
pub mod sampling;
pub mod shading;

use glam::{DMat4, DVec2, DVec3, DVec4, Vec4Swizzles};
use image::RgbaImage;
use rayon::prelude::*;

use crate::accuracy::Coverage;
use crate::assets::SceneAssets;
use crate::frame::FrameState;
use crate::fresnel;
use crate::gloss;
use crate::scene::{MeshSource, Scene};
use crate::{Error, Result};
use geometry::{Instances, MeshBvh};
use shading::{saturate, shade_object, Light, Texture};

/// Samples per pixel by default: 8 × 8 strata.
pub const DEFAULT_SPP: u32 = 64;
/// The teapot's tessellation for the search: far finer than any rasterized level (the bench's
/// finest is 32), and fine enough that doubling it changes no pixel visibly (docs/speed-vs-error.md).
pub const DEFAULT_LEVEL: u32 = 64;
/// The largest sample count a pixel takes (64 × 64 strata).
pub const MAX_SPP: u32 = 4096;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReferenceOptions {
    /// Samples per pixel, a square (stratified n × n).
    pub spp: u32,
    /// The jitter's seed: the same seed gives the same image.
    pub seed: u64,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        ReferenceOptions {
            spp: DEFAULT_SPP,
            seed: 0,
        }
    }
}

/// A traced frame: the image (8-bit, as the rasterizer's target) and each pixel's coverage by
/// the four classes of surface.
pub struct ReferenceImage {
    pub image: RgbaImage,
    pub coverage: Vec<Coverage>,
}

/// The scene's meshes behind their BVHs, built once and traced in any frame.
pub struct ReferenceScene {
    meshes: Vec<MeshBvh>,
    /// The mirrors' distinct textures; the first is the ground's.
    textures: Vec<Texture>,
    teapot_level: u32,
}

impl ReferenceScene {
    /// The meshes of `scene` (loaded as `assets`): the teapot from its patches at `teapot_level`,
    /// every other mesh as loaded.
    pub fn new(scene: &Scene, assets: &SceneAssets, teapot_level: u32) -> Result<ReferenceScene> {
        if teapot_level < 1 {
            return Err(Error::InvalidArgument(
                "the reference's teapot level must be at least 1".into(),
            ));
        }
        let meshes = scene
            .meshes
            .iter()
            .zip(&assets.meshes)
            .map(|(source, mesh)| match source {
                MeshSource::Teapot => MeshBvh::teapot(teapot_level),
                MeshSource::File { .. } => MeshBvh::from_mesh(mesh),
            })
            .collect();
        Ok(ReferenceScene {
            meshes,
            textures: assets.textures.iter().map(Texture::new).collect(),
            teapot_level,
        })
    }

    pub fn teapot_level(&self) -> u32 {
        self.teapot_level
    }

    /// Triangles searched, over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(MeshBvh::triangle_count).sum()
    }

    /// Traces `frame` at `width × height`, in parallel over rows.
    pub fn render(
        &self,
        frame: &FrameState,
        width: u32,
        height: u32,
        options: &ReferenceOptions,
    ) -> Result<ReferenceImage> {
        let n = sampling::strata(options.spp)
            .filter(|_| options.spp <= MAX_SPP)
            .ok_or_else(|| {
                Error::InvalidArgument(format!(
                    "--spp must be a square from 1 to {MAX_SPP} (n × n strata), got {}",
                    options.spp
                ))
            })?;
        if width == 0 || height == 0 {
            return Err(Error::InvalidArgument("the image must not be empty".into()));
        }
        let view = FrameView::new(self, frame);
        let row_len = width as usize;
        let mut pixels = vec![0u8; row_len * height as usize * 4];
        let mut coverage = vec![Coverage::default(); row_len * height as usize];
        let samples = (n * n) as f64;
        pixels
            .par_chunks_mut(row_len * 4)
            .zip(coverage.par_chunks_mut(row_len))
            .enumerate()
            .for_each(|(y, (row, row_coverage))| {
                for x in 0..width as usize {
                    let mut colour = DVec3::ZERO;
                    let mut cover = [0u32; 3];
                    for k in 0..n * n {
                        let (dx, dy) = sampling::offset(options.seed, x as u32, y as u32, k, n);
                        let lobe = sampling::lobe(options.seed, x as u32, y as u32, k, n);
                        let ndc = DVec2::new(
                            2.0 * (x as f64 + dx) / width as f64 - 1.0,
                            2.0 * (y as f64 + dy) / height as f64 - 1.0,
                        );
                        let sample = view.trace(ndc, lobe);
                        colour += sample.colour;
                        cover[0] += sample.object as u32;
                        cover[1] += sample.reflection as u32;
                        cover[2] += sample.ground as u32;
                    }
                    let c = colour / samples;
                    let to_byte = |v: f64| (v * 255.0).round().clamp(0.0, 255.0) as u8;
                    row[x * 4..x * 4 + 4].copy_from_slice(&[
                        to_byte(c.x),
                        to_byte(c.y),
                        to_byte(c.z),
                        255,
                    ]);
                    row_coverage[x] = Coverage {
                        object: (cover[0] as f64 / samples) as f32,
                        reflection: (cover[1] as f64 / samples) as f32,
                        ground: (cover[2] as f64 / samples) as f32,
                    };
                }
            });
        let image =
            RgbaImage::from_raw(width, height, pixels).expect("the buffer has the image's size");
        Ok(ReferenceImage { image, coverage })
    }

    /// Where the reference's primary rays through normalized device coordinates `ndcs` end: for
    /// tests that check the tracer against the reflection matrix. The frame is placed once.
    pub fn trace_points(&self, frame: &FrameState, ndcs: &[DVec2]) -> Vec<TracedPoint> {
        let view = FrameView::new(self, frame);
        ndcs.iter().map(|&ndc| view.trace_point(ndc)).collect()
    }
}

/// Where a primary ray ended: on an object, or on the ground with the mirror's bounce.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TracedPoint {
    Nothing,
    Object(DVec3),
    /// The ground point, and the object point its reflected ray reaches (if any).
    Ground(DVec3, Option<DVec3>),
}

/// One sample's colour and what it hit.
struct Sample {
    colour: DVec3,
    object: bool,
    ground: bool,
    reflection: bool,
}

/// Where a ray meets the ground: `(t, point, (u, v), seen from the front)`.
type GroundHit = (f64, DVec3, DVec2, bool);

/// Where a ray `(origin, direction, t_min, t_max)` meets the rectangle of `plane` whose
/// `quad_from_world` maps it to the unit quad's (u, 0, v).
fn rectangle_hit(
    plane: DVec4,
    quad_from_world: &DMat4,
    (origin, direction, t_min, t_max): (DVec3, DVec3, f64, f64),
) -> Option<GroundHit> {
    let n = plane.xyz();
    let facing = n.dot(direction);
    if facing == 0.0 {
        return None;
    }
    let t = -(n.dot(origin) + plane.w) / facing;
    if !(t > t_min && t < t_max) {
        return None;
    }
    let p = origin + t * direction;
    let q = quad_from_world.transform_point3(p);
    ((0.0..=1.0).contains(&q.x) && (0.0..=1.0).contains(&q.z))
        .then(|| (t, p, DVec2::new(q.x, q.z), facing < 0.0))
}

/// `direction` reflected in a mirror of unit normal `n`.
fn mirror_direction(n: DVec3, direction: DVec3) -> DVec3 {
    (direction - 2.0 * n.dot(direction) * n).normalize()
}

/// Where a ray leaving a mirror at `point` starts: a hair off the plane, so that the mirror
/// itself is not met again.
fn off_the_mirror(point: DVec3) -> f64 {
    1e-9 * (1.0 + point.length())
}

/// One frame of a [`ReferenceScene`]: the objects placed, the camera's inverse, the ground.
struct FrameView<'a> {
    meshes: &'a [MeshBvh],
    texture: &'a Texture,
    textures: &'a [Texture],
    /// The recursive frame's mirrors and depth (`mirrors`); empty for the single mirror's.
    mirrors: Vec<mirrors::TracedMirror>,
    depth: u32,
    /// The frame draws reflected objects (a frame without them still shows its mirrors).
    reflect_objects: bool,
    instances: Instances,
    world_from_clip: DMat4,
    clip_from_world: DMat4,
    reflection: DMat4,
    /// `(n, d)`, the unit front normal, eye-relative.
    plane: DVec4,
    ground_from_world: DMat4,
    light: Light,
    alpha: f64,
    /// Fresnel-weighted blending (`crate::fresnel`).
    fresnel: bool,
    /// The glossy lobe's σθ in radians (`crate::gloss`); 0 for a perfect mirror.
    lobe_angle: f64,
    clear: DVec3,
    /// The mirror shows the reflection: the camera in front of it and the frame reflecting.
    reflects: bool,
}

impl<'a> FrameView<'a> {
    fn new(scene: &'a ReferenceScene, frame: &FrameState) -> FrameView<'a> {
        let light = frame.real.light_position;
        FrameView {
            meshes: &scene.meshes,
            texture: &scene.textures[0],
            textures: &scene.textures,
            mirrors: if frame.recursive() {
                mirrors::TracedMirror::of_frame(frame)
            } else {
                Vec::new()
            },
            depth: frame.depth,
            reflect_objects: frame.reflection,
            instances: Instances::new(frame.objects(), &frame.object_meshes, &scene.meshes),
            world_from_clip: frame.clip_from_world.inverse(),
            clip_from_world: frame.clip_from_world,
            reflection: frame.mirrors[0].reflection,
            plane: frame.mirrors[0].plane,
            ground_from_world: frame.mirrors[0].ground.model().as_dmat4().inverse(),
            light: Light {
                position: DVec3::new(light[0] as f64, light[1] as f64, light[2] as f64),
                emitted: frame.real.light_emitted as f64,
                ambient: frame.real.light_ambient as f64,
            },
            alpha: frame.real.mirror_alpha as f64,
            fresnel: frame.real.fresnel != 0,
            lobe_angle: frame.real.lobe_angle as f64,
            clear: DVec3::new(
                frame.clear_color[0] as f64,
                frame.clear_color[1] as f64,
                frame.clear_color[2] as f64,
            ),
            reflects: frame.reflection && frame.mirror_in_front,
        }
    }

    /// The primary ray through `ndc`: a unit direction from the eye (the origin) and the
    /// parameters where it crosses the near and the far plane.
    fn primary(&self, ndc: DVec2) -> (DVec3, f64, f64) {
        let unproject = |z: f64| {
            let p = self.world_from_clip * DVec4::new(ndc.x, ndc.y, z, 1.0);
            p.xyz() / p.w
        };
        let (near, far) = (unproject(0.0), unproject(1.0));
        let direction = near.normalize();
        (direction, near.length(), far.dot(direction))
    }

    /// The ground rectangle along a ray: `(t, point, (u, v), seen from the front)`.
    fn ground(&self, origin: DVec3, direction: DVec3, t_min: f64, t_max: f64) -> Option<GroundHit> {
        let ray = (origin, direction, t_min, t_max);
        rectangle_hit(self.plane, &self.ground_from_world, ray)
    }

    /// The direction a ray along `direction` leaves the mirror in: the mirror direction,
    /// scattered by a rough mirror's lobe at the uniform sample `lobe` ([`gloss::scatter`]).
    fn leave(&self, direction: DVec3, lobe: (f64, f64)) -> DVec3 {
        let n = self.plane.xyz();
        gloss::scatter(mirror_direction(n, direction), n, self.lobe_angle, lobe)
    }

    /// The object a ray leaving the mirror at `point` along `leaving` reaches, within the
    /// virtual camera's far plane.
    fn bounce(&self, point: DVec3, leaving: DVec3) -> Option<geometry::ObjectHit> {
        let hit = self.instances.closest(
            self.meshes,
            point,
            leaving,
            off_the_mirror(point),
            f64::INFINITY,
        )?;
        // The virtual camera sees the hit where the real one sees its mirror image.
        self.within_far_plane(self.reflection, hit.position)
            .then_some(hit)
    }

    /// Whether a point of the real world, seen through the reflections `transform`, lies within
    /// the (virtual) camera's far plane.
    fn within_far_plane(&self, transform: DMat4, point: DVec3) -> bool {
        let clip = self.clip_from_world * transform.transform_point3(point).extend(1.0);
        clip.z <= clip.w
    }

    /// The primary ray through `ndc`: its direction, the nearest object, and the ground where
    /// that is nearer.
    fn first_hits(&self, ndc: DVec2) -> (DVec3, Option<geometry::ObjectHit>, Option<GroundHit>) {
        let (direction, t_near, t_far) = self.primary(ndc);
        let object = self
            .instances
            .closest(self.meshes, DVec3::ZERO, direction, t_near, t_far);
        let t_object = object.map_or(t_far, |o| o.t);
        let ground = self.ground(DVec3::ZERO, direction, t_near, t_object);
        (direction, object, ground)
    }

    /// The sample through `ndc`; `lobe` is the uniform sample a rough mirror scatters by.
    fn trace(&self, ndc: DVec2, lobe: (f64, f64)) -> Sample {
        if !self.mirrors.is_empty() {
            return self.trace_mirrors(ndc, lobe);
        }
        let (direction, object, ground) = self.first_hits(ndc);
        if let Some((_, point, uv, front)) = ground {
            let mut reflection = false;
            let mirror = if self.reflects && front {
                let leaving = self.leave(direction, lobe);
                match self.bounce(point, leaving) {
                    Some(hit) => {
                        reflection = true;
                        let instance = self.instances.get(hit.instance);
                        saturate(shade_object(&hit, instance, &self.light, -leaving))
                    }
                    None => self.clear,
                }
            } else {
                self.clear
            };
            let texture = self.texture.sample(uv.x, uv.y);
            let alpha =
                fresnel::ground_alpha(self.alpha, self.fresnel, self.plane.xyz().dot(direction));
            return Sample {
                colour: saturate(alpha * texture + (1.0 - alpha) * mirror),
                object: false,
                ground: true,
                reflection,
            };
        }
        match object {
            Some(hit) => Sample {
                colour: saturate(shade_object(
                    &hit,
                    self.instances.get(hit.instance),
                    &self.light,
                    -direction,
                )),
                object: true,
                ground: false,
                reflection: false,
            },
            None => Sample {
                colour: self.clear,
                object: false,
                ground: false,
                reflection: false,
            },
        }
    }

    fn trace_point(&self, ndc: DVec2) -> TracedPoint {
        let (direction, object, ground) = self.first_hits(ndc);
        if let Some((_, point, _, front)) = ground {
            let bounce = (self.reflects && front)
                .then(|| self.bounce(point, self.leave(direction, (0.0, 0.0))))
                .flatten();
            return TracedPoint::Ground(point, bounce.map(|h| h.position));
        }
        object.map_or(TracedPoint::Nothing, |o| TracedPoint::Object(o.position))
    }
}
