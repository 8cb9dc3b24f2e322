//! The plan without a GPU: for each stage its passes, their operations, the draw order and the
//! states; what culling skips and what it must keep.

use glam::{DVec3, Vec3};

use super::*;
use crate::scene::{ClipChoice, Scene};
use crate::teapot;

mod gpu_culling;
mod mirror_backs;
mod passes;
mod stages_for_mirrors;
mod textured_recursion;

const WIDTH: u32 = 860;
const HEIGHT: u32 = 540;

fn meshes() -> Vec<MeshInfo> {
    let mesh = teapot::tessellate(4);
    vec![MeshInfo {
        triangles: 1000,
        ..MeshInfo::of(&mesh)
    }]
}

pub(super) fn plan_of(scene: &Scene, stage: Stage, time: f32, cull: bool) -> FramePlan {
    let frame = FrameState::new(scene, stage, time, WIDTH as f32 / HEIGHT as f32);
    plan_of_frame(&frame, cull)
}

fn plan_of_frame(frame: &FrameState, cull: bool) -> FramePlan {
    build(
        frame,
        &meshes(),
        &PlanOptions {
            width: WIDTH,
            height: HEIGHT,
            clip_distance: true,
            cull,
            method: ReflectionMethod::Stencil,
            ..PlanOptions::new(0, 0)
        },
    )
}

/// A draw as the shape tests see it.
type DrawShape = (PipelineId, WorldBlock, Geometry);

/// (pass kind, [(pipeline, world, geometry)]) of a plan.
fn shape(plan: &FramePlan) -> Vec<(PassKind, Vec<DrawShape>)> {
    plan.passes
        .iter()
        .map(|p| {
            (
                p.kind,
                p.draws
                    .iter()
                    .map(|d| (d.pipeline, d.world, d.geometry))
                    .collect(),
            )
        })
        .collect()
}

use Geometry::{Mesh, MirrorQuad};
use PipelineId as P;
const REAL: WorldBlock = WorldBlock::REAL;
const MIRRORED: WorldBlock = WorldBlock::MIRRORED;
const MIRRORED_OBLIQUE: WorldBlock = WorldBlock::MIRRORED_OBLIQUE;

#[test]
fn each_stage_has_the_seeds_passes_and_draw_order() {
    let scene = Scene::default();
    let t = 1.4; // the teapot above the floor: everything is drawn
    assert_eq!(
        shape(&plan_of(&scene, Stage::Mirror, t, true)),
        vec![(
            PassKind::Single,
            vec![
                (P::Reflected, MIRRORED, Mesh(0)),
                (P::Object, REAL, Mesh(0))
            ]
        )]
    );
    assert_eq!(
        shape(&plan_of(&scene, Stage::Blend, t, true)),
        vec![(
            PassKind::Single,
            vec![
                (P::Reflected, MIRRORED, Mesh(0)),
                (P::MirrorBlended, REAL, MirrorQuad),
                (P::Object, REAL, Mesh(0))
            ]
        )]
    );
    assert_eq!(
        shape(&plan_of(&scene, Stage::Stencil, t, true)),
        vec![(
            PassKind::Single,
            vec![
                (P::Mask, REAL, MirrorQuad),
                (P::ReflectedMasked, MIRRORED, Mesh(0)),
                (P::MirrorBlended, REAL, MirrorQuad),
                (P::Object, REAL, Mesh(0))
            ]
        )]
    );
    assert_eq!(
        shape(&plan_of(&scene, Stage::Oblique, t, true)),
        vec![
            (
                PassKind::Reflection,
                vec![
                    (P::Mask, REAL, MirrorQuad),
                    (P::ReflectedMasked, MIRRORED_OBLIQUE, Mesh(0))
                ]
            ),
            (
                PassKind::Composition,
                vec![
                    (P::MirrorBlended, REAL, MirrorQuad),
                    (P::Object, REAL, Mesh(0))
                ]
            ),
        ]
    );
}

