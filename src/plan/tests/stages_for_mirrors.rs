//! Stages 1–3 with several mirrors: each stage's technique for every mirror, at depth 1.

use super::super::*;
use super::{plan_of, HEIGHT, WIDTH};

/// The floor and wall mirrors (`assets/scenes/floor-and-wall.toml`): both seen from the front.
fn floor_and_wall() -> crate::scene::Scene {
    let path = crate::assets::asset_dir().join("scenes/floor-and-wall.toml");
    crate::scene_file::load(&path).unwrap()
}

/// The frame's draws as (pipeline, stencil reference, mirror quad's instance).
fn shape(plan: &FramePlan) -> Vec<(PipelineId, u32, Option<u32>)> {
    assert_eq!(plan.passes.len(), 1);
    plan.passes[0]
        .draws
        .iter()
        .map(|d| {
            let quad = (d.geometry == Geometry::MirrorQuad).then_some(d.instances.start);
            (d.pipeline, d.stencil_reference, quad)
        })
        .collect()
}

#[test]
fn each_stage_applies_its_technique_to_every_mirror_in_turn() {
    use PipelineId as P;
    let scene = floor_and_wall();
    let mirror = |stage| shape(&plan_of(&scene, stage, 0.4, true));
    // Stage 1: each mirror's reflected teapot, then the teapot; no quad.
    assert_eq!(
        mirror(Stage::Mirror),
        vec![
            (P::Reflected, 1, None),
            (P::Reflected, 1, None),
            (P::Object, 1, None)
        ]
    );
    // Stage 2: the same, then both mirrors blended over them.
    assert_eq!(
        mirror(Stage::Blend),
        vec![
            (P::Reflected, 1, None),
            (P::Reflected, 1, None),
            (P::MirrorBlended, 1, Some(0)),
            (P::MirrorBlended, 1, Some(1)),
            (P::Object, 1, None),
        ]
    );
    // Stage 3: per mirror its mask, its reflection inside it, the mask cleared; then the blends.
    assert_eq!(
        mirror(Stage::Stencil),
        vec![
            (P::Mask, 1, Some(0)),
            (P::ReflectedMasked, 1, None),
            (P::Mask, 0, Some(0)),
            (P::Mask, 1, Some(1)),
            (P::ReflectedMasked, 1, None),
            (P::Mask, 0, Some(1)),
            (P::MirrorBlended, 1, Some(0)),
            (P::MirrorBlended, 1, Some(1)),
            (P::Object, 1, None),
        ]
    );
}

/// Each mirror's reflection is drawn in its own mirror world, with its alpha for its blend.
#[test]
fn each_mirror_reflects_and_blends_with_its_own_world() {
    let scene = floor_and_wall();
    let plan = plan_of(&scene, Stage::Stencil, 0.4, true);
    let frame = FrameState::new(&scene, Stage::Stencil, 0.4, WIDTH as f32 / HEIGHT as f32);
    let draws = &plan.passes[0].draws;
    let reflected: Vec<&Draw> = draws
        .iter()
        .filter(|d| d.pipeline == PipelineId::ReflectedMasked)
        .collect();
    for (draw, mirror) in reflected.iter().zip(&frame.mirrors) {
        let world = &plan.worlds[draw.world.index()];
        let expected = mirror.reflection.as_mat4().to_cols_array();
        assert_eq!(world.world_transform, expected);
    }
    let blends: Vec<f32> = draws
        .iter()
        .filter(|d| d.pipeline == PipelineId::MirrorBlended)
        .map(|d| plan.worlds[d.world.index()].mirror_alpha)
        .collect();
    assert_eq!(blends, vec![0.5, 0.3]);
    assert_eq!(plan.stats.reflections_per_level(), &[2]);
}
