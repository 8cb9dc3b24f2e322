//! `--lod auto` chooses each view's tessellation for that view: in the recursive frame, every
//! view through a mirror draws the coarsest level whose error, projected to the screen through
//! that view and weighted by what its mirrors let through, stays within the budget; a view
//! through a nearly opaque mirror draws coarser than one through a half-transparent mirror of
//! the same size at the same place.

use std::collections::BTreeMap;

use glam::{DMat4, DVec3, Vec3};
use planar_reflector::frame::FrameState;
use planar_reflector::lod::{levels, Lod};
use planar_reflector::plan::{self, Geometry, MeshInfo, PlanOptions};
use planar_reflector::scene::{Mirror, Reflector, Scene, Stage};

use crate::common;

const W: u32 = 860;
const H: u32 = 540;

/// The seed's floor (alpha 0.5) and a wall behind the teapot (alpha `wall_alpha`), both
/// reflecting it.
fn scene(wall_alpha: f32) -> Scene {
    let mut scene = Scene::default();
    scene.more_mirrors.push(Mirror {
        reflector: Reflector {
            alpha: wall_alpha,
            ..Reflector::placed(DVec3::new(0.0, -0.2, -4.0), Vec3::ZERO, [4.0, 2.4])
        },
        texture: None,
    });
    scene
}

/// Pixels per model unit at the object's origin seen through `world_from_model`, measured by
/// projecting a small step along the screen's vertical.
fn pixels_per_unit(clip_from_world: DMat4, world_from_model: DMat4) -> f64 {
    let centre = world_from_model.transform_point3(DVec3::new(0.0, 1.5, 0.0));
    let scale = world_from_model.y_axis.truncate().length();
    let project = |p: DVec3| {
        let c = clip_from_world * p.extend(1.0);
        c.y / c.w * H as f64 * 0.5
    };
    let step = 1e-3;
    let up = DVec3::Y;
    (project(centre + up * step * scale) - project(centre)).abs() / step
}

/// The teapot level each view of the recursion draws (its place in `lod::levels()`, coarsest
/// first), by whether it is the floor's view, with the view's measured pixels per model unit.
fn levels_drawn(scene: &Scene) -> Vec<(bool, usize, f64)> {
    let assets = common::assets_of(scene);
    let (assets, lod) = Lod::new(scene, &assets, 0.5);
    let mut frame = FrameState::new(scene, Stage::Oblique, 1.0, W as f32 / H as f32);
    lod.apply(&mut frame, H);
    let meshes: Vec<MeshInfo> = assets.meshes.iter().map(MeshInfo::of).collect();
    let options = PlanOptions {
        width: W,
        height: H,
        clip_distance: true,
        cull: false,
        method: plan::ReflectionMethod::Stencil,
        ..PlanOptions::new(0, 0)
    };
    let plan = plan::build(&frame, &meshes, &options);
    let level_of = |mesh: u32| -> Option<usize> {
        let drawn = &assets.meshes[mesh as usize];
        levels().iter().position(|l| l.mesh == *drawn)
    };
    // The level each view's world draws the teapot at.
    let mut drawn: BTreeMap<u32, usize> = BTreeMap::new();
    for draw in plan.passes.iter().flat_map(|p| &p.draws) {
        if let (Geometry::Mesh(mesh), true) = (draw.geometry, draw.world.index() >= 3) {
            drawn.insert(draw.world.0, level_of(mesh).expect("a teapot level"));
        }
    }
    assert_eq!(drawn.len(), 2, "views drawing the teapot: {drawn:?}");
    let model = frame.objects()[0].model().as_dmat4();
    drawn
        .iter()
        .map(|(&world, &level)| {
            let block = &plan.worlds[world as usize];
            let transform = glam::Mat4::from_cols_array(&block.world_transform).as_dmat4();
            // Which mirror: the floor's reflection flips y, the wall's z.
            let through_floor = transform.y_axis.y < 0.0;
            (
                through_floor,
                level,
                pixels_per_unit(frame.clip_from_world, transform * model),
            )
        })
        .collect()
}

/// Each view's level is the coarsest the budget over its weight allows, by the view's measured
/// projection: its error is within the budget and the next coarser level's is not (up to the
/// rule's conservative nearest point, a factor 1.5 here). The same wall drawn at alpha 0.9
/// instead of 0.5 (weight 0.1 against 0.5) draws coarser, and the floor's view is unchanged.
#[test]
fn each_view_draws_the_level_its_own_projection_and_weight_allow() {
    let mut walls = Vec::new();
    let mut floors = Vec::new();
    for wall_alpha in [0.5f32, 0.9] {
        for (through_floor, level, ppu) in levels_drawn(&scene(wall_alpha)) {
            let weight = if through_floor {
                0.5
            } else {
                1.0 - wall_alpha as f64
            };
            let budget = 0.5 / weight;
            let error = levels()[level].error * ppu;
            let coarser_error = level.checked_sub(1).map(|c| levels()[c].error * ppu);
            let detail = levels()[level].detail;
            println!(
                "wall alpha {wall_alpha}, {}: {detail:?}, {ppu:.0} px per unit, error {error:.3} px \
                 against {budget:.2} px (next coarser: {coarser_error:?})",
                if through_floor { "floor" } else { "wall" }
            );
            assert!(error <= budget, "{detail:?}: {error} px over {budget}");
            if let Some(e) = coarser_error {
                assert!(
                    1.5 * e > budget,
                    "{detail:?}: a coarser level fits ({e} px)"
                );
            }
            if through_floor {
                floors.push(level);
            } else {
                walls.push(level);
            }
        }
    }
    assert_eq!(
        floors[0], floors[1],
        "the floor's view changed with the wall's alpha"
    );
    assert!(
        walls[1] < walls[0],
        "the wall at alpha 0.9 draws level {}, at alpha 0.5 level {}",
        walls[1],
        walls[0]
    );
}
