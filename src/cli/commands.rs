//! What each command does with its arguments.

use std::sync::Arc;

use anyhow::{bail, Context as _, Result};

use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::context::Validation;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions, DepthFormat};
use planar_reflector::capture::Capture;
use planar_reflector::frame::FrameState;
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::output::write_png;
use planar_reflector::reference::ReferenceScene;
use planar_reflector::scene::{ClipMethod, Stage};
use planar_reflector::window::WindowOptions;
use planar_reflector::window::{Backend as WindowBackend, PresentMode};

use super::args::*;
use super::wgpu;

/// The line that says which clipping a frame used.
pub(crate) fn clip_line(frame: &FrameState, method: Option<ClipMethod>) -> String {
    match (frame.stage, method) {
        (Stage::Oblique, Some(method)) => format!(
            "reflection clipped by {}{}",
            method.name(),
            frame
                .oblique_conditioning
                .map(|rho| format!(" (oblique conditioning ratio {rho:.3e})"))
                .unwrap_or_default()
        ),
        (Stage::Oblique, None) => "no reflection: the camera is not in front of the mirror".into(),
        (stage, _) => format!("no clipping in stage {}", stage.number()),
    }
}

/// The recursive frame's reflections per level, for `render`.
pub(crate) fn reflections_line(stats: &planar_reflector::plan::PlanStats, depth: u32) -> String {
    let mut line = format!(
        "reflections drawn (--depth {depth}): {}",
        stats.reflections_text()
    );
    if stats.over_budget > 0 {
        line += &format!("; {} more past the budget of views", stats.over_budget);
    }
    line
}

pub(crate) fn context(args: &DeviceArgs) -> Result<Arc<Context>> {
    let mut options = ContextOptions {
        gpu: args.gpu.clone(),
        ..ContextOptions::default()
    };
    if args.validation {
        options.validation = Validation::Required;
    }
    Ok(Arc::new(Context::new(&options)?))
}

pub(crate) fn check_png(path: &std::path::Path) -> Result<()> {
    Ok(planar_reflector::output::require_png(path)?)
}

pub(crate) fn render(args: RenderArgs) -> Result<()> {
    check_png(&args.out)?;
    let f = &args.frame;
    let frame = f.load()?;
    let validation = f.device.validation || cfg!(debug_assertions);
    // The reference traces the exact surface: --lod is the rasterizers' choice.
    let state = match args.backend {
        Backend::Reference => frame.traced_frame(f.time, f.size),
        Backend::Vulkan | Backend::Wgpu => frame.frame(f.time, f.size),
    };
    if args.backend != Backend::Reference {
        print_lod_choice(&frame, &state);
    }
    let (capture, method) = match args.backend {
        Backend::Reference => return render_reference(&args, &frame, &state),
        Backend::Vulkan => render_vulkan(&args, &frame, &state)?,
        Backend::Wgpu => wgpu::render(&args, &frame, &state, validation)?,
    };
    write_png(&args.out, &capture.color)?;
    print_rendered(&args, &frame, &state, &capture, method);
    Ok(())
}

/// With `--lod auto`, the triangles its choice draws for the objects and their reflections.
fn print_lod_choice(frame: &FrameSpec, state: &FrameState) {
    if state.lod.as_ref().is_some_and(|l| l.on_gpu) {
        println!("--lod auto: each view's levels picked on the GPU (--cull gpu)");
        return;
    }
    if let Some(lod) = &frame.lod {
        let chosen = lod.choice(state);
        println!(
            "--lod auto: {} triangles for the objects, {} for their reflections{}",
            chosen.real_triangles,
            chosen.reflected_triangles,
            if state.recursive() {
                " in the first mirror (each view of the recursion picks its own)"
            } else {
                ""
            }
        );
    }
}

