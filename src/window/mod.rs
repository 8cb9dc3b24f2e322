//! The windowed demo: winit 0.30, a swapchain, the scene drawn by either backend's renderer
//! (`--backend vulkan`, the default, or `wgpu`) executing the same plan as the offscreen
//! capture, and an egui panel with the seed's sliders, the frame's timings and the backend's
//! name. `backend.rs` is what the window asks of a backend; `vulkan/` and `wgpu/` answer it.
//!
//! A Vulkan frame: wait for the frame slot's fence (then its timestamps and deferred texture
//! frees are safe to read and run), acquire an image (semaphore per frame slot), record the scene
//! passes into the image's framebuffers, optionally copy the image out for a screenshot, draw the
//! panel in an overlay pass that ends in `PRESENT_SRC_KHR`, submit (waiting on the acquire
//! semaphore at colour output, signalling the image's render-finished semaphore and the slot's
//! fence), present. A wgpu frame is the same in WebGPU's terms: read the slot's timestamps once
//! its submission has finished, take the surface's texture, record the plan and the panel into
//! one encoder, submit, present. An out-of-date or suboptimal swapchain (surface) is recreated;
//! a 0×0 window draws nothing.

mod backend;
pub mod controls;
mod hud;
mod mirror_panel;
mod report;
mod vulkan;
#[cfg(feature = "wgpu")]
mod wgpu;

use backend::{FrameInput, FrameOutcome, RendererChoices, WindowBackend};
use report::FrameFacts;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use crate::backend::vulkan::vk::context::Validation;
use crate::backend::vulkan::vk::DepthFormat;
use crate::frame_spec::{drawn_frame, FrameSpec};
use crate::scene::{ClipMethod, Stage};
use crate::{Error, Result};
use controls::{Input, ViewState};
pub use report::{UploadProbe, ViewReport, WindowReport};

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// The backend that draws the window's frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    Vulkan,
    /// wgpu (feature `wgpu`), WebGPU as the seed used it, run natively.
    Wgpu,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Vulkan => "Vulkan",
            Backend::Wgpu => "wgpu",
        }
    }
}

/// How presented images are queued (where the surface lacks it, FIFO, with a log line).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresentMode {
    Fifo,
    Mailbox,
    Immediate,
}

pub struct WindowOptions {
    pub backend: Backend,
    /// The frame the flags ask for: the panel and the keys then change its scene and choices,
    /// and every frame is composed from those by `frame_spec::drawn_frame`, as `render`'s is.
    pub spec: FrameSpec,
    pub time: f32,
    pub animate: bool,
    pub msaa: u32,
    pub size: (u32, u32),
    pub present_mode: PresentMode,
    /// The Vulkan backend's depth-stencil format (wgpu's is Depth24PlusStencil8).
    pub depth_format: Option<DepthFormat>,
    pub gpu: Option<String>,
    pub validation: Validation,
    /// Exit after this many presented frames.
    pub frames: Option<u64>,
    /// Save the last frame here on exit (the scene without the panel).
    pub screenshot: Option<PathBuf>,
    /// Screenshots include the panel.
    pub screenshot_with_panel: bool,
    /// Scripted checks: stage `(n / 3) % 4 + 1` at frame n.
    pub cycle_stages: bool,
    /// Scripted checks: ask for these window sizes in turn, one every 3 frames.
    pub resize_sequence: Vec<(u32, u32)>,
    /// Scripted checks: report this many out-of-date swapchains, alternately at acquire (before
    /// acquiring, as if the call had returned it) and after a present, each recreating.
    pub inject_out_of_date: u64,
    /// Faults to inject (tests, Vulkan backend): an allocation that fails, a submission from
    /// which the device is lost.
    pub faults: Option<Arc<crate::backend::vulkan::vk::faults::Faults>>,
    /// Print resident and device memory every this many presented frames (a windowed soak).
    pub memory_every: Option<u64>,
    /// Measure the panel's texture uploads: load a new 512×512 panel texture every this many
    /// frames, and report the frame times of frames with and without an upload.
    pub upload_probe_every: Option<u64>,
}

/// Whether a display is reachable; the message says what to do otherwise.
pub fn check_display() -> Result<()> {
    let has = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    if has("DISPLAY") || has("WAYLAND_DISPLAY") {
        Ok(())
    } else {
        Err(Error::Unsupported(
            "no display (neither DISPLAY nor WAYLAND_DISPLAY is set): use `reflector render --out frame.png` to render offscreen, or run under xvfb-run".into(),
        ))
    }
}

