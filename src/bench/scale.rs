//! `reflector bench --scale`: what the reflection costs as the scene grows. For N teapots on a grid
//! over the mirror (`Scene::teapots`), both backends, with and without the reflection, it times
//! frames of the animated scene and records what the plan drew and skipped and the device memory
//! held, then derives the reflection's overhead, the backends' ratios and the CPU cost of one more
//! instance.
//!
//! Each frame's CPU time is split three ways: `scene_ms` evaluates the scene at the frame's time
//! (`FrameState::new`: every object's matrices in f64), `plan_ms` builds the plan (culling, the
//! instance order), and `cpu_ms`, the figure the backends are compared on, records and submits the
//! frame's commands with its uniforms and instances written. `frame_ms` runs until the frame is
//! read back; `gpu_ms` is from timestamp queries.

use std::sync::Arc;
use std::time::Instant;

use crate::assets::{self, SceneAssets};
use crate::backend::vulkan::vk::{Context, ContextOptions};
use crate::bench::report::{progress_bar, Cell, Plot, Series, Table};
use crate::bench::stats::{median, percentiles, Percentiles};
use crate::capture::Capture;
use crate::frame_spec::FrameSpec;
use crate::plan::{Cull, DrawCounts, PlanStats};
use crate::scene::{ClipMethod, Scene};
use crate::teapot;
use crate::{Error, Result};

use super::measure::frame_time;
pub use super::setting::Backend;
use super::setting::{AnyRenderer, Level, Setting};

#[derive(Clone, Debug)]
pub struct ScaleOptions {
    pub counts: Vec<usize>,
    /// Timed frames per setting, after `warmup` untimed ones.
    pub frames: usize,
    pub warmup: usize,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// The teapot's tessellation level (the committed asset is level 10).
    pub level: u32,
    pub gpu: Option<String>,
    pub validation: bool,
    /// Where the objects are culled: each a setting of its own (`--cull`).
    pub culls: Vec<Cull>,
    /// `--lod fixed` (the teapot at `level`) and `--lod auto` (at `lod_budget_px`): each a
    /// setting of its own.
    pub lods: Vec<bool>,
    /// `--lod auto`'s budget in pixels (`--lod-budget`).
    pub lod_budget_px: f64,
    /// How stage 4 clips the reflection at the mirror (`--clip`).
    pub clip: ClipMethod,
    /// wgpu's culled draws start at their commands' first instance, or at the slot each binds
    /// (`--wgpu-indirect`: the fallback of adapters without indirect-first-instance).
    pub indirect_first_instance: bool,
}

impl ScaleOptions {
    /// The full sweep: N = 1, 10, 100, 1 000, 10 000 with 200 frames each.
    pub fn full() -> ScaleOptions {
        ScaleOptions {
            counts: vec![1, 10, 100, 1_000, 10_000],
            frames: 200,
            warmup: 10,
            width: 860,
            height: 540,
            samples: 4,
            level: teapot::DEFAULT_LEVEL,
            gpu: None,
            validation: false,
            culls: vec![Cull::Cpu, Cull::Gpu],
            lods: vec![false],
            lod_budget_px: crate::lod::DEFAULT_BUDGET_PX,
            clip: ClipMethod::Oblique,
            indirect_first_instance: true,
        }
    }

    /// A couple of minutes on lavapipe: N = 1 and 100, 50 frames each.
    pub fn quick() -> ScaleOptions {
        ScaleOptions {
            counts: vec![1, 100],
            frames: 50,
            warmup: 5,
            ..ScaleOptions::full()
        }
    }
}

/// One setting's measurements (medians unless named otherwise), in milliseconds.
#[derive(Clone, Debug)]
pub struct ScaleRow {
    pub backend: Backend,
    pub teapots: usize,
    pub reflection: bool,
    pub cull: Cull,
    /// `--lod auto`.
    pub lod_auto: bool,
    pub cpu_ms: Percentiles,
    /// Scene evaluation, plan, record and submit: the frame's whole CPU cost before the GPU.
    pub cpu_total_ms: f64,
    pub plan_ms: f64,
    pub scene_ms: f64,
    pub gpu_ms: Option<f64>,
    pub gpu_reflection_ms: Option<f64>,
    pub gpu_main_ms: Option<f64>,
    pub frame_ms: f64,
    pub stats: PlanStats,
    pub memory_bytes: Option<u64>,
}

