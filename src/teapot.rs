//! The Utah teapot, generated from Martin Newell's Bezier patch data (1975).
//!
//! Newell's 32 bicubic patches are of two kinds. The lid, rim, body and bottom are surfaces of
//! revolution: each is a profile curve in (radius, height) swept around the axis in four quadrant
//! patches, with the control points of each row placed on the standard cubic approximation of a
//! quarter circle (tangent length 0.56 of the radius). The handle and spout are tubes symmetric
//! about the plane y = 0: two patches each for the half y ≤ 0, mirrored for y ≥ 0. Both are written
//! out below in Newell's z-up coordinates and turned to y-up when tessellated.
//!
//! Every patch is ordered so that `∂P/∂s × ∂P/∂t` (s along a control row, t across rows) points
//! out of the surface; triangles are emitted counter-clockwise seen from that side, and normals
//! come from the same derivatives. The teapot's height is 3.15 (base at 0).

use std::collections::HashMap;
use std::fmt::Write as _;

use glam::DVec3;

use crate::gpu_data::MeshVertex;

/// The default tessellation: 10 × 10 quads a patch, 6320 triangles (degenerate ones dropped).
pub const DEFAULT_LEVEL: u32 = 10;

/// Profiles (radius, height) of the surfaces of revolution, from the lid's apex over the rim and
/// down the body to the centre of the bottom, so that all of them sweep in the same sense.
const PROFILES: [[[f64; 2]; 4]; 6] = [
    // Lid, upper and lower.
    [[0.0, 3.15], [0.8, 3.15], [0.0, 2.85], [0.2, 2.7]],
    [[0.2, 2.7], [0.4, 2.55], [1.3, 2.55], [1.3, 2.4]],
    // Rim.
    [[1.4, 2.4], [1.3375, 2.53125], [1.4375, 2.53125], [1.5, 2.4]],
    // Body, upper and lower.
    [[1.5, 2.4], [1.75, 1.875], [2.0, 1.35], [2.0, 0.9]],
    [[2.0, 0.9], [2.0, 0.45], [1.5, 0.225], [1.5, 0.15]],
    // Bottom, from its edge to the centre.
    [[1.5, 0.15], [1.5, 0.075], [1.425, 0.0], [0.0, 0.0]],
];

/// Tangent length of the four-point quarter circle in Newell's data.
const QUARTER_CIRCLE: f64 = 0.56;

/// The y ≤ 0 halves of the handle and the spout, z-up, rows × columns.
const TUBE_HALVES: [[[[f64; 3]; 4]; 4]; 4] = [
    // Handle, upper.
    [
        [
            [-1.6, 0.0, 2.025],
            [-1.6, -0.3, 2.025],
            [-1.5, -0.3, 2.25],
            [-1.5, 0.0, 2.25],
        ],
        [
            [-2.3, 0.0, 2.025],
            [-2.3, -0.3, 2.025],
            [-2.5, -0.3, 2.25],
            [-2.5, 0.0, 2.25],
        ],
        [
            [-2.7, 0.0, 2.025],
            [-2.7, -0.3, 2.025],
            [-3.0, -0.3, 2.25],
            [-3.0, 0.0, 2.25],
        ],
        [
            [-2.7, 0.0, 1.8],
            [-2.7, -0.3, 1.8],
            [-3.0, -0.3, 1.8],
            [-3.0, 0.0, 1.8],
        ],
    ],
    // Handle, lower.
    [
        [
            [-2.7, 0.0, 1.8],
            [-2.7, -0.3, 1.8],
            [-3.0, -0.3, 1.8],
            [-3.0, 0.0, 1.8],
        ],
        [
            [-2.7, 0.0, 1.575],
            [-2.7, -0.3, 1.575],
            [-3.0, -0.3, 1.35],
            [-3.0, 0.0, 1.35],
        ],
        [
            [-2.5, 0.0, 1.125],
            [-2.5, -0.3, 1.125],
            [-2.65, -0.3, 0.9375],
            [-2.65, 0.0, 0.9375],
        ],
        [
            [-2.0, 0.0, 0.9],
            [-2.0, -0.3, 0.9],
            [-1.9, -0.3, 0.6],
            [-1.9, 0.0, 0.6],
        ],
    ],
    // Spout, lower.
    [
        [
            [1.7, 0.0, 1.425],
            [1.7, -0.66, 1.425],
            [1.7, -0.66, 0.6],
            [1.7, 0.0, 0.6],
        ],
        [
            [2.6, 0.0, 1.425],
            [2.6, -0.66, 1.425],
            [3.1, -0.66, 0.825],
            [3.1, 0.0, 0.825],
        ],
        [
            [2.3, 0.0, 2.1],
            [2.3, -0.25, 2.1],
            [2.4, -0.25, 2.025],
            [2.4, 0.0, 2.025],
        ],
        [
            [2.7, 0.0, 2.4],
            [2.7, -0.25, 2.4],
            [3.3, -0.25, 2.4],
            [3.3, 0.0, 2.4],
        ],
    ],
    // Spout, upper.
    [
        [
            [2.7, 0.0, 2.4],
            [2.7, -0.25, 2.4],
            [3.3, -0.25, 2.4],
            [3.3, 0.0, 2.4],
        ],
        [
            [2.8, 0.0, 2.475],
            [2.8, -0.25, 2.475],
            [3.525, -0.25, 2.49375],
            [3.525, 0.0, 2.49375],
        ],
        [
            [2.9, 0.0, 2.475],
            [2.9, -0.15, 2.475],
            [3.45, -0.15, 2.5125],
            [3.45, 0.0, 2.5125],
        ],
        [
            [2.8, 0.0, 2.4],
            [2.8, -0.15, 2.4],
            [3.2, -0.15, 2.4],
            [3.2, 0.0, 2.4],
        ],
    ],
];

