//! `reflector compare --against reference`: both backends' error against the ray-traced
//! reference (mean and 99th-percentile FLIP, PSNR, the share of pixels of another class), with
//! their frame times.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Result};
use image::RgbaImage;

use planar_reflector::accuracy::ErrorFigures;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::bench::measure::{self, Timing};
use planar_reflector::bench::setting::{Backend, Hundredths, Level, Setting};
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::difference_image;
use planar_reflector::output::write_png;
use planar_reflector::reference::{ReferenceImage, ReferenceScene};
use planar_reflector::scene::{ClipMethod, Stage};
use planar_reflector::teapot;

use super::args::{CompareArgs, FrameArgs};
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::texture_filter::TextureFilter;

struct Row {
    setting: Setting,
    error: ErrorFigures,
    timing: Timing,
}

/// The traced reference: its scene (for the teapot level and triangle count the report names),
/// its image and the seconds the trace took.
struct Traced {
    scene: ReferenceScene,
    image: ReferenceImage,
    seconds: f64,
}

pub(crate) fn compare(args: &CompareArgs, spec: FrameSpec) -> Result<()> {
    let f = &args.frame;
    if spec.choices.stage != Stage::Oblique {
        bail!(
            "the reference renders the finished technique, stage 4 (got --stage {})",
            spec.choices.stage.number()
        );
    }
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        f.device.gpu.clone(),
        f.device.validation,
    ))?);
    let log = ctx.validation_log();
    // The frame the rasterizers draw is `render`'s for these flags (`FrameSpec::frame`); the
    // reference traces the same frame's exact surfaces.
    let state = spec.frame(f.time, f.size);
    let traced = trace_reference(args, &spec)?;
    let (rows, vulkan_image) = measure_backends(args, &spec, &ctx, &state, &traced.image)?;
    let device = ctx.gpu.name.clone();
    drop(ctx);
    if let Some(first) = log.errors().first() {
        bail!("Vulkan validation reported an error: {first}");
    }
    write_images(args, &traced.image, vulkan_image.as_ref())?;
    if args.json {
        println!("{}", json_report(args, &spec, &device, &traced, &rows));
        return Ok(());
    }
    print_table(args, &device, &traced, &rows);
    Ok(())
}

/// Traces the reference of the frame `render --backend reference` draws with these flags, timing
/// the trace for the report.
fn trace_reference(args: &CompareArgs, spec: &FrameSpec) -> Result<Traced> {
    let f = &args.frame;
    let (width, height) = f.size;
    let started = Instant::now();
    let scene = ReferenceScene::new(&spec.scene, &spec.assets, args.reference.reference_level)?;
    let image = scene.render(
        &spec.traced_frame(f.time, f.size),
        width,
        height,
        &args.reference.options(),
    )?;
    Ok(Traced {
        scene,
        image,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Times each backend's frame and measures its error against `reference`; returns a row per
/// backend and the Vulkan frame, which `--frame-out` and `--diff` write.
fn measure_backends(
    args: &CompareArgs,
    spec: &FrameSpec,
    ctx: &Arc<Context>,
    state: &FrameState,
    reference: &ReferenceImage,
) -> Result<(Vec<Row>, Option<RgbaImage>)> {
    let f = &args.frame;
    let validation = ctx.validation_enabled();
    let mut rows = Vec::new();
    let mut vulkan_image = None;
    for backend in Backend::ALL {
        let setting = backend_setting(f, spec, ctx, state, backend)?;
        let frames = measure::Frames {
            time: f.time,
            warmup: 2,
            timed: args.frames as usize,
        };
        let measured =
            measure::measure_setting(ctx, validation, &setting, spec, reference, frames)?;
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
    Ok((rows, vulkan_image))
}

/// The setting `backend` draws these flags' frame with: the flags' samples, level, filter and
/// method, with the device's defaults where the flags leave a choice.
fn backend_setting(
    f: &FrameArgs,
    spec: &FrameSpec,
    ctx: &Context,
    state: &FrameState,
    backend: Backend,
) -> Result<Setting> {
    let (width, height) = f.size;
    let clip_distance = backend == Backend::Vulkan && ctx.shader_clip_distance;
    Ok(Setting {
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
        indirect_first_instance: true,
        cull: spec.render.cull,
        width,
        height,
    })
}

/// Writes the Vulkan frame (`--frame-out`) and its difference from the reference ×16 (`--diff`),
/// where asked.
fn write_images(
    args: &CompareArgs,
    reference: &ReferenceImage,
    vulkan_image: Option<&RgbaImage>,
) -> Result<()> {
    if let (Some(path), Some(image)) = (&args.frame_out, vulkan_image) {
        write_png(path, image)?;
    }
    if let (Some(path), Some(image)) = (&args.diff, vulkan_image) {
        let diff = difference_image(&reference.image, image, 16);
        write_png(path, &image::DynamicImage::ImageRgb8(diff).to_rgba8())?;
    }
    Ok(())
}

/// `--json`'s object: the device, the frame, the reference's settings and a row per backend
/// (non-finite figures as null).
fn json_report(
    args: &CompareArgs,
    spec: &FrameSpec,
    device: &str,
    traced: &Traced,
    rows: &[Row],
) -> serde_json::Value {
    let (width, height) = args.frame.size;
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
    serde_json::json!({
        "device": device,
        "width": width,
        "height": height,
        "depth": spec.choices.depth,
        "reference": {
            "spp": args.reference.spp,
            "seed": args.reference.seed,
            "teapot_level": traced.scene.teapot_level(),
            "seconds": traced.seconds,
        },
        "rows": rows,
    })
}

/// The Markdown table: a line naming the frame and the reference, then a row per backend.
fn print_table(args: &CompareArgs, device: &str, traced: &Traced, rows: &[Row]) {
    let f = &args.frame;
    let (width, height) = f.size;
    let spp = args.reference.spp;
    let level = traced.scene.teapot_level();
    let traced_s = traced.seconds;
    println!(
        "{device}, {width}x{height}, MSAA {}, t = {}; reference: {spp} spp, seed {}, teapot level {level} ({} triangles), traced in {traced_s:.1} s",
        f.msaa,
        f.time,
        args.reference.seed,
        traced.scene.triangle_count(),
    );
    println!("| backend | clip | mean FLIP | p99 FLIP | PSNR (dB) | class mismatch | mean FLIP: object / reflection / ground / background | GPU ms (p50) | CPU ms (p50) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {} | {:.4} | {:.4} | {:.2} | {:.3} % | {} | {} | {:.3} |",
            r.setting.backend.name(),
            r.setting.clip_name(),
            r.error.flip_mean,
            r.error.flip_p99,
            r.error.psnr_db,
            100.0 * r.error.class_mismatch,
            flip_by_class_text(&r.error),
            r.timing
                .gpu_ms
                .map_or("n/a".into(), |g| format!("{:.3}", g.p50)),
            r.timing.cpu_ms.p50,
        );
    }
}

/// Mean FLIP per pixel class, "object / reflection / ground / background", "n/a" for a class
/// the frame has no pixels of.
fn flip_by_class_text(error: &ErrorFigures) -> String {
    let by_class: Vec<String> = error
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
    by_class.join(" / ")
}