pub struct ScaleRun {
    pub rows: Vec<ScaleRow>,
    pub device: String,
    pub options: ScaleOptions,
}

/// Runs the sweep; `on_row` sees the rows so far after each setting (the command rewrites its CSV
/// then, so that an interrupted sweep keeps what it measured).
pub fn run(options: &ScaleOptions, mut on_row: impl FnMut(&[ScaleRow])) -> Result<ScaleRun> {
    if options.frames == 0 {
        return Err(Error::InvalidArgument("--frames must be at least 1".into()));
    }
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        options.gpu.clone(),
        options.validation,
    ))?);
    let log = ctx.validation_log();
    let device = ctx.gpu.name.clone();
    let assets = SceneAssets {
        meshes: vec![teapot::tessellate(options.level)],
        textures: vec![assets::load_texture(&assets::default_texture_path())?],
    };
    let variants = options.culls.len() * options.lods.len();
    let bar = progress_bar((options.counts.len() * 4 * variants) as u64, "settings");
    let mut rows = Vec::new();
    for &n in &options.counts {
        let scene = FrameSpec::new(Scene::teapots(n), assets.clone())?;
        for backend in Backend::ALL {
            for (&cull, &lod_auto) in options
                .culls
                .iter()
                .flat_map(|c| options.lods.iter().map(move |l| (c, l)))
            {
                let setting = scale_setting(options, backend, cull, lod_auto);
                let spec = setting.spec(&scene);
                let mut renderer = AnyRenderer::new(&ctx, options.validation, &setting, &spec)?;
                for reflection in [true, false] {
                    bar.set_message(format!(
                        "{} N={n} --cull {} --lod {} reflection {}",
                        backend.name(),
                        cull.name(),
                        if lod_auto { "auto" } else { "fixed" },
                        if reflection { "on" } else { "off" }
                    ));
                    let (samples, scene_ms) =
                        time_frames(options, &spec, &mut renderer, reflection)?;
                    let memory_bytes = renderer.memory_bytes(&ctx);
                    let what = Measured {
                        backend,
                        teapots: n,
                        reflection,
                        cull,
                        lod_auto,
                    };
                    rows.push(summarize(what, &samples, &scene_ms, memory_bytes));
                    on_row(&rows);
                    bar.inc(1);
                }
                renderer.finish()?;
            }
        }
    }
    bar.finish_and_clear();
    super::measure::finish_device(ctx, &log)?;
    Ok(ScaleRun {
        rows,
        device,
        options: options.clone(),
    })
}

/// The setting `backend` is measured at with `cull` and `--lod auto` or not: the options'
/// samples, level and size, the defaults elsewhere.
fn scale_setting(options: &ScaleOptions, backend: Backend, cull: Cull, lod_auto: bool) -> Setting {
    Setting {
        backend,
        samples: options.samples,
        level: match lod_auto {
            true => Level::Auto {
                budget_centipixels: (options.lod_budget_px * 100.0).round() as u32,
            },
            false => Level::Fixed(options.level),
        },
        cull,
        indirect_first_instance: options.indirect_first_instance,
        // The context's choice (D24S8 where supported); the plan's own clip choice.
        depth_format: None,
        clip: options.clip,
        texture_filter: Setting::DEFAULT.texture_filter,
        method: Setting::DEFAULT.method,
        reflection_scale: Setting::DEFAULT.reflection_scale,
        roughness: Setting::DEFAULT.roughness,
        width: options.width,
        height: options.height,
    }
}

