//! Every frame flag reaches every command that measures a frame. The flags are walked from
//! `reflector render --help`, so a flag added without a case here fails the test; for each one,
//! `render`, `compare --against reference --frame-out` and `compare --against wgpu --frame-out`
//! must write the same image (the frame a measuring command measures is the frame `render`
//! draws), and that image must differ from the frame drawn without the flag (the flag changes
//! the frame), but for `--offset`, whose frame is the same by design. The speed-against-error sweep's rows are
//! held to `render` with each setting's flags in `the_sweep_measures_what_render_draws`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::common;
use crate::common::{run_reflector, scratch_path};
use image::RgbaImage;
use planar_reflector::backend::vulkan::vk::DepthFormat;
use planar_reflector::bench::setting::{Backend, Hundredths, Level, Setting};
use planar_reflector::bench::sweep::{self, References, SweepOptions};
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::scene::{ClipMethod, Scene};
use planar_reflector::texture_filter::TextureFilter;

const SIZE: &str = "96x60";

/// Flags of `render` that are not the frame's, and where they are covered.
const NOT_FRAME_FLAGS: [(&str, &str); 9] = [
    ("--out", "where the image goes"),
    (
        "--backend",
        "which renderer: the backends' agreement is tests/backends.rs'",
    ),
    (
        "--depth-format",
        "the Vulkan target's format: the sweep's D32S8 row is checked below",
    ),
    ("--spp", "the reference's samples"),
    ("--seed", "the reference's jitter"),
    ("--reference-level", "the reference's tessellation"),
    ("--gpu", "which device"),
    ("--validation", "on in every run here"),
    ("--help", "help"),
];

/// A flag's case: the arguments that set it (with what it needs), the frame it is compared
/// with (the same arguments without the flag), and whether the reference comparison takes it
/// (the reference renders stage 4 only).
struct Case {
    flag: &'static str,
    args: Vec<String>,
    without: Vec<String>,
    against_reference: bool,
    changes_the_frame: bool,
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| a.to_string()).collect()
}

fn case(flag: &'static str, args: &[&str]) -> Case {
    Case {
        flag,
        args: strings(args),
        without: Vec::new(),
        against_reference: true,
        changes_the_frame: true,
    }
}

/// A case whose flag needs `context` to show: compared with the frame of `context` alone.
fn case_in(flag: &'static str, args: &[&str], context: &[&str]) -> Case {
    let mut all = strings(args);
    all.extend(strings(context));
    Case {
        without: strings(context),
        args: all,
        ..case(flag, &[])
    }
}

fn scene(name: &str) -> String {
    common::scene_path(name).display().to_string()
}

fn cases(texture: &Path) -> Vec<Case> {
    let texture = texture.to_str().unwrap();
    let cube = scene("cube.obj");
    let (wall, hall) = (scene("wall-mirror.toml"), scene("facing-mirrors.toml"));
    vec![
        Case {
            against_reference: false,
            ..case_in("--stage", &["--stage", "2"], &["--time", "0.2"])
        },
        case("--time", &["--time", "1.1"]),
        case("--size", &["--size", "80x50"]),
        case("--msaa", &["--msaa", "1"]),
        case("--scene", &["--scene", &wall]),
        case("--teapots", &["--teapots", "4"]),
        case("--mesh", &["--mesh", &cube]),
        case_in("--fit", &["--fit"], &["--mesh", &cube]),
        case("--teapot-level", &["--teapot-level", "2"]),
        case("--texture", &["--texture", texture]),
        case("--lod", &["--lod", "auto"]),
        case_in("--lod-budget", &["--lod-budget", "8"], &["--lod", "auto"]),
        case("--fresnel", &["--fresnel"]),
        case("--alpha", &["--alpha", "0.2"]),
        case_in(
            "--roughness",
            &["--roughness", "0.6"],
            &["--method", "texture"],
        ),
        case("--eye", &["--eye", "0.6,0.4,1.3"]),
        case("--look-at", &["--look-at", "0.4,-0.6,-3"]),
        case("--fov", &["--fov", "45"]),
        case("--near", &["--near", "2.5"]),
        case("--far", &["--far", "4.5"]),
        case("--teapot", &["--teapot", "0.6,0,-2.6"]),
        case("--teapot-scale", &["--teapot-scale", "0.4"]),
        case("--mirror-size", &["--mirror-size", "2x3"]),
        case("--mirror-tilt", &["--mirror-tilt", "12"]),
        Case {
            changes_the_frame: false,
            ..case("--offset", &["--offset", "4096,-2048,1024"])
        },
        // The GPU's culling draws the CPU-culled frame, pixel for pixel (tests/gpu_culling.rs).
        Case {
            changes_the_frame: false,
            ..case_in("--cull", &["--cull", "gpu"], &["--teapots", "9"])
        },
        case("--texture-filter", &["--texture-filter", "bilinear"]),
        case("--method", &["--method", "texture"]),
        case_in(
            "--reflection-scale",
            &["--reflection-scale", "0.25"],
            &["--method", "texture"],
        ),
        case_in("--clip", &["--clip", "none"], &["--time", "0.2"]),
        case_in(
            "--depth",
            &["--depth", "3"],
            &["--scene", &hall, "--time", "1.2"],
        ),
    ]
}

