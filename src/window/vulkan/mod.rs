//! The window's Vulkan backend: the swapchain and its framebuffers, the frames in flight, the
//! renderer and the egui overlay (egui-ash-renderer), and one frame's recording, submission
//! and presentation (`frame.rs`).

mod frame;
mod overlay;
mod panel_textures;
mod screenshot;

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::Window;

use crate::backend::vulkan::framebuffers::Framebuffers;
use crate::backend::vulkan::render_targets::RenderTargets;
use crate::backend::vulkan::renderer::Renderer;
use crate::backend::vulkan::vk::context::WindowHandles;
use crate::backend::vulkan::vk::passes::TargetFormat;
use crate::backend::vulkan::vk::resources::Buffer;
use crate::backend::vulkan::vk::swapchain::{create_swapchain, Swapchain};
use crate::backend::vulkan::vk::timing::GpuTimer;
use crate::backend::vulkan::vk::{Context, ContextOptions, DepthFormat};
use crate::frame::FrameState;
use crate::plan::{Culling, FramePlan, PlanStats};
use crate::render_options::RenderOptions;
use crate::scene::ClipMethod;
use crate::{Error, Result};

use super::backend::{FrameInput, FrameOutcome, RendererChoices, WindowBackend};
use super::{Backend, PresentMode, WindowOptions, FRAMES_IN_FLIGHT};
use crate::error::VkResultExt;
use overlay::*;
use panel_textures::PanelTextures;

/// Per frame slot: its command buffer, the fence its submission signals (waited on before the slot
/// is reused), and the semaphore the acquire signals and the submission waits on.
struct FrameSlot {
    cmd: vk::CommandBuffer,
    in_flight: vk::Fence,
    image_available: vk::Semaphore,
    /// Whether this slot's last submission wrote timestamps not read yet.
    timed: bool,
    /// The last frame's counts and, where it culled on the GPU, its groups and outputs (not
    /// its tests): read back once the slot comes round, as its timestamps are.
    culled: Option<(PlanStats, Culling)>,
}

pub(super) struct WindowGpu {
    // Fields in reverse creation order; `Drop` destroys them top to bottom after a wait.
    panel_textures: Option<PanelTextures>,
    egui_renderer:
        Option<egui_ash_renderer::Renderer<egui_ash_renderer::allocator::DefaultAllocator>>,
    overlay_framebuffers: Vec<vk::Framebuffer>,
    overlay_pass: vk::RenderPass,
    framebuffers: Vec<Framebuffers>,
    targets: Option<RenderTargets>,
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
    /// Screenshots copy the image after the panel is drawn, not before.
    screenshot_with_panel: bool,
    /// Out-of-date results still to report on purpose (scripted checks), and whether the next
    /// is at acquire (else after a present).
    inject_out_of_date: u64,
    inject_at_acquire: bool,
    ctx: Arc<Context>,
}

