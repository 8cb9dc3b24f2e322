//! Faults injected at the allocation and submission boundaries (`vk::faults`): every failure
//! while a renderer is built, and a device lost at a frame's submission, ends in an error that
//! names the call, leaks nothing (the validation layer reports any object left at device
//! destruction, and any such report fails the test) and never hangs.

mod common;

use std::sync::Arc;

use common::*;
use planar_reflector::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};
use planar_reflector::vk::faults::Faults;
use planar_reflector::vk::ContextOptions;

fn settings() -> OffscreenSettings {
    OffscreenSettings {
        width: 64,
        height: 40,
        stencil_readback: true,
        ..OffscreenSettings::default()
    }
}

fn with_faults<T>(
    faults: &Arc<Faults>,
    f: impl FnOnce(&Arc<planar_reflector::vk::Context>) -> T,
) -> T {
    let options = ContextOptions {
        faults: Some(faults.clone()),
        ..ContextOptions::default()
    };
    with_validated_context_options(options, f)
}

/// What building a renderer and drawing one frame take, counted on a run without failures.
fn counts() -> (u64, u64, u64) {
    let faults = Arc::new(Faults::new(None, None));
    let (after_build, after_frame_submits) = with_faults(&faults, |ctx| {
        let mut r =
            OffscreenRenderer::new(ctx.clone(), settings(), &seed_assets(&seed_texture())).unwrap();
        let built = (faults.allocations(), faults.submits());
        r.render(&Scene::default(), Stage::Oblique, 0.5).unwrap();
        (built, faults.submits())
    });
    (after_build.0, after_build.1, after_frame_submits)
}

#[test]
fn every_allocation_failure_while_building_a_renderer_is_named_and_leaks_nothing() {
    let (allocations, _, _) = counts();
    assert!(allocations >= 8, "only {allocations} allocations counted");
    for k in 1..=allocations {
        let faults = Arc::new(Faults::new(Some(k), None));
        let err = with_faults(&faults, |ctx| {
            OffscreenRenderer::new(ctx.clone(), settings(), &seed_assets(&seed_texture()))
                .err()
                .unwrap_or_else(|| panic!("allocation {k} failed and the renderer was still built"))
        });
        let text = err.to_string();
        assert!(
            text.contains("allocating device memory")
                && text.contains("ERROR_OUT_OF_DEVICE_MEMORY"),
            "allocation {k}: {text}"
        );
    }
}

#[test]
fn a_lost_device_while_uploading_fails_the_build_and_leaks_nothing() {
    let (_, submits, _) = counts();
    assert!(submits >= 1, "the build submits its uploads");
    for k in 1..=submits {
        let faults = Arc::new(Faults::new(None, Some(k)));
        let err = with_faults(&faults, |ctx| {
            OffscreenRenderer::new(ctx.clone(), settings(), &seed_assets(&seed_texture()))
                .err()
                .expect("the upload's submission failed")
        });
        assert!(err.to_string().contains("vkQueueSubmit"), "{err}");
    }
}

#[test]
fn a_lost_device_at_a_frame_ends_it_with_an_error_and_no_hang() {
    let (_, build_submits, _) = counts();
    let faults = Arc::new(Faults::new(None, Some(build_submits + 2)));
    with_faults(&faults, |ctx| {
        let mut r =
            OffscreenRenderer::new(ctx.clone(), settings(), &seed_assets(&seed_texture())).unwrap();
        // The first frame is drawn; the device is lost at the second and stays lost.
        r.render(&Scene::default(), Stage::Oblique, 0.5).unwrap();
        for attempt in 0..3 {
            let err = r
                .render(&Scene::default(), Stage::Oblique, 0.6)
                .err()
                .unwrap_or_else(|| panic!("attempt {attempt}: a frame on a lost device succeeded"));
            let text = err.to_string();
            assert!(
                text.contains("vkQueueSubmit") && text.contains("ERROR_DEVICE_LOST"),
                "{text}"
            );
        }
        // Dropping the renderer waits for nothing that was never submitted.
    });
}

/// The wgpu version's device lost between frames (destroyed, as a driver reset would lose it):
/// the next frames end in an error naming the loss, with no hang and no panic.
#[test]
fn a_lost_wgpu_device_ends_each_frame_with_an_error_and_no_hang() {
    use planar_reflector::frame::FrameState;
    use planar_reflector::wgpu_renderer::{WgpuRenderer, WgpuSettings};
    let settings = WgpuSettings {
        width: 64,
        height: 40,
        samples: 4,
        stencil_readback: false,
        render: RenderOptions::default(),
    };
    let mut r = WgpuRenderer::new(None, true, settings, &seed_assets(&seed_texture()), &[])
        .expect("wgpu on a Vulkan adapter");
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 0.5, 64.0 / 40.0);
    r.render_frame(&frame).expect("a frame before the loss");
    r.lose_device();
    for _ in 0..3 {
        let err = r
            .render_frame(&frame)
            .err()
            .expect("a frame after the loss");
        let text = err.to_string();
        assert!(text.starts_with("wgpu: the device was lost: "), "{text}");
    }
}
