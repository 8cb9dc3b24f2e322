//! The web page (`web/`, built by `scripts/build-web.sh` into `target/web/`) in headless
//! Chromium, against the native backends. Its own command, `cargo test --release --test web`
//! after `scripts/build-web.sh`: the page's build and the browser take longer than the README's
//! test command may (see the README's section on the browser).
//!
//! Each frame is the page's `?capture` of the seed's scene at a fixed time: drawn by the wgpu
//! backend on Chromium's WebGPU (SwiftShader, on the CPU) and read back as a PNG. It must agree
//! with the same frame drawn natively by the wgpu and the Vulkan backends on lavapipe, keep each
//! stage's property where the stages differ, and leave no error in the browser's console.

#[path = "web/cdp.rs"]
mod cdp;
#[path = "web/picker.rs"]
mod picker;

use std::path::PathBuf;
use std::time::Duration;

use base64::Engine as _;
use cdp::Browser;
use image::RgbaImage;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::context::Validation;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 860;
const H: u32 = 540;
/// The teapot at the bottom of its jump (stage 4 clips what stage 3 reflects below the
/// plane) and high up (stage 2's reflection leaks past the mirror).
const TIMES: [f32; 2] = [0.0, 1.0];

fn page() -> PathBuf {
    let page = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web/index.html");
    assert!(
        page.is_file(),
        "{} is missing: run scripts/build-web.sh first",
        page.display()
    );
    page
}

/// The page's frame of `stage` at `time`.
fn page_frame(browser: &mut Browser, stage: Stage, time: f32) -> RgbaImage {
    let query = format!("stage={}&t={time}", stage.number());
    let session = browser.open(&capture_url(&query));
    captured(browser, &session)
}

fn capture_url(query: &str) -> String {
    format!("file://{}?{query}&capture", page().display())
}

/// Waits for the frame the page in `session` captures into `#frame`, and empties it (so that
/// the next wait sees the next capture).
fn captured(browser: &mut Browser, session: &str) -> RgbaImage {
    let frame =
        "document.getElementById('frame') ? document.getElementById('frame').textContent : ''";
    let data = browser.wait_for(session, frame, Duration::from_secs(60));
    let status = browser.evaluate(session, "document.getElementById('status').textContent");
    let data = data.unwrap_or_else(|| panic!("no frame from the page; its status: {status}"));
    browser.evaluate(session, "document.getElementById('frame').textContent = ''");
    let base64 = data
        .strip_prefix("data:image/png;base64,")
        .expect("a PNG data URL");
    let png = base64::engine::general_purpose::STANDARD
        .decode(base64)
        .expect("the page's btoa");
    image::load_from_memory(&png).expect("a PNG").to_rgba8()
}

fn frame(stage: Stage, time: f32) -> FrameState {
    FrameState::new(&Scene::default(), stage, time, W as f32 / H as f32)
}

/// The same frames of `scene` natively: wgpu, then Vulkan, on lavapipe at MSAA 4, opaque as
/// the page's.
fn native_frames(scene: &Scene, frames: &[FrameState]) -> Vec<[RgbaImage; 2]> {
    let assets = SceneAssets::load(scene).unwrap();
    let settings = WgpuSettings {
        width: W,
        height: H,
        samples: 4,
        stencil_readback: false,
        indirect_first_instance: true,
        render: RenderOptions::default(),
    };
    let mut w = WgpuRenderer::new(None, true, settings, &assets, &[]).unwrap();
    let ctx = std::sync::Arc::new(
        Context::new(&ContextOptions {
            validation: Validation::Required,
            ..ContextOptions::default()
        })
        .unwrap(),
    );
    let settings = OffscreenSettings {
        width: W,
        height: H,
        samples: 4,
        ..OffscreenSettings::default()
    };
    let log = ctx.validation_log();
    let mut v = OffscreenRenderer::new(ctx, settings, &assets).unwrap();
    let opaque = |mut image: RgbaImage| {
        image.pixels_mut().for_each(|p| p.0[3] = 255);
        image
    };
    let out = frames
        .iter()
        .map(|f| {
            [
                opaque(w.render_frame(f).unwrap().color),
                opaque(v.render_frame(f).unwrap().color),
            ]
        })
        .collect();
    w.finish().unwrap();
    drop(v);
    let errors = log.errors();
    assert!(errors.is_empty(), "Vulkan validation: {errors:#?}");
    out
}

/// The page's frame agrees with a native one: SwiftShader's rasterizer against lavapipe's, at
/// MSAA 4 (bounds from the measured differences, README: "In a browser").
fn assert_agrees(native: &RgbaImage, page: &RgbaImage, what: &str) {
    let c = compare(native, page);
    let over = c.flip.iter().filter(|&&f| f > 0.1).count();
    println!(
        "{what}: mean FLIP {:.5}, p99 {:.4}, {} px over FLIP 0.1, {:.3} % off by > 2 levels",
        c.mean_flip,
        c.p99_flip,
        over,
        100.0 * c.fraction_over_2
    );
    assert!(c.mean_flip <= 0.006 && c.p99_flip <= 0.45, "{what}");
    assert!(over <= 2500, "{what}");
}

