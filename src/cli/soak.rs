//! `reflector soak`: a long run of offscreen frames of the animated scene with validation on,
//! reporting the process's resident memory and the allocator's every `--every` frames, so that a
//! leak shows as growth after the warm-up. Any validation error (a leak report at device
//! destruction included) fails the run.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Result};
use clap::Args;

use planar_reflector::frame::FrameState;
use planar_reflector::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::vk::context::Validation;
use planar_reflector::vk::{Context, ContextOptions};

use super::args::FrameArgs;

#[derive(Args)]
pub(crate) struct SoakArgs {
    /// Frames to render.
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) frames: u64,
    /// Report every this many frames.
    #[arg(long, default_value_t = 1_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) every: u64,
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
}

const MIB: f64 = 1024.0 * 1024.0;

pub(crate) fn soak(args: SoakArgs) -> Result<()> {
    let f = &args.frame;
    let frame = f.load()?;
    let (width, height) = f.size;
    let ctx = Arc::new(Context::new(&ContextOptions {
        validation: Validation::Required,
        gpu: f.device.gpu.clone(),
        ..ContextOptions::default()
    })?);
    let log = ctx.validation_log();
    let started = Instant::now();
    let mut samples = Vec::new();
    {
        let settings = OffscreenSettings {
            width,
            height,
            samples: f.msaa,
            depth_format: None,
            stencil_readback: false,
            render: frame.render,
        };
        let mut renderer = OffscreenRenderer::new(ctx.clone(), settings, &frame.assets)?;
        let aspect = width as f32 / height as f32;
        println!("frame  seconds  rss_mib  device_mib");
        for i in 0..args.frames {
            let time = f.time + i as f32 / 60.0;
            let mut state = FrameState::new(&frame.scene, frame.stage, time, aspect)
                .with_clip(frame.clip)
                .with_depth(frame.depth);
            if let Some(lod) = &frame.lod {
                lod.apply(&mut state, height);
            }
            renderer.render_frame(&state)?;
            if (i + 1) % args.every == 0 || i + 1 == args.frames {
                let rss = planar_reflector::memory::resident_bytes().unwrap_or(0) as f64 / MIB;
                let device = ctx.allocated_bytes() as f64 / MIB;
                println!(
                    "{:>5}  {:>7.1}  {rss:>7.1}  {device:>10.1}",
                    i + 1,
                    started.elapsed().as_secs_f64()
                );
                samples.push((rss, device));
            }
            if let Some(first) = log.errors().first() {
                bail!("validation error at frame {}: {first}", i + 1);
            }
        }
    }
    drop(ctx);
    if let Some(first) = log.errors().first() {
        bail!("validation error at device destruction: {first}");
    }
    // Growth after the first report (the warm-up): resident memory and device memory.
    if let (Some(first), Some(last)) = (samples.first(), samples.last()) {
        println!(
            "after the first report: resident {:+.1} MiB, device {:+.1} MiB over {} frames; no validation error, nothing left at device destruction",
            last.0 - first.0,
            last.1 - first.1,
            args.frames
        );
    }
    Ok(())
}
