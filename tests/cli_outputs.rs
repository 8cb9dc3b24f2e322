//! What the commands print and write, read back and checked: `render`'s reports (`--lod auto`'s
//! triangles, `--clip`'s method, `--teapots`' draws), a successful `render --backend
//! reference`, `compare` of both kinds as JSON, `precision`'s table, and the CSV files of `bench
//! --scale` and of the speed-against-error sweep (columns, rows, figures in range). Every run
//! has validation on.

use std::collections::HashMap;
use std::path::Path;

use crate::common;
use crate::common::{run_reflector, scratch_path};

/// Runs `reflector` with `args` (and `--validation` where the command takes it), requiring
/// success; its standard output.
fn stdout_of(args: &[&str]) -> String {
    let output = run_reflector(args);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

/// The numbers in `line`, in order.
fn numbers(line: &str) -> Vec<f64> {
    line.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter_map(|w| w.parse().ok())
        .collect()
}

fn line_with<'a>(text: &'a str, needle: &str) -> &'a str {
    text.lines()
        .find(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no line with {needle:?} in:\n{text}"))
}

fn render(extra: &[&str], name: &str) -> String {
    let out = scratch_path("cli-outputs", name);
    let out = out.to_str().unwrap();
    let mut args = vec!["render", "--size", "120x80", "--validation", "--out", out];
    args.extend_from_slice(extra);
    stdout_of(&args)
}

#[test]
fn lod_auto_reports_coarser_reflections_than_objects() {
    let text = render(&["--lod", "auto", "--teapots", "9"], "lod.png");
    let n = numbers(line_with(&text, "--lod auto:"));
    let (real, reflected) = (n[0], n[1]);
    // Nine teapots, each at least level 2 (248 triangles) and at most level 32.
    assert!((9.0 * 248.0..=9.0 * 65280.0).contains(&real), "{text}");
    assert!(reflected > 0.0 && reflected < real, "{text}");
}

/// `render` with `extra` at the default log level (no `RUST_LOG`: INFO lines reach stderr, as
/// a user sees them); its standard output and standard error.
fn render_at_the_default_log_level(extra: &[&str], name: &str) -> (String, String) {
    let out = scratch_path("cli-outputs", name);
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_reflector"));
    command
        .args(["render", "--size", "120x80", "--validation", "--out"])
        .arg(&out)
        .args(extra)
        .env_remove("RUST_LOG")
        .env(common::VALIDATION_ON.0, common::VALIDATION_ON.1);
    let output = command.output().expect("the reflector binary runs");
    let (stdout, stderr) = (
        String::from_utf8(output.stdout).unwrap(),
        String::from_utf8(output.stderr).unwrap(),
    );
    assert!(output.status.success(), "{extra:?}: {stderr}");
    (stdout, stderr)
}

#[test]
fn clip_reports_the_method_it_drew_with() {
    for (flag, name) in [
        ("auto", "oblique near plane"),
        ("oblique", "oblique near plane"),
        ("clip-distance", "clip distance"),
        ("discard", "fragment discard"),
        ("none", "none"),
    ] {
        let (text, log) = render_at_the_default_log_level(&["--clip", flag], "clip.png");
        let line = line_with(&text, "reflection clipped by");
        assert!(
            line.ends_with(name) || line.contains(&format!("{name} (")),
            "{flag}: {line}"
        );
        // One fact, one line: on stdout, and not again in the log on stderr.
        let said = |out: &str| out.matches("reflection clipped by").count();
        assert_eq!(
            (said(&text), said(&log)),
            (1, 0),
            "{flag}:\n{text}\nstderr:\n{log}"
        );
    }
}

