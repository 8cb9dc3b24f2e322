//! `reflector soak`: a long run of offscreen frames of the animated scene with validation on,
//! reporting the process's resident memory and the allocator's every `--every` frames, so that a
//! leak shows as growth after the warm-up. Any validation error (a leak report at device
//! destruction included) fails the run.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Result};
use clap::Args;

use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::context::Validation;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};

use super::args::FrameArgs;

#[derive(Args)]
pub(crate) struct SoakArgs {
    /// Frames to render.
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) frames: u64,
    /// Report every this many frames.
    #[arg(long, default_value_t = 1_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) every: u64,
    /// Fail if resident or device memory grows by more than this many MiB after the first
    /// report (the warm-up).
    #[arg(long, default_value_t = 8.0, value_name = "MIB", value_parser = parse_growth)]
    pub(crate) max_growth_mib: f64,
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
}

const MIB: f64 = 1024.0 * 1024.0;

fn parse_growth(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a size in MiB of 0 or more, got {s:?}")),
    }
}

pub(crate) fn soak(args: SoakArgs) -> Result<()> {
    if args.frames < 2 * args.every {
        bail!(
            "--frames {} with --every {}: the growth check needs at least two reports",
            args.frames,
            args.every
        );
    }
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
        println!("frame  seconds  rss_mib  device_mib");
        for i in 0..args.frames {
            let time = f.time + i as f32 / 60.0;
            renderer.render_frame(&frame.frame(time, f.size))?;
            if (i + 1) % args.every == 0 || i + 1 == args.frames {
                let Some(rss) = planar_reflector::memory::resident_bytes() else {
                    bail!("the process's resident memory cannot be read: the soak checks nothing");
                };
                let rss = rss as f64 / MIB;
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
    let (resident, device) = growth(&samples);
    println!(
        "after the first report: resident {resident:+.1} MiB, device {device:+.1} MiB over {} frames; no validation error, nothing left at device destruction",
        args.frames
    );
    check_growth(resident, device, args.max_growth_mib)
}

/// The largest rise of (resident, device) memory above the first report, in MiB.
fn growth(samples: &[(f64, f64)]) -> (f64, f64) {
    let Some(&(rss0, device0)) = samples.first() else {
        return (0.0, 0.0);
    };
    samples.iter().fold((0.0, 0.0), |(r, d), &(rss, device)| {
        (f64::max(r, rss - rss0), f64::max(d, device - device0))
    })
}

/// Fails where memory kept growing after the warm-up by more than `bound` MiB.
fn check_growth(resident: f64, device: f64, bound: f64) -> Result<()> {
    for (what, grew) in [("resident", resident), ("device", device)] {
        if grew > bound {
            bail!("{what} memory grew by {grew:.1} MiB after the first report (bound {bound} MiB): a leak");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_soak_passes_and_a_leaking_one_fails() {
        let flat = [(141.9, 18.9), (142.3, 18.9), (141.8, 18.9)];
        let (r, d) = growth(&flat);
        assert!((r - 0.4).abs() < 1e-9 && d == 0.0);
        assert!(check_growth(r, d, 8.0).is_ok());
        // 2 MiB a report, over ten reports.
        let leaking: Vec<(f64, f64)> = (0..10).map(|i| (140.0 + 2.0 * i as f64, 18.9)).collect();
        let (r, d) = growth(&leaking);
        let err = check_growth(r, d, 8.0).unwrap_err().to_string();
        assert!(err.contains("resident memory grew by 18.0 MiB"), "{err}");
        let device_leak = [(140.0, 18.0), (140.0, 30.0)];
        let (r, d) = growth(&device_leak);
        assert!(check_growth(r, d, 8.0)
            .unwrap_err()
            .to_string()
            .contains("device"));
    }
}