/// The long flags `--help` lists.
fn help_flags(command: &str) -> Vec<String> {
    let output = run_reflector(&[command, "--help"]);
    assert!(output.status.success());
    String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .filter_map(|line| {
            let line = line.trim_start();
            let line = line.strip_prefix("-h, ").unwrap_or(line);
            line.starts_with("--").then(|| {
                line.split(|c: char| c.is_whitespace() || c == '=' || c == '<')
                    .next()
                    .unwrap()
                    .to_string()
            })
        })
        .collect()
}

/// Runs `reflector` with `args`, requiring success, and reads the PNG it wrote to `out`.
fn image_from(args: &[String], out: &Path) -> RgbaImage {
    image_and_output(args, out).0
}

/// [`image_from`], and what the command printed.
fn image_and_output(args: &[String], out: &Path) -> (RgbaImage, String) {
    let _ = std::fs::remove_file(out);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let output = run_reflector(&args);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    (image::open(out).unwrap().to_rgba8(), stdout)
}

/// `command`'s arguments for a case: the case's own, then the size and validation unless given.
fn command_args(command: &[&str], case: &[String], out_flag: &str, out: &Path) -> Vec<String> {
    let mut args: Vec<String> = command.iter().map(|a| a.to_string()).collect();
    args.extend(case.iter().cloned());
    if !case.iter().any(|a| a == "--size") {
        args.extend(["--size".into(), SIZE.into()]);
    }
    args.extend([
        "--validation".into(),
        out_flag.into(),
        out.display().to_string(),
    ]);
    args
}

/// The frames `render`, and each kind of `compare`, draw for `case`.
fn frames_of(name: &str, case: &[String], against_reference: bool) -> Vec<(String, RgbaImage)> {
    let out = |what: &str| scratch_path("frame-flags", &format!("{name}-{what}.png"));
    let mut frames = vec![(
        "render".to_string(),
        image_from(
            &command_args(&["render"], case, "--out", &out("render")),
            &out("render"),
        ),
    )];
    let wgpu = command_args(
        &["compare", "--against", "wgpu", "--frames", "1", "--json"],
        case,
        "--frame-out",
        &out("wgpu"),
    );
    let (vulkan, json) = image_and_output(&wgpu, &out("wgpu"));
    frames.push(("compare --against wgpu".into(), vulkan.clone()));
    // The wgpu frame, through its difference from the Vulkan one: on lavapipe no pixel of the
    // two differs by more than 2/255 (MSAA resolves at edges may by that), so a flag wgpu alone
    // dropped shows here.
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    if json["fraction_over_2_255"].as_f64() != Some(0.0) || json["stencil_identical"] != true {
        frames.push(("wgpu's frame in compare".into(), RgbaImage::new(1, 1)));
    }
    if against_reference {
        let compare = ["compare", "--against", "reference", "--frames", "1"];
        let mut reference = command_args(&compare, case, "--frame-out", &out("reference"));
        reference.extend(["--spp", "1", "--reference-level", "4"].map(String::from));
        frames.push((
            "compare --against reference".into(),
            image_from(&reference, &out("reference")),
        ));
    }
    frames
}

fn write_texture() -> PathBuf {
    let path = scratch_path("frame-flags", "checker.png");
    let checker = RgbaImage::from_fn(8, 8, |x, y| {
        let v = if (x + y) % 2 == 0 { 230 } else { 30 };
        image::Rgba([v, 255 - v, 90, 255])
    });
    checker.save(&path).unwrap();
    path
}

