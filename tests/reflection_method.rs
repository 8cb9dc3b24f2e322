//! The texture method (`--method texture`) against the seed's stencil method: at reflection
//! scale 1 the two compose the same frame (FLIP bounds with a count over 0.5), in both backends;
//! at smaller scales the reflection is softer but stays inside the mirror (nothing outside the
//! ground's footprint changes), and the backends still agree.

use crate::common::*;
use image::RgbaImage;
use planar_reflector::coverage::Coverage;
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;
const TIMES: [f32; 3] = [0.25, 0.5, 1.4];

fn options(method: ReflectionMethod, reflection_scale: f32) -> RenderOptions {
    RenderOptions {
        method,
        reflection_scale,
        ..RenderOptions::default()
    }
}

/// Frames at `TIMES` from both backends with `render`.
fn frames(render: RenderOptions) -> Vec<[RgbaImage; 2]> {
    let assets = seed_assets(&seed_texture());
    let scene = Scene::default();
    let frames: Vec<FrameState> = TIMES
        .iter()
        .map(|&t| FrameState::new(&scene, Stage::Oblique, t, W as f32 / H as f32))
        .collect();
    render_both((W, H), render, &assets, &frames)
}

#[test]
fn at_scale_one_the_texture_method_composes_the_stencil_methods_frame() {
    let stencil = frames(options(ReflectionMethod::Stencil, 1.0));
    let texture = frames(options(ReflectionMethod::Texture, 1.0));
    for (t, (s, x)) in TIMES.iter().zip(stencil.iter().zip(&texture)) {
        for backend in 0..2 {
            let c = compare(&s[backend], &x[backend]);
            println!(
                "t = {t}, backend {backend}: mean FLIP {:.5}, over 0.5: {}, max difference {}",
                c.mean_flip,
                c.count_over(0.5),
                c.max_channel_difference
            );
            // The stencil method blends in the fixed-function unit, which on lavapipe rounds the
            // source to 8 bits first; the texture method mixes in the shader in float: the ground
            // differs by a level almost everywhere, by more only at a few edge pixels.
            let off = off_by_more_than(&s[backend], &x[backend], 2);
            println!("  {off} pixels off by more than 2 levels");
            assert!(c.mean_flip < 0.005, "t = {t}: mean FLIP {}", c.mean_flip);
            assert!(
                c.count_over(0.5) <= 20,
                "t = {t}: {} over 0.5",
                c.count_over(0.5)
            );
            assert!(
                off <= (W * H / 1000) as usize,
                "t = {t}: {off} pixels off by more than 2"
            );
        }
    }
}

#[test]
fn at_half_scale_the_reflection_stays_inside_the_mirror_and_the_backends_agree() {
    let stencil = frames(options(ReflectionMethod::Stencil, 1.0));
    let half = frames(options(ReflectionMethod::Texture, 0.5));
    let scene = Scene::default();
    for (i, &t) in TIMES.iter().enumerate() {
        let frame = FrameState::new(&scene, Stage::Oblique, t, W as f32 / H as f32);
        let footprint = ground_footprint(&frame, W, H, 1.5);
        for backend in 0..2 {
            let (s, x) = (&stencil[i][backend], &half[i][backend]);
            let outside_changed = footprint
                .iter()
                .enumerate()
                .filter(|(_, c)| **c == Coverage::Outside)
                .filter(|(k, _)| {
                    let (px, py) = ((*k as u32) % W, (*k as u32) / W);
                    s.get_pixel(px, py) != x.get_pixel(px, py)
                })
                .count();
            assert_eq!(
                outside_changed, 0,
                "t = {t}: pixels changed outside the mirror"
            );
            let c = compare(s, x);
            println!(
                "t = {t}, backend {backend}: half scale against stencil, mean FLIP {:.5}",
                c.mean_flip
            );
            assert!(c.mean_flip < 0.01, "t = {t}: mean FLIP {}", c.mean_flip);
        }
        let agree = compare(&half[i][0], &half[i][1]);
        assert!(
            agree.mean_flip < 0.001 && agree.count_over(0.5) <= 12,
            "t = {t}: backends"
        );
    }
}
