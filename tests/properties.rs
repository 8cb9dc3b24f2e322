//! Properties of rendered frames, checked on the GPU (lavapipe in CI) with validation on.

use crate::common::*;
use image::RgbaImage;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::DepthFormat;
use planar_reflector::coverage::Coverage;
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 860;
const H: u32 = 540;
/// y(1.0) = −0.29: the teapot high enough that its reflection reaches past the quad's near edge
/// (the seed's figure 2).
const HIGH: f32 = 1.0;
/// The quad covers about 80 000 pixels of the 860 × 540 frame.
const FOOTPRINT_MIN: usize = 70_000;

fn frame(scene: &Scene, stage: Stage, time: f32) -> FrameState {
    FrameState::new(scene, stage, time, W as f32 / H as f32)
}

/// Reflection pixels (where the frame differs from the same frame without the reflected teapot)
/// counted by their place relative to the ground's footprint (1.5 px edge band).
struct ReflectionPixels {
    inside: usize,
    outside: usize,
}

fn reflection_pixels(
    offscreen: &mut OffscreenRenderer,
    scene: &Scene,
    stage: Stage,
    time: f32,
) -> ReflectionPixels {
    let f = frame(scene, stage, time);
    let with = offscreen.render_frame(&f).unwrap().color;
    let without = offscreen
        .render_frame(&f.clone().without_reflection())
        .unwrap()
        .color;
    count_against(&with, &without, ground_footprint(&f, W, H, 1.5))
}

/// The pixels where `with` and `without` differ, by their place in `footprint`.
fn count_against(
    with: &RgbaImage,
    without: &RgbaImage,
    footprint: Vec<Coverage>,
) -> ReflectionPixels {
    let mut counts = ReflectionPixels {
        inside: 0,
        outside: 0,
    };
    for (changed, coverage) in differing(with, without).into_iter().zip(footprint) {
        match (changed, coverage) {
            (true, Coverage::Inside) => counts.inside += 1,
            (true, Coverage::Outside) => counts.outside += 1,
            _ => {}
        }
    }
    counts
}

#[test]
fn stage_2_leaks_outside_the_quad_and_stages_3_and_4_do_not() {
    with_validated_context(|ctx| {
        let mut offscreen = offscreen(ctx, OffscreenSettings::default(), &seed_texture());
        let scene = Scene::default();
        let blend = reflection_pixels(&mut offscreen, &scene, Stage::Blend, HIGH);
        // Figure 2 of the seed: the reflected teapot hangs below the quad's near edge.
        assert!(
            blend.outside > 1000,
            "stage 2 leaked only {} pixels",
            blend.outside
        );
        for stage in [Stage::Stencil, Stage::Oblique] {
            for time in [0.5, HIGH] {
                let counts = reflection_pixels(&mut offscreen, &scene, stage, time);
                assert_eq!(
                    counts.outside, 0,
                    "{stage:?} draws reflection outside the mask"
                );
                assert!(
                    counts.inside > 1000,
                    "{stage:?} shows no reflection at t = {time}"
                );
            }
        }
    });
}

/// The test that must fail: with the reflected teapot's stencil test switched off (a broken
/// state), the same check finds reflection outside the quad in stage 3.
#[test]
fn a_broken_stencil_state_is_caught() {
    with_validated_context(|ctx| {
        let mut offscreen = broken_stencil_offscreen(ctx);
        let counts = reflection_pixels(&mut offscreen, &Scene::default(), Stage::Stencil, HIGH);
        assert!(
            counts.outside > 1000,
            "the broken stencil state went unnoticed ({} pixels outside)",
            counts.outside
        );
    });
}

/// The stencil read back after the frame is 1 exactly on the ground's footprint computed from the
/// matrices, at one sample (pixel centres) and at four (sample 0, resolved with SAMPLE_ZERO).
#[test]
fn stencil_mask_is_the_grounds_footprint() {
    with_validated_context(|ctx| {
        for (samples, margin) in [(1, 0.02), (4, 0.75)] {
            let settings = OffscreenSettings {
                samples,
                stencil_readback: true,
                ..OffscreenSettings::default()
            };
            let mut offscreen = offscreen(ctx, settings, &seed_texture());
            for stage in [Stage::Stencil, Stage::Oblique] {
                let f = frame(&Scene::default(), stage, 0.5);
                let stencil = offscreen.render_frame(&f).unwrap().stencil.unwrap();
                let footprint = ground_footprint(&f, W, H, margin);
                let (mut inside, mut edge, mut wrong) = (0, 0, 0);
                for (s, c) in stencil.pixels().zip(&footprint) {
                    match c {
                        Coverage::Inside => {
                            inside += 1;
                            wrong += (s[0] != 1) as usize;
                        }
                        Coverage::Outside => wrong += (s[0] != 0) as usize,
                        Coverage::Edge => edge += 1,
                    }
                }
                assert_eq!(
                    wrong, 0,
                    "MSAA {samples}, {stage:?}: stencil disagrees with the footprint"
                );
                assert!(
                    inside > FOOTPRINT_MIN,
                    "MSAA {samples}: footprint of {inside} pixels"
                );
                if samples == 1 {
                    // Only centres within 0.02 px of an edge are left to the rasterizer's rules.
                    assert!(edge < 40, "{edge} pixels at the edges");
                }
            }
        }
    });
}

