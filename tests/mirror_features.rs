//! Mirror features drawn by no other test, each read back from pixels and each with a broken
//! variant that its check must catch:
//! - the hall of mirrors at `--depth` 5 to 8: every level's stencil record against a CPU ray
//!   walk, and the frame against the ray-traced reference at the same depth;
//! - Fresnel weighting per mirror: on for one mirror and off for the other;
//! - a texture per mirror: each mirror's pixels are its own texture over its reflection.

use crate::common;

use std::path::Path;
use std::sync::Arc;

use glam::Vec4Swizzles;
use image::{GrayImage, RgbaImage};

use crate::common::*;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::Context;
use planar_reflector::frame::{FrameState, MAX_DEPTH};
use planar_reflector::fresnel;
use planar_reflector::image_compare::compare;
use planar_reflector::reference::{ReferenceOptions, ReferenceScene};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};
use planar_reflector::scene_file;

/// The target of every frame here.
const W: u32 = 480;
const H: u32 = 300;
/// The objects' pose: their jumps frozen (the hall's teapot jumps).
const TIME: f32 = 0.0;

/// A scene of `tests/scenes/`.
fn test_scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scenes")
        .join(name);
    scene_file::load(&path).unwrap()
}

/// The hall of mirrors (`assets/scenes/facing-mirrors.toml`), its teapot's jump frozen.
fn hall() -> Scene {
    let mut scene = scene_file::load(&scene_path("facing-mirrors.toml")).unwrap();
    scene.set_jumps(false);
    scene
}

fn frame(scene: &Scene, depth: u32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, TIME, W as f32 / H as f32).with_depth(depth)
}

/// A `W × H` renderer at MSAA `samples`, reading the stencil back.
fn renderer(ctx: &Arc<Context>, assets: &SceneAssets, samples: u32) -> OffscreenRenderer {
    let settings = OffscreenSettings {
        width: W,
        height: H,
        samples,
        stencil_readback: true,
        ..OffscreenSettings::default()
    };
    OffscreenRenderer::new(ctx.clone(), settings, assets).unwrap()
}

/// The frame's image and stencil.
fn draw(r: &mut OffscreenRenderer, frame: &FrameState) -> (RgbaImage, GrayImage) {
    let capture = r.render_frame(frame).unwrap();
    (capture.color, capture.stencil.unwrap())
}

/// The level each pixel's stencil records (its high four bits).
fn recorded(stencil: &GrayImage, x: u32, y: u32) -> usize {
    (stencil.get_pixel(x, y)[0] >> 4) as usize
}

/// Every pixel's ray walk, row by row.
fn walks(frame: &FrameState, far: f64, bounces: usize) -> Vec<Vec<usize>> {
    (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| common::walk::ray_walk(frame, (W, H), far, (x, y), bounces))
        .collect()
}

/// The pixels away from footprint edges: those whose ray and its eight neighbours' take the same
/// path of mirrors. The footprints are convex, so such a pixel's square lies inside its own.
fn interior(walks: &[Vec<usize>]) -> Vec<(u32, u32)> {
    let at = |x: u32, y: u32| &walks[(y * W + x) as usize];
    (1..H - 1)
        .flat_map(|y| (1..W - 1).map(move |x| (x, y)))
        .filter(|&(x, y)| (0..9).all(|k| at(x + k % 3 - 1, y + k / 3 - 1) == at(x, y)))
        .collect()
}

/// Per level, the interior pixels whose walk ends there, and how many of them the stencil
/// records at another level.
fn level_check(walks: &[Vec<usize>], stencil: &GrayImage) -> ([usize; 16], usize) {
    let (mut per_level, mut wrong) = ([0usize; 16], 0);
    for (x, y) in interior(walks) {
        let level = walks[(y * W + x) as usize].len();
        per_level[level] += 1;
        wrong += usize::from(recorded(stencil, x, y) != level);
    }
    (per_level, wrong)
}

/// The deepest level with more than a few pixels.
fn deepest(per_level: &[usize; 16]) -> usize {
    per_level.iter().rposition(|&n| n > 20).unwrap_or(0)
}

/// The hall of mirrors, its teapot removed, with the camera's far plane at `far`.
fn empty_hall(far: f32) -> Scene {
    let mut scene = hall();
    scene.objects.clear();
    scene.camera.far = far;
    scene
}

