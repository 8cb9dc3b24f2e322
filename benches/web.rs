//! The web page's frame times beside the native backends': `scripts/build-web.sh`, then
//! `cargo bench --bench web [-- --frames N]`. The page (`?bench=N`, headless Chromium's WebGPU)
//! times N frames of the seed's animation at 860×540, MSAA 4, stage 4, each read back before the
//! next is recorded; the native wgpu and Vulkan backends time the same frames the same way
//! (`reflector bench`'s rule: frame i at i/60 s, after five untimed ones). It prints each
//! one's medians as a Markdown table, with its device, and writes it to
//! `target/bench-web/web.md`. Nothing is asserted of the times; an error in the browser's
//! console or a validation message fails the run.

// The web tests' DevTools driver, of which the benchmark uses a part.
#[allow(dead_code)]
#[path = "../tests/web/cdp.rs"]
mod cdp;

use std::path::PathBuf;
use std::time::Duration;

use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::bench::measure::frame_time;
use planar_reflector::bench::stats::median;
use planar_reflector::capture::FrameTiming;
use planar_reflector::frame::FrameState;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};
use serde_json::Value;

const W: u32 = 860;
const H: u32 = 540;
const SAMPLES: u32 = 4;
/// Untimed frames first, as the page (`web/src/offscreen.rs`) and `reflector bench` do.
const WARMUP: usize = 5;

/// One backend's timed frames, in milliseconds.
struct Row {
    backend: String,
    device: String,
    plan_ms: Vec<f64>,
    cpu_ms: Vec<f64>,
    gpu_ms: Vec<f64>,
    frame_ms: Vec<f64>,
}

impl Row {
    fn timed(backend: &str, device: String, timings: &[FrameTiming]) -> Row {
        Row {
            backend: backend.into(),
            device,
            plan_ms: timings.iter().map(|t| t.plan_ms).collect(),
            cpu_ms: timings.iter().map(|t| t.cpu_ms).collect(),
            gpu_ms: timings.iter().filter_map(|t| t.gpu_ms).collect(),
            frame_ms: timings.iter().map(|t| t.frame_ms).collect(),
        }
    }
}

fn frames_flag() -> usize {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == "--frames") {
        None => 60,
        Some(i) => match args.get(i + 1).and_then(|n| n.parse().ok()) {
            Some(n) if n > 0 => n,
            _ => {
                eprintln!("bench web: --frames takes a number of frames above 0");
                std::process::exit(2);
            }
        },
    }
}

fn frame(i: usize) -> FrameState {
    FrameState::new(
        &Scene::default(),
        Stage::Oblique,
        frame_time(0.0, i),
        W as f32 / H as f32,
    )
}

/// The page's frames, timed in the browser.
fn page_row(frames: usize) -> Row {
    let page = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web/index.html");
    if !page.is_file() {
        eprintln!(
            "bench web: {} is missing: run scripts/build-web.sh first",
            page.display()
        );
        std::process::exit(1);
    }
    let mut browser = cdp::Browser::launch();
    let url = format!(
        "file://{}?stage=4&msaa={SAMPLES}&bench={frames}",
        page.display()
    );
    let session = browser.open(&url);
    let bench =
        "document.getElementById('bench') ? document.getElementById('bench').textContent : ''";
    let limit = Duration::from_secs(60 + 2 * frames as u64);
    let Some(json) = browser.wait_for(&session, bench, limit) else {
        let status = browser.evaluate(&session, "document.getElementById('status').textContent");
        eprintln!("bench web: the page timed no frames; its status: {status}");
        std::process::exit(1);
    };
    let errors = browser.errors();
    if !errors.is_empty() {
        eprintln!("bench web: the browser's console: {errors:#?}");
        std::process::exit(1);
    }
    let times: Value = serde_json::from_str(&json).expect("the page's JSON");
    let series = |key: &str| -> Vec<f64> {
        let values = times[key].as_array().expect("a series");
        values.iter().map(|v| v.as_f64().expect("a time")).collect()
    };
    let version = browser.call("Browser.getVersion", serde_json::json!({}), None);
    // WebGPU names its adapter by vendor and architecture only (wgpu's name stays empty).
    let adapter =
        "navigator.gpu.requestAdapter().then(a => `${a.info.vendor} ${a.info.architecture}`)";
    let params =
        serde_json::json!({ "expression": adapter, "awaitPromise": true, "returnByValue": true });
    let adapter = browser.call("Runtime.evaluate", params, Some(&session));
    Row {
        backend: "web page (wgpu on WebGPU)".into(),
        device: format!(
            "{} (WebGPU), {}",
            adapter["result"]["value"].as_str().unwrap_or("?"),
            version["product"].as_str().unwrap_or("a browser")
        ),
        plan_ms: series("plan_ms"),
        cpu_ms: series("cpu_ms"),
        gpu_ms: series("gpu_ms"),
        frame_ms: series("frame_ms"),
    }
}

