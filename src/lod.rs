//! `--lod auto`: model only what the frame needs. Each object that draws the teapot gets the
//! coarsest tessellation whose geometric error, projected to the screen at the object's nearest
//! point, stays within a budget in pixels; its reflection is chosen separately, with the budget
//! divided by `1 − alpha`, since the reflection is seen through the blended ground at that weight.
//!
//! The levels are tessellations of the patches and, coarser than any of those, a fine
//! tessellation clustered on a few grids (`clustered_mesh`). A tessellation's geometric error is
//! the largest distance between its triangles and the Bezier surface at the same patch
//! parameters, over each triangle's centroid and edge midpoints: how far the surface lies from
//! the triangles (the surface's nearest point is at most that far). A clustered mesh spans
//! patches, so its error is `clustered_mesh::distance_bound`, both ways. A level is kept only
//! where it draws fewer triangles than every finer one, so that the coarsest level within the
//! budget is the cheapest.

use glam::DMat4;

use crate::assets::SceneAssets;
use crate::clustered_mesh::{clustered, distance_bound};
use crate::culling::Sphere;
use crate::scene::{MeshSource, Scene};
use crate::teapot::{self, Mesh, Patch};

/// A level of the teapot: the patches tessellated at a level (quads per patch side), or
/// [`CLUSTER_SOURCE`]'s tessellation clustered on a grid of so many cells per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detail {
    Clustered([u32; 3]),
    Tessellated(u32),
}

/// The levels `auto` may pick from, coarsest first; [`levels`] keeps those that pay. The
/// clustered ones (6 to 115 triangles, errors of 2 to 0.5 units on a teapot of radius 3.3) are
/// what a teapot a few pixels across, or its reflection through a blended mirror, can afford:
/// thousands of teapots draw them. Level 1 (52 triangles) sits between two of them.
/// Sixteen in all: at most [`crate::gpu_data::MAX_CULL_OUTPUTS`], one culling output each.
pub const CANDIDATES: [Detail; 16] = {
    use Detail::{Clustered as C, Tessellated as T};
    [
        C([2, 1, 3]),
        C([3, 2, 2]),
        T(1),
        C([4, 2, 3]),
        C([5, 2, 4]),
        C([6, 3, 4]),
        T(2),
        T(3),
        T(4),
        T(6),
        T(8),
        T(10),
        T(12),
        T(16),
        T(24),
        T(32),
    ]
};
/// The tessellation the clustered levels are made from.
pub const CLUSTER_SOURCE: u32 = 8;
/// The finest tessellation, the surface the clustered levels are measured against.
const FINEST: u32 = 32;
/// Half a pixel: below what MSAA 4 resolves of an edge's position. docs/speed-vs-error.md
/// shows where the sweep's error stops falling with the level.
pub const DEFAULT_BUDGET_PX: f64 = 0.5;

/// The largest distance between `level`'s triangles and the teapot's surface, in model units.
pub fn geometric_error(level: u32) -> f64 {
    let patches: Vec<Patch> = teapot::patches().iter().map(Patch::y_up).collect();
    let mut worst = 0f64;
    for (index, st) in teapot::parametric_triangles(level) {
        let patch = &patches[index];
        let p = st.map(|q| patch.evaluate(q.x, q.y).0);
        for w in [
            [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
            [0.5, 0.5, 0.0],
            [0.0, 0.5, 0.5],
            [0.5, 0.0, 0.5],
        ] {
            let on_triangle = w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
            let q = w[0] * st[0] + w[1] * st[1] + w[2] * st[2];
            worst = worst.max((on_triangle - patch.evaluate(q.x, q.y).0).length());
        }
    }
    worst
}

/// One of the teapot's levels: its mesh, its geometric error and its triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub detail: Detail,
    pub mesh: Mesh,
    pub error: f64,
    pub triangles: u64,
}

impl Detail {
    /// Its mesh and geometric error; `source` is [`CLUSTER_SOURCE`]'s tessellation and
    /// `finest` [`FINEST`]'s with its error. A tessellation whose error at patch parameters
    /// reaches `clustered` (the finest clustered level's error), where the two kinds meet, takes
    /// the smaller of that and the clustered levels' bound, so that both are ranked by one
    /// measure there; finer ones keep the error at patch parameters (the bound, which adds the
    /// finest level's vertex spacing, is the larger there, and costs a third of a second).
    fn measure(self, source: &Mesh, finest: (&Mesh, f64), clustered_error: f64) -> (Mesh, f64) {
        match self {
            Detail::Tessellated(level) => {
                let mesh = teapot::tessellate(level);
                let parametric = geometric_error(level);
                let error = if parametric >= clustered_error {
                    parametric.min(distance_bound(&mesh, finest, 12))
                } else {
                    parametric
                };
                (mesh, error)
            }
            Detail::Clustered(cells) => {
                let mesh = clustered(source, cells);
                let error = distance_bound(&mesh, finest, 12);
                (mesh, error)
            }
        }
    }
}

