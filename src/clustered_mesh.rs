//! A mesh coarser than any tessellation of the patches: vertex clustering (Rossignac and Borrel,
//! 1993). The vertices of a fine mesh are binned on a grid over its bounding box, each cell's
//! vertices become one (their mean position, their normals' mean direction), and a triangle is
//! kept where its corners fall in three different cells, once per set of cells. `--lod auto`
//! draws it for teapots a pixel or two across (level 0), where level 1's 52 triangles are more
//! than the pixels can show.
//!
//! A cluster spans patches, so its error cannot be measured at patch parameters as a
//! tessellation's is: [`distance_bound`] bounds it both ways from samples instead.

use std::collections::{HashMap, HashSet};

use glam::{DVec3, Vec3};

use crate::gpu_data::MeshVertex;
use crate::teapot::Mesh;

/// `mesh` clustered on a grid of `cells` over its bounding box.
pub fn clustered(mesh: &Mesh, cells: [u32; 3]) -> Mesh {
    let position = |v: &MeshVertex| Vec3::from(v.position);
    let (lo, hi) = mesh.vertices.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(position(v)), hi.max(position(v))),
    );
    let n = Vec3::new(cells[0] as f32, cells[1] as f32, cells[2] as f32);
    let cell_of = |v: &MeshVertex| {
        let t = ((position(v) - lo) / (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE)) * n)
            .floor()
            .min(n - 1.0)
            .max(Vec3::ZERO);
        (t.x as u32, t.y as u32, t.z as u32)
    };
    // Each occupied cell's sums, in the order the cells are first met.
    let mut index_of = HashMap::new();
    let mut sums: Vec<(DVec3, DVec3, f64)> = Vec::new();
    let remap: Vec<u32> = (mesh.vertices.iter())
        .map(|v| {
            let next = sums.len() as u32;
            let at = *index_of.entry(cell_of(v)).or_insert(next);
            if at == next {
                sums.push((DVec3::ZERO, DVec3::ZERO, 0.0));
            }
            let s = &mut sums[at as usize];
            s.0 += Vec3::from(v.position).as_dvec3();
            s.1 += Vec3::from(v.normal).as_dvec3();
            s.2 += 1.0;
            at
        })
        .collect();
    let vertices = (sums.iter())
        .map(|(p, n, count)| MeshVertex {
            position: (*p / *count).as_vec3().to_array(),
            normal: n.normalize_or(DVec3::Y).as_vec3().to_array(),
        })
        .collect();
    let mut seen = HashSet::new();
    let mut indices = Vec::new();
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| remap[t[k] as usize]);
        if a == b || b == c || a == c {
            continue;
        }
        let mut key = [a, b, c];
        key.sort_unstable();
        if seen.insert(key) {
            indices.extend_from_slice(&[a, b, c]);
        }
    }
    Mesh { vertices, indices }
}