/// The far plane at which every level of the hall down to depth 8 is in range: its level-9
/// mirror lies about 6 + 8·7 = 62 from the camera, past the shipped 50.
const DEEP_FAR: f32 = 100.0;

/// Depth 5 to 8 of the hall of mirrors, its teapot removed: each level's view is drawn, and the
/// stencil records at every interior pixel the level the ray walk gives (the last level's mirrors
/// are drawn, not reflected: they record `depth + 1`), down to the level the geometry allows. With
/// the shipped far plane (50) that is level 7; with the far plane at 100 each depth reaches one
/// level further, to 9.
#[test]
fn the_hall_of_mirrors_records_every_level_down_to_depth_8() {
    with_validated_context(|ctx| {
        for far in [hall().camera.far, DEEP_FAR] {
            let scene = empty_hall(far);
            let assets = assets_of(&scene);
            let mut r = renderer(ctx, &assets, 1);
            // The levels the geometry has on screen: the walk to the stencil's fifteen.
            let walk = walks(&frame(&scene, 1), far as f64, 15);
            let geometric = deepest(&level_check(&walk, &GrayImage::new(W, H)).0);
            println!("far plane {far}: levels to {geometric} on screen");
            let mut reached = Vec::new();
            for depth in 5..=MAX_DEPTH {
                let frame = frame(&scene, depth);
                let capture = r.render_frame(&frame).unwrap();
                let stencil = capture.stencil.unwrap();
                // One view per level, down to the last whose mirror is in range.
                let views = depth.min(geometric as u32) as usize;
                assert_eq!(
                    capture.stats.reflections_per_level(),
                    vec![1; views],
                    "--depth {depth}: one view per level"
                );
                let walks = walks(&frame, far as f64, depth as usize + 1);
                let (per_level, wrong) = level_check(&walks, &stencil);
                let drawn = stencil.pixels().map(|p| (p[0] >> 4) as usize).max();
                println!(
                    "  --depth {depth}: {wrong} of {} wrong; per level {:?}; deepest recorded \
                     {drawn:?}",
                    per_level.iter().sum::<usize>(),
                    &per_level[..=depth as usize + 1]
                );
                assert_eq!(
                    wrong, 0,
                    "--depth {depth}: {wrong} pixels at the wrong level"
                );
                let reachable = (depth as usize + 1).min(geometric);
                assert_eq!(deepest(&per_level), reachable, "--depth {depth}");
                assert_eq!(drawn, Some(reachable), "--depth {depth}: deepest recorded");
                // The level bits are back to 0 everywhere: every leave undid its enter.
                assert!(stencil.pixels().all(|p| p[0] & 0x0F == 0));
                reached.push(reachable);
            }
            if far == DEEP_FAR {
                assert_eq!(reached, [6, 7, 8, 9], "each depth one level further");
            }
        }
    });
}

/// The test that must fail: a frame drawn one level short of the depth asked for, as a depth
/// clamped too low would draw it, leaves the deepest level's pixels at the level above.
#[test]
fn a_hall_drawn_one_level_short_is_caught_at_every_depth() {
    let scene = empty_hall(DEEP_FAR);
    let assets = assets_of(&scene);
    with_validated_context(|ctx| {
        let mut r = renderer(ctx, &assets, 1);
        for depth in 5..=MAX_DEPTH {
            let (_, stencil) = draw(&mut r, &frame(&scene, depth - 1));
            let walks = walks(&frame(&scene, depth), DEEP_FAR as f64, depth as usize + 1);
            let (per_level, wrong) = level_check(&walks, &stencil);
            let deepest = per_level[depth as usize + 1];
            println!("--depth {depth} drawn at {}: {wrong} wrong", depth - 1);
            assert!(
                deepest > 20 && wrong >= deepest,
                "--depth {depth}: {wrong} wrong"
            );
        }
    });
}

/// The interior pixels (away from footprint edges) whose ray walk reaches level `level` or
/// deeper.
fn at_depth(walks: &[Vec<usize>], level: usize) -> Vec<usize> {
    interior(walks)
        .into_iter()
        .map(|(x, y)| (y * W + x) as usize)
        .filter(|&i| walks[i].len() >= level)
        .collect()
}

/// The mean FLIP error over `pixels`.
fn mean_flip(flip: &[f32], pixels: &[usize]) -> f64 {
    pixels.iter().map(|&i| flip[i] as f64).sum::<f64>() / pixels.len().max(1) as f64
}

