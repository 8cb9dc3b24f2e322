//! What the window asks of a backend: one trait that the Vulkan window
//! ([`super::vulkan::WindowGpu`]) and the wgpu window (`super::wgpu::WgpuWindow`) implement,
//! so that the same panel, keys, scripted checks and timings drive either.

use image::RgbaImage;

use super::{Backend, WindowOptions};
use crate::capture::PassTimes;
use crate::frame::FrameState;
use crate::plan::{FramePlan, PlanStats, ReflectionMethod};
use crate::scene::ClipMethod;
use crate::texture_filter::TextureFilter;
use crate::Result;

pub(super) enum FrameOutcome {
    Presented(Presented),
    /// The swapchain (surface) was out of date and was remade: nothing was presented.
    Recreated,
}

/// What a presented frame reports.
pub(super) struct Presented {
    pub(super) cpu_ms: f64,
    /// CPU time spent applying the panel's texture changes.
    pub(super) upload_ms: f64,
    pub(super) gpu_passes: Option<PassTimes>,
    pub(super) plan: PlanStats,
    pub(super) screenshot: Option<RgbaImage>,
}

/// What one frame draws: the plan, the panel over it, and whether to copy the result out.
pub(super) struct FrameInput<'a> {
    pub(super) plan: &'a FramePlan,
    /// The window's size: an out-of-date swapchain is recreated at it.
    pub(super) window_size: (u32, u32),
    /// The panel's texture changes still to apply (a frame that recreates the swapchain
    /// applies none and leaves them for the next).
    pub(super) textures: &'a mut egui::TexturesDelta,
    /// The panel's tessellated shapes.
    pub(super) primitives: &'a mut [egui::ClippedPrimitive],
    pub(super) pixels_per_point: f32,
    /// Copy the frame out (`Presented::screenshot`).
    pub(super) screenshot: bool,
}

/// The renderer's settings the panel changes; a different one rebuilds the renderer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RendererChoices {
    pub(super) msaa: u32,
    pub(super) texture_filter: TextureFilter,
    pub(super) method: ReflectionMethod,
    pub(super) reflection_scale: f32,
}

pub(super) trait WindowBackend {
    /// The backend, as the panel and the run's report name it.
    fn backend(&self) -> Backend;
    /// The size frames are drawn at: the swapchain's (the surface's), which the surface may
    /// clamp away from the window's.
    fn extent(&self) -> (u32, u32);
    /// The MSAA sample counts the panel offers.
    fn sample_counts(&self) -> Vec<u32>;
    /// Anisotropic filtering is available (the panel offers it).
    fn anisotropy(&self) -> bool;
    /// The largest texture side, for egui's font atlas.
    fn max_texture_side(&self) -> usize;
    /// The clip method stage 4 uses for `frame` on this backend.
    fn clip_method(&self, frame: &FrameState) -> Option<ClipMethod>;
    fn choices(&self) -> RendererChoices;
    /// A renderer for `choices`, after the frames in flight have finished.
    fn rebuild_renderer(&mut self, options: &WindowOptions, choices: RendererChoices)
        -> Result<()>;
    /// The checked plan of `frame` at the current extent, by the renderer that records it.
    fn plan(&self, frame: &FrameState) -> Result<FramePlan>;
    /// A plan that only clears (the frame the plan refused).
    fn cleared_plan(&self, frame: &FrameState) -> FramePlan;
    /// Draws the frame's plan and panel into the next image and presents it, recreating an
    /// out-of-date swapchain first.
    fn frame(&mut self, input: FrameInput<'_>) -> Result<FrameOutcome>;
    /// The window was resized: the next frame recreates the swapchain.
    fn resized(&mut self);
    /// GPU memory the backend's allocator holds.
    fn allocated_bytes(&self) -> Option<u64>;
    /// Frames report their GPU times.
    fn timed(&self) -> bool;
    /// Destroys the GPU state (after the frames in flight) and returns every validation error
    /// of the run, its teardown's included.
    fn finish(self: Box<Self>) -> Vec<String>;
}
