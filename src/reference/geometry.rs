//! What the reference's rays hit: each mesh of the scene in its own frame behind a BVH (obvhs'
//! PLOC builder), and the scene's objects as instances of those meshes behind a BVH of their
//! world bounds.
//!
//! The BVHs are f32 (obvhs's), but only to order the search: every triangle is intersected in
//! f64, and the boxes are padded so that f32 rounding cannot lose a hit near a box's face.

use std::time::Duration;

use glam::{DMat3, DMat4, DVec2, DVec3};
use obvhs::aabb::Aabb;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::bvh2::Bvh2;
use obvhs::ray::{Ray, RayHit};
use obvhs::BvhBuildParams;

use crate::gpu_data::InstanceData;
use crate::teapot::{self, Mesh, Patch};

/// How a mesh's surface normal at a hit is found.
enum Normals {
    /// A triangle mesh as given: its vertex normals, interpolated (what the rasterizer does).
    Vertex(Vec<[DVec3; 3]>),
    /// The teapot's exact Bezier surface: each triangle remembers its patch and the patch
    /// parameters at its corners, and the normal is the patch's at the interpolated parameters.
    Patch {
        patches: Vec<Patch>,
        corners: Vec<(u16, [DVec2; 3])>,
    },
}

/// One mesh in its model frame.
pub struct MeshBvh {
    bvh: Bvh2,
    /// In the BVH's primitive order.
    triangles: Vec<[DVec3; 3]>,
    normals: Normals,
    bounds: (DVec3, DVec3),
}

/// Where a ray meets a mesh: its parameter and the barycentric weights of corners 1 and 2.
#[derive(Clone, Copy, Debug)]
pub struct MeshHit {
    pub t: f64,
    pub triangle: usize,
    pub b1: f64,
    pub b2: f64,
}

