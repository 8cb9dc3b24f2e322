//! The windowed demo: winit 0.30, a swapchain, the scene drawn by the same [`Renderer`] as the
//! offscreen capture, and an egui panel with the seed's sliders and the frame's timings.
//!
//! A frame: wait for the frame slot's fence (then its timestamps and deferred texture frees are
//! safe to read and run), acquire an image (semaphore per frame slot), record the scene passes
//! into the image's framebuffers, optionally copy the image out for a screenshot, draw the panel in
//! an overlay pass that ends in `PRESENT_SRC_KHR`, submit (waiting on the acquire semaphore at
//! colour output, signalling the image's render-finished semaphore and the slot's fence), present.
//! `ERROR_OUT_OF_DATE_KHR` and `SUBOPTIMAL_KHR` recreate the swapchain; a 0×0 window draws nothing.

pub mod controls;
mod hud;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use ash::vk;
use gpu_allocator::MemoryLocation;
use image::RgbaImage;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use crate::assets::SceneAssets;
use crate::frame::FrameState;
use crate::plan::PlanStats;
use crate::renderer::Renderer;
use crate::scene::{ClipChoice, Scene, Stage};
use crate::vk::context::Validation;
use crate::vk::framebuffers::{Attachments, Framebuffers};
use crate::vk::passes::TargetFormat;
use crate::vk::resources::{color_image_barrier, whole_image_copy, Buffer};
use crate::vk::swapchain::{create_swapchain, PresentMode, Swapchain};
use crate::vk::timing::{GpuTimer, PassTimes};
use crate::vk::{Context, ContextOptions, DepthFormat, ValidationLog};
use crate::{Error, Result};
use controls::{Input, ViewState};

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

pub struct WindowOptions {
    pub scene: Scene,
    pub stage: Stage,
    pub clip: ClipChoice,
    pub time: f32,
    pub animate: bool,
    pub msaa: u32,
    pub size: (u32, u32),
    pub present_mode: PresentMode,
    pub depth_format: Option<DepthFormat>,
    pub gpu: Option<String>,
    pub validation: Validation,
    /// Exit after this many presented frames.
    pub frames: Option<u64>,
    /// Save the last frame here on exit (the scene without the panel).
    pub screenshot: Option<PathBuf>,
    /// Scripted checks: stage `(n / 3) % 4 + 1` at frame n.
    pub cycle_stages: bool,
    /// Scripted checks: ask for these window sizes in turn, one every 3 frames.
    pub resize_sequence: Vec<(u32, u32)>,
    pub assets: SceneAssets,
}

