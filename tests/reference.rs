//! The ray-traced reference against facts (where the reflection matrix puts a mirrored point, what
//! a bare ground pixel must be, its own convergence), and the rasterizer against the reference,
//! with a deliberately broken state that the comparison must catch.

use std::sync::Arc;

use glam::{DVec2, DVec4, Vec4Swizzles};
use image::RgbaImage;

use crate::common::*;
use planar_reflector::accuracy::PixelClass;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::bench::measure;
use planar_reflector::bench::setting::{AnyRenderer, Setting};
use planar_reflector::frame::FrameState;
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::image_compare::compare;
use planar_reflector::plan::{state_of, PipelineId};
use planar_reflector::reference::{ReferenceImage, ReferenceOptions, ReferenceScene, TracedPoint};
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;

fn frame(scene: &Scene, w: u32, h: u32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, 0.5, w as f32 / h as f32)
}

fn trace(
    scene: &Scene,
    assets: &SceneAssets,
    level: u32,
    spp: u32,
    seed: u64,
    w: u32,
    h: u32,
) -> ReferenceImage {
    ReferenceScene::new(scene, assets, level)
        .unwrap()
        .render(&frame(scene, w, h), w, h, &ReferenceOptions { spp, seed })
        .unwrap()
}

/// Root mean square difference of two images, in 8-bit levels.
fn rms(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let sum: f64 = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as f64 - q[c] as f64).powi(2))
                .sum::<f64>()
        })
        .sum();
    (sum / (3.0 * (a.width() * a.height()) as f64)).sqrt()
}

#[test]
fn a_mirrored_point_lands_where_the_reflection_matrix_puts_it() {
    let scene = Scene::default();
    let assets = assets_of(&scene);
    let state = frame(&scene, W, H);
    let reference = ReferenceScene::new(&scene, &assets, 64).unwrap();
    let ndcs: Vec<DVec2> = (0..200)
        .flat_map(|i| {
            (0..120).map(move |j| {
                DVec2::new(
                    -1.0 + (i as f64 + 0.5) / 100.0,
                    -1.0 + (j as f64 + 0.5) / 60.0,
                )
            })
        })
        .collect();
    let mut checked = 0;
    for (ndc, traced) in ndcs.iter().zip(reference.trace_points(&state, &ndcs)) {
        let TracedPoint::Ground(mirror_point, Some(object_point)) = traced else {
            continue;
        };
        // R·p, seen by the real camera, is where the mirror shows p: on the same pixel.
        let image = state.mirrors[0].reflection.transform_point3(object_point);
        let clip = state.clip_from_world * DVec4::from((image, 1.0));
        let seen_at = clip.xy() / clip.w;
        assert!(
            (seen_at - *ndc).length() < 1e-9,
            "{ndc} traced, R·p at {seen_at}"
        );
        // And the mirror point lies on the mirror's plane (either side: the distance's size).
        let plane = state.mirrors[0].plane;
        assert!((plane.xyz().dot(mirror_point) + plane.w).abs() < 1e-9);
        checked += 1;
    }
    assert!(
        checked > 300,
        "only {checked} reflected rays reached the teapot"
    );
}

#[test]
fn bare_ground_is_alpha_texture_over_the_clear_colour_exactly() {
    let scene = Scene::default();
    let assets = SceneAssets {
        meshes: assets_of(&scene).meshes,
        textures: vec![flat_texture()],
    };
    let traced = trace(&scene, &assets, 16, 4, 0, W, H);
    let alpha = scene.reflector.alpha as f64;
    let expected: Vec<u8> = (0..3)
        .map(|c| {
            let v = alpha * FLAT[c] as f64 / 255.0 + (1.0 - alpha) * scene.clear_color[c] as f64;
            (v * 255.0).round() as u8
        })
        .collect();
    let mut bare = 0;
    for (p, c) in traced.image.pixels().zip(&traced.coverage) {
        if c.ground == 1.0 && c.reflection == 0.0 {
            assert_eq!(&p.0[..3], &expected[..], "a bare ground pixel");
            bare += 1;
        }
    }
    assert!(bare > 10_000, "only {bare} bare ground pixels");
}

#[test]
fn the_tracer_repeats_with_its_seed_and_converges_with_samples() {
    let scene = Scene::default();
    let assets = assets_of(&scene);
    let (w, h) = (160, 100);
    let a = trace(&scene, &assets, 32, 64, 0, w, h).image;
    assert_eq!(
        a,
        trace(&scene, &assets, 32, 64, 0, w, h).image,
        "same seed, same image"
    );
    let b = trace(&scene, &assets, 32, 64, 1, w, h).image;
    let converged = trace(&scene, &assets, 32, 1024, 2, w, h).image;
    // Two independent 64-sample estimates differ by √2 of one estimate's error; one against a
    // 1024-sample estimate by about that error alone (√(1 + 1/16)).
    let between_seeds = rms(&a, &b);
    let against_converged = rms(&a, &converged);
    println!("rms between seeds {between_seeds:.3}, against 1024 spp {against_converged:.3}");
    assert!(
        between_seeds > 0.0 && between_seeds < 1.5,
        "{between_seeds}"
    );
    assert!(
        against_converged < 0.85 * between_seeds,
        "{against_converged} vs {between_seeds}"
    );
    let c = compare(&converged, &a);
    assert!(
        c.mean_flip < 0.002 && c.p99_flip < 0.05,
        "64 against 1024 spp: {} / {}",
        c.mean_flip,
        c.p99_flip
    );
}

