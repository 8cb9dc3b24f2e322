//! The planar reflector in a browser: the seed's page, drawn by the same wgpu backend, frame
//! plan and WGSL as the native `reflector --backend wgpu`, on the browser's WebGPU. What differs
//! is only where the surface (the page's canvas) and the frame loop (`requestAnimationFrame`)
//! come from. `scripts/build-web.sh` builds it into `target/web/`.
//!
//! The page (`web/index.html`) holds the canvas and the controls. A change of scene, sample
//! count or method reloads the page with new URL parameters (`params`); the other controls are
//! read every frame. A frame the plan refuses (a rough mirror drawn by the stencil method)
//! shows the clear colour and the refusal's line under the canvas. `?t=T` draws a still frame
//! at time T and `?capture` writes it into `#frame` as a PNG data URL, for the tests. A browser
//! without WebGPU never starts the module: the page says so (`web/index.html`).
#![cfg(target_arch = "wasm32")]

mod files;
mod params;

use std::cell::RefCell;
use std::rc::Rc;

use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings, WindowSurface};
use planar_reflector::frame::FrameState;
use planar_reflector::orbit::Orbit;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::Scene;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{js_sys, Document, HtmlCanvasElement};

use params::{Controls, Params};

/// Frames the renderer keeps data for while earlier ones may still be drawn.
const FRAMES_IN_FLIGHT: usize = 2;

#[wasm_bindgen(start)]
pub fn start() {
    wasm_bindgen_futures::spawn_local(async {
        if let Err(message) = run().await {
            show("status", &message);
            web_sys::console::error_1(&message.into());
        }
    });
}

fn document() -> Document {
    web_sys::window()
        .and_then(|w| w.document())
        .expect("a page has a document")
}

/// Writes `text` into the element `id`.
fn show(id: &str, text: &str) {
    if let Some(element) = document().get_element_by_id(id) {
        element.set_text_content(Some(text));
    }
}

struct App {
    renderer: WgpuRenderer,
    surface: WindowSurface,
    config: wgpu::SurfaceConfiguration,
    scene: Scene,
    params: Params,
    controls: Controls,
    /// The mouse camera: drag to turn, wheel to zoom.
    orbit: Orbit,
    /// The animation's clock: seconds so far, and the page time it was last read.
    time: f32,
    last_ms: Option<f64>,
    slot: usize,
    /// Validation messages already written to the console.
    reported: usize,
}

async fn run() -> Result<(), String> {
    let window = web_sys::window().ok_or("no window")?;
    let search = window.location().search().map_err(|_| "no URL")?;
    let params = Params::from_query(&search)?;
    let scene = files::scene(&params.scene).map_err(|e| e.to_string())?;
    let document = document();
    let controls = Controls::initial(&scene, &search, &document)?;
    let assets = SceneAssets::load_from(&scene, &files::Embedded).map_err(|e| e.to_string())?;
    let canvas: HtmlCanvasElement = document
        .get_element_by_id("view")
        .and_then(|e| e.dyn_into().ok())
        .ok_or("the page has no canvas #view")?;
    let (width, height) = (canvas.width(), canvas.height());
    let settings = WgpuSettings {
        width,
        height,
        samples: params.samples,
        stencil_readback: false,
        render: RenderOptions {
            method: params.method,
            ..RenderOptions::default()
        },
    };
    if params.capture {
        let frame = controls.frame(&scene, None, params.time.unwrap_or(0.0), (width, height));
        return capture(settings, &assets, &frame).await;
    }
    let target = (wgpu::SurfaceTarget::Canvas(canvas), FRAMES_IN_FLIGHT);
    let (renderer, surface) = WgpuRenderer::for_canvas(settings, &assets, target)
        .await
        .map_err(|e| e.to_string())?;
    // Copied from for a capture.
    let config = wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        format: surface.format,
        color_space: wgpu::SurfaceColorSpace::Auto,
        width,
        height,
        present_mode: wgpu::PresentMode::Fifo,
        desired_maximum_frame_latency: FRAMES_IN_FLIGHT as u32,
        alpha_mode: wgpu::CompositeAlphaMode::Opaque,
        view_formats: Vec::new(),
    };
    surface.surface.configure(renderer.device(), &config);
    show(
        "adapter",
        &format!(
            "{} ({:?}), MSAA {}",
            renderer.adapter_info.name, renderer.adapter_info.backend, params.samples
        ),
    );
    let app = App {
        renderer,
        surface,
        config,
        time: params.time.unwrap_or(0.0),
        orbit: Orbit::of(&scene),
        scene,
        params,
        controls,
        last_ms: None,
        slot: 0,
        reported: 0,
    };
    let app = Rc::new(RefCell::new(app));
    listen_to_the_mouse(&app)?;
    // The first frame at once: a still frame for the tests needs no animation frame.
    let first = app.borrow_mut().frame(now());
    show("status", &first.unwrap_or_else(|message| message));
    app.borrow_mut().report_validation();
    animate(app);
    Ok(())
}

