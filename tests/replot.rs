//! `reflector bench --replot`: a committed sweep's plot drawn again from its CSV is the plot the
//! sweep itself drew, byte for byte (the H100's came from a run on the device machine, the
//! lavapipe one from a replot since the plotting code changed), so the plots in docs/ follow
//! the plotting code: a change to it fails here until they are drawn again. A CSV that is not a
//! sweep's is refused in one line, and no plot is written.

use std::path::Path;

use crate::common::{run_reflector, scratch_path};

fn committed(device: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("docs/speed-vs-error/{device}"))
}

/// `reflector bench --replot CSV --out OUT`.
fn replot(csv: &Path, out: &Path) -> std::process::Output {
    let (csv, out) = (csv.to_str().unwrap(), out.to_str().unwrap());
    run_reflector(&["bench", "--replot", csv, "--out", out])
}

#[test]
fn a_committed_sweep_replots_to_the_plot_it_drew() {
    for device in ["h100", "lavapipe"] {
        let dir = committed(device);
        let out = scratch_path("replot", device);
        std::fs::create_dir_all(&out).unwrap();
        let csv = dir.join("sweep.csv");
        let run = replot(&csv, &out);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let drawn = std::fs::read(out.join("sweep.png")).unwrap();
        let committed = std::fs::read(dir.join("sweep.png")).unwrap();
        assert!(
            drawn == committed,
            "docs/speed-vs-error/{device}/sweep.png is not what the plotting code draws from its \
             CSV: redraw it with `reflector bench --replot docs/speed-vs-error/{device}/sweep.csv \
             --out docs/speed-vs-error/{device}`"
        );
    }
}

#[test]
fn a_csv_that_is_not_a_sweeps_is_refused_in_one_line() {
    let dir = scratch_path("replot", "bad");
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string(committed("h100").join("sweep.csv")).unwrap();
    let cases = [
        ("empty.csv", String::new(), "line 1: the file is empty"),
        (
            "columns.csv",
            "backend,msaa\nvulkan,4\n".to_string(),
            "no column \"level\"",
        ),
        (
            "method.csv",
            good.replacen(",stencil,", ",mirrored,", 1),
            "line 2: method \"mirrored\"",
        ),
    ];
    for (name, text, expected) in cases {
        let csv = dir.join(name);
        std::fs::write(&csv, text).unwrap();
        let out = dir.join(format!("{name}-out"));
        let run = replot(&csv, &out);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{name} was taken");
        assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        assert!(
            !out.join("sweep.png").exists(),
            "{name}: a plot was written"
        );
    }
}