#[test]
fn the_clip_method_picks_pipeline_and_world() {
    let scene = Scene::default();
    let frame = |clip| {
        FrameState::new(&scene, Stage::Oblique, 1.4, 1.6).with_clip(ClipChoice::Forced(clip))
    };
    let options = |clip_distance| PlanOptions {
        width: WIDTH,
        height: HEIGHT,
        clip_distance,
        cull: true,
        method: ReflectionMethod::Stencil,
        ..PlanOptions::new(0, 0)
    };
    let reflected = |plan: &FramePlan| {
        let d = &plan.passes[0].draws[1];
        (d.pipeline, d.world)
    };
    let m = meshes();
    let distance = build(&frame(ClipMethod::ClipDistance), &m, &options(true));
    assert_eq!(reflected(&distance), (P::ReflectedClipDistance, MIRRORED));
    let no_distances = build(&frame(ClipMethod::ClipDistance), &m, &options(false));
    assert_eq!(reflected(&no_distances), (P::ReflectedDiscard, MIRRORED));
    let discard = build(&frame(ClipMethod::Discard), &m, &options(true));
    assert_eq!(reflected(&discard), (P::ReflectedDiscard, MIRRORED));
    assert_eq!(discard.clip_method, Some(ClipMethod::Discard));
}

#[test]
fn instances_are_grouped_by_mesh_and_ranges_index_the_array() {
    let mut scene = Scene::teapots(9);
    scene.meshes.push(MeshSource::Teapot);
    for (i, object) in scene.objects.iter_mut().enumerate() {
        object.mesh = i % 2;
    }
    let frame = FrameState::new(&scene, Stage::Mirror, 1.4, 1.6);
    let two = vec![meshes()[0], meshes()[0]];
    let plan = build(
        &frame,
        &two,
        &PlanOptions {
            width: WIDTH,
            height: HEIGHT,
            clip_distance: true,
            cull: false,
            method: ReflectionMethod::Stencil,
            ..PlanOptions::new(0, 0)
        },
    );
    let draws = &plan.passes[0].draws;
    // Reflected mesh 0, reflected mesh 1, real mesh 0, real mesh 1.
    assert_eq!(draws.len(), 4);
    assert_eq!(plan.instance_count(), 1 + 18);
    for d in draws {
        let Geometry::Mesh(m) = d.geometry else {
            panic!("no ground in stage 1")
        };
        for k in d.instances.clone() {
            let object = plan.instance_objects[k as usize - 1] as usize;
            assert_eq!(frame.object_meshes[object], m);
        }
    }
    assert_eq!(draws[0].instances, 1..6);
    assert_eq!(draws[1].instances, 6..10);
}

use crate::scene::MeshSource;

#[test]
fn culling_skips_objects_out_of_view_and_keeps_the_rest() {
    let mut scene = Scene::default();
    let mut behind = scene.objects[0];
    behind.position = DVec3::new(0.0, 0.0, 8.0); // behind the camera
    scene.objects.push(behind);
    let culled = plan_of(&scene, Stage::Oblique, 1.4, true);
    // The ground and the teapot in front.
    assert_eq!(culled.stats.main.instances, 2);
    assert_eq!(culled.stats.main.skipped, 1);
    // Its mirror image is behind the camera too.
    assert_eq!(culled.stats.reflection.skipped, 1);
    let unculled = plan_of(&scene, Stage::Oblique, 1.4, false);
    assert_eq!(unculled.stats.main.instances, 3);
    assert_eq!(unculled.stats.main.skipped, 0);
}

#[test]
fn a_submerged_object_is_reflected_in_stage_3_but_not_in_stage_4() {
    // t = 0: the teapot is wholly under the floor.
    let scene = Scene::default();
    let stage3 = plan_of(&scene, Stage::Stencil, 0.0, true);
    assert_eq!(stage3.stats.reflection.instances, 2); // the mask and the mirrored teapot
    let stage4 = plan_of(&scene, Stage::Oblique, 0.0, true);
    assert_eq!(stage4.stats.reflection.instances, 1); // the mask alone
    assert_eq!(stage4.stats.reflection.skipped, 1);
}