fn vec3a(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A box around points, widened by a relative and an absolute margin so that f32 rounding keeps
/// every point inside.
fn padded_aabb(points: &[DVec3]) -> Aabb {
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let pad = (hi - lo).max_element() * 1e-6 + lo.abs().max(hi.abs()).max_element() * 1e-6 + 1e-9;
    Aabb::new(
        vec3a(lo - DVec3::splat(pad)).into(),
        vec3a(hi + DVec3::splat(pad)).into(),
    )
}

/// Möller–Trumbore in f64, both faces: `(t, b1, b2)` with `t` in `(t_min, t_max)`.
fn intersect(
    [a, b, c]: &[DVec3; 3],
    origin: DVec3,
    direction: DVec3,
    t_min: f64,
    t_max: f64,
) -> Option<(f64, f64, f64)> {
    let e1 = *b - *a;
    let e2 = *c - *a;
    let p = direction.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - *a;
    let b1 = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let q = s.cross(e1);
    let b2 = direction.dot(q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some((t, b1, b2))
}

fn build(boxes: &[Aabb]) -> Bvh2 {
    build_bvh2(
        boxes,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    )
}

impl MeshBvh {
    /// A triangle mesh with its vertex normals.
    pub fn from_mesh(mesh: &Mesh) -> MeshBvh {
        let vertex = |i: u32| {
            let v = &mesh.vertices[i as usize];
            (
                DVec3::from(v.position.map(f64::from)),
                DVec3::from(v.normal.map(f64::from)),
            )
        };
        let mut triangles = Vec::with_capacity(mesh.indices.len() / 3);
        let mut normals = Vec::with_capacity(mesh.indices.len() / 3);
        for face in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [vertex(face[0]), vertex(face[1]), vertex(face[2])];
            triangles.push([a.0, b.0, c.0]);
            normals.push([a.1, b.1, c.1]);
        }
        MeshBvh::new(triangles, Normals::Vertex(normals))
    }

    /// The Utah teapot's Bezier patches (y-up, the frame of assets/teapot.obj), tessellated into
    /// `level × level` quads a patch for the search; normals come from the patches themselves.
    pub fn teapot(level: u32) -> MeshBvh {
        let patches: Vec<Patch> = teapot::patches().iter().map(Patch::y_up).collect();
        let mut triangles = Vec::new();
        let mut corners = Vec::new();
        for (index, st) in teapot::parametric_triangles(level) {
            let positions = st.map(|q| patches[index].evaluate(q.x, q.y).0);
            let area = (positions[1] - positions[0])
                .cross(positions[2] - positions[0])
                .length();
            if area > 1e-14 {
                triangles.push(positions);
                corners.push((index as u16, st));
            }
        }
        MeshBvh::new(triangles, Normals::Patch { patches, corners })
    }

    fn new(triangles: Vec<[DVec3; 3]>, normals: Normals) -> MeshBvh {
        let boxes: Vec<Aabb> = triangles.iter().map(|t| padded_aabb(t)).collect();
        let bvh = build(&boxes);
        // Reorder the triangles into the BVH's order, so a leaf's primitives are contiguous.
        let order = &bvh.primitive_indices;
        let triangles: Vec<[DVec3; 3]> = order.iter().map(|&i| triangles[i as usize]).collect();
        let normals = match normals {
            Normals::Vertex(n) => Normals::Vertex(order.iter().map(|&i| n[i as usize]).collect()),
            Normals::Patch { patches, corners } => Normals::Patch {
                patches,
                corners: order.iter().map(|&i| corners[i as usize]).collect(),
            },
        };
        let bounds = triangles.iter().flatten().fold(
            (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        MeshBvh {
            bvh,
            triangles,
            normals,
            bounds,
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The nearest hit with `t` in `(t_min, t_max)`; `direction` need not be unit length.
    pub fn closest(
        &self,
        origin: DVec3,
        direction: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<MeshHit> {
        let ray = Ray::new(
            vec3a(origin).into(),
            vec3a(direction).into(),
            t_min as f32,
            (t_max as f32).min(f32::MAX),
        );
        let mut best: Option<MeshHit> = None;
        let mut limit = t_max;
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(ray, &mut hit, |_, primitive| {
            match intersect(&self.triangles[primitive], origin, direction, t_min, limit) {
                Some((t, b1, b2)) => {
                    limit = t;
                    best = Some(MeshHit {
                        t,
                        triangle: primitive,
                        b1,
                        b2,
                    });
                    t as f32
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// The hit triangle's normal by its winding, `(b − a) × (c − a)` (model frame, unnormalised):
    /// the side a rasterizer's counter-clockwise front face looks toward.
    pub fn winding_normal(&self, hit: &MeshHit) -> DVec3 {
        let [a, b, c] = self.triangles[hit.triangle];
        (b - a).cross(c - a)
    }

    /// The position and the (unnormalised, model-frame) surface normal at a hit.
    pub fn surface(&self, hit: &MeshHit) -> (DVec3, DVec3) {
        let [a, b, c] = self.triangles[hit.triangle];
        let w0 = 1.0 - hit.b1 - hit.b2;
        let position = w0 * a + hit.b1 * b + hit.b2 * c;
        let normal = match &self.normals {
            Normals::Vertex(normals) => {
                let [na, nb, nc] = normals[hit.triangle];
                w0 * na + hit.b1 * nb + hit.b2 * nc
            }
            Normals::Patch { patches, corners } => {
                let (patch, [sa, sb, sc]) = corners[hit.triangle];
                let st = w0 * sa + hit.b1 * sb + hit.b2 * sc;
                patches[patch as usize].normal(st.x, st.y)
            }
        };
        (position, normal)
    }
}

/// One object of the frame: a mesh placed in the eye-relative world.
pub struct Instance {
    pub mesh: usize,
    world_from_model: DMat4,
    model_from_world: DMat4,
    normal_from_model: DMat3,
    pub base_color: DVec3,
    /// kd, ks, shininess.
    pub material: DVec3,
}

/// A hit on an object: the world position (eye-relative), the unit world normal, and whether
/// the ray met the side of the triangle its winding (counter-clockwise seen from that side) and
/// its normal point to.
#[derive(Clone, Copy, Debug)]
pub struct ObjectHit {
    pub t: f64,
    pub instance: usize,
    pub position: DVec3,
    pub normal: DVec3,
    pub front_facing: bool,
}

/// The objects of one frame.
pub struct Instances {
    instances: Vec<Instance>,
    bvh: Option<Bvh2>,
}

impl Instances {
    pub fn new(objects: &[InstanceData], object_meshes: &[u32], meshes: &[MeshBvh]) -> Instances {
        let instances: Vec<Instance> = objects
            .iter()
            .zip(object_meshes)
            .map(|(o, &mesh)| {
                let world_from_model = o.model().as_dmat4();
                Instance {
                    mesh: mesh as usize,
                    world_from_model,
                    model_from_world: world_from_model.inverse(),
                    normal_from_model: DMat3::from_mat4(world_from_model).inverse().transpose(),
                    base_color: glam::DVec4::from(o.base_color.map(f64::from)).truncate(),
                    material: DVec3::new(
                        o.material[0] as f64,
                        o.material[1] as f64,
                        o.material[2] as f64,
                    ),
                }
            })
            .collect();
        let boxes: Vec<Aabb> = instances
            .iter()
            .map(|i| {
                let (lo, hi) = meshes[i.mesh].bounds;
                let corners: Vec<DVec3> = (0..8)
                    .map(|k| {
                        let pick = |bit: usize, l: f64, h: f64| if k & bit == 0 { l } else { h };
                        i.world_from_model.transform_point3(DVec3::new(
                            pick(1, lo.x, hi.x),
                            pick(2, lo.y, hi.y),
                            pick(4, lo.z, hi.z),
                        ))
                    })
                    .collect();
                padded_aabb(&corners)
            })
            .collect();
        let bvh = (!boxes.is_empty()).then(|| build(&boxes));
        Instances { instances, bvh }
    }

    pub fn get(&self, index: usize) -> &Instance {
        &self.instances[index]
    }

    /// The nearest object hit along `origin + t·direction`, `t` in `(t_min, t_max)`.
    pub fn closest(
        &self,
        meshes: &[MeshBvh],
        origin: DVec3,
        direction: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<ObjectHit> {
        let bvh = self.bvh.as_ref()?;
        let ray = Ray::new(
            vec3a(origin).into(),
            vec3a(direction).into(),
            t_min as f32,
            (t_max as f32).min(f32::MAX),
        );
        let mut best: Option<(usize, MeshHit)> = None;
        let mut limit = t_max;
        let mut hit = RayHit::none();
        bvh.ray_traverse(ray, &mut hit, |_, primitive| {
            let index = bvh.primitive_indices[primitive] as usize;
            let instance = &self.instances[index];
            // The same parameter t in the model frame: the direction is transformed, not
            // renormalised.
            let o = instance.model_from_world.transform_point3(origin);
            let d = instance.model_from_world.transform_vector3(direction);
            match meshes[instance.mesh].closest(o, d, t_min, limit) {
                Some(h) => {
                    limit = h.t;
                    best = Some((index, h));
                    h.t as f32
                }
                None => f32::INFINITY,
            }
        });
        best.map(|(index, h)| {
            let instance = &self.instances[index];
            let mesh = &meshes[instance.mesh];
            let (_, normal) = mesh.surface(&h);
            // Which side of the mesh the ray meets, in the model frame, where the winding normal
            // and the vertex normals agree whatever the placement (a mirroring one turns the
            // winding on screen, not the side).
            let d = instance.model_from_world.transform_vector3(direction);
            let toward = mesh.winding_normal(&h).dot(d) < 0.0;
            ObjectHit {
                t: h.t,
                instance: index,
                position: origin + h.t * direction,
                normal: (instance.normal_from_model * normal).normalize_or_zero(),
                front_facing: toward,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_through_a_triangle_hits_it_at_its_barycentric_point() {
        let triangle = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let (t, b1, b2) =
            intersect(&triangle, DVec3::new(0.25, 0.5, 2.0), -DVec3::Z, 0.0, 10.0).unwrap();
        assert!((t - 2.0).abs() < 1e-12 && (b1 - 0.25).abs() < 1e-12 && (b2 - 0.5).abs() < 1e-12);
        // Outside the triangle, behind the origin, beyond t_max: no hit.
        assert!(intersect(&triangle, DVec3::new(0.8, 0.8, 2.0), -DVec3::Z, 0.0, 10.0).is_none());
        assert!(intersect(&triangle, DVec3::new(0.2, 0.2, 2.0), DVec3::Z, 0.0, 10.0).is_none());
        assert!(intersect(&triangle, DVec3::new(0.2, 0.2, 2.0), -DVec3::Z, 0.0, 1.5).is_none());
    }

    #[test]
    fn the_teapot_bvh_finds_the_body_where_the_patches_put_it() {
        let teapot = MeshBvh::teapot(16);
        // The body's widest ring has radius 2 at height 0.9 (its profile's control points); +x
        // is the spout's side, −x the handle's, so come in along z.
        let hit = teapot
            .closest(DVec3::new(0.0, 0.9, 10.0), -DVec3::Z, 0.0, f64::INFINITY)
            .expect("the ray meets the body");
        assert!((hit.t - 8.0).abs() < 1e-3, "t = {}", hit.t);
        let (_, normal) = teapot.surface(&hit);
        assert!(normal.normalize().dot(DVec3::Z) > 0.999, "normal {normal}");
        // Straight down next to the lid's apex at height 3.15 (where the lid is flat), normal up.
        let hit = teapot
            .closest(DVec3::new(0.01, 10.0, 0.013), -DVec3::Y, 0.0, f64::INFINITY)
            .unwrap();
        assert!((hit.t - (10.0 - 3.15)).abs() < 1e-3, "t = {}", hit.t);
        assert!(teapot.surface(&hit).1.normalize().dot(DVec3::Y) > 0.999);
        // A ray that passes above it misses.
        assert!(teapot
            .closest(DVec3::new(0.0, 3.5, 10.0), -DVec3::Z, 0.0, f64::INFINITY)
            .is_none());
    }
}
