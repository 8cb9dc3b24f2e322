//! `reflector bench`: speed against error. Every setting that trades one for the other (backend,
//! MSAA, the teapot's tessellation, depth format, clip method, resolution) is timed over the
//! animated scene and its default frame compared with the ray-traced reference of the same size;
//! the report draws time against mean FLIP with the Pareto front of each resolution.
//!
//! The sweep is a grid over backend × resolution × MSAA × level at the default depth format and
//! clip method, plus every depth format and clip method at the default MSAA, level and
//! resolution: depth and clipping change the image only where depth precision or the clip plane
//! does, so crossing them with the whole grid would multiply the run time for settings the grid
//! already tells apart.
//!
//! Resolution is the user's output size rather than a quality knob, and FLIP of an image is
//! against the reference at its own size: so each resolution has its own front.

use std::sync::Arc;

use super::measure::Timing;
use super::report::{progress_bar, Cell, Plot, Table};
use super::setting::Hundredths;
use super::setting::{Backend, Level, Setting};
pub use super::sweep_options::SweepOptions;
use super::sweep_plot::{self, PlotPoint};
pub use super::sweep_row::{measure_row, References};
use crate::accuracy::ErrorFigures;
use crate::backend::vulkan::vk::{Context, ContextOptions, DepthFormat};
use crate::frame_spec::FrameSpec;
use crate::plan::ReflectionMethod;
use crate::scene::ClipMethod;
use crate::texture_filter::TextureFilter;
use crate::Result;

/// The texture method's reflection scales the sweep measures, in hundredths.
const REFLECTION_SCALES: [u32; 3] = [100, 50, 25];
/// The roughnesses the sweep measures (the texture method at scale 1), in hundredths; 0 is the
/// texture method's sharp setting among the scales.
const ROUGHNESSES: [u32; 3] = [25, 50, 100];

/// The tessellation levels swept (the committed asset is 10).
pub const LEVELS: [u32; 6] = [2, 4, 6, 10, 16, 32];
pub const RESOLUTIONS: [(u32, u32); 3] = [(430, 270), (860, 540), (1720, 1080)];
const QUICK_LEVELS: [u32; 2] = [4, 10];
/// `--lod auto`'s budgets swept, in hundredths of a pixel.
pub const AUTO_BUDGETS: [u32; 4] = [25, 50, 100, 200];
const QUICK_RESOLUTION: (u32, u32) = (430, 270);

/// The settings of a sweep on a device with these sample counts, clip-distance support and
/// depth formats.
pub fn settings(
    quick: bool,
    sample_counts: &[u32],
    clip_distance: bool,
    depth_formats: &[DepthFormat],
) -> Vec<Setting> {
    let default_budget = [Level::AUTO_BUDGET];
    let (resolutions, levels, auto_budgets): (&[(u32, u32)], &[u32], &[u32]) = if quick {
        (&[QUICK_RESOLUTION], &QUICK_LEVELS, &default_budget)
    } else {
        (&RESOLUTIONS, &LEVELS, &AUTO_BUDGETS)
    };
    let mut settings = grid(
        sample_counts,
        depth_formats,
        resolutions,
        levels,
        auto_budgets,
    );
    let base = base_setting(quick, sample_counts, depth_formats);
    settings.extend(depth_and_clip_settings(base, clip_distance, depth_formats));
    settings.extend(texture_settings(base));
    unique_supported(settings, depth_formats)
}

