//! Faults injected at the allocation and submission boundaries (`vk::faults`): every failure
//! while a renderer is built, every allocation of the first frame (where the texture method's
//! reflection targets are made), an allocation failing when a frame slot grows for a bigger
//! frame, and a device lost at a frame's submission (stencil method, rough texture method and
//! its first frame, recursion),
//! each end in an error that names the call, leak nothing (the validation layer reports any
//! object left at device destruction, and any such report fails the test) and never hang. The
//! wgpu renderer's device is lost by destroying it.

use std::sync::Arc;

use crate::common::*;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::faults::Faults;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 64;
const H: u32 = 40;

fn settings() -> OffscreenSettings {
    stencil_settings(W, H)
}

fn texture_method() -> RenderOptions {
    RenderOptions {
        method: ReflectionMethod::Texture,
        ..RenderOptions::default()
    }
}

fn at(scene: &Scene, depth: u32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32).with_depth(depth)
}

/// The seed's scene with a rough mirror, so that the texture method runs its pyramid.
fn rough_seed() -> Scene {
    let mut scene = Scene::default();
    scene.reflector.roughness = 0.5;
    scene
}

/// The hall of mirrors (`--depth 4` shows four nested images).
fn facing_mirrors() -> Scene {
    planar_reflector::scene_file::load(&scene_path("facing-mirrors.toml")).unwrap()
}

/// A renderer's settings and assets, and the frames it draws in turn.
struct Case {
    settings: OffscreenSettings,
    assets: SceneAssets,
    frames: Vec<FrameState>,
}

impl Case {
    fn seed() -> Case {
        Case {
            settings: settings(),
            assets: seed_assets(&seed_texture()),
            frames: vec![at(&Scene::default(), 1); 2],
        }
    }

    /// The rough texture method: its reflection target and pyramid.
    fn rough_texture() -> Case {
        Case {
            settings: OffscreenSettings {
                render: texture_method(),
                ..settings()
            },
            assets: seed_assets(&seed_texture()),
            frames: vec![at(&rough_seed(), 1); 2],
        }
    }

    /// The hall of mirrors at depth 2 by the texture method, its mirrors rough: a reflection
    /// texture and pyramid per view.
    fn textured_recursion() -> Case {
        let mut scene = facing_mirrors();
        for m in 0..scene.mirror_count() {
            scene.mirror_mut(m).roughness = 0.3;
        }
        Case {
            settings: OffscreenSettings {
                render: texture_method(),
                ..settings()
            },
            assets: assets_of(&scene),
            frames: vec![at(&scene, 2); 2],
        }
    }

    /// The seed's frame, then the hall of mirrors at depth 4, which grows the frame slot.
    fn recursion() -> Case {
        let scene = facing_mirrors();
        Case {
            settings: settings(),
            assets: assets_of(&scene),
            frames: vec![at(&Scene::default(), 1), at(&scene, 4)],
        }
    }

    fn build(&self, ctx: &Arc<Context>) -> planar_reflector::Result<OffscreenRenderer> {
        OffscreenRenderer::new(ctx.clone(), self.settings, &self.assets)
    }
}

fn with_faults<T>(faults: &Arc<Faults>, f: impl FnOnce(&Arc<Context>) -> T) -> T {
    let options = ContextOptions {
        faults: Some(faults.clone()),
        ..ContextOptions::default()
    };
    with_validated_context_options(options, f)
}

/// Allocations and submissions counted on a run without failures: after the build, then after
/// each of the case's frames. Checks first that each case draws what it is named for: the
/// texture case's last frame blurs (the pyramid runs), the recursion's recurses.
fn counts(case: &Case) -> Vec<(u64, u64)> {
    let faults = Arc::new(Faults::new(None, None));
    let counts = with_faults(&faults, |ctx| {
        let mut r = case.build(ctx).unwrap();
        let last = case.frames.last().unwrap();
        let plan = r.plan(last).unwrap();
        assert_eq!(
            plan.downsamples(),
            case.settings.render.method == ReflectionMethod::Texture
        );
        assert_eq!(last.recursive(), last.depth > 1);
        let mut counts = vec![(faults.allocations(), faults.submits())];
        for frame in &case.frames {
            r.render_frame(frame).unwrap();
            counts.push((faults.allocations(), faults.submits()));
        }
        counts
    });
    println!("(allocations, submissions) after the build and each frame: {counts:?}");
    counts
}

fn assert_out_of_memory(err: &planar_reflector::Error, what: &str) {
    let text = err.to_string();
    assert!(
        text.contains("allocating device memory") && text.contains("ERROR_OUT_OF_DEVICE_MEMORY"),
        "{what}: {text}"
    );
}

