//! The pillar's edge test (`tests/roughness.rs`) on a rough mirror that is not the scene's first,
//! at level 2 (`tests/scenes/pillar-behind-camera.toml`): a pure wall mirror ahead (the first)
//! shows the pillar behind the camera standing on a rough floor (the second) and, below it, the
//! floor's reflection of it, the floor's bounce second. There the reflection's edge stays sharp
//! at contact and widens with height and with roughness, in both backends, at one sample.
//!
//! At MSAA 4 the edge at contact is 11 px wide at R = 0.5 (3 px at one sample): the resolve
//! averages an edge pixel's blur factors ρ with the clear colour's 1 (nothing reflected), so the
//! texture's edge column holds ρ ≈ 0.55 where the pillar's is 0.03, and the pixels beside it,
//! which take the nearest reflection's factor, blur by that. Resolving the alpha channel by the
//! least of the samples instead of their mean would fix it (issue 23's note); the pillar of
//! `tests/roughness.rs`, at level 1 and 430 × 270, keeps its contact within 2 px at MSAA 4.
use glam::{DVec3, DVec4};

use crate::common::*;
use crate::roughness::{assert_edges, edge_width_within, lobe_sigma_at};
use planar_reflector::frame::FrameState;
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
    let images = render_both_at((W, H), 1, RenderOptions::default(), &assets, &frames);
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