/// What a run did, for scripted checks.
#[derive(Debug, Default)]
pub struct WindowReport {
    pub frames: u64,
    pub swapchain_recreations: u64,
    pub resize_events: u64,
    pub validation_errors: Vec<String>,
    pub screenshot: Option<PathBuf>,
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
    check_display()?;
    let event_loop = EventLoop::new().map_err(|e| {
        Error::Unsupported(format!(
            "cannot open the display ({e}): use `reflector render --out frame.png` to render offscreen"
        ))
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let state = ViewState {
        animate: options.animate,
        clip: options.clip,
        ..ViewState::new(
            options.scene.clone(),
            options.stage,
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
        validation_log: None,
        pending_textures: egui::TexturesDelta::default(),
        last_clip_method: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::Unsupported(format!("the window's event loop failed: {e}")))?;
    let mut report = std::mem::take(&mut app.report);
    let error = app.error.take();
    let log = app.validation_log.take();
    // The GPU objects go before the context; the log outlives both.
    drop(app);
    if let Some(log) = log {
        report.validation_errors = log.errors();
    }
    match error {
        Some(err) => Err(err),
        None => Ok(report),
    }
}

struct App {
    options: WindowOptions,
    state: ViewState,
    // Dropped in this order: the GPU state (surface included) before the window.
    gpu: Option<WindowGpu>,
    egui_state: Option<egui_winit::State>,
    window: Option<Arc<Window>>,
    egui_ctx: egui::Context,
    error: Option<Error>,
    report: WindowReport,
    last_frame: Option<Instant>,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    hud: hud::HudStats,
    validation_log: Option<Arc<ValidationLog>>,
    pending_textures: egui::TexturesDelta,
    last_clip_method: Option<&'static str>,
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

    fn draw(&mut self, event_loop: &ActiveEventLoop) {
        let (Some(window), Some(gpu)) = (self.window.clone(), self.gpu.as_mut()) else {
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

        // The panel, built before recording so that its texture uploads precede the frame.
        let raw_input = match self.egui_state.as_mut() {
            Some(state) => state.take_egui_input(&window),
            None => egui::RawInput::default(),
        };
        let supported_msaa = gpu.ctx.supported_sample_counts();
        // The frame is composed once: the panel shows its clip method, the GPU draws it.
        let aspect = size.width as f32 / size.height as f32;
        let frame_state = FrameState::new(
            &self.state.current_scene(),
            self.state.stage,
            self.state.time,
            aspect,
        )
        .with_clip(self.state.clip);
        let method = gpu.renderer.clip_method(&frame_state);
        let clip_method = match (self.state.stage, method) {
            (Stage::Oblique, Some(m)) => m.name(),
            (Stage::Oblique, None) => "none: mirror not seen from the front",
            _ => "none (stages 1-3)",
        };
        if self.last_clip_method != Some(clip_method) {
            log::info!("reflection clipping: {clip_method}");
            self.last_clip_method = Some(clip_method);
        }
        let full_output = self.egui_ctx.run_ui(raw_input, |ui| {
            if self.state.panel_visible {
                hud::panel(ui, &mut self.state, &self.hud, &supported_msaa, clip_method);
            }
        });
        if let Some(state) = self.egui_state.as_mut() {
            state.handle_platform_output(&window, full_output.platform_output.clone());
        }
        let primitives = self
            .egui_ctx
            .tessellate(full_output.shapes, full_output.pixels_per_point);
        // Texture changes wait here until a frame applies them (a recreated swapchain skips one).
        self.pending_textures.append(full_output.textures_delta);

        if self.state.msaa != gpu.renderer.target_format().samples.as_raw() {
            if let Err(err) = gpu.rebuild_renderer(&self.options, self.state.msaa) {
                return self.fail(event_loop, err);
            }
        }
        let screenshot = self.state.screenshot_requested
            || (self.options.frames == Some(n + 1) && self.options.screenshot.is_some());
        let outcome = gpu.frame(
            &frame_state,
            (size.width, size.height),
            &mut self.pending_textures,
            &primitives,
            full_output.pixels_per_point,
            screenshot,
        );
        match outcome {
            Ok(FrameOutcome::Presented {
                cpu_ms,
                gpu_passes,
                plan,
                screenshot: shot,
            }) => {
                self.report.frames += 1;
                self.hud.plan = plan;
                self.hud.record(dt, cpu_ms, gpu_passes, gpu.timer.is_some());
                if let Some(image) = shot {
                    let path = if self.state.screenshot_requested {
                        PathBuf::from(format!("screenshot-{}.png", self.report.frames))
                    } else {
                        self.options
                            .screenshot
                            .clone()
                            .unwrap_or_else(|| PathBuf::from("screenshot.png"))
                    };
                    self.state.screenshot_requested = false;
                    match crate::output::write_png(&path, &image) {
                        Ok(()) => {
                            log::info!("saved {}", path.display());
                            self.report.screenshot = Some(path);
                        }
                        Err(err) => return self.fail(event_loop, err),
                    }
                }
            }
            Ok(FrameOutcome::Recreated) => self.report.swapchain_recreations += 1,
            Err(err) => return self.fail(event_loop, err),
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
            Err(err) => {
                return self.fail(
                    event_loop,
                    Error::Unsupported(format!("cannot create a window: {err}")),
                )
            }
        };
        match WindowGpu::new(&self.options, &window) {
            Ok(gpu) => {
                self.validation_log = Some(gpu.ctx.validation_log());
                let max_side = gpu.ctx.properties.limits.max_image_dimension2_d as usize;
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
                    gpu.needs_recreate = true;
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

enum FrameOutcome {
    Presented {
        cpu_ms: f64,
        gpu_passes: Option<PassTimes>,
        plan: PlanStats,
        screenshot: Option<RgbaImage>,
    },
    Recreated,
}

/// Per frame slot: its command buffer, the fence its submission signals (waited on before the slot
/// is reused), and the semaphore the acquire signals and the submission waits on.
struct FrameSlot {
    cmd: vk::CommandBuffer,
    in_flight: vk::Fence,
    image_available: vk::Semaphore,
    /// egui textures freed by a later frame, released once this slot's fence has signalled.
    pending_frees: Vec<egui::TextureId>,
    /// Whether this slot's last submission wrote timestamps not read yet.
    timed: bool,
}

struct WindowGpu {
    // Fields in reverse creation order; `Drop` destroys them top to bottom after a wait.
    egui_renderer:
        Option<egui_ash_renderer::Renderer<egui_ash_renderer::allocator::DefaultAllocator>>,
    overlay_framebuffers: Vec<vk::Framebuffer>,
    overlay_pass: vk::RenderPass,
    framebuffers: Vec<Framebuffers>,
    attachments: Option<Attachments>,
    screenshot_buffer: Option<Buffer>,
    timer: Option<GpuTimer>,
    slots: Vec<FrameSlot>,
    current: usize,
    command_pool: vk::CommandPool,
    renderer: Renderer,
    swapchain: Swapchain,
    swapchain_loader: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    surface_loader: ash::khr::surface::Instance,
    needs_recreate: bool,
    ctx: Arc<Context>,
}

fn target_format(
    ctx: &Context,
    format: vk::Format,
    msaa: u32,
    depth: Option<DepthFormat>,
) -> Result<TargetFormat> {
    Ok(TargetFormat {
        color_format: format,
        depth_format: ctx.choose_depth_format(depth)?.vk(),
        samples: ctx.sample_count(msaa)?,
        // The overlay pass follows and ends in PRESENT_SRC_KHR; a screenshot copies before it.
        output_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        output_consumer: (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::COLOR_ATTACHMENT_READ
                | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                | vk::AccessFlags::TRANSFER_READ,
        ),
        stencil_readback: false,
    })
}

impl WindowGpu {
    fn new(options: &WindowOptions, window: &Window) -> Result<WindowGpu> {
        let display = window
            .display_handle()
            .map_err(|e| Error::Unsupported(format!("no display handle: {e}")))?;
        let handle = window
            .window_handle()
            .map_err(|e| Error::Unsupported(format!("no window handle: {e}")))?;
        let extensions = ash_window::enumerate_required_extensions(display.as_raw())?
            .iter()
            // SAFETY: ash-window returns pointers to static NUL-terminated names.
            .map(|&p| unsafe { std::ffi::CStr::from_ptr(p) })
            .collect();
        let ctx = Arc::new(Context::new(&ContextOptions {
            validation: options.validation,
            gpu: options.gpu.clone(),
            instance_extensions: extensions,
            device_extensions: vec![ash::khr::swapchain::NAME],
        })?);
        let surface_loader = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        // SAFETY: the window outlives the surface (App drops the GPU state first).
        let surface = unsafe {
            ash_window::create_surface(
                &ctx.entry,
                &ctx.instance,
                display.as_raw(),
                handle.as_raw(),
                None,
            )?
        };
        let cleanup_surface = |err: Error| {
            // SAFETY: nothing else uses the surface yet.
            unsafe { surface_loader.destroy_surface(surface, None) };
            err
        };
        // SAFETY: plain query.
        let presentable = unsafe {
            surface_loader.get_physical_device_surface_support(
                ctx.physical_device,
                ctx.queue_family,
                surface,
            )
        }
        .map_err(|e| cleanup_surface(e.into()))?;
        if !presentable {
            return Err(cleanup_surface(Error::Unsupported(format!(
                "{}'s graphics queue cannot present to this window",
                ctx.gpu.name
            ))));
        }
        let swapchain_loader = ash::khr::swapchain::Device::new(&ctx.instance, &ctx.device);
        let size = window.inner_size();
        let swapchain = create_swapchain(
            &ctx,
            &surface_loader,
            &swapchain_loader,
            surface,
            vk::Extent2D {
                width: size.width.max(1),
                height: size.height.max(1),
            },
            options.present_mode,
            vk::SwapchainKHR::null(),
        )
        .map_err(cleanup_surface)?;
        let target = target_format(
            &ctx,
            swapchain.format.format,
            options.msaa,
            options.depth_format,
        );
        let renderer = target.and_then(|target| {
            Renderer::new(ctx.clone(), target, &options.assets, FRAMES_IN_FLIGHT, &[])
        });
        let renderer = match renderer {
            Ok(renderer) => renderer,
            Err(err) => {
                let mut swapchain = swapchain;
                swapchain.destroy(&ctx, &swapchain_loader);
                return Err(cleanup_surface(err));
            }
        };
        let mut gpu = WindowGpu {
            egui_renderer: None,
            overlay_framebuffers: Vec::new(),
            overlay_pass: vk::RenderPass::null(),
            framebuffers: Vec::new(),
            attachments: None,
            screenshot_buffer: None,
            timer: None,
            slots: Vec::new(),
            current: 0,
            command_pool: vk::CommandPool::null(),
            renderer,
            swapchain,
            swapchain_loader,
            surface,
            surface_loader,
            needs_recreate: false,
            ctx: ctx.clone(),
        };
        // From here on `Drop` cleans up whatever was made.
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos; destroyed in `Drop`.
        unsafe {
            gpu.command_pool = ctx.device.create_command_pool(&pool_info, None)?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(gpu.command_pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(FRAMES_IN_FLIGHT as u32);
            let cmds = ctx.device.allocate_command_buffers(&alloc)?;
            for cmd in cmds {
                let signalled =
                    vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
                let in_flight = ctx.device.create_fence(&signalled, None)?;
                let image_available = ctx
                    .device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None);
                let image_available = match image_available {
                    Ok(s) => s,
                    Err(err) => {
                        ctx.device.destroy_fence(in_flight, None);
                        return Err(err.into());
                    }
                };
                gpu.slots.push(FrameSlot {
                    cmd,
                    in_flight,
                    image_available,
                    pending_frees: Vec::new(),
                    timed: false,
                });
            }
        }
        gpu.timer = GpuTimer::new(&ctx, FRAMES_IN_FLIGHT)?;
        gpu.overlay_pass = create_overlay_pass(&ctx, gpu.swapchain.format.format)?;
        gpu.create_size_dependent()?;
        let renderer = egui_ash_renderer::Renderer::with_default_allocator(
            &ctx.instance,
            ctx.physical_device,
            ctx.device.clone(),
            egui_ash_renderer::RenderMode::RenderPass(gpu.overlay_pass),
            egui_ash_renderer::Options {
                in_flight_frames: FRAMES_IN_FLIGHT,
                srgb_framebuffer: false,
                ..Default::default()
            },
        )
        .map_err(|e| Error::Unsupported(format!("egui renderer: {e}")))?;
        gpu.egui_renderer = Some(renderer);
        Ok(gpu)
    }

    /// Attachments, scene framebuffers, overlay framebuffers and the screenshot buffer for the
    /// swapchain's current extent.
    fn create_size_dependent(&mut self) -> Result<()> {
        let ctx = self.ctx.clone();
        let extent = self.swapchain.extent;
        let attachments = self.renderer.create_attachments(extent)?;
        for &view in &self.swapchain.views {
            self.framebuffers
                .push(self.renderer.create_framebuffers(&attachments, view)?);
            let views = [view];
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(self.overlay_pass)
                .attachments(&views)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: a view of a live swapchain image.
            self.overlay_framebuffers
                .push(unsafe { ctx.device.create_framebuffer(&info, None)? });
        }
        self.attachments = Some(attachments);
        if self.swapchain.transfer_src {
            self.screenshot_buffer = Some(Buffer::new(
                &ctx,
                "screenshot",
                extent.width as u64 * extent.height as u64 * 4,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?);
        }
        Ok(())
    }

    fn destroy_size_dependent(&mut self) {
        let ctx = self.ctx.clone();
        // SAFETY: the caller waited for the device to be idle.
        unsafe {
            for framebuffer in self.overlay_framebuffers.drain(..) {
                ctx.device.destroy_framebuffer(framebuffer, None);
            }
        }
        self.framebuffers.clear();
        self.attachments = None;
        if let Some(mut buffer) = self.screenshot_buffer.take() {
            buffer.destroy(&ctx);
        }
    }

    fn wait_idle(&self) -> Result<()> {
        // SAFETY: plain wait.
        unsafe { self.ctx.device.device_wait_idle()? };
        Ok(())
    }

    fn recreate_swapchain(&mut self, size: (u32, u32), mode: PresentMode) -> Result<()> {
        self.wait_idle()?;
        self.destroy_size_dependent();
        let old_format = self.swapchain.format.format;
        let new = create_swapchain(
            &self.ctx,
            &self.surface_loader,
            &self.swapchain_loader,
            self.surface,
            vk::Extent2D {
                width: size.0.max(1),
                height: size.1.max(1),
            },
            mode,
            self.swapchain.raw,
        )?;
        let mut old = std::mem::replace(&mut self.swapchain, new);
        old.destroy(&self.ctx, &self.swapchain_loader);
        if self.swapchain.format.format != old_format {
            return Err(Error::Unsupported(
                "the surface changed its format; restart the demo".into(),
            ));
        }
        self.needs_recreate = false;
        self.create_size_dependent()
    }

    fn rebuild_renderer(&mut self, options: &WindowOptions, msaa: u32) -> Result<()> {
        self.wait_idle()?;
        self.destroy_size_dependent();
        let target = target_format(
            &self.ctx,
            self.swapchain.format.format,
            msaa,
            options.depth_format,
        )?;
        self.renderer = Renderer::new(
            self.ctx.clone(),
            target,
            &options.assets,
            FRAMES_IN_FLIGHT,
            &[],
        )?;
        log::info!("MSAA {msaa}");
        self.create_size_dependent()
    }

    #[allow(clippy::too_many_arguments)]
    fn frame(
        &mut self,
        frame_state: &FrameState,
        size: (u32, u32),
        textures: &mut egui::TexturesDelta,
        primitives: &[egui::ClippedPrimitive],
        pixels_per_point: f32,
        want_screenshot: bool,
    ) -> Result<FrameOutcome> {
        if self.needs_recreate
            || self.swapchain.extent
                != (vk::Extent2D {
                    width: size.0,
                    height: size.1,
                })
        {
            let mode = present_mode_of(self.swapchain.present_mode);
            self.recreate_swapchain(size, mode)?;
            return Ok(FrameOutcome::Recreated);
        }
        let started = Instant::now();
        let ctx = self.ctx.clone();
        let device = &ctx.device;
        let slot_index = self.current;
        let slot = &mut self.slots[slot_index];
        // SAFETY: the fence belongs to this slot's last submission (or starts signalled).
        unsafe { device.wait_for_fences(&[slot.in_flight], true, u64::MAX)? };
        let gpu_passes = match (&self.timer, slot.timed) {
            (Some(timer), true) => Some(timer.read(&ctx, slot_index)?),
            _ => None,
        };
        let egui_renderer = self.egui_renderer.as_mut().expect("made in new");
        for id in slot.pending_frees.drain(..) {
            egui_renderer
                .free_texture(id)
                .map_err(|e| Error::Unsupported(format!("egui: {e}")))?;
        }
        // SAFETY: acquiring with this slot's semaphore, unsignalled since its last wait.
        let acquired = unsafe {
            self.swapchain_loader.acquire_next_image(
                self.swapchain.raw,
                u64::MAX,
                slot.image_available,
                vk::Fence::null(),
            )
        };
        let (image_index, suboptimal) = match acquired {
            Ok(acquired) => acquired,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                let mode = present_mode_of(self.swapchain.present_mode);
                self.recreate_swapchain(size, mode)?;
                return Ok(FrameOutcome::Recreated);
            }
            Err(err) => return Err(err.into()),
        };
        if suboptimal {
            self.needs_recreate = true;
        }
        for (id, deltas) in textures.set.drain() {
            for delta in &deltas {
                egui_renderer
                    .set_texture(ctx.queue, self.command_pool, id, delta)
                    .map_err(|e| Error::Unsupported(format!("egui: {e}")))?;
            }
        }
        let slot = &mut self.slots[slot_index];
        // Freed textures may still be used by frames in flight: release them when this slot
        // comes round again.
        slot.pending_frees.extend(textures.free.drain());
        let cmd = slot.cmd;
        let image = image_index as usize;
        // SAFETY: the slot's previous submission has completed (fence waited above).
        unsafe {
            device.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())?;
            device.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
        }
        let marks = self.timer.as_ref().map(|t| t.marks(slot_index));
        slot.timed = marks.is_some();
        let plan = self.renderer.plan(frame_state, self.swapchain.extent, true);
        self.renderer.record(
            cmd,
            &self.framebuffers[image],
            frame_state,
            &plan,
            slot_index,
            marks,
        )?;
        let screenshot = want_screenshot && self.screenshot_buffer.is_some();
        if screenshot {
            self.record_screenshot_copy(cmd, image);
        }
        let extent = self.swapchain.extent;
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.overlay_pass)
            .framebuffer(self.overlay_framebuffers[image])
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            });
        // SAFETY: recording; the overlay pass draws egui over the finished scene.
        unsafe {
            device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
        }
        self.egui_renderer
            .as_mut()
            .expect("made in new")
            .cmd_draw(cmd, extent, pixels_per_point, primitives)
            .map_err(|e| Error::Unsupported(format!("egui: {e}")))?;
        let slot = &self.slots[slot_index];
        let render_finished = self.swapchain.render_finished[image];
        // SAFETY: ends the pass begun above; the semaphores and fence are this frame's.
        unsafe {
            device.cmd_end_render_pass(cmd);
            device.end_command_buffer(cmd)?;
            let waits = [slot.image_available];
            let stages = [vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT];
            let cmds = [cmd];
            let signals = [render_finished];
            let submit = [vk::SubmitInfo::default()
                .wait_semaphores(&waits)
                .wait_dst_stage_mask(&stages)
                .command_buffers(&cmds)
                .signal_semaphores(&signals)];
            // Reset only now: an error between the wait and here leaves the fence signalled,
            // so the next wait on it cannot hang.
            device.reset_fences(&[slot.in_flight])?;
            device.queue_submit(ctx.queue, &submit, slot.in_flight)?;
        }
        let cpu_ms = started.elapsed().as_secs_f64() * 1e3;
        let swapchains = [self.swapchain.raw];
        let indices = [image_index];
        let waits = [render_finished];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: presenting the image rendered above, after its semaphore.
        match unsafe { self.swapchain_loader.queue_present(ctx.queue, &present) } {
            Ok(false) => {}
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.needs_recreate = true,
            Err(err) => return Err(err.into()),
        }
        self.current = (self.current + 1) % FRAMES_IN_FLIGHT;
        let shot = if screenshot {
            // SAFETY: wait for this frame only; its copy is then in the host-visible buffer.
            unsafe { device.wait_for_fences(&[slot.in_flight], true, u64::MAX)? };
            Some(self.read_screenshot())
        } else {
            None
        };
        Ok(FrameOutcome::Presented {
            cpu_ms,
            gpu_passes,
            plan: plan.stats,
            screenshot: shot,
        })
    }

    /// Copies swapchain image `image` (in COLOR_ATTACHMENT_OPTIMAL after the scene passes) into
    /// the screenshot buffer and returns it to COLOR_ATTACHMENT_OPTIMAL for the overlay pass.
    fn record_screenshot_copy(&self, cmd: vk::CommandBuffer, image: usize) {
        let device = &self.ctx.device;
        let raw = self.swapchain.images[image];
        let buffer = self.screenshot_buffer.as_ref().expect("checked by caller");
        let extent = self.swapchain.extent;
        let region = [whole_image_copy(vk::ImageAspectFlags::COLOR, extent)];
        // SAFETY: recording outside a render pass; layouts match the scene pass's final layout.
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[color_image_barrier(
                    raw,
                    (
                        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ),
                    (
                        vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                        vk::AccessFlags::TRANSFER_READ,
                    ),
                )],
            );
            device.cmd_copy_image_to_buffer(
                cmd,
                raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &region,
            );
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(vk::AccessFlags::HOST_READ)],
                &[],
                &[color_image_barrier(
                    raw,
                    (
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    ),
                    (
                        vk::AccessFlags::empty(),
                        vk::AccessFlags::COLOR_ATTACHMENT_READ
                            | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                    ),
                )],
            );
        }
    }

