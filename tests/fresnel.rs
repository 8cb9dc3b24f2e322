//! Fresnel-weighted blending read back from pixels: with nothing to reflect, a ground pixel is
//! `a·T + (1 − a)·C` (flat texture T over the clear colour C that the empty reflection leaves),
//! so its blend weight `a` is measured, and checked against Schlick's weight at the angle of the
//! pixel's ray, from near the camera (steep) to the far edge (grazing), in both backends; without
//! `fresnel` the weight is the ground alpha everywhere. The same holds at every level of the
//! recursion, in a corridor of two Fresnel-weighted wall mirrors.

use crate::common::*;
use glam::{DVec2, DVec4, Vec4Swizzles};

use crate::common;
use image::RgbaImage;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::coverage::Coverage;
use planar_reflector::frame::FrameState;
use planar_reflector::fresnel;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;

fn scene(fresnel: bool, alpha: f32) -> Scene {
    let mut scene = Scene::default();
    scene.objects.clear();
    scene.reflector.alpha = alpha;
    scene.reflector.fresnel = fresnel;
    // A longer mirror and a higher camera than the seed's, so that the near ground is seen
    // steeply and the far edge at a grazing angle.
    scene.reflector.origin = glam::DVec3::new(-4.0, -1.0, -1.0);
    scene.reflector.u_edge = glam::Vec3::new(8.0, 0.0, 0.0);
    scene.reflector.v_edge = glam::Vec3::new(0.0, 0.0, -20.0);
    scene.camera.eye = glam::DVec3::new(0.0, 1.0, 0.5);
    scene.camera.look_at = glam::DVec3::new(0.0, -1.0, -5.0);
    scene
}

fn renders(scene: &Scene) -> [RgbaImage; 2] {
    let assets = SceneAssets {
        meshes: vec![seed_mesh()],
        textures: vec![flat_texture()],
    };
    let frame = FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32);
    let vulkan = with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: W,
            height: H,
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        r.render_frame(&frame).unwrap().color
    });
    let mut w = wgpu_msaa4(W, H, RenderOptions::default(), &assets);
    let image = w.render_frame(&frame).unwrap().color;
    w.finish().unwrap();
    [vulkan, image]
}

/// Per ground pixel (well inside the quad): the cosine of its centre ray's angle with the mirror
/// normal, and the blend weight its blue channel shows (where T and C differ most: 60 and 237).
fn weights(scene: &Scene, image: &RgbaImage) -> Vec<(f64, f64)> {
    let frame = FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32);
    let footprint = ground_footprint(&frame, W, H, 1.5);
    let world_from_clip = frame.clip_from_world.inverse();
    let normal = frame.mirrors[0].plane.xyz();
    let texture = FLAT[2] as f64;
    let clear = scene.clear_color[2] as f64 * 255.0;
    let mut out = Vec::new();
    for y in 0..H {
        for x in 0..W {
            if footprint[(y * W + x) as usize] != Coverage::Inside {
                continue;
            }
            let ndc = DVec2::new(
                2.0 * (x as f64 + 0.5) / W as f64 - 1.0,
                2.0 * (y as f64 + 0.5) / H as f64 - 1.0,
            );
            let p = world_from_clip * DVec4::new(ndc.x, ndc.y, 0.0, 1.0);
            let d = (p.xyz() / p.w).normalize();
            let shown = image.get_pixel(x, y)[2] as f64;
            out.push((normal.dot(d).abs(), (shown - clear) / (texture - clear)));
        }
    }
    out
}

#[test]
fn the_blend_weight_follows_schlick_from_steep_to_grazing() {
    // Alpha 0.7, not 0.5, where F0 = 1 − alpha and F0 = alpha would be the same.
    let scene = scene(true, 0.7);
    for (backend, image) in ["vulkan", "wgpu"].iter().zip(renders(&scene)) {
        let measured = weights(&scene, &image);
        assert!(
            measured.len() > 10_000,
            "{backend}: {} ground pixels",
            measured.len()
        );
        let (steep, grazing) = measured
            .iter()
            .fold((0.0f64, 1.0f64), |(hi, lo), &(c, _)| (hi.max(c), lo.min(c)));
        println!("{backend}: cos θ in [{grazing:.3}, {steep:.3}]");
        assert!(
            steep > 0.7 && grazing < 0.3,
            "{backend}: cos θ in [{grazing}, {steep}]"
        );
        let mut worst = 0.0f64;
        for &(cos, weight) in &measured {
            let expected = fresnel::ground_alpha(0.7, true, cos);
            worst = worst.max((weight - expected).abs());
        }
        // One 8-bit level of the blue channel is 1/177 of the weight.
        assert!(worst < 2.5 / 177.0, "{backend}: weight off by {worst}");
        // And it is not the constant alpha: at grazing angles the texture fades.
        let faded = measured
            .iter()
            .filter(|&&(c, w)| c < 0.2 && w < 0.5)
            .count();
        assert!(faded > 500, "{backend}: {faded} faded grazing pixels");
    }
}

#[test]
fn without_fresnel_the_weight_is_the_ground_alpha_at_every_angle() {
    let scene = scene(false, 0.7);
    for (backend, image) in ["vulkan", "wgpu"].iter().zip(renders(&scene)) {
        let measured = weights(&scene, &image);
        let worst = measured
            .iter()
            .map(|&(_, w)| (w - 0.7).abs())
            .fold(0.0, f64::max);
        assert!(worst < 2.5 / 177.0, "{backend}: weight off by {worst}");
    }
}