/// Draws the warm-up and timed frames of the animated scene, with or without the reflection;
/// returns the timed frames' captures and the milliseconds each took to evaluate the scene.
fn time_frames(
    options: &ScaleOptions,
    spec: &FrameSpec,
    renderer: &mut AnyRenderer,
    reflection: bool,
) -> Result<(Vec<Capture>, Vec<f64>)> {
    let size = (options.width, options.height);
    let mut samples = Vec::with_capacity(options.frames);
    let mut scene_ms = Vec::with_capacity(options.frames);
    for i in 0..options.warmup + options.frames {
        let started = Instant::now();
        let mut frame = spec.frame(frame_time(0.5, i), size);
        if !reflection {
            frame = frame.without_reflection();
        }
        let scene_time = started.elapsed().as_secs_f64() * 1e3;
        let capture = renderer.render(&frame)?;
        if i >= options.warmup {
            samples.push(capture);
            scene_ms.push(scene_time);
        }
    }
    Ok((samples, scene_ms))
}

/// What a row measured.
struct Measured {
    backend: Backend,
    teapots: usize,
    reflection: bool,
    cull: Cull,
    lod_auto: bool,
}

fn summarize(
    what: Measured,
    captures: &[Capture],
    scene_ms: &[f64],
    memory_bytes: Option<u64>,
) -> ScaleRow {
    let of = |f: fn(&Capture) -> f64| median(&captures.iter().map(f).collect::<Vec<_>>());
    let of_optional = |f: fn(&Capture) -> Option<f64>| {
        let values: Vec<f64> = captures.iter().filter_map(f).collect();
        median(&values)
    };
    let cpu: Vec<f64> = captures.iter().map(|c| c.timing.cpu_ms).collect();
    let total: Vec<f64> = captures
        .iter()
        .zip(scene_ms)
        .map(|(c, scene)| scene + c.timing.plan_ms + c.timing.cpu_ms)
        .collect();
    ScaleRow {
        backend: what.backend,
        teapots: what.teapots,
        reflection: what.reflection,
        cull: what.cull,
        lod_auto: what.lod_auto,
        cpu_ms: percentiles(&cpu).expect("at least one frame, finite times"),
        cpu_total_ms: median(&total).unwrap_or(f64::NAN),
        plan_ms: of(|c| c.timing.plan_ms).unwrap_or(f64::NAN),
        scene_ms: median(scene_ms).unwrap_or(f64::NAN),
        gpu_ms: of_optional(|c| c.timing.gpu_ms),
        gpu_reflection_ms: of_optional(|c| c.timing.passes.map(|p| p.reflection_ms)),
        gpu_main_ms: of_optional(|c| c.timing.passes.map(|p| p.main_ms)),
        frame_ms: of(|c| c.timing.frame_ms).unwrap_or(f64::NAN),
        stats: captures.last().map(|c| c.stats).unwrap_or_default(),
        memory_bytes,
    }
}

/// One row per setting, with at least the columns the issue names.
pub fn table(rows: &[ScaleRow]) -> Table {
    let mut table = Table::new(&[
        "backend",
        "teapots",
        "reflection",
        "cull",
        "lod",
        "cpu_total_ms_p50",
        "cpu_ms_p5",
        "cpu_ms_p50",
        "cpu_ms_p95",
        "plan_ms_p50",
        "scene_ms_p50",
        "gpu_ms_p50",
        "gpu_reflection_ms_p50",
        "gpu_main_ms_p50",
        "frame_ms_p50",
        "instances_reflection",
        "skipped_reflection",
        "triangles_reflection",
        "instances_main",
        "skipped_main",
        "triangles_main",
        "device_memory_mib",
    ]);
    let ms = |v: f64| Cell::Float {
        value: v,
        digits: 3,
    };
    let optional = |v: Option<f64>| v.map_or(Cell::Missing, ms);
    for r in rows {
        let counts = |c: &DrawCounts| {
            [
                Cell::Int(c.instances as i64),
                Cell::Int(c.skipped as i64),
                Cell::Int(c.triangles as i64),
            ]
        };
        let mut row = vec![
            Cell::Text(r.backend.name().into()),
            Cell::Int(r.teapots as i64),
            Cell::Text(if r.reflection { "on" } else { "off" }.into()),
            Cell::Text(r.cull.name().into()),
            Cell::Text(if r.lod_auto { "auto" } else { "fixed" }.into()),
            ms(r.cpu_total_ms),
            ms(r.cpu_ms.p5),
            ms(r.cpu_ms.p50),
            ms(r.cpu_ms.p95),
            ms(r.plan_ms),
            ms(r.scene_ms),
            optional(r.gpu_ms),
            optional(r.gpu_reflection_ms),
            optional(r.gpu_main_ms),
            ms(r.frame_ms),
        ];
        row.extend(counts(&r.stats.reflection));
        row.extend(counts(&r.stats.main));
        row.push(r.memory_bytes.map_or(Cell::Missing, |b| Cell::Float {
            value: b as f64 / (1024.0 * 1024.0),
            digits: 1,
        }));
        table.push(row);
    }
    table
}