#[test]
fn the_reflection_is_scissored_to_the_mirror() {
    let plan = plan_of(&Scene::default(), Stage::Oblique, 1.4, true);
    let rect = plan.stats.mirror_rect.expect("the mirror is on screen");
    assert!(rect.area() < PixelRect::full(WIDTH, HEIGHT).area());
    assert!(plan.passes[0].draws.iter().all(|d| d.scissor == Some(rect)));
    assert!(plan.passes[1].draws.iter().all(|d| d.scissor.is_none()));
    let unculled = plan_of(&Scene::default(), Stage::Oblique, 1.4, false);
    assert!(unculled
        .passes
        .iter()
        .all(|p| p.draws.iter().all(|d| d.scissor.is_none())));
}

#[test]
fn no_reflection_pass_without_a_mirror_in_front_or_on_screen() {
    let mut below = Scene::default();
    below.camera.eye = DVec3::new(0.0, -1.6, 1.0);
    below.camera.look_at = DVec3::new(0.0, -1.0, -3.0);
    let plan = plan_of(&below, Stage::Oblique, 1.4, true);
    assert_eq!(shape(&plan)[0].0, PassKind::Single);
    assert_eq!(plan.passes.len(), 1);
    // Looking away from the mirror: it is off screen.
    let mut away = Scene::default();
    away.camera.look_at = DVec3::new(0.0, 1.0, 5.0);
    let plan = plan_of(&away, Stage::Oblique, 1.4, true);
    assert_eq!(plan.passes.len(), 1);
    assert_eq!(plan.stats.mirror_rect, None);
    assert!(plan.passes[0]
        .draws
        .iter()
        .all(|d| d.geometry != Geometry::MirrorQuad));
    // Unculled, the seed's two passes stay.
    assert_eq!(plan_of(&below, Stage::Oblique, 1.4, false).passes.len(), 2);
}

#[test]
fn a_grid_of_teapots_is_culled_to_what_the_mirror_shows() {
    // The grid over the seed's 4×4 quad, the mirror shrunk to its middle 2×2: the reflections of
    // the outer teapots fall outside the mirror's portal.
    let mut scene = Scene::teapots(100);
    scene.reflector.origin += DVec3::new(1.0, 0.0, -1.0);
    scene.reflector.u_edge *= 0.5;
    scene.reflector.v_edge *= 0.5;
    let plan = plan_of(&scene, Stage::Oblique, 0.3, true);
    let s = plan.stats;
    assert_eq!(s.main.instances + s.main.skipped, 1 + 100);
    assert!(s.reflection.skipped > 0, "{s:?}");
    assert!(s.reflection.instances < s.main.instances, "{s:?}");
}

#[test]
fn the_texture_method_draws_the_reflection_into_its_texture_then_the_frame_in_one_pass() {
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 1.4, 1.6);
    let plan = build(
        &frame,
        &meshes(),
        &PlanOptions {
            width: WIDTH,
            height: HEIGHT,
            clip_distance: true,
            cull: true,
            method: ReflectionMethod::Texture,
            ..PlanOptions::new(0, 0)
        },
    );
    let kinds: Vec<PassKind> = plan.passes.iter().map(|p| p.kind).collect();
    assert_eq!(kinds, [PassKind::ReflectionTexture, PassKind::Single]);
    // No mask: the texture's stencil is cleared inside the mask everywhere.
    let reflection = &plan.passes[0].draws;
    assert_eq!(reflection.len(), 1);
    assert_eq!(
        (reflection[0].pipeline, reflection[0].world),
        (P::ReflectedMasked, MIRRORED_OBLIQUE)
    );
    assert!(reflection[0].scissor.is_some());
    let main: Vec<PipelineId> = plan.passes[1].draws.iter().map(|d| d.pipeline).collect();
    assert_eq!(main, [P::MirrorSampled, P::Object]);
    // The texture pass keeps nothing but colour.
    let ops = PassKind::ReflectionTexture.ops(true);
    assert_eq!(ops.color, (LoadOp::Clear, StoreOp::Store));
    assert_eq!(ops.stencil.1, StoreOp::DontCare);
}

#[test]
fn a_scissor_scaled_to_the_reflection_texture_keeps_every_pixel_it_covered() {
    let r = crate::culling::PixelRect {
        x: 101,
        y: 33,
        width: 57,
        height: 20,
    };
    let half = r.scaled((860, 540), (430, 270));
    assert_eq!((half.x, half.y), (50, 16));
    // 101..158 → 50.5..79 → 50..79; 33..53 → 16.5..26.5 → 16..27.
    assert_eq!((half.width, half.height), (29, 11));
    let same = r.scaled((860, 540), (860, 540));
    assert_eq!(same, r);
}