/// A bicubic Bezier patch, `points[row][column]`, z-up.
#[derive(Clone, Copy, Debug)]
pub struct Patch {
    pub points: [[DVec3; 4]; 4],
}

/// Newell's 32 patches.
pub fn patches() -> Vec<Patch> {
    let mut patches = Vec::with_capacity(32);
    // Quarter circle from +x towards −y, then rotated by −90° per quadrant.
    let arc = [
        (1.0, 0.0),
        (1.0, -QUARTER_CIRCLE),
        (QUARTER_CIRCLE, -1.0),
        (0.0, -1.0),
    ];
    for profile in PROFILES {
        for quadrant in 0..4 {
            let mut points = [[DVec3::ZERO; 4]; 4];
            for (row, [radius, height]) in profile.into_iter().enumerate() {
                for (column, &(cx, cy)) in arc.iter().enumerate() {
                    let (x, y) = rotate_quadrants(cx, cy, quadrant);
                    points[row][column] = DVec3::new(radius * x, radius * y, height);
                }
            }
            patches.push(Patch { points });
        }
    }
    for half in TUBE_HALVES {
        let points = half.map(|row| row.map(DVec3::from_array));
        // The mirrored half: y → −y with the columns reversed keeps the outward orientation.
        let mirrored = points.map(|row| {
            let mut reversed = row;
            reversed.reverse();
            reversed.map(|p| DVec3::new(p.x, -p.y, p.z))
        });
        patches.push(Patch { points });
        patches.push(Patch { points: mirrored });
    }
    patches
}

/// Rotates (x, y) by −90° `quadrant` times.
fn rotate_quadrants(mut x: f64, mut y: f64, quadrant: usize) -> (f64, f64) {
    for _ in 0..quadrant {
        (x, y) = (y, -x);
    }
    (x, y)
}

fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t]
}

fn bernstein_derivative(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [
        -3.0 * s * s,
        3.0 * s * s - 6.0 * s * t,
        6.0 * s * t - 3.0 * t * t,
        3.0 * t * t,
    ]
}

impl Patch {
    /// Position and partial derivatives at (s along rows, t across rows).
    pub fn evaluate(&self, s: f64, t: f64) -> (DVec3, DVec3, DVec3) {
        let (bs, bt) = (bernstein(s), bernstein(t));
        let (ds, dt) = (bernstein_derivative(s), bernstein_derivative(t));
        let mut position = DVec3::ZERO;
        let mut d_ds = DVec3::ZERO;
        let mut d_dt = DVec3::ZERO;
        for (row, points) in self.points.iter().enumerate() {
            for (column, &p) in points.iter().enumerate() {
                position += bt[row] * bs[column] * p;
                d_ds += bt[row] * ds[column] * p;
                d_dt += dt[row] * bs[column] * p;
            }
        }
        (position, d_ds, d_dt)
    }