/// `render --backend reference`: traces the frame, writes it and says how it was traced.
fn render_reference(args: &RenderArgs, frame: &FrameSpec, state: &FrameState) -> Result<()> {
    let f = &args.frame;
    let (width, height) = f.size;
    if frame.choices.stage != Stage::Oblique {
        bail!(
            "the reference renders the finished technique, stage 4 (got --stage {})",
            frame.choices.stage.number()
        );
    }
    let started = std::time::Instant::now();
    let scene = ReferenceScene::new(&frame.scene, &frame.assets, args.reference.reference_level)?;
    let traced = scene.render(state, width, height, &args.reference.options())?;
    write_png(&args.out, &traced.image)?;
    println!(
        "wrote {} (reference, {} spp, seed {}, teapot level {}, {} triangles, t = {}, {width}x{height}) in {:.1} s",
        args.out.display(),
        args.reference.spp,
        args.reference.seed,
        args.reference.reference_level,
        scene.triangle_count(),
        f.time,
        started.elapsed().as_secs_f64(),
    );
    Ok(())
}

/// `render --backend vulkan`: the frame drawn offscreen and the clipping it used; any
/// validation error fails the command.
fn render_vulkan(
    args: &RenderArgs,
    frame: &FrameSpec,
    state: &FrameState,
) -> Result<(Capture, Option<ClipMethod>)> {
    let f = &args.frame;
    let (width, height) = f.size;
    let ctx = context(&f.device)?;
    let log = ctx.validation_log();
    let settings = OffscreenSettings {
        width,
        height,
        samples: f.msaa,
        depth_format: depth_format(args.depth_format),
        stencil_readback: false,
        render: frame.render,
    };
    let (capture, method) = {
        let mut offscreen = OffscreenRenderer::new(ctx.clone(), settings, &frame.assets)?;
        (offscreen.render_frame(state)?, offscreen.clip_method(state))
    };
    drop(ctx);
    let errors = log.errors();
    if !errors.is_empty() {
        bail!(
            "the validation layer reported {} error(s); the first: {}",
            errors.len(),
            errors[0]
        );
    }
    Ok((capture, method))
}

/// What a rasterizer's `render` wrote: the file and frame, the clipping, the reflections per
/// level of a recursive frame, and the triangles drawn.
fn print_rendered(
    args: &RenderArgs,
    frame: &FrameSpec,
    state: &FrameState,
    capture: &Capture,
    method: Option<ClipMethod>,
) {
    let f = &args.frame;
    let (width, height) = f.size;
    println!(
        "wrote {} ({} backend, stage {}, t = {}, {width}x{height}, MSAA {})",
        args.out.display(),
        match args.backend {
            Backend::Vulkan => "Vulkan",
            Backend::Wgpu => "wgpu",
            Backend::Reference => unreachable!("written above"),
        },
        frame.choices.stage.number(),
        f.time,
        f.msaa,
    );
    println!("{}", clip_line(state, method));
    let stats = &capture.stats;
    if state.recursive() {
        println!("{}", reflections_line(stats, state.depth));
    }
    println!(
        "drew {} triangles: {} in the reflection (mask included), {} in the main pass",
        stats.reflection.triangles + stats.main.triangles,
        stats.reflection.triangles,
        stats.main.triangles
    );
}

pub(crate) fn compare_backends(args: CompareArgs) -> Result<()> {
    for path in args.diff.iter().chain(&args.frame_out) {
        check_png(path)?;
    }
    let f = &args.frame;
    let frame = f.load()?;
    if args.against == Against::Reference {
        return super::against_reference::compare(&args, frame);
    }
    wgpu::compare(&args, frame)
}