/// The largest of the channels' mean signed differences `image − reference` over `pixels`: a
/// shift of the region's colour, which texture filtering's errors, of either sign, do not add up
/// to.
fn colour_shift(image: &RgbaImage, reference: &RgbaImage, pixels: &[usize]) -> f64 {
    let (a, b) = (image.as_raw(), reference.as_raw());
    (0..3)
        .map(|c| {
            let sum: f64 = pixels
                .iter()
                .map(|&i| a[4 * i + c] as f64 - b[4 * i + c] as f64)
                .sum();
            (sum / pixels.len().max(1) as f64).abs()
        })
        .fold(0.0, f64::max)
}

/// Depth 5 to 8 of the hall of mirrors with its teapot and the far plane at [`DEEP_FAR`], against
/// the reference traced to the same depth (480×300, 64 spp): the whole frame, and the deepest level alone (the pixels the stencil
/// records at `depth` or deeper), where a frame one level short differs. The test that must fail
/// is in it: the reference traced one level short is farther from the frame at its deepest level.
#[test]
fn the_hall_of_mirrors_at_depth_5_to_8_matches_the_reference() {
    let mut scene = hall();
    scene.camera.far = DEEP_FAR;
    let assets = assets_of(&scene);
    let traced = ReferenceScene::new(&scene, &assets, 64).unwrap();
    let trace = |depth| {
        traced
            .render(&frame(&scene, depth), W, H, &ReferenceOptions::default())
            .unwrap()
            .image
    };
    let mut short = trace(4);
    with_validated_context(|ctx| {
        let mut r = renderer(ctx, &assets, 4);
        for depth in 5..=MAX_DEPTH {
            let frame = frame(&scene, depth);
            let (image, _) = draw(&mut r, &frame);
            let reference = trace(depth);
            let full = compare(&reference, &image);
            let walks = walks(&frame, DEEP_FAR as f64, depth as usize + 1);
            let deep_pixels = at_depth(&walks, depth as usize);
            let deep = mean_flip(&full.flip, &deep_pixels);
            let shift = colour_shift(&image, &reference, &deep_pixels);
            let deep_short = mean_flip(&compare(&short, &image).flip, &deep_pixels);
            let shift_short = colour_shift(&image, &short, &deep_pixels);
            println!(
                "--depth {depth}: mean FLIP {:.4}, p99 {:.3}; over the {} interior pixels at level \
                 {depth} or deeper, mean FLIP {deep:.4} and colour shift {shift:.2}, against the \
                 reference one level short {deep_short:.4} and {shift_short:.2}",
                full.mean_flip,
                full.p99_flip,
                deep_pixels.len()
            );
            let close = full.mean_flip < HALL_MEAN
                && full.p99_flip < HALL_P99
                && deep < HALL_DEEP
                && shift < HALL_SHIFT;
            if !close {
                image
                    .save(output_dir().join(format!("hall-{depth}-actual.png")))
                    .unwrap();
                full.flip_map
                    .save(output_dir().join(format!("hall-{depth}-difference.png")))
                    .unwrap();
            }
            assert!(close, "--depth {depth}: far from the reference");
            assert!(deep_pixels.len() > 100, "--depth {depth}: deep pixels");
            assert!(
                shift_short >= HALL_SHIFT,
                "--depth {depth}: the reference one level short passes"
            );
            short = reference;
        }
    });
}

/// Bounds of the hall of mirrors against the reference (lavapipe, 480×300, MSAA 4, 64 spp;
/// measured at depth 5 to 8): the frame's mean FLIP (0.0034) and 99th percentile (0.272), as
/// tests/mirrors.rs bounds depth 4; and over the deepest level's interior pixels, the mean FLIP
/// (0.034 to 0.038: its mirrors are a few pixels wide, where the texture's filtering and the
/// reference's box filter differ most) and the colour shift (0.5 to 0.9 levels; 2.8 to 4.5
/// against the reference one level short, whose deepest mirror shows its texture over the clear
/// colour instead of the view through it).
const HALL_MEAN: f32 = 0.01;
const HALL_P99: f32 = 0.4;
const HALL_DEEP: f64 = 0.05;
const HALL_SHIFT: f64 = 1.75;

