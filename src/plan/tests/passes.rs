//! The passes as the backends execute them: their operations, sizes and clears, the pyramid's
//! levels, where the timestamps go, and the frames the checked plan refuses.

use glam::{DVec3, Vec3};

use super::super::*;
use super::{meshes, plan_of, HEIGHT, WIDTH};
use crate::scene::Scene;

#[test]
fn the_timestamps_split_the_frame_where_the_reflection_ends() {
    let scene = Scene::default();
    let at = |plan: &FramePlan| -> Vec<(u32, Moment)> {
        plan.timestamps.iter().map(|t| (t.index, t.at)).collect()
    };
    // Stage 3: inside the single pass, after the mask and the reflected teapot.
    let stencil = plan_of(&scene, Stage::Stencil, 1.4, true);
    let inside = Moment::InPass { pass: 0, draw: 2 };
    assert_eq!(
        at(&stencil),
        [
            (0, Moment::FrameStart),
            (1, inside),
            (2, inside),
            (3, Moment::AfterPass(0))
        ]
    );
    // Stage 4: after the reflection pass; with no pyramid, its end is where the next begins.
    let oblique = plan_of(&scene, Stage::Oblique, 1.4, true);
    assert_eq!(
        at(&oblique),
        [
            (0, Moment::FrameStart),
            (1, Moment::AfterPass(0)),
            (2, Moment::BeforePass(1)),
            (3, Moment::AfterPass(1))
        ]
    );
    // A backend that cannot write inside a pass times stage 3 as a whole.
    let frame = FrameState::new(&scene, Stage::Stencil, 1.4, WIDTH as f32 / HEIGHT as f32);
    let options = PlanOptions {
        timestamps_in_passes: false,
        ..PlanOptions::new(WIDTH, HEIGHT)
    };
    let whole = build(&frame, &meshes(), &options);
    assert_eq!(
        at(&whole),
        [(0, Moment::FrameStart), (3, Moment::AfterPass(0))]
    );
}

#[test]
fn a_rough_texture_reflection_plans_its_pyramid_at_the_textures_size() {
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 1.4, 1.6).with_roughness(0.3);
    let options = PlanOptions {
        method: ReflectionMethod::Texture,
        reflection_scale: 0.5,
        ..PlanOptions::new(WIDTH, HEIGHT)
    };
    let plan = build(&frame, &meshes(), &options);
    let texture = reflection_size(WIDTH, HEIGHT, 0.5);
    assert_eq!(texture, (430, 270));
    assert_eq!(plan.passes[0].kind, PassKind::ReflectionTexture);
    assert_eq!(plan.passes[0].size, texture);
    assert_eq!(
        plan.passes[0].clears.stencil, 1,
        "inside the mask everywhere"
    );
    // One downsample pass per level below the first, each half the one above.
    let levels: Vec<(u32, (u32, u32))> = plan.passes[1..]
        .iter()
        .take_while(|p| p.kind == PassKind::Downsample)
        .map(|p| (p.level, p.size))
        .collect();
    assert_eq!(
        levels.len() as u32,
        crate::gloss::pyramid_levels(430, 270) - 1
    );
    assert_eq!(levels[0], (1, (215, 135)));
    assert_eq!(*levels.last().unwrap(), (8, (1, 1)));
    let last = plan.passes.last().unwrap();
    assert_eq!(
        (last.kind, last.size, last.clears.stencil),
        (PassKind::Single, (WIDTH, HEIGHT), 0)
    );
    // The pyramid's end is timed after its last level.
    assert_eq!(plan.timestamps[2].at, Moment::AfterPass(levels.len()));
    // Every world block carries the frame's size, for the ground's screen position.
    let size = crate::gpu_data::target_size(WIDTH, HEIGHT);
    assert!(plan.worlds.iter().all(|w| w.target_size == size));
    // The objects are the frame's, once each after the mirror's quad, and each instance draws
    // the quad or its listed object.
    let objects: Vec<_> = plan.objects_with_quads().collect();
    assert_eq!(objects.len(), plan.object_count());
    assert_eq!(objects[0], frame.mirrors[0].ground);
    let drawn: Vec<u32> = plan.drawn_instances().collect();
    assert_eq!(drawn.len(), plan.instance_count());
    assert_eq!(drawn[0], 0);
    for (k, &object) in plan.instance_objects.iter().enumerate() {
        assert_eq!(
            objects[drawn[k + 1] as usize],
            frame.objects()[object as usize]
        );
    }
}

