//! `--lod auto` applied to a frame: each view's meshes chosen from the table ([`Lod`]) by the
//! objects' size on screen through that view, and what the choice draws. The table itself knows
//! nothing of frames (`lod`); the plan asks this for the views through further mirrors.

use glam::{DMat4, DVec4};

use crate::culling::Sphere;
use crate::frame::FrameState;
use crate::lod::{max_scale, view_weight, Lod, LodChoice, ViewLod};

impl Lod {
    /// Chooses each object's mesh and its reflection's (through the first mirror) for `frame`
    /// on a target `height` pixels high, and keeps the table in the frame for the views the
    /// plan makes through further mirrors (`ViewLod`); says how many triangles the two choices
    /// draw (before culling).
    pub fn apply(&self, frame: &mut FrameState, height: u32) -> LodChoice {
        self.attach(frame, height, false);
        let base = frame.object_meshes.clone();
        let weight = self.reflection_weight(frame);
        let real = self.meshes_through(frame, &base, DMat4::IDENTITY, 1.0, height);
        let reflected =
            self.meshes_through(frame, &base, frame.mirrors[0].reflection, weight, height);
        frame.object_meshes = real.into();
        frame.reflected_meshes = Some(reflected);
        self.choice(frame)
    }

    /// Keeps the table in `frame` for a plan that picks every view's levels itself: on the
    /// GPU, in the culling pass, where `on_gpu` (`--cull gpu`), and the objects keep the
    /// meshes the scene names until then.
    pub fn attach(&self, frame: &mut FrameState, height: u32, on_gpu: bool) {
        frame.lod = Some(ViewLod {
            table: std::sync::Arc::new(self.clone()),
            base_meshes: frame.object_meshes.clone(),
            height,
            on_gpu,
        });
    }

    /// The weight the first mirror's reflection reaches the screen at: stage 1 draws no mirror
    /// over it, so it is seen at full weight.
    pub fn reflection_weight(&self, frame: &FrameState) -> f64 {
        let mirror = &frame.mirrors[0];
        match frame.stage {
            crate::scene::Stage::Mirror => 1.0,
            _ => view_weight([(mirror.alpha, mirror.fresnel)]),
        }
    }

    /// The rule of a view of `frame` on a target `height` pixels high whose image reaches the
    /// screen at `weight`: the budget over the weight (a view seen through blended mirrors shows
    /// its error at that weight).
    pub fn rule(&self, frame: &FrameState, weight: f64, height: u32) -> LodRule {
        let clip = frame.clip_from_world;
        LodRule {
            // d(pixels)/d(position) at view depth w: the projection's vertical row over w.
            row_y: clip.row(1).truncate().length() * height as f64 * 0.5,
            row_w: clip.row(3),
            budget: if weight > 0.0 {
                self.budget_px / weight
            } else {
                f64::INFINITY
            },
        }
    }

    /// Each object's mesh (its `base` mesh's level) in a view through `transform` (the real,
    /// eye-relative world to the view's) whose image reaches the screen at `weight`: the
    /// coarsest level whose error, at the object's nearest point, is within the budget over the
    /// weight ([`Lod::rule`]).
    pub fn meshes_through(
        &self,
        frame: &FrameState,
        base: &[u32],
        transform: DMat4,
        weight: f64,
        height: u32,
    ) -> Vec<u32> {
        let rule = self.rule(frame, weight, height);
        (0..frame.object_count())
            .map(|i| {
                let mesh = base[i] as usize;
                let Some(levels) = self.levels.get(mesh).filter(|l| !l.is_empty()) else {
                    return base[i];
                };
                let model = transform * frame.objects()[i].model().as_dmat4();
                let per_unit = rule.pixels_per_unit(model, self.bounds[mesh]);
                Self::pick(levels, per_unit, rule.budget).mesh
            })
            .collect()
    }

    /// What `frame`, its meshes chosen by [`Lod::apply`], draws of the objects that have levels.
    pub fn choice(&self, frame: &FrameState) -> LodChoice {
        let triangles_of = |mesh: u32| {
            self.levels
                .iter()
                .flatten()
                .find(|l| l.mesh == mesh)
                .map(|l| l.triangles)
        };
        let mut choice = LodChoice::default();
        let reflected = frame
            .reflected_meshes
            .as_deref()
            .unwrap_or(&frame.object_meshes);
        for (&real, &mirrored) in frame.object_meshes.iter().zip(reflected) {
            if let (Some(real), Some(mirrored)) = (triangles_of(real), triangles_of(mirrored)) {
                choice.real_triangles += real;
                choice.reflected_triangles += mirrored;
            }
        }
        choice
    }
}

/// `--lod auto`'s rule for one view, as the GPU's culling pass applies it
/// ([`Lod::meshes_through`] applies it on the CPU): an object gets the coarsest level whose
/// geometric error, projected at its bounding sphere's nearest depth, is within `budget`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodRule {
    /// The projection's pixels per unit at depth 1.
    pub row_y: f64,
    /// The camera's clip-space w row (eye-relative world).
    pub row_w: glam::DVec4,
    /// The budget in pixels over the view's weight (infinite for a view of weight 0).
    pub budget: f64,
}

impl LodRule {
    /// Pixels per model unit of an object of `model` (into the view's world) whose mesh has
    /// `sphere` for bounds, at the sphere's nearest depth; infinite where it reaches the eye.
    pub fn pixels_per_unit(&self, model: DMat4, sphere: Sphere) -> f64 {
        let scale = max_scale(model);
        let centre = model.transform_point3(sphere.center);
        let radius = sphere.radius * scale;
        let row_w = self.row_w;
        let nearest = row_w.dot(DVec4::from((centre, 1.0))) - radius * row_w.truncate().length();
        if nearest <= 1e-6 {
            f64::INFINITY
        } else {
            self.row_y * scale / nearest
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::assets::SceneAssets;
    use crate::frame::FrameState;
    use crate::lod::{levels, Detail, Lod, DEFAULT_BUDGET_PX};
    use crate::scene::{Scene, Stage};
    use crate::teapot;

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
        assert_eq!(extended.meshes.len(), levels().len());
        let ten = (lod.levels[0].iter())
            .find(|l| l.level == Detail::Tessellated(10))
            .unwrap();
        assert_eq!(ten.mesh, 0);
        // A level's place in the table, coarsest first.
        let level_of = |mesh: u32| lod.levels[0].iter().position(|l| l.mesh == mesh).unwrap();
        let chosen = |scene: &Scene, height: u32| {
            let mut frame = FrameState::new(scene, Stage::Oblique, 0.5, 1.6);
            lod.apply(&mut frame, height);
            (
                level_of(frame.object_meshes[0]),
                level_of(
                    frame
                        .reflected_meshes
                        .as_deref()
                        .unwrap_or(&frame.object_meshes)[0],
                ),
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
        assert_eq!(chosen(&opaque, 540).1, 0);
    }
}
