//! `--lod auto`: model only what the frame needs. Each object that draws the teapot gets the
//! coarsest tessellation whose geometric error, projected to the screen at the object's nearest
//! point, stays within a budget in pixels; its reflection is chosen separately, with the budget
//! divided by `1 − alpha`, since the reflection is seen through the blended ground at that weight.
//!
//! A level's geometric error is the largest distance between its triangles and the Bezier
//! surface at the same patch parameters, over each triangle's centroid and edge midpoints: an
//! upper bound on how far the surface lies from the triangles (the surface's nearest point is at
//! most that far).

use glam::{DMat4, DVec4};

use crate::assets::SceneAssets;
use crate::culling::Sphere;
use crate::frame::FrameState;
use crate::scene::{MeshSource, Scene};
use crate::teapot::{self, Patch};

/// The levels `auto` picks from, coarsest first.
pub const LEVELS: [u32; 10] = [2, 3, 4, 6, 8, 10, 12, 16, 24, 32];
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
    levels: Vec<Vec<LevelMesh>>,
    bounds: Vec<Sphere>,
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
    fn pick(levels: &[LevelMesh], pixels_per_unit: f64, budget_px: f64) -> LevelMesh {
        *levels
            .iter()
            .find(|l| l.error * pixels_per_unit <= budget_px)
            .unwrap_or(levels.last().expect("a mesh with levels has at least one"))
    }

    /// Chooses each object's mesh and its reflection's (through the first mirror) for `frame`
    /// on a target `height` pixels high, and keeps the table in the frame for the views the
    /// plan makes through further mirrors (`ViewLod`); says how many triangles the two choices
    /// draw (before culling).
    pub fn apply(&self, frame: &mut FrameState, height: u32) -> LodChoice {
        let base = frame.object_meshes.clone();
        let mirror = &frame.mirrors[0];
        // Stage 1 draws no mirror over the reflection: it is seen at full weight.
        let weight = match frame.stage {
            crate::scene::Stage::Mirror => 1.0,
            _ => view_weight([(mirror.alpha, mirror.fresnel)]),
        };
        let real = self.meshes_through(frame, &base, DMat4::IDENTITY, 1.0, height);
        let reflected =
            self.meshes_through(frame, &base, frame.reflection_transform, weight, height);
        frame.object_meshes = real;
        frame.reflected_meshes = reflected;
        frame.lod = Some(ViewLod {
            table: std::sync::Arc::new(self.clone()),
            base_meshes: base,
            height,
        });
        self.choice(frame)
    }

    /// Each object's mesh (its `base` mesh's level) in a view through `transform` (the real,
    /// eye-relative world to the view's) whose image reaches the screen at `weight`: the
    /// coarsest level whose error, at the object's nearest point, is within the budget over the
    /// weight (a view seen through blended mirrors shows its error at that weight).
    pub fn meshes_through(
        &self,
        frame: &FrameState,
        base: &[u32],
        transform: DMat4,
        weight: f64,
        height: u32,
    ) -> Vec<u32> {
        let clip = frame.clip_from_world;
        // d(pixels)/d(position) at view depth w: the projection's vertical row over w.
        let row_y = clip.row(1).truncate().length() * height as f64 * 0.5;
        let row_w = clip.row(3);
        let budget = if weight > 0.0 {
            self.budget_px / weight
        } else {
            f64::INFINITY
        };
        (0..frame.objects.len())
            .map(|i| {
                let mesh = base[i] as usize;
                let Some(levels) = self.levels.get(mesh).filter(|l| !l.is_empty()) else {
                    return base[i];
                };
                let model = transform * frame.objects[i].model().as_dmat4();
                let scale = max_scale(model);
                let sphere = self.bounds[mesh];
                let centre = model.transform_point3(sphere.center);
                let radius = sphere.radius * scale;
                let nearest =
                    row_w.dot(DVec4::from((centre, 1.0))) - radius * row_w.truncate().length();
                let per_unit = if nearest <= 1e-6 {
                    f64::INFINITY
                } else {
                    row_y * scale / nearest
                };
                Self::pick(levels, per_unit, budget).mesh
            })
            .collect()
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
    pub base_meshes: Vec<u32>,
    pub height: u32,
}

impl Lod {
    /// What `frame`, its meshes chosen by [`Lod::apply`], draws of the objects that have levels.
    pub fn choice(&self, frame: &FrameState) -> LodChoice {
        let level_of = |mesh: u32| {
            self.levels
                .iter()
                .flatten()
                .find(|l| l.mesh == mesh)
                .map(|l| l.level)
        };
        let mut choice = LodChoice::default();
        for (&real, &mirrored) in frame.object_meshes.iter().zip(&frame.reflected_meshes) {
            if let (Some(real), Some(mirrored)) = (level_of(real), level_of(mirrored)) {
                choice.real_triangles += triangles(real);
                choice.reflected_triangles += triangles(mirrored);
            }
        }
        choice
    }
}

/// Triangles of a teapot level: 32 patches of level² quads, less the 4·level collapsed at the
/// lid's apex and the bottom's centre (8 patches meet there, level triangles each).
fn triangles(level: u32) -> u64 {
    let l = level as u64;
    32 * 2 * l * l - 8 * l
}

fn max_scale(m: DMat4) -> f64 {
    m.x_axis
        .truncate()
        .length()
        .max(m.y_axis.truncate().length())
        .max(m.z_axis.truncate().length())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Stage;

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
    fn the_triangle_count_formula_matches_the_tessellation() {
        for level in [2, 6, 10] {
            assert_eq!(
                triangles(level),
                teapot::tessellate(level).indices.len() as u64 / 3
            );
        }
    }

    fn seed() -> (Scene, SceneAssets) {
        let scene = Scene::default();
        let assets = SceneAssets {
            meshes: vec![teapot::tessellate(10)],
            textures: vec![image::RgbaImage::new(1, 1)],
        };
        (scene, assets)
    }

    #[test]
    fn nearer_and_larger_gets_finer_and_the_reflection_coarser() {
        let (scene, assets) = seed();
        let (extended, lod) = Lod::new(&scene, &assets, DEFAULT_BUDGET_PX);
        // Level 10 is the loaded mesh itself, not a copy.
        assert_eq!(extended.meshes.len(), LEVELS.len());
        let ten = lod.levels[0].iter().find(|l| l.level == 10).unwrap();
        assert_eq!(ten.mesh, 0);
        let level_of = |mesh: u32| lod.levels[0].iter().find(|l| l.mesh == mesh).unwrap().level;
        let chosen = |scene: &Scene, height: u32| {
            let mut frame = FrameState::new(scene, Stage::Oblique, 0.5, 1.6);
            lod.apply(&mut frame, height);
            (
                level_of(frame.object_meshes[0]),
                level_of(frame.reflected_meshes[0]),
            )
        };
        let (real, reflected) = chosen(&scene, 540);
        assert!(reflected <= real, "{reflected} > {real}");
        // Twice the pixels: at least as fine; the error within the budget either way.
        let (real_2x, _) = chosen(&scene, 1080);
        assert!(real_2x > real);
        // Far away: coarse.
        let mut far = scene.clone();
        far.camera.eye *= 8.0;
        let (real_far, _) = chosen(&far, 540);
        assert!(real_far < real);
        // An opaque ground hides the reflection: the coarsest.
        let mut opaque = scene.clone();
        opaque.reflector.alpha = 1.0;
        assert_eq!(chosen(&opaque, 540).1, LEVELS[0]);
    }
}