    /// The screenshot buffer as RGBA (swapchain images are often BGRA).
    fn read_screenshot(&self) -> RgbaImage {
        let extent = self.swapchain.extent;
        let mut bytes = self
            .screenshot_buffer
            .as_ref()
            .expect("checked by caller")
            .read()
            .to_vec();
        if matches!(
            self.swapchain.format.format,
            vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB
        ) {
            for pixel in bytes.chunks_exact_mut(4) {
                pixel.swap(0, 2);
            }
        }
        RgbaImage::from_raw(extent.width, extent.height, bytes).expect("screenshot size")
    }
}

fn present_mode_of(mode: vk::PresentModeKHR) -> PresentMode {
    match mode {
        vk::PresentModeKHR::MAILBOX => PresentMode::Mailbox,
        vk::PresentModeKHR::IMMEDIATE => PresentMode::Immediate,
        _ => PresentMode::Fifo,
    }
}

/// The pass the panel is drawn in: loads the finished scene, ends in PRESENT_SRC_KHR.
fn create_overlay_pass(ctx: &Context, format: vk::Format) -> Result<vk::RenderPass> {
    let attachments = [vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::LOAD)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .final_layout(vk::ImageLayout::PRESENT_SRC_KHR)];
    let color_refs = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_refs)];
    let dependencies = [
        // The scene's writes (and a screenshot's read) before the panel's blending.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER,
            )
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            ),
        // The presentation engine reads after the render-finished semaphore, which waits on
        // everything before it; this only orders the final layout transition after the writes.
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::BOTTOM_OF_PIPE)
            .dst_access_mask(vk::AccessFlags::empty()),
    ];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: the arrays live until the call returns.
    Ok(unsafe { ctx.device.create_render_pass(&info, None)? })
}

impl Drop for WindowGpu {
    fn drop(&mut self) {
        let _ = self.wait_idle();
        let ctx = self.ctx.clone();
        // egui's renderer destroys its own objects when dropped.
        self.egui_renderer = None;
        self.destroy_size_dependent();
        // SAFETY: the device is idle; these objects are ours alone.
        unsafe {
            ctx.device.destroy_render_pass(self.overlay_pass, None);
            for slot in self.slots.drain(..) {
                ctx.device.destroy_fence(slot.in_flight, None);
                ctx.device.destroy_semaphore(slot.image_available, None);
            }
            ctx.device.destroy_command_pool(self.command_pool, None);
        }
        if let Some(timer) = &mut self.timer {
            timer.destroy(&ctx);
        }
        self.swapchain.destroy(&ctx, &self.swapchain_loader);
        // SAFETY: the swapchain made from the surface is gone.
        unsafe { self.surface_loader.destroy_surface(self.surface, None) };
        // The renderer drops with the fields, after this, and the context after it.
    }
}
