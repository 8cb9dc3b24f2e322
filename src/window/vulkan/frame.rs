//! One frame of the window: wait for the frame slot, acquire an image, upload the panel's
//! textures, record the scene and the panel, submit and present (the module docs of `window`
//! give the order and the synchronization).

use std::time::Instant;

use ash::vk;

use super::overlay::present_mode_of;
use super::WindowGpu;
use crate::capture::PassTimes;
use crate::error::VkResultExt;
use crate::plan::{Culling, FramePlan, PlanStats};
use crate::window::backend::{FrameInput, FrameOutcome, Presented};
use crate::window::FRAMES_IN_FLIGHT;
use crate::{Error, Result};

impl WindowGpu {
    pub(super) fn frame(&mut self, input: FrameInput<'_>) -> Result<FrameOutcome> {
        let FrameInput {
            plan,
            window_size: size,
            textures,
            primitives,
            pixels_per_point,
            screenshot: want_screenshot,
        } = input;
        // Only a resize, an out-of-date or a suboptimal swapchain recreate it: its extent is
        // clamped to what the surface allows, so comparing it with the window's size could ask
        // for a new swapchain every frame and present none.
        if self.needs_recreate {
            self.recreate(size)?;
            return Ok(FrameOutcome::Recreated);
        }
        let started = Instant::now();
        let ctx = self.ctx.clone();
        let device = &ctx.device;
        let slot_index = self.current;
        let gpu_passes = self.wait_for_slot(slot_index)?;
        let counts = self.counts_to_show(slot_index, plan);
        let Some(image_index) = self.acquire(size, slot_index)? else {
            return Ok(FrameOutcome::Recreated);
        };
        let cmd = self.slots[slot_index].cmd;
        let image = image_index as usize;
        // SAFETY: the slot's previous submission has completed (its fence was waited for).
        unsafe {
            device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .named("vkResetCommandBuffer")?;
            device
                .begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .named("vkBeginCommandBuffer")?;
        }
        let upload_ms = self.record_panel_uploads(cmd, slot_index, textures, primitives)?;
        let marks = self.timer.as_ref().map(|t| t.marks(slot_index));
        self.slots[slot_index].timed = marks.is_some();
        self.renderer
            .record(cmd, &self.framebuffers[image], plan, slot_index, marks)?;
        let screenshot = want_screenshot && self.screenshot_buffer.is_some();
        if screenshot && !self.screenshot_with_panel {
            self.record_screenshot_copy(cmd, image, false);
        }
        self.record_panel(
            cmd,
            image,
            slot_index,
            textures,
            primitives,
            pixels_per_point,
        )?;
        if screenshot && self.screenshot_with_panel {
            self.record_screenshot_copy(cmd, image, true);
        }
        self.submit(cmd, slot_index, image)?;
        let cpu_ms = started.elapsed().as_secs_f64() * 1e3;
        self.present(image_index)?;
        self.current = (self.current + 1) % FRAMES_IN_FLIGHT;
        let shot = match screenshot {
            true => Some(self.screenshot_of(slot_index)?),
            false => None,
        };
        Ok(FrameOutcome::Presented(Presented {
            cpu_ms,
            upload_ms,
            gpu_passes,
            // Culled on the GPU, a frame's counts are known when its slot comes round: the
            // panel shows those of a frame in flight before (the candidates until then).
            plan: counts,
            screenshot: shot,
        }))
    }

    /// The counts the panel shows for `plan`, about to be drawn into `slot_index`, whose last
    /// frame has finished: the plan's own, or where the GPU culls, what that last frame drew
    /// (read back, a frame in flight late; the candidates until one has come round).
    fn counts_to_show(&mut self, slot_index: usize, plan: &FramePlan) -> PlanStats {
        let culling = &plan.culling;
        let kept = (!culling.groups.is_empty()).then(|| {
            let groups = culling.groups.clone();
            let outputs = culling.outputs.clone();
            let tests = Vec::new();
            (
                plan.stats,
                Culling {
                    tests,
                    groups,
                    outputs,
                },
            )
        });
        let last = std::mem::replace(&mut self.slots[slot_index].culled, kept);
        match last {
            Some((stats, culled)) if !plan.culling.groups.is_empty() => {
                let drawn = self.renderer.gpu_drawn(slot_index);
                let meshes = self.renderer.mesh_info();
                crate::plan::stats_drawn(stats, &culled, &drawn, meshes)
            }
            _ => plan.stats,
        }
    }

    /// The screenshot the slot's frame copied, once that frame alone has finished.
    fn screenshot_of(&self, slot_index: usize) -> Result<image::RgbaImage> {
        let fence = self.slots[slot_index].in_flight;
        // SAFETY: wait for this frame only; its copy is then in the host-visible buffer.
        unsafe {
            self.ctx
                .device
                .wait_for_fences(&[fence], true, u64::MAX)
                .named("vkWaitForFences")?
        };
        Ok(self.read_screenshot())
    }

    /// Waits for the slot's last submission, then reads its timestamps and frees the panel
    /// textures it was the last to draw.
    fn wait_for_slot(&mut self, slot_index: usize) -> Result<Option<PassTimes>> {
        let ctx = self.ctx.clone();
        let slot = &self.slots[slot_index];
        // SAFETY: the fence belongs to this slot's last submission (or starts signalled).
        unsafe {
            ctx.device
                .wait_for_fences(&[slot.in_flight], true, u64::MAX)
                .named("vkWaitForFences")?
        };
        let gpu_passes = match (&self.timer, slot.timed) {
            (Some(timer), true) => Some(timer.read(&ctx, slot_index)?),
            _ => None,
        };
        let egui_renderer = self.egui_renderer.as_mut().expect("made in new");
        let panel_textures = self.panel_textures.as_mut().expect("made in new");
        panel_textures.release(&ctx, slot_index, egui_renderer);
        Ok(gpu_passes)
    }

