//! `reflector compare --against reference`: both backends' error against the ray-traced
//! reference (mean and 99th-percentile FLIP, PSNR, the share of pixels of another class), with
//! their frame times.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Result};

use planar_reflector::accuracy::ErrorFigures;
use planar_reflector::bench::measure::{self, Timing};
use planar_reflector::bench::setting::{Backend, Hundredths, Level, Setting};
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::difference_image;
use planar_reflector::output::write_png;
use planar_reflector::reference::ReferenceScene;
use planar_reflector::scene::{ClipMethod, Stage};
use planar_reflector::teapot;
use planar_reflector::vk::{Context, ContextOptions};

use super::args::{CompareArgs, Frame};
use planar_reflector::texture_filter::TextureFilter;

struct Row {
    setting: Setting,
    error: ErrorFigures,
    timing: Timing,
}

pub(crate) fn compare(args: &CompareArgs, frame: Frame) -> Result<()> {
    let f = &args.frame;
    if frame.stage != Stage::Oblique {
        bail!(
            "the reference renders the finished technique, stage 4 (got --stage {})",
            frame.stage.number()
        );
    }
    let (width, height) = f.size;
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        f.device.gpu.clone(),
        f.device.validation,
    ))?);
    let log = ctx.validation_log();
    let validation = ctx.validation_enabled();
    let aspect = width as f32 / height as f32;
    let state = FrameState::new(&frame.scene, Stage::Oblique, f.time, aspect)
        .with_clip(frame.clip)
        .with_depth(frame.depth);

    let started = Instant::now();
    let reference_scene =
        ReferenceScene::new(&frame.scene, &frame.assets, args.reference.reference_level)?;
    let reference = reference_scene.render(&state, width, height, &args.reference.options())?;
    let traced_s = started.elapsed().as_secs_f64();

    let mut rows = Vec::new();
    let mut vulkan_image = None;
    for backend in Backend::ALL {
        let clip_distance = backend == Backend::Vulkan && ctx.shader_clip_distance;
        let setting = Setting {
            backend,
            samples: f.msaa,
            level: Level::Fixed(teapot::DEFAULT_LEVEL),
            depth_format: match backend {
                Backend::Vulkan => Some(ctx.choose_depth_format(None, false)?),
                Backend::Wgpu => None,
            },
            clip: state
                .clip_method(clip_distance)
                .unwrap_or(ClipMethod::Oblique),
            texture_filter: frame
                .render
                .texture_filter
                .unwrap_or(TextureFilter::resolve(None, ctx.sampler_anisotropy)?),
            method: frame.render.method,
            reflection_scale: Hundredths::of(frame.render.reflection_scale),
            roughness: Hundredths::of(frame.scene.reflector.roughness),
            width,
            height,
        };
        let frames = measure::Frames {
            time: f.time,
            warmup: 2,
            timed: args.frames as usize,
        };
        let measured = measure::measure_setting(
            &ctx,
            validation,
            &setting,
            &frame.scene,
            &frame.assets,
            frame.lod.clone(),
            &reference,
            frames,
        )?;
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
    if let (Some(path), Some(image)) = (&args.diff, &vulkan_image) {
        let diff = difference_image(&reference.image, image, 16);
        write_png(path, &image::DynamicImage::ImageRgb8(diff).to_rgba8())?;
    }
    let spp = args.reference.spp;
    let level = reference_scene.teapot_level();
    if args.json {
        let rows: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{{\"backend\":\"{}\",\"msaa\":{},\"clip\":\"{}\",\"depth_format\":\"{}\",\"flip_mean\":{},\"flip_p99\":{},\"psnr\":{},\"class_mismatch\":{},\"gpu_ms_p50\":{},\"cpu_ms_p50\":{}}}",
                    r.setting.backend.name(),
                    r.setting.samples,
                    r.setting.clip_name(),
                    r.setting.depth_format_name(),
                    r.error.flip_mean,
                    r.error.flip_p99,
                    json_number(r.error.psnr_db),
                    r.error.class_mismatch,
                    r.timing.gpu_ms.map_or("null".into(), |g| g.p50.to_string()),
                    r.timing.cpu_ms.p50,
                )
            })
            .collect();
        println!(
            "{{\"device\":{device:?},\"width\":{width},\"height\":{height},\"reference\":{{\"spp\":{spp},\"seed\":{},\"teapot_level\":{level},\"seconds\":{traced_s}}},\"rows\":[{}]}}",
            args.reference.seed,
            rows.join(",")
        );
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

fn json_number(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        "null".into()
    }
}