#[test]
fn a_multisampled_rough_reflection_keeps_its_samples_for_the_blur_resolve() {
    let options = PlanOptions {
        method: ReflectionMethod::Texture,
        reflection_scale: 0.5,
        multisampled: true,
        ..PlanOptions::new(WIDTH, HEIGHT)
    };
    let sharp = FrameState::new(&Scene::default(), Stage::Oblique, 1.4, 1.6);
    let rough = sharp.clone().with_roughness(0.3);
    let plan = build(&rough, &meshes(), &options);
    let texture = plan.passes[0].size;
    assert_eq!(plan.passes[0].kind, PassKind::ReflectionTexture);
    assert_eq!(plan.passes[0].ops.samples, StoreOp::Store);
    let resolve = &plan.passes[1];
    assert_eq!(
        (resolve.kind, resolve.level, resolve.slot, resolve.size),
        (PassKind::BlurResolve, 0, 0, texture)
    );
    assert_eq!(resolve.ops.color, (LoadOp::Load, StoreOp::Store));
    assert_eq!(
        (plan.passes[2].kind, plan.passes[2].level),
        (PassKind::Downsample, 1)
    );
    // It belongs to the pyramid: timed after the last level still.
    let levels = crate::gloss::pyramid_levels(texture.0, texture.1) as usize - 1;
    assert_eq!(plan.timestamps[2].at, Moment::AfterPass(levels + 1));
    // A sharp reflection keeps no samples; at one sample there are none to keep.
    let sharp = build(&sharp, &meshes(), &options);
    let one = PlanOptions {
        multisampled: false,
        ..options
    };
    let one_sample = build(&rough, &meshes(), &one);
    for plan in [&sharp, &one_sample] {
        assert!(plan
            .passes
            .iter()
            .all(|p| p.kind != PassKind::BlurResolve && p.ops.samples == StoreOp::DontCare));
    }
}

#[test]
fn the_checked_plan_refuses_what_the_command_line_refuses() {
    let mut scene = Scene::default();
    scene.more_mirrors.push(crate::scene::Mirror {
        reflector: crate::scene::Reflector::placed(
            DVec3::new(0.0, -0.2, -4.0),
            Vec3::ZERO,
            [4.0, 2.4],
        ),
        texture: None,
    });
    // Stage 2 draws both mirrors at depth 1, and refuses mirrors in mirrors.
    let frame = FrameState::new(&scene, Stage::Blend, 1.4, 1.6);
    assert!(checked(&frame, &meshes(), &PlanOptions::new(WIDTH, HEIGHT)).is_ok());
    let err = checked(
        &frame.with_depth(2),
        &meshes(),
        &PlanOptions::new(WIDTH, HEIGHT),
    );
    let err = err.unwrap_err();
    assert!(
        err.to_string()
            .contains("stages 1–3 show one level of reflection"),
        "{err}"
    );
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 1.4, 1.6).with_roughness(0.2);
    let err = checked(&frame, &meshes(), &PlanOptions::new(WIDTH, HEIGHT)).unwrap_err();
    assert!(err.to_string().contains("needs --method texture"), "{err}");
    let options = PlanOptions {
        max_instances: 1,
        ..PlanOptions::new(WIDTH, HEIGHT)
    };
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 1.4, 1.6);
    assert!(
        checked(&frame, &meshes(), &options).is_err(),
        "two instances, room for one"
    );
    let options = PlanOptions {
        textures: 0,
        ..PlanOptions::new(WIDTH, HEIGHT)
    };
    assert!(
        checked(&frame, &meshes(), &options).is_err(),
        "a texture it does not have"
    );
    assert!(checked(&frame, &meshes(), &PlanOptions::new(WIDTH, HEIGHT)).is_ok());
}

#[test]
fn pass_operations_are_the_cheapest_that_work() {
    for readback in [false, true] {
        for kind in PassKind::SCENE {
            let ops = kind.ops(readback);
            assert_eq!(ops.depth.1, StoreOp::DontCare, "depth is never stored");
            assert_eq!(ops.depth.0, LoadOp::Clear, "every pass clears depth");
            let stencil_kept = ops.stencil.1 == StoreOp::Store;
            // The reflection texture's stencil is its own, never read back.
            let read_back = readback && kind != PassKind::ReflectionTexture;
            assert_eq!(stencil_kept, read_back, "{kind:?}");
        }
    }
    assert_eq!(PassKind::Composition.ops(false).color.0, LoadOp::Load);
    assert_eq!(PassKind::Composition.ops(true).stencil.0, LoadOp::Load);
    assert_eq!(PassKind::Composition.ops(false).stencil.0, LoadOp::DontCare);
    assert_eq!(PassKind::Reflection.ops(false).color.1, StoreOp::Store);
}

#[test]
fn a_cleared_plan_draws_nothing_but_the_clear_colour() {
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 1.4, 1.6);
    let plan = cleared(&frame, &PlanOptions::new(WIDTH, HEIGHT));
    assert_eq!(plan.passes.len(), 1);
    let pass = &plan.passes[0];
    assert_eq!((pass.kind, pass.size), (PassKind::Single, (WIDTH, HEIGHT)));
    assert!(pass.draws.is_empty());
    assert_eq!(pass.ops.color.0, LoadOp::Clear);
    assert_eq!(pass.clears.color, frame.clear_color);
    assert_eq!(plan.stats.main.draws + plan.stats.reflection.draws, 0);
}
