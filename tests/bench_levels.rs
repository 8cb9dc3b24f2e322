//! `reflector bench --levels` writes what each depth drew and what its level adds; the draw
//! counts are exact (the timings are only reported, never asserted).

use crate::common::*;

#[test]
fn the_levels_benchmark_counts_each_levels_views_and_draws() {
    let out = scratch_path("bench-levels", "out");
    let output = run_reflector(&[
        "bench",
        "--levels",
        "--quick",
        "--frames",
        "2",
        "--max-depth",
        "3",
        "--size",
        "200x120",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for file in ["levels.csv", "levels.md", "levels.png"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    let csv = std::fs::read_to_string(out.join("levels.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6, "{csv}");
    for row in &rows {
        let depth: usize = row[column("depth")].parse().unwrap();
        // The hall of mirrors: one view per level, down to the depth.
        assert_eq!(
            row[column("reflections_per_level")],
            vec!["1"; depth].join(" ")
        );
        // Each level adds its objects' draw and its mirror's enter, clear and leave.
        let added = row[column("level_draws")];
        if depth == 1 {
            assert_eq!(added, "", "{csv}");
        } else {
            assert_eq!(added, "4", "{csv}");
        }
        assert!(row[column("gpu_ms_p50")].parse::<f64>().unwrap() > 0.0);
    }
}
