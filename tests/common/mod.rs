//! Shared test helpers: a validated Vulkan context, the seed's assets, and image predicates.
#![allow(dead_code)]

pub mod walk;
pub mod xvfb;

use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};
use image::{Rgba, RgbaImage};

use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::context::Validation;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::coverage::{classify, screen_polygon, Coverage};
use planar_reflector::frame::FrameState;
use planar_reflector::plan::{state_of, PipelineId, StencilUse};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::Scene;
use planar_reflector::teapot::Mesh;
use planar_reflector::{assets, scene};

/// Runs `f` with a context that has validation and synchronization validation on, then destroys
/// everything and fails on any validation error (leak reports at device destruction included).
pub fn with_validated_context<T>(f: impl FnOnce(&Arc<Context>) -> T) -> T {
    with_validated_context_options(ContextOptions::default(), f)
}

/// As [`with_validated_context`], with other options (validation is required whatever they say).
pub fn with_validated_context_options<T>(
    options: ContextOptions,
    f: impl FnOnce(&Arc<Context>) -> T,
) -> T {
    let options = ContextOptions {
        validation: Validation::Required,
        ..options
    };
    let ctx = Arc::new(Context::new(&options).expect("a Vulkan device with validation layers"));
    let log = ctx.validation_log();
    let out = f(&ctx);
    assert_eq!(
        Arc::strong_count(&ctx),
        1,
        "every renderer is dropped before the context"
    );
    drop(ctx);
    let errors = log.errors();
    assert!(
        errors.is_empty(),
        "{} validation error(s):\n{}",
        errors.len(),
        errors.join("\n")
    );
    out
}

pub fn seed_mesh() -> Mesh {
    assets::load_mesh(&assets::default_mesh_path()).unwrap()
}

pub fn seed_texture() -> RgbaImage {
    assets::load_texture(&assets::default_texture_path()).unwrap()
}

/// The seed's teapot with `texture` on the ground.
pub fn seed_assets(texture: &RgbaImage) -> SceneAssets {
    SceneAssets {
        meshes: vec![seed_mesh()],
        textures: vec![texture.clone()],
    }
}

/// The assets of `scene` (its meshes and texture, loaded).
pub fn assets_of(scene: &Scene) -> SceneAssets {
    SceneAssets::load(scene).unwrap()
}

/// The offscreen renderer's defaults at `width × height`, reading the stencil back.
pub fn stencil_settings(width: u32, height: u32) -> OffscreenSettings {
    OffscreenSettings {
        width,
        height,
        stencil_readback: true,
        ..OffscreenSettings::default()
    }
}

/// An offscreen renderer of the seed's assets (or a flat texture) with `settings`.
pub fn offscreen(
    ctx: &Arc<Context>,
    settings: OffscreenSettings,
    texture: &RgbaImage,
) -> OffscreenRenderer {
    OffscreenRenderer::new(ctx.clone(), settings, &seed_assets(texture)).unwrap()
}

/// The seed's renderer with a deliberately broken state: the reflected teapot's stencil test
/// switched off, so stage 3's reflection leaks out of the mirror as in stage 2.
/// Culling is off: the plan scissors the reflection to the mirror's screen rectangle, which would
/// hide most of the leak; what these tests check is the stencil state itself.
pub fn broken_stencil_offscreen(ctx: &Arc<Context>) -> OffscreenRenderer {
    let mut broken = state_of(PipelineId::ReflectedMasked);
    broken.stencil = StencilUse::Off;
    let mut renderer = OffscreenRenderer::with_overrides(
        ctx.clone(),
        OffscreenSettings::default(),
        &seed_assets(&seed_texture()),
        &[(PipelineId::ReflectedMasked, broken)],
    )
    .unwrap();
    renderer.set_culling(false);
    renderer
}

/// Runs the `reflector` binary with `args`, logging errors only.
pub fn run_reflector(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_reflector"))
        .args(args)
        .env("RUST_LOG", "error")
        .env(VALIDATION_ON.0, VALIDATION_ON.1)
        .output()
        .expect("the reflector binary runs")
}

