//! The Vulkan and the wgpu renderer agree on every stage at times from fully under the floor to
//! high above it, image and stencil; a broken state in one of them is caught.
//!
//! Validation: the Vulkan renderer's context runs the Khronos layer with synchronization
//! validation and fails on any error; wgpu runs with `InstanceFlags::VALIDATION`, and its own
//! errors and the Khronos layer's fail its frames and its `finish` (shown here by misuses).

use crate::common::*;
use planar_reflector::backend::vulkan::offscreen::OffscreenSettings;
use planar_reflector::backend::wgpu::{Misuse, WgpuRenderer, WgpuSettings};
use planar_reflector::compare::stencil_difference;
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::plan::{state_of, PipelineId, PipelineState, StencilUse};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

/// Mean FLIP allowed between the backends. On lavapipe (Mesa 22.3.6) the two are bit-identical
/// (mean 0) on all 20 frames; the bound is what another driver's shader compilers may add from
/// WGSL and GLSL taking different paths to SPIR-V.
const MEAN_FLIP_THRESHOLD: f32 = 0.005;
/// Pixels allowed over FLIP 0.5 between the backends (0.01 % of a frame): the mean alone would
/// let a local defect of a few thousand pixels through.
const MAX_PIXELS_OVER_HALF: usize = 12;

/// Fully under the floor, crossing it (y(t) = −1.35, −0.94), and above it.
const TIMES: [f32; 5] = [0.0, 0.25, 0.5, 1.0, 1.4];

const W: u32 = 430;
const H: u32 = 270;

fn wgpu(
    samples: u32,
    stencil_readback: bool,
    overrides: &[(PipelineId, PipelineState)],
) -> WgpuRenderer {
    let settings = WgpuSettings {
        width: W,
        height: H,
        samples,
        stencil_readback,
        indirect_first_instance: true,
        render: RenderOptions::default(),
    };
    WgpuRenderer::new(
        None,
        true,
        settings,
        &seed_assets(&seed_texture()),
        overrides,
    )
    .expect("wgpu on a Vulkan adapter")
}

#[test]
fn backends_agree_on_every_stage_and_time() {
    let mut wgpu_msaa = wgpu(4, false, &[]);
    let mut wgpu_single = wgpu(1, true, &[]);
    with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: W,
            height: H,
            ..OffscreenSettings::default()
        };
        let mut vulkan_msaa = offscreen(ctx, settings, &seed_texture());
        let mut vulkan_single = offscreen(
            ctx,
            OffscreenSettings {
                samples: 1,
                stencil_readback: true,
                ..settings
            },
            &seed_texture(),
        );
        let mut worst = 0.0f32;
        for stage in Stage::ALL {
            for time in TIMES {
                let frame = FrameState::new(&Scene::default(), stage, time, W as f32 / H as f32);
                let vulkan = vulkan_msaa.render_frame(&frame).unwrap().color;
                let other = wgpu_msaa.render_frame(&frame).unwrap().color;
                let c = compare(&vulkan, &other);
                worst = worst.max(c.mean_flip);
                assert!(
                    c.mean_flip <= MEAN_FLIP_THRESHOLD && c.count_over(0.5) <= MAX_PIXELS_OVER_HALF,
                    "stage {}, t = {time}: mean FLIP {}, {} pixels over 0.5",
                    stage.number(),
                    c.mean_flip,
                    c.count_over(0.5)
                );
                // Stencil at one sample: WebGPU cannot copy a multisampled stencil aspect.
                let vulkan_stencil = vulkan_single.render_frame(&frame).unwrap().stencil.unwrap();
                let wgpu_stencil = wgpu_single.render_frame(&frame).unwrap().stencil.unwrap();
                assert_eq!(
                    stencil_difference(&vulkan_stencil, &wgpu_stencil),
                    0,
                    "stage {}, t = {time}: stencil masks differ",
                    stage.number()
                );
            }
        }
        eprintln!("worst mean FLIP between the backends: {worst}");
    });
    wgpu_msaa.finish().unwrap();
    wgpu_single.finish().unwrap();
}

/// The test that must fail: the wgpu reflection drawn with the stencil test off (as if compare
/// were ALWAYS: the mask ignored) no longer matches the Vulkan image where the reflection reaches
/// past the quad.
#[test]
fn a_wrong_stencil_compare_in_one_backend_is_caught() {
    let mut broken = state_of(PipelineId::ReflectedMasked);
    broken.stencil = StencilUse::Off;
    let mut wgpu_broken = wgpu(4, false, &[(PipelineId::ReflectedMasked, broken)]);
    // Unculled, so that no scissor hides the leak (see `broken_stencil_offscreen`).
    wgpu_broken.set_culling(false);
    with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: W,
            height: H,
            ..OffscreenSettings::default()
        };
        let mut vulkan = offscreen(ctx, settings, &seed_texture());
        let frame = FrameState::new(&Scene::default(), Stage::Stencil, 1.4, W as f32 / H as f32);
        let c = compare(
            &vulkan.render_frame(&frame).unwrap().color,
            &wgpu_broken.render_frame(&frame).unwrap().color,
        );
        assert!(
            c.mean_flip > MEAN_FLIP_THRESHOLD && c.count_over(0.5) > MAX_PIXELS_OVER_HALF,
            "the broken state went unnoticed: mean FLIP {}, {} pixels over 0.5",
            c.mean_flip,
            c.count_over(0.5)
        );
    });
}

/// A frame after `misuse`: its error, which must name wgpu's validation and `expected`.
fn frame_after(misuse: Misuse, expected: &str) {
    let mut w = wgpu(1, false, &[]);
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 0.5, W as f32 / H as f32);
    w.render_frame(&frame).expect("a frame before the misuse");
    w.misuse(misuse);
    let err = w
        .render_frame(&frame)
        .err()
        .unwrap_or_else(|| panic!("{misuse:?} went unnoticed"));
    let text = err.to_string();
    println!("{misuse:?}: {text}");
    assert!(
        text.starts_with("wgpu: validation error: ") && text.contains(expected),
        "{misuse:?}: {text}"
    );
    assert!(w.finish().is_err(), "{misuse:?}: finish forgot the error");
}

/// The tests that must fail: wgpu-core's own validation (a write past a buffer's end) fails the
/// next frame with its message.
#[test]
fn a_wgpu_validation_error_fails_the_frame() {
    frame_after(Misuse::BufferWriteOutOfRange, "overrunning the bounds");
}

/// The Khronos layer's message, which wgpu-hal only logs, fails the next frame: a Vulkan
/// buffer of size 0 made on wgpu's device, which wgpu never sees.
#[test]
fn a_khronos_layer_error_on_the_wgpu_device_fails_the_frame() {
    frame_after(
        Misuse::ZeroSizedVulkanBuffer,
        "Khronos validation: VALIDATION [VUID-VkBufferCreateInfo-size-00912",
    );
}

/// An object left on wgpu's device when it is destroyed: the layer's report fails `finish`.
#[test]
fn an_object_left_at_the_wgpu_device_destruction_fails_finish() {
    let mut w = wgpu(1, false, &[]);
    let frame = FrameState::new(&Scene::default(), Stage::Oblique, 0.5, W as f32 / H as f32);
    w.misuse(Misuse::LeakedVulkanBuffer);
    w.render_frame(&frame)
        .expect("a leak is seen only at destruction");
    let err = w.finish().expect_err("the leaked buffer went unnoticed");
    println!("{err}");
    assert!(
        err.to_string()
            .contains("VUID-vkDestroyDevice-device-00378"),
        "{err}"
    );
}
