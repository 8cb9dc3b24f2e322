//! The reference's recursive frame: any number of mirrors, and rays that bounce between them up to
//! the frame's depth, the ground truth of `crate::plan::recursion`.
//!
//! A ray meets the nearest of the objects and the mirrors' rectangles:
//! - a mirror from the front: `alpha·texture + (1 − alpha)·L`, with `L` the ray reflected off it
//!   (scattered by the mirror's own glossy lobe where it is rough, `crate::gloss::scatter`, with
//!   the pixel sample's lobe sample turned by a fixed offset per level, so that each bounce is
//!   stratified on its own) while levels are left (the mirror it leaves is not met again at
//!   once), the clear colour once the depth is reached, as the rasterizer's last mirrors show it;
//! - a mirror from behind: its texture over the clear colour, hiding what lies beyond, seen
//!   directly or in a mirror (the rasterizer draws it first in each view, as the seed's frame
//!   draws its ground from below);
//! - an object: the seed's Blinn-Phong, lit by the light as the view through the mirrors sees it
//!   (the object point itself, lit in the real world, is the same: reflections are isometries).
//!
//! A reflected hit, of an object or of a mirror, counts only within the virtual camera's far
//! plane, as in the single mirror's frame.

use glam::{DMat4, DVec2, DVec3, DVec4, Vec4Swizzles};

use super::shading::{saturate, shade_object, Texture};
use super::{mirror_direction, off_the_mirror, rectangle_hit, FrameView, Sample};
use crate::frame::FrameState;
use crate::fresnel;
use crate::gloss;

/// One mirror as the tracer sees it, eye-relative.
pub(super) struct TracedMirror {
    plane: DVec4,
    reflection: DMat4,
    /// World → the unit quad's (u, 0, v).
    quad_from_world: DMat4,
    alpha: f64,
    fresnel: bool,
    texture: usize,
    /// The glossy lobe's σθ in radians; 0 for a sharp mirror.
    lobe_angle: f64,
}

impl TracedMirror {
    pub(super) fn of_frame(frame: &FrameState) -> Vec<TracedMirror> {
        frame
            .mirrors
            .iter()
            .map(|m| TracedMirror {
                plane: m.plane,
                reflection: m.reflection,
                quad_from_world: m.ground.model().as_dmat4().inverse(),
                alpha: m.alpha as f64,
                fresnel: m.fresnel,
                texture: m.texture as usize,
                lobe_angle: m.lobe_angle as f64,
            })
            .collect()
    }
}

/// How a ray of the recursive frame got where it is: its level (0: the camera's), the
/// reflections it has taken (for the virtual camera's far plane), the mirror it leaves, and the
/// lobe sample its next rough bounce scatters by.
#[derive(Clone, Copy)]
struct Path {
    level: u32,
    transform: DMat4,
    through: Option<usize>,
    lobe: (f64, f64),
}

impl Path {
    /// The lobe sample of the next bounce: this one turned by the plastic number's fractions
    /// (a Cranley–Patterson rotation keeps each bounce's samples stratified over the pixel).
    fn next_lobe(&self) -> (f64, f64) {
        let turn = |u: f64, by: f64| (u + by).fract();
        (
            turn(self.lobe.0, 0.754_877_666),
            turn(self.lobe.1, 0.569_840_291),
        )
    }
}

/// Where a ray meets a mirror.
struct MirrorHit {
    index: usize,
    t: f64,
    point: DVec3,
    uv: DVec2,
    front: bool,
}

/// What a traced path met, for the coverage classes: what the camera's ray met first, and
/// whether an object was seen through a mirror.
#[derive(Default)]
struct Met {
    object: bool,
    mirror: bool,
    reflection: bool,
}

impl FrameView<'_> {
    /// The sample through `ndc` in the recursive frame; `lobe` the uniform sample its rough
    /// bounces scatter by.
    pub(super) fn trace_mirrors(&self, ndc: DVec2, lobe: (f64, f64)) -> Sample {
        let (direction, t_near, t_far) = self.primary(ndc);
        let mut met = Met::default();
        let path = Path {
            level: 0,
            transform: DMat4::IDENTITY,
            through: None,
            lobe,
        };
        let colour = self.radiance(DVec3::ZERO, direction, (t_near, t_far), path, &mut met);
        Sample {
            colour,
            object: met.object,
            ground: met.mirror,
            reflection: met.reflection,
        }
    }

    /// The nearest mirror along a ray within `(t_min, t_max)`, from the front or from behind,
    /// other than `skip`.
    fn nearest_mirror(
        &self,
        origin: DVec3,
        direction: DVec3,
        (t_min, t_max): (f64, f64),
        skip: Option<usize>,
    ) -> Option<MirrorHit> {
        let mut nearest: Option<MirrorHit> = None;
        for (index, m) in self.mirrors.iter().enumerate() {
            let facing = m.plane.xyz().dot(direction);
            if Some(index) == skip || facing == 0.0 {
                continue;
            }
            let limit = nearest.as_ref().map_or(t_max, |n| n.t);
            let ray = (origin, direction, t_min, limit);
            if let Some((t, point, uv, front)) = rectangle_hit(m.plane, &m.quad_from_world, ray) {
                nearest = Some(MirrorHit {
                    index,
                    t,
                    point,
                    uv,
                    front,
                });
            }
        }
        nearest
    }

    /// The colour a ray along `direction` from `origin` within `(t_min, t_max)` brings back,
    /// `path` how it got there.
    fn radiance(
        &self,
        origin: DVec3,
        direction: DVec3,
        (t_min, t_max): (f64, f64),
        path: Path,
        met: &mut Met,
    ) -> DVec3 {
        let Path {
            level,
            transform,
            through,
            ..
        } = path;
        let object = self
            .instances
            .closest(self.meshes, origin, direction, t_min, t_max)
            .filter(|hit| {
                level == 0
                    || (self.reflect_objects && self.within_far_plane(transform, hit.position))
            });
        let t_object = object.map_or(t_max, |o| o.t);
        // Beyond a virtual camera's far plane nothing is drawn, mirrors as objects: the
        // rasterizer's view clips both there.
        let mirror = self
            .nearest_mirror(origin, direction, (t_min, t_object), through)
            .filter(|hit| level == 0 || self.within_far_plane(transform, hit.point));
        if level == 0 {
            met.mirror = mirror.is_some();
            met.object = mirror.is_none() && object.is_some();
        }
        if let Some(hit) = mirror {
            let m = &self.mirrors[hit.index];
            let beyond = if !hit.front {
                self.clear
            } else if level < self.depth {
                let n = m.plane.xyz();
                let leaving =
                    gloss::scatter(mirror_direction(n, direction), n, m.lobe_angle, path.lobe);
                let next = Path {
                    level: level + 1,
                    transform: transform * m.reflection,
                    through: Some(hit.index),
                    lobe: path.next_lobe(),
                };
                let range = (off_the_mirror(hit.point), f64::INFINITY);
                self.radiance(hit.point, leaving, range, next, met)
            } else {
                self.clear
            };
            let texture: &Texture = &self.textures[m.texture];
            let alpha = fresnel::ground_alpha(m.alpha, m.fresnel, m.plane.xyz().dot(direction));
            return saturate(alpha * texture.sample(hit.uv.x, hit.uv.y) + (1.0 - alpha) * beyond);
        }
        match object {
            Some(hit) => {
                met.reflection |= level > 0;
                saturate(shade_object(
                    &hit,
                    self.instances.get(hit.instance),
                    &self.light,
                    -direction,
                ))
            }
            None => self.clear,
        }
    }
}
