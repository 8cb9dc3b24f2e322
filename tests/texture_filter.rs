//! What each `--texture-filter` must change, read from pixels of an opaque ground seen at a
//! grazing angle (no objects): a one-texel checkerboard, which bilinear sampling aliases into
//! noise and a mip chain averages to grey; and stripes running away from the camera, which
//! trilinear filtering blurs (its one level is chosen by the footprint's long axis) and
//! anisotropic filtering keeps. In both backends.

use crate::common::*;
use image::{Rgba, RgbaImage};
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};
use planar_reflector::texture_filter::TextureFilter;

const W: u32 = 430;
const H: u32 = 270;

fn texture(f: impl Fn(u32, u32) -> bool) -> RgbaImage {
    RgbaImage::from_fn(256, 256, |x, y| {
        let v = if f(x, y) { 255 } else { 0 };
        Rgba([v, v, v, 255])
    })
}

/// The ground alone, opaque, seen from just above it toward the far edge.
fn grazing_scene() -> Scene {
    let mut scene = Scene::default();
    scene.objects.clear();
    scene.reflector.alpha = 1.0;
    scene.camera.eye = glam::DVec3::new(0.0, -0.8, 0.0);
    scene.camera.look_at = glam::DVec3::new(0.0, -1.0, -5.0);
    scene
}

fn render(texture: &RgbaImage, filter: TextureFilter) -> [RgbaImage; 2] {
    let scene = grazing_scene();
    let assets = SceneAssets {
        meshes: vec![seed_mesh()],
        textures: vec![texture.clone()],
    };
    let frame = FrameState::new(&scene, Stage::Blend, 0.5, W as f32 / H as f32);
    let vulkan = with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: W,
            height: H,
            render: RenderOptions {
                texture_filter: Some(filter),
                ..RenderOptions::default()
            },
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        assert_eq!(r.texture_filter(), filter);
        r.render_frame(&frame).unwrap().color
    });
    let mut w = wgpu_msaa4(
        W,
        H,
        RenderOptions {
            texture_filter: Some(filter),
            ..RenderOptions::default()
        },
        &assets,
    );
    assert_eq!(w.texture_filter(), filter);
    let image = w.render_frame(&frame).unwrap().color;
    w.finish().unwrap();
    [vulkan, image]
}

/// Mean and standard deviation of the grey level over the ground's farthest rows (below its far
/// edge, the middle three quarters of the width).
fn far_band(image: &RgbaImage) -> (f64, f64) {
    let clear = clear_255();
    let columns = W / 8..7 * W / 8;
    let is_ground = |y: u32| {
        columns
            .clone()
            .all(|x| max_abs_difference(image.get_pixel(x, y), clear) > 2.0)
    };
    let top = (0..H)
        .find(|&y| is_ground(y))
        .expect("the ground is in view");
    let values: Vec<f64> = (top + 2..top + 10)
        .flat_map(|y| columns.clone().map(move |x| (x, y)))
        .map(|(x, y)| image.get_pixel(x, y)[1] as f64)
        .collect();
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
    (mean, var.sqrt())
}

#[test]
fn a_mip_chain_averages_a_minified_checkerboard_that_bilinear_aliases() {
    let checker = texture(|x, y| (x + y) % 2 == 0);
    let bilinear = render(&checker, TextureFilter::Bilinear);
    let anisotropic = render(&checker, TextureFilter::Anisotropic);
    for backend in 0..2 {
        let (_, aliased) = far_band(&bilinear[backend]);
        let (mean, smooth) = far_band(&anisotropic[backend]);
        println!(
            "backend {backend}: bilinear σ {aliased:.1}; anisotropic mean {mean:.1} σ {smooth:.1}"
        );
        assert!(
            aliased > 3.0 * smooth.max(1.0),
            "σ {aliased} against {smooth}"
        );
        // The checkerboard's average, 127.5 (the texture is sampled as stored, UNORM).
        assert!((mean - 127.5).abs() < 12.0, "mean {mean}");
    }
}

#[test]
fn anisotropic_filtering_keeps_stripes_that_trilinear_blurs() {
    // Stripes 4 texels wide across x: they run away from the camera.
    let stripes = texture(|x, _| (x / 4) % 2 == 0);
    let trilinear = render(&stripes, TextureFilter::Trilinear);
    let anisotropic = render(&stripes, TextureFilter::Anisotropic);
    for backend in 0..2 {
        let (_, blurred) = far_band(&trilinear[backend]);
        let (_, kept) = far_band(&anisotropic[backend]);
        println!("backend {backend}: trilinear σ {blurred:.1}; anisotropic σ {kept:.1}");
        assert!(kept > 2.0 * blurred.max(1.0), "σ {kept} against {blurred}");
    }
}
