//! One frame of the window: wait for the frame slot, acquire an image, upload the panel's
//! textures, record the scene and the panel, submit and present (the module docs of `window`
//! give the order and the synchronization).

use std::time::Instant;

use ash::vk;

use super::gpu::{FrameOutcome, Presented, WindowGpu};
use super::overlay::present_mode_of;
use super::FRAMES_IN_FLIGHT;
use crate::error::VkResultExt;
use crate::plan::FramePlan;
use crate::{Error, Result};

impl WindowGpu {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn frame(
        &mut self,
        plan: &FramePlan,
        size: (u32, u32),
        textures: &mut egui::TexturesDelta,
        primitives: &mut [egui::ClippedPrimitive],
        pixels_per_point: f32,
        want_screenshot: bool,
    ) -> Result<FrameOutcome> {
        // Only a resize, an out-of-date or a suboptimal swapchain recreate it: its extent is
        // clamped to what the surface allows, so comparing it with the window's size could ask
        // for a new swapchain every frame and present none.
        if self.needs_recreate {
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
        unsafe {
            device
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
        if self.inject_out_of_date > 0 && self.inject_at_acquire {
            // As if the acquire had returned ERROR_OUT_OF_DATE_KHR: nothing was acquired.
            self.inject_out_of_date -= 1;
            self.inject_at_acquire = false;
            let mode = present_mode_of(self.swapchain.present_mode);
            self.recreate_swapchain(size, mode)?;
            return Ok(FrameOutcome::Recreated);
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
            Err(result) => {
                return Err(Error::Vulkan {
                    call: "vkAcquireNextImageKHR",
                    result,
                })
            }
        };
        if suboptimal {
            self.needs_recreate = true;
        }
        let slot = &mut self.slots[slot_index];
        let cmd = slot.cmd;
        let image = image_index as usize;
        // SAFETY: the slot's previous submission has completed (fence waited above).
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
        // The panel's new and changed textures, before anything in the frame samples them.
        let uploading = Instant::now();
        let uploads = std::mem::take(&mut textures.set)
            .into_iter()
            .flat_map(|(id, deltas)| deltas.into_iter().map(move |delta| (id, delta)));
        let egui_renderer = self.egui_renderer.as_mut().expect("made in new");
        let panel_textures = self.panel_textures.as_mut().expect("made in new");
        panel_textures.record_uploads(&ctx, cmd, slot_index, uploads, egui_renderer)?;
        panel_textures.rename(primitives);
        let upload_ms = uploading.elapsed().as_secs_f64() * 1e3;
        let marks = self.timer.as_ref().map(|t| t.marks(slot_index));
        slot.timed = marks.is_some();
        self.renderer
            .record(cmd, &self.framebuffers[image], plan, slot_index, marks)?;
        let screenshot = want_screenshot && self.screenshot_buffer.is_some();
        if screenshot && !self.screenshot_with_panel {
            self.record_screenshot_copy(cmd, image, false);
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
            .map_err(|e| Error::window("the panel's renderer failed to draw", e))?;
        // This frame may still have drawn what egui frees after it.
        let freed = std::mem::take(&mut textures.free);
        self.panel_textures
            .as_mut()
            .expect("made in new")
            .free(slot_index, freed);
        let slot = &self.slots[slot_index];
        let render_finished = self.swapchain.render_finished[image];
        // SAFETY: ends the pass begun above; the semaphores and fence are this frame's.
        unsafe { device.cmd_end_render_pass(cmd) };
        if screenshot && self.screenshot_with_panel {
            self.record_screenshot_copy(cmd, image, true);
        }
        // SAFETY: as above.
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
        self.current = (self.current + 1) % FRAMES_IN_FLIGHT;
        let shot = if screenshot {
            // SAFETY: wait for this frame only; its copy is then in the host-visible buffer.
            unsafe {
                device
                    .wait_for_fences(&[slot.in_flight], true, u64::MAX)
                    .named("vkWaitForFences")?
            };
            Some(self.read_screenshot())
        } else {
            None
        };
        Ok(FrameOutcome::Presented(Presented {
            cpu_ms,
            upload_ms,
            gpu_passes,
            plan: plan.stats,
            screenshot: shot,
        }))
    }
}
