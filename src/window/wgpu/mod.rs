//! The window's wgpu backend: the surface (wgpu's swapchain) configured for the window's size,
//! the [`WgpuRenderer`] that draws the plan into the surface's textures, the panel drawn by
//! egui-wgpu, and one frame's recording, submission and presentation (`frame.rs`).

mod frame;

use std::sync::Arc;

use winit::window::Window;

use super::backend::{FrameInput, FrameOutcome, RendererChoices, WindowBackend};
use super::{Backend, PresentMode, WindowOptions, FRAMES_IN_FLIGHT};
use crate::backend::vulkan::vk::context::Validation;
use crate::backend::wgpu::{WgpuRenderer, WgpuSettings, WindowSurface};
use crate::frame::FrameState;
use crate::plan::FramePlan;
use crate::render_options::RenderOptions;
use crate::scene::ClipMethod;
use crate::{Error, Result};

pub(super) struct WgpuWindow {
    // Dropped in this order: the panel's renderer and the surface before the renderer, whose
    // device they were made on, and whose validation scope covers the device's destruction.
    panel: egui_wgpu::Renderer,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The surface's textures can be copied from (screenshots).
    copyable: bool,
    renderer: WgpuRenderer,
    /// Per frame slot: the submission that last used it, waited for before the slot's
    /// timestamps are read and its buffers written again.
    submissions: Vec<Option<wgpu::SubmissionIndex>>,
    current: usize,
    needs_recreate: bool,
    /// Screenshots copy the texture after the panel is drawn, not before.
    screenshot_with_panel: bool,
    /// Out-of-date results still to report on purpose (scripted checks), and whether the next
    /// is at acquire (else after a present).
    inject_out_of_date: u64,
    inject_at_acquire: bool,
}

/// wgpu's present mode for the flag's: FIFO where the surface lacks it, as on Vulkan.
fn wgpu_present_mode(mode: PresentMode, offered: &[wgpu::PresentMode]) -> wgpu::PresentMode {
    let wanted = match mode {
        PresentMode::Fifo => wgpu::PresentMode::Fifo,
        PresentMode::Mailbox => wgpu::PresentMode::Mailbox,
        PresentMode::Immediate => wgpu::PresentMode::Immediate,
    };
    if offered.contains(&wanted) {
        wanted
    } else {
        log::info!("present mode {mode:?} is not supported: falling back to FIFO");
        wgpu::PresentMode::Fifo
    }
}

/// The renderer's settings for frames of `size` with `msaa` samples and `render`.
fn settings(size: (u32, u32), msaa: u32, render: RenderOptions) -> WgpuSettings {
    WgpuSettings {
        width: size.0,
        height: size.1,
        samples: msaa,
        stencil_readback: false,
        indirect_first_instance: true,
        render,
    }
}

