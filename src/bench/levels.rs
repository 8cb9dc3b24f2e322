//! `reflector bench --levels`: what each level of the recursion costs. A scene of mirrors (the
//! hall of mirrors, `assets/scenes/facing-mirrors.toml`, by default) is drawn at `--depth` 1, 2,
//! … by both backends; each depth's frames are timed as `bench --scale` times them (CPU record
//! and submit, plan, GPU from timestamps) with what the plan drew, and the cost of level `k` is
//! what depth `k` adds to depth `k − 1`. Each depth is measured for every [`Variant`]: the
//! stencil method, the texture method sharp, and the texture method with every mirror rough,
//! so that a rough level's cost stands against a sharp one's (`gpu_vs_stencil`).

use std::sync::Arc;

use crate::assets::SceneAssets;
use crate::backend::vulkan::vk::{Context, ContextOptions};
use crate::bench::report::{progress_bar, Cell, Plot, Series, Table};
use crate::bench::stats::median;
use crate::frame_spec::FrameSpec;
use crate::scene::{ClipMethod, ReflectionMethod, Scene};
use crate::{Error, Result};

use super::measure::frame_time;
use super::setting::{AnyRenderer, Backend, Level, Setting};

#[derive(Clone, Debug)]
pub struct LevelsOptions {
    pub scene: Scene,
    /// Where the scene came from, for the report.
    pub scene_name: String,
    pub depths: Vec<u32>,
    pub frames: usize,
    pub warmup: usize,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub gpu: Option<String>,
    pub validation: bool,
    pub variants: Vec<Variant>,
}

/// How every mirror of the scene is drawn for one series of depths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    pub method: ReflectionMethod,
    pub roughness: f32,
}

impl Variant {
    /// The stencil method; the texture method sharp; the texture method at roughness 0.5.
    pub const ALL: [Variant; 3] = [
        Variant {
            method: ReflectionMethod::Stencil,
            roughness: 0.0,
        },
        Variant {
            method: ReflectionMethod::Texture,
            roughness: 0.0,
        },
        Variant {
            method: ReflectionMethod::Texture,
            roughness: 0.5,
        },
    ];

    pub fn method_name(self) -> &'static str {
        match self.method {
            ReflectionMethod::Stencil => "stencil",
            ReflectionMethod::Texture => "texture",
        }
    }

    /// `scene` with every mirror drawn this way.
    pub fn apply(self, scene: &Scene) -> Scene {
        let mut scene = scene.clone();
        for i in 0..scene.mirror_count() {
            let m = scene.mirror_mut(i);
            m.method = Some(self.method);
            m.roughness = self.roughness;
        }
        scene
    }
}

impl LevelsOptions {
    /// Depths 1 to 6, 100 frames each, 860×540 at MSAA 4.
    pub fn full(scene: Scene, scene_name: String) -> LevelsOptions {
        LevelsOptions {
            scene,
            scene_name,
            depths: (1..=6).collect(),
            frames: 100,
            warmup: 5,
            width: 860,
            height: 540,
            samples: 4,
            gpu: None,
            validation: false,
            variants: Variant::ALL.to_vec(),
        }
    }

    /// Depths 1 to 4, 20 frames each.
    pub fn quick(scene: Scene, scene_name: String) -> LevelsOptions {
        LevelsOptions {
            depths: (1..=4).collect(),
            frames: 20,
            warmup: 2,
            ..LevelsOptions::full(scene, scene_name)
        }
    }
}

/// One backend at one depth: medians in milliseconds, and what the plan drew.
#[derive(Clone, Debug)]
pub struct LevelsRow {
    pub backend: Backend,
    pub variant: Variant,
    pub depth: u32,
    pub cpu_ms: f64,
    pub plan_ms: f64,
    pub gpu_ms: Option<f64>,
    pub frame_ms: f64,
    /// Draw calls, instances and triangles of the whole frame.
    pub draws: u32,
    pub triangles: u64,
    /// The views (reflections) drawn at each level, level 1 first.
    pub reflections: Vec<u32>,
}