/// The environment variable that turns validation on in every command the tests run: the suite
/// runs in the release profile, where it is otherwise off.
pub const VALIDATION_ON: (&str, &str) = ("REFLECTOR_VALIDATION", "1");

/// `name` in the folder `folder` of the target's temporary directory, with no file there yet.
pub fn scratch_path(folder: &str, name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(folder);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// A one-colour texture: every ground pixel is then predictable. Each channel blended half and
/// half with the clear colour (100, 149, 237) is a whole level, so that devices that round a
/// blend's halves differently (lavapipe quantizes alpha to 8 bits first, NVIDIA does not)
/// compose the same bytes.
pub const FLAT: [u8; 3] = [200, 121, 61];

pub fn flat_texture() -> RgbaImage {
    RgbaImage::from_pixel(4, 4, Rgba([FLAT[0], FLAT[1], FLAT[2], 255]))
}

/// The ground quad's screen footprint, from the frame's matrices.
pub fn ground_footprint(frame: &FrameState, width: u32, height: u32, margin: f32) -> Vec<Coverage> {
    mirror_footprint(frame, 0, (width, height), margin)
}

/// Mirror `index`'s screen footprint, from the frame's matrices.
pub fn mirror_footprint(
    frame: &FrameState,
    index: usize,
    (width, height): (u32, u32),
    margin: f32,
) -> Vec<Coverage> {
    let unit_quad = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let clip_from_quad = frame.clip_from_world.as_mat4() * frame.mirrors[index].ground.model();
    let polygon = screen_polygon(clip_from_quad, &unit_quad, width, height);
    classify(&polygon, width, height, margin)
}

/// Screen rectangle (min, max) around the real teapot: its model-space bounds projected.
pub fn teapot_screen_box(frame: &FrameState, width: u32, height: u32) -> (Vec2, Vec2) {
    let (lo, hi) = (Vec3::new(-3.0, 0.0, -2.0), Vec3::new(3.434, 3.15, 2.0));
    let mut corners = Vec::new();
    for i in 0..8 {
        corners.push(Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        ));
    }
    let mut min = Vec2::splat(f32::MAX);
    let mut max = Vec2::splat(f32::MIN);
    for c in corners {
        let clip = frame.clip_from_object(0) * c.extend(1.0);
        let ndc = clip.truncate().truncate() / clip.w;
        let p = Vec2::new(
            (ndc.x * 0.5 + 0.5) * width as f32,
            (ndc.y * 0.5 + 0.5) * height as f32,
        );
        min = min.min(p);
        max = max.max(p);
    }
    (min - 2.0, max + 2.0)
}

pub fn in_box(x: u32, y: u32, (min, max): (Vec2, Vec2)) -> bool {
    let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
    p.cmpge(min).all() && p.cmple(max).all()
}

/// Pixels where two renders differ at all.
pub fn differing(a: &RgbaImage, b: &RgbaImage) -> Vec<bool> {
    a.pixels().zip(b.pixels()).map(|(p, q)| p != q).collect()
}

/// A scene file shipped in `assets/scenes/`.
/// A test-only scene of `tests/scenes`.
pub fn test_scene_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scenes")
        .join(name)
}

pub fn scene_path(name: &str) -> std::path::PathBuf {
    planar_reflector::assets::asset_dir()
        .join("scenes")
        .join(name)
}

/// A shipped scene with a hundred copies of its first object added on a wide grid around it:
/// some in each mirror's view, many behind the camera or outside every portal, near and far.
pub fn crowded(name: &str) -> Scene {
    let mut scene = planar_reflector::scene_file::load(&scene_path(name)).unwrap();
    let first = scene.objects[0];
    for i in 0..100 {
        let mut copy = first;
        copy.position += DVec3::new(
            (i % 10) as f64 * 2.1 - 9.5,
            0.0,
            (i / 10) as f64 * 2.3 - 12.0,
        );
        scene.objects.push(copy);
    }
    scene
}

/// Pixels where some colour channel of two renders differs by more than `levels`.
pub fn off_by_more_than(a: &RgbaImage, b: &RgbaImage, levels: i32) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|k| (p[k] as i32 - q[k] as i32).abs() > levels))
        .count()
}

