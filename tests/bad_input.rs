//! Bad input of every kind a user can hand the binary: each answer is one line on stderr, exit
//! code 1 (2 for clap's usage errors), no panic and no output file. Files that are odd but valid
//! (a 1×1 texture, a 16-bit or grey PNG) render.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{run_reflector, scene_path, scratch_path};

use image::{ImageBuffer, Luma, Rgb};

fn reflector(args: &[&str]) -> Output {
    run_reflector(args)
}

fn scratch(name: &str) -> PathBuf {
    scratch_path("bad-input", name)
}

fn file(name: &str, bytes: &[u8]) -> String {
    let path = scratch(name);
    std::fs::write(&path, bytes).unwrap();
    path.to_str().unwrap().to_string()
}

/// Fails with exit code `code`, one line on stderr containing `needle`, no panic, no `out`.
fn refused(args: &[&str], out: &Path, code: i32, needle: &str) {
    let output = reflector(args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(code), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    if code == 1 {
        assert_eq!(lines.len(), 1, "{args:?} printed {lines:?}");
    }
    assert!(
        lines.first().is_some_and(|l| l.contains(needle)),
        "{args:?}: {stderr:?} lacks {needle:?}"
    );
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

fn renders(args: &[&str], out: &Path) {
    let output = reflector(args);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.exists());
    let _ = std::fs::remove_file(out);
}

const SMALL: [&str; 4] = ["--size", "64x40", "--msaa", "1"];

fn render_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["render", "--out", out];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    args
}

#[test]
fn bad_meshes_are_refused_by_name() {
    let out = scratch("mesh.png");
    let o = out.to_str().unwrap();
    let cases: [(&str, &[u8], &str); 7] = [
        ("empty.obj", b"", "empty.obj"),
        (
            "no-faces.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
            "no-faces.obj",
        ),
        (
            "out-of-range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            "out-of-range.obj",
        ),
        (
            "negative.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -7\n",
            "negative.obj",
        ),
        (
            "nan.obj",
            b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
            "nan.obj",
        ),
        (
            "infinite.obj",
            b"v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n",
            "infinite.obj",
        ),
        (
            "binary.obj",
            &[0u8, 159, 146, 150, 255, 1, 2, 3, 0, 0, 7],
            "binary.obj",
        ),
    ];
    for (name, bytes, needle) in cases {
        let mesh = file(name, bytes);
        refused(&render_args(o, &["--mesh", &mesh]), &out, 1, needle);
    }
    // Zero-length normals are recomputed from the faces, not refused.
    let mesh = file(
        "zero-normals.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nf 1//1 2//1 3//1\n",
    );
    renders(&render_args(o, &["--mesh", &mesh, "--fit"]), &out);
}

