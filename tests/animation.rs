//! The GPU's animation (`shaders/animate.comp`, `animate.wgsl`) against the CPU's same
//! arithmetic (`planar_reflector::animation`): the instances each backend's draws read, read
//! back, are the CPU's evaluation of the frame, to the bit in Vulkan and within an ulp in wgpu
//! (WGSL cannot forbid fused multiply-adds), for jumping teapots ten million units from the
//! origin; a later frame of the same objects animates without uploading them again, and a
//! change to the objects reaches the GPU. An animation from the wrong objects is caught.

use std::sync::Arc;

use crate::common::*;
use glam::DVec3;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::Context;
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::gpu_data::InstanceData;
use planar_reflector::plan::{Cull, FramePlan};
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 320;
const H: u32 = 200;

/// A jumping grid, far from the origin, the eye not on any f32 value.
fn far_grid() -> Scene {
    let mut scene = Scene::teapots(300);
    scene.translate(DVec3::new(1.0e7 + 0.3, 0.1, -3.0e6 - 0.7));
    scene
}

fn frame(scene: &Scene, time: f32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, time, W as f32 / H as f32)
}

/// The CPU's evaluation of `plan`'s instances: the quads, then every object.
fn expected(plan: &FramePlan) -> Vec<InstanceData> {
    plan.objects_with_quads().collect()
}

/// The largest difference between two instance arrays, in units in the last place of f32.
fn ulps(a: &[InstanceData], b: &[InstanceData]) -> u32 {
    assert_eq!(a.len(), b.len());
    let floats = |v: &[InstanceData]| bytemuck::cast_slice::<InstanceData, f32>(v).to_vec();
    let order = |x: f32| {
        let bits = x.to_bits() as i32;
        if bits < 0 {
            i32::MIN - bits
        } else {
            bits
        }
    };
    floats(a)
        .iter()
        .zip(floats(b))
        .map(|(x, y)| order(*x).abs_diff(order(y)))
        .max()
        .unwrap_or(0)
}

fn vulkan_instances(
    r: &mut OffscreenRenderer,
    frame: &FrameState,
) -> (Vec<InstanceData>, Vec<InstanceData>) {
    let plan = r.plan(frame).unwrap();
    r.render_planned(&plan).unwrap();
    let gpu = r.gpu_instances(plan.object_count()).unwrap();
    (gpu, expected(&plan))
}

#[test]
fn vulkan_animates_every_object_to_the_cpus_bits_far_from_the_origin() {
    let mut scene = far_grid();
    let assets = assets_of(&scene);
    with_validated_context(|ctx| {
        let mut r = offscreen_sized(ctx, &assets);
        for cull in [Cull::Off, Cull::Gpu] {
            r.set_cull(cull);
            for time in [0.0, 0.77, 13.1, 500.25] {
                let (gpu, cpu) = vulkan_instances(&mut r, &frame(&scene, time));
                assert_eq!(ulps(&gpu, &cpu), 0, "{cull:?} at t = {time}");
            }
        }
        // The objects change: the next frame uploads them again and draws them where they are.
        scene.objects[7].position.x += 0.5;
        scene.objects[8].jump = None;
        let (gpu, cpu) = vulkan_instances(&mut r, &frame(&scene, 0.77));
        assert_eq!(ulps(&gpu, &cpu), 0, "after the objects changed");
        // The translation is the eye-relative position to within f32's rounding of it, not a
        // whole unit off as one float per coordinate would be at 10⁷.
        let quads = scene.mirror_count();
        let object = &scene.objects[7];
        let exact = object.model_f64(0.77).w_axis.truncate() - scene.camera.eye;
        let drawn = gpu[quads + 7].model().w_axis.truncate().as_dvec3();
        assert!(
            drawn.distance(exact) < 1e-5 * exact.length().max(1.0),
            "{drawn} vs {exact}"
        );
    });
}

#[test]
fn an_animation_from_the_wrong_objects_is_caught() {
    let scene = far_grid();
    let mut moved = scene.clone();
    moved.objects[3].position.z += 1.0;
    let assets = assets_of(&scene);
    with_validated_context(|ctx| {
        let mut r = offscreen_sized(ctx, &assets);
        // The frame of the moved objects, handed the original objects as its GPU data.
        let mut wrong = frame(&moved, 0.5);
        wrong.resident = frame(&scene, 0.5).resident.clone();
        let plan = r.plan(&wrong).unwrap();
        r.render_planned(&plan).unwrap();
        let gpu = r.gpu_instances(plan.object_count()).unwrap();
        let right = frame(&moved, 0.5);
        let cpu: Vec<InstanceData> = right
            .mirrors
            .iter()
            .map(|m| m.ground)
            .chain(right.objects().iter().copied())
            .collect();
        assert!(ulps(&gpu, &cpu) > 0, "the stale objects went unnoticed");
    });
}

fn offscreen_sized(ctx: &Arc<Context>, assets: &SceneAssets) -> OffscreenRenderer {
    let settings = OffscreenSettings {
        width: W,
        height: H,
        ..OffscreenSettings::default()
    };
    OffscreenRenderer::new(ctx.clone(), settings, assets).unwrap()
}

#[test]
fn wgpu_animates_every_object_within_an_ulp_of_the_cpu() {
    let mut scene = far_grid();
    let assets = assets_of(&scene);
    let settings = WgpuSettings {
        width: W,
        height: H,
        samples: 1,
        stencil_readback: false,
        indirect_first_instance: true,
        render: planar_reflector::render_options::RenderOptions::default(),
    };
    let mut r = WgpuRenderer::new(None, true, settings, &assets, &[]).unwrap();
    let mut worst = 0;
    for (step, time) in [0.0, 0.77, 13.1, 500.25].into_iter().enumerate() {
        if step == 2 {
            scene.objects[7].position.x += 0.5;
        }
        let f = frame(&scene, time);
        let plan = r.plan(&f).unwrap();
        r.render_frame(&f).unwrap();
        let gpu = r.gpu_instances(plan.object_count()).unwrap();
        worst = worst.max(ulps(&gpu, &expected(&plan)));
    }
    assert!(
        worst <= 1,
        "wgpu's instances are {worst} ulps from the CPU's"
    );
    r.finish().unwrap();
}