/// The levels `auto` picks from, coarsest first: the [`CANDIDATES`] that draw fewer triangles
/// than every finer one, in order of their errors. Made once per process (the sweep makes a
/// table for every `auto` setting).
pub fn levels() -> &'static [Level] {
    static LEVELS: std::sync::OnceLock<Vec<Level>> = std::sync::OnceLock::new();
    LEVELS.get_or_init(|| {
        let source = &teapot::tessellate(CLUSTER_SOURCE);
        let finest = teapot::tessellate(FINEST);
        let finest_error = geometric_error(FINEST);
        let finest = (&finest, finest_error);
        // The clustered levels first: the tessellations are ranked against the finest of them.
        // Each kind's levels are measured on threads of their own.
        let (clusters, tessellations): (Vec<Detail>, Vec<Detail>) =
            (CANDIDATES.iter().copied()).partition(|d| matches!(d, Detail::Clustered(_)));
        let measure_all = |details: Vec<Detail>, clustered_error: f64| -> Vec<Level> {
            std::thread::scope(|scope| {
                let measuring: Vec<_> = (details.into_iter())
                    .map(|d| scope.spawn(move || (d, d.measure(source, finest, clustered_error))))
                    .collect();
                (measuring.into_iter())
                    .map(|m| m.join().expect("measuring a level does not panic"))
                    .map(|(detail, (mesh, error))| Level {
                        detail,
                        triangles: mesh.indices.len() as u64 / 3,
                        mesh,
                        error,
                    })
                    .collect()
            })
        };
        let mut all = measure_all(clusters, f64::INFINITY);
        let clustered_error = all.iter().map(|l| l.error).fold(f64::INFINITY, f64::min);
        all.extend(measure_all(tessellations, clustered_error));
        // A grid that leaves no triangle draws nothing: not a level.
        all.retain(|l| l.triangles > 0);
        all.sort_by(|a, b| b.error.total_cmp(&a.error));
        // From the finest up, a level stays where it is cheaper than all kept so far.
        let mut kept: Vec<Level> = Vec::new();
        for level in all.into_iter().rev() {
            if kept
                .last()
                .is_none_or(|finer| level.triangles < finer.triangles)
            {
                kept.push(level);
            }
        }
        kept.reverse();
        kept
    })
}

/// One level of a mesh: the mesh's index in the assets, its geometric error and triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelMesh {
    pub level: Detail,
    pub mesh: u32,
    pub error: f64,
    pub triangles: u64,
}

/// The levels of every mesh that has them (the teapot), and the budget.
#[derive(Clone, Debug, PartialEq)]
pub struct Lod {
    /// Per mesh of the scene: its levels, coarsest first (empty: the mesh as it is).
    pub(crate) levels: Vec<Vec<LevelMesh>>,
    pub(crate) bounds: Vec<Sphere>,
    pub budget_px: f64,
}

/// What `auto` chose in a frame: triangles drawn for the real and the reflected objects.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LodChoice {
    pub real_triangles: u64,
    pub reflected_triangles: u64,
}

impl Lod {
    /// `assets` with every level of the teapot appended, and the table that picks among them. A
    /// level the scene's teapot mesh already is (the default level, as loaded) is that mesh,
    /// not a second copy of it.
    pub fn new(scene: &Scene, assets: &SceneAssets, budget_px: f64) -> (SceneAssets, Lod) {
        let mut extended = assets.clone();
        let mut levels = vec![Vec::new(); assets.meshes.len()];
        for (m, source) in scene.meshes.iter().enumerate().take(assets.meshes.len()) {
            if *source != MeshSource::Teapot {
                continue;
            }
            for level in self::levels() {
                let mesh = if level.mesh == assets.meshes[m] {
                    m as u32
                } else {
                    extended.meshes.push(level.mesh.clone());
                    extended.meshes.len() as u32 - 1
                };
                levels[m].push(LevelMesh {
                    level: level.detail,
                    mesh,
                    error: level.error,
                    triangles: level.triangles,
                });
            }
        }
        let bounds = assets.meshes.iter().map(Sphere::of_mesh).collect();
        (
            extended,
            Lod {
                levels,
                bounds,
                budget_px,
            },
        )
    }