    /// The outward unit normal. Where the patch collapses to a point (the lid's apex, the centre
    /// of the bottom) the derivatives' cross product vanishes; the normal there is the limit taken
    /// from a parameter a step inside the patch.
    pub fn normal(&self, s: f64, t: f64) -> DVec3 {
        let (_, d_ds, d_dt) = self.evaluate(s, t);
        let n = d_ds.cross(d_dt);
        if n.length_squared() > 1e-18 {
            return n.normalize();
        }
        let step = 1e-4;
        let inner_t = if t < 0.5 { t + step } else { t - step };
        let (_, d_ds, d_dt) = self.evaluate(s, inner_t);
        d_ds.cross(d_dt).normalize_or_zero()
    }
}

impl Patch {
    /// The patch turned into the scene's y-up frame (a rotation, so the Bezier surface, its
    /// derivatives and its outward orientation turn with it).
    pub fn y_up(&self) -> Patch {
        Patch {
            points: self.points.map(|row| row.map(to_y_up)),
        }
    }
}

/// The (s, t) corners of every triangle `tessellate(level)` cuts each patch into (before the
/// collapsed ones are dropped), patch by patch: `(patch index, corners)`, counter-clockwise seen
/// from outside. The reference's search mesh and the level-of-detail error walk the same cut.
pub fn parametric_triangles(level: u32) -> impl Iterator<Item = (usize, [glam::DVec2; 3])> {
    let n = level.max(1) as usize;
    let at = move |i: usize, j: usize| glam::DVec2::new(j as f64 / n as f64, i as f64 / n as f64);
    (0..patches().len()).flat_map(move |patch| {
        (0..n).flat_map(move |i| {
            (0..n).flat_map(move |j| {
                let quad = [at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)];
                [[0, 1, 3], [1, 2, 3]].map(|[a, b, c]| (patch, [quad[a], quad[b], quad[c]]))
            })
        })
    })
}

/// Newell's z-up to the scene's y-up: a rotation (x, y, z) → (x, z, −y), which keeps winding.
fn to_y_up(v: DVec3) -> DVec3 {
    DVec3::new(v.x, v.z, -v.y)
}

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<MeshVertex>,
    pub indices: Vec<u32>,
}

/// Tessellates every patch into `level × level` quads, welds vertices that print the same in an
/// OBJ file, and drops the triangles that collapse at the lid's apex and the bottom's centre.
pub fn tessellate(level: u32) -> Mesh {
    assert!(level >= 1, "tessellation level must be at least 1");
    let mut mesh = Mesh::default();
    let mut welded: HashMap<String, u32> = HashMap::new();
    let n = level as usize;
    for patch in patches() {
        let mut grid = Vec::with_capacity((n + 1) * (n + 1));
        for i in 0..=n {
            let t = i as f64 / n as f64;
            for j in 0..=n {
                let s = j as f64 / n as f64;
                let (position, _, _) = patch.evaluate(s, t);
                let vertex = MeshVertex {
                    position: to_y_up(position).as_vec3().to_array(),
                    normal: to_y_up(patch.normal(s, t)).as_vec3().to_array(),
                };
                let key = obj_vertex_key(&vertex);
                let index = *welded.entry(key).or_insert_with(|| {
                    mesh.vertices.push(vertex);
                    mesh.vertices.len() as u32 - 1
                });
                grid.push(index);
            }
        }
        let at = |i: usize, j: usize| grid[i * (n + 1) + j];
        for i in 0..n {
            for j in 0..n {
                // (s, t) → (s + ds, t) → (s, t + dt) is counter-clockwise seen from outside.
                let quad = [at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)];
                for triangle in [[quad[0], quad[1], quad[3]], [quad[1], quad[2], quad[3]]] {
                    if !collapsed(&mesh.vertices, triangle) {
                        mesh.indices.extend_from_slice(&triangle);
                    }
                }
            }
        }
    }
    mesh
}