/// At t = 0 the teapot is fully under the floor. Stage 3 mirrors its submerged body above the
/// floor; stage 4 clips all of it, and with a flat texture every pixel inside the quad is the
/// ground blended over the clear colour.
#[test]
fn submerged_teapot_is_mirrored_in_stage_3_and_clipped_in_stage_4() {
    with_validated_context(|ctx| {
        let mut offscreen = offscreen(ctx, OffscreenSettings::default(), &flat_texture());
        let scene = Scene::default();
        let stencil = reflection_pixels(&mut offscreen, &scene, Stage::Stencil, 0.0);
        assert!(
            stencil.inside > 1000,
            "stage 3 shows no mirrored submerged geometry"
        );
        let oblique = reflection_pixels(&mut offscreen, &scene, Stage::Oblique, 0.0);
        assert_eq!(
            oblique.inside + oblique.outside,
            0,
            "stage 4 reflects submerged geometry"
        );

        let f = frame(&scene, Stage::Oblique, 0.0);
        let image = offscreen.render_frame(&f).unwrap().color;
        let expected = blend(scene.reflector.alpha, FLAT.map(f32::from), clear_255());
        let footprint = ground_footprint(&f, W, H, 1.5);
        let mut checked = 0;
        for (p, c) in image.pixels().zip(&footprint) {
            if *c == Coverage::Inside {
                let d = max_abs_difference(p, expected);
                assert!(d <= 2.0, "pixel {p:?}, expected {expected:?}");
                checked += 1;
            }
        }
        assert!(checked > FOOTPRINT_MIN);
    });
}

/// The blend equation, `alpha·texture + (1 − alpha)·behind`, at every ground pixel away from the
/// real teapot; "behind" is the same frame rendered with alpha 0 (the reflection, or the clear
/// colour where nothing is reflected).
#[test]
fn blend_equation_holds_at_every_ground_pixel() {
    with_validated_context(|ctx| {
        let mut offscreen = offscreen(ctx, OffscreenSettings::default(), &flat_texture());
        let mut scene = Scene::default();
        scene.reflector.alpha = 0.0;
        let behind = offscreen.render(&scene, Stage::Oblique, 0.5).unwrap().color;
        for alpha in [0.25, 0.5, 0.8] {
            scene.reflector.alpha = alpha;
            let f = frame(&scene, Stage::Oblique, 0.5);
            let image = offscreen.render_frame(&f).unwrap().color;
            let footprint = ground_footprint(&f, W, H, 1.5);
            let teapot = teapot_screen_box(&f, W, H);
            let (mut over_clear, mut over_reflection) = (0, 0);
            for (i, (p, c)) in image.pixels().zip(&footprint).enumerate() {
                let (x, y) = (i as u32 % W, i as u32 / W);
                if *c != Coverage::Inside || in_box(x, y, teapot) {
                    continue;
                }
                let dst = behind.get_pixel(x, y);
                let expected = blend(alpha, FLAT.map(f32::from), rgb_f32(dst));
                let d = max_abs_difference(p, expected);
                assert!(
                    d <= 2.0,
                    "alpha {alpha} at ({x}, {y}): {p:?}, expected {expected:?}"
                );
                if max_abs_difference(dst, clear_255()) <= 1.0 {
                    over_clear += 1;
                } else {
                    over_reflection += 1;
                }
            }
            assert!(
                over_clear > FOOTPRINT_MIN / 2 && over_reflection > 1000,
                "{over_clear} pixels over the clear colour, {over_reflection} over the reflection"
            );
        }
    });
}