/// An upper bound on the distance between `coarse` and the surface that `fine` tessellates
/// (its vertices on the surface, its triangles within `fine_error` of it), both ways:
/// - every point of the surface lies within `δ = fine_error + ℓ/√3` of one of `fine`'s vertices
///   (ℓ its longest edge: a triangle's points lie within ℓ/√3 of a corner), so the farthest
///   vertex from `coarse`, plus δ, bounds the surface's distance to `coarse`;
/// - each of `coarse`'s triangles is sampled on a grid of `samples` steps a side, every point of
///   it within `ℓ′/(samples·√3)` of a sample (ℓ′ its longest edge), and a sample's distance to
///   `fine`'s nearest vertex bounds its distance to the surface; distances change no faster
///   than the point moves, so the farthest sample plus that spacing bounds `coarse`'s.
///
/// Infinite where either mesh has no triangles. The bound is as good as `fine_error`, which
/// for a tessellation is its error at patch parameters, itself sampled (`lod`).
pub fn distance_bound(coarse: &Mesh, (fine, fine_error): (&Mesh, f64), samples: u32) -> f64 {
    let triangles = corners(coarse);
    if triangles.is_empty() || fine.indices.is_empty() {
        return f64::INFINITY;
    }
    let fine_points: Vec<DVec3> = (fine.vertices.iter())
        .map(|v| Vec3::from(v.position).as_dvec3())
        .collect();
    let delta = vertex_slack(fine, fine_error);
    // The farthest vertex: one within the farthest so far of the triangle nearest the last
    // vertex scanned in full (a neighbour, mostly) cannot be it, and needs no other triangle.
    let (mut farthest, mut last) = (0f64, 0);
    for &p in &fine_points {
        let to = |t: usize| (closest_on_triangle(p, triangles[t]) - p).length();
        if triangles.is_empty() || to(last) <= farthest {
            continue;
        }
        let (nearest, at) = (0..triangles.len())
            .map(|t| (to(t), t))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        (farthest, last) = (farthest.max(nearest), at);
    }
    let surface_to_coarse = farthest + delta;
    let k = samples.max(1);
    // Cubes of a quarter unit: a few dozen vertices each at the finest level.
    let grid = PointGrid::new(&fine_points, 0.25);
    let mut coarse_to_surface = 0f64;
    for &[a, b, c] in &triangles {
        let spacing = longest_edge(&[[a, b, c]]) / (k as f64 * 3f64.sqrt());
        for i in 0..=k {
            for j in 0..=k - i {
                let (u, v) = (i as f64 / k as f64, j as f64 / k as f64);
                let p = a + u * (b - a) + v * (c - a);
                coarse_to_surface = coarse_to_surface.max(grid.nearest(p) + spacing);
            }
        }
    }
    surface_to_coarse.max(coarse_to_surface)
}

/// Points binned in cubes of one size, for the distance to the nearest of them.
struct PointGrid<'a> {
    points: &'a [DVec3],
    cell: f64,
    bins: HashMap<[i64; 3], Vec<u32>>,
}