fn collapsed(vertices: &[MeshVertex], [a, b, c]: [u32; 3]) -> bool {
    let p = |i: u32| glam::Vec3::from_array(vertices[i as usize].position);
    (p(b) - p(a)).cross(p(c) - p(a)).length_squared() < 1e-14
}

fn obj_vertex_key(vertex: &MeshVertex) -> String {
    let [x, y, z] = vertex.position;
    let [nx, ny, nz] = vertex.normal;
    format!("{x:.6} {y:.6} {z:.6}|{nx:.6} {ny:.6} {nz:.6}")
}

/// The mesh as a Wavefront OBJ file: positions, normals, and faces `v//vn` (1-based).
pub fn to_obj(mesh: &Mesh, level: u32) -> String {
    let mut obj = String::new();
    let _ = writeln!(
        obj,
        "# Utah teapot from Newell's Bezier patches, tessellation level {level}\n\
         # made by `reflector teapot --level {level}`; y up, height 3.15, counter-clockwise faces\n\
         o teapot"
    );
    for v in &mesh.vertices {
        let [x, y, z] = v.position;
        let _ = writeln!(obj, "v {x:.6} {y:.6} {z:.6}");
    }
    for v in &mesh.vertices {
        let [x, y, z] = v.normal;
        let _ = writeln!(obj, "vn {x:.6} {y:.6} {z:.6}");
    }
    for t in mesh.indices.chunks_exact(3) {
        let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
        let _ = writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}");
    }
    obj
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn has_newells_32_patches_and_the_courses_triangle_count() {
        assert_eq!(patches().len(), 32);
        // 32 × 10 × 10 × 2 triangles, less the 10 that collapse in each of the 8 patches
        // meeting at the lid's apex and at the bottom's centre.
        assert_eq!(tessellate(DEFAULT_LEVEL).indices.len() / 3, 6320);
    }

    #[test]
    fn bounds_are_the_teapots() {
        let mesh = tessellate(DEFAULT_LEVEL);
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for v in &mesh.vertices {
            lo = lo.min(Vec3::from_array(v.position));
            hi = hi.max(Vec3::from_array(v.position));
        }
        assert!(lo.abs_diff_eq(Vec3::new(-3.0, 0.0, -2.0), 1e-5), "{lo}");
        assert!(hi.abs_diff_eq(Vec3::new(3.434, 3.15, 2.0), 1e-5), "{hi}");
    }

    /// Every triangle winds counter-clockwise around its vertices' normals, and the closed-up
    /// volume is positive (faces point out).
    #[test]
    fn winding_agrees_with_normals_and_faces_point_out() {
        let mesh = tessellate(DEFAULT_LEVEL);
        let mut volume = 0.0;
        let mut disagreeing = 0;
        for t in mesh.indices.chunks_exact(3) {
            let v = |i: u32| mesh.vertices[i as usize];
            let p = |i: u32| Vec3::from_array(v(i).position);
            let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            let normal: Vec3 = t.iter().map(|&i| Vec3::from_array(v(i).normal)).sum();
            if face.dot(normal) <= 0.0 {
                disagreeing += 1;
            }
            volume += p(t[0]).dot(p(t[1]).cross(p(t[2]))) / 6.0;
        }
        assert_eq!(disagreeing, 0);
        assert!(volume > 20.0, "signed volume {volume}");
    }

    #[test]
    fn normals_are_unit_and_axial_at_the_poles() {
        let mesh = tessellate(4);
        for v in &mesh.vertices {
            let n = Vec3::from_array(v.normal);
            assert!((n.length() - 1.0).abs() < 1e-4);
            let p = Vec3::from_array(v.position);
            if p.x == 0.0 && p.z == 0.0 && p.y > 3.0 {
                assert!(n.y > 0.999, "lid apex normal {n}");
            }
            if p.x == 0.0 && p.z == 0.0 && p.y == 0.0 {
                assert!(n.y < -0.999, "bottom normal {n}");
            }
        }
    }

    #[test]
    fn committed_asset_is_the_generators_default_output() {
        let committed =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/teapot.obj"))
                .expect("assets/teapot.obj");
        let generated = to_obj(&tessellate(DEFAULT_LEVEL), DEFAULT_LEVEL);
        assert!(
            committed == generated,
            "assets/teapot.obj is stale: run `reflector teapot --out assets/teapot.obj`"
        );
    }
}