/// Drags on the canvas turn the camera and the wheel zooms it, as in the native window.
fn listen_to_the_mouse(app: &Rc<RefCell<App>>) -> Result<(), String> {
    let canvas = document()
        .get_element_by_id("view")
        .ok_or("the page has no canvas #view")?;
    let dragged = app.clone();
    let drag = Closure::<dyn FnMut(web_sys::PointerEvent)>::new(move |e: web_sys::PointerEvent| {
        if e.buttons() != 0 {
            let (dx, dy) = (e.movement_x() as f32, e.movement_y() as f32);
            dragged.borrow_mut().orbit.drag(dx, dy);
        }
    });
    let zoomed = app.clone();
    let wheel = Closure::<dyn FnMut(web_sys::WheelEvent)>::new(move |e: web_sys::WheelEvent| {
        e.prevent_default();
        // A line is about 100 pixels of a wheel's delta; up (negative) is nearer.
        zoomed
            .borrow_mut()
            .orbit
            .zoom((-e.delta_y() / 100.0) as f32);
    });
    let listen = |name: &str, f: &js_sys::Function| {
        canvas
            .add_event_listener_with_callback(name, f)
            .map_err(|_| format!("cannot listen to {name}"))
    };
    listen("pointermove", drag.as_ref().unchecked_ref())?;
    listen("wheel", wheel.as_ref().unchecked_ref())?;
    // The page keeps them for as long as it lives.
    drag.forget();
    wheel.forget();
    Ok(())
}

/// `requestAnimationFrame`'s callback, given the page time in milliseconds.
type FrameCallback = Closure<dyn FnMut(f64)>;

/// Draws a frame on every animation frame of the page.
fn animate(app: Rc<RefCell<App>>) {
    let callback: Rc<RefCell<Option<FrameCallback>>> = Rc::new(RefCell::new(None));
    let next = callback.clone();
    *callback.borrow_mut() = Some(Closure::new(move |now_ms: f64| {
        let mut app = app.borrow_mut();
        match app.frame(now_ms) {
            Ok(line) => show("status", &line),
            Err(message) => show("status", &message),
        }
        app.report_validation();
        if let Some(window) = web_sys::window() {
            if let Some(f) = next.borrow().as_ref() {
                let _ = window.request_animation_frame(f.as_ref().unchecked_ref());
            }
        }
    }));
    let first = callback.borrow();
    if let (Some(window), Some(f)) = (web_sys::window(), first.as_ref()) {
        let _ = window.request_animation_frame(f.as_ref().unchecked_ref());
    }
}