fn recursive_plan(scene: &Scene, depth: u32) -> FramePlan {
    let frame =
        FrameState::new(scene, Stage::Oblique, 0.5, WIDTH as f32 / HEIGHT as f32).with_depth(depth);
    plan_of_frame(&frame, true)
}

fn facing_mirrors() -> Scene {
    let path = crate::assets::asset_dir().join("scenes/facing-mirrors.toml");
    crate::scene_file::load(&path).unwrap()
}

/// The hall of mirrors at depth 3, in one pass: each level's objects, then its mirror entered,
/// cleared, looked through and left, nested; the stencil reference counts the levels, the clear
/// records them in the high bits; odd levels draw mirrored, even ones not.
#[test]
fn the_recursion_nests_enter_clear_view_and_leave_per_level() {
    let plan = recursive_plan(&facing_mirrors(), 3);
    assert_eq!(plan.passes.len(), 1);
    assert_eq!(plan.passes[0].kind, PassKind::Single);
    let draws: Vec<(PipelineId, u32, Option<u32>)> = plan.passes[0]
        .draws
        .iter()
        .map(|d| {
            let mirror = (d.geometry == MirrorQuad).then_some(d.instances.start);
            (d.pipeline, d.stencil_reference, mirror)
        })
        .collect();
    // The camera faces the first mirror (instance 0); the second is behind it. The clear is a
    // triangle over the target, cut by the scissor and the stencil: no mirror's quad.
    let expected = vec![
        (P::Object, 1, None),
        (P::MirrorEnter, 0, Some(0)),
        (P::MirrorClear, 0x11, None),
        (P::ReflectedMasked, 1, None),
        (P::MirrorEnter, 1, Some(1)),
        (P::MirrorClear, 0x22, None),
        (P::LevelMasked, 2, None),
        (P::MirrorEnter, 2, Some(0)),
        (P::MirrorClear, 0x33, None),
        (P::ReflectedMasked, 3, None),
        // Level 3's mirror is drawn, not looked through: the depth is reached.
        (P::MirrorEnter, 3, Some(1)),
        (P::MirrorClear, 0x44, None),
        (P::MirrorLeave, 4, Some(1)),
        (P::MirrorLeave, 3, Some(0)),
        (P::MirrorLeave, 2, Some(1)),
        (P::MirrorLeave, 1, Some(0)),
    ];
    assert_eq!(draws, expected);
    assert_eq!(plan.stats.reflections_per_level(), &[1, 1, 1]);
    assert!(plan.stats.recursive);
    assert_eq!(plan.instance_count(), 2 + 4);
    // Each view's scissor lies inside its parent's.
    let scissors: Vec<PixelRect> = plan.passes[0]
        .draws
        .iter()
        .filter(|d| d.pipeline == P::MirrorEnter)
        .map(|d| d.scissor.unwrap())
        .collect();
    for pair in scissors.windows(2) {
        assert_eq!(pair[1].intersect(&pair[0]), Some(pair[1]), "{scissors:?}");
        assert!(pair[1].area() < pair[0].area());
    }
}

