//! What a window run reports for scripted checks (its frames, the view it ended at, the upload
//! probe), and the bookkeeping of each presented frame that feeds it and the panel.

use std::path::PathBuf;
use std::time::Instant;

use super::backend::Presented;
use super::{controls, probe_texture, App, Backend};
use crate::scene::Stage;
use crate::Result;

/// What a run did, for scripted checks.
#[derive(Debug, Default)]
pub struct WindowReport {
    pub frames: u64,
    pub swapchain_recreations: u64,
    pub resize_events: u64,
    pub validation_errors: Vec<String>,
    pub screenshot: Option<PathBuf>,
    /// With `upload_probe_every`: each presented frame's duration (from the start of its
    /// drawing to its present) in milliseconds, split by whether it uploaded a panel texture.
    pub upload_probe: Option<UploadProbe>,
    /// The view when the run ended: what the inputs left it at.
    pub view: Option<ViewReport>,
}

/// The state the window's inputs change, as it was at the end of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewReport {
    /// The backend that drew the frames.
    pub backend: Backend,
    pub stage: Stage,
    pub orbit: controls::Orbit,
    pub panel_visible: bool,
    pub jumping: bool,
    /// The swapchain's extent, which follows the window's size.
    pub extent: (u32, u32),
    /// The selected mirror (from 1, as the panel numbers them), its centre and the depth.
    pub mirror: usize,
    pub mirror_centre: glam::DVec3,
    pub depth: u32,
    /// The plan refused the last frame's choices (it was only cleared, the panel says why).
    pub refused: bool,
}

impl std::fmt::Display for ViewReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "view: stage {}, yaw {:.6}, pitch {:.6}, distance {:.6}, panel {}, jump {}, swapchain {}x{}, mirror {}, centre {:.4} {:.4} {:.4}, depth {}, refused {}, backend {}",
            self.stage as u32,
            self.orbit.yaw,
            self.orbit.pitch,
            self.orbit.distance,
            if self.panel_visible { "shown" } else { "hidden" },
            if self.jumping { "on" } else { "off" },
            self.extent.0,
            self.extent.1,
            self.mirror,
            self.mirror_centre.x,
            self.mirror_centre.y,
            self.mirror_centre.z,
            self.depth,
            if self.refused { "yes" } else { "no" },
            self.backend.name(),
        )
    }
}

#[derive(Debug, Default)]
pub struct UploadProbe {
    pub with_upload_ms: Vec<f64>,
    pub without_upload_ms: Vec<f64>,
    /// Of the frames with an upload: the CPU time the upload step took.
    pub upload_step_ms: Vec<f64>,
}

/// What [`App::presented`] needs of the frame beyond its report.
pub(super) struct FrameFacts {
    pub(super) dt: f32,
    /// When the frame's drawing began.
    pub(super) started: Instant,
    /// It applied panel texture changes.
    pub(super) uploads: bool,
    pub(super) timed: bool,
    /// The device memory allocated, where this frame prints it (`--memory-every`).
    pub(super) device_bytes: Option<u64>,
}

impl App {
    /// The bookkeeping of a presented frame: the memory line, the panel's statistics, the
    /// upload probe and the screenshot's file.
    pub(super) fn presented(&mut self, presented: Presented, frame: FrameFacts) -> Result<()> {
        let Presented {
            cpu_ms,
            upload_ms,
            gpu_passes,
            plan,
            screenshot,
        } = presented;
        self.report.frames += 1;
        if let Some(every) = self.options.memory_every {
            if self.report.frames % every == 0 {
                let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
                println!(
                    "frame {}: resident {:.1} MiB, device {:.1} MiB, {} swapchain recreations",
                    self.report.frames,
                    mib(crate::memory::resident_bytes().unwrap_or(0)),
                    mib(frame.device_bytes.unwrap_or(0)),
                    self.report.swapchain_recreations
                );
            }
        }
        self.hud.plan = plan;
        self.hud.record(frame.dt, cpu_ms, gpu_passes, frame.timed);
        if self.options.upload_probe_every.is_some() {
            let probe = self
                .report
                .upload_probe
                .get_or_insert_with(Default::default);
            let took = frame.started.elapsed().as_secs_f64() * 1e3;
            match frame.uploads {
                true => {
                    probe.with_upload_ms.push(took);
                    probe.upload_step_ms.push(upload_ms);
                }
                false => probe.without_upload_ms.push(took),
            }
        }
        // The next frame's probe texture, made outside any measured frame.
        let frames = self.report.frames;
        if let Some(every) = self.options.upload_probe_every {
            if frames % every == 0 {
                self.probe_texture = Some(probe_texture(&self.egui_ctx, frames));
            }
        }
        if let Some(image) = screenshot {
            let path = if self.state.screenshot_requested {
                PathBuf::from(format!("screenshot-{}.png", self.report.frames))
            } else {
                self.options
                    .screenshot
                    .clone()
                    .unwrap_or_else(|| PathBuf::from("screenshot.png"))
            };
            self.state.screenshot_requested = false;
            crate::output::write_png(&path, &image)?;
            log::info!("saved {}", path.display());
            self.report.screenshot = Some(path);
        }
        Ok(())
    }
}
