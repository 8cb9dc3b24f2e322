//! `reflector`: renders the planar-reflector scene.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;

use planar_reflector::assets::SceneAssets;
use planar_reflector::compare::{self, CompareOptions};
use planar_reflector::frame::FrameState;
use planar_reflector::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::output::{write_atomically, write_png};
use planar_reflector::scene::{self, ClipChoice, ClipMethod, MeshSource, Scene, Stage};
use planar_reflector::vk::context::Validation;
use planar_reflector::vk::swapchain::PresentMode;
use planar_reflector::vk::{Context, ContextOptions, DepthFormat};
use planar_reflector::wgpu_renderer::{WgpuRenderer, WgpuSettings};
use planar_reflector::window::WindowOptions;
use planar_reflector::{teapot, texture};

#[derive(Parser)]
#[command(
    name = "reflector",
    version,
    about = "Planar reflections on raw Vulkan"
)]
struct Cli {
    /// Without a command: the windowed demo, as `reflector window`.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the animated scene in a window, with the control panel (the default).
    Window(WindowArgs),
    /// Render one frame offscreen into a PNG file.
    Render(RenderArgs),
    /// Render the same frame with the Vulkan and the wgpu renderer and compare them.
    Compare(CompareArgs),
    /// Depth precision at the reflected teapot for the default scene and the hard cases, as a
    /// markdown table (docs/precision.md is its output).
    Precision {
        /// Write the table here instead of printing it.
        #[arg(long, value_name = "FILE.md")]
        out: Option<PathBuf>,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// List the Vulkan devices, the one chosen, its depth format and sample counts.
    Info(DeviceArgs),
    /// Benchmarks. `--scale`: N teapots (1 to 10 000), both backends, with and without the
    /// reflection; writes scale.csv, scale.md and scale.png into --out.
    Bench(BenchArgs),
    /// Generate the Utah teapot OBJ from Newell's patches (the committed assets/teapot.obj).
    Teapot {
        /// Quads per patch side.
        #[arg(long, default_value_t = teapot::DEFAULT_LEVEL, value_parser = clap::value_parser!(u32).range(1..=64))]
        level: u32,
        #[arg(long)]
        out: PathBuf,
    },
    /// Generate the procedural marble ground texture (the committed assets/ground.png).
    Texture {
        #[arg(long, default_value_t = texture::DEFAULT_SIZE, value_parser = clap::value_parser!(u32).range(16..=4096))]
        size: u32,
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Args)]
struct DeviceArgs {
    /// Use the first device whose name contains this (case-insensitive).
    #[arg(long, value_name = "NAME-SUBSTRING")]
    gpu: Option<String>,
    /// Enable VK_LAYER_KHRONOS_validation with synchronization validation (default in debug
    /// builds); any validation error makes the command fail.
    #[arg(long)]
    validation: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum DepthFormatArg {
    D24s8,
    D32s8,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Backend {
    Vulkan,
    Wgpu,
}

/// What frame to draw: shared by `render` and `compare`.
#[derive(Args)]
struct FrameArgs {
    /// The seed's part: 1 mirror, 2 blend, 3 stencil, 4 oblique clipping.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=4))]
    stage: u32,
    /// Animation time in seconds.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    time: f32,
    #[arg(long, default_value = "860x540", value_parser = parse_size, value_name = "WxH")]
    size: (u32, u32),
    /// MSAA sample count (lavapipe: 1 or 4).
    #[arg(long, default_value_t = 4)]
    msaa: u32,
    /// A scene file (TOML; see assets/seed.toml) in place of the seed's scene. The other flags
    /// then change that scene.
    #[arg(long, value_name = "FILE.toml", conflicts_with = "teapots")]
    scene: Option<PathBuf>,
    /// The seed's scene with N jumping teapots on a grid over the mirror (1 to 100000), for
    /// benchmarks.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=scene::MAX_TEAPOTS as i64))]
    teapots: Option<u32>,
    /// OBJ mesh in place of the teapot (every object that draws the teapot draws it).
    #[arg(long, value_name = "FILE.obj")]
    mesh: Option<PathBuf>,
    /// Scale and move the --mesh so that its bounds sit where the teapot's do.
    #[arg(long, requires = "mesh")]
    fit: bool,
    /// PNG or JPEG ground texture in place of assets/ground.png.
    #[arg(long, value_name = "FILE")]
    texture: Option<PathBuf>,
    /// Ground alpha, 0 to 1.
    #[arg(long, value_parser = parse_unit)]
    alpha: Option<f32>,
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    eye: Option<Vec3>,
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    look_at: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long, value_parser = parse_fov, value_name = "DEG")]
    fov: Option<f32>,
    /// Near and far plane distances; the seed's are 0.1 and 50.
    #[arg(long, value_parser = parse_positive, value_name = "D")]
    near: Option<f32>,
    #[arg(long, value_parser = parse_positive, value_name = "D")]
    far: Option<f32>,
    /// The first object's position (its jump is added to y).
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    teapot: Option<Vec3>,
    #[arg(long, value_parser = parse_positive, value_name = "S")]
    teapot_scale: Option<f32>,
    /// The mirror's width (x) and depth (−z) from its near-left corner; the seed's is 4x4.
    #[arg(long, value_parser = parse_mirror_size, value_name = "WxD")]
    mirror_size: Option<(f32, f32)>,
    /// Tilt the mirror about its near edge by this many degrees (far edge up).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = parse_tilt)]
    mirror_tilt: Option<f32>,
    /// Move the whole scene (camera, light, mirror, teapot) by this vector.
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    offset: Option<Vec3>,
    /// How stage 4 clips the reflection at the mirror: auto is the oblique near plane, falling
    /// back to clip distances (or discard) where the oblique matrix is ill-conditioned.
    #[arg(long, value_enum, default_value = "auto")]
    clip: ClipArg,
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum ClipArg {
    Auto,
    Oblique,
    ClipDistance,
    Discard,
    None,
}

impl ClipArg {
    fn choice(self) -> ClipChoice {
        match self {
            ClipArg::Auto => ClipChoice::Auto,
            ClipArg::Oblique => ClipChoice::Forced(ClipMethod::Oblique),
            ClipArg::ClipDistance => ClipChoice::Forced(ClipMethod::ClipDistance),
            ClipArg::Discard => ClipChoice::Forced(ClipMethod::Discard),
            ClipArg::None => ClipChoice::Forced(ClipMethod::None),
        }
    }
}

/// The line that says which clipping a frame used.
fn clip_line(frame: &FrameState, method: Option<ClipMethod>) -> String {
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

#[derive(Args)]
struct RenderArgs {
    /// Output PNG file (written through a temporary file and a rename).
    #[arg(long)]
    out: PathBuf,
    /// Depth-stencil format; default D24S8 where supported, else D32S8 (Vulkan backend only:
    /// wgpu's Depth24PlusStencil8 chooses for itself).
    #[arg(long, value_enum)]
    depth_format: Option<DepthFormatArg>,
    #[arg(long, value_enum, default_value = "vulkan")]
    backend: Backend,
    #[command(flatten)]
    frame: FrameArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum PresentModeArg {
    Fifo,
    Mailbox,
    Immediate,
}

#[derive(Args)]
struct WindowArgs {
    #[arg(long, value_enum, default_value = "fifo")]
    present_mode: PresentModeArg,
    /// Exit after this many frames.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    frames: Option<u64>,
    /// Save the last frame (without the panel) as this PNG on exit.
    #[arg(long, value_name = "FILE.png")]
    screenshot: Option<PathBuf>,
    /// Start with the animation paused at --time.
    #[arg(long)]
    paused: bool,
    #[arg(long, value_enum)]
    depth_format: Option<DepthFormatArg>,
    /// Scripted checks: step through the four stages, three frames each.
    #[arg(long, hide = true)]
    cycle_stages: bool,
    /// Scripted checks: window sizes to ask for, one every three frames.
    #[arg(long, hide = true, value_delimiter = ',', value_parser = parse_size)]
    resize_sequence: Vec<(u32, u32)>,
    #[command(flatten)]
    frame: FrameArgs,
}

#[derive(Args)]
struct BenchArgs {
    /// The scene-scale sweep (the only benchmark so far).
    #[arg(long)]
    scale: bool,
    /// N = 1 and 100 with 50 frames each instead of the full sweep.
    #[arg(long)]
    quick: bool,
    /// Folder for the CSV, Markdown and PNG files (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Timed frames per setting (default 200, or 50 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100000))]
    frames: Option<u32>,
    /// Teapot counts to sweep, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "N,N,...", value_parser = clap::value_parser!(u32).range(1..=scene::MAX_TEAPOTS as i64))]
    counts: Vec<u32>,
    /// The teapot's tessellation level (10 is the committed asset).
    #[arg(long, default_value_t = teapot::DEFAULT_LEVEL, value_parser = clap::value_parser!(u32).range(1..=64))]
    level: u32,
    #[arg(long, default_value = "860x540", value_parser = parse_size, value_name = "WxH")]
    size: (u32, u32),
    #[arg(long, default_value_t = 4)]
    msaa: u32,
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(Args)]
struct CompareArgs {
    /// Frames timed per backend, after two warm-up frames; times are medians.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=10000))]
    frames: u32,
    /// Write |Vulkan − wgpu| ×16 here (PNG).
    #[arg(long, value_name = "FILE.png")]
    diff: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    frame: FrameArgs,
}

/// The scene, stage and assets a `FrameArgs` asks for, checked.
struct Frame {
    scene: Scene,
    stage: Stage,
    clip: ClipChoice,
    assets: SceneAssets,
}

impl FrameArgs {
    fn load(&self) -> Result<Frame> {
        let mut scene = match (&self.scene, self.teapots) {
            (Some(path), _) => planar_reflector::scene_file::load(path)?,
            (None, Some(n)) => Scene::teapots(n as usize),
            (None, None) => Scene::default(),
        };
        if let Some(path) = &self.mesh {
            let source = MeshSource::File {
                path: path.clone(),
                fit: self.fit,
            };
            // The teapot's objects draw the mesh instead; a scene without the teapot gets it as
            // the first object's mesh.
            match scene.meshes.iter().position(|m| *m == MeshSource::Teapot) {
                Some(i) => scene.meshes[i] = source,
                None if !scene.objects.is_empty() => {
                    scene.meshes.push(source);
                    scene.objects[0].mesh = scene.meshes.len() - 1;
                }
                None => bail!("--mesh: the scene has no object to draw it"),
            }
        }
        if let Some(path) = &self.texture {
            scene.ground_texture = Some(path.clone());
        }
        if let Some(alpha) = self.alpha {
            scene.reflector.alpha = alpha;
        }
        if let Some(eye) = self.eye {
            scene.camera.eye = eye;
        }
        if let Some(look_at) = self.look_at {
            scene.camera.look_at = look_at;
        }
        if let Some(fov) = self.fov {
            scene.camera.fov_y_degrees = fov;
        }
        if let Some(near) = self.near {
            scene.camera.near = near;
        }
        if let Some(far) = self.far {
            scene.camera.far = far;
        }
        if scene.camera.far <= scene.camera.near {
            bail!("--far must be greater than --near");
        }
        if self.teapot.is_some() || self.teapot_scale.is_some() {
            let Some(first) = scene.objects.first_mut() else {
                bail!("--teapot and --teapot-scale move the first object, and the scene has none");
            };
            if let Some(position) = self.teapot {
                first.position = position;
            }
            if let Some(scale) = self.teapot_scale {
                first.scale = Vec3::splat(scale);
            }
        }
        let (width, depth) = self.mirror_size.unwrap_or((
            scene.reflector.u_edge.length(),
            scene.reflector.v_edge.length(),
        ));
        let tilt = self.mirror_tilt.unwrap_or(0.0).to_radians();
        scene.reflector.u_edge = Vec3::new(width, 0.0, 0.0);
        scene.reflector.v_edge = Vec3::new(0.0, depth * tilt.sin(), -depth * tilt.cos());
        if let Some(offset) = self.offset {
            scene.translate(offset);
        }
        let forward = scene.camera.look_at - scene.camera.eye;
        if forward.length() < 1e-6 {
            bail!("--eye and --look-at must differ");
        }
        if forward.normalize().cross(scene.camera.up).length() < 1e-6 {
            bail!(
                "the view direction is parallel to the up vector (0,1,0): move --eye or --look-at"
            );
        }
        if !self.time.is_finite() {
            bail!("--time must be a finite number of seconds");
        }
        let stage = Stage::from_number(self.stage).expect("clap checks the range");
        let assets = SceneAssets::load(&scene)?;
        Ok(Frame {
            scene,
            stage,
            clip: self.clip.choice(),
            assets,
        })
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("expected WIDTHxHEIGHT such as 860x540, got {s:?}");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let w: u32 = w.trim().parse().map_err(|_| err())?;
    let h: u32 = h.trim().parse().map_err(|_| err())?;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(format!("each side must be 1 to 8192, got {s:?}"));
    }
    Ok((w, h))
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected X,Y,Z such as 0,0,1, got {s:?}"))?;
    match parts[..] {
        [x, y, z] if parts.iter().all(|c| c.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got {s:?}")),
    }
}

fn parse_positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("expected a positive number, got {s:?}")),
    }
}

fn parse_mirror_size(s: &str) -> Result<(f32, f32), String> {
    let err = || format!("expected WIDTHxDEPTH such as 4x4, got {s:?}");
    let (w, d) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let w = parse_positive(w.trim()).map_err(|_| err())?;
    let d = parse_positive(d.trim()).map_err(|_| err())?;
    Ok((w, d))
}

fn parse_tilt(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.abs() < 90.0 => Ok(t),
        _ => Err(format!(
            "expected degrees strictly between -90 and 90, got {s:?}"
        )),
    }
}

fn parse_unit(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(a) if (0.0..=1.0).contains(&a) => Ok(a),
        _ => Err(format!("expected a number from 0 to 1, got {s:?}")),
    }
}