/// The corridor's frame at `depth` (`tests/scenes/fresnel-corridor.toml`).
fn corridor_frame(scene: &Scene, depth: u32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, 0.0, W as f32 / H as f32).with_depth(depth)
}

/// Per pixel away from footprint edges (its eight neighbours' rays meet the same mirrors): the
/// mirrors its ray meets, in order, the last drawn over the clear colour, and the colour a
/// correct frame shows there in the blue channel: from the deepest mirror out, each mirror's
/// flat texture blended over what lies behind it with its own Schlick weight at that bounce's
/// angle.
fn corridor_expected(
    scene: &Scene,
    assets: &SceneAssets,
    frame: &FrameState,
) -> Vec<(u32, u32, Vec<usize>, f64)> {
    let bounces = frame.depth as usize + 1;
    let far = scene.camera.far as f64;
    let walk = |x, y| common::walk::ray_walk(frame, (W, H), far, (x, y), bounces);
    let texture = |m: usize| {
        let index = scene.mirror_textures().1[m] as usize;
        assets.textures[index].get_pixel(0, 0)[2] as f64
    };
    let mut out = Vec::new();
    for y in 1..H - 1 {
        for x in 1..W - 1 {
            let path = walk(x, y);
            if path.is_empty() || (0..9).any(|k| walk(x + k % 3 - 1, y + k / 3 - 1) != path) {
                continue;
            }
            // The ray's direction at each bounce, reflected off each mirror in turn.
            let mut d = common::walk::primary(frame, (W, H), x, y);
            let mut weights = Vec::new();
            for &m in &path {
                let n = frame.mirrors[m].plane.xyz();
                let mirror = scene.mirror(m);
                weights.push(fresnel::ground_alpha(
                    mirror.alpha as f64,
                    mirror.fresnel,
                    n.dot(d),
                ));
                d -= 2.0 * n.dot(d) * n;
            }
            let clear = scene.clear_color[2] as f64 * 255.0;
            let blue = path
                .iter()
                .zip(&weights)
                .rev()
                .fold(clear, |behind, (&m, &a)| {
                    a * texture(m) + (1.0 - a) * behind
                });
            out.push((x, y, path, blue));
        }
    }
    out
}

/// Per level (a pixel's count of mirrors met), its pixels and the worst blue-channel difference
/// from the expected colour.
fn corridor_errors(
    expected: &[(u32, u32, Vec<usize>, f64)],
    image: &RgbaImage,
) -> Vec<(usize, f64)> {
    let mut levels = vec![(0usize, 0.0f64); 8];
    for (x, y, path, blue) in expected {
        let level = &mut levels[path.len()];
        level.0 += 1;
        level.1 = level
            .1
            .max((image.get_pixel(*x, *y)[2] as f64 - blue).abs());
    }
    levels
}

/// The corridor's bound on a pixel's blue channel, in 8-bit levels, at every level: each level's
/// blend rounds once more (measured: at most 1.6 on lavapipe, levels 1 to 4), and the frame with
/// one wall unweighted is off by 3.7 at level 4, where three blends in front dim it, and by 15 to
/// 66 above.
const LEVEL_BOUND: f64 = 2.5;

/// Fresnel at every level of the recursion, in both backends: in a corridor of two parallel,
/// Fresnel-weighted, flat-textured wall mirrors, each pixel down to the fourth mirror its ray
/// meets (`--depth 3`) is each mirror's texture weighted by its own Schlick weight at its bounce's
/// angle over what lies behind. The test that must fail: the same frame with the right wall's
/// flag off (its images at every level weighted by its alpha alone) is caught.
#[test]
fn every_level_of_the_recursion_weighs_its_mirror_with_fresnel() {
    let path = test_scene_path("fresnel-corridor.toml");
    let scene = planar_reflector::scene_file::load(&path).unwrap();
    let assets = assets_of(&scene);
    let frame = corridor_frame(&scene, 3);
    let mut unweighted = frame.clone();
    unweighted.mirrors[1].fresnel = false;
    let expected = corridor_expected(&scene, &assets, &frame);
    let settings = OffscreenSettings {
        width: W,
        height: H,
        ..OffscreenSettings::default()
    };
    let [vulkan, broken] = with_validated_context(|ctx| {
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        [&frame, &unweighted].map(|f| r.render_frame(f).unwrap().color)
    });
    let mut w = wgpu_msaa4(W, H, RenderOptions::default(), &assets);
    let wgpu = w.render_frame(&frame).unwrap().color;
    w.finish().unwrap();
    for (backend, image) in [("vulkan", &vulkan), ("wgpu", &wgpu)] {
        let errors = corridor_errors(&expected, image);
        println!("{backend}: (pixels, worst blue difference) per level {errors:?}");
        for (level, &(pixels, worst)) in errors.iter().enumerate().skip(1).take(4) {
            assert!(pixels > 200, "{backend}: {pixels} pixels at level {level}");
            assert!(
                worst < LEVEL_BOUND,
                "{backend}: level {level} off by {worst}"
            );
        }
    }
    let errors = corridor_errors(&expected, &broken);
    println!("the right wall unweighted: {errors:?}");
    assert!(
        errors[1..5].iter().all(|&(_, worst)| worst > LEVEL_BOUND),
        "the frame with the right wall unweighted passes at some level: {errors:?}"
    );
}