/// Pixels where `a` and `b` differ by more than 2 levels in a channel.
fn differing(a: &RgbaImage, b: &RgbaImage) -> Vec<bool> {
    a.pixels()
        .zip(b.pixels())
        .map(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > 2))
        .collect()
}

/// Of the pixels `mask` marks, those where `test` is nearer `wrong` than `right` (the sum of
/// the channels' differences).
fn nearer_wrong(
    mask: &[bool],
    test: &RgbaImage,
    (right, wrong): (&RgbaImage, &RgbaImage),
) -> usize {
    let distance = |p: &image::Rgba<u8>, q: &image::Rgba<u8>| -> u32 {
        (0..3).map(|c| p[c].abs_diff(q[c]) as u32).sum()
    };
    let pixels = test.pixels().zip(right.pixels()).zip(wrong.pixels());
    mask.iter()
        .zip(pixels)
        .filter(|(&m, ((t, r), w))| m && distance(t, w) < distance(t, r))
        .count()
}

#[test]
fn the_page_draws_every_stage_as_the_native_backends_do_and_keeps_each_stages_property() {
    let mut browser = Browser::launch();
    let cases: Vec<(Stage, f32)> = TIMES
        .iter()
        .flat_map(|&t| Stage::ALL.map(|s| (s, t)))
        .collect();
    let frames: Vec<FrameState> = cases.iter().map(|&(s, t)| frame(s, t)).collect();
    let native = native_frames(&Scene::default(), &frames);
    let pages: Vec<RgbaImage> = cases
        .iter()
        .map(|&(s, t)| page_frame(&mut browser, s, t))
        .collect();
    for ((&(stage, time), page), [wgpu, vulkan]) in cases.iter().zip(&pages).zip(&native) {
        for (name, native) in [("wgpu", wgpu), ("Vulkan", vulkan)] {
            let what = format!("stage {} t {time}: page against {name}", stage.number());
            assert_agrees(native, page, &what);
        }
    }
    // Where the stages differ natively, the page shows the later stage's pixels: the stencil
    // keeps the reflection inside the mirror (stage 2's leak gone in stage 3), and the oblique
    // plane clips what lies below it (stage 3 against 4). And its earlier stage the earlier's:
    // a page whose stage 2 drew no leak, or whose stage 3 clipped, would fail.
    let at = |k: usize, stage: Stage| k * 4 + stage.number() as usize - 1;
    // At the bottom of the jump stages 3 and 4 differ; high up, only 2 and 3.
    let checks = [
        (0, Stage::Blend, Stage::Stencil),
        (1, Stage::Blend, Stage::Stencil),
        (0, Stage::Stencil, Stage::Oblique),
    ];
    for (k, before, after) in checks {
        let (b, a) = (&native[at(k, before)][1], &native[at(k, after)][1]);
        let changed = differing(b, a);
        let n = changed.iter().filter(|&&c| c).count();
        let later = nearer_wrong(&changed, &pages[at(k, after)], (a, b));
        let earlier = nearer_wrong(&changed, &pages[at(k, before)], (b, a));
        let (before, after) = (before.number(), after.number());
        println!(
            "t {}: {n} px differ natively between stages {before} and {after}; the page's stage \
             {after} is nearer stage {before} at {later} of them, its stage {before} nearer \
             stage {after} at {earlier}",
            TIMES[k]
        );
        assert!(
            n > 1000,
            "stages {before} and {after} differ too little to check"
        );
        assert!(later * 50 <= n, "the page's stage {after}");
        assert!(earlier * 50 <= n, "the page's stage {before}");
    }
    let errors = browser.errors();
    assert!(errors.is_empty(), "the browser's console: {errors:#?}");
}

/// The console check can fail: a page refusing its URL says so in one line on the page and as
/// an error in the console, which the test above would report.
#[test]
fn a_refused_page_reports_to_the_console() {
    let mut browser = Browser::launch();
    let session = browser.open(&format!("file://{}?msaa=3&capture", page().display()));
    let status = "document.getElementById('status').textContent.includes('msaa') ? \
                  document.getElementById('status').textContent : ''";
    let line = browser.wait_for(&session, status, Duration::from_secs(30));
    assert_eq!(line.as_deref(), Some("?msaa=3: WebGPU offers 1 or 4"));
    // The console's events arrive with the next replies.
    browser.evaluate(&session, "1");
    let errors = browser.errors();
    assert!(
        errors.iter().any(|e| e.contains("?msaa=3")),
        "the console: {errors:#?}"
    );
}