/// Which rows of a run belong together: one culling and level choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Variant {
    cull: Cull,
    lod_auto: bool,
}

impl Variant {
    fn of_run(run: &ScaleRun) -> Vec<Variant> {
        let o = &run.options;
        o.culls
            .iter()
            .flat_map(|&cull| {
                o.lods
                    .iter()
                    .map(move |&lod_auto| Variant { cull, lod_auto })
            })
            .collect()
    }

    fn name(&self) -> String {
        format!(
            "--cull {} --lod {}",
            self.cull.name(),
            if self.lod_auto { "auto" } else { "fixed" }
        )
    }
}

fn find(
    rows: &[ScaleRow],
    backend: Backend,
    teapots: usize,
    reflection: bool,
    variant: Variant,
) -> Option<&ScaleRow> {
    rows.iter().find(|r| {
        r.backend == backend
            && r.teapots == teapots
            && r.reflection == reflection
            && r.cull == variant.cull
            && r.lod_auto == variant.lod_auto
    })
}

/// The derived figures, per N and variant: the backends' CPU and GPU ratios, each backend's
/// reflection overhead and its CPU total's growth since the smallest N (flat: near 1).
pub fn derived(run: &ScaleRun) -> Table {
    let rows = &run.rows;
    let mut table = Table::new(&[
        "teapots",
        "cull",
        "lod",
        "cpu_total_vulkan_over_wgpu",
        "cpu_vulkan_over_wgpu",
        "gpu_vulkan_over_wgpu",
        "frame_overhead_vulkan",
        "gpu_overhead_vulkan",
        "frame_overhead_wgpu",
        "gpu_overhead_wgpu",
        "cpu_total_growth_vulkan",
        "cpu_total_growth_wgpu",
    ]);
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Cell::Float {
            value: a / b,
            digits: 2,
        },
        _ => Cell::Missing,
    };
    let smallest = run.options.counts.iter().copied().min().unwrap_or(1);
    for variant in Variant::of_run(run) {
        for &n in &run.options.counts {
            let at = |backend, reflection| find(rows, backend, n, reflection, variant);
            let (v, w) = (at(Backend::Vulkan, true), at(Backend::Wgpu, true));
            let (v_off, w_off) = (at(Backend::Vulkan, false), at(Backend::Wgpu, false));
            let first = |backend| find(rows, backend, smallest, true, variant);
            let total = |r: Option<&ScaleRow>| r.map(|r| r.cpu_total_ms);
            table.push(vec![
                Cell::Int(n as i64),
                Cell::Text(variant.cull.name().into()),
                Cell::Text(if variant.lod_auto { "auto" } else { "fixed" }.into()),
                ratio(total(v), total(w)),
                ratio(v.map(|r| r.cpu_ms.p50), w.map(|r| r.cpu_ms.p50)),
                ratio(v.and_then(|r| r.gpu_ms), w.and_then(|r| r.gpu_ms)),
                ratio(v.map(|r| r.frame_ms), v_off.map(|r| r.frame_ms)),
                ratio(v.and_then(|r| r.gpu_ms), v_off.and_then(|r| r.gpu_ms)),
                ratio(w.map(|r| r.frame_ms), w_off.map(|r| r.frame_ms)),
                ratio(w.and_then(|r| r.gpu_ms), w_off.and_then(|r| r.gpu_ms)),
                ratio(total(v), total(first(Backend::Vulkan))),
                ratio(total(w), total(first(Backend::Wgpu))),
            ]);
        }
    }
    table
}

