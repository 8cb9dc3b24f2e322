//! Measuring one setting: its frame times over the animated scene, and its error against the
//! reference at one frame (the image and each pixel's class coverage, read from two renders of
//! the class scene, see `accuracy`).

use std::sync::Arc;

use image::RgbaImage;

use super::setting::{AnyRenderer, Setting};
use super::stats::{median, percentiles, Percentiles};
use crate::accuracy::{self, Coverage, ErrorFigures};
use crate::backend::vulkan::vk::Context;
use crate::frame_spec::FrameSpec;
use crate::plan::PlanStats;
use crate::reference::ReferenceImage;
use crate::{Error, Result};

/// Ends a benchmark's device: drops the context (its last reports come at destruction) and fails
/// on the first validation error logged.
pub fn finish_device(
    ctx: Arc<Context>,
    log: &crate::backend::vulkan::vk::validation::ValidationLog,
) -> Result<()> {
    drop(ctx);
    match log.errors().first() {
        Some(first) => Err(Error::Unsupported(format!(
            "Vulkan validation reported an error: {first}"
        ))),
        None => Ok(()),
    }
}

/// A frame's time in the animation: 60 frames a second from t = `start`.
pub fn frame_time(start: f32, i: usize) -> f32 {
    start + i as f32 / 60.0
}

/// Frame times of one setting, in milliseconds.
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    /// From timestamp queries; `None` where the queue has none.
    pub gpu_ms: Option<Percentiles>,
    /// Recording and submitting the frame (uniforms and instances written).
    pub cpu_ms: Percentiles,
    /// Until the frame is read back.
    pub frame_ms: f64,
    pub memory_bytes: Option<u64>,
    pub stats: PlanStats,
}

/// Times `frames` frames of `spec`'s animated scene from t = `start`, after `warmup` untimed
/// ones, each the frame `render` draws at its time.
pub fn time_frames(
    ctx: &Context,
    renderer: &mut AnyRenderer,
    spec: &FrameSpec,
    start: f32,
    warmup: usize,
    frames: usize,
) -> Result<Timing> {
    if frames == 0 {
        return Err(Error::InvalidArgument(
            "at least one frame must be timed".into(),
        ));
    }
    let (mut gpu, mut cpu, mut wall) = (Vec::new(), Vec::new(), Vec::new());
    let mut stats = PlanStats::default();
    for i in 0..warmup + frames {
        let frame = spec.frame(frame_time(start, i), renderer.size());
        let capture = renderer.render(&frame)?;
        if i >= warmup {
            gpu.extend(capture.timing.gpu_ms);
            cpu.push(capture.timing.cpu_ms);
            wall.push(capture.timing.frame_ms);
            stats = capture.stats;
        }
    }
    let invalid = || Error::Unsupported("a frame time was not a finite number".into());
    Ok(Timing {
        gpu_ms: if gpu.len() == frames {
            Some(percentiles(&gpu).ok_or_else(invalid)?)
        } else {
            None
        },
        cpu_ms: percentiles(&cpu).ok_or_else(invalid)?,
        frame_ms: median(&wall).ok_or_else(invalid)?,
        memory_bytes: renderer.memory_bytes(ctx),
        stats,
    })
}

/// One frame of a setting and its coverage by class.
pub struct Rendered {
    pub image: RgbaImage,
    pub coverage: Vec<Coverage>,
}

/// Renders `spec`'s frame at `time` with `renderer`, and the class scene with and without the
/// reflection with a second renderer of the same setting (its texture differs).
pub fn render_with_coverage(
    ctx: &Arc<Context>,
    validation: bool,
    renderer: &mut AnyRenderer,
    setting: &Setting,
    spec: &FrameSpec,
    time: f32,
) -> Result<Rendered> {
    let size = renderer.size();
    let image = renderer.render(&spec.frame(time, size))?.color;
    let classes = spec.with_scene(
        accuracy::class_scene(&spec.scene),
        accuracy::class_assets(&spec.assets),
    );
    let mut class_renderer = AnyRenderer::new(ctx, validation, setting, &classes)?;
    let frame = classes.frame(time, size);
    let with = class_renderer.render(&frame)?.color;
    let without = class_renderer.render(&frame.without_reflection())?.color;
    class_renderer.finish()?;
    Ok(Rendered {
        image,
        coverage: accuracy::coverage_from_class_renders(&with, &without),
    })
}

/// What one setting measured: its frame times, its frame and that frame's error.
pub struct Measured {
    pub timing: Timing,
    pub rendered: Rendered,
    pub error: ErrorFigures,
}

/// How many frames to time, and from when.
#[derive(Clone, Copy, Debug)]
pub struct Frames {
    /// The animation's start, and the frame whose error is measured.
    pub time: f32,
    pub warmup: usize,
    pub timed: usize,
}

/// The whole measurement of `spec`'s frames by a renderer of `setting` (its backend, samples,
/// depth format and size): times over the animation, then the frame at `frames.time` against
/// `reference`. The one path the sweep and `compare --against reference` share; what is drawn
/// is `spec.frame`, as `render` draws it.
pub fn measure_setting(
    ctx: &Arc<Context>,
    validation: bool,
    setting: &Setting,
    spec: &FrameSpec,
    reference: &ReferenceImage,
    frames: Frames,
) -> Result<Measured> {
    let mut renderer = AnyRenderer::new(ctx, validation, setting, spec)?;
    let timing = time_frames(
        ctx,
        &mut renderer,
        spec,
        frames.time,
        frames.warmup,
        frames.timed,
    )?;
    let rendered =
        render_with_coverage(ctx, validation, &mut renderer, setting, spec, frames.time)?;
    renderer.finish()?;
    let error = error_against(reference, &rendered);
    Ok(Measured {
        timing,
        rendered,
        error,
    })
}

/// A rendered frame's error against the reference's.
pub fn error_against(reference: &ReferenceImage, rendered: &Rendered) -> ErrorFigures {
    accuracy::error_figures(
        &reference.image,
        &reference.coverage,
        &rendered.image,
        &rendered.coverage,
    )
}
