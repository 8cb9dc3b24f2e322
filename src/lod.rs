//! `--lod auto`: model only what the frame needs. Each object that draws the teapot gets the
//! coarsest tessellation whose geometric error, projected to the screen at the object's nearest
//! point, stays within a budget in pixels; its reflection is chosen separately, with the budget
//! divided by `1 − alpha`, since the reflection is seen through the blended ground at that weight.
//!
//! A level's geometric error is the largest distance between its triangles and the Bezier
//! surface at the same patch parameters, over each triangle's centroid and edge midpoints: an
//! upper bound on how far the surface lies from the triangles (the surface's nearest point is at
//! most that far).

use glam::DMat4;

use crate::assets::SceneAssets;
use crate::culling::Sphere;
use crate::scene::{MeshSource, Scene};
use crate::teapot::{self, Patch};

/// The levels `auto` picks from, coarsest first. Level 1 (each patch two triangles, 52 in all,
/// an error of 0.93 units on a teapot of radius 3.3) is what a teapot a few pixels across, or
/// its reflection through a blended mirror, can afford: thousands of teapots draw it.
pub const LEVELS: [u32; 11] = [1, 2, 3, 4, 6, 8, 10, 12, 16, 24, 32];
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

/// [`geometric_error`] of each of [`LEVELS`], computed once per process (the sweep makes a table
/// for every `auto` setting).
fn level_errors() -> &'static [f64; LEVELS.len()] {
    static ERRORS: std::sync::OnceLock<[f64; LEVELS.len()]> = std::sync::OnceLock::new();
    ERRORS.get_or_init(|| LEVELS.map(geometric_error))
}

/// One level of a mesh: the mesh's index in the assets and its geometric error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelMesh {
    pub level: u32,
    pub mesh: u32,
    pub error: f64,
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
        let errors = level_errors();
        for (m, source) in scene.meshes.iter().enumerate().take(assets.meshes.len()) {
            if *source != MeshSource::Teapot {
                continue;
            }
            for (&level, &error) in LEVELS.iter().zip(errors) {
                let tessellated = teapot::tessellate(level);
                let mesh = if tessellated == assets.meshes[m] {
                    m as u32
                } else {
                    extended.meshes.push(tessellated);
                    extended.meshes.len() as u32 - 1
                };
                levels[m].push(LevelMesh { level, mesh, error });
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

/// Triangles of a teapot level as tessellated (zero-area ones dropped), each of [`LEVELS`]
/// counted once per process.
pub(crate) fn triangles(level: u32) -> u64 {
    static COUNTS: std::sync::OnceLock<[u64; LEVELS.len()]> = std::sync::OnceLock::new();
    let count = |l: u32| teapot::tessellate(l).indices.len() as u64 / 3;
    match LEVELS.iter().position(|&l| l == level) {
        Some(i) => COUNTS.get_or_init(|| LEVELS.map(count))[i],
        None => count(level),
    }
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

    #[test]
    fn the_triangle_counts_are_the_patches_less_those_collapsed() {
        // 32 patches of level² quads, less the 4·level collapsed at the lid's apex and the
        // bottom's centre (8 patches meet there, level triangles each); at level 1 four more
        // have no area and are dropped too.
        for level in [1, 2, 6, 10, 32] {
            let l = level as u64;
            let expected = 32 * 2 * l * l - 8 * l - if level == 1 { 4 } else { 0 };
            assert_eq!(triangles(level), expected, "level {level}");
        }
    }
}