impl<'a> PointGrid<'a> {
    fn new(points: &'a [DVec3], cell: f64) -> PointGrid<'a> {
        let mut bins: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (i, p) in points.iter().enumerate() {
            bins.entry(Self::key(*p, cell)).or_default().push(i as u32);
        }
        PointGrid { points, cell, bins }
    }

    fn key(p: DVec3, cell: f64) -> [i64; 3] {
        (p / cell).floor().as_i64vec3().to_array()
    }

    /// The distance from `p` to the nearest point: the cubes in rings around `p`'s, until the
    /// nearest found is nearer than any cube of the next ring can be.
    fn nearest(&self, p: DVec3) -> f64 {
        let [x, y, z] = Self::key(p, self.cell);
        let mut best = f64::INFINITY;
        for ring in 0i64.. {
            if best <= (ring - 1).max(0) as f64 * self.cell || ring > 1 << 20 {
                return best;
            }
            for i in -ring..=ring {
                for j in -ring..=ring {
                    for k in -ring..=ring {
                        if i.abs().max(j.abs()).max(k.abs()) != ring {
                            continue;
                        }
                        for &q in self.bins.get(&[x + i, y + j, z + k]).into_iter().flatten() {
                            best = best.min(self.points[q as usize].distance(p));
                        }
                    }
                }
            }
        }
        best
    }
}

/// How far the surface `fine` tessellates (within `fine_error`) can lie from its nearest
/// vertex: what [`distance_bound`] adds to the vertices' distances.
pub fn vertex_slack(fine: &Mesh, fine_error: f64) -> f64 {
    fine_error + longest_edge(&corners(fine)) / 3f64.sqrt()
}

fn corners(mesh: &Mesh) -> Vec<[DVec3; 3]> {
    (mesh.indices.chunks_exact(3))
        .map(|t| [0, 1, 2].map(|k| Vec3::from(mesh.vertices[t[k] as usize].position).as_dvec3()))
        .collect()
}

fn longest_edge(triangles: &[[DVec3; 3]]) -> f64 {
    (triangles.iter())
        .flat_map(|&[a, b, c]| [a.distance(b), b.distance(c), c.distance(a)])
        .fold(0.0, f64::max)
}

/// The point of triangle `[a, b, c]` nearest `p` (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denominator = 1.0 / (va + vb + vc);
    a + ab * (vb * denominator) + ac * (vc * denominator)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_is_on_the_face_an_edge_or_a_corner() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let face = closest_on_triangle(DVec3::new(0.25, 0.25, 1.0), t);
        assert!(face.distance(DVec3::new(0.25, 0.25, 0.0)) < 1e-12);
        let edge = closest_on_triangle(DVec3::new(0.5, -1.0, 0.0), t);
        assert!(edge.distance(DVec3::new(0.5, 0.0, 0.0)) < 1e-12);
        let hypotenuse = closest_on_triangle(DVec3::new(1.0, 1.0, 0.0), t);
        assert!(hypotenuse.distance(DVec3::new(0.5, 0.5, 0.0)) < 1e-12);
        assert_eq!(
            closest_on_triangle(DVec3::new(-1.0, -1.0, 3.0), t),
            DVec3::ZERO
        );
        assert_eq!(closest_on_triangle(DVec3::new(2.0, -0.5, 0.0), t), DVec3::X);
    }

    /// The square [0, 2]² at height `z`, `n` quads a side.
    fn square(n: u32, z: f32) -> Mesh {
        let mut mesh = Mesh::default();
        for i in 0..=n {
            for j in 0..=n {
                let (x, y) = (2.0 * j as f32 / n as f32, 2.0 * i as f32 / n as f32);
                mesh.vertices.push(MeshVertex {
                    position: [x, y, z],
                    normal: [0.0, 0.0, 1.0],
                });
            }
        }
        for i in 0..n {
            for j in 0..n {
                let at = |i: u32, j: u32| i * (n + 1) + j;
                let quad = [at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)];
                mesh.indices.extend_from_slice(&[quad[0], quad[1], quad[3]]);
                mesh.indices.extend_from_slice(&[quad[1], quad[2], quad[3]]);
            }
        }
        mesh
    }

    /// A square lifted half a unit off a finely tessellated one is half a unit from it: the
    /// bound is at least that and at most that plus its own slack (the fine grid's δ and the
    /// sampling's spacing). A coarse square covering half the fine one is a whole unit from
    /// the uncovered edge, which the bound must see from the fine side.
    #[test]
    fn the_bound_holds_the_distance_both_ways() {
        let fine = square(40, 0.0);
        let lifted = square(1, 0.5);
        let slack = 0.05 / 3f64.sqrt() * 2f64.sqrt() + 2f64.sqrt() * 2.0 / (8.0 * 3f64.sqrt());
        let d = distance_bound(&lifted, (&fine, 0.0), 8);
        assert!(
            (0.5..=0.5 + slack + 1e-9).contains(&d),
            "{d} (slack {slack})"
        );
        let mut half = square(1, 0.0);
        for v in &mut half.vertices {
            v.position[0] *= 0.5;
        }
        let d = distance_bound(&half, (&fine, 0.0), 8);
        assert!(d >= 1.0, "the uncovered half went unseen: {d}");
    }

    /// One cell per axis leaves nothing to draw; a grid finer than the mesh's vertices keeps
    /// every triangle; a coarse one keeps fewer than level 1's 52.
    #[test]
    fn clustering_trades_triangles_for_distance() {
        let fine = crate::teapot::tessellate(8);
        assert!(clustered(&fine, [1, 1, 1]).indices.is_empty());
        let same = clustered(&fine, [4096, 4096, 4096]);
        assert_eq!(same.indices.len(), fine.indices.len());
        let coarse = clustered(&fine, [4, 2, 3]);
        assert_eq!(coarse.indices.len() / 3, 37);
        let d = distance_bound(&coarse, (&crate::teapot::tessellate(16), 0.01), 4);
        assert!(d > 0.5 && d < 1.5, "{d}");
    }
}