/// The views' worlds: each the product of the reflections along its path, lit by the light
/// reflected the same way, clipped at its mirror's image.
#[test]
fn each_views_world_is_the_product_of_its_reflections() {
    let scene = facing_mirrors();
    let plan = recursive_plan(&scene, 2);
    let frame = FrameState::new(&scene, Stage::Oblique, 0.5, WIDTH as f32 / HEIGHT as f32);
    let world_of = |pipeline: PipelineId| {
        let draw = plan.passes[0]
            .draws
            .iter()
            .find(|d| d.pipeline == pipeline)
            .unwrap();
        plan.worlds[draw.world.index()]
    };
    let (a, b) = (frame.mirrors[0].reflection, frame.mirrors[1].reflection);
    for (pipeline, transform) in [(P::ReflectedMasked, a), (P::LevelMasked, a * b)] {
        let world = world_of(pipeline);
        let got = glam::Mat4::from_cols_array(&world.world_transform);
        assert!(
            got.abs_diff_eq(transform.as_mat4(), 1e-5),
            "{pipeline:?}: {got}"
        );
        let light = transform.transform_point3(frame.light).as_vec3();
        assert!(Vec3::from_slice(&world.light_position[..3]).abs_diff_eq(light, 1e-4));
        // The clip plane passes through the image of the mirror the view is seen through.
        let mirror = if pipeline == P::ReflectedMasked { 0 } else { 1 };
        let parent = if pipeline == P::ReflectedMasked {
            glam::DMat4::IDENTITY
        } else {
            a
        };
        let plane = glam::Vec4::from_array(world.clip_plane).as_dvec4();
        for corner in frame.mirrors[mirror].corners {
            let image = parent.transform_point3(corner);
            assert!(plane.dot(image.extend(1.0)).abs() < 1e-4);
        }
        // And keeps the virtual world beyond it: the teapot's image is on its positive side.
        let teapot = frame.objects()[0]
            .model()
            .as_dmat4()
            .transform_point3(glam::DVec3::ZERO);
        assert!(plane.dot(transform.transform_point3(teapot).extend(1.0)) > 0.0);
    }
}

/// A mirror seen from behind is drawn first, over the clear colour, and entered by no view.
#[test]
fn a_mirror_seen_from_behind_is_drawn_first_and_not_looked_through() {
    let mut scene = Scene::default();
    scene.camera.eye = DVec3::new(0.0, -2.0, 1.0);
    scene.camera.look_at = DVec3::new(0.0, -1.5, -3.0);
    let plan = recursive_plan(&scene, 2);
    let draws = &plan.passes[0].draws;
    assert_eq!(draws[0].pipeline, P::MirrorBlended);
    assert!(draws.iter().all(|d| d.pipeline != P::MirrorEnter));
    assert_eq!(plan.stats.reflections_per_level(), &[] as &[u32]);
}

/// A box of mirrors (four walls, floor and ceiling) seen from inside: every
/// view sees a mirror, and at depth 8 there are more views than a frame draws.
fn mirror_box() -> Scene {
    use crate::scene::{Mirror, Reflector};
    let mirror = |centre: DVec3, turn: Vec3, size| Mirror {
        reflector: Reflector::placed(centre, turn, size),
        texture: None,
    };
    let wall = |centre, turn| mirror(centre, Vec3::new(0.0, turn, 0.0), [6.0, 3.0]);
    let mut scene = Scene {
        reflector: wall(DVec3::new(0.0, 0.0, -3.0), 0.0).reflector,
        ..Scene::default()
    };
    scene.more_mirrors = vec![
        wall(DVec3::new(0.0, 0.0, 3.0), 180.0),
        wall(DVec3::new(-3.0, 0.0, 0.0), 90.0),
        wall(DVec3::new(3.0, 0.0, 0.0), -90.0),
        mirror(
            DVec3::new(0.0, -1.5, 0.0),
            Vec3::new(-90.0, 0.0, 0.0),
            [6.0, 6.0],
        ),
        mirror(
            DVec3::new(0.0, 1.5, 0.0),
            Vec3::new(90.0, 0.0, 0.0),
            [6.0, 6.0],
        ),
    ];
    scene.camera.eye = DVec3::new(0.5, 0.0, 0.8);
    scene.camera.look_at = DVec3::new(-3.0, -0.3, -3.0);
    scene.objects[0].jump = None;
    scene
}

/// The box of mirrors at depth 8 has more views than a frame draws. The budget keeps the
/// shallow ones: every mirror region at a level above the deepest one drawn is looked through
/// (the first wall's subtree does not starve its siblings), and the views drawn are the budget.
#[test]
fn past_the_budget_of_views_the_deepest_are_dropped_first() {
    let scene = mirror_box();
    let plan = recursive_plan(&scene, 8);
    let stats = plan.stats;
    let views: u32 = stats.reflections.iter().sum();
    assert!(stats.over_budget > 0, "the box fits the budget: {stats:?}");
    assert_eq!(views as usize, MAX_VIEWS);
    let deepest = stats.reflections_per_level().len() as u32;
    assert!(deepest >= 3, "{:?}", stats.reflections_per_level());
    for level in 1..deepest {
        let entered = plan.passes[0]
            .draws
            .iter()
            .filter(|d| d.pipeline == P::MirrorEnter && d.stencil_reference == level - 1)
            .count() as u32;
        assert_eq!(
            entered,
            stats.reflections[level as usize - 1],
            "level {level}: {entered} regions, {:?} views",
            stats.reflections_per_level()
        );
    }
}