pub fn run(options: WindowOptions) -> Result<WindowReport> {
    check_options(&options)?;
    check_display()?;
    let event_loop = EventLoop::new().map_err(|e| {
        Error::Unsupported(format!(
            "cannot open the display ({e}): use `reflector render --out frame.png` to render offscreen"
        ))
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let state = ViewState {
        animate: options.animate,
        clip: options.spec.choices.clip,
        method: options.spec.render.method,
        reflection_scale: options.spec.render.reflection_scale,
        depth: options.spec.choices.depth,
        ..ViewState::new(
            options.spec.scene.clone(),
            options.spec.choices.stage,
            options.time,
            options.msaa,
        )
    };
    let mut app = App {
        options,
        state,
        window: None,
        gpu: None,
        egui_ctx: egui::Context::default(),
        egui_state: None,
        error: None,
        report: WindowReport::default(),
        last_frame: None,
        dragging: false,
        cursor: None,
        hud: hud::HudStats::default(),
        pending_textures: egui::TexturesDelta::default(),
        last_clip_method: None,
        probe_texture: None,
        refusal: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::window("the window's event loop failed", e))?;
    let mut report = std::mem::take(&mut app.report);
    report.view = app.gpu.as_ref().map(|gpu| ViewReport {
        backend: gpu.backend(),
        stage: app.state.stage,
        orbit: app.state.orbit,
        panel_visible: app.state.panel_visible,
        jumping: app.state.jumping(),
        extent: gpu.extent(),
        mirror: app.state.selected_mirror + 1,
        mirror_centre: app.state.scene.mirror(app.state.selected_mirror).centre(),
        depth: app.state.depth,
        refused: app.refusal.is_some(),
    });
    let error = app.error.take();
    // The GPU state goes before the window; its validation errors include its teardown's.
    if let Some(gpu) = app.gpu.take() {
        report.validation_errors = gpu.finish();
    }
    drop(app);
    match error {
        Some(err) => Err(err),
        None => Ok(report),
    }
}

struct App {
    options: WindowOptions,
    state: ViewState,
    // Dropped in this order: the GPU state (surface included) before the window.
    gpu: Option<Box<dyn WindowBackend>>,
    egui_state: Option<egui_winit::State>,
    window: Option<Arc<Window>>,
    egui_ctx: egui::Context,
    error: Option<Error>,
    report: WindowReport,
    last_frame: Option<Instant>,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    hud: hud::HudStats,
    pending_textures: egui::TexturesDelta,
    last_clip_method: Option<&'static str>,
    /// The texture `upload_probe_every` loads; replacing it frees the previous one.
    probe_texture: Option<egui::TextureHandle>,
    /// Why the plan refuses the view's frame (its line), shown in the panel.
    refusal: Option<String>,
}

impl Drop for App {
    fn drop(&mut self) {
        // Whatever egui still asked for dies with its renderer.
        self.pending_textures.clear();
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, err: Error) {
        if self.error.is_none() {
            self.error = Some(err);
        }
        event_loop.exit();
    }

    fn input(&mut self, input: Input) {
        self.state.apply(input);
    }

    fn key(&mut self, key: &winit::keyboard::Key) {
        if let Some(input) = controls::input_for_key(key) {
            self.input(input);
        }
    }

    /// The scripted changes of frame `n` (`--cycle-stages`, the resize sequence) and the view's
    /// animation by `dt` seconds.
    fn step(&mut self, window: &Window, dt: f32) {
        let n = self.report.frames;
        if self.options.cycle_stages {
            self.state.stage = Stage::ALL[(n / 3 % 4) as usize];
        }
        if !self.options.resize_sequence.is_empty() && n % 3 == 0 && n > 0 {
            let index = (n / 3 - 1) as usize;
            if let Some(&(w, h)) = self.options.resize_sequence.get(index) {
                let _ = window.request_inner_size(winit::dpi::PhysicalSize::new(w, h));
            }
        }
        self.state.advance(dt);
    }

    /// The panel of this frame, tessellated, its texture changes queued for the next frame that
    /// applies them; `caps` are the device's sample counts and anisotropy.
    fn panel(
        &mut self,
        window: &Window,
        frame_state: &crate::frame::FrameState,
        caps: (&[u32], bool),
        (backend, clip_method): (Backend, &str),
    ) -> (Vec<egui::ClippedPrimitive>, f32) {
        let raw_input = match self.egui_state.as_mut() {
            Some(state) => state.take_egui_input(window),
            None => egui::RawInput::default(),
        };
        let full_output = self.egui_ctx.run_ui(raw_input, |ui| {
            if self.state.panel_visible {
                hud::panel(
                    ui,
                    &mut self.state,
                    &self.hud,
                    caps,
                    (backend.name(), clip_method),
                    self.refusal.as_deref(),
                );
                let size = ui.ctx().content_rect().size();
                mirror_panel::outline(ui.ctx(), &self.state, frame_state, size);
            }
        });
        if let Some(state) = self.egui_state.as_mut() {
            state.handle_platform_output(window, full_output.platform_output.clone());
        }
        let primitives = self
            .egui_ctx
            .tessellate(full_output.shapes, full_output.pixels_per_point);
        // Texture changes wait here until a frame applies them (a recreated swapchain skips one).
        self.pending_textures.append(full_output.textures_delta);
        (primitives, full_output.pixels_per_point)
    }

    /// Counts a drawn frame: a presented one's bookkeeping, or a recreated swapchain.
    fn count(&mut self, outcome: FrameOutcome, frame: FrameFacts) -> Result<()> {
        match outcome {
            FrameOutcome::Presented(presented) => self.presented(presented, frame),
            FrameOutcome::Recreated => {
                self.report.swapchain_recreations += 1;
                Ok(())
            }
        }
    }

    /// The panel's line for stage 4's clip method `method`, logged when it changes.
    fn clip_method_line(&mut self, method: Option<ClipMethod>) -> &'static str {
        let line = match (self.state.stage, method) {
            (Stage::Oblique, Some(m)) => m.name(),
            (Stage::Oblique, None) => "none: mirror not seen from the front",
            _ => "none (stages 1-3)",
        };
        if self.last_clip_method != Some(line) {
            log::info!("reflection clipping: {line}");
            self.last_clip_method = Some(line);
        }
        line
    }

    fn draw(&mut self, event_loop: &ActiveEventLoop) {
        let (Some(window), true) = (self.window.clone(), self.gpu.is_some()) else {
            return;
        };
        let size = window.inner_size();
        if size.width == 0 || size.height == 0 {
            // Minimized: nothing to draw into until the window has an area again.
            return;
        }
        let now = Instant::now();
        let dt = self
            .last_frame
            .map_or(0.0, |last| (now - last).as_secs_f32());
        self.last_frame = Some(now);
        let n = self.report.frames;
        self.step(&window, dt);

        let gpu = self.gpu.as_ref().expect("checked above");
        let supported_msaa = gpu.sample_counts();
        let anisotropy = gpu.anisotropy();
        let backend = gpu.backend();
        // The frame is composed once: the panel shows its clip method, the GPU draws it. Its
        // shape is the swapchain's, which the surface may clamp away from the window's.
        let frame_state = drawn_frame(
            &self.state.current_scene(),
            self.state.choices(),
            self.options.spec.lod.as_ref(),
            self.options.spec.render.cull,
            self.state.time,
            gpu.extent(),
        );
        let clip_method = self.clip_method_line(gpu.clip_method(&frame_state));
        // The panel, built before recording so that its texture uploads precede the frame.
        let (mut primitives, pixels_per_point) = self.panel(
            &window,
            &frame_state,
            (&supported_msaa, anisotropy),
            (backend, clip_method),
        );
        let uploads = !self.pending_textures.set.is_empty();
        let gpu = self.gpu.as_mut().expect("checked above");

        let plan = rebuild_if_changed(gpu.as_mut(), &self.options, &self.state)
            .and_then(|()| plan_or_clear(gpu.as_ref(), &frame_state, &mut self.refusal));
        let plan = match plan {
            Ok(plan) => plan,
            Err(err) => return self.fail(event_loop, err),
        };
        let screenshot = self.state.screenshot_requested
            || (self.options.frames == Some(n + 1) && self.options.screenshot.is_some());
        let outcome = gpu.frame(FrameInput {
            plan: &plan,
            window_size: (size.width, size.height),
            textures: &mut self.pending_textures,
            primitives: &mut primitives,
            pixels_per_point,
            screenshot,
        });
        // The allocator's total, only for the frame that prints it.
        let prints = (self.options.memory_every).is_some_and(|every| (n + 1) % every == 0);
        let device_bytes = prints.then(|| gpu.allocated_bytes()).flatten();
        let timed = gpu.timed();
        let frame = FrameFacts {
            dt,
            started: now,
            uploads,
            timed,
            device_bytes,
        };
        if let Err(err) = outcome.and_then(|outcome| self.count(outcome, frame)) {
            return self.fail(event_loop, err);
        }
        if self.state.quit || self.options.frames.is_some_and(|f| self.report.frames >= f) {
            event_loop.exit();
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let (w, h) = self.options.size;
        let attributes = Window::default_attributes()
            .with_title("planar-reflector")
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = match event_loop.create_window(attributes) {
            Ok(window) => Arc::new(window),
            Err(err) => return self.fail(event_loop, Error::window("cannot create a window", err)),
        };
        match open_backend(&self.options, &window) {
            Ok(gpu) => {
                self.state.texture_filter = gpu.choices().texture_filter;
                let max_side = gpu.max_texture_side();
                self.egui_state = Some(egui_winit::State::new(
                    self.egui_ctx.clone(),
                    egui::ViewportId::ROOT,
                    &window,
                    Some(window.scale_factor() as f32),
                    None,
                    Some(max_side),
                ));
                self.gpu = Some(gpu);
            }
            Err(err) => return self.fail(event_loop, err),
        }
        self.window = Some(window);
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(window) = self.window.clone() else {
            return;
        };
        let consumed = match self.egui_state.as_mut() {
            Some(state) if self.state.panel_visible => {
                state.on_window_event(&window, &event).consumed
            }
            _ => false,
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(_) => {
                self.report.resize_events += 1;
                if let Some(gpu) = self.gpu.as_mut() {
                    gpu.resized();
                }
            }
            WindowEvent::RedrawRequested => self.draw(event_loop),
            WindowEvent::KeyboardInput { event, .. }
                if !consumed && event.state == ElementState::Pressed && !event.repeat =>
            {
                self.key(&event.logical_key);
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.dragging = state == ElementState::Pressed
                    && !(self.state.panel_visible && self.egui_ctx.is_pointer_over_egui());
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some((x, y))) = (self.dragging, self.cursor) {
                    self.input(Input::Drag {
                        dx: (position.x - x) as f32,
                        dy: (position.y - y) as f32,
                    });
                }
                self.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                self.input(Input::Wheel(lines));
            }
            _ => {}
        }
        if self.state.quit {
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(window) = &self.window {
            window.request_redraw();
        }
    }
}

/// The window's backend for `options`, drawing into `window`.
fn open_backend(
    options: &WindowOptions,
    window: &std::sync::Arc<winit::window::Window>,
) -> Result<Box<dyn WindowBackend>> {
    match options.backend {
        Backend::Vulkan => Ok(Box::new(vulkan::WindowGpu::new(options, window)?)),
        #[cfg(feature = "wgpu")]
        Backend::Wgpu => Ok(Box::new(wgpu::WgpuWindow::new(options, window)?)),
        #[cfg(not(feature = "wgpu"))]
        Backend::Wgpu => Err(Error::WithoutWgpu),
    }
}

/// Refuses the options only the Vulkan window applies, for `backend`.
fn check_options(options: &WindowOptions) -> Result<()> {
    if options.backend == Backend::Vulkan {
        return Ok(());
    }
    let vulkan_only = [
        (options.depth_format.is_some(), "--depth-format"),
        (
            options.faults.is_some(),
            "--inject-allocation-failure and --inject-device-lost",
        ),
    ];
    match vulkan_only.iter().find(|(set, _)| *set) {
        Some((_, flag)) => Err(Error::InvalidArgument(format!(
            "{flag}: the Vulkan backend's only (wgpu uses Depth24PlusStencil8 and injects no faults)"
        ))),
        None => Ok(()),
    }
}

/// Rebuilds the renderer where the panel changed its sample count, texture filter or method.
fn rebuild_if_changed(
    gpu: &mut dyn WindowBackend,
    options: &WindowOptions,
    state: &ViewState,
) -> Result<()> {
    let wanted = RendererChoices {
        msaa: state.msaa,
        texture_filter: state.texture_filter,
        method: state.method,
        reflection_scale: state.reflection_scale,
    };
    if wanted == gpu.choices() {
        return Ok(());
    }
    gpu.rebuild_renderer(options, wanted)
}

/// The plan of `frame_state` for the swapchain, by the renderer that records it (after any
/// rebuild). The plan's rules are the command line's: a frame it refuses (several mirrors in
/// stages 1–3, a rough mirror with the stencil method) is only cleared, and `refusal` holds the
/// plan's line for the panel until the view changes.
fn plan_or_clear(
    gpu: &dyn WindowBackend,
    frame_state: &crate::frame::FrameState,
    refusal: &mut Option<String>,
) -> Result<crate::plan::FramePlan> {
    match gpu.plan(frame_state) {
        Ok(plan) => {
            *refusal = None;
            Ok(plan)
        }
        Err(Error::InvalidArgument(refused)) => {
            if refusal.as_ref() != Some(&refused) {
                log::warn!("not drawn: {refused}");
            }
            *refusal = Some(refused);
            Ok(gpu.cleared_plan(frame_state))
        }
        Err(err) => Err(err),
    }
}

/// A 512×512 texture that differs each time (so nothing can cache it), loaded into egui's
/// texture manager the way a panel image would be.
fn probe_texture(ctx: &egui::Context, n: u64) -> egui::TextureHandle {
    let side = 512;
    let pixels = (0..side * side)
        .map(|i| {
            let v = ((i as u64).wrapping_mul(2_654_435_761) ^ n) as u8;
            egui::Color32::from_rgb(v, v.wrapping_add(85), v.wrapping_add(170))
        })
        .collect();
    let image = egui::ColorImage::new([side, side], pixels);
    ctx.load_texture("upload probe", image, egui::TextureOptions::LINEAR)
}