#[test]
fn teapots_draw_every_teapot_and_its_reflection() {
    let text = render(&["--teapots", "4", "--time", "1.2"], "teapots.png");
    let n = numbers(line_with(&text, "drew"));
    let (total, reflection, main) = (n[0], n[1], n[2]);
    assert_eq!(total, reflection + main, "{text}");
    // Four teapots of 6320 triangles and the ground's 2, all in view; the reflection pass draws
    // the mask and at most every teapot.
    assert_eq!(main, 4.0 * 6320.0 + 2.0, "{text}");
    assert!((2.0..=2.0 + 4.0 * 6320.0).contains(&reflection), "{text}");
}

#[test]
fn the_reference_backend_renders_what_vulkan_draws() {
    let reference = scratch_path("cli-outputs", "reference.png");
    let text = stdout_of(&[
        "render",
        "--backend",
        "reference",
        "--size",
        "120x80",
        "--spp",
        "4",
        "--out",
        reference.to_str().unwrap(),
    ]);
    assert!(text.contains("reference, 4 spp"), "{text}");
    render(&[], "vulkan-for-reference.png");
    let vulkan = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-outputs")
        .join("vulkan-for-reference.png");
    let (a, b) = (
        image::open(&reference).unwrap().to_rgba8(),
        image::open(&vulkan).unwrap().to_rgba8(),
    );
    assert_eq!(a.dimensions(), (120, 80));
    let c = planar_reflector::image_compare::compare(&a, &b);
    // Lavapipe: mean 0.011, no pixel over 0.5 (the 4 spp reference's noise is most of it). The
    // reference traced without the reflected teapot reaches 0.028 and 172 pixels over 0.5.
    let over = c.count_over(0.5);
    assert!(
        c.mean_flip < 0.02 && over < 20,
        "mean FLIP {} against Vulkan, {over} pixels over 0.5",
        c.mean_flip
    );
}

#[test]
fn compare_against_wgpu_as_json() {
    let text = stdout_of(&[
        "compare",
        "--json",
        "--size",
        "120x80",
        "--frames",
        "2",
        "--validation",
    ]);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(json["mean_flip"].as_f64().unwrap() < 0.005, "{json}");
    assert_eq!(json["stencil_identical"], true, "{json}");
    let values = json["stencil_values"].as_array().unwrap();
    let count = |key: &str| values.iter().map(|v| v[key].as_u64().unwrap()).sum::<u64>();
    assert_eq!(
        (count("vulkan"), count("wgpu")),
        (120 * 80, 120 * 80),
        "{json}"
    );
    // The single mirror's mask: level 1, the pixels inside it.
    let levels = stencil_levels(&json);
    assert!(
        levels.len() == 2 && levels[1].1 > 0 && levels[1].1 == levels[1].2,
        "{levels:?}"
    );
    assert_eq!(json["stencil_inside_pixels"], levels[1].1, "{json}");
    assert!(json["vulkan"]["cpu_ms"].as_f64().unwrap() > 0.0);
}

/// Each level's pixel counts in a `compare --json` report: `(level, Vulkan's, wgpu's)`.
fn stencil_levels(json: &serde_json::Value) -> Vec<(u64, u64, u64)> {
    let count = |v: &serde_json::Value, key: &str| v[key].as_u64().unwrap();
    json["stencil_levels"]
        .as_array()
        .unwrap_or_else(|| panic!("no stencil_levels in {json}"))
        .iter()
        .map(|v| (count(v, "level"), count(v, "vulkan"), count(v, "wgpu")))
        .collect()
}