pub(crate) fn bench(args: BenchArgs) -> Result<()> {
    use planar_reflector::bench::{report, scale};
    if args.levels {
        return levels(args);
    }
    if let Some(csv) = &args.replot {
        return replot(csv, &args.out);
    }
    if !args.scale {
        return speed_against_error(args);
    }
    let mut options = if args.quick {
        scale::ScaleOptions::quick()
    } else {
        scale::ScaleOptions::full()
    };
    if let Some(frames) = args.frames {
        options.frames = frames as usize;
    }
    if !args.counts.is_empty() {
        options.counts = args.counts.iter().map(|&n| n as usize).collect();
    }
    options.level = args.level;
    options.culls = args.cull.iter().map(|c| c.cull()).collect();
    options.lods = args.lod.iter().map(|l| *l == LodArg::Auto).collect();
    options.lod_budget_px = args.lod_budget;
    options.clip = match args.scale_clip.choice() {
        planar_reflector::scene::ClipChoice::Forced(method) => method,
        planar_reflector::scene::ClipChoice::Auto => {
            bail!("bench --scale --clip takes oblique, clip-distance, discard or none, not auto")
        }
    };
    options.indirect_first_instance = args.wgpu_indirect == IndirectArg::FirstInstance;
    (options.width, options.height) = args.size.unwrap_or(DEFAULT_BENCH_SIZE);
    options.samples = args.msaa;
    options.gpu = args.device.gpu.clone();
    options.validation = args.device.validation;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let csv = args.out.join("scale.csv");
    let mut partial = Ok(());
    let run = scale::run(&options, |rows| {
        if partial.is_ok() {
            partial = report::write_csv(&csv, &scale::table(rows));
        }
    })?;
    partial?;
    let text = scale::markdown(&run, &command_line());
    write_bench_files(
        &args.out,
        "scale",
        &scale::table(&run.rows),
        &text,
        &scale::plot(&run),
        (1200, 800),
    )
}

/// `reflector bench --levels`: writes levels.csv, levels.md and levels.png into --out.
fn levels(args: BenchArgs) -> Result<()> {
    use planar_reflector::bench::levels;
    let path = args.scene.clone().unwrap_or_else(|| {
        planar_reflector::assets::asset_dir().join("scenes/facing-mirrors.toml")
    });
    let scene = planar_reflector::scene_file::load(&path)?;
    // The default scene is named as the repository names it, not by this checkout's path.
    let name = path
        .strip_prefix(env!("CARGO_MANIFEST_DIR"))
        .unwrap_or(&path)
        .display()
        .to_string();
    let mut options = if args.quick {
        levels::LevelsOptions::quick(scene, name)
    } else {
        levels::LevelsOptions::full(scene, name)
    };
    if let Some(k) = args.max_depth {
        options.depths = (1..=k).collect();
    }
    (options.width, options.height) = args.size.unwrap_or(DEFAULT_BENCH_SIZE);
    options.samples = args.msaa;
    if let Some(frames) = args.frames {
        options.frames = frames as usize;
    }
    options.gpu = args.device.gpu.clone();
    options.validation = args.device.validation;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let run = levels::run(&options)?;
    write_bench_files(
        &args.out,
        "levels",
        &levels::table(&run.rows),
        &levels::markdown(&run, &command_line()),
        &levels::plot(&run),
        (1000, 700),
    )
}

/// `bench --scale` and `--levels`' frame size unless `--size` is given.
const DEFAULT_BENCH_SIZE: (u32, u32) = (860, 540);

/// The command line as run, for a report's heading.
fn command_line() -> String {
    let args: Vec<String> = std::env::args().collect();
    format!("reflector {}", args[1..].join(" "))
}

/// Writes a benchmark's `NAME.csv`, `NAME.md` and `NAME.png` into `out`, prints the Markdown and
/// says what it wrote.
fn write_bench_files(
    out: &std::path::Path,
    name: &str,
    table: &planar_reflector::bench::report::Table,
    text: &str,
    plot: &planar_reflector::bench::report::Plot,
    (width, height): (u32, u32),
) -> Result<()> {
    use planar_reflector::bench::report;
    let csv = out.join(format!("{name}.csv"));
    let md = out.join(format!("{name}.md"));
    let png = out.join(format!("{name}.png"));
    report::write_csv(&csv, table)?;
    report::write_markdown(&md, text)?;
    report::write_plot_png(&png, plot, width, height)?;
    print!("{text}");
    println!(
        "wrote {}, {} and {}",
        csv.display(),
        md.display(),
        png.display()
    );
    Ok(())
}