#[test]
fn bad_textures_are_refused_and_odd_ones_render() {
    let out = scratch("texture.png");
    let o = out.to_str().unwrap();
    let mut png = Vec::new();
    image::RgbImage::from_pixel(8, 8, Rgb([10, 20, 30]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let truncated = file("truncated.png", &png[..png.len() / 2]);
    refused(
        &render_args(o, &["--texture", &truncated]),
        &out,
        1,
        "truncated.png",
    );
    let text = file("text.png", b"this is not an image");
    refused(&render_args(o, &["--texture", &text]), &out, 1, "text.png");

    let one = scratch("one.png");
    image::RgbImage::from_pixel(1, 1, Rgb([200, 100, 50]))
        .save(&one)
        .unwrap();
    renders(&render_args(o, &["--texture", one.to_str().unwrap()]), &out);
    let grey = scratch("grey.png");
    ImageBuffer::<Luma<u8>, _>::from_pixel(16, 16, Luma([128]))
        .save(&grey)
        .unwrap();
    renders(
        &render_args(o, &["--texture", grey.to_str().unwrap()]),
        &out,
    );
    let deep = scratch("sixteen-bit.png");
    ImageBuffer::<Rgb<u16>, _>::from_pixel(16, 16, Rgb([60000, 3000, 100]))
        .save(&deep)
        .unwrap();
    renders(
        &render_args(o, &["--texture", deep.to_str().unwrap()]),
        &out,
    );
}

#[test]
fn bad_scene_files_name_the_line() {
    let out = scratch("scene.png");
    let o = out.to_str().unwrap();
    let syntax = file("syntax.toml", b"[camera\neye = [0, 1, 2]\n");
    refused(
        &render_args(o, &["--scene", &syntax]),
        &out,
        1,
        "syntax.toml:1:",
    );
    let unknown = file("unknown.toml", b"[camera]\nlens = 3\n");
    refused(
        &render_args(o, &["--scene", &unknown]),
        &out,
        1,
        "unknown.toml:2:",
    );
    let missing_mesh = file(
        "missing-mesh.toml",
        b"[[mesh]]\nfile = \"/nonexistent/thing.obj\"\n\n[[object]]\nmesh = 1\n",
    );
    refused(
        &render_args(o, &["--scene", &missing_mesh]),
        &out,
        1,
        "missing-mesh.toml",
    );
    refused(
        &render_args(o, &["--scene", "/nonexistent/scene.toml"]),
        &out,
        1,
        "scene.toml",
    );
}

#[test]
fn bad_flags_are_refused() {
    let out = scratch("flags.png");
    let o = out.to_str().unwrap();
    for (extra, code, needle) in [
        (&["--fov", "0"][..], 2, "error:"),
        (
            &["--near", "5", "--far", "5"],
            1,
            "--far must be greater than --near",
        ),
        (
            &["--near", "9", "--far", "2"],
            1,
            "--far must be greater than --near",
        ),
        (&["--eye", "1,1,1", "--look-at", "1,1,1"], 1, "must differ"),
        (&["--size", "9000x10"], 2, "error:"),
        (&["--spp", "48"], 2, "error:"),
        (&["--lod-budget", "0"], 2, "error:"),
        (&["--gpu", "no-such-device"], 1, "no-such-device"),
        (&["--depth", "0"], 2, "error:"),
        (&["--depth", "9"], 2, "error:"),
        (&["--depth", "two"], 2, "error:"),
        (&["--depth", "2", "--stage", "3"], 1, "use --stage 4"),
    ] {
        refused(&render_args(o, extra), &out, code, needle);
    }
    let facing = scene_path("facing-mirrors.toml");
    let facing = facing.to_str().unwrap();
    for (text, needle) in [
        (
            "[[mirror]]\nmethod = \"mirror\"\n",
            "mirror 1: method must be \"stencil\" or \"texture\"",
        ),
        (
            "[[mirror]]\nreflection_scale = 2.0\n",
            "mirror 1: reflection_scale must be in [0.25, 1]",
        ),
        (
            "[[mirror]]\nroughness = 0.5\nmethod = \"stencil\"\n",
            "drawn by the stencil method",
        ),
    ] {
        let scene = file("bad-method.toml", text.as_bytes());
        refused(&render_args(o, &["--scene", &scene]), &out, 1, needle);
    }
    let sweep_out = scratch("sweep-of-mirrors");
    refused(
        &[
            "bench",
            "--quick",
            "--scene",
            facing,
            "--out",
            sweep_out.to_str().unwrap(),
        ],
        &sweep_out,
        1,
        "use bench --levels",
    );
    let rough = file(
        "rough-second.toml",
        b"[[mirror]]\n\n[[mirror]]\ncentre = [0.0, 0.0, 3.0]\nroughness = 0.5\n",
    );
    refused(
        &render_args(o, &["--scene", &rough]),
        &out,
        1,
        "mirror 2 is rough",
    );
    refused(
        &render_args(o, &["--backend", "reference", "--stage", "2"]),
        &out,
        1,
        "stage 4",
    );
}

#[test]
fn output_into_a_missing_or_read_only_folder_is_refused() {
    let missing = Path::new("/nonexistent-folder/frame.png");
    refused(
        &render_args(missing.to_str().unwrap(), &[]),
        missing,
        1,
        "nonexistent-folder",
    );
    // sysfs refuses new files to everyone, root included (a chmod would not stop root).
    let read_only = Path::new("/sys/frame.png");
    refused(
        &render_args(read_only.to_str().unwrap(), &[]),
        read_only,
        1,
        "/sys/",
    );
}

/// A texture wider than the device's `maxImageDimension2D` is scaled to fit, in both backends
/// (`tests/limits.rs` draws a mesh of 5 million triangles).
#[test]
fn a_texture_past_the_device_limit_is_scaled_to_fit() {
    let out = scratch("huge.png");
    let o = out.to_str().unwrap();
    // lavapipe's limit is 16384; a 16385 × 2 strip is just past it.
    let wide = scratch("wide.png");
    image::RgbImage::from_pixel(16385, 2, Rgb([90, 140, 200]))
        .save(&wide)
        .unwrap();
    renders(
        &render_args(o, &["--texture", wide.to_str().unwrap(), "--validation"]),
        &out,
    );
    renders(
        &render_args(
            o,
            &[
                "--texture",
                wide.to_str().unwrap(),
                "--backend",
                "wgpu",
                "--validation",
            ],
        ),
        &out,
    );
}

/// A scale sweep times one clip method: auto is the plan's choice, not a setting.
#[test]
fn a_scale_sweep_refuses_to_time_the_plans_own_clip_choice() {
    let out = scratch("scale-clip-auto");
    refused(
        &[
            "bench",
            "--scale",
            "--clip",
            "auto",
            "--out",
            out.to_str().unwrap(),
        ],
        &out,
        1,
        "not auto",
    );
}
