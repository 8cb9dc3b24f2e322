//! The command line's arguments: what each command takes, parsed and checked by clap. The
//! scene, stage and assets the frame flags ask for are loaded in `frame_load`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::DVec3;

use super::parsers::*;
use planar_reflector::frame::MAX_DEPTH;
use planar_reflector::lod;
use planar_reflector::scene::{self, ClipChoice, ClipMethod};
use planar_reflector::texture_filter::TextureFilter;
use planar_reflector::{reference, teapot};

#[derive(Args)]
pub(crate) struct DeviceArgs {
    /// Use the first device whose name contains this (case-insensitive).
    #[arg(long, value_name = "NAME-SUBSTRING")]
    pub(crate) gpu: Option<String>,
    /// Enable VK_LAYER_KHRONOS_validation with synchronization validation (default in debug
    /// builds; REFLECTOR_VALIDATION=1 turns it on for every command, as the tests do); any
    /// validation error makes the command fail.
    #[arg(long, env = "REFLECTOR_VALIDATION", value_parser = clap::builder::BoolishValueParser::new())]
    pub(crate) validation: bool,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum DepthFormatArg {
    D24s8,
    D32s8,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum Backend {
    Vulkan,
    Wgpu,
    /// The CPU ray tracer of the same scene, the ground truth (see --spp).
    Reference,
}

/// The reference renderer's settings.
#[derive(Args)]
pub(crate) struct ReferenceArgs {
    /// Reference: samples per pixel, a square (n × n stratified).
    #[arg(long, default_value_t = reference::DEFAULT_SPP, value_parser = parse_spp)]
    pub(crate) spp: u32,
    /// Reference: the jitter's seed (the same seed gives the same image).
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Reference: the teapot's tessellation for the ray search (normals come from the patches).
    #[arg(long, default_value_t = reference::DEFAULT_LEVEL, value_parser = clap::value_parser!(u32).range(1..=512))]
    pub(crate) reference_level: u32,
}

impl ReferenceArgs {
    pub(crate) fn options(&self) -> reference::ReferenceOptions {
        reference::ReferenceOptions {
            spp: self.spp,
            seed: self.seed,
        }
    }
}

/// What frame to draw: shared by `render` and `compare`.
#[derive(Args)]
pub(crate) struct FrameArgs {
    /// The seed's part: 1 mirror, 2 blend, 3 stencil, 4 oblique clipping.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub(crate) stage: u32,
    /// Animation time in seconds.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub(crate) time: f32,
    #[arg(long, default_value = "860x540", value_parser = parse_size, value_name = "WxH")]
    pub(crate) size: (u32, u32),
    /// MSAA sample count (lavapipe: 1 or 4).
    #[arg(long, default_value_t = 4)]
    pub(crate) msaa: u32,
    /// A scene file (TOML; see assets/seed.toml) in place of the seed's scene. The other flags
    /// then change that scene.
    #[arg(long, value_name = "FILE.toml", conflicts_with = "teapots")]
    pub(crate) scene: Option<PathBuf>,
    /// The seed's scene with N jumping teapots on a grid over the mirror (1 to 100000), for
    /// benchmarks.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=scene::MAX_TEAPOTS as i64))]
    pub(crate) teapots: Option<u32>,
    /// OBJ mesh in place of the teapot (every object that draws the teapot draws it).
    #[arg(long, value_name = "FILE.obj")]
    pub(crate) mesh: Option<PathBuf>,
    /// The teapot's tessellation level (quads per patch side; the committed mesh is level 10),
    /// for every object that draws the teapot.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=64))]
    pub(crate) teapot_level: Option<u32>,
    /// Scale and move the --mesh so that its bounds sit where the teapot's do.
    #[arg(long, requires = "mesh")]
    pub(crate) fit: bool,
    /// PNG or JPEG ground texture in place of assets/ground.png.
    #[arg(long, value_name = "FILE")]
    pub(crate) texture: Option<PathBuf>,
    /// The teapot's tessellation: as loaded (level 10, or --teapot-level), or chosen per object
    /// and per view so that its geometric error on screen stays within --lod-budget pixels (a
    /// reflection's budget divided by the 1 − alpha of the mirrors it is seen through).
    #[arg(long, value_enum, default_value = "fixed")]
    pub(crate) lod: LodArg,
    /// --lod auto's budget in pixels.
    #[arg(long, default_value_t = lod::DEFAULT_BUDGET_PX, value_parser = parse_budget, value_name = "PX")]
    pub(crate) lod_budget: f64,
    /// Fresnel-weighted blending: the reflection's weight follows Schlick's approximation with
    /// F0 = 1 − alpha, so it strengthens toward glancing angles (alpha is the texture's weight
    /// seen straight on).
    #[arg(long)]
    pub(crate) fresnel: bool,
    /// Ground alpha, 0 to 1.
    #[arg(long, value_parser = parse_unit)]
    pub(crate) alpha: Option<f32>,
    /// A rough mirror, 0 (sharp) to 1: the reflection blurred by a glossy lobe of R × 0.2 rad,
    /// sharp where objects touch the mirror and wider with their height above it. Needs
    /// --method texture (the blur is a pyramid of the reflection texture).
    #[arg(long, value_parser = parse_unit, value_name = "R")]
    pub(crate) roughness: Option<f32>,
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub(crate) eye: Option<DVec3>,
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub(crate) look_at: Option<DVec3>,
    /// Vertical field of view in degrees.
    #[arg(long, value_parser = parse_fov, value_name = "DEG")]
    pub(crate) fov: Option<f32>,
    /// Near and far plane distances; the seed's are 0.1 and 50.
    #[arg(long, value_parser = parse_positive, value_name = "D")]
    pub(crate) near: Option<f32>,
    #[arg(long, value_parser = parse_positive, value_name = "D")]
    pub(crate) far: Option<f32>,
    /// The first object's position (its jump is added to y).
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub(crate) teapot: Option<DVec3>,
    #[arg(long, value_parser = parse_positive, value_name = "S")]
    pub(crate) teapot_scale: Option<f32>,
    /// The mirror's width (x) and depth (−z) from its near-left corner; the seed's is 4x4.
    #[arg(long, value_parser = parse_mirror_size, value_name = "WxD")]
    pub(crate) mirror_size: Option<(f32, f32)>,
    /// Tilt the mirror about its near edge by this many degrees (far edge up).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = parse_tilt)]
    pub(crate) mirror_tilt: Option<f32>,
    /// Move the whole scene (camera, light, mirror, teapot) by this vector.
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub(crate) offset: Option<DVec3>,
    /// How the ground's texture is filtered: bilinear is the seed's (one level); trilinear reads
    /// a mip chain; anisotropic adds up to 16 samples along a grazing footprint. Default: the best
    /// the device has (anisotropic, else trilinear).
    #[arg(long, value_enum, value_name = "FILTER")]
    pub(crate) texture_filter: Option<TextureFilterArg>,
    /// How stage 4 composes the reflection: stencil (the seed's: the reflected objects drawn
    /// into the frame inside a stencil mask) or texture (drawn into a texture of their own, which
    /// the ground samples at each fragment's screen position).
    #[arg(long, value_enum, default_value = "stencil")]
    pub(crate) method: MethodArg,
    /// The texture method's reflection texture size, as a fraction of the frame's (0.25 to 1).
    #[arg(long, default_value_t = 1.0, value_parser = parse_reflection_scale, value_name = "S")]
    pub(crate) reflection_scale: f32,
    /// How stage 4 clips the reflection at the mirror: auto is the oblique near plane, falling
    /// back to clip distances (or discard) where the oblique matrix is ill-conditioned.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) clip: ClipArg,
    /// Levels of reflection stage 4 draws: 1 is the seed's; more draws mirrors seen in mirrors,
    /// each level clipped at the mirror it is seen through (up to 8).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=MAX_DEPTH as i64), value_name = "K")]
    pub(crate) depth: u32,
    /// Where the objects each view cannot show are culled: cpu (the plan tests each object
    /// against each view) or gpu (a compute pass before the frame does, and the draws are
    /// indirect; wgpu draws them from a uniform slot each where the adapter has no
    /// indirect-first-instance). The frame is the same pixel for pixel.
    #[arg(long, value_enum, default_value = "cpu")]
    pub(crate) cull: CullArg,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum IndirectArg {
    FirstInstance,
    Uniform,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ClipArg {
    Auto,
    Oblique,
    ClipDistance,
    Discard,
    None,
}

impl ClipArg {
    pub(crate) fn choice(self) -> ClipChoice {
        match self {
            ClipArg::Auto => ClipChoice::Auto,
            ClipArg::Oblique => ClipChoice::Forced(ClipMethod::Oblique),
            ClipArg::ClipDistance => ClipChoice::Forced(ClipMethod::ClipDistance),
            ClipArg::Discard => ClipChoice::Forced(ClipMethod::Discard),
            ClipArg::None => ClipChoice::Forced(ClipMethod::None),
        }
    }
}

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// Output PNG file (written through a temporary file and a rename).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Depth-stencil format; default D24S8 where supported, else D32S8 (Vulkan backend only:
    /// wgpu's Depth24PlusStencil8 chooses for itself).
    #[arg(long, value_enum)]
    pub(crate) depth_format: Option<DepthFormatArg>,
    #[arg(long, value_enum, default_value = "vulkan")]
    pub(crate) backend: Backend,
    #[command(flatten)]
    pub(crate) reference: ReferenceArgs,
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
}

/// The backend that draws the window.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum WindowBackendArg {
    Vulkan,
    /// wgpu (WebGPU run natively), as `render --backend wgpu` draws.
    Wgpu,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum PresentModeArg {
    Fifo,
    Mailbox,
    Immediate,
}

#[derive(Args)]
pub(crate) struct WindowArgs {
    #[arg(long, value_enum, default_value = "vulkan")]
    pub(crate) backend: WindowBackendArg,
    #[arg(long, value_enum, default_value = "fifo")]
    pub(crate) present_mode: PresentModeArg,
    /// Exit after this many frames.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) frames: Option<u64>,
    /// Save the last frame (without the panel) as this PNG on exit.
    #[arg(long, value_name = "FILE.png")]
    pub(crate) screenshot: Option<PathBuf>,
    /// Screenshots (--screenshot and the S key) include the panel.
    #[arg(long)]
    pub(crate) with_panel: bool,
    /// Start with the animation paused at --time.
    #[arg(long)]
    pub(crate) paused: bool,
    #[arg(long, value_enum)]
    pub(crate) depth_format: Option<DepthFormatArg>,
    /// Scripted checks: step through the four stages, three frames each.
    #[arg(long, hide = true)]
    pub(crate) cycle_stages: bool,
    /// Scripted checks: window sizes to ask for, one every three frames.
    #[arg(long, hide = true, value_delimiter = ',', value_parser = parse_size)]
    pub(crate) resize_sequence: Vec<(u32, u32)>,
    /// Print resident and device memory every N presented frames (a windowed soak).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) memory_every: Option<u64>,
    /// Measure the panel's texture uploads: load a new 512×512 panel texture every N frames and
    /// print the median and largest frame time with and without an upload.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) upload_probe_every: Option<u64>,
    /// Scripted checks: fail the N-th device memory allocation as out of memory.
    #[arg(long, hide = true, value_name = "N")]
    pub(crate) inject_allocation_failure: Option<u64>,
    /// Scripted checks: lose the device at the N-th queue submission and every later one.
    #[arg(long, hide = true, value_name = "N")]
    pub(crate) inject_device_lost: Option<u64>,
    /// Scripted checks: print the view the inputs left (stage, orbit, panel, jump, size) on exit.
    #[arg(long, hide = true)]
    pub(crate) report_view: bool,
    /// Scripted checks: this many out-of-date swapchains, alternately at acquire and present.
    #[arg(long, hide = true, default_value_t = 0)]
    pub(crate) inject_out_of_date: u64,
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
}

#[derive(Args)]
#[command(group(clap::ArgGroup::new("sized").args(["scale", "levels"])))]
pub(crate) struct BenchArgs {
    /// The scene-scale sweep (N teapots) instead of speed against error.
    #[arg(long)]
    pub(crate) scale: bool,
    /// The cost of each level of reflection: --scene (default: the hall of mirrors,
    /// assets/scenes/facing-mirrors.toml) at --depth 1, 2, … up to --max-depth.
    #[arg(long, conflicts_with = "scale")]
    pub(crate) levels: bool,
    /// Draws the plot of a speed-against-error sweep again from the sweep.csv it wrote (its
    /// device named by the sweep.md beside it), into --out/sweep.png, measuring nothing.
    #[arg(long, value_name = "FILE.csv", conflicts_with_all = ["scale", "levels"])]
    pub(crate) replot: Option<PathBuf>,
    /// --levels: the deepest depth measured (6, or 4 with --quick).
    #[arg(long, requires = "levels", value_parser = clap::value_parser!(u32).range(1..=MAX_DEPTH as i64), value_name = "K")]
    pub(crate) max_depth: Option<u32>,
    /// A small sweep of a few settings (speed against error: 430x270, levels 4 and 10, 20
    /// frames, 16 spp; --scale: N = 1 and 100, 50 frames).
    #[arg(long)]
    pub(crate) quick: bool,
    /// Speed against error (and --levels): a scene file (TOML) in place of the seed's scene.
    #[arg(long, value_name = "FILE.toml", conflicts_with = "scale")]
    pub(crate) scene: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) reference: ReferenceArgs,
    /// Folder for the CSV, Markdown and PNG files (created if missing).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Timed frames per setting (speed against error: 100, or 20 with --quick; --scale: 200,
    /// or 50 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub(crate) frames: Option<u32>,
    /// --scale: teapot counts to sweep, comma-separated.
    #[arg(long, requires = "scale", value_delimiter = ',', value_name = "N,N,...", value_parser = clap::value_parser!(u32).range(1..=scene::MAX_TEAPOTS as i64))]
    pub(crate) counts: Vec<u32>,
    /// --scale: where the objects are culled, each a setting of its own (comma-separated).
    #[arg(
        long,
        requires = "scale",
        value_enum,
        value_delimiter = ',',
        value_name = "cpu,gpu",
        default_value = "cpu,gpu"
    )]
    pub(crate) cull: Vec<CullArg>,
    /// --scale: the teapot at --level (fixed) or at the levels --lod auto picks per view
    /// (auto, the default budget), each a setting of its own (comma-separated).
    #[arg(
        long,
        requires = "scale",
        value_enum,
        value_delimiter = ',',
        value_name = "fixed,auto",
        default_value = "fixed"
    )]
    pub(crate) lod: Vec<LodArg>,
    /// --scale: how stage 4 clips the reflection at the mirror (oblique, clip-distance, discard
    /// or none; auto is not a setting: the sweep times one method).
    #[arg(
        long = "clip",
        requires = "scale",
        value_enum,
        default_value = "oblique",
        value_name = "METHOD"
    )]
    pub(crate) scale_clip: ClipArg,
    /// --scale: where wgpu's GPU-culled draws find their first instance: in the indirect
    /// command (first-instance, where the adapter has indirect-first-instance) or in a uniform
    /// slot each draw binds (uniform: the fallback of adapters without it).
    #[arg(
        long,
        requires = "scale",
        value_enum,
        default_value = "first-instance",
        value_name = "WHERE"
    )]
    pub(crate) wgpu_indirect: IndirectArg,
    /// --scale: --lod auto's budget in pixels.
    #[arg(long, requires = "scale", default_value_t = lod::DEFAULT_BUDGET_PX, value_parser = parse_budget, value_name = "PX")]
    pub(crate) lod_budget: f64,
    /// --scale: the teapot's tessellation level (10 is the committed asset).
    #[arg(long, requires = "scale", default_value_t = teapot::DEFAULT_LEVEL, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub(crate) level: u32,
    /// The frame size: --scale and --levels 860x540 unless given; speed against error, one size
    /// in place of its three (or the quick sweep's one).
    #[arg(long, value_parser = parse_size, value_name = "WxH")]
    pub(crate) size: Option<(u32, u32)>,
    /// --scale and --levels: the sample count.
    #[arg(long, requires = "sized", default_value_t = 4)]
    pub(crate) msaa: u32,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// What to compare the Vulkan renderer with: the wgpu renderer, or (both backends against)
    /// the ray-traced reference.
    #[arg(long, value_enum, default_value = "wgpu")]
    pub(crate) against: Against,
    #[command(flatten)]
    pub(crate) reference: ReferenceArgs,
    /// Frames timed per backend, after two warm-up frames; times are medians.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub(crate) frames: u32,
    /// Write |Vulkan − wgpu| ×16 (with --against reference: |Vulkan − reference| ×16) here (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub(crate) diff: Option<PathBuf>,
    /// Write the Vulkan frame compared here (PNG): the frame `render` draws with the same flags.
    #[arg(long, value_name = "FILE.png")]
    pub(crate) frame_out: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub(crate) json: bool,
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum Against {
    Wgpu,
    Reference,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum CullArg {
    Cpu,
    Gpu,
}

impl CullArg {
    pub(crate) fn cull(self) -> planar_reflector::plan::Cull {
        match self {
            CullArg::Cpu => planar_reflector::plan::Cull::Cpu,
            CullArg::Gpu => planar_reflector::plan::Cull::Gpu,
        }
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum MethodArg {
    Stencil,
    Texture,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum TextureFilterArg {
    Bilinear,
    Trilinear,
    Anisotropic,
}

impl TextureFilterArg {
    pub(crate) fn filter(self) -> TextureFilter {
        match self {
            TextureFilterArg::Bilinear => TextureFilter::Bilinear,
            TextureFilterArg::Trilinear => TextureFilter::Trilinear,
            TextureFilterArg::Anisotropic => TextureFilter::Anisotropic,
        }
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum LodArg {
    /// Every object draws its mesh as loaded.
    Fixed,
    /// The teapot's tessellation chosen per object and per pass from its size on screen.
    Auto,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use planar_reflector::frame_spec::FrameSpec;

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        frame: FrameArgs,
    }

    fn load(args: &[&str]) -> FrameSpec {
        let mut all = vec!["reflector"];
        all.extend_from_slice(args);
        Flags::try_parse_from(all).unwrap().frame.load().unwrap()
    }

    /// `--offset` moves everything the scene places, by exactly the offset (in f64, which an
    /// offset that f32 cannot hold needs), mirrors of a scene file included.
    #[test]
    fn offset_moves_every_placement() {
        let offset = DVec3::new(1e7 + 0.43, -5e6 - 0.17, 3e6 + 0.89);
        let scene = planar_reflector::assets::asset_dir().join("scenes/floor-and-wall.toml");
        let scene = scene.to_str().unwrap();
        let base = load(&["--scene", scene]).scene;
        let moved = load(&[
            "--scene",
            scene,
            "--offset",
            "10000000.43,-5000000.17,3000000.89",
        ])
        .scene;
        let shift = |a: DVec3, b: DVec3| ((b - a) - offset).abs().max_element();
        let mut shifts = vec![
            shift(base.camera.eye, moved.camera.eye),
            shift(base.camera.look_at, moved.camera.look_at),
            shift(base.light.position, moved.light.position),
        ];
        assert!(base.mirror_count() > 1);
        for i in 0..base.mirror_count() {
            shifts.push(shift(base.mirror(i).origin, moved.mirror(i).origin));
            assert_eq!(base.mirror(i).u_edge, moved.mirror(i).u_edge);
        }
        for (a, b) in base.objects.iter().zip(&moved.objects) {
            shifts.push(shift(a.position, b.position));
        }
        assert!(shifts.iter().all(|&s| s < 1e-8), "{shifts:?}");
    }

    /// A position past `MAX_COORDINATE` is refused by the flag's parser.
    #[test]
    fn a_position_too_far_is_refused() {
        let err = Flags::try_parse_from(["reflector", "--eye", "2e9,0,0"])
            .err()
            .unwrap();
        assert!(
            err.to_string().contains("within 1e9 of the origin"),
            "{err}"
        );
    }
}
