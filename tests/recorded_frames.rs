//! A frame recorded once and submitted again (`OffscreenRenderer`, `FramePlan::commands`): the
//! jumping scene's later frames submit the first frame's commands with only their data written
//! (the animation's time, the culling's tests), and draw what a fresh recording of each draws,
//! pixel for pixel and stencil for stencil; a change to the objects, to the culling or to the
//! mirror's place on screen records again.

use crate::common::*;
use glam::DVec3;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::plan::Cull;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 320;
const H: u32 = 200;

fn settings() -> OffscreenSettings {
    stencil_settings(W, H)
}

fn frame(scene: &Scene, time: f32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, time, W as f32 / H as f32)
}

#[test]
fn frames_submitted_again_draw_what_fresh_recordings_draw() {
    let mut scene = Scene::teapots(40);
    scene.camera.eye = DVec3::new(0.0, 0.4, 0.8);
    let assets = assets_of(&scene);
    with_validated_context(|ctx| {
        let mut reused = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        reused.set_cull(Cull::Gpu);
        let mut fresh_image = |scene: &Scene, time: f32| {
            let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
            r.set_cull(Cull::Gpu);
            let capture = r.render_frame(&frame(scene, time)).unwrap();
            assert_eq!(r.recordings(), 1);
            capture
        };
        let check = |reused: &mut OffscreenRenderer,
                     fresh: &mut dyn FnMut(&Scene, f32) -> _,
                     scene: &Scene,
                     time: f32| {
            let a = reused.render_frame(&frame(scene, time)).unwrap();
            let b: planar_reflector::capture::Capture = fresh(scene, time);
            let n = differing(&a.color, &b.color).iter().filter(|d| **d).count();
            assert_eq!(n, 0, "t = {time}: {n} pixels differ from a fresh recording");
            assert_eq!(a.stencil, b.stencil, "t = {time}: the stencil");
        };
        // The first frame uploads the objects and records; the second records without the
        // upload; every later frame of the animation submits that recording again.
        for (k, time) in [0.3, 0.7, 1.1, 1.6, 2.2].into_iter().enumerate() {
            check(&mut reused, &mut fresh_image, &scene, time);
            assert_eq!(reused.recordings(), (k as u64 + 1).min(2), "frame {k}");
        }
        // The objects change: an upload, so two recordings again, then reuse.
        scene.objects[5].position.x += 0.3;
        for time in [2.5, 2.9, 3.3] {
            check(&mut reused, &mut fresh_image, &scene, time);
        }
        assert_eq!(reused.recordings(), 4);
        // The camera moves the mirror on screen: the reflection's scissor changes.
        scene.camera.eye.x += 0.5;
        check(&mut reused, &mut fresh_image, &scene, 3.3);
        assert_eq!(reused.recordings(), 5);
    });
}
