//! Mirrors of the texture method in the recursive frame: each view through one is drawn into a
//! reflection texture of its own, in a pass before the pass that samples it, and its quad samples
//! that texture where its parent's level is; stencil-method mirrors inside it recurse in its own
//! stencil. Mixed methods nest both ways.

use super::super::*;
use super::{HEIGHT, WIDTH};
use crate::scene::{ReflectionMethod as Method, Scene};

fn floor_and_wall() -> Scene {
    let path = crate::assets::asset_dir().join("scenes/floor-and-wall.toml");
    crate::scene_file::load(&path).unwrap()
}

fn plan_with(scene: &Scene, depth: u32, method: Method) -> FramePlan {
    let frame =
        FrameState::new(scene, Stage::Oblique, 0.5, WIDTH as f32 / HEIGHT as f32).with_depth(depth);
    let options = PlanOptions {
        method,
        ..PlanOptions::new(WIDTH, HEIGHT)
    };
    checked(&frame, &super::meshes(), &options).unwrap()
}

/// Every sampled target was drawn by an earlier pass, and none is sampled in the pass that
/// draws it; every slot is drawn once.
fn assert_drawn_before_sampled(plan: &FramePlan) {
    let mut drawn = vec![false; plan.reflection_targets.len()];
    for pass in &plan.passes {
        for draw in &pass.draws {
            if let Some(slot) = draw.reflection {
                assert!(
                    drawn[slot as usize],
                    "slot {slot} sampled before it is drawn"
                );
                let own = pass.kind == PassKind::ReflectionTexture && pass.slot == slot;
                assert!(!own, "slot {slot} sampled in its own pass");
            }
        }
        if pass.kind == PassKind::ReflectionTexture {
            assert!(!drawn[pass.slot as usize], "slot {} drawn twice", pass.slot);
            drawn[pass.slot as usize] = true;
            assert_eq!(pass.size, plan.reflection_targets[pass.slot as usize]);
        }
    }
    assert!(drawn.iter().all(|&d| d), "every slot is drawn");
}

#[test]
fn every_view_through_a_textured_mirror_is_its_own_pass_before_its_sampler() {
    let plan = plan_with(&floor_and_wall(), 3, Method::Texture);
    assert_drawn_before_sampled(&plan);
    // Each view the stencil method draws is a texture here: 2 at level 1, 2 at level 2 (the
    // last level's mirrors show their texture over the clear colour, as in the stencil frame).
    let stencil = plan_with(&floor_and_wall(), 3, Method::Stencil);
    assert_eq!(
        plan.stats.reflections_per_level(),
        stencil.stats.reflections_per_level()
    );
    let views: u32 = plan.stats.reflections_per_level().iter().sum();
    assert_eq!(plan.reflection_targets.len(), views as usize);
    let frame = plan.passes.last().unwrap();
    assert_eq!(frame.kind, PassKind::Single);
    let sampled: Vec<u32> = frame.draws.iter().filter_map(|d| d.reflection).collect();
    assert_eq!(
        sampled.len(),
        2,
        "the camera samples its two mirrors' textures"
    );
    // A texture pass clears its stencil to its view's level; its quads test the parent's.
    for pass in plan
        .passes
        .iter()
        .filter(|p| p.kind == PassKind::ReflectionTexture)
    {
        assert!(pass.clears.stencil >= 1);
        for d in pass.draws.iter().filter(|d| d.reflection.is_some()) {
            assert_eq!(d.pipeline, PipelineId::MirrorSampledLevel);
            assert_eq!(d.stencil_reference & LEVEL_BITS, pass.clears.stencil);
            assert_eq!(d.stencil_reference >> 4, pass.clears.stencil + 1);
        }
        // Every block drawn into it carries its size and writes blur factors.
        let size = crate::gpu_data::target_size(pass.size.0, pass.size.1);
        for d in &pass.draws {
            let world = &plan.worlds[d.world.index()];
            assert_eq!(world.target_size, size);
            assert_eq!(world.writes_blur, 1);
        }
    }
}