/// A mirror region as the draws show it: its level, its scissor's area, and whether a view is
/// drawn through it (in the box every view enters a mirror, so a region whose leave follows its
/// clear has none).
fn regions_drawn(plan: &FramePlan) -> Vec<(u32, u64, bool)> {
    let draws = &plan.passes[0].draws;
    let mut regions = Vec::new();
    for (i, draw) in draws.iter().enumerate() {
        if draw.pipeline == P::MirrorEnter {
            let level = draw.stencil_reference + 1;
            let after_clear = &draws[i + 2];
            let empty =
                after_clear.pipeline == P::MirrorLeave && after_clear.stencil_reference == level;
            regions.push((level, draw.scissor.unwrap().area(), !empty));
        }
    }
    regions
}

/// Where the budget runs out, the regions that cover the most pixels get the last views, though
/// a smaller one comes first in the mirrors' order.
#[test]
fn past_the_budget_of_views_the_largest_regions_are_kept() {
    let plan = recursive_plan(&mirror_box(), 8);
    let stats = plan.stats;
    let regions = regions_drawn(&plan);
    for (level, &views) in stats.reflections_per_level().iter().enumerate() {
        let level = level as u32 + 1;
        let seen = regions.iter().filter(|r| r.0 == level && r.2).count();
        assert_eq!(
            seen as u32, views,
            "level {level}: the draws show {seen} views"
        );
    }
    let last = stats.reflections_per_level().len() as u32;
    let at_last: Vec<(u64, bool)> = regions
        .iter()
        .filter(|r| r.0 == last)
        .map(|r| (r.1, r.2))
        .collect();
    let kept = at_last.iter().filter(|r| r.1).map(|r| r.0);
    let dropped = at_last.iter().filter(|r| !r.1).map(|r| r.0);
    let smallest_kept = kept.min().expect("a view at the last level");
    let largest_dropped = dropped.max().expect("a region dropped at the last level");
    assert!(
        smallest_kept >= largest_dropped,
        "level {last}: a view of {smallest_kept} px kept, a region of {largest_dropped} px dropped"
    );
    // The mirrors' order would have kept others: a dropped region precedes a kept one.
    let first_dropped = at_last.iter().position(|r| !r.1).unwrap();
    assert!(
        at_last[first_dropped..].iter().any(|r| r.1),
        "the kept regions are the first ones, as the mirrors' order would keep"
    );
}

/// A frame whose objects do not fit the device's storage buffer is refused in one line before
/// anything is recorded; one that fits grows a slot no further than the limit.
#[test]
fn the_instances_are_held_to_the_storage_buffer_range() {
    let plan = plan_of(&Scene::teapots(10), Stage::Oblique, 0.5, false);
    let (objects, listed) = (plan.object_count(), plan.instance_count());
    assert_eq!(objects, 11);
    assert!(listed > objects, "{listed} instances");
    let err = plan.check_instances(objects - 1).unwrap_err().to_string();
    assert!(err.contains(&format!("has {objects} objects")), "{err}");
    assert!(!err.contains('\n'), "{err}");
    plan.check_instances(objects).unwrap();
    // Exactly at the limit: the objects grow to the limit, not to the next power of two past it
    // (16), which would pass the device's range.
    let held = FrameSizes {
        objects: 1,
        instances: 1,
        ..FrameSizes::INITIAL
    };
    let needed = FrameSizes::of(&plan);
    let grown = held.grown(&needed, objects).unwrap();
    assert_eq!(grown.objects, objects);
    assert_eq!(grown.instances, listed.next_power_of_two());
    let grown = held.grown(&needed, 1 << 20).unwrap();
    assert_eq!(grown.objects, objects.next_power_of_two());
    assert_eq!(grown.grown(&needed, 1 << 20), None, "it fits once grown");
    assert_eq!(FramePlan::instances_within(144 * 1000 + 143), 1000);
}