/// Each allocation of the build failing in turn fails the build by name.
fn every_allocation_failure_while_building(case: &Case) {
    let (allocations, _) = counts(case)[0];
    assert!(allocations >= 8, "only {allocations} allocations counted");
    for k in 1..=allocations {
        let faults = Arc::new(Faults::new(Some(k), None));
        let err = with_faults(&faults, |ctx| {
            case.build(ctx)
                .err()
                .unwrap_or_else(|| panic!("allocation {k} failed and the renderer was still built"))
        });
        assert_out_of_memory(&err, &format!("allocation {k}"));
    }
}

/// Each submission of the build failing in turn (the device lost) fails the build by name.
fn every_lost_device_while_uploading(case: &Case) {
    let (_, submits) = counts(case)[0];
    assert!(submits >= 1, "the build submits its uploads");
    for k in 1..=submits {
        let faults = Arc::new(Faults::new(None, Some(k)));
        let err = with_faults(&faults, |ctx| {
            case.build(ctx)
                .err()
                .expect("the upload's submission failed")
        });
        assert!(err.to_string().contains("vkQueueSubmit"), "{err}");
    }
}

#[test]
fn every_allocation_failure_while_building_a_renderer_is_named_and_leaks_nothing() {
    every_allocation_failure_while_building(&Case::seed());
}

#[test]
fn a_lost_device_while_uploading_fails_the_build_and_leaks_nothing() {
    every_lost_device_while_uploading(&Case::seed());
}

/// The texture method's reflection target and pyramid, built under the same faults.
#[test]
fn every_fault_while_building_the_texture_method_is_named_and_leaks_nothing() {
    let case = Case::rough_texture();
    every_allocation_failure_while_building(&case);
    every_lost_device_while_uploading(&case);
}

/// The device lost at each submission of the case's last frame: that frame and the next two
/// end in the named error, the lost device staying lost.
fn lost_device_at_the_last_frame(case: &Case) {
    lost_device_at_frame(case, case.frames.len() - 1);
}

/// The device lost at each submission of the case's frame `index` (the first frame's include
/// the reflection targets' layout transitions): that frame and the next two end in the named
/// error, the lost device staying lost.
fn lost_device_at_frame(case: &Case, index: usize) {
    let counts = counts(case);
    let before = counts[index].1;
    let submits = counts[index + 1].1 - before;
    assert!(submits >= 1, "a frame submits its commands");
    for k in 1..=submits {
        let faults = Arc::new(Faults::new(None, Some(before + k)));
        with_faults(&faults, |ctx| {
            let mut r = case.build(ctx).unwrap();
            let (drawn, rest) = case.frames.split_at(index);
            for frame in drawn {
                r.render_frame(frame).expect("a frame before the loss");
            }
            let lost = &rest[0];
            for attempt in 0..3 {
                let err = r.render_frame(lost).err().unwrap_or_else(|| {
                    panic!("submission {k}, attempt {attempt}: a frame on a lost device succeeded")
                });
                let text = err.to_string();
                assert!(
                    text.contains("vkQueueSubmit") && text.contains("ERROR_DEVICE_LOST"),
                    "{text}"
                );
            }
            // Dropping the renderer waits for nothing that was never submitted.
        });
    }
}

#[test]
fn a_lost_device_at_a_frame_ends_it_with_an_error_and_no_hang() {
    lost_device_at_the_last_frame(&Case::seed());
}

#[test]
fn a_lost_device_in_the_rough_texture_method_ends_the_frame_with_an_error() {
    lost_device_at_the_last_frame(&Case::rough_texture());
}

#[test]
fn a_lost_device_in_the_recursion_ends_the_frame_with_an_error() {
    lost_device_at_the_last_frame(&Case::recursion());
}

/// The frame slot grows (new buffers of world blocks, quads, instances and culling) for the hall of mirrors at depth
/// 4 after the seed's frame; that allocation failing ends the frame by name and leaves the
/// renderer whole: the seed's frame and then the big one draw afterwards.
#[test]
fn an_allocation_failure_when_a_frame_slot_grows_is_named_and_leaks_nothing() {
    let case = Case::recursion();
    let counts = counts(&case);
    let (seeded, grown) = (counts[1].0, counts[2].0);
    assert!(grown > seeded, "the depth-4 frame allocates: {counts:?}");
    for k in seeded + 1..=grown {
        let faults = Arc::new(Faults::new(Some(k), None));
        with_faults(&faults, |ctx| {
            let mut r = case.build(ctx).unwrap();
            r.render_frame(&case.frames[0]).unwrap();
            let err = r
                .render_frame(&case.frames[1])
                .err()
                .unwrap_or_else(|| panic!("allocation {k} failed and the frame was drawn"));
            assert_out_of_memory(&err, &format!("allocation {k}"));
            // One of the slot's four frame buffers (`renderer::frame_slot`).
            let slot_buffers = [
                "frame uniforms, quads and instance lists",
                "frame instances",
                "frame drawn instances and indirect draws",
                "frame indirect draws read back",
            ];
            assert!(
                slot_buffers.iter().any(|b| err.to_string().contains(b)),
                "{err}"
            );
            r.render_frame(&case.frames[0])
                .expect("the seed's frame after the failure");
            r.render_frame(&case.frames[1])
                .expect("the big frame, its allocation retried");
        });
    }
}