impl WgpuWindow {
    pub(super) fn new(options: &WindowOptions, window: &Arc<Window>) -> Result<WgpuWindow> {
        let inner = window.inner_size();
        let size = (inner.width.max(1), inner.height.max(1));
        let (renderer, surface) = WgpuRenderer::for_window(
            options.gpu.as_deref(),
            options.validation != Validation::Off,
            settings(size, options.msaa, options.spec.render),
            &options.spec.assets,
            (wgpu::SurfaceTarget::from(window.clone()), FRAMES_IN_FLIGHT),
        )?;
        let _scope = renderer.enter_validation();
        let WindowSurface {
            surface,
            capabilities,
            format,
        } = surface;
        let copyable = capabilities.usages.contains(wgpu::TextureUsages::COPY_SRC);
        if options.screenshot.is_some() && !copyable {
            return Err(Error::Unsupported(
                "--screenshot: this window's surface textures cannot be copied from (the surface does not offer COPY_SRC usage)".into(),
            ));
        }
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if copyable {
            usage |= wgpu::TextureUsages::COPY_SRC;
        }
        let alpha_mode = match capabilities.alpha_modes.first() {
            _ if capabilities
                .alpha_modes
                .contains(&wgpu::CompositeAlphaMode::Opaque) =>
            {
                wgpu::CompositeAlphaMode::Opaque
            }
            Some(&mode) => mode,
            None => wgpu::CompositeAlphaMode::Auto,
        };
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.0,
            height: size.1,
            present_mode: wgpu_present_mode(options.present_mode, &capabilities.present_modes),
            desired_maximum_frame_latency: FRAMES_IN_FLIGHT as u32,
            alpha_mode,
            view_formats: Vec::new(),
        };
        surface.configure(renderer.device(), &config);
        // egui-wgpu's own panel pipeline, in the surface's format, single-sampled, without
        // dithering (as the Vulkan window's panel, egui-ash-renderer, draws it).
        let panel = egui_wgpu::Renderer::new(
            renderer.device(),
            format,
            egui_wgpu::RendererOptions {
                dithering: false,
                ..Default::default()
            },
        );
        drop(_scope);
        Ok(WgpuWindow {
            panel,
            surface,
            config,
            copyable,
            renderer,
            submissions: vec![None; FRAMES_IN_FLIGHT],
            current: 0,
            needs_recreate: false,
            screenshot_with_panel: options.screenshot_with_panel,
            inject_out_of_date: options.inject_out_of_date,
            inject_at_acquire: true,
        })
    }

    /// Waits for every frame in flight (before the renderer's targets are remade).
    fn wait_idle(&mut self) -> Result<()> {
        for slot in &mut self.submissions {
            if let Some(submission) = slot.take() {
                self.renderer
                    .device()
                    .poll(wgpu::PollType::Wait {
                        submission_index: Some(submission),
                        timeout: None,
                    })
                    .map_err(|e| Error::Unsupported(format!("wgpu: waiting for a frame: {e}")))?;
            }
        }
        Ok(())
    }

    /// Configures the surface for a window of `size` and remakes the renderer's targets.
    fn recreate(&mut self, size: (u32, u32)) -> Result<()> {
        self.wait_idle()?;
        let size = (size.0.max(1), size.1.max(1));
        self.config.width = size.0;
        self.config.height = size.1;
        let _scope = self.renderer.enter_validation();
        self.surface.configure(self.renderer.device(), &self.config);
        self.needs_recreate = false;
        self.renderer.resize(size)
    }
}

impl WindowBackend for WgpuWindow {
    fn backend(&self) -> Backend {
        Backend::Wgpu
    }

    fn extent(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    fn sample_counts(&self) -> Vec<u32> {
        self.renderer.sample_counts().to_vec()
    }

    fn anisotropy(&self) -> bool {
        self.renderer.anisotropy()
    }

    fn max_texture_side(&self) -> usize {
        self.renderer.device().limits().max_texture_dimension_2d as usize
    }

    fn clip_method(&self, frame: &FrameState) -> Option<ClipMethod> {
        self.renderer.clip_method(frame)
    }

    fn choices(&self) -> RendererChoices {
        let settings = self.renderer.settings();
        RendererChoices {
            msaa: settings.samples,
            texture_filter: self.renderer.texture_filter(),
            method: settings.render.method,
            reflection_scale: settings.render.reflection_scale,
        }
    }

    fn rebuild_renderer(
        &mut self,
        options: &WindowOptions,
        choices: RendererChoices,
    ) -> Result<()> {
        self.wait_idle()?;
        let render = RenderOptions {
            texture_filter: Some(choices.texture_filter),
            method: choices.method,
            reflection_scale: choices.reflection_scale,
            cull: options.spec.render.cull,
        };
        let settings = settings(self.extent(), choices.msaa, render);
        self.renderer.reconfigure(settings, &options.spec.assets)?;
        log::info!(
            "MSAA {}, {} texture filtering, {:?} method",
            choices.msaa,
            self.renderer.texture_filter().name(),
            render.method
        );
        Ok(())
    }

    fn plan(&self, frame: &FrameState) -> Result<FramePlan> {
        self.renderer.plan(frame)
    }

    fn cleared_plan(&self, frame: &FrameState) -> FramePlan {
        self.renderer.cleared_plan(frame)
    }

    fn frame(&mut self, input: FrameInput<'_>) -> Result<FrameOutcome> {
        WgpuWindow::frame(self, input)
    }

    fn resized(&mut self) {
        self.needs_recreate = true;
    }

    fn allocated_bytes(&self) -> Option<u64> {
        self.renderer.allocated_bytes()
    }

    fn timed(&self) -> bool {
        self.renderer.timed()
    }

    fn finish(self: Box<Self>) -> Vec<String> {
        let mut window = *self;
        let _ = window.wait_idle();
        let WgpuWindow {
            panel,
            surface,
            renderer,
            ..
        } = window;
        {
            let _scope = renderer.enter_validation();
            drop(panel);
            drop(surface);
        }
        renderer.finish_errors()
    }
}