#[test]
fn methods_mix_both_ways_in_the_recursion() {
    for (floor, wall) in [
        (Method::Texture, Method::Stencil),
        (Method::Stencil, Method::Texture),
    ] {
        let mut scene = floor_and_wall();
        scene.mirror_mut(0).method = Some(floor);
        scene.mirror_mut(1).method = Some(wall);
        // The frame's method is the other one: each mirror's own choice wins.
        let plan = plan_with(&scene, 3, Method::Stencil);
        assert_drawn_before_sampled(&plan);
        let textured = usize::from(wall == Method::Texture);
        for pass in &plan.passes {
            for d in pass
                .draws
                .iter()
                .filter(|d| d.geometry == Geometry::MirrorQuad)
            {
                let mirror = d.instances.start as usize;
                match d.pipeline {
                    PipelineId::MirrorSampledLevel => assert_eq!(mirror, textured),
                    PipelineId::MirrorEnter | PipelineId::MirrorLeave => {
                        // The last level shows any mirror's texture over the clear colour.
                        let last = d.stencil_reference & LEVEL_BITS >= 3;
                        assert!(mirror != textured || last, "{floor:?}/{wall:?}");
                    }
                    _ => {}
                }
            }
        }
        // A stencil mirror seen in a textured view recurses inside that view's texture.
        let inside = plan
            .passes
            .iter()
            .filter(|p| p.kind == PassKind::ReflectionTexture)
            .any(|p| {
                p.draws
                    .iter()
                    .any(|d| d.pipeline == PipelineId::MirrorEnter)
            });
        assert!(
            inside,
            "{floor:?}/{wall:?}: a stencil region inside a texture"
        );
    }
}

#[test]
fn a_rough_textured_mirror_gets_its_pyramid_and_its_lobe_in_the_recursion() {
    let mut scene = floor_and_wall();
    scene.mirror_mut(0).roughness = 0.5;
    scene.mirror_mut(0).method = Some(Method::Texture);
    let plan = plan_with(&scene, 2, Method::Stencil);
    assert_drawn_before_sampled(&plan);
    let lobe = crate::gloss::lobe_angle(0.5);
    let mut rough_slots = Vec::new();
    for pass in &plan.passes {
        for d in pass.draws.iter().filter(|d| d.reflection.is_some()) {
            assert_eq!(d.instances.start, 0, "only the floor is textured");
            assert_eq!(plan.worlds[d.world.index()].lobe_angle, lobe);
            rough_slots.push(d.reflection.unwrap());
        }
    }
    assert!(!rough_slots.is_empty());
    for slot in rough_slots {
        let levels = plan
            .passes
            .iter()
            .filter(|p| p.kind == PassKind::Downsample && p.slot == slot)
            .count();
        let size = plan.reflection_targets[slot as usize];
        assert_eq!(
            levels as u32,
            crate::gloss::pyramid_levels(size.0, size.1) - 1
        );
    }
}

#[test]
fn a_rough_mirror_of_the_stencil_method_is_refused_naming_it() {
    let mut scene = floor_and_wall();
    scene.mirror_mut(1).roughness = 0.5;
    let frame = FrameState::new(&scene, Stage::Oblique, 0.5, 1.6).with_depth(2);
    let err = checked(&frame, &super::meshes(), &PlanOptions::new(WIDTH, HEIGHT)).unwrap_err();
    let line = err.to_string();
    assert!(line.contains("mirror 2 is rough"), "{line}");
    scene.mirror_mut(1).method = Some(Method::Texture);
    let frame = FrameState::new(&scene, Stage::Oblique, 0.5, 1.6).with_depth(2);
    assert!(checked(&frame, &super::meshes(), &PlanOptions::new(WIDTH, HEIGHT)).is_ok());
}