/// `reflector bench --replot`: a sweep's plot drawn again from its CSV, titled with the device
/// its Markdown names.
fn replot(csv: &std::path::Path, out: &std::path::Path) -> Result<()> {
    use planar_reflector::bench::{report, sweep_plot};
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("cannot read {}", csv.display()))?;
    let (points, timestamps) = sweep_plot::points_from_csv(&text)
        .with_context(|| format!("{} is not a sweep's CSV", csv.display()))?;
    let md = csv.with_extension("md");
    let heading = std::fs::read_to_string(&md)
        .ok()
        .and_then(|t| t.lines().next().map(str::to_string));
    let device = heading
        .as_deref()
        .and_then(|h| h.strip_prefix("# `reflector bench` on "))
        .with_context(|| {
            format!(
                "{} does not name the sweep's device in its first line",
                md.display()
            )
        })?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let png = out.join("sweep.png");
    let plot = sweep_plot::plot(&points, device, timestamps);
    report::write_plot_png(&png, &plot, 1400, 900)?;
    println!("wrote {} ({} settings)", png.display(), points.len());
    Ok(())
}

/// `reflector bench`: every setting's time against its error; writes sweep.csv, sweep.md and
/// sweep.png into --out.
fn speed_against_error(args: BenchArgs) -> Result<()> {
    use planar_reflector::bench::{report, sweep};
    let mut options = if args.quick {
        sweep::SweepOptions::quick()
    } else {
        sweep::SweepOptions::full()
    };
    if let Some(frames) = args.frames {
        options.frames = frames as usize;
    }
    // --spp given or not: the quick sweep's 16 unless asked for.
    if args.quick && args.reference.spp == planar_reflector::reference::DEFAULT_SPP {
        options.reference.seed = args.reference.seed;
    } else {
        options.reference = args.reference.options();
    }
    options.reference_level = args.reference.reference_level;
    options.size = args.size;
    options.gpu = args.device.gpu.clone();
    options.validation = args.device.validation;
    let scene = match &args.scene {
        Some(path) => planar_reflector::scene_file::load(path)?,
        None => planar_reflector::scene::Scene::default(),
    };
    if scene.mirror_count() > 1 {
        bail!(
            "the speed-against-error sweep measures one mirror (its texture-method settings \
             reflect one); this scene has {}: use bench --levels",
            scene.mirror_count()
        );
    }
    let assets = planar_reflector::assets::SceneAssets::load(&scene)?;
    let base = FrameSpec::new(scene, assets)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let csv = args.out.join("sweep.csv");
    let mut partial = Ok(());
    let run = sweep::run(&options, &base, |rows| {
        if partial.is_ok() {
            partial = report::write_csv(&csv, &sweep::table(rows));
        }
    })?;
    partial?;
    let text = sweep::markdown(&run, &command_line());
    write_bench_files(
        &args.out,
        "sweep",
        &sweep::table(&run.rows),
        &text,
        &sweep::plot(&run),
        (1400, 900),
    )
}

pub(crate) fn info(args: DeviceArgs) -> Result<()> {
    let ctx = context(&args)?;
    println!("Vulkan devices:");
    for gpu in &ctx.all_gpus {
        println!("  {gpu}");
    }
    println!("chosen: {}", ctx.gpu);
    match ctx.choose_depth_format(None, false) {
        Ok(format) => println!("depth-stencil format: {:?}", format.vk()),
        Err(err) => println!("depth-stencil format: none ({err})"),
    }
    for format in [DepthFormat::D24S8, DepthFormat::D32S8] {
        let supported = ctx.choose_depth_format(Some(format), false).is_ok();
        println!(
            "  {}: {}",
            format.name(),
            if supported {
                "supported"
            } else {
                "not supported"
            }
        );
    }
    let counts: Vec<String> = ctx
        .supported_sample_counts()
        .iter()
        .map(u32::to_string)
        .collect();
    println!("MSAA sample counts: {}", counts.join(", "));
    println!(
        "timestamp period: {} ns",
        ctx.properties.limits.timestamp_period
    );
    println!(
        "validation: {}",
        if ctx.validation_enabled() {
            "on"
        } else {
            "off"
        }
    );
    Ok(())
}