    /// Records the panel's new and changed textures at the start of `cmd`, before anything in
    /// the frame samples them, and names them in `primitives`; returns the CPU milliseconds.
    fn record_panel_uploads(
        &mut self,
        cmd: vk::CommandBuffer,
        slot_index: usize,
        textures: &mut egui::TexturesDelta,
        primitives: &mut [egui::ClippedPrimitive],
    ) -> Result<f64> {
        let uploading = Instant::now();
        let uploads = std::mem::take(&mut textures.set)
            .into_iter()
            .flat_map(|(id, deltas)| deltas.into_iter().map(move |delta| (id, delta)));
        let egui_renderer = self.egui_renderer.as_mut().expect("made in new");
        let panel_textures = self.panel_textures.as_mut().expect("made in new");
        panel_textures.record_uploads(&self.ctx, cmd, slot_index, uploads, egui_renderer)?;
        panel_textures.rename(primitives);
        Ok(uploading.elapsed().as_secs_f64() * 1e3)
    }

    fn recreate(&mut self, size: (u32, u32)) -> Result<()> {
        let mode = present_mode_of(self.swapchain.present_mode);
        self.recreate_swapchain(size, mode)
    }

    /// The next swapchain image, signalling the slot's semaphore; `None` where the swapchain
    /// was out of date and has been recreated (nothing was acquired).
    fn acquire(&mut self, size: (u32, u32), slot_index: usize) -> Result<Option<u32>> {
        if self.inject_out_of_date > 0 && self.inject_at_acquire {
            // As if the acquire had returned ERROR_OUT_OF_DATE_KHR: nothing was acquired.
            self.inject_out_of_date -= 1;
            self.inject_at_acquire = false;
            self.recreate(size)?;
            return Ok(None);
        }
        // SAFETY: acquiring with this slot's semaphore, unsignalled since its last wait.
        let acquired = unsafe {
            self.swapchain_loader.acquire_next_image(
                self.swapchain.raw,
                u64::MAX,
                self.slots[slot_index].image_available,
                vk::Fence::null(),
            )
        };
        match acquired {
            Ok((image_index, suboptimal)) => {
                if suboptimal {
                    self.needs_recreate = true;
                }
                Ok(Some(image_index))
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.recreate(size)?;
                Ok(None)
            }
            Err(result) => Err(Error::Vulkan {
                call: "vkAcquireNextImageKHR",
                result,
            }),
        }
    }

    /// The overlay pass: the panel drawn over the finished scene; the textures egui frees after
    /// this frame are freed once the slot's frame has finished.
    fn record_panel(
        &mut self,
        cmd: vk::CommandBuffer,
        image: usize,
        slot_index: usize,
        textures: &mut egui::TexturesDelta,
        primitives: &mut [egui::ClippedPrimitive],
        pixels_per_point: f32,
    ) -> Result<()> {
        let device = &self.ctx.device;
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
            .map_err(|e| Error::window("the panel's renderer failed to draw", e))?;
        // This frame may still have drawn what egui frees after it.
        let freed = std::mem::take(&mut textures.free);
        self.panel_textures
            .as_mut()
            .expect("made in new")
            .free(slot_index, freed);
        // SAFETY: ends the pass begun above.
        unsafe { device.cmd_end_render_pass(cmd) };
        Ok(())
    }

    /// Ends `cmd` and submits it, waiting on the slot's acquire at colour output, signalling the
    /// image's render-finished semaphore and the slot's fence.
    fn submit(&self, cmd: vk::CommandBuffer, slot_index: usize, image: usize) -> Result<()> {
        let ctx = &self.ctx;
        let device = &ctx.device;
        let slot = &self.slots[slot_index];
        let render_finished = self.swapchain.render_finished[image];
        // SAFETY: `cmd` is recording; the semaphores and fence are this frame's.
        unsafe {
            device.end_command_buffer(cmd).named("vkEndCommandBuffer")?;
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
            ctx.before_submit("a frame's commands")?;
            device
                .reset_fences(&[slot.in_flight])
                .named("vkResetFences")?;
            device
                .queue_submit(ctx.queue, &submit, slot.in_flight)
                .named("vkQueueSubmit")?;
        }
        Ok(())
    }

    /// Presents image `image_index` after its render-finished semaphore; an out-of-date or
    /// suboptimal swapchain is recreated before the next frame.
    fn present(&mut self, image_index: u32) -> Result<()> {
        let swapchains = [self.swapchain.raw];
        let indices = [image_index];
        let waits = [self.swapchain.render_finished[image_index as usize]];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: presenting the image rendered above, after its semaphore.
        match unsafe {
            self.swapchain_loader
                .queue_present(self.ctx.queue, &present)
        } {
            Ok(false) => {}
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.needs_recreate = true,
            Err(result) => {
                return Err(Error::Vulkan {
                    call: "vkQueuePresentKHR",
                    result,
                })
            }
        }
        if self.inject_out_of_date > 0 && !self.inject_at_acquire {
            // As if the present had returned ERROR_OUT_OF_DATE_KHR (the image was presented).
            self.inject_out_of_date -= 1;
            self.inject_at_acquire = true;
            self.needs_recreate = true;
        }
        Ok(())
    }
}