pub(super) fn target_format(
    ctx: &Context,
    format: vk::Format,
    msaa: u32,
    depth: Option<DepthFormat>,
) -> Result<TargetFormat> {
    Ok(TargetFormat {
        color_format: format,
        depth_format: ctx.choose_depth_format(depth, false)?.vk(),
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

/// The context for `window`: its instance has the surface extensions the window needs, and it
/// makes the surface and takes a device and queue family that can present to it (it destroys
/// the surface after everything made from it).
fn window_context(options: &WindowOptions, window: &Window) -> Result<Arc<Context>> {
    let display = window
        .display_handle()
        .map_err(|e| Error::window("the window has no display handle", e))?;
    let handle = window
        .window_handle()
        .map_err(|e| Error::window("the window has no window handle", e))?;
    let extensions = ash_window::enumerate_required_extensions(display.as_raw())
        .named("ash_window::enumerate_required_extensions")?
        .iter()
        // SAFETY: ash-window returns pointers to static NUL-terminated names.
        .map(|&p| unsafe { std::ffi::CStr::from_ptr(p) })
        .collect();
    Ok(Arc::new(Context::new(&ContextOptions {
        validation: options.validation,
        gpu: options.gpu.clone(),
        instance_extensions: extensions,
        device_extensions: vec![ash::khr::swapchain::NAME],
        faults: options.faults.clone(),
        window: Some(WindowHandles {
            display: display.as_raw(),
            window: handle.as_raw(),
        }),
    })?))
}

impl WindowGpu {
    pub(super) fn new(options: &WindowOptions, window: &Window) -> Result<WindowGpu> {
        let ctx = window_context(options, window)?;
        let surface_loader = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        let surface = ctx.surface;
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
            vk_present_mode(options.present_mode),
            vk::SwapchainKHR::null(),
        )?;
        let target = target_format(
            &ctx,
            swapchain.format.format,
            options.msaa,
            options.depth_format,
        );
        let renderer = target.and_then(|target| {
            Renderer::new(
                ctx.clone(),
                target,
                &options.spec.assets,
                options.spec.render,
                FRAMES_IN_FLIGHT,
                &[],
            )
        });
        let renderer = match renderer {
            Ok(renderer) => renderer,
            Err(err) => {
                let mut swapchain = swapchain;
                swapchain.destroy(&ctx, &swapchain_loader);
                return Err(err);
            }
        };
        let mut gpu = WindowGpu {
            panel_textures: None,
            egui_renderer: None,
            overlay_framebuffers: Vec::new(),
            overlay_pass: vk::RenderPass::null(),
            framebuffers: Vec::new(),
            targets: None,
            screenshot_buffer: None,
            screenshot_with_panel: options.screenshot_with_panel,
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
            inject_out_of_date: options.inject_out_of_date,
            inject_at_acquire: true,
            ctx: ctx.clone(),
        };
        // From here on `Drop` cleans up whatever was made.
        if options.screenshot.is_some() && !gpu.swapchain.transfer_src {
            return Err(Error::Unsupported(
                "--screenshot: this window's swapchain images cannot be copied from (the surface does not offer TRANSFER_SRC usage)".into(),
            ));
        }
        gpu.create_slots()?;
        gpu.timer = GpuTimer::new(&ctx, FRAMES_IN_FLIGHT)?;
        gpu.overlay_pass = create_overlay_pass(&ctx, gpu.swapchain.format.format)?;
        gpu.create_size_dependent()?;
        gpu.create_panel()?;
        Ok(gpu)
    }

    /// The command pool and, per frame slot, its command buffer, fence and acquire semaphore.
    fn create_slots(&mut self) -> Result<()> {
        let ctx = self.ctx.clone();
        self.command_pool =
            ctx.create_command_pool(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)?;
        let cmds = ctx.allocate_command_buffers(self.command_pool, FRAMES_IN_FLIGHT as u32)?;
        // SAFETY: valid create infos; destroyed in `Drop`.
        unsafe {
            for cmd in cmds {
                let signalled =
                    vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
                let in_flight = ctx
                    .device
                    .create_fence(&signalled, None)
                    .named("vkCreateFence")?;
                let image_available = ctx
                    .device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None);
                let image_available = match image_available {
                    Ok(s) => s,
                    Err(err) => {
                        ctx.device.destroy_fence(in_flight, None);
                        return Err(Error::Vulkan {
                            call: "vkCreateSemaphore",
                            result: err,
                        });
                    }
                };
                self.slots.push(FrameSlot {
                    cmd,
                    in_flight,
                    image_available,
                    timed: false,
                    culled: None,
                });
            }
        }
        Ok(())
    }

    /// The panel's renderer (egui-ash-renderer in the overlay pass) and its textures.
    fn create_panel(&mut self) -> Result<()> {
        let renderer = egui_ash_renderer::Renderer::with_default_allocator(
            &self.ctx.instance,
            self.ctx.physical_device,
            self.ctx.device.clone(),
            egui_ash_renderer::RenderMode::RenderPass(self.overlay_pass),
            egui_ash_renderer::Options {
                in_flight_frames: FRAMES_IN_FLIGHT,
                srgb_framebuffer: false,
                ..Default::default()
            },
        )
        .map_err(|e| Error::window("cannot make the panel's renderer", e))?;
        self.egui_renderer = Some(renderer);
        self.panel_textures = Some(PanelTextures::new(&self.ctx, FRAMES_IN_FLIGHT)?);
        Ok(())
    }

    /// Attachments, scene framebuffers, overlay framebuffers and the screenshot buffer for the
    /// swapchain's current extent.
    pub(super) fn create_size_dependent(&mut self) -> Result<()> {
        let ctx = self.ctx.clone();
        let extent = self.swapchain.extent;
        let targets = self.renderer.create_targets(extent)?;
        for &view in &self.swapchain.views {
            self.framebuffers
                .push(self.renderer.create_framebuffers(&targets, view)?);
            let views = [view];
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(self.overlay_pass)
                .attachments(&views)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: a view of a live swapchain image.
            self.overlay_framebuffers.push(unsafe {
                ctx.device
                    .create_framebuffer(&info, None)
                    .named("vkCreateFramebuffer")?
            });
        }
        self.targets = Some(targets);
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

    pub(super) fn destroy_size_dependent(&mut self) {
        let ctx = self.ctx.clone();
        // SAFETY: the caller waited for the device to be idle.
        unsafe {
            for framebuffer in self.overlay_framebuffers.drain(..) {
                ctx.device.destroy_framebuffer(framebuffer, None);
            }
        }
        self.framebuffers.clear();
        self.targets = None;
        if let Some(mut buffer) = self.screenshot_buffer.take() {
            buffer.destroy(&ctx);
        }
    }

    pub(super) fn wait_idle(&self) -> Result<()> {
        // SAFETY: plain wait.
        unsafe {
            self.ctx
                .device
                .device_wait_idle()
                .named("vkDeviceWaitIdle")?
        };
        Ok(())
    }

    pub(super) fn recreate_swapchain(&mut self, size: (u32, u32), mode: PresentMode) -> Result<()> {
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
            vk_present_mode(mode),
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

    /// A new renderer at `msaa` samples with `render`, after the GPU is idle.
    pub(super) fn rebuild_renderer(
        &mut self,
        options: &WindowOptions,
        msaa: u32,
        render: RenderOptions,
    ) -> Result<()> {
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
            &options.spec.assets,
            render,
            FRAMES_IN_FLIGHT,
            &[],
        )?;
        log::info!(
            "MSAA {msaa}, {} texture filtering, {:?} method",
            self.renderer.texture_filter().name(),
            render.method
        );
        self.create_size_dependent()
    }
}

impl Drop for WindowGpu {
    fn drop(&mut self) {
        let _ = self.wait_idle();
        let ctx = self.ctx.clone();
        if let Some(mut panel_textures) = self.panel_textures.take() {
            panel_textures.destroy(&ctx);
        }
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
        // The surface is the context's, destroyed with it.
        // The renderer drops with the fields, after this, and the context after it.
    }
}

impl WindowBackend for WindowGpu {
    fn backend(&self) -> Backend {
        Backend::Vulkan
    }

    fn extent(&self) -> (u32, u32) {
        (self.swapchain.extent.width, self.swapchain.extent.height)
    }

    fn sample_counts(&self) -> Vec<u32> {
        self.ctx.supported_sample_counts()
    }

    fn anisotropy(&self) -> bool {
        self.ctx.sampler_anisotropy
    }

    fn max_texture_side(&self) -> usize {
        self.ctx.properties.limits.max_image_dimension2_d as usize
    }

    fn clip_method(&self, frame: &FrameState) -> Option<ClipMethod> {
        self.renderer.clip_method(frame)
    }

    fn choices(&self) -> RendererChoices {
        let (method, reflection_scale) = self.renderer.method();
        RendererChoices {
            msaa: self.renderer.target_format().samples.as_raw(),
            texture_filter: self.renderer.texture_filter(),
            method,
            reflection_scale,
        }
    }

    fn rebuild_renderer(
        &mut self,
        options: &WindowOptions,
        choices: RendererChoices,
    ) -> Result<()> {
        let render = RenderOptions {
            texture_filter: Some(choices.texture_filter),
            method: choices.method,
            reflection_scale: choices.reflection_scale,
            cull: options.spec.render.cull,
        };
        WindowGpu::rebuild_renderer(self, options, choices.msaa, render)
    }

    fn plan(&self, frame: &FrameState) -> Result<FramePlan> {
        self.renderer
            .plan(frame, self.extent(), self.renderer.cull())
    }

    fn cleared_plan(&self, frame: &FrameState) -> FramePlan {
        self.renderer.cleared_plan(frame, self.extent())
    }

    fn frame(&mut self, input: FrameInput<'_>) -> Result<FrameOutcome> {
        WindowGpu::frame(self, input)
    }

    fn resized(&mut self) {
        self.needs_recreate = true;
    }

    fn allocated_bytes(&self) -> Option<u64> {
        Some(self.ctx.allocated_bytes())
    }

    fn timed(&self) -> bool {
        self.timer.is_some()
    }

    fn finish(self: Box<Self>) -> Vec<String> {
        let log = self.ctx.validation_log();
        // Everything made from the context goes here, the context last; the log outlives it.
        drop(self);
        log.errors()
    }
}
