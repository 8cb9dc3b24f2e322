//! Mirrors seen from behind in the recursive frame: the camera's view and every view through a
//! mirror draw them first, over their clear colour, and look through none of them.

use super::super::*;
use super::recursive_plan;

/// A panel standing on a floor mirror, the camera behind the panel
/// (`tests/scenes/back-in-floor.toml`): the camera sees the panel's back, and so does the view
/// through the floor.
fn back_in_floor() -> crate::scene::Scene {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/back-in-floor.toml");
    crate::scene_file::load(&path).unwrap()
}

#[test]
fn a_view_through_a_mirror_draws_the_mirrors_it_sees_from_behind_first_masked_to_its_level() {
    let plan = recursive_plan(&back_in_floor(), 2);
    let draws = &plan.passes[0].draws;
    let quads: Vec<(PipelineId, u32, u32)> = draws
        .iter()
        .filter(|d| d.geometry == Geometry::MirrorQuad || d.pipeline == PipelineId::MirrorClear)
        .map(|d| (d.pipeline, d.stencil_reference, d.instances.start))
        .collect();
    use PipelineId as P;
    // The panel (instance 1) from behind at level 0; the floor (0) entered and cleared; inside
    // it, first, the panel from behind masked to level 1; the floor left. Nothing looks through
    // the panel.
    assert_eq!(
        quads,
        vec![
            (P::MirrorBlended, 0, 1),
            (P::MirrorEnter, 0, 0),
            (P::MirrorClear, 0x11, 0),
            (P::MirrorBack, 1, 1),
            (P::MirrorLeave, 1, 0),
        ]
    );
    let clear = draws
        .iter()
        .position(|d| d.pipeline == P::MirrorClear)
        .unwrap();
    let back = &draws[clear + 1];
    assert_eq!(
        back.pipeline,
        P::MirrorBack,
        "the back comes before the view's objects"
    );
    let region = draws[clear].scissor.unwrap();
    let inside = back.scissor.unwrap();
    assert_eq!(
        inside.intersect(&region),
        Some(inside),
        "the back is drawn inside its view"
    );
    assert_eq!(plan.stats.reflections_per_level(), &[1]);
    // The back's world block is the view's, with the panel's alpha.
    let world = &plan.worlds[back.world.index()];
    assert_eq!(world.mirror_alpha, 0.5);
}