#[test]
fn every_frame_flag_reaches_what_compare_measures() {
    let texture = write_texture();
    let cases = cases(&texture);
    let covered: Vec<&str> = cases
        .iter()
        .map(|c| c.flag)
        .chain(NOT_FRAME_FLAGS.iter().map(|(f, _)| *f))
        .collect();
    let flags = help_flags("render");
    assert!(flags.len() > 30, "render --help listed {flags:?}");
    let missing: Vec<&String> = flags
        .iter()
        .filter(|f| !covered.contains(&f.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "frame flags without a case: {missing:?}"
    );
    let stale: Vec<&&str> = covered
        .iter()
        .filter(|f| !flags.iter().any(|g| g == **f))
        .collect();
    assert!(
        stale.is_empty(),
        "cases for flags render does not take: {stale:?}"
    );

    // Each frame without its flag once, however many cases compare with it.
    let mut baselines: Vec<&Vec<String>> = cases.iter().map(|c| &c.without).collect();
    baselines.sort();
    baselines.dedup();
    let baselines: HashMap<&Vec<String>, RgbaImage> = in_two_halves(&baselines, |args| {
        let name = format!("without-{}", args.join("_").replace(['/', '.'], "-"));
        let out = scratch_path("frame-flags", &format!("{name}.png"));
        vec![(
            *args,
            image_from(&command_args(&["render"], args, "--out", &out), &out),
        )]
    })
    .into_iter()
    .collect();
    let failures = in_two_halves(&cases, |case| check_case(case, &baselines[&case.without]));
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `f` of every item, the two halves of `items` on a thread each, in order.
fn in_two_halves<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> Vec<R> + Sync) -> Vec<R> {
    let f = &f;
    std::thread::scope(|scope| {
        let workers: Vec<_> = items
            .chunks(items.len().div_ceil(2))
            .map(|chunk| scope.spawn(move || chunk.iter().flat_map(f).collect::<Vec<_>>()))
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    })
}

/// What is wrong with `case`: a command that measures another frame than `render` draws, or a
/// flag that does not change the frame (or changes the one it must not) against `without`, the
/// frame drawn without it.
fn check_case(case: &Case, without: &RgbaImage) -> Vec<String> {
    let name = case.flag.trim_start_matches('-');
    let frames = frames_of(name, &case.args, case.against_reference);
    let (_, drawn) = &frames[0];
    let mut failures: Vec<String> = frames[1..]
        .iter()
        .filter(|(_, image)| image != drawn)
        .map(|(command, _)| {
            format!(
                "{} {:?}: {command} measures another frame than render draws",
                case.flag, case.args
            )
        })
        .collect();
    let same_size = drawn.dimensions() == without.dimensions();
    let differs = !same_size || common::off_by_more_than(drawn, without, 2) > 0;
    if differs != case.changes_the_frame {
        failures.push(format!(
            "{} {:?}: the frame {} the one without the flag",
            case.flag,
            case.args,
            if differs { "differs from" } else { "equals" }
        ));
    }
    failures
}

/// The sweep's rows are the frames `render` draws with each setting's flags: one setting per
/// axis the sweep varies, each measured by `sweep::measure_row` (what `bench` runs per row) and
/// rendered by the binary with `Setting::render_flags`.
#[test]
fn the_sweep_measures_what_render_draws() {
    let settings = one_setting_per_sweep_axis();
    let options = SweepOptions {
        frames: 1,
        warmup: 0,
        reference: planar_reflector::reference::ReferenceOptions { spp: 1, seed: 0 },
        reference_level: 4,
        ..SweepOptions::quick()
    };
    let scene = Scene::default();
    let base = FrameSpec::new(scene.clone(), common::assets_of(&scene)).unwrap();
    let measured: Vec<RgbaImage> = common::with_validated_context(|ctx: &Arc<_>| {
        let mut references = References::new(&base, options.reference_level).unwrap();
        settings
            .iter()
            .map(|s| {
                sweep::measure_row(ctx, true, &options, &base, s, &mut references)
                    .unwrap()
                    .rendered
                    .image
            })
            .collect()
    });
    for (setting, image) in settings.iter().zip(&measured) {
        let drawn = drawn_by_render(setting, options.time);
        assert!(
            &drawn == image,
            "{}: the sweep measures another frame than `render {}` draws",
            setting.label(),
            setting.render_flags().join(" ")
        );
    }
}

/// The settings the sweep test measures: the seed's at 96 × 60, and one changing each axis the
/// sweep varies (backend, samples, level, depth format, clip, filter, method and its options).
fn one_setting_per_sweep_axis() -> [Setting; 8] {
    let at = Setting {
        width: 96,
        height: 60,
        ..Setting::DEFAULT
    };
    [
        at,
        Setting {
            backend: Backend::Wgpu,
            depth_format: None,
            clip: ClipMethod::Discard,
            ..at
        },
        Setting {
            samples: 1,
            level: Level::Fixed(4),
            ..at
        },
        Setting {
            level: Level::AUTO,
            ..at
        },
        Setting {
            depth_format: Some(DepthFormat::D32S8),
            clip: ClipMethod::ClipDistance,
            ..at
        },
        Setting {
            texture_filter: TextureFilter::Trilinear,
            ..at
        },
        Setting {
            method: ReflectionMethod::Texture,
            reflection_scale: Hundredths(50),
            ..at
        },
        Setting {
            method: ReflectionMethod::Texture,
            roughness: Hundredths(50),
            ..at
        },
    ]
}

/// The frame the binary's `render` draws at `time` with `setting`'s flags, validation on.
fn drawn_by_render(setting: &Setting, time: f32) -> RgbaImage {
    let out = scratch_path("frame-flags", &format!("sweep-{}.png", setting.label()));
    let mut args = vec!["render".to_string(), "--time".into(), time.to_string()];
    args.extend(setting.render_flags());
    args.extend([
        "--validation".into(),
        "--out".into(),
        out.display().to_string(),
    ]);
    image_from(&args, &out)
}
