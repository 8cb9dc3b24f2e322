//! `reflector bench --levels` writes what each depth drew and what its level adds, for the
//! stencil method, the texture method sharp and the texture method rough; the draw counts are
//! exact (the timings are only reported, never asserted).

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
    // Two backends, three variants, three depths.
    assert_eq!(rows.len(), 18, "{csv}");
    for variant in ["stencil,0", "texture,0", "texture,0.5"] {
        let of_variant = rows
            .iter()
            .filter(|r| format!("{},{}", r[column("method")], r[column("roughness")]) == variant)
            .count();
        assert_eq!(of_variant, 6, "{variant}: {csv}");
    }
    for row in &rows {
        let depth: usize = row[column("depth")].parse().unwrap();
        // The hall of mirrors: one view per level, down to the depth.
        assert_eq!(
            row[column("reflections_per_level")],
            vec!["1"; depth].join(" ")
        );
        // With the stencil method each level adds its objects' draw and its mirror's enter,
        // clear and leave; with the texture method its objects' draw and the quad sampling its
        // texture (the last level's mirror shows its texture by enter, clear and leave either
        // way).
        let added = row[column("level_draws")];
        let per_level = match row[column("method")] {
            "stencil" => "4",
            _ => "2",
        };
        if depth == 1 {
            assert_eq!(added, "", "{csv}");
        } else {
            assert_eq!(added, per_level, "{csv}");
        }
        assert!(row[column("gpu_ms_p50")].parse::<f64>().unwrap() > 0.0);
    }
}
