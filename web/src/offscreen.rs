//! The page's frames for the tests and the benchmark, drawn into a texture of the renderer's own
//! and read back (a page's canvas, under headless Chromium's SwiftShader, loses its device after
//! two presents): `?capture` writes one frame into `#frame` as a PNG data URL, `?bench=N` times
//! N frames of the animation and writes their times into `#bench` as JSON. The browser's
//! validation errors go to the console, where the tests read them.

use std::cell::RefCell;
use std::rc::Rc;

use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::capture::Capture;
use planar_reflector::frame::FrameState;
use serde::Serialize;
use wasm_bindgen::JsValue;
use wasm_bindgen_futures::JsFuture;
use web_sys::js_sys;

use crate::show;

/// Untimed frames before a benchmark's timed ones (shader and pipeline warm-up).
const WARMUP: usize = 5;

pub async fn renderer(
    settings: WgpuSettings,
    assets: &SceneAssets,
) -> Result<WgpuRenderer, String> {
    let renderer = WgpuRenderer::offscreen_in_browser(settings, assets)
        .await
        .map_err(|e| e.to_string())?;
    show("adapter", &adapter_line(&renderer));
    Ok(renderer)
}

fn adapter_line(renderer: &WgpuRenderer) -> String {
    let info = &renderer.adapter_info;
    format!("{} ({:?})", info.name, info.backend)
}

/// Draws `frame` and waits, without blocking the page, until it has been read back.
async fn drawn(renderer: &mut WgpuRenderer, frame: &FrameState) -> Result<Capture, String> {
    let result: Rc<RefCell<Option<Result<Capture, String>>>> = Rc::new(RefCell::new(None));
    let filled = result.clone();
    let promise = js_sys::Promise::new(&mut |resolve, _reject| {
        let into = filled.clone();
        let resolved = resolve.clone();
        let started = renderer.render_frame_then(frame, move |capture| {
            *into.borrow_mut() = Some(capture.map_err(|e| e.to_string()));
            let _ = resolved.call0(&JsValue::NULL);
        });
        if let Err(err) = started {
            *filled.borrow_mut() = Some(Err(err.to_string()));
            let _ = resolve.call0(&JsValue::NULL);
        }
    });
    let _ = JsFuture::from(promise).await;
    let capture = result.borrow_mut().take();
    let capture = capture.unwrap_or_else(|| Err("the frame never finished".into()));
    if capture.is_err() {
        report_validation(renderer);
    }
    capture
}

/// The renderer's validation messages, to the console as errors: once, where the page's frames
/// end.
fn report_validation(renderer: &WgpuRenderer) {
    for message in renderer.errors() {
        web_sys::console::error_1(&format!("WebGPU validation: {message}").into());
    }
}

/// The tests' still frame into `#frame`, as a PNG data URL (opaque: the canvas is).
pub async fn capture(renderer: &mut WgpuRenderer, frame: &FrameState) -> Result<(), String> {
    let capture = drawn(renderer, frame).await?;
    report_validation(renderer);
    let mut image = capture.color;
    for texel in image.pixels_mut() {
        texel.0[3] = 255;
    }
    let mut png = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| format!("PNG: {e}"))?;
    // btoa takes a string of one character per byte.
    let binary: String = png.into_inner().iter().map(|&b| b as char).collect();
    let window = web_sys::window().ok_or("no window")?;
    let base64 = window
        .btoa(&binary)
        .map_err(|_| "cannot encode the PNG".to_string())?;
    show("frame", &format!("data:image/png;base64,{base64}"));
    show("status", "captured");
    Ok(())
}

/// What `#bench` holds: each timed frame's times in milliseconds, in order.
#[derive(Serialize)]
struct Times {
    width: u32,
    height: u32,
    samples: u32,
    /// Planning the frame (culling, instance order).
    plan_ms: Vec<f64>,
    /// Recording and submitting it (its uniforms and instances written).
    cpu_ms: Vec<f64>,
    /// From the timestamps around its passes; empty where the adapter has none.
    gpu_ms: Vec<f64>,
    /// From the start of recording until the frame was read back.
    frame_ms: Vec<f64>,
}

/// Times `count` frames of the animation, frame i at `start + i/60` s as the native benchmark
/// draws them, after [`WARMUP`] untimed ones, one after the other (each read back before the
/// next is recorded, as natively).
pub async fn bench(
    renderer: &mut WgpuRenderer,
    settings: &WgpuSettings,
    frame_at: impl Fn(f32) -> FrameState,
    (start, count): (f32, usize),
) -> Result<(), String> {
    let mut times = Times {
        width: settings.width,
        height: settings.height,
        samples: settings.samples,
        plan_ms: Vec::new(),
        cpu_ms: Vec::new(),
        gpu_ms: Vec::new(),
        frame_ms: Vec::new(),
    };
    for i in 0..WARMUP + count {
        let timing = drawn(renderer, &frame_at(start + i as f32 / 60.0))
            .await?
            .timing;
        if i >= WARMUP {
            times.plan_ms.push(timing.plan_ms);
            times.cpu_ms.push(timing.cpu_ms);
            times.gpu_ms.extend(timing.gpu_ms);
            times.frame_ms.push(timing.frame_ms);
        }
        show(
            "status",
            &format!("timing: frame {} of {}", i + 1, WARMUP + count),
        );
    }
    report_validation(renderer);
    let json = serde_json::to_string(&times).map_err(|e| e.to_string())?;
    show("bench", &json);
    show("status", "timed");
    Ok(())
}
