//! A frame planned, recorded with the copy of its target out, and submitted, for a read back
//! that waits (natively, `WgpuRenderer::render_frame`) or that comes to a callback (in a
//! browser, `render_frame_then`): one path, and the capture's timing built once.

use image::{GrayImage, RgbaImage};
use web_time::Instant;

use super::WgpuRenderer;
use crate::capture::{Capture, FrameTiming, PassTimes};
use crate::frame::FrameState;
use crate::plan::PlanStats;
use crate::Result;

impl WgpuRenderer {
    /// Plans `frame`, records it with the copy of its target out, and submits it.
    pub(super) fn submit_frame(&mut self, frame: &FrameState) -> Result<Submitted> {
        let planning = Instant::now();
        let plan = self.plan(frame)?;
        let plan_ms = planning.elapsed().as_secs_f64() * 1e3;
        let started = Instant::now();
        let mut encoder = self.device.create_command_encoder(&Default::default());
        self.record(&mut encoder, &plan, None, 0)?;
        self.targets.copy_out(&mut encoder)?;
        self.queue.submit([encoder.finish()]);
        Ok(Submitted {
            plan_ms,
            cpu_ms: started.elapsed().as_secs_f64() * 1e3,
            started,
            stats: plan.stats,
            culled: plan.culling,
        })
    }
}

/// A frame submitted by [`WgpuRenderer::submit_frame`]: what its capture's timing needs.
pub(super) struct Submitted {
    plan_ms: f64,
    cpu_ms: f64,
    /// When its recording began.
    started: Instant,
    stats: PlanStats,
    /// The GPU's culling, whose counts replace its candidates once read back.
    culled: crate::plan::Culling,
}

impl Submitted {
    /// The frame's counts with what the GPU's culling drew (read back once it has finished).
    pub(super) fn count_drawn(&mut self, renderer: &WgpuRenderer) -> Result<()> {
        if !self.culled.groups.is_empty() {
            let drawn = renderer
                .frame_data
                .read_drawn(&renderer.device, self.culled.outputs.len())?;
            let meshes = &renderer.geometry.mesh_info;
            self.stats = crate::plan::stats_drawn(self.stats, &self.culled, &drawn, meshes);
        }
        Ok(())
    }

    /// The frame read back, with its GPU times where the adapter has timestamps.
    pub(super) fn capture(
        self,
        color: RgbaImage,
        stencil: Option<GrayImage>,
        times: Option<(f64, Option<PassTimes>)>,
    ) -> Capture {
        Capture {
            color,
            stencil,
            timing: FrameTiming {
                plan_ms: self.plan_ms,
                cpu_ms: self.cpu_ms,
                frame_ms: self.started.elapsed().as_secs_f64() * 1e3,
                gpu_ms: times.map(|(total, _)| total),
                passes: times.and_then(|(_, passes)| passes),
            },
            stats: self.stats,
        }
    }
}
