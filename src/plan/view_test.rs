//! What a view can show of an object, as data: the transform that carries the object into the
//! view's world, the planes its bounding sphere must not lie wholly outside (the frustum the
//! view is drawn with, and the portal of the mirror it is seen through), and the plane a clipped
//! reflection keeps the front of. The CPU evaluates it in f64 here; the GPU culling pass
//! (`shaders/cull.comp`, `--cull gpu`) evaluates the same test in f32, with slack, from
//! [`crate::gpu_data::CullTest`].

use glam::DMat4;

use crate::culling::{self, Plane};
use crate::gpu_data::CullTest;
use crate::view_lod::LodRule;

pub use crate::gpu_data::CULL_PLANES as MAX_PLANES;

/// One view's conservative visibility test of an object.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewTest {
    /// Applied to the object's world-space bounding sphere: the identity in the real world, the
    /// reflections of the view's path through mirrors otherwise.
    pub transform: DMat4,
    /// The sphere, carried by `transform`, must not lie wholly outside any of these.
    pub planes: Vec<Plane>,
    /// Stage 4 clips the mirror world at the mirror's plane (real world, before `transform`):
    /// the object's box must reach its front side.
    pub clip: Option<Plane>,
    /// Where the GPU picks the view's levels (`--lod auto` with `--cull gpu`): the rule.
    pub lod: Option<LodRule>,
}

impl ViewTest {
    /// The real world's test: the view frustum alone.
    pub fn real(frustum: &[Plane; 6]) -> ViewTest {
        ViewTest {
            transform: DMat4::IDENTITY,
            planes: frustum.to_vec(),
            clip: None,
            lod: None,
        }
    }

    /// A reflected view's: `frustum` (the one it is drawn with), then the portal, where the view
    /// is masked to its mirror.
    pub fn through(
        transform: DMat4,
        frustum: &[Plane; 6],
        portal: Option<&[Plane; 4]>,
        clip: Option<Plane>,
    ) -> ViewTest {
        let mut planes = frustum.to_vec();
        planes.extend(portal.into_iter().flatten());
        ViewTest {
            transform,
            planes,
            clip,
            lod: None,
        }
    }

    /// Whether the view can show an object of `model` (eye-relative) whose mesh has `mesh`'s
    /// bounds; conservative.
    pub fn keeps(&self, model: DMat4, mesh: &super::MeshInfo) -> bool {
        let sphere = mesh.bounds.transformed(model).transformed(self.transform);
        !culling::outside_any(&self.planes, &sphere)
            && self
                .clip
                .is_none_or(|plane| mesh.extent.max_distance(model, plane) > 0.0)
    }

    /// The largest stretch of the transform's 3×3 part, as the sphere's transform bounds it.
    pub fn stretch(&self) -> f64 {
        let unit = culling::Sphere {
            center: glam::DVec3::ZERO,
            radius: 1.0,
        };
        let m = DMat4::from_mat3(glam::DMat3::from_mat4(self.transform));
        unit.transformed(m).radius
    }
}

impl ViewTest {
    /// The test as the GPU's culling pass reads it, in f32.
    pub fn gpu(&self) -> CullTest {
        let mut planes = [[0.0, 0.0, 0.0, 1.0]; MAX_PLANES];
        for (dst, plane) in planes.iter_mut().zip(&self.planes) {
            *dst = plane.as_vec4().to_array();
        }
        CullTest {
            transform: self.transform.as_mat4().to_cols_array(),
            planes,
            clip_plane: self.clip.unwrap_or_default().as_vec4().to_array(),
            params: [
                self.stretch() as f32,
                self.clip.map_or(0.0, |_| 1.0),
                culling::SLACK as f32,
                0.0,
            ],
            lod_row_w: self.lod.map_or([0.0; 4], |l| l.row_w.as_vec4().to_array()),
            lod: self.lod.map_or([0.0; 4], |l| {
                let length = l.row_w.truncate().length();
                [l.row_y as f32, length as f32, l.budget as f32, 0.0]
            }),
        }
    }
}
