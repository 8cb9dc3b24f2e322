//! The planar reflector in a browser: the seed's page, drawn by the same wgpu backend, frame
//! plan and WGSL as the native `reflector --backend wgpu`, on the browser's WebGPU. What differs
//! is only where the surface (the page's canvas) and the frame loop (`requestAnimationFrame`)
//! come from. `scripts/build-web.sh` builds it into `target/web/`.
//!
//! The page (`web/index.html`) holds the canvas and the controls. A change of shipped scene,
//! sample count or method reloads the page with new URL parameters (`params`); a scene file
//! picked on the page (`picker`) replaces the drawn scene in place; the other controls are read
//! when one of them moves. A frame the plan refuses (a rough mirror drawn by the stencil method)
//! shows the clear colour and the refusal's line under the canvas. `?t=T` draws a still frame at
//! time T, `?capture` writes it into `#frame` as a PNG and `?bench=N` times N frames into
//! `#bench` (`offscreen`), for the tests and the benchmark. A browser without WebGPU never
//! starts the module: the page says so (`web/index.html`).
#![cfg(target_arch = "wasm32")]

mod files;
mod offscreen;
mod params;
mod picker;

use std::cell::RefCell;
use std::rc::Rc;

use planar_reflector::assets::{Files, SceneAssets};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings, WindowSurface};
use planar_reflector::orbit::Orbit;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::Scene;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{Document, HtmlCanvasElement, HtmlInputElement};

use params::{Controls, Params};

/// Frames the renderer keeps data for while earlier ones may still be drawn.
const FRAMES_IN_FLIGHT: usize = 2;

thread_local! {
    /// What the canvas shows: replaced when a scene file is picked.
    static APP: RefCell<Option<App>> = const { RefCell::new(None) };
}

#[wasm_bindgen(start)]
pub fn start() {
    wasm_bindgen_futures::spawn_local(async {
        if let Err(message) = run().await {
            fail(&message);
        }
    });
}

/// A line the page shows, and an error in the console (the tests read it there).
fn fail(message: &str) {
    show("status", message);
    web_sys::console::error_1(&message.into());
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

fn query() -> Result<String, String> {
    let window = web_sys::window().ok_or("no window")?;
    window.location().search().map_err(|_| "no URL".into())
}

async fn run() -> Result<(), String> {
    let params = Params::from_query(&query()?)?;
    let scene = files::scene(&params.scene).map_err(|e| e.to_string())?;
    listen_to_the_picker(&params)?;
    if !params.capture && params.bench.is_none() {
        listen_to_the_mouse()?;
        listen_to_the_controls()?;
        animate();
    }
    show_scene(scene, &files::Embedded, &params).await
}

/// Draws `scene`, its meshes and textures read from `files`, as the URL asks: one still frame
/// captured, frames timed, or the canvas's animation (replacing what it showed).
async fn show_scene(scene: Scene, files: &dyn Files, params: &Params) -> Result<(), String> {
    let document = document();
    let controls = Controls::initial(&scene, &query()?, &document)?;
    let assets = SceneAssets::load_from(&scene, files).map_err(|e| e.to_string())?;
    let canvas: HtmlCanvasElement = document
        .get_element_by_id("view")
        .and_then(|e| e.dyn_into().ok())
        .ok_or("the page has no canvas #view")?;
    let size = (canvas.width(), canvas.height());
    let settings = WgpuSettings {
        width: size.0,
        height: size.1,
        samples: params.samples,
        stencil_readback: false,
        indirect_first_instance: true,
        render: RenderOptions {
            method: params.method,
            ..RenderOptions::default()
        },
    };
    let time = params.time.unwrap_or(0.0);
    if params.capture || params.bench.is_some() {
        let mut renderer = offscreen::renderer(settings, &assets).await?;
        let viewed = controls.view(&scene, None);
        return match params.bench {
            Some(count) => {
                let frame_at = |t| controls.frame(&viewed, t, size);
                offscreen::bench(&mut renderer, &settings, frame_at, (time, count)).await
            }
            None => offscreen::capture(&mut renderer, &controls.frame(&viewed, time, size)).await,
        };
    }
    // The old renderer lets go of the canvas before the new one configures it.
    APP.with(|app| app.borrow_mut().take());
    let target = (wgpu::SurfaceTarget::Canvas(canvas), FRAMES_IN_FLIGHT);
    let (renderer, surface) = WgpuRenderer::for_canvas(settings, &assets, target)
        .await
        .map_err(|e| e.to_string())?;
    let app = App::new(renderer, surface, scene, params, controls);
    APP.with(|slot| *slot.borrow_mut() = Some(app));
    // The first frame at once: a still frame needs no animation frame.
    draw(now());
    Ok(())
}

/// A scene file picked on the page (with the meshes and textures it names) is drawn in place of
/// the one shown, or captured where the URL asks for captures.
fn listen_to_the_picker(params: &Params) -> Result<(), String> {
    let input: HtmlInputElement = document()
        .get_element_by_id("scene-file")
        .and_then(|e| e.dyn_into().ok())
        .ok_or("the page has no file picker #scene-file")?;
    let picker = input.clone();
    let params = params.clone();
    let picked = Closure::<dyn FnMut()>::new(move || {
        let (input, params) = (picker.clone(), params.clone());
        wasm_bindgen_futures::spawn_local(async move {
            show("status", "loading the picked scene…");
            let shown = match picker::scene(&input).await {
                Ok((scene, files, name)) => {
                    show("scene-name", &format!("picked: {name}"));
                    show_scene(scene, &files, &params).await
                }
                Err(message) => Err(message),
            };
            if let Err(message) = shown {
                fail(&message);
            }
        });
    });
    input
        .add_event_listener_with_callback("change", picked.as_ref().unchecked_ref())
        .map_err(|_| "cannot listen to the file picker")?;
    // The page keeps it for as long as it lives.
    picked.forget();
    Ok(())
}

/// Listens to `name` events of the element `id` for as long as the page lives.
fn listen<E: wasm_bindgen::convert::FromWasmAbi + 'static>(
    id: &str,
    name: &str,
    f: impl FnMut(E) + 'static,
) -> Result<(), String> {
    let element = document()
        .get_element_by_id(id)
        .ok_or(format!("the page has no #{id}"))?;
    let callback = Closure::<dyn FnMut(E)>::new(f);
    element
        .add_event_listener_with_callback(name, callback.as_ref().unchecked_ref())
        .map_err(|_| format!("cannot listen to {name}"))?;
    callback.forget();
    Ok(())
}