    /// The level `auto` picks for a mesh seen at `pixels_per_unit` (model units), the coarsest
    /// within `budget_px`, else the finest.
    pub(crate) fn pick(levels: &[LevelMesh], pixels_per_unit: f64, budget_px: f64) -> LevelMesh {
        *levels
            .iter()
            .find(|l| l.error * pixels_per_unit <= budget_px)
            .unwrap_or(levels.last().expect("a mesh with levels has at least one"))
    }
}

/// The weight at which a view's image reaches the screen through `mirrors` (alpha, Fresnel):
/// the product of each mirror's `1 − alpha`, a Fresnel-weighted mirror counting 1 (its weight
/// reaches 1 at grazing angles).
pub fn view_weight(mirrors: impl IntoIterator<Item = (f32, bool)>) -> f64 {
    mirrors
        .into_iter()
        .map(|(alpha, fresnel)| if fresnel { 1.0 } else { 1.0 - alpha as f64 })
        .product()
}

/// What a frame keeps of `--lod auto` for the views the plan makes: the table, each object's
/// mesh as the scene names it, and the target's height.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewLod {
    pub table: std::sync::Arc<Lod>,
    pub base_meshes: std::sync::Arc<[u32]>,
    pub height: u32,
    /// The levels are picked per view on the GPU, by the culling pass (`--cull gpu`): the
    /// frame's objects keep their base meshes.
    pub on_gpu: bool,
}

pub(crate) fn max_scale(m: DMat4) -> f64 {
    m.x_axis
        .truncate()
        .length()
        .max(m.y_axis.truncate().length())
        .max(m.z_axis.truncate().length())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_falls_with_the_square_of_the_level() {
        let e: Vec<f64> = [4, 8, 16].iter().map(|&l| geometric_error(l)).collect();
        assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
        // Chords of a smooth curve: halving the step quarters the sagitta.
        for pair in e.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!((3.0..5.0).contains(&ratio), "ratio {ratio}");
        }
    }

    /// Coarsest first, each level is finer and draws more triangles than the one before, so
    /// the rule's coarsest level within the budget is the cheapest; level 1, measured by the
    /// clustered levels' bound, falls between two of them; the clustered levels come first and
    /// the finest tessellation last.
    #[test]
    fn each_level_buys_its_triangles_with_a_smaller_error() {
        let table = levels();
        for l in table {
            println!(
                "{:?}: {} triangles, error {:.3}",
                l.detail, l.triangles, l.error
            );
        }
        for pair in table.windows(2) {
            assert!(pair[0].error > pair[1].error, "{:?}", pair[1].detail);
            assert!(
                pair[0].triangles < pair[1].triangles,
                "{:?}",
                pair[1].detail
            );
        }
        let one = table
            .iter()
            .position(|l| l.detail == Detail::Tessellated(1));
        let one = one.expect("level 1 in the table");
        assert!(matches!(table[one - 1].detail, Detail::Clustered(_)));
        assert!(matches!(table[one + 1].detail, Detail::Clustered(_)));
        assert!(matches!(table[0].detail, Detail::Clustered(_)));
        assert_eq!(table.last().unwrap().detail, Detail::Tessellated(FINEST));
        assert!(table.len() <= crate::gpu_data::MAX_CULL_OUTPUTS);
    }

    /// On the tessellations, where both measures apply, the clustered levels' bound and the
    /// error at patch parameters agree: the bound is no smaller than a third below it (the
    /// patch parameters pair points that are not each other's nearest) and no larger than it
    /// plus the finest level's vertex spacing (which the bound adds).
    #[test]
    fn the_bound_and_the_patch_parameters_agree_on_the_tessellations() {
        let finest = (&teapot::tessellate(FINEST), geometric_error(FINEST));
        for level in [1, 2, 4] {
            let parametric = geometric_error(level);
            let bound = distance_bound(&teapot::tessellate(level), finest, 12);
            println!("level {level}: bound {bound:.3}, at patch parameters {parametric:.3}");
            assert!(
                bound > 0.66 * parametric && bound < parametric + 0.1,
                "level {level}"
            );
        }
    }

    #[test]
    fn the_triangle_counts_are_the_patches_less_those_collapsed() {
        // 32 patches of level² quads, less the 4·level collapsed at the lid's apex and the
        // bottom's centre (8 patches meet there, level triangles each); at level 1 four more
        // have no area and are dropped too.
        for level in [1, 2, 6, 10, 32] {
            let l = level as u64;
            let expected = 32 * 2 * l * l - 8 * l - if level == 1 { 4 } else { 0 };
            let triangles = teapot::tessellate(level).indices.len() as u64 / 3;
            assert_eq!(triangles, expected, "level {level}");
        }
    }
}
