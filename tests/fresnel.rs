//! Fresnel-weighted blending read back from pixels: with nothing to reflect, a ground pixel is
//! `a·T + (1 − a)·C` (flat texture T over the clear colour C that the empty reflection leaves),
//! so its blend weight `a` is measured, and checked against Schlick's weight at the angle of the
//! pixel's ray, from near the camera (steep) to the far edge (grazing), in both backends; without
//! `fresnel` the weight is the ground alpha everywhere.

use crate::common::*;
use glam::{DVec2, DVec4, Vec4Swizzles};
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