pub(crate) fn depth_format(arg: Option<DepthFormatArg>) -> Option<DepthFormat> {
    arg.map(|f| match f {
        DepthFormatArg::D24s8 => DepthFormat::D24S8,
        DepthFormatArg::D32s8 => DepthFormat::D32S8,
    })
}

pub(crate) fn window(args: WindowArgs) -> Result<()> {
    // Before loading anything: without a display there is nothing to do.
    planar_reflector::window::check_display()?;
    if let Some(path) = &args.screenshot {
        check_png(path)?;
    }
    let frame = args.frame.load()?;
    let options = window_options(&args, frame);
    let report = planar_reflector::window::run(options)?;
    if let Some(first) = report.validation_errors.first() {
        bail!(
            "the validation layer reported {} error(s); the first: {first}",
            report.validation_errors.len()
        );
    }
    println!(
        "window: {} frames, {} resize events, {} swapchain recreations{}",
        report.frames,
        report.resize_events,
        report.swapchain_recreations,
        report
            .screenshot
            .map(|p| format!(", screenshot {}", p.display()))
            .unwrap_or_default()
    );
    if let (true, Some(view)) = (args.report_view, &report.view) {
        println!("{view}");
    }
    if let Some(probe) = &report.upload_probe {
        println!(
            "panel texture uploads: frame time with an upload {}, without {}; the upload step itself {}",
            median_and_max(&probe.with_upload_ms),
            median_and_max(&probe.without_upload_ms),
            median_and_max(&probe.upload_step_ms)
        );
    }
    Ok(())
}

/// The window's options from its flags, drawing `frame` (the frame flags' spec).
fn window_options(args: &WindowArgs, frame: FrameSpec) -> WindowOptions {
    let f = &args.frame;
    WindowOptions {
        backend: match args.backend {
            WindowBackendArg::Vulkan => WindowBackend::Vulkan,
            WindowBackendArg::Wgpu => WindowBackend::Wgpu,
        },
        spec: frame,
        time: f.time,
        animate: !args.paused,
        msaa: f.msaa,
        size: f.size,
        present_mode: match args.present_mode {
            PresentModeArg::Fifo => PresentMode::Fifo,
            PresentModeArg::Mailbox => PresentMode::Mailbox,
            PresentModeArg::Immediate => PresentMode::Immediate,
        },
        depth_format: depth_format(args.depth_format),
        gpu: f.device.gpu.clone(),
        validation: if f.device.validation {
            Validation::Required
        } else {
            ContextOptions::default().validation
        },
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        screenshot_with_panel: args.with_panel,
        cycle_stages: args.cycle_stages,
        resize_sequence: args.resize_sequence.clone(),
        inject_out_of_date: args.inject_out_of_date,
        faults: (args.inject_allocation_failure.is_some() || args.inject_device_lost.is_some())
            .then(|| {
                std::sync::Arc::new(planar_reflector::backend::vulkan::vk::faults::Faults::new(
                    args.inject_allocation_failure,
                    args.inject_device_lost,
                ))
            }),
        memory_every: args.memory_every,
        upload_probe_every: args.upload_probe_every,
    }
}

/// "median X ms, p95 Y ms, largest Z ms over N frames" of frame times in milliseconds.
fn median_and_max(ms: &[f64]) -> String {
    match planar_reflector::bench::stats::percentiles(ms) {
        Some(p) => format!(
            "median {:.2} ms, p95 {:.2} ms, largest {:.2} ms over {} frames",
            p.p50,
            p.p95,
            ms.iter().copied().fold(f64::MIN, f64::max),
            ms.len()
        ),
        None => "(no frames)".into(),
    }
}