/// Per interior pixel of each mirror seen first (no footprint edge or second mirror crosses it,
/// nor `hidden`): its coordinates and the mirror.
fn mirror_pixels(
    scene: &Scene,
    frame: &FrameState,
    hidden: impl Fn(u32, u32) -> bool,
) -> Vec<(u32, u32, usize)> {
    let walks = walks(frame, scene.camera.far as f64, 1);
    interior(&walks)
        .into_iter()
        .filter(|&(x, y)| !hidden(x, y))
        .filter_map(|(x, y)| walks[(y * W + x) as usize].first().map(|&m| (x, y, m)))
        .collect()
}

/// What the blend weights of one mirror's pixels show.
#[derive(Clone, Copy, Debug, Default)]
struct Weights {
    pixels: usize,
    /// The largest and the smallest cosine of a pixel's ray with the mirror's normal.
    steep: f64,
    grazing: f64,
    /// The worst difference from `fresnel::ground_alpha`.
    worst: f64,
    /// Pixels whose weight has faded below 0.5.
    faded: usize,
}

/// Per mirror, the blend weight each pixel shows against the one `fresnel::ground_alpha` gives
/// at its ray's angle with the mirror's normal, with the mirror's alpha and Fresnel flag of
/// `scene`. With nothing to reflect a mirror pixel is `a·T + (1 − a)·C`, T the flat texture and C
/// the clear colour, so its weight is read from the blue channel, where they differ most.
fn fresnel_weights(scene: &Scene, assets: &SceneAssets, image: &RgbaImage) -> Vec<Weights> {
    let frame = frame(scene, 1);
    let textures = scene.mirror_textures().1;
    let clear = scene.clear_color[2] as f64 * 255.0;
    let mut out = vec![
        Weights {
            grazing: 1.0,
            ..Weights::default()
        };
        scene.mirror_count()
    ];
    for (x, y, m) in mirror_pixels(scene, &frame, |_, _| false) {
        let texture = assets.textures[textures[m] as usize].get_pixel(0, 0)[2] as f64;
        let weight = (image.get_pixel(x, y)[2] as f64 - clear) / (texture - clear);
        let cos = frame.mirrors[m]
            .plane
            .xyz()
            .dot(common::walk::primary(&frame, (W, H), x, y))
            .abs();
        let mirror = scene.mirror(m);
        let expected = fresnel::ground_alpha(mirror.alpha as f64, mirror.fresnel, cos);
        let w = &mut out[m];
        w.pixels += 1;
        w.steep = w.steep.max(cos);
        w.grazing = w.grazing.min(cos);
        w.worst = w.worst.max((weight - expected).abs());
        w.faded += usize::from(weight < 0.5);
    }
    out
}

/// One 8-bit level of the blue channel is 1/176 of the weight (the flat texture's 61 against the
/// clear colour's 237); fresnel.rs holds one mirror to the same bound.
const WEIGHT_BOUND: f64 = 2.5 / 176.0;

/// Mirror 1 without Fresnel weighting and mirror 2 with it, side by side, each seen from steep to
/// grazing: each pixel's blend weight is its own mirror's, in both backends. The test that must
/// fail is in it: the frame drawn with one mirror's flag for both (either way round) is caught on
/// the other.
#[test]
fn each_mirror_weighs_its_reflection_with_its_own_fresnel_flag() {
    let scene = test_scene("fresnel-halves.toml");
    let assets = assets_of(&scene);
    assert!(!scene.mirror(0).fresnel && scene.mirror(1).fresnel);
    let good = frame(&scene, 1);
    let mut flags_of_1 = good.clone();
    flags_of_1.mirrors[1].fresnel = false;
    let mut flags_of_2 = good.clone();
    flags_of_2.mirrors[0].fresnel = true;
    let [vulkan, of_1, of_2] = with_validated_context(|ctx| {
        let mut r = renderer(ctx, &assets, 4);
        [&good, &flags_of_1, &flags_of_2].map(|f| draw(&mut r, f).0)
    });
    let mut renderer = wgpu_msaa4(W, H, RenderOptions::default(), &assets);
    let wgpu = renderer.render_frame(&good).unwrap().color;
    // A validation message at the device's destruction fails the test too.
    renderer.finish().unwrap();
    for (backend, image) in [("vulkan", &vulkan), ("wgpu", &wgpu)] {
        let weights = fresnel_weights(&scene, &assets, image);
        println!("{backend}: {weights:?}");
        for (m, w) in weights.iter().enumerate() {
            let mirror = format!("{backend}: mirror {}", m + 1);
            assert!(
                w.pixels > 10_000 && w.steep > 0.7 && w.grazing < 0.3,
                "{mirror}: {w:?}"
            );
            assert!(
                w.worst < WEIGHT_BOUND,
                "{mirror}: weight off by {}",
                w.worst
            );
        }
        // Mirror 2's texture fades toward grazing; mirror 1's keeps its alpha everywhere.
        assert!(weights[1].faded > 500 && weights[0].faded == 0, "{backend}");
    }
    for (broken, image, caught) in [("mirror 1's flag", &of_1, 1), ("mirror 2's", &of_2, 0)] {
        let weights = fresnel_weights(&scene, &assets, image);
        println!("both mirrors with {broken}: {weights:?}");
        assert!(
            weights[caught].worst > 10.0 * WEIGHT_BOUND,
            "both mirrors with {broken} pass"
        );
    }
}