/// Runs `f` on the shown scene's app, where one is shown.
fn with_app(f: impl FnOnce(&mut App)) {
    APP.with(|app| {
        if let Some(app) = app.borrow_mut().as_mut() {
            f(app);
        }
    });
}

/// Drags on the canvas turn the camera and the wheel zooms it, as in the native window.
fn listen_to_the_mouse() -> Result<(), String> {
    listen("view", "pointermove", |e: web_sys::PointerEvent| {
        if e.buttons() != 0 {
            let (dx, dy) = (e.movement_x() as f32, e.movement_y() as f32);
            with_app(|app| {
                app.orbit.drag(dx, dy);
                app.viewed = None;
            });
        }
    })?;
    listen("view", "wheel", |e: web_sys::WheelEvent| {
        e.prevent_default();
        // A line is about 100 pixels of a wheel's delta; up (negative) is nearer.
        let lines = (-e.delta_y() / 100.0) as f32;
        with_app(|app| {
            app.orbit.zoom(lines);
            app.viewed = None;
        });
    })
}

/// A moved control is read before the next frame.
fn listen_to_the_controls() -> Result<(), String> {
    for name in ["input", "change"] {
        listen("controls", name, |_: web_sys::Event| {
            with_app(|app| app.moved = true);
        })?;
    }
    Ok(())
}

/// Draws the shown scene's frame at page time `now_ms`, and says what it drew.
fn draw(now_ms: f64) {
    with_app(|app| {
        match app.frame(now_ms) {
            Ok(line) | Err(line) => show("status", &line),
        }
        app.report_validation();
    });
}

/// `requestAnimationFrame`'s callback, given the page time in milliseconds.
type FrameCallback = Closure<dyn FnMut(f64)>;

/// Draws a frame on every animation frame of the page, of whichever scene is shown then.
fn animate() {
    let callback: Rc<RefCell<Option<FrameCallback>>> = Rc::new(RefCell::new(None));
    let next = callback.clone();
    let request = |f: &FrameCallback| {
        if let Some(window) = web_sys::window() {
            let _ = window.request_animation_frame(f.as_ref().unchecked_ref());
        }
    };
    *callback.borrow_mut() = Some(Closure::new(move |now_ms: f64| {
        draw(now_ms);
        if let Some(f) = next.borrow().as_ref() {
            request(f);
        }
    }));
    let first = callback.borrow();
    if let Some(f) = first.as_ref() {
        request(f);
    }
}

struct App {
    renderer: WgpuRenderer,
    surface: WindowSurface,
    config: wgpu::SurfaceConfiguration,
    scene: Scene,
    params: Params,
    controls: Controls,
    /// A control moved since the frame before: read them again.
    moved: bool,
    /// The mouse camera: drag to turn, wheel to zoom.
    orbit: Orbit,
    /// The scene with the controls and the camera applied; `None` once either moves.
    viewed: Option<Scene>,
    /// The animation's clock: seconds so far, and the page time it was last read.
    time: f32,
    last_ms: Option<f64>,
    slot: usize,
    /// Validation messages already written to the console.
    reported: usize,
}

impl App {
    fn new(
        renderer: WgpuRenderer,
        surface: WindowSurface,
        scene: Scene,
        params: &Params,
        controls: Controls,
    ) -> App {
        let (width, height) = (renderer.settings().width, renderer.settings().height);
        let config = wgpu::SurfaceConfiguration {
            // Copied from for a capture.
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
        let info = &renderer.adapter_info;
        let line = format!(
            "{} ({:?}), MSAA {}",
            info.name, info.backend, params.samples
        );
        show("adapter", &line);
        App {
            renderer,
            surface,
            config,
            time: params.time.unwrap_or(0.0),
            orbit: Orbit::of(&scene),
            scene,
            params: params.clone(),
            controls,
            moved: false,
            viewed: None,
            last_ms: None,
            slot: 0,
            reported: 0,
        }
    }

    /// One frame at page time `now_ms`: the scene's frame planned, recorded into the canvas's
    /// texture, submitted and presented. The line says what was drawn, or why the plan refused
    /// the frame (then only the clear colour is drawn).
    fn frame(&mut self, now_ms: f64) -> Result<String, String> {
        if std::mem::take(&mut self.moved) {
            let controls = self.controls.read(&document());
            if controls != self.controls {
                self.controls = controls;
                self.viewed = None;
            }
        }
        if self.params.time.is_none() {
            if let Some(last) = self.last_ms {
                self.time += ((now_ms - last).max(0.0) / 1000.0) as f32;
            }
        }
        self.last_ms = Some(now_ms);
        let viewed = self
            .viewed
            .get_or_insert_with(|| self.controls.view(&self.scene, Some(&self.orbit)));
        let size = (self.config.width, self.config.height);
        let frame = self.controls.frame(viewed, self.time, size);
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

/// Milliseconds of page time.
fn now() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}