/// Each allocation of the case's first frame failing in turn (the texture method's reflection
/// targets and their pyramids, made at the first frame that draws them,
/// `ensure_reflection_targets`): that frame ends in one error naming the allocation, the
/// renderer stays whole (every frame of the case draws afterwards, the failed allocation
/// retried), and nothing leaks.
fn every_allocation_failure_at_the_first_frame(case: &Case) {
    let counts = counts(case);
    let (built, first) = (counts[0].0, counts[1].0);
    assert!(first > built, "the first frame allocates: {counts:?}");
    let mut named = Vec::new();
    for k in built + 1..=first {
        let faults = Arc::new(Faults::new(Some(k), None));
        with_faults(&faults, |ctx| {
            let mut r = case.build(ctx).unwrap();
            let err = r
                .render_frame(&case.frames[0])
                .err()
                .unwrap_or_else(|| panic!("allocation {k} failed and the frame was drawn"));
            assert_out_of_memory(&err, &format!("allocation {k}"));
            named.push(err.to_string());
            for frame in &case.frames {
                r.render_frame(frame)
                    .expect("a frame after the failure, its allocation retried");
            }
        });
    }
    println!(
        "the first frame's {} allocations failed: {named:#?}",
        first - built
    );
    // The lazily made reflection targets are among them, each named.
    assert!(
        named
            .iter()
            .any(|e| e.contains("failed for reflection texture:")),
        "{named:#?}"
    );
}

/// The rough texture method's reflection target and pyramid, made at the first frame.
#[test]
fn every_allocation_failure_at_the_texture_methods_first_frame_is_named() {
    every_allocation_failure_at_the_first_frame(&Case::rough_texture());
}

/// The hall of mirrors by the texture method: a reflection target per view, all made at the
/// first frame.
#[test]
fn every_allocation_failure_at_a_textured_recursions_first_frame_is_named() {
    every_allocation_failure_at_the_first_frame(&Case::textured_recursion());
}

/// The device lost at each submission of the texture method's first frame: the reflection
/// target's layout transition, then the frame's commands.
#[test]
fn a_lost_device_at_the_texture_methods_first_frame_ends_it_with_an_error() {
    lost_device_at_frame(&Case::rough_texture(), 0);
}

/// The wgpu renderer for `render`, validated.
fn wgpu(render: RenderOptions, assets: &SceneAssets) -> WgpuRenderer {
    let settings = WgpuSettings {
        width: W,
        height: H,
        samples: 4,
        stencil_readback: false,
        indirect_first_instance: true,
        render,
    };
    WgpuRenderer::new(None, true, settings, assets, &[]).expect("wgpu on a Vulkan adapter")
}

/// The wgpu device lost after a first `frame` (destroyed, as a driver reset would lose it): the
/// next frames end in an error naming the loss, with no hang, no panic and no validation error.
fn lost_wgpu_device(render: RenderOptions, assets: &SceneAssets, frame: &FrameState) {
    let mut r = wgpu(render, assets);
    r.render_frame(frame).expect("a frame before the loss");
    r.lose_device();
    for _ in 0..3 {
        let err = r.render_frame(frame).err().expect("a frame after the loss");
        let text = err.to_string();
        assert!(text.starts_with("wgpu: the device was lost: "), "{text}");
    }
    r.finish().unwrap();
}

#[test]
fn a_lost_wgpu_device_ends_each_frame_with_an_error_and_no_hang() {
    let assets = seed_assets(&seed_texture());
    lost_wgpu_device(Default::default(), &assets, &at(&Scene::default(), 1));
}

#[test]
fn a_lost_wgpu_device_in_the_rough_texture_method_ends_each_frame_with_an_error() {
    let assets = seed_assets(&seed_texture());
    lost_wgpu_device(texture_method(), &assets, &at(&rough_seed(), 1));
}

#[test]
fn a_lost_wgpu_device_in_the_recursion_ends_each_frame_with_an_error() {
    let scene = facing_mirrors();
    lost_wgpu_device(Default::default(), &assets_of(&scene), &at(&scene, 4));
}