/// CPU cost of one more instance in microseconds (slope of `f` between the smallest and largest
/// N, reflection on) of one backend and variant: `None` with fewer than two counts.
fn per_instance_us(
    run: &ScaleRun,
    (backend, variant): (Backend, Variant),
    f: fn(&ScaleRow) -> f64,
) -> Option<f64> {
    let (lo, hi) = (
        *run.options.counts.iter().min()?,
        *run.options.counts.iter().max()?,
    );
    if hi == lo {
        return None;
    }
    let a = find(&run.rows, backend, lo, true, variant)?;
    let b = find(&run.rows, backend, hi, true, variant)?;
    Some((f(b) - f(a)) * 1e3 / (hi - lo) as f64)
}

/// Time against N, log–log: per backend and culling its CPU total and GPU time (reflection on,
/// the level fixed where measured).
pub fn plot(run: &ScaleRun) -> Plot {
    let mut series = Vec::new();
    let lod_auto = !run.options.lods.contains(&false);
    for backend in Backend::ALL {
        for &cull in &run.options.culls {
            let mut add = |what: &str, f: &dyn Fn(&ScaleRow) -> Option<f64>| {
                let points: Vec<(f64, f64)> = run
                    .rows
                    .iter()
                    .filter(|r| r.backend == backend && r.reflection)
                    .filter(|r| r.cull == cull && r.lod_auto == lod_auto)
                    .filter_map(|r| f(r).filter(|v| *v > 0.0).map(|v| (r.teapots as f64, v)))
                    .collect();
                let label = format!("{} {what}, --cull {}", backend.name(), cull.name());
                series.extend(Series::line(label, points));
            };
            add("CPU total", &|r| Some(r.cpu_total_ms));
            add("GPU frame", &|r| r.gpu_ms);
        }
    }
    Plot {
        title: format!("Scene scale on {}", run.device),
        x_label: "teapots".into(),
        y_label: "milliseconds per frame (median)".into(),
        log_x: true,
        log_y: true,
        series,
    }
}

/// The Markdown report: the settings, the table, the derived figures and the targets.
pub fn markdown(run: &ScaleRun, command: &str) -> String {
    use std::fmt::Write as _;
    let o = &run.options;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# `reflector bench --scale` on {}\n\n`{command}`: {}×{}, MSAA {}, teapot level {} ({} triangles) or `--lod auto` at {} px, stage 4 clipped by {}, wgpu's culled draws starting at {}, {} timed frames after {} warm-up frames per setting; medians unless a column says otherwise.\n",
        run.device,
        o.width,
        o.height,
        o.samples,
        o.level,
        teapot::tessellate(o.level).indices.len() / 3,
        o.lod_budget_px,
        match o.clip {
            ClipMethod::Oblique => "the oblique near plane",
            ClipMethod::ClipDistance => "clip distances",
            ClipMethod::Discard => "discard",
            ClipMethod::None => "nothing",
        },
        match o.indirect_first_instance {
            true => "their commands' first instance",
            false => "a uniform slot each draw binds (no indirect-first-instance)",
        },
        o.frames,
        o.warmup
    );
    let _ = writeln!(text, "{}", table(&run.rows).to_markdown());
    let _ = writeln!(
        text,
        "\nRatios (reflection on unless an overhead: frame or GPU time with the reflection over without it):\n"
    );
    let _ = writeln!(text, "{}", derived(run).to_markdown());
    for backend in Backend::ALL {
        for variant in Variant::of_run(run) {
            let us = |f: fn(&ScaleRow) -> f64| {
                per_instance_us(run, (backend, variant), f)
                    .map_or("n/a".to_string(), |v| format!("{v:.4} µs"))
            };
            let _ = writeln!(
                text,
                "\n{} {}: CPU cost of one more teapot: total {}, record+submit {}, plan {}, scene evaluation {}.",
                backend.name(),
                variant.name(),
                us(|r| r.cpu_total_ms),
                us(|r| r.cpu_ms.p50),
                us(|r| r.plan_ms),
                us(|r| r.scene_ms),
            );
        }
    }
    text
}