/// The recursion's stencil holds levels in its tag bits: the comparison decodes them and counts
/// the pixels at each, in the JSON and the text. The hall of mirrors at depth 3 has pixels at
/// every level 0 to 4 (the last level's mirrors are drawn, not reflected: they record 4), the
/// same in both backends, and the "inside" of the text's mask line is every pixel at level 1 or
/// more (never 0 for a recursive frame).
#[test]
fn compare_counts_the_recursions_levels() {
    let scene = common::scene_path("facing-mirrors.toml");
    let args = |json: bool| {
        let mut args = vec![
            "compare",
            "--size",
            "160x100",
            "--frames",
            "1",
            "--validation",
            "--depth",
            "3",
            "--scene",
            scene.to_str().unwrap(),
        ];
        args.extend(json.then_some("--json"));
        stdout_of(&args)
    };
    let json: serde_json::Value = serde_json::from_str(&args(true)).unwrap();
    assert_eq!(json["stencil_identical"], true, "{json}");
    let levels = stencil_levels(&json);
    assert_eq!(
        levels.iter().map(|l| l.0).collect::<Vec<_>>(),
        [0, 1, 2, 3, 4],
        "{levels:?}"
    );
    for &(level, vulkan, wgpu) in &levels {
        assert!(vulkan > 0 && vulkan == wgpu, "level {level}: {levels:?}");
    }
    let all: u64 = levels.iter().map(|l| l.1).sum();
    let inside: u64 = levels[1..].iter().map(|l| l.1).sum();
    assert_eq!(all, 160 * 100, "{levels:?}");
    assert_eq!(json["stencil_inside_pixels"], inside, "{json}");

    let text = args(false);
    let masks = numbers(line_with(&text, "stencil masks"));
    assert_eq!(masks[1..], [0.0, inside as f64], "{text}");
    let shown = numbers(line_with(&text, "stencil levels"));
    let expected: Vec<f64> = levels
        .iter()
        .flat_map(|&(l, v, w)| [l as f64, v as f64, w as f64])
        .collect();
    assert_eq!(shown[1..], expected, "{text}");
}

#[test]
fn compare_against_the_reference_as_json() {
    let text = stdout_of(&[
        "compare",
        "--against",
        "reference",
        "--json",
        "--size",
        "120x80",
        "--frames",
        "1",
        "--spp",
        "4",
        "--validation",
    ]);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{json}");
    for row in rows {
        assert!(row["flip_mean"].as_f64().unwrap() < 0.03, "{row}");
        assert!(row["class_mismatch"].as_f64().unwrap() < 0.02, "{row}");
        assert_eq!(row["flip_by_class"].as_array().unwrap().len(), 4, "{row}");
    }
    assert_eq!(json["reference"]["spp"], 4);
}

/// The clip methods the precision table may name, and its word for no reflection.
const METHODS: [&str; 4] = [
    "oblique near plane",
    "clip distance",
    "fragment discard",
    "no reflection",
];

#[test]
fn precision_prints_its_table() {
    let text = stdout_of(&["precision"]);
    let cells = |line: &str| -> Vec<String> {
        let inner = line.trim().trim_matches('|');
        inner.split('|').map(|c| c.trim().to_string()).collect()
    };
    let rows: Vec<Vec<String>> = text
        .lines()
        .filter(|l| l.starts_with('|'))
        .map(cells)
        .collect();
    assert!(rows.len() >= 4, "{text}");
    assert_eq!(rows[0].len(), 10, "{:?}", rows[0]);
    assert_eq!(rows[2][0], "seed view", "{text}");
    // Each body row: its method, then ρ, the four depth steps and the two pixel counts. The
    // steps of the ordinary projection P are positive figures in every case; ρ, the oblique
    // P′'s steps and the counts are where the frame reflects, and "n/a" only where it does not.
    for row in &rows[2..] {
        assert_eq!(row.len(), rows[0].len(), "{row:?}");
        assert!(METHODS.contains(&row[2].as_str()), "{row:?}");
        let reflects = row[2] != "no reflection";
        let positive = |cell: &str| cell.parse::<f64>().is_ok_and(|v| v.is_finite() && v > 0.0);
        let count = |cell: &str| cell.parse::<u64>().is_ok();
        for i in [4, 6] {
            assert!(positive(&row[i]), "{}: {:?}", rows[0][i], row);
        }
        for (i, fits) in [
            (3, positive as fn(&str) -> bool),
            (5, positive),
            (7, positive),
        ]
        .into_iter()
        .chain([(8, count as fn(&str) -> bool), (9, count)])
        {
            let ok = if reflects {
                fits(&row[i])
            } else {
                row[i] == "n/a"
            };
            assert!(ok, "{}: {:?}", rows[0][i], row);
        }
    }
}