/// `alpha·src + (1 − alpha)·dst`, per channel, in 0..255.
pub fn blend(alpha: f32, src: [f32; 3], dst: [f32; 3]) -> [f32; 3] {
    [0, 1, 2].map(|c| alpha * src[c] + (1.0 - alpha) * dst[c])
}

pub fn clear_255() -> [f32; 3] {
    let c = scene::CLEAR_COLOR;
    [c[0] * 255.0, c[1] * 255.0, c[2] * 255.0]
}

pub fn rgb_f32(p: &Rgba<u8>) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

pub fn max_abs_difference(p: &Rgba<u8>, expected: [f32; 3]) -> f32 {
    (0..3)
        .map(|c| (p[c] as f32 - expected[c]).abs())
        .fold(0.0, f32::max)
}

/// Where failing image tests put what they saw: `target/test-output/`.
pub fn output_dir() -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("test-output");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The wgpu renderer at MSAA 4 on a `width × height` target with `render`, validated, drawing
/// `assets`, on the first Vulkan adapter (the device the Vulkan tests take). Each frame fails on
/// a validation error; [`WgpuRenderer::finish`] checks its destruction too.
pub fn wgpu_msaa4(
    width: u32,
    height: u32,
    render: RenderOptions,
    assets: &SceneAssets,
) -> WgpuRenderer {
    let settings = WgpuSettings {
        width,
        height,
        samples: 4,
        stencil_readback: false,
        indirect_first_instance: true,
        render,
    };
    WgpuRenderer::new(None, true, settings, assets, &[]).expect("wgpu on a Vulkan adapter")
}

/// A validated wgpu renderer of `width × height` at one sample that reads its stencil back
/// (WebGPU reads the stencil back at one sample only), at the renderer's defaults.
pub fn wgpu_stencil(width: u32, height: u32, assets: &SceneAssets) -> WgpuRenderer {
    wgpu_stencil_with(width, height, assets, true)
}

/// The same, its culled draws finding their instances as adapters without
/// indirect-first-instance make them (`indirect_first_instance: false`) or not.
pub fn wgpu_stencil_with(
    width: u32,
    height: u32,
    assets: &SceneAssets,
    indirect_first_instance: bool,
) -> WgpuRenderer {
    let settings = WgpuSettings {
        width,
        height,
        samples: 1,
        stencil_readback: true,
        indirect_first_instance,
        render: RenderOptions::default(),
    };
    WgpuRenderer::new(None, true, settings, assets, &[]).expect("wgpu on a Vulkan adapter")
}

/// Each of `frames` from both backends (Vulkan at its defaults but `render`, wgpu at MSAA 4), on
/// a `width × height` target, validated: `[vulkan, wgpu]` per frame.
pub fn render_both(
    size: (u32, u32),
    render: RenderOptions,
    assets: &SceneAssets,
    frames: &[FrameState],
) -> Vec<[RgbaImage; 2]> {
    render_both_at(size, 4, render, assets, frames)
}

/// The same with both backends at `samples` per pixel.
pub fn render_both_at(
    (width, height): (u32, u32),
    samples: u32,
    render: RenderOptions,
    assets: &SceneAssets,
    frames: &[FrameState],
) -> Vec<[RgbaImage; 2]> {
    let vulkan: Vec<RgbaImage> = with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width,
            height,
            samples,
            render,
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, assets).unwrap();
        frames
            .iter()
            .map(|f| r.render_frame(f).unwrap().color)
            .collect()
    });
    let settings = WgpuSettings {
        width,
        height,
        samples,
        stencil_readback: false,
        indirect_first_instance: true,
        render,
    };
    let mut w =
        WgpuRenderer::new(None, true, settings, assets, &[]).expect("wgpu on a Vulkan adapter");
    let images = vulkan
        .into_iter()
        .zip(frames)
        .map(|(v, f)| [v, w.render_frame(f).unwrap().color])
        .collect();
    w.finish().unwrap();
    images
}