#[test]
fn renders_are_deterministic_and_depth_formats_agree() {
    with_validated_context(|ctx| {
        let render = |depth_format, stage| -> RgbaImage {
            let settings = OffscreenSettings {
                depth_format: Some(depth_format),
                ..OffscreenSettings::default()
            };
            let mut offscreen = offscreen(ctx, settings, &seed_texture());
            assert_eq!(offscreen.depth_format(), depth_format);
            offscreen
                .render(&Scene::default(), stage, 0.5)
                .unwrap()
                .color
        };
        for stage in Stage::ALL {
            let d24 = render(DepthFormat::D24S8, stage);
            assert!(
                d24 == render(DepthFormat::D24S8, stage),
                "{stage:?} is not deterministic"
            );
            let d32 = render(DepthFormat::D32S8, stage);
            let c = compare(&d24, &d32);
            // lavapipe: the two formats resolve the same visible surfaces; a handful of pixels
            // on silhouettes may flip where depths tie differently.
            assert!(
                c.fraction_over_2 < 1e-3 && c.mean_flip < 1e-3,
                "{stage:?}: D24S8 vs D32S8 mean FLIP {}, {:.4}% over 2/255",
                c.mean_flip,
                100.0 * c.fraction_over_2
            );
        }
    });
}

/// Per pixel, where it lies against every mirror's footprint (1.5 px edge bands): inside one,
/// outside all, or on an edge.
fn mirrors_footprint(frame: &FrameState) -> Vec<Coverage> {
    let each: Vec<Vec<Coverage>> = (0..frame.mirrors.len())
        .map(|m| mirror_footprint(frame, m, (W, H), 1.5))
        .collect();
    (0..(W * H) as usize)
        .map(|i| {
            if each.iter().any(|c| c[i] == Coverage::Inside) {
                Coverage::Inside
            } else if each.iter().all(|c| c[i] == Coverage::Outside) {
                Coverage::Outside
            } else {
                Coverage::Edge
            }
        })
        .collect()
}

/// The floor and wall mirrors' reflection pixels at `stage`, counted against both footprints.
fn two_mirror_reflection(offscreen: &mut OffscreenRenderer, stage: Stage) -> ReflectionPixels {
    let mut scene = planar_reflector::scene_file::load(&scene_path("floor-and-wall.toml")).unwrap();
    scene.set_jumps(true);
    let f = frame(&scene, stage, HIGH);
    let with = offscreen.render_frame(&f).unwrap().color;
    let without = offscreen
        .render_frame(&f.clone().without_reflection())
        .unwrap()
        .color;
    count_against(&with, &without, mirrors_footprint(&f))
}

/// Stages 1–3 with several mirrors teach what they teach with one: in stage 2 the floor's and
/// the wall's reflections leak past their mirrors; in stage 3 each stays inside its own, and with
/// the masked reflection's stencil test off (the state that must fail) they leak again.
#[test]
fn with_two_mirrors_stage_2_leaks_and_stage_3_keeps_each_reflection_in_its_mirror() {
    let scene = planar_reflector::scene_file::load(&scene_path("floor-and-wall.toml")).unwrap();
    let assets = assets_of(&scene);
    let mut broken =
        planar_reflector::plan::state_of(planar_reflector::plan::PipelineId::ReflectedMasked);
    broken.stencil = planar_reflector::plan::StencilUse::Off;
    let overrides = [(planar_reflector::plan::PipelineId::ReflectedMasked, broken)];
    with_validated_context(|ctx| {
        let settings = OffscreenSettings::default();
        let mut good = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        let blend = two_mirror_reflection(&mut good, Stage::Blend);
        let stencil = two_mirror_reflection(&mut good, Stage::Stencil);
        let mut bad =
            OffscreenRenderer::with_overrides(ctx.clone(), settings, &assets, &overrides).unwrap();
        bad.set_culling(false);
        let leaked = two_mirror_reflection(&mut bad, Stage::Stencil);
        println!(
            "outside / inside the mirrors: stage 2 {} / {}, stage 3 {} / {}, stage 3 unmasked {} / {}",
            blend.outside, blend.inside, stencil.outside, stencil.inside, leaked.outside, leaked.inside
        );
        // Measured on lavapipe: 747 pixels leak past the mirrors in stage 2, 7 165 lie inside.
        assert!(blend.outside > 300, "stage 2 leaked only {}", blend.outside);
        assert_eq!(
            stencil.outside, 0,
            "stage 3 draws reflection outside the mirrors"
        );
        assert!(
            stencil.inside > 1000,
            "stage 3 shows {} reflection pixels",
            stencil.inside
        );
        assert!(
            leaked.outside > 300,
            "the broken stencil went unnoticed ({})",
            leaked.outside
        );
    });
}
