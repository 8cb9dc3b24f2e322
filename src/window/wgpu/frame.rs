//! One frame of the wgpu window: read the frame slot's timestamps once its last submission has
//! finished, take the surface's next texture, apply the panel's texture changes, record the
//! plan and the panel into one encoder (with the screenshot's copy before or after the panel),
//! submit, present.

use std::time::Instant;

use super::WgpuWindow;
use crate::backend::wgpu::ImageReadback;
use crate::capture::PassTimes;
use crate::window::backend::{FrameInput, FrameOutcome, Presented};
use crate::window::FRAMES_IN_FLIGHT;
use crate::{Error, Result};

fn surface_error(what: &str) -> Error {
    Error::Unsupported(format!("wgpu: the window's surface {what}"))
}

impl WgpuWindow {
    pub(super) fn frame(&mut self, input: FrameInput<'_>) -> Result<FrameOutcome> {
        // As on Vulkan, only a resize or an out-of-date or suboptimal surface reconfigures it.
        if self.needs_recreate {
            self.recreate(input.window_size)?;
            return Ok(FrameOutcome::Recreated);
        }
        let started = Instant::now();
        let slot = self.current;
        let gpu_passes = self.read_slot_times(slot)?;
        let Some(texture) = self.acquire(input.window_size)? else {
            return Ok(FrameOutcome::Recreated);
        };
        let _scope = self.renderer.enter_validation();
        let upload_ms = self.apply_panel_uploads(input.textures);

        let view = texture.texture.create_view(&Default::default());
        let mut encoder = self
            .renderer
            .device()
            .create_command_encoder(&Default::default());
        self.renderer
            .record(&mut encoder, input.plan, Some(&view), slot)?;
        let screenshot = match input.screenshot && self.copyable {
            true => Some(ImageReadback::new(
                self.renderer.device(),
                self.extent_of(&texture),
                self.config.format,
            )?),
            false => None,
        };
        if let (Some(shot), false) = (&screenshot, self.screenshot_with_panel) {
            shot.record(&mut encoder, &texture.texture);
        }
        let panel_commands = self.record_panel(
            &mut encoder,
            &view,
            input.primitives,
            input.pixels_per_point,
        );
        if let (Some(shot), true) = (&screenshot, self.screenshot_with_panel) {
            shot.record(&mut encoder, &texture.texture);
        }
        let commands = panel_commands.into_iter().chain([encoder.finish()]);
        let submission = self.renderer.queue().submit(commands);
        self.submissions[slot] = Some(submission.clone());
        // wgpu keeps what this frame draws alive until it has finished.
        for id in std::mem::take(&mut input.textures.free) {
            self.panel.free_texture(&id);
        }
        let cpu_ms = started.elapsed().as_secs_f64() * 1e3;
        self.renderer.queue().present(texture);
        if self.inject_out_of_date > 0 && !self.inject_at_acquire {
            // As if the present had found the surface out of date (the texture was presented).
            self.inject_out_of_date -= 1;
            self.inject_at_acquire = true;
            self.needs_recreate = true;
        }
        self.current = (self.current + 1) % FRAMES_IN_FLIGHT;
        let shot = match screenshot {
            Some(shot) => Some(shot.read(self.renderer.device(), submission)?),
            None => None,
        };
        Ok(FrameOutcome::Presented(Presented {
            cpu_ms,
            upload_ms,
            gpu_passes,
            plan: input.plan.stats,
            screenshot: shot,
        }))
    }

    /// The GPU times of the slot's last frame, read once that frame has finished (its
    /// timestamp set is then free for this frame).
    fn read_slot_times(&mut self, slot: usize) -> Result<Option<PassTimes>> {
        let submission = self.submissions[slot].take();
        Ok(match (&submission, self.renderer.timed()) {
            (Some(_), true) => self
                .renderer
                .read_times(slot, submission)?
                .and_then(|(_, passes)| passes),
            _ => None,
        })
    }

    /// The panel's new and changed textures, written by the queue before this frame's
    /// submission; returns the CPU milliseconds.
    fn apply_panel_uploads(&mut self, textures: &mut egui::TexturesDelta) -> f64 {
        let uploading = Instant::now();
        for (id, deltas) in std::mem::take(&mut textures.set) {
            let (device, queue) = (self.renderer.device(), self.renderer.queue());
            for delta in &deltas {
                self.panel.update_texture(device, queue, id, delta);
            }
        }
        uploading.elapsed().as_secs_f64() * 1e3
    }

    fn extent_of(&self, texture: &wgpu::SurfaceTexture) -> (u32, u32) {
        let size = texture.texture.size();
        (size.width, size.height)
    }

    /// The surface's next texture; `None` where the surface was out of date and has been
    /// reconfigured (nothing was acquired).
    fn acquire(&mut self, size: (u32, u32)) -> Result<Option<wgpu::SurfaceTexture>> {
        if self.inject_out_of_date > 0 && self.inject_at_acquire {
            // As if the surface had been found out of date: nothing was acquired.
            self.inject_out_of_date -= 1;
            self.inject_at_acquire = false;
            self.recreate(size)?;
            return Ok(None);
        }
        let _scope = self.renderer.enter_validation();
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(texture) => Ok(Some(texture)),
            wgpu::CurrentSurfaceTexture::Suboptimal(texture) => {
                self.needs_recreate = true;
                Ok(Some(texture))
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                drop(_scope);
                self.recreate(size)?;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Timeout => Err(surface_error(
                "gave no texture in time (the presentation engine is stuck)",
            )),
            wgpu::CurrentSurfaceTexture::Occluded => {
                // Hidden: nothing to draw into until it is shown, as for a 0×0 window.
                self.needs_recreate = true;
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                Err(surface_error("raised a validation error"))
            }
        }
    }

    /// The panel drawn over the finished scene in a pass of its own; returns the command
    /// buffers egui-wgpu's paint callbacks recorded (none here), submitted before the frame's.
    fn record_panel(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        primitives: &[egui::ClippedPrimitive],
        pixels_per_point: f32,
    ) -> Vec<wgpu::CommandBuffer> {
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point,
        };
        let (device, queue) = (self.renderer.device(), self.renderer.queue());
        let commands = self
            .panel
            .update_buffers(device, queue, encoder, primitives, &screen);
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("panel"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        self.panel.render(&mut pass, primitives, &screen);
        commands
    }
}
