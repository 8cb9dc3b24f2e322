//! The headless target: renders frames into an `R8G8B8A8_UNORM` image and reads back the colour
//! and, on request, the final stencil. `reflector render` and the tests use it.

use std::sync::Arc;
use std::time::Instant;

use ash::vk;
use gpu_allocator::MemoryLocation;
use image::{GrayImage, RgbaImage};

pub use crate::capture::{Capture, FrameTiming};

use crate::assets::SceneAssets;
use crate::backend::vulkan::framebuffers::Framebuffers;
use crate::backend::vulkan::render_targets::RenderTargets;
use crate::backend::vulkan::renderer::Renderer;
use crate::backend::vulkan::vk::passes::TargetFormat;
use crate::backend::vulkan::vk::resources::{record_transfers_to_host, whole_image_copy};
use crate::backend::vulkan::vk::resources::{Buffer, Image, ImageDesc};
use crate::backend::vulkan::vk::timing::GpuTimer;
use crate::backend::vulkan::vk::{Context, DepthFormat};
use crate::error::VkResultExt;
use crate::frame::FrameState;
use crate::plan::Cull;
use crate::plan::{FramePlan, PipelineId, PipelineState, PlanCommands};
use crate::render_options::RenderOptions;
use crate::scene::{Scene, Stage};
use crate::texture_filter::TextureFilter;
use crate::{Error, Result};

/// The output's colour format: 8-bit UNORM, colours stored as computed (no sRGB encoding).
pub const OUTPUT_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The largest side `--size` accepts.
pub const MAX_SIZE: u32 = 8192;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffscreenSettings {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// `None` chooses D24S8, falling back to D32S8.
    pub depth_format: Option<DepthFormat>,
    pub stencil_readback: bool,
    /// Texture filtering and the reflection method.
    pub render: RenderOptions,
}

impl Default for OffscreenSettings {
    /// The seed's canvas: 860 × 540, MSAA 4.
    fn default() -> Self {
        OffscreenSettings {
            width: 860,
            height: 540,
            samples: 4,
            depth_format: None,
            stencil_readback: false,
            render: RenderOptions::default(),
        }
    }
}

pub struct OffscreenRenderer {
    // Fields in reverse creation order: dropped top to bottom.
    /// `None` where the queue has no timestamps.
    timer: Option<GpuTimer>,
    fence: vk::Fence,
    command_pool: vk::CommandPool,
    command_buffer: vk::CommandBuffer,
    /// What the command buffer holds: the renderer's generation before it was recorded and the
    /// recorded plan's commands. A frame of the same commands at the same generation submits
    /// it again without recording.
    recorded: Option<(u64, PlanCommands)>,
    /// How many frames were recorded (the rest were submitted again).
    recordings: u64,
    stencil_buffer: Option<Buffer>,
    color_buffer: Buffer,
    framebuffers: Framebuffers,
    targets: RenderTargets,
    output: Image,
    renderer: Renderer,
    /// Skip what the plan can skip (on by default; the culling tests turn it off for the
    /// reference frame).
    cull: Cull,
    depth_format: DepthFormat,
    settings: OffscreenSettings,
    ctx: Arc<Context>,
}

impl OffscreenRenderer {
    pub fn new(
        ctx: Arc<Context>,
        settings: OffscreenSettings,
        assets: &SceneAssets,
    ) -> Result<OffscreenRenderer> {
        Self::with_overrides(ctx, settings, assets, &[])
    }