/// Backend × resolution × MSAA × level (fixed levels, then the auto budgets), at the device's
/// default depth format and the default clip method.
fn grid(
    sample_counts: &[u32],
    depth_formats: &[DepthFormat],
    resolutions: &[(u32, u32)],
    levels: &[u32],
    auto_budgets: &[u32],
) -> Vec<Setting> {
    let mut settings = Vec::new();
    for backend in Backend::ALL {
        // wgpu offers 1 and 4 samples everywhere, other counts only through adapter features.
        let counts: Vec<u32> = sample_counts
            .iter()
            .copied()
            .filter(|&s| backend == Backend::Vulkan || s == 1 || s == 4)
            .collect();
        for &(width, height) in resolutions {
            for &samples in &counts {
                let fixed = levels.iter().map(|&l| Level::Fixed(l));
                for level in fixed.chain(auto_budgets.iter().map(|&b| Level::Auto {
                    budget_centipixels: b,
                })) {
                    settings.push(Setting {
                        backend,
                        samples,
                        level,
                        // The device's default: D24S8 where it has it.
                        depth_format: depth_formats
                            .first()
                            .copied()
                            .filter(|_| backend == Backend::Vulkan),
                        width,
                        height,
                        ..Setting::DEFAULT
                    });
                }
            }
        }
    }
    settings
}

/// The default setting the axes outside the grid vary from: the default (or quick) size, the
/// device's default depth format, and 4 samples where the device has them, else its most.
fn base_setting(quick: bool, sample_counts: &[u32], depth_formats: &[DepthFormat]) -> Setting {
    let (width, height) = if quick {
        QUICK_RESOLUTION
    } else {
        (Setting::DEFAULT.width, Setting::DEFAULT.height)
    };
    Setting {
        width,
        height,
        depth_format: depth_formats.first().copied(),
        samples: if sample_counts.contains(&4) {
            4
        } else {
            sample_counts.iter().copied().max().unwrap_or(1)
        },
        ..Setting::DEFAULT
    }
}

/// Every depth format with every clip method the device has, at `base`, and wgpu's one.
fn depth_and_clip_settings(
    base: Setting,
    clip_distance: bool,
    depth_formats: &[DepthFormat],
) -> Vec<Setting> {
    let mut settings = Vec::new();
    let mut clips = vec![ClipMethod::Oblique, ClipMethod::Discard];
    if clip_distance {
        clips.insert(1, ClipMethod::ClipDistance);
    }
    for &format in depth_formats {
        for &clip in &clips {
            settings.push(Setting {
                depth_format: Some(format),
                clip,
                ..base
            });
        }
    }
    // wgpu has no clip distances (WebGPU core) and one depth format.
    settings.push(Setting {
        backend: Backend::Wgpu,
        depth_format: None,
        clip: ClipMethod::Discard,
        ..base
    });
    settings
}

/// Per backend at `base`: each texture filter, the texture method at each scale, and at each
/// roughness.
fn texture_settings(base: Setting) -> Vec<Setting> {
    let mut settings = Vec::new();
    // The texture filters and the texture method at its scales, at the default, in both
    // backends: the ground's error is mostly the texture's, which no other axis changes, and the
    // method's scale trades the reflection's sharpness for its cost.
    for backend in Backend::ALL {
        let at_base = Setting {
            backend,
            depth_format: base.depth_format.filter(|_| backend == Backend::Vulkan),
            ..base
        };
        for texture_filter in TextureFilter::ALL {
            settings.push(Setting {
                texture_filter,
                ..at_base
            });
        }
        for scale in REFLECTION_SCALES {
            settings.push(Setting {
                method: ReflectionMethod::Texture,
                reflection_scale: Hundredths(scale),
                ..at_base
            });
        }
        // Against the reference's traced lobe of the same roughness.
        for roughness in ROUGHNESSES {
            settings.push(Setting {
                method: ReflectionMethod::Texture,
                roughness: Hundredths(roughness),
                ..at_base
            });
        }
    }
    settings
}

/// `settings` without repeats and without a depth format the device lacks, in order.
fn unique_supported(settings: Vec<Setting>, depth_formats: &[DepthFormat]) -> Vec<Setting> {
    // The grid already holds the defaults; keep every setting once, in order.
    let mut unique = Vec::new();
    for s in settings {
        let format_supported = s.depth_format.is_none_or(|f| depth_formats.contains(&f));
        if !unique.contains(&s) && format_supported {
            unique.push(s);
        }
    }
    unique
}