pub struct LevelsRun {
    pub rows: Vec<LevelsRow>,
    pub device: String,
    pub options: LevelsOptions,
}

pub fn run(options: &LevelsOptions) -> Result<LevelsRun> {
    if options.frames == 0 {
        return Err(Error::InvalidArgument("--frames must be at least 1".into()));
    }
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        options.gpu.clone(),
        options.validation,
    ))?);
    let log = ctx.validation_log();
    let device = ctx.gpu.name.clone();
    let spec = FrameSpec::new(options.scene.clone(), SceneAssets::load(&options.scene)?)?;
    let settings = options.depths.len() * options.variants.len() * 2;
    let bar = progress_bar(settings as u64, "settings");
    let mut rows = Vec::new();
    for backend in Backend::ALL {
        let setting = Setting {
            backend,
            samples: options.samples,
            level: Level::Fixed(crate::teapot::DEFAULT_LEVEL),
            depth_format: None,
            clip: ClipMethod::Oblique,
            width: options.width,
            height: options.height,
            ..Setting::DEFAULT
        };
        let mut renderer = AnyRenderer::new(&ctx, options.validation, &setting, &spec)?;
        for &variant in &options.variants {
            let drawn = spec.with_scene(variant.apply(&options.scene), spec.assets.clone());
            for &depth in &options.depths {
                bar.set_message(format!(
                    "{} {} R {} depth {depth}",
                    backend.name(),
                    variant.method_name(),
                    variant.roughness
                ));
                let at_depth = drawn.clone().with_depth(depth);
                rows.push(measure(
                    &mut renderer,
                    &at_depth,
                    options,
                    (backend, variant, depth),
                )?);
                bar.inc(1);
            }
        }
        renderer.finish()?;
    }
    bar.finish_and_clear();
    super::measure::finish_device(ctx, &log)?;
    Ok(LevelsRun {
        rows,
        device,
        options: options.clone(),
    })
}

/// The medians of `options.frames` frames of `spec` after its warm-up frames.
fn measure(
    renderer: &mut AnyRenderer,
    spec: &FrameSpec,
    options: &LevelsOptions,
    (backend, variant, depth): (Backend, Variant, u32),
) -> Result<LevelsRow> {
    let size = (options.width, options.height);
    let mut captures = Vec::with_capacity(options.frames);
    for i in 0..options.warmup + options.frames {
        let capture = renderer.render(&spec.frame(frame_time(0.5, i), size))?;
        if i >= options.warmup {
            captures.push(capture);
        }
    }
    let of = |f: &dyn Fn(&crate::capture::Capture) -> f64| {
        median(&captures.iter().map(f).collect::<Vec<_>>()).unwrap_or(f64::NAN)
    };
    let gpu: Vec<f64> = captures.iter().filter_map(|c| c.timing.gpu_ms).collect();
    let last = captures.last().expect("at least one frame").stats;
    Ok(LevelsRow {
        backend,
        variant,
        depth,
        cpu_ms: of(&|c| c.timing.cpu_ms),
        plan_ms: of(&|c| c.timing.plan_ms),
        gpu_ms: median(&gpu),
        frame_ms: of(&|c| c.timing.frame_ms),
        draws: last.reflection.draws + last.main.draws,
        triangles: last.reflection.triangles + last.main.triangles,
        reflections: last.reflections_per_level().to_vec(),
    })
}