fn parse_fov(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(f) if f > 0.0 && f < 180.0 => Ok(f),
        _ => Err(format!("expected degrees between 0 and 180, got {s:?}")),
    }
}

fn context(args: &DeviceArgs) -> Result<Arc<Context>> {
    let mut options = ContextOptions {
        gpu: args.gpu.clone(),
        ..ContextOptions::default()
    };
    if args.validation {
        options.validation = Validation::Required;
    }
    Ok(Arc::new(Context::new(&options)?))
}

fn check_png(path: &std::path::Path) -> Result<()> {
    Ok(planar_reflector::output::require_png(path)?)
}

fn render(args: RenderArgs) -> Result<()> {
    check_png(&args.out)?;
    let f = &args.frame;
    let frame = f.load()?;
    let (width, height) = f.size;
    let validation = f.device.validation || cfg!(debug_assertions);
    let state = FrameState::new(
        &frame.scene,
        frame.stage,
        f.time,
        width as f32 / height as f32,
    )
    .with_clip(frame.clip);
    let (capture, method) = match args.backend {
        Backend::Vulkan => {
            let ctx = context(&f.device)?;
            let log = ctx.validation_log();
            let settings = OffscreenSettings {
                width,
                height,
                samples: f.msaa,
                depth_format: args.depth_format.map(|f| match f {
                    DepthFormatArg::D24s8 => DepthFormat::D24S8,
                    DepthFormatArg::D32s8 => DepthFormat::D32S8,
                }),
                stencil_readback: false,
            };
            let (capture, method) = {
                let mut offscreen = OffscreenRenderer::new(ctx.clone(), settings, &frame.assets)?;
                (
                    offscreen.render_frame(&state)?,
                    offscreen.clip_method(&state),
                )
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
            (capture, method)
        }
        Backend::Wgpu => {
            if args.depth_format.is_some() {
                bail!(
                    "--depth-format applies to the Vulkan backend; wgpu uses Depth24PlusStencil8"
                );
            }
            let settings = WgpuSettings {
                width,
                height,
                samples: f.msaa,
                stencil_readback: false,
            };
            let mut renderer = WgpuRenderer::new(
                f.device.gpu.as_deref(),
                validation,
                settings,
                &frame.assets,
                &[],
            )?;
            (renderer.render_frame(&state)?, state.clip_method(false))
        }
    };
    log::info!("{}", clip_line(&state, method));
    write_png(&args.out, &capture.color)?;
    println!(
        "wrote {} ({} backend, stage {}, t = {}, {width}x{height}, MSAA {})",
        args.out.display(),
        match args.backend {
            Backend::Vulkan => "Vulkan",
            Backend::Wgpu => "wgpu",
        },
        frame.stage.number(),
        f.time,
        f.msaa,
    );
    println!("{}", clip_line(&state, method));
    Ok(())
}

fn compare_backends(args: CompareArgs) -> Result<()> {
    if let Some(diff) = &args.diff {
        check_png(diff)?;
    }
    let f = &args.frame;
    let frame = f.load()?;
    let options = CompareOptions {
        scene: frame.scene,
        stage: frame.stage,
        time: f.time,
        width: f.size.0,
        height: f.size.1,
        samples: f.msaa,
        frames: args.frames as usize,
        clip: frame.clip,
        gpu: f.device.gpu.clone(),
        validation: f.device.validation,
    };
    let report = compare::run(&options, &frame.assets, &[])?;
    if let Some(diff) = &args.diff {
        let image = image::DynamicImage::ImageRgb8(report.difference_image()).to_rgba8();
        write_png(diff, &image)?;
    }
    if args.json {
        println!("{}", report.to_json(&options));
    } else {
        print!("{}", report.to_table(&options));
    }
    Ok(())
}

fn bench(args: BenchArgs) -> Result<()> {
    use planar_reflector::bench::{report, scale};
    if !args.scale {
        bail!("bench: say which benchmark: --scale (scene size against frame cost)");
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
    (options.width, options.height) = args.size;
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
    let command: Vec<String> = std::env::args().collect();
    let command = format!("reflector {}", command[1..].join(" "));
    let md = args.out.join("scale.md");
    let png = args.out.join("scale.png");
    report::write_csv(&csv, &scale::table(&run.rows))?;
    let text = scale::markdown(&run, &command);
    report::write_markdown(&md, &text)?;
    report::write_plot_png(&png, &scale::plot(&run), 1200, 800)?;
    print!("{text}");
    println!(
        "wrote {}, {} and {}",
        csv.display(),
        md.display(),
        png.display()
    );
    Ok(())
}

fn info(args: DeviceArgs) -> Result<()> {
    let ctx = context(&args)?;
    println!("Vulkan devices:");
    for gpu in &ctx.all_gpus {
        println!("  {gpu}");
    }
    println!("chosen: {}", ctx.gpu);
    match ctx.choose_depth_format(None) {
        Ok(format) => println!("depth-stencil format: {:?}", format.vk()),
        Err(err) => println!("depth-stencil format: none ({err})"),
    }
    for format in [DepthFormat::D24S8, DepthFormat::D32S8] {
        let supported = ctx.choose_depth_format(Some(format)).is_ok();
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

fn depth_format(arg: Option<DepthFormatArg>) -> Option<DepthFormat> {
    arg.map(|f| match f {
        DepthFormatArg::D24s8 => DepthFormat::D24S8,
        DepthFormatArg::D32s8 => DepthFormat::D32S8,
    })
}

fn window(args: WindowArgs) -> Result<()> {
    // Before loading anything: without a display there is nothing to do.
    planar_reflector::window::check_display()?;
    if let Some(path) = &args.screenshot {
        check_png(path)?;
    }
    let f = &args.frame;
    let frame = f.load()?;
    let options = WindowOptions {
        scene: frame.scene,
        stage: frame.stage,
        clip: frame.clip,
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
        cycle_stages: args.cycle_stages,
        resize_sequence: args.resize_sequence.clone(),
        assets: frame.assets,
    };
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
    Ok(())
}

/// The default scene and the hard cases of `tests/hard_cases.rs`, as `render` flags.
const PRECISION_CASES: [(&str, &str); 11] = [
    ("seed view", "--time 1.4"),
    ("eye 1e-1 above the mirror", "--time 1.4 --eye 0,-0.9,1 --look-at 0,-1.3,-3"),
    ("eye 1e-3 above the mirror", "--time 1.4 --eye 0,-0.999,1 --look-at 0,-1.3,-3"),
    ("eye 1e-5 above the mirror", "--time 1.4 --eye 0,-0.99999,1 --look-at 0,-1.3,-3"),
    (
        "eye 1e-5 above, near plane 1e-6, looking down",
        "--time 1.4 --eye 0,-0.99999,-2 --look-at 0,-2,-4 --mirror-size 40x48 --teapot 0,0,-6 --near 0.000001",
    ),
    ("eye below the mirror", "--time 1.4 --eye 0,-1.6,1 --look-at 0,-1,-3"),
    ("grazing view, 0.1 degree", "--time 1.4 --eye 0,-0.99,1 --look-at 0,-0.99698,-2.99999"),
    ("teapot near the far plane", "--time 0.9 --mirror-size 40x48 --teapot 0,0,-45 --teapot-scale 1"),
    ("scene moved by 1e6", "--time 1.4 --offset 1000000,1000000,1000000"),
    ("contact, y(t) = -1.4", "--time 0.2241"),
    ("mirror tilted 15 degrees", "--time 1.2 --mirror-tilt 15"),
];

fn precision_table(device: &DeviceArgs) -> Result<String> {
    use planar_reflector::precision::depth_steps;
    use std::fmt::Write as _;
    let (width, height) = (430u32, 270u32);
    let ctx = context(device)?;
    let log = ctx.validation_log();
    let mut table = String::new();
    let _ = writeln!(
        table,
        "Depth precision at the reflected teapot (the mirror image of the lid's apex): the world distance one depth step spans \
         along the view ray, with the ordinary projection P and the oblique P′, and the pixels where \
         the oblique image differs from the clip-distance method's ({width}×{height}, MSAA 4, stage 4).\n\n\
         Made by `reflector precision --out docs/precision.md` on {}.\n",
        ctx.gpu.name
    );
    let _ = writeln!(
        table,
        "| case | `render` flags | auto method | ρ | D24 step, P | D24 step, P′ | D32F step, P | D32F step, P′ | differing px, D24 | differing px, D32F |\n\
         | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    let mut renderers = Vec::new();
    for format in [DepthFormat::D24S8, DepthFormat::D32S8] {
        let settings = OffscreenSettings {
            width,
            height,
            samples: 4,
            depth_format: Some(format),
            stencil_readback: false,
        };
        let assets = SceneAssets::load(&Scene::default())?;
        renderers.push(OffscreenRenderer::new(ctx.clone(), settings, &assets)?);
    }
    let sci = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2e}"));
    for (name, flags) in PRECISION_CASES {
        let argv = ["reflector", "render", "--out", "unused.png"]
            .into_iter()
            .chain(flags.split_whitespace());
        let Some(Command::Render(args)) = Cli::try_parse_from(argv)?.command else {
            unreachable!("the cases are render flags");
        };
        let f = &args.frame;
        let frame = f.load()?;
        let aspect = width as f32 / height as f32;
        let state = FrameState::new(&frame.scene, Stage::Oblique, f.time, aspect);
        let method = renderers[0].clip_method(&state);
        let steps = depth_steps(&frame.scene, f.time, aspect);
        let mut differing = Vec::new();
        for renderer in &mut renderers {
            if state.mirrored_oblique.is_none() || !state.mirror_in_front {
                differing.push("n/a".to_string());
                continue;
            }
            let oblique = renderer
                .render_frame(
                    &state
                        .clone()
                        .with_clip(ClipChoice::Forced(ClipMethod::Oblique)),
                )?
                .color;
            let clipped = renderer
                .render_frame(
                    &state
                        .clone()
                        .with_clip(ClipChoice::Forced(ClipMethod::ClipDistance)),
                )?
                .color;
            let n = oblique
                .pixels()
                .zip(clipped.pixels())
                .filter(|(a, b)| a != b)
                .count();
            differing.push(n.to_string());
        }
        let _ = writeln!(
            table,
            "| {name} | `{flags}` | {} | {} | {} | {} | {} | {} | {} | {} |",
            method.map_or("no reflection", ClipMethod::name),
            state
                .oblique_conditioning
                .map_or("n/a".to_string(), |r| format!("{r:.3}")),
            sci(Some(steps.ordinary_d24)),
            sci(steps.oblique_d24),
            sci(Some(steps.ordinary_d32f)),
            sci(steps.oblique_d32f),
            differing[0],
            differing[1],
        );
    }
    drop(renderers);
    drop(ctx);
    if let Some(first) = log.errors().first() {
        bail!("the validation layer reported an error: {first}");
    }
    Ok(table)
}

fn run(cli: Cli) -> Result<()> {
    // No command is the window with its defaults; without a display, the default frame rendered
    // offscreen, so that a first run on a server still does the main job (the README says why).
    let command = match cli.command {
        Some(command) => command,
        None => default_command(),
    };
    match command {
        Command::Window(args) => window(args),
        Command::Render(args) => render(args),
        Command::Compare(args) => compare_backends(args),
        Command::Info(args) => info(args),
        Command::Bench(args) => bench(args),
        Command::Precision { out, device } => {
            let table = precision_table(&device)?;
            match out {
                Some(path) => {
                    write_atomically(&path, table.as_bytes())
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    println!("wrote {}", path.display());
                }
                None => print!("{table}"),
            }
            Ok(())
        }
        Command::Teapot { level, out } => {
            let obj = teapot::to_obj(&teapot::tessellate(level), level);
            write_atomically(&out, obj.as_bytes())
                .with_context(|| format!("cannot write {}", out.display()))?;
            println!("wrote {} (level {level})", out.display());
            Ok(())
        }
        Command::Texture { size, out } => {
            write_png(&out, &texture::marble(size))?;
            println!("wrote {} ({size}x{size})", out.display());
            Ok(())
        }
    }
}

/// Where `reflector` with no command writes its frame when there is no display.
const HEADLESS_FRAME: &str = "frame.png";

/// The command `reflector` alone runs: the window, or without a display an offscreen render of
/// the default frame into [`HEADLESS_FRAME`], said in one line.
fn default_command() -> Command {
    let argv: &[&str] = match planar_reflector::window::check_display() {
        Ok(()) => &["reflector", "window"],
        Err(_) => {
            eprintln!(
                "reflector: no display (DISPLAY and WAYLAND_DISPLAY are unset), so no window: \
                 rendering the default frame to {HEADLESS_FRAME} instead \
                 (`xvfb-run -a reflector` opens the window on a virtual display)"
            );
            &["reflector", "render", "--out", HEADLESS_FRAME]
        }
    };
    Cli::parse_from(argv)
        .command
        .expect("the default command parses")
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("planar_reflector=info,reflector=info"),
    )
    .format_target(false)
    .init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("reflector: {err:#}");
            ExitCode::FAILURE
        }
    }
}