#[derive(Clone, Debug)]
pub struct SweepRow {
    pub setting: Setting,
    pub timing: Timing,
    pub error: ErrorFigures,
}

impl SweepRow {
    /// The time the front is drawn on: the GPU's, or the frame's wall time where the queue has
    /// no timestamps.
    pub fn time_ms(&self) -> f64 {
        self.timing.gpu_ms.map_or(self.timing.frame_ms, |g| g.p50)
    }
}

pub struct SweepRun {
    pub rows: Vec<SweepRow>,
    pub device: String,
    pub options: SweepOptions,
    /// Per resolution, the seconds the reference took to trace.
    pub reference_seconds: Vec<((u32, u32), f64)>,
    pub reference_triangles: usize,
}

/// Runs the sweep over `base`'s scene; `on_row` sees the rows so far after each setting.
pub fn run(
    options: &SweepOptions,
    base: &FrameSpec,
    mut on_row: impl FnMut(&[SweepRow]),
) -> Result<SweepRun> {
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        options.gpu.clone(),
        options.validation,
    ))?);
    let log = ctx.validation_log();
    let validation = ctx.validation_enabled();
    let depth_formats: Vec<DepthFormat> = [DepthFormat::D24S8, DepthFormat::D32S8]
        .into_iter()
        .filter(|&f| ctx.choose_depth_format(Some(f), false).is_ok())
        .collect();
    let mut settings = settings(
        options.quick,
        &ctx.supported_sample_counts(),
        ctx.shader_clip_distance,
        &depth_formats,
    );
    if let Some((width, height)) = options.size {
        let mut sized: Vec<Setting> = Vec::new();
        for setting in settings {
            let setting = Setting {
                width,
                height,
                ..setting
            };
            if !sized.contains(&setting) {
                sized.push(setting);
            }
        }
        settings = sized;
    }
    let mut references = References::new(base, options.reference_level)?;
    let bar = progress_bar(settings.len() as u64, "settings");
    let mut rows = Vec::new();
    for setting in settings {
        let size = (setting.width, setting.height);
        bar.set_message(format!("{} {}x{}", setting.label(), size.0, size.1));
        let measured = measure_row(&ctx, validation, options, base, &setting, &mut references)?;
        let (timing, error) = (measured.timing, measured.error);
        rows.push(SweepRow {
            setting,
            timing,
            error,
        });
        on_row(&rows);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let device = ctx.gpu.name.clone();
    super::measure::finish_device(ctx, &log)?;
    Ok(SweepRun {
        rows,
        device,
        options: options.clone(),
        reference_seconds: references.seconds,
        reference_triangles: references.scene.triangle_count(),
    })
}

/// The points of a run's rows.
pub fn points(rows: &[SweepRow]) -> Vec<PlotPoint> {
    rows.iter()
        .map(|r| PlotPoint {
            size: (r.setting.width, r.setting.height),
            time_ms: r.time_ms(),
            flip_mean: r.error.flip_mean as f64,
            label: r.setting.label(),
        })
        .collect()
}

/// Per resolution (in the order met), the indices of the rows on its front.
pub fn fronts(rows: &[SweepRow]) -> Vec<((u32, u32), Vec<usize>)> {
    sweep_plot::fronts(&points(rows))
}

/// The sweep table's columns, those the issue names first.
const COLUMNS: [&str; 29] = [
    "backend",
    "msaa",
    "level",
    "depth_format",
    "clip",
    "texture_filter",
    "method",
    "roughness",
    "width",
    "height",
    "gpu_ms_p50",
    "cpu_ms_p50",
    "flip_mean",
    "flip_p99",
    "psnr",
    "class_mismatch_pct",
    "flip_object",
    "flip_reflection",
    "flip_ground",
    "flip_background",
    "over_half_pct",
    "gpu_ms_p5",
    "gpu_ms_p95",
    "cpu_ms_p5",
    "cpu_ms_p95",
    "frame_ms_p50",
    "triangles",
    "device_memory_mib",
    "pareto",
];