impl App {
    /// One frame at page time `now_ms`: the controls read, the scene's frame planned, recorded
    /// into the canvas's texture, submitted and presented. The line says what was drawn, or
    /// why the plan refused the frame (then only the clear colour is drawn).
    fn frame(&mut self, now_ms: f64) -> Result<String, String> {
        let document = document();
        self.controls = self.controls.read(&document);
        if self.params.time.is_none() {
            if let Some(last) = self.last_ms {
                self.time += ((now_ms - last).max(0.0) / 1000.0) as f32;
            }
        }
        self.last_ms = Some(now_ms);
        let size = (self.config.width, self.config.height);
        let frame = self
            .controls
            .frame(&self.scene, Some(&self.orbit), self.time, size);
        let started = now();
        let (plan, line) = match self.renderer.plan(&frame) {
            Ok(plan) => {
                let line = format!(
                    "stage {}, t = {:.2}: {} draws",
                    self.controls.stage.number(),
                    self.time,
                    plan.passes.iter().map(|p| p.draws.len()).sum::<usize>()
                );
                (plan, line)
            }
            Err(err) => (self.renderer.cleared_plan(&frame), err.to_string()),
        };
        let texture = match self.surface.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(texture)
            | wgpu::CurrentSurfaceTexture::Suboptimal(texture) => texture,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface
                    .surface
                    .configure(self.renderer.device(), &self.config);
                return Ok("the canvas's surface was made again".into());
            }
            other => return Err(format!("the canvas gave no texture: {other:?}")),
        };
        let view = texture.texture.create_view(&Default::default());
        let device = self.renderer.device().clone();
        let mut encoder = device.create_command_encoder(&Default::default());
        self.renderer
            .record(&mut encoder, &plan, Some(&view), self.slot)
            .map_err(|e| e.to_string())?;
        self.renderer.queue().submit([encoder.finish()]);
        let cpu_ms = now() - started;
        self.renderer.queue().present(texture);
        self.slot = (self.slot + 1) % FRAMES_IN_FLIGHT;
        Ok(format!("{line}; CPU {cpu_ms:.2} ms (plan, record, submit)"))
    }

    /// New validation messages, to the console as errors (the tests read them there).
    fn report_validation(&mut self) {
        let errors = self.renderer.errors();
        for message in errors.iter().skip(self.reported) {
            web_sys::console::error_1(&format!("WebGPU validation: {message}").into());
        }
        self.reported = errors.len();
    }
}

/// The tests' still frame: drawn into a texture of the renderer's own (a page's canvas, under
/// headless Chromium's SwiftShader, loses its device after two presents) and read back into
/// `#frame` as a PNG data URL; the browser's validation errors go to the console.
async fn capture(
    settings: WgpuSettings,
    assets: &SceneAssets,
    frame: &FrameState,
) -> Result<(), String> {
    let renderer = WgpuRenderer::offscreen_in_browser(settings, assets)
        .await
        .map_err(|e| e.to_string())?;
    show(
        "adapter",
        &format!(
            "{} ({:?})",
            renderer.adapter_info.name, renderer.adapter_info.backend
        ),
    );
    let renderer = Rc::new(RefCell::new(renderer));
    let kept = renderer.clone();
    let drawn = renderer
        .borrow_mut()
        .render_frame_then(frame, move |image| {
            for message in kept.borrow().errors() {
                web_sys::console::error_1(&format!("WebGPU validation: {message}").into());
            }
            show_capture(image);
        });
    drawn.map_err(|e| e.to_string())?;
    show("status", "captured");
    Ok(())
}

/// The captured frame into `#frame`, as a PNG data URL (opaque: the canvas is).
fn show_capture(image: planar_reflector::Result<image::RgbaImage>) {
    let png = image.and_then(|mut image| {
        for texel in image.pixels_mut() {
            texel.0[3] = 255;
        }
        let mut png = std::io::Cursor::new(Vec::new());
        image
            .write_to(&mut png, image::ImageFormat::Png)
            .map_err(|e| planar_reflector::Error::InvalidArgument(format!("PNG: {e}")))?;
        Ok(png.into_inner())
    });
    // btoa takes a string of one character per byte.
    let encoded = png.map_err(|e| e.to_string()).and_then(|png| {
        let binary: String = png.iter().map(|&b| b as char).collect();
        let window = web_sys::window().ok_or("no window")?;
        window
            .btoa(&binary)
            .map_err(|_| "cannot encode the PNG".to_string())
    });
    match encoded {
        Ok(base64) => show("frame", &format!("data:image/png;base64,{base64}")),
        Err(message) => web_sys::console::error_1(&format!("capture: {message}").into()),
    }
}

/// Milliseconds of page time.
fn now() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}
