//! A rendered frame as both backends return it.

use image::{GrayImage, RgbaImage};

/// One rendered frame, read back.
pub struct Capture {
    pub color: RgbaImage,
    /// The stencil after the frame (1 inside the mask), if read back.
    pub stencil: Option<GrayImage>,
    pub timing: FrameTiming,
    /// What the frame's plan drew and skipped.
    pub stats: crate::plan::PlanStats,
}

/// Where a frame's time went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTiming {
    /// CPU time to build the frame's plan (culling, instance order), in milliseconds.
    pub plan_ms: f64,
    /// CPU time to record and submit the frame's commands (writing its uniforms and instances
    /// included), in milliseconds.
    pub cpu_ms: f64,
    /// Wall time from the start of recording until the frame is read back, in milliseconds.
    pub frame_ms: f64,
    /// GPU time from the start of the first pass to the end of the last, from timestamp
    /// queries; `None` where the queue has none.
    pub gpu_ms: Option<f64>,
    /// The GPU time split at the end of the reflection (Vulkan renderer only).
    pub passes: Option<PassTimes>,
}

/// GPU milliseconds of one frame, split at the end of the reflection and of the pyramid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassTimes {
    /// Mask and reflected teapot (pass 1 in stage 4).
    pub reflection_ms: f64,
    /// The rough reflection's pyramid (0 without one).
    pub blur_ms: f64,
    /// Ground and teapot (pass 2 in stage 4).
    pub main_ms: f64,
}

impl PassTimes {
    pub fn total_ms(&self) -> f64 {
        self.reflection_ms + self.blur_ms + self.main_ms
    }
}