/// One row per setting, with the columns the issue names first.
pub fn table(rows: &[SweepRow]) -> Table {
    let on_front: Vec<usize> = fronts(rows).into_iter().flat_map(|(_, f)| f).collect();
    let mut table = Table::new(&COLUMNS);
    for (i, r) in rows.iter().enumerate() {
        table.push(row_cells(r, on_front.contains(&i)));
    }
    table
}

/// A row's cells in `COLUMNS`' order; a figure the run has none of (no timestamps, no pixels
/// of a class, an infinite PSNR) is missing.
fn row_cells(r: &SweepRow, on_front: bool) -> Vec<Cell> {
    let float = |value: f64, digits: usize| Cell::Float { value, digits };
    let gpu = |r: &SweepRow, f: fn(&crate::bench::stats::Percentiles) -> f64| {
        r.timing
            .gpu_ms
            .as_ref()
            .map_or(Cell::Missing, |g| float(f(g), 3))
    };
    let by_class = |v: f32| {
        if v.is_finite() {
            float(v as f64, 4)
        } else {
            Cell::Missing
        }
    };
    let s = &r.setting;
    let stats = &r.timing.stats;
    vec![
        Cell::Text(s.backend.name().into()),
        Cell::Int(s.samples as i64),
        match s.level {
            Level::Fixed(level) => Cell::Int(level as i64),
            Level::Auto { budget_centipixels } => {
                Cell::Text(format!("auto:{}", budget_centipixels as f64 / 100.0))
            }
        },
        Cell::Text(s.depth_format_name().into()),
        Cell::Text(s.clip_name().into()),
        Cell::Text(s.texture_filter.name().into()),
        Cell::Text(match s.method {
            ReflectionMethod::Stencil => "stencil".into(),
            ReflectionMethod::Texture => format!("texture {}", s.reflection_scale.value()),
        }),
        float(s.roughness.value() as f64, 2),
        Cell::Int(s.width as i64),
        Cell::Int(s.height as i64),
        gpu(r, |g| g.p50),
        float(r.timing.cpu_ms.p50, 3),
        float(r.error.flip_mean as f64, 4),
        float(r.error.flip_p99 as f64, 4),
        if r.error.psnr_db.is_finite() {
            float(r.error.psnr_db, 2)
        } else {
            Cell::Missing
        },
        float(100.0 * r.error.class_mismatch, 3),
        by_class(r.error.flip_by_class[0]),
        by_class(r.error.flip_by_class[1]),
        by_class(r.error.flip_by_class[2]),
        by_class(r.error.flip_by_class[3]),
        float(100.0 * r.error.share_over_half, 3),
        gpu(r, |g| g.p5),
        gpu(r, |g| g.p95),
        float(r.timing.cpu_ms.p5, 3),
        float(r.timing.cpu_ms.p95, 3),
        float(r.timing.frame_ms, 3),
        Cell::Int((stats.main.triangles + stats.reflection.triangles) as i64),
        r.timing
            .memory_bytes
            .map_or(Cell::Missing, |b| float(b as f64 / (1024.0 * 1024.0), 1)),
        Cell::Text(if on_front { "yes" } else { "" }.into()),
    ]
}

/// Time against mean FLIP: every setting, and each resolution's front drawn and labelled.
pub fn plot(run: &SweepRun) -> Plot {
    let timestamps = run.rows.iter().all(|r| r.timing.gpu_ms.is_some());
    sweep_plot::plot(&points(&run.rows), &run.device, timestamps)
}