/// One row per backend, variant and depth, with what that depth adds to the one before it and
/// its GPU time against the stencil method's at the same depth.
pub fn table(rows: &[LevelsRow]) -> Table {
    let mut table = Table::new(&[
        "backend",
        "method",
        "roughness",
        "depth",
        "reflections_per_level",
        "draws",
        "triangles",
        "cpu_ms_p50",
        "plan_ms_p50",
        "gpu_ms_p50",
        "frame_ms_p50",
        "level_cpu_ms",
        "level_plan_ms",
        "level_gpu_ms",
        "level_draws",
        "gpu_vs_stencil",
    ]);
    let ms = |v: f64| Cell::Float {
        value: v,
        digits: 3,
    };
    for r in rows {
        let previous = rows
            .iter()
            .find(|p| p.backend == r.backend && p.variant == r.variant && p.depth + 1 == r.depth);
        let stencil = rows
            .iter()
            .find(|p| p.backend == r.backend && p.variant == Variant::ALL[0] && p.depth == r.depth);
        let added = |f: fn(&LevelsRow) -> Option<f64>| match previous {
            Some(p) => match (f(r), f(p)) {
                (Some(a), Some(b)) => ms(a - b),
                _ => Cell::Missing,
            },
            None => Cell::Missing,
        };
        let levels: Vec<String> = r.reflections.iter().map(u32::to_string).collect();
        table.push(vec![
            Cell::Text(r.backend.name().into()),
            Cell::Text(r.variant.method_name().into()),
            Cell::Float {
                value: r.variant.roughness as f64,
                digits: 2,
            },
            Cell::Int(r.depth as i64),
            Cell::Text(levels.join(" ")),
            Cell::Int(r.draws as i64),
            Cell::Int(r.triangles as i64),
            ms(r.cpu_ms),
            ms(r.plan_ms),
            r.gpu_ms.map_or(Cell::Missing, ms),
            ms(r.frame_ms),
            added(|r| Some(r.cpu_ms)),
            added(|r| Some(r.plan_ms)),
            added(|r| r.gpu_ms),
            match previous {
                Some(p) => Cell::Int(r.draws as i64 - p.draws as i64),
                None => Cell::Missing,
            },
            match (r.gpu_ms, stencil.and_then(|s| s.gpu_ms)) {
                (Some(a), Some(b)) => Cell::Float {
                    value: a / b,
                    digits: 2,
                },
                _ => Cell::Missing,
            },
        ]);
    }
    table
}

/// Each backend's GPU and CPU time against the depth.
pub fn plot(run: &LevelsRun) -> Plot {
    let mut series = Vec::new();
    for backend in Backend::ALL {
        for variant in &run.options.variants {
            let rows: Vec<&LevelsRow> = run
                .rows
                .iter()
                .filter(|r| r.backend == backend && r.variant == *variant)
                .collect();
            let mut add = |label: String, f: &dyn Fn(&LevelsRow) -> Option<f64>| {
                let points: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|r| f(r).map(|v| (r.depth as f64, v)))
                    .collect();
                series.extend(Series::line(label, points));
            };
            let name = format!(
                "{} {} R {}",
                backend.name(),
                variant.method_name(),
                variant.roughness
            );
            add(format!("{name} GPU frame"), &|r| r.gpu_ms);
            if *variant == Variant::ALL[0] {
                add(format!("{name} CPU record+submit"), &|r| Some(r.cpu_ms));
            }
        }
    }
    Plot {
        title: format!("Cost per level of reflection on {}", run.device),
        x_label: "--depth".into(),
        y_label: "milliseconds per frame (median)".into(),
        log_x: false,
        log_y: true,
        series,
    }
}

pub fn markdown(run: &LevelsRun, command: &str) -> String {
    use std::fmt::Write as _;
    let o = &run.options;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# `reflector bench --levels` on {}\n\n`{command}`: {}, {}×{}, MSAA {}, stage 4, {} timed frames after {} warm-up frames per depth; medians. Every mirror is drawn by each method in turn (`method`, `roughness`: every mirror's); `level_*` columns: what this depth adds to the one before it (the cost of its deepest level); `gpu_vs_stencil`: the GPU time against the stencil method's at the same depth.\n",
        run.device, o.scene_name, o.width, o.height, o.samples, o.frames, o.warmup
    );
    let _ = writeln!(text, "{}", table(&run.rows).to_markdown());
    text
}