/// Per mirror, the worst channel difference between `image` and `alpha·T + (1 − alpha)·R` over
/// its interior pixels, with the mirror's alpha and flat texture T of `scene` and R the pixel of
/// `reflection` (the same frame with every mirror's alpha 0); and the number of those pixels
/// where the reflection shows more than the clear colour.
fn blend_errors(
    scene: &Scene,
    assets: &SceneAssets,
    image: &RgbaImage,
    reflection: &RgbaImage,
) -> Vec<(f32, usize, usize)> {
    let frame = frame(scene, 1);
    let textures = scene.mirror_textures().1;
    let teapot = teapot_screen_box(&frame, W, H);
    let mut out = vec![(0.0f32, 0usize, 0usize); scene.mirror_count()];
    for (x, y, m) in mirror_pixels(scene, &frame, |x, y| in_box(x, y, teapot)) {
        let texture = rgb_f32(assets.textures[textures[m] as usize].get_pixel(0, 0));
        let behind = rgb_f32(reflection.get_pixel(x, y));
        let expected = blend(scene.mirror(m).alpha, texture, behind);
        let entry = &mut out[m];
        entry.0 = entry
            .0
            .max(max_abs_difference(image.get_pixel(x, y), expected));
        entry.1 += 1;
        entry.2 += usize::from(max_abs_difference(reflection.get_pixel(x, y), clear_255()) > 30.0);
    }
    out
}

/// Two mirrors with their own flat textures and alphas, the teapot's reflection in both: each
/// mirror's pixels are its own texture's blend over the reflection within 2/255, in both
/// backends (each against its own frame with the mirrors' alphas at 0). The test that
/// must fail is in it: the frame drawn with the two texture indices swapped is caught on both.
#[test]
fn each_mirror_shows_its_own_texture_over_its_reflection() {
    let scene = test_scene("two-textures.toml");
    let assets = assets_of(&scene);
    assert_eq!(scene.mirror_textures().1, vec![0, 1]);
    let good = frame(&scene, 1);
    let mut bare = good.clone();
    for m in &mut bare.mirrors {
        m.alpha = 0.0;
    }
    let mut swapped = good.clone();
    swapped.mirrors[0].texture = good.mirrors[1].texture;
    swapped.mirrors[1].texture = good.mirrors[0].texture;
    let [image, reflection, of_swapped] = with_validated_context(|ctx| {
        let mut r = renderer(ctx, &assets, 4);
        [&good, &bare, &swapped].map(|f| draw(&mut r, f).0)
    });
    let mut wgpu = wgpu_msaa4(W, H, RenderOptions::default(), &assets);
    let [wgpu_image, wgpu_reflection] = [&good, &bare].map(|f| wgpu.render_frame(f).unwrap().color);
    wgpu.finish().unwrap();
    for (backend, image, reflection) in [
        ("vulkan", &image, &reflection),
        ("wgpu", &wgpu_image, &wgpu_reflection),
    ] {
        let errors = blend_errors(&scene, &assets, image, reflection);
        println!("{backend}: per mirror (worst channel difference, pixels, reflected) {errors:?}");
        for (m, &(worst, pixels, reflected)) in errors.iter().enumerate() {
            let mirror = format!("{backend}: mirror {}", m + 1);
            assert!(worst <= 2.0, "{mirror}: off by {worst}");
            assert!(pixels > 5000 && reflected > 200, "{mirror}: {errors:?}");
        }
    }
    let errors = blend_errors(&scene, &assets, &of_swapped, &reflection);
    println!("textures swapped: {errors:?}");
    for (m, &(worst, _, _)) in errors.iter().enumerate() {
        assert!(worst > 20.0, "mirror {}: swapped textures pass", m + 1);
    }
}
