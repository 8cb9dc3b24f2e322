//! The `reflector` binary: it renders, and it meets bad input with one clear line, a non-zero
//! exit and no output file. Every render runs with `--validation`.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{run_reflector, scratch_path};

fn reflector(args: &[&str]) -> Output {
    run_reflector(args)
}

fn scratch(name: &str) -> PathBuf {
    scratch_path("cli", name)
}

/// Fails with exactly one line on stderr that contains `needle`, and writes no `out`.
fn assert_refused(args: &[&str], out: &Path, needle: &str) {
    let output = reflector(args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{args:?} succeeded");
    assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?} printed {lines:?}");
    assert!(
        lines[0].contains(needle),
        "{args:?}: {stderr:?} lacks {needle:?}"
    );
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn renders_a_png_with_the_requested_size() {
    let out = scratch("small.png");
    let output = reflector(&[
        "render",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "96x64",
        "--msaa",
        "1",
        "--stage",
        "3",
        "--time",
        "1.4",
        "--validation",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let image = image::open(&out).unwrap();
    assert_eq!((image.width(), image.height()), (96, 64));
}

#[test]
fn bad_input_gets_one_line_and_no_file() {
    let out = scratch("refused.png");
    let o = out.to_str().unwrap();
    let corrupt = scratch("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let corrupt_obj = scratch("corrupt.obj");
    std::fs::write(&corrupt_obj, b"v 0 0 0\nf 1 2 3\n").unwrap();
    let v = "--validation";
    assert_refused(&["render", "--out", o, "--msaa", "3", v], &out, "--msaa 3");
    assert_refused(
        &["render", "--out", o, "--mesh", "/nonexistent.obj"],
        &out,
        "no such mesh file",
    );
    assert_refused(
        &[
            "render",
            "--out",
            o,
            "--mesh",
            corrupt_obj.to_str().unwrap(),
        ],
        &out,
        "corrupt.obj",
    );
    assert_refused(
        &["render", "--out", o, "--texture", corrupt.to_str().unwrap()],
        &out,
        "corrupt.png",
    );
    assert_refused(
        &["render", "--out", o, "--texture", "/nonexistent.png"],
        &out,
        "no such texture file",
    );
    assert_refused(
        &["render", "--out", "/nonexistent/dir/x.png", v],
        &out,
        "does not exist",
    );
    assert_refused(
        &["render", "--out", "frame.bmp"],
        Path::new("frame.bmp"),
        ".png",
    );
    assert_refused(
        &["render", "--out", o, "--gpu", "no-such-gpu"],
        &out,
        "no-such-gpu",
    );
    assert_refused(
        &["render", "--out", o, "--eye", "0,0,-3"],
        &out,
        "must differ",
    );
    assert_refused(&["render", "--out", o, "--eye", "0,5,-3"], &out, "parallel");
}

/// clap's own errors: the error line and its hint, exit code 2.
#[test]
fn malformed_flags_are_usage_errors() {
    let out = scratch("usage.png");
    let o = out.to_str().unwrap();
    for args in [
        &["render", "--out", o, "--size", "0x10"][..],
        &["render", "--out", o, "--size", "wide"],
        &["render", "--out", o, "--stage", "5"],
        &["render", "--out", o, "--alpha", "1.5"],
        &["render", "--out", o, "--eye", "1,2"],
        &["render", "--out", o, "--depth-format", "d16"],
        &["render", "--out", o, "--fov", "180"],
        &["render"],
    ] {
        let output = reflector(args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error:"), "{args:?}: {stderr}");
        assert!(!out.exists());
    }
}

/// The course's own teapot and texture (in ../shared/seed/assets, beside the repository in CI)
/// load through --mesh and --texture. Without that folder the test fails rather than passing
/// unrun.
#[test]
fn renders_the_courses_teapot_and_texture() {
    let seed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/seed/assets");
    let (mesh, texture) = (seed.join("teapot.obj"), seed.join("xamp23.png"));
    assert!(
        mesh.is_file() && texture.is_file(),
        "the course's assets are missing from {} (CI has them beside the repository)",
        seed.display()
    );
    let out = scratch("course.png");
    let output = reflector(&[
        "render",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "215x135",
        "--time",
        "0.25",
        "--mesh",
        mesh.to_str().unwrap(),
        "--texture",
        texture.to_str().unwrap(),
        "--validation",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(image::open(&out).is_ok());
}

#[test]
fn info_lists_the_device_and_its_formats() {
    let output = reflector(&["info", "--validation"]);
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    for needle in ["chosen:", "depth-stencil format:", "MSAA sample counts:"] {
        assert!(stdout.contains(needle), "{stdout}");
    }
}

#[test]
fn the_generators_reproduce_the_committed_assets() {
    let obj = scratch("teapot.obj");
    assert!(reflector(&["teapot", "--out", obj.to_str().unwrap()])
        .status
        .success());
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/teapot.obj");
    assert_eq!(
        std::fs::read(&obj).unwrap(),
        std::fs::read(committed).unwrap()
    );
    let png = scratch("ground.png");
    assert!(reflector(&["texture", "--out", png.to_str().unwrap()])
        .status
        .success());
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/ground.png");
    assert!(image::open(png).unwrap() == image::open(committed).unwrap());
}