/// The Markdown report: how it was measured, every setting, and each front.
pub fn markdown(run: &SweepRun, command: &str) -> String {
    use std::fmt::Write as _;
    let o = &run.options;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# `reflector bench` on {}\n\n`{command}`: stage 4, {} timed frames after {} warm-up frames per setting (medians and 5th/95th percentiles); error of the frame at t = {} against the reference ({} spp, seed {}, teapot level {}, {} triangles; traced in {}).\n",
        run.device,
        o.frames,
        o.warmup,
        o.time,
        o.reference.spp,
        o.reference.seed,
        o.reference_level,
        run.reference_triangles,
        run.reference_seconds
            .iter()
            .map(|((w, h), s)| format!("{s:.1} s at {w}x{h}"))
            .collect::<Vec<_>>()
            .join(", "),
    );
    let _ = writeln!(text, "{}", table(&run.rows).to_markdown());
    for (size, front) in fronts(&run.rows) {
        let _ = writeln!(
            text,
            "\nPareto front at {}x{} (time, mean FLIP):\n",
            size.0, size.1
        );
        for i in front {
            let r = &run.rows[i];
            let _ = writeln!(
                text,
                "- {}: {:.3} ms, {:.4}",
                r.setting.label(),
                r.time_ms(),
                r.error.flip_mean
            );
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column renamed or dropped here would leave `--replot` reading old CSVs only.
    #[test]
    fn the_replot_reads_columns_the_table_writes() {
        for name in sweep_plot::READ_COLUMNS {
            assert!(
                COLUMNS.contains(&name),
                "{name} is not a column of the table"
            );
        }
    }

    #[test]
    fn the_full_sweep_covers_every_axis_once() {
        let s = settings(
            false,
            &[1, 4],
            true,
            &[DepthFormat::D24S8, DepthFormat::D32S8],
        );
        // Grid: 2 backends × 3 sizes × 2 counts × (6 levels and the auto budgets); then Vulkan's
        // 2 formats × 3 clips and wgpu's discard, less the default already in the grid; then per
        // backend the two texture filters besides the default, the texture method at three
        // scales and at three roughnesses.
        assert_eq!(
            s.len(),
            2 * 3 * 2 * (6 + AUTO_BUDGETS.len()) + 6 + 1 - 1
                + 2 * (2 + REFLECTION_SCALES.len() + ROUGHNESSES.len())
        );
        for filter in TextureFilter::ALL {
            assert!(s.iter().any(|x| x.texture_filter == filter));
        }
        assert!(s
            .iter()
            .any(|x| x.method == ReflectionMethod::Texture && x.reflection_scale.0 == 25));
        assert!(s
            .iter()
            .any(|x| x.method == ReflectionMethod::Texture && x.roughness.0 == 100));
        for level in LEVELS {
            assert!(s.iter().any(|x| x.level == Level::Fixed(level)));
        }
        assert!(s.iter().any(|x| x.level == Level::AUTO));
        for size in RESOLUTIONS {
            assert!(s.iter().any(|x| (x.width, x.height) == size));
        }
        assert!(s.iter().any(|x| x.clip == ClipMethod::ClipDistance));
        assert!(s.iter().any(|x| x.depth_format == Some(DepthFormat::D32S8)));
        assert!(s.contains(&Setting::DEFAULT));
        for (i, a) in s.iter().enumerate() {
            assert!(!s[i + 1..].contains(a), "{a:?} twice");
        }
        // Nothing the device lacks.
        let s = settings(false, &[1], false, &[DepthFormat::D32S8]);
        assert!(s.iter().all(|x| x.samples == 1
            && x.clip != ClipMethod::ClipDistance
            && x.depth_format != Some(DepthFormat::D24S8)));
        // wgpu never gets a sample count outside 1 and 4.
        let s = settings(true, &[1, 2, 4, 8], true, &[DepthFormat::D24S8]);
        assert!(s
            .iter()
            .any(|x| x.backend == Backend::Vulkan && x.samples == 8));
        assert!(!s
            .iter()
            .any(|x| x.backend == Backend::Wgpu && (x.samples == 2 || x.samples == 8)));
    }
}