    /// As [`OffscreenRenderer::new`], with pipeline states replaced (tests break one on purpose).
    pub fn with_overrides(
        ctx: Arc<Context>,
        settings: OffscreenSettings,
        assets: &SceneAssets,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<OffscreenRenderer> {
        let OffscreenSettings { width, height, .. } = settings;
        let (target, depth_format) = target_format(&ctx, &settings)?;
        let mut renderer =
            Renderer::new(ctx.clone(), target, assets, settings.render, 1, overrides)?;
        let extent = vk::Extent2D { width, height };
        let mut output = create_output(&ctx, extent)?;
        let made = renderer.create_targets(extent).and_then(|targets| {
            let framebuffers = renderer.create_framebuffers(&targets, output.view)?;
            Ok((targets, framebuffers))
        });
        let (targets, framebuffers) = match made {
            Ok(made) => made,
            Err(err) => {
                output.destroy(&ctx);
                return Err(err);
            }
        };
        log::info!(
            "offscreen target {width}x{height}, MSAA {}, {:?}",
            settings.samples,
            depth_format.vk()
        );
        // From here on the renderer owns each object as soon as it exists: an error drops it,
        // and `Drop` destroys what was made (null handles and placeholders are skipped).
        let mut this = OffscreenRenderer {
            timer: None,
            fence: vk::Fence::null(),
            command_pool: vk::CommandPool::null(),
            command_buffer: vk::CommandBuffer::null(),
            recorded: None,
            recordings: 0,
            stencil_buffer: None,
            color_buffer: Buffer::null(),
            framebuffers,
            targets,
            output,
            renderer,
            cull: settings.render.cull,
            depth_format,
            settings,
            ctx: ctx.clone(),
        };
        this.create_readback_buffers()?;
        this.create_commands()?;
        this.timer = GpuTimer::new(&ctx, 1)?;
        Ok(this)
    }

    /// Makes the host-visible buffers the frame is copied into: the colour, and the stencil
    /// where the settings ask for it. On an error, `Drop` destroys what was made.
    fn create_readback_buffers(&mut self) -> Result<()> {
        let ctx = &self.ctx;
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        let readback = |name, size| {
            Buffer::new(
                ctx,
                name,
                size,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )
        };
        self.color_buffer = readback("colour read-back", pixels * 4)?;
        if self.settings.stencil_readback {
            self.stencil_buffer = Some(readback("stencil read-back", pixels)?);
        }
        Ok(())
    }

    /// Makes the command pool, the frame's one command buffer and the fence its submission
    /// signals. On an error, `Drop` destroys what was made.
    fn create_commands(&mut self) -> Result<()> {
        let ctx = &self.ctx;
        self.command_pool =
            ctx.create_command_pool(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)?;
        self.command_buffer = ctx.allocate_command_buffers(self.command_pool, 1)?[0];
        // SAFETY: a valid create info; the fence is destroyed in `Drop`.
        unsafe {
            self.fence = ctx
                .device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .named("vkCreateFence")?;
        }
        Ok(())
    }

    /// Turns the plan's culling on (on the CPU) or off for the frames that follow.
    pub fn set_culling(&mut self, cull: bool) {
        self.set_cull(if cull { Cull::Cpu } else { Cull::Off });
    }

    /// Where the frames that follow cull their objects.
    pub fn set_cull(&mut self, cull: Cull) {
        self.cull = cull;
    }

    pub fn depth_format(&self) -> DepthFormat {
        self.depth_format
    }

    /// How the ground's texture is filtered (the settings' request, resolved for the device).
    pub fn texture_filter(&self) -> TextureFilter {
        self.renderer.texture_filter()
    }

    /// The clip method stage 4 uses for `frame` on this device.
    pub fn clip_method(&self, frame: &FrameState) -> Option<crate::scene::ClipMethod> {
        self.renderer.clip_method(frame)
    }

    /// Renders `scene` at `time` in `stage` and reads the frame back.
    pub fn render(&mut self, scene: &Scene, stage: Stage, time: f32) -> Result<Capture> {
        let aspect = self.settings.width as f32 / self.settings.height as f32;
        let frame = FrameState::new(scene, stage, time, aspect);
        self.render_frame(&frame)
    }

    /// Renders a prepared frame (tests use this to break a frame on purpose).
    pub fn render_frame(&mut self, frame: &FrameState) -> Result<Capture> {
        let planning = Instant::now();
        let plan = self.plan(frame)?;
        let plan_ms = planning.elapsed().as_secs_f64() * 1e3;
        let mut capture = self.render_planned(&plan)?;
        capture.timing.plan_ms = plan_ms;
        Ok(capture)
    }

    /// The instances each draw of the last frame's GPU culling drew, by culling output (empty
    /// where it culled on the CPU).
    pub fn gpu_drawn(&self) -> Vec<u32> {
        self.renderer.gpu_drawn(0)
    }

    /// The drawn instances each draw of the last frame's GPU culling drew, by culling output:
    /// the range of [`OffscreenRenderer::gpu_drawn_instances`] its command names.
    pub fn gpu_drawn_ranges(&self) -> Vec<std::ops::Range<u32>> {
        self.renderer.gpu_drawn_ranges(0)
    }

    /// The last frame's drawn instances, `count` of them (its plan's
    /// [`FramePlan::instance_count`]): instance indices, as the GPU's culling wrote them or
    /// the CPU listed them.
    pub fn gpu_drawn_instances(&self, count: usize) -> Result<Vec<u32>> {
        self.renderer.read_drawn(0, count)
    }

    /// The instances the last frame drew from, `count` of them (its quads, then its objects),
    /// as its animation pass left them on the GPU.
    pub fn gpu_instances(&self, count: usize) -> Result<Vec<crate::gpu_data::InstanceData>> {
        self.renderer.read_instances(0, count)
    }

    /// How many of its frames the renderer has recorded; the others submitted the commands
    /// recorded for an earlier frame of the same plan's commands.
    pub fn recordings(&self) -> u64 {
        self.recordings
    }

    /// The plan this renderer draws `frame` with (culling as set).
    pub fn plan(&self, frame: &FrameState) -> Result<FramePlan> {
        let size = (self.settings.width, self.settings.height);
        self.renderer.plan(frame, size, self.cull)
    }

    /// Renders `frame` with a given plan (tests alter a plan on purpose to prove that the
    /// culling tests notice).
    pub fn render_planned(&mut self, plan: &FramePlan) -> Result<Capture> {
        let (width, height) = (self.settings.width, self.settings.height);
        let extent = vk::Extent2D { width, height };
        let started = Instant::now();
        let cmd = self.command_buffer;
        let generation = self.renderer.prepare(0, plan)?;
        let reusable = self
            .recorded
            .as_ref()
            .is_some_and(|(g, commands)| *g == generation && plan.records_as(commands));
        if !reusable {
            self.recorded = None;
            self.begin_commands(cmd)?;
            let marks = self.timer.as_ref().map(|t| t.marks(0));
            self.renderer
                .record_commands(cmd, &self.framebuffers, plan, 0, marks);
            self.record_readback(cmd, extent);
            // SAFETY: `cmd` is recording.
            unsafe {
                self.ctx
                    .device
                    .end_command_buffer(cmd)
                    .named("vkEndCommandBuffer")?
            };
            self.recorded = Some((generation, plan.commands()));
            self.recordings += 1;
        }
        self.submit(cmd)?;
        let cpu_ms = started.elapsed().as_secs_f64() * 1e3;
        // SAFETY: the fence was submitted above.
        unsafe {
            self.ctx
                .device
                .wait_for_fences(&[self.fence], true, u64::MAX)
                .named("vkWaitForFences")?
        };
        let passes = match &self.timer {
            Some(t) => Some(t.read(&self.ctx, 0)?),
            None => None,
        };
        let color = RgbaImage::from_raw(width, height, self.color_buffer.read().to_vec())
            .expect("read-back buffer holds the frame");
        let stencil = self.stencil_buffer.as_ref().map(|b| {
            GrayImage::from_raw(width, height, b.read().to_vec()).expect("stencil read-back")
        });
        let timing = FrameTiming {
            plan_ms: 0.0,
            cpu_ms,
            frame_ms: started.elapsed().as_secs_f64() * 1e3,
            gpu_ms: passes.map(|p| p.total_ms()),
            passes,
        };
        // What the GPU's culling drew, read back with its commands.
        let stats = match plan.culling.groups.is_empty() {
            true => plan.stats,
            false => plan.stats_drawn(&self.gpu_drawn(), self.renderer.mesh_info()),
        };
        Ok(Capture {
            color,
            stencil,
            timing,
            stats,
        })
    }

    /// Resets the frame's command buffer and begins recording it, to be submitted for as long
    /// as the frames that follow record the same commands.
    fn begin_commands(&self, cmd: vk::CommandBuffer) -> Result<()> {
        let device = &self.ctx.device;
        let begin = vk::CommandBufferBeginInfo::default();
        // SAFETY: the previous submission of `cmd` has completed (we waited on the fence).
        unsafe {
            device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .named("vkResetCommandBuffer")?;
            device
                .begin_command_buffer(cmd, &begin)
                .named("vkBeginCommandBuffer")?;
        }
        Ok(())
    }

    /// Records the copies of the output (and the stencil, where read back) into the read-back
    /// buffers, and the barrier that makes them visible to the host once the fence signals.
    fn record_readback(&self, cmd: vk::CommandBuffer, extent: vk::Extent2D) {
        let device = &self.ctx.device;
        // SAFETY: the render pass left the output (and the stencil source) in
        // TRANSFER_SRC_OPTIMAL, made visible to transfers by its final dependency.
        unsafe {
            let region = [whole_image_copy(vk::ImageAspectFlags::COLOR, extent)];
            device.cmd_copy_image_to_buffer(
                cmd,
                self.output.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.color_buffer.raw,
                &region,
            );
            if let Some(stencil) = &self.stencil_buffer {
                let region = [whole_image_copy(vk::ImageAspectFlags::STENCIL, extent)];
                device.cmd_copy_image_to_buffer(
                    cmd,
                    self.targets.stencil_source().raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    stencil.raw,
                    &region,
                );
            }
        }
        record_transfers_to_host(device, cmd);
    }

    /// Submits the recorded `cmd` to the queue, signalling the frame's fence.
    fn submit(&self, cmd: vk::CommandBuffer) -> Result<()> {
        let device = &self.ctx.device;
        // SAFETY: `cmd` is recorded and the fence is unsignalled once reset: its previous
        // submission was waited for.
        unsafe {
            let cmds = [cmd];
            let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
            self.ctx.before_submit("a frame's commands")?;
            device.reset_fences(&[self.fence]).named("vkResetFences")?;
            device
                .queue_submit(self.ctx.queue, &submit, self.fence)
                .map_err(|result| Error::VulkanCall {
                    call: "vkQueueSubmit",
                    what: "a frame's commands".into(),
                    result,
                })?;
        }
        Ok(())
    }
}

impl Drop for OffscreenRenderer {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        // SAFETY: every submission was waited for; the queue is idle after this wait.
        unsafe {
            let _ = ctx.device.queue_wait_idle(ctx.queue);
            if let Some(t) = &mut self.timer {
                t.destroy(&ctx);
            }
            ctx.device.destroy_fence(self.fence, None);
            ctx.device.destroy_command_pool(self.command_pool, None);
        }
        if let Some(buffer) = &mut self.stencil_buffer {
            buffer.destroy(&ctx);
        }
        self.color_buffer.destroy(&ctx);
        // The framebuffers (dropped with the fields, after this) only name the view; Vulkan lets
        // a view be destroyed first once no pending work uses it.
        self.output.destroy(&ctx);
    }
}