/// A CSV file's header and rows, by column name.
fn read_csv(path: &Path) -> (Vec<String>, Vec<HashMap<String, String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{l}");
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect();
    (header, rows)
}

fn number(row: &HashMap<String, String>, column: &str) -> f64 {
    row[column]
        .parse()
        .unwrap_or_else(|_| panic!("{column} = {:?}", row[column]))
}

#[test]
fn bench_scale_writes_its_rows() {
    let out = scratch_path("cli-outputs", "scale");
    let out = out.to_str().unwrap();
    stdout_of(&[
        "bench",
        "--scale",
        "--quick",
        "--counts",
        "1,4",
        "--frames",
        "2",
        "--size",
        "96x60",
        "--validation",
        "--out",
        out,
    ]);
    let (header, rows) = read_csv(&Path::new(out).join("scale.csv"));
    for column in [
        "backend",
        "teapots",
        "reflection",
        "cull",
        "lod",
        "cpu_total_ms_p50",
        "cpu_ms_p50",
        "frame_ms_p50",
    ] {
        assert!(
            header.iter().any(|h| h == column),
            "{column} not in {header:?}"
        );
    }
    // Two counts, two backends, culled on the CPU and on the GPU, with and without the
    // reflection.
    assert_eq!(rows.len(), 16);
    let text = |row: &HashMap<String, String>, c: &str| row[c].clone();
    for row in &rows {
        let teapots = number(row, "teapots");
        assert!(teapots == 1.0 || teapots == 4.0, "{row:?}");
        let cpu = number(row, "cpu_ms_p50");
        assert!(cpu > 0.0 && cpu < 10_000.0, "{row:?}");
        // The total adds the scene's evaluation and the plan to the recording.
        assert!(number(row, "cpu_total_ms_p50") > cpu, "{row:?}");
        // Both backends read back what the GPU's culling drew: the triangles the CPU's
        // culling counts for the same frame.
        if text(row, "cull") == "gpu" {
            let cpu_row = rows
                .iter()
                .find(|r| {
                    text(r, "cull") == "cpu"
                        && r["backend"] == row["backend"]
                        && r["teapots"] == row["teapots"]
                        && r["reflection"] == row["reflection"]
                })
                .unwrap();
            for column in ["triangles_reflection", "triangles_main"] {
                assert_eq!(row[column], cpu_row[column], "{column}: {row:?}");
            }
        }
    }
    assert!(Path::new(out).join("scale.png").metadata().unwrap().len() > 1000);
}

#[test]
fn the_sweep_writes_its_rows() {
    let out = scratch_path("cli-outputs", "sweep");
    let out = out.to_str().unwrap();
    stdout_of(&[
        "bench",
        "--quick",
        "--frames",
        "1",
        "--size",
        "64x40",
        "--spp",
        "1",
        "--validation",
        "--out",
        out,
    ]);
    let (header, rows) = read_csv(&Path::new(out).join("sweep.csv"));
    for column in ["backend", "msaa", "flip_mean", "flip_p99"] {
        assert!(
            header.iter().any(|h| h == column),
            "{column} not in {header:?}"
        );
    }
    assert!(rows.len() >= 10, "{} rows", rows.len());
    for row in &rows {
        assert_eq!((number(row, "width"), number(row, "height")), (64.0, 40.0));
        let flip = number(row, "flip_mean");
        assert!((0.0..0.2).contains(&flip), "{row:?}");
        assert!(number(row, "flip_p99") >= flip, "{row:?}");
    }
    let text = std::fs::read_to_string(Path::new(out).join("sweep.md")).unwrap();
    assert!(text.contains("Pareto") || text.contains("front"), "{text}");
}
