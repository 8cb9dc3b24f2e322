//! `reflector compare --against reference`: both backends' error against the ray-traced
//! reference (mean and 99th-percentile FLIP, PSNR, the share of pixels of another class), with
//! their frame times.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Result};

use planar_reflector::accuracy::ErrorFigures;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::bench::measure::{self, Timing};
use planar_reflector::bench::setting::{Backend, Hundredths, Level, Setting};
use planar_reflector::image_compare::difference_image;
use planar_reflector::output::write_png;
use planar_reflector::reference::ReferenceScene;
use planar_reflector::scene::{ClipMethod, Stage};
use planar_reflector::teapot;

use super::args::CompareArgs;
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::texture_filter::TextureFilter;

struct Row {
    setting: Setting,
    error: ErrorFigures,
    timing: Timing,
}

pub(crate) fn compare(args: &CompareArgs, spec: FrameSpec) -> Result<()> {
    let f = &args.frame;
    if spec.choices.stage != Stage::Oblique {
        bail!(
            "the reference renders the finished technique, stage 4 (got --stage {})",
            spec.choices.stage.number()
        );
    }
    let (width, height) = f.size;
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        f.device.gpu.clone(),
        f.device.validation,
    ))?);
    let log = ctx.validation_log();
    let validation = ctx.validation_enabled();
    // The frame the rasterizers draw is `render`'s for these flags (`FrameSpec::frame`); the
    // reference traces the same frame's exact surfaces.
    let state = spec.frame(f.time, f.size);

    let started = Instant::now();
    let reference_scene =
        ReferenceScene::new(&spec.scene, &spec.assets, args.reference.reference_level)?;
    let reference = reference_scene.render(
        &spec.traced_frame(f.time, f.size),
        width,
        height,
        &args.reference.options(),
    )?;
    let traced_s = started.elapsed().as_secs_f64();

    let mut rows = Vec::new();
    let mut vulkan_image = None;
    for backend in Backend::ALL {
        let clip_distance = backend == Backend::Vulkan && ctx.shader_clip_distance;
        let setting = Setting {
            backend,
            samples: f.msaa,
            level: match &spec.lod {
                Some(lod) => Level::Auto {
                    budget_centipixels: (lod.budget_px * 100.0).round() as u32,
                },
                None => Level::Fixed(f.teapot_level.unwrap_or(teapot::DEFAULT_LEVEL)),
            },
            depth_format: match backend {
                Backend::Vulkan => Some(ctx.choose_depth_format(None, false)?),
                Backend::Wgpu => None,
            },
            clip: state
                .clip_method(clip_distance)
                .unwrap_or(ClipMethod::Oblique),
            texture_filter: spec
                .render
                .texture_filter
                .unwrap_or(TextureFilter::resolve(None, ctx.sampler_anisotropy)?),
            method: spec.render.method,
            reflection_scale: Hundredths::of(spec.render.reflection_scale),
            roughness: Hundredths::of(spec.scene.reflector.roughness),
            width,
            height,
        };
        let frames = measure::Frames {
            time: f.time,
            warmup: 2,
            timed: args.frames as usize,
        };
        let measured =
            measure::measure_setting(&ctx, validation, &setting, &spec, &reference, frames)?;
        let (timing, error, rendered) = (measured.timing, measured.error, measured.rendered);
        if backend == Backend::Vulkan {
            vulkan_image = Some(rendered.image);
        }
        rows.push(Row {
            setting,
            error,
            timing,
        });
    }
    let device = ctx.gpu.name.clone();
    drop(ctx);
    if let Some(first) = log.errors().first() {
        bail!("Vulkan validation reported an error: {first}");
    }
    if let (Some(path), Some(image)) = (&args.frame_out, &vulkan_image) {
        write_png(path, image)?;
    }
    if let (Some(path), Some(image)) = (&args.diff, &vulkan_image) {
        let diff = difference_image(&reference.image, image, 16);
        write_png(path, &image::DynamicImage::ImageRgb8(diff).to_rgba8())?;
    }
    let spp = args.reference.spp;
    let level = reference_scene.teapot_level();
    if args.json {
        let rows: Vec<_> = rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "backend": r.setting.backend.name(),
                    "msaa": r.setting.samples,
                    "clip": r.setting.clip_name(),
                    "depth_format": r.setting.depth_format_name(),
                    "flip_mean": r.error.flip_mean,
                    "flip_p99": r.error.flip_p99,
                    "psnr": r.error.psnr_db.is_finite().then_some(r.error.psnr_db),
                    "class_mismatch": r.error.class_mismatch,
                    "flip_by_class": r.error.flip_by_class.iter()
                        .map(|v| v.is_finite().then_some(*v)).collect::<Vec<_>>(),
                    "gpu_ms_p50": r.timing.gpu_ms.map(|g| g.p50),
                    "cpu_ms_p50": r.timing.cpu_ms.p50,
                })
            })
            .collect();
        let json = serde_json::json!({
            "device": device,
            "width": width,
            "height": height,
            "depth": spec.choices.depth,
            "reference": {
                "spp": spp,
                "seed": args.reference.seed,
                "teapot_level": level,
                "seconds": traced_s,
            },
            "rows": rows,
        });
        println!("{json}");
        return Ok(());
    }
    println!(
        "{device}, {width}x{height}, MSAA {}, t = {}; reference: {spp} spp, seed {}, teapot level {level} ({} triangles), traced in {traced_s:.1} s",
        f.msaa,
        f.time,
        args.reference.seed,
        reference_scene.triangle_count(),
    );
    println!("| backend | clip | mean FLIP | p99 FLIP | PSNR (dB) | class mismatch | mean FLIP: object / reflection / ground / background | GPU ms (p50) | CPU ms (p50) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let by_class: Vec<String> = r
            .error
            .flip_by_class
            .iter()
            .map(|v| {
                if v.is_finite() {
                    format!("{v:.4}")
                } else {
                    "n/a".into()
                }
            })
            .collect();
        println!(
            "| {} | {} | {:.4} | {:.4} | {:.2} | {:.3} % | {} | {} | {:.3} |",
            r.setting.backend.name(),
            r.setting.clip_name(),
            r.error.flip_mean,
            r.error.flip_p99,
            r.error.psnr_db,
            100.0 * r.error.class_mismatch,
            by_class.join(" / "),
            r.timing
                .gpu_ms
                .map_or("n/a".into(), |g| format!("{:.3}", g.p50)),
            r.timing.cpu_ms.p50,
        );
    }
    Ok(())
}