/// Checks the requested size and resolves the sample count and depth format for this device:
/// the target the renderer's passes and pipelines are made for.
fn target_format(
    ctx: &Context,
    settings: &OffscreenSettings,
) -> Result<(TargetFormat, DepthFormat)> {
    let OffscreenSettings { width, height, .. } = *settings;
    if !(1..=MAX_SIZE).contains(&width) || !(1..=MAX_SIZE).contains(&height) {
        return Err(Error::InvalidArgument(format!(
            "--size {width}x{height}: each side must be 1 to {MAX_SIZE}"
        )));
    }
    let samples = ctx.sample_count(settings.samples)?;
    let depth_format = ctx.choose_depth_format(settings.depth_format, settings.stencil_readback)?;
    let target = TargetFormat {
        color_format: OUTPUT_FORMAT,
        depth_format: depth_format.vk(),
        samples,
        output_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        output_consumer: (
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_READ,
        ),
        stencil_readback: settings.stencil_readback,
    };
    Ok((target, depth_format))
}

/// Makes the single-sample output image the frame resolves or draws into and is read back
/// from.
fn create_output(ctx: &Context, extent: vk::Extent2D) -> Result<Image> {
    Image::new(
        ctx,
        &ImageDesc {
            name: "output",
            format: OUTPUT_FORMAT,
            extent,
            samples: vk::SampleCountFlags::TYPE_1,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            mip_levels: 1,
        },
    )
}