fn wgpu_row(assets: &SceneAssets, frames: usize) -> Row {
    let settings = WgpuSettings {
        width: W,
        height: H,
        samples: SAMPLES,
        stencil_readback: false,
        indirect_first_instance: true,
        render: RenderOptions::default(),
    };
    let mut renderer = WgpuRenderer::new(None, false, settings, assets, &[]).expect("wgpu");
    let timings: Vec<FrameTiming> = (0..WARMUP + frames)
        .map(|i| {
            renderer
                .render_frame(&frame(i))
                .expect("a wgpu frame")
                .timing
        })
        .skip(WARMUP)
        .collect();
    let device = renderer.adapter_info.name.clone();
    renderer.finish().expect("wgpu's validation");
    Row::timed("native wgpu (Vulkan)", device, &timings)
}

fn vulkan_row(assets: &SceneAssets, frames: usize) -> Row {
    let ctx =
        std::sync::Arc::new(Context::new(&ContextOptions::measuring(None, false)).expect("Vulkan"));
    let device = ctx.gpu.name.clone();
    let settings = OffscreenSettings {
        width: W,
        height: H,
        samples: SAMPLES,
        ..OffscreenSettings::default()
    };
    let mut renderer = OffscreenRenderer::new(ctx, settings, assets).expect("the Vulkan renderer");
    let timings: Vec<FrameTiming> = (0..WARMUP + frames)
        .map(|i| {
            renderer
                .render_frame(&frame(i))
                .expect("a Vulkan frame")
                .timing
        })
        .skip(WARMUP)
        .collect();
    Row::timed("native Vulkan", device, &timings)
}

fn cell(samples: &[f64]) -> String {
    median(samples).map_or("–".into(), |m| format!("{m:.2}"))
}

fn main() {
    let frames = frames_flag();
    let assets = SceneAssets::load(&Scene::default()).expect("the seed's assets");
    let rows = [
        page_row(frames),
        wgpu_row(&assets, frames),
        vulkan_row(&assets, frames),
    ];
    let mut table = format!(
        "The seed's scene, stage 4, {W}×{H}, MSAA {SAMPLES}: medians of {frames} frames, in ms \
         (`cargo bench --bench web`)\n\n\
         | backend | device | plan | CPU (record + submit) | GPU (timestamps) | frame (until read back) |\n\
         |---|---|---|---|---|---|\n"
    );
    for r in &rows {
        table += &format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            r.backend,
            r.device,
            cell(&r.plan_ms),
            cell(&r.cpu_ms),
            cell(&r.gpu_ms),
            cell(&r.frame_ms)
        );
    }
    print!("{table}");
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-web");
    std::fs::create_dir_all(&out).expect("target/bench-web");
    let path = out.join("web.md");
    let temporary = out.join("web.md.tmp");
    std::fs::write(&temporary, &table).expect("writing the table");
    std::fs::rename(&temporary, &path).expect("writing the table");
    println!("bench web: wrote {}", path.display());
}
