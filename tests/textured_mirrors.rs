//! The texture method for every mirror at any depth (issue 23): at reflection scale 1 and
//! roughness 0 it composes the stencil method's recursive frame (FLIP bounds, a count over 0.5),
//! with either method per mirror and the two mixed both ways, in both backends; at one sample
//! the two backends' textured frames are the same to the bit on lavapipe. A deliberately broken
//! state (the sampled quad's stencil test off) must be caught.

use crate::common::*;
use image::RgbaImage;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::plan::{state_of, PipelineId, StencilUse};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{ReflectionMethod as Method, Scene, Stage};
use planar_reflector::scene_file;

const W: u32 = 430;
const H: u32 = 270;

/// The shipped multi-mirror scenes and the depth each is drawn at.
fn scenes() -> Vec<(String, Scene, u32)> {
    [
        (scene_path("floor-and-wall.toml"), 3),
        (scene_path("facing-mirrors.toml"), 3),
        (test_scene_path("back-in-floor.toml"), 2),
    ]
    .into_iter()
    .map(|(path, depth)| {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        (name, scene_file::load(&path).unwrap(), depth)
    })
    .collect()
}

fn frame(scene: &Scene, depth: u32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32).with_depth(depth)
}

fn method(method: Method) -> RenderOptions {
    RenderOptions {
        method,
        ..RenderOptions::default()
    }
}

/// `scene` with every mirror's own method set to `methods[i]` (cycled).
fn with_methods(scene: &Scene, methods: &[Method]) -> Scene {
    let mut scene = scene.clone();
    for i in 0..scene.mirror_count() {
        scene.mirror_mut(i).method = Some(methods[i % methods.len()]);
    }
    scene
}

/// Asserts `texture` is `stencil`'s frame: mean FLIP ≤ 0.01, at most `over` pixels over 0.5, at
/// most one in a thousand off by more than 2 levels. The stencil method blends in lavapipe's
/// fixed-function unit, the texture method mixes in the shader: over a mirror the two differ
/// by a level at about half the pixels, without structure (measured: mean FLIP 0.0056 for
/// floor-and-wall at depth 3 and 0.0081 for back-in-floor at depth 2, whose floor fills the
/// frame; the 0.005 holds for facing-mirrors only). Quantizing the shader's texel and
/// alpha to 8 bits as a blend unit might changes neither figure by more than 0.0005.
fn assert_composes(what: &str, stencil: &RgbaImage, texture: &RgbaImage, over: usize) {
    let c = compare(stencil, texture);
    let off = off_by_more_than(stencil, texture, 2);
    println!(
        "{what}: mean FLIP {:.5}, p99 {:.4}, over 0.5: {}, off by more than 2 levels: {off}",
        c.mean_flip,
        c.p99_flip,
        c.count_over(0.5)
    );
    assert!(c.mean_flip <= 0.01, "{what}: mean FLIP {}", c.mean_flip);
    assert!(
        c.count_over(0.5) <= over,
        "{what}: {} over 0.5",
        c.count_over(0.5)
    );
    let limit = (W * H / 1000) as usize;
    assert!(
        off <= limit,
        "{what}: {off} pixels off by more than 2 levels"
    );
}

#[test]
fn at_scale_one_every_textured_mirror_composes_the_stencil_frame_in_both_backends() {
    for (name, scene, depth) in scenes() {
        let assets = assets_of(&scene);
        let frames = [frame(&scene, depth)];
        let stencil = render_both((W, H), method(Method::Stencil), &assets, &frames).remove(0);
        let texture = render_both((W, H), method(Method::Texture), &assets, &frames).remove(0);
        for backend in 0..2 {
            let what = format!("{name} at depth {depth}, backend {backend}");
            assert_composes(&what, &stencil[backend], &texture[backend], 0);
        }
    }
}

#[test]
fn mixed_methods_compose_the_stencil_frame_both_ways() {
    for (name, scene, depth) in scenes() {
        let assets = assets_of(&scene);
        let stencil = [frame(&scene, depth)];
        let reference = render_both((W, H), method(Method::Stencil), &assets, &stencil).remove(0);
        for order in [
            [Method::Texture, Method::Stencil],
            [Method::Stencil, Method::Texture],
        ] {
            let mixed = [frame(&with_methods(&scene, &order), depth)];
            let images = render_both((W, H), method(Method::Stencil), &assets, &mixed).remove(0);
            for backend in 0..2 {
                let what = format!("{name}, mirrors {order:?}, backend {backend}");
                assert_composes(&what, &reference[backend], &images[backend], 0);
            }
        }
    }
}

#[test]
fn at_one_sample_the_backends_texture_every_mirror_to_the_bit() {
    for (name, scene, depth) in scenes() {
        let assets = assets_of(&scene);
        let frames = [frame(&scene, depth)];
        let [vulkan, wgpu] =
            render_both_at((W, H), 1, method(Method::Texture), &assets, &frames).remove(0);
        let differing = differing(&vulkan, &wgpu).iter().filter(|&&d| d).count();
        assert_eq!(
            differing, 0,
            "{name}: {differing} pixels differ between backends"
        );
    }
}

/// The sampled quad's stencil test switched off: the wall, textured, seen in the floor's
/// stencil region paints its texture outside that region wherever its image's rectangle
/// reaches, and the frame is no longer the stencil method's.
#[test]
fn a_sampled_quad_without_its_stencil_test_is_caught() {
    let (name, scene, _) = scenes().remove(0);
    let scene = with_methods(&scene, &[Method::Stencil, Method::Texture]);
    let assets = assets_of(&scene);
    let f = frame(&scene, 2);
    let mut broken = state_of(PipelineId::MirrorSampledLevel);
    broken.stencil = StencilUse::Off;
    let images: Vec<RgbaImage> = with_validated_context(|ctx| {
        [None, Some(broken)]
            .into_iter()
            .map(|state| {
                let overrides: Vec<_> = state
                    .map(|s| (PipelineId::MirrorSampledLevel, s))
                    .into_iter()
                    .collect();
                let settings = OffscreenSettings {
                    width: W,
                    height: H,
                    render: method(Method::Stencil),
                    ..OffscreenSettings::default()
                };
                let mut r =
                    OffscreenRenderer::with_overrides(ctx.clone(), settings, &assets, &overrides)
                        .unwrap();
                r.render_frame(&f).unwrap().color
            })
            .collect()
    });
    let off = off_by_more_than(&images[0], &images[1], 2);
    println!("{name}: the broken state changes {off} pixels by more than 2 levels");
    assert!(
        off > 500,
        "{name}: the broken stencil state went unnoticed ({off} pixels)"
    );
}