#[test]
fn a_finer_search_tessellation_no_longer_changes_the_image() {
    let scene = Scene::default();
    let assets = assets_of(&scene);
    let at = |level| trace(&scene, &assets, level, 16, 0, W, H).image;
    let (coarse, fine, finer) = (at(16), at(64), at(128));
    let step = compare(&finer, &fine);
    let coarse_step = compare(&finer, &coarse);
    println!(
        "level 64 against 128: mean {} p99 {} over 0.1: {}; 16 against 128: mean {} over 0.1: {}",
        step.mean_flip,
        step.p99_flip,
        step.count_over(0.1),
        coarse_step.mean_flip,
        coarse_step.count_over(0.1)
    );
    assert!(step.mean_flip < 2e-4, "{}", step.mean_flip);
    assert!(step.count_over(0.1) <= 5, "{} pixels", step.count_over(0.1));
    // The check can see a tessellation step: level 16 (silhouettes of 16 chords a patch side)
    // moves the image several times as far. (The normals come from the patches at every level,
    // so only silhouettes and contours move at all.)
    assert!(
        coarse_step.mean_flip > 4.0 * step.mean_flip,
        "{} against {}",
        coarse_step.mean_flip,
        step.mean_flip
    );
}

/// The default setting at W × H, its spec of `scene`, and its frame at t = 0.5 with the classes
/// of its pixels.
fn default_rendered(
    ctx: &Arc<planar_reflector::backend::vulkan::vk::Context>,
    scene: &Scene,
    assets: &planar_reflector::assets::SceneAssets,
) -> (FrameSpec, measure::Rendered) {
    let setting = Setting {
        width: W,
        height: H,
        ..Setting::DEFAULT
    };
    let spec = setting.spec(&FrameSpec::new(scene.clone(), assets.clone()).unwrap());
    let mut renderer = AnyRenderer::new(ctx, true, &setting, &spec).unwrap();
    let rendered =
        measure::render_with_coverage(ctx, true, &mut renderer, &setting, &spec, 0.5).unwrap();
    (spec, rendered)
}

#[test]
fn vulkan_is_within_the_error_budget_and_a_broken_blend_is_not() {
    let scene = Scene::default();
    let assets = assets_of(&scene);
    let reference = trace(&scene, &assets, 64, 64, 0, W, H);
    with_validated_context(|ctx| {
        let (spec, rendered) = default_rendered(ctx, &scene, &assets);
        let error = measure::error_against(&reference, &rendered);
        println!("{error:?}");
        assert!(error.flip_mean < 0.01, "mean FLIP {}", error.flip_mean);
        assert!(
            error.share_over_half < 0.005,
            "{} over 0.5",
            error.share_over_half
        );
        assert!(
            error.class_mismatch < 0.003,
            "class mismatch {}",
            error.class_mismatch
        );

        // The ground drawn opaque: no reflection shows through it.
        let mut broken = state_of(PipelineId::MirrorBlended);
        broken.blend = false;
        let mut renderer = AnyRenderer::from_vulkan(
            OffscreenRenderer::with_overrides(
                Arc::clone(ctx),
                OffscreenSettings {
                    width: W,
                    height: H,
                    ..OffscreenSettings::default()
                },
                &assets,
                &[(PipelineId::MirrorBlended, broken)],
            )
            .unwrap(),
            (W, H),
        );
        let broken = renderer.render(&spec.frame(0.5, (W, H))).unwrap().color;
        drop(renderer);
        let c = compare(&reference.image, &broken);
        let reflection_pixels = reference
            .coverage
            .iter()
            .filter(|c| c.class() == PixelClass::Reflection)
            .count();
        println!(
            "broken: mean {} over 0.5: {} of {reflection_pixels} reflection pixels",
            c.mean_flip,
            c.count_over(0.5)
        );
        assert!(
            c.count_over(0.5) as f64 > 0.01 * (W * H) as f64,
            "{}",
            c.count_over(0.5)
        );
    });
}

/// Fresnel weighting in the reference and in the rasterizer agree (the same Schlick weight per
/// ray and per fragment); a reference without it is far from the Fresnel-weighted frame on the
/// ground, where the weight changes.
#[test]
fn vulkan_with_fresnel_matches_the_reference_with_fresnel_and_not_without() {
    let mut scene = Scene::default();
    scene.reflector.fresnel = true;
    // Not 0.5, where F0 = 1 − alpha and F0 = alpha would be the same.
    scene.reflector.alpha = 0.7;
    let assets = assets_of(&scene);
    let with = trace(&scene, &assets, 64, 64, 0, W, H);
    let mut plain = scene.clone();
    plain.reflector.fresnel = false;
    let without = trace(&plain, &assets, 64, 64, 0, W, H);
    with_validated_context(|ctx| {
        let (_, rendered) = default_rendered(ctx, &scene, &assets);
        let good = measure::error_against(&with, &rendered);
        let bad = measure::error_against(&without, &rendered);
        println!("fresnel: {good:?}\nagainst a reference without it: {bad:?}");
        assert!(good.flip_mean < 0.01, "mean FLIP {}", good.flip_mean);
        assert!(
            good.share_over_half < 0.005,
            "{} over 0.5",
            good.share_over_half
        );
        let ground = |e: &planar_reflector::accuracy::ErrorFigures| e.flip_by_class[2];
        assert!(
            ground(&bad) > 2.0 * ground(&good),
            "ground FLIP {} against {}",
            ground(&bad),
            ground(&good)
        );
    });
}
