//! The pillar's edge test (`tests/roughness.rs`) on a rough mirror that is not the scene's first,
//! at level 2 (`tests/scenes/pillar-behind-camera.toml`): a pure wall mirror ahead (the first)
//! shows the pillar behind the camera standing on a rough floor (the second) and, below it, the
//! floor's reflection of it, the floor's bounce second. There the reflection's edge stays sharp
//! at contact and widens with height and with roughness, in both backends, at MSAA 4.
//!
//! MSAA 4 is the case that needs the blur resolve (`PassKind::BlurResolve`): the colour resolve
//! averages an edge pixel's blur factors ρ with the clear colour's 1 (nothing reflected), and
//! the pixels beside it, which take the nearest reflection's factor, would blur by that (11 px
//! at contact at R = 0.5 before it, against 3 px at one sample).
use glam::{DVec3, DVec4};

use crate::common::*;
use crate::roughness::{assert_edges, contact_stays_sharp, edge_width_within, lobe_sigma_at};
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::plan::{FramePlan, Moment, PassKind, StoreOp};
use planar_reflector::reference::{ReferenceOptions, ReferenceScene};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 860;
const H: u32 = 540;
const ROUGHNESS: [f32; 3] = [0.0, 0.25, 0.5];
/// The pillar's face toward the wall, its left edge, and the heights the edge is measured at.
const WALL_SIDE_Z: f64 = 0.75;
const LEFT_X: f64 = -0.65;
const NEAR_CONTACT: f64 = 0.04;
const HIGH: f64 = 1.0;

fn scene(roughness: f32) -> Scene {
    let mut scene =
        planar_reflector::scene_file::load(&test_scene_path("pillar-behind-camera.toml")).unwrap();
    scene.mirror_mut(1).roughness = roughness;
    scene
}

fn frame(scene: &Scene) -> FrameState {
    FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32).with_depth(2)
}

/// Where the level-2 image of world point `p` (the floor's reflection of it, seen in the wall)
/// lands on screen, in pixels.
fn level_two_pixel(frame: &FrameState, eye: DVec3, p: DVec3) -> (f64, f64) {
    let (wall, floor) = (&frame.mirrors[0], &frame.mirrors[1]);
    let image = (wall.reflection * floor.reflection).transform_point3(p - eye);
    let clip = frame.clip_from_world * DVec4::new(image.x, image.y, image.z, 1.0);
    let ndc = (clip.x / clip.w, clip.y / clip.w);
    (
        (ndc.0 + 1.0) * 0.5 * W as f64,
        (ndc.1 + 1.0) * 0.5 * H as f64,
    )
}

#[test]
fn at_level_two_on_the_second_mirror_the_edge_widens_with_height_and_stays_sharp_at_contact() {
    let scenes: Vec<Scene> = ROUGHNESS.iter().map(|&r| scene(r)).collect();
    let assets = assets_of(&scenes[0]);
    let frames: Vec<FrameState> = scenes.iter().map(frame).collect();
    let images = render_both_at((W, H), 4, RenderOptions::default(), &assets, &frames);
    let eye = scenes[0].camera.eye;
    let at = |h: f64| level_two_pixel(&frames[0], eye, DVec3::new(LEFT_X, -1.0 + h, WALL_SIDE_Z));
    for backend in 0..2 {
        let measured: Vec<[(u32, f64); 2]> = images
            .iter()
            .map(|i| {
                [NEAR_CONTACT, HIGH].map(|h| {
                    let (x, y) = at(h);
                    // Twice the pillar test's window: the frame is twice its size.
                    edge_width_within(&i[backend], x, y, 48)
                })
            })
            .collect();
        let lobe = |r| lobe_sigma_at(&scenes[0], r, NEAR_CONTACT, H);
        assert_edges(backend, &measured, &ROUGHNESS, (60.0, 40.0), lobe);
    }
    // The reference's edge at R = 0.5, for the record (its lobe at the floor's bounce, second).
    let reference = ReferenceScene::new(&scenes[2], &assets, 64)
        .unwrap()
        .render(&frames[2], W, H, &ReferenceOptions { spp: 64, seed: 0 })
        .unwrap();
    let traced = [NEAR_CONTACT, HIGH].map(|h| {
        let (x, y) = at(h);
        edge_width_within(&reference.image, x, y, 48)
    });
    println!("the reference at R = 0.5: {traced:?}");
}

/// `plan` as it was before the blur resolve: the pass gone (the moments after it moved up) and
/// the reflection's samples no longer kept.
fn without_blur_resolve(mut plan: FramePlan) -> FramePlan {
    let resolves: Vec<usize> = (0..plan.passes.len())
        .filter(|&i| plan.passes[i].kind == PassKind::BlurResolve)
        .collect();
    assert!(
        !resolves.is_empty(),
        "a rough frame at MSAA 4 resolves its blur factors"
    );
    for &i in resolves.iter().rev() {
        plan.passes.remove(i);
        for t in &mut plan.timestamps {
            if let Moment::BeforePass(p) | Moment::AfterPass(p) = &mut t.at {
                *p -= (*p > i) as usize;
            }
        }
    }
    for pass in &mut plan.passes {
        pass.ops.samples = StoreOp::DontCare;
    }
    plan
}

#[test]
fn without_the_blur_resolve_the_contact_widens_at_msaa_4_and_is_caught() {
    let scenes = [scene(0.0), scene(0.5)];
    let assets = assets_of(&scenes[0]);
    let frames = scenes.each_ref().map(frame);
    let eye = scenes[0].camera.eye;
    let near = level_two_pixel(
        &frames[0],
        eye,
        DVec3::new(LEFT_X, -1.0 + NEAR_CONTACT, WALL_SIDE_Z),
    );
    let widths = with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: W,
            height: H,
            samples: 4,
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        let width = |image| edge_width_within(&image, near.0, near.1, 48).0;
        let sharp = width(r.render_frame(&frames[0]).unwrap().color);
        let rough = width(r.render_frame(&frames[1]).unwrap().color);
        let plan = without_blur_resolve(r.plan(&frames[1]).unwrap());
        let broken = width(r.render_planned(&plan).unwrap().color);
        [sharp, rough, broken]
    });
    println!("contact width (px): sharp, rough, rough without the blur resolve: {widths:?}");
    let lobe = lobe_sigma_at(&scenes[0], 0.5, NEAR_CONTACT, H);
    contact_stays_sharp(widths[1], widths[0], lobe).unwrap();
    assert!(
        contact_stays_sharp(widths[2], widths[0], lobe).is_err(),
        "a frame whose blur factors are the samples' mean went unnoticed: {widths:?}"
    );
}
