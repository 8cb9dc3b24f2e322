//! `reflector`: renders the planar-reflector scene. The arguments and commands live in `cli`.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand};

use planar_reflector::output::{write_atomically, write_png};
use planar_reflector::{teapot, texture};

use cli::args::*;
use cli::commands::*;
use cli::precision::precision_table;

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
    /// Render many offscreen frames with validation on, reporting resident and device memory
    /// every --every frames (a leak shows as growth).
    Soak(cli::soak::SoakArgs),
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
        Command::Soak(args) => cli::soak::soak(args),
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

/// libwayland-client prints `error: XDG_RUNTIME_DIR is invalid or not set in the environment`
/// whenever a library probes for a Wayland display (wgpu's Vulkan instance does) without that
/// variable, which a user reads as a failure. Without `WAYLAND_DISPLAY` there is no compositor
/// to reach anyway, so give the probe a private, empty runtime directory (mode 0700, ours): it
/// then finds no socket and fails silently. Called first thing, while the process has one thread.
fn quiet_wayland_probe() {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let set = |name: &str| std::env::var_os(name).is_some_and(|v| !v.is_empty());
    if set("XDG_RUNTIME_DIR") || set("WAYLAND_DISPLAY") {
        return;
    }
    let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("reflector-runtime-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    // Only a directory that is ours and private, never one someone else prepared.
    let private = std::fs::symlink_metadata(&dir)
        .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
    if private {
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

fn main() -> ExitCode {
    quiet_wayland_probe();
    // The wgpu renderer's validation capture wraps the logger, so that the Khronos layer's
    // messages on its device fail the command as they fail the tests.
    let logger = env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("planar_reflector=info,reflector=info"),
    )
    .format_target(false)
    .build();
    let level = logger.filter();
    #[cfg(feature = "wgpu")]
    planar_reflector::backend::wgpu::install_logger(Some(Box::new(logger)), level);
    #[cfg(not(feature = "wgpu"))]
    if log::set_boxed_logger(Box::new(logger)).is_ok() {
        log::set_max_level(level);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("reflector: {err:#}");
            ExitCode::FAILURE
        }
    }
}
