//! One golden image per stage, compared with NVIDIA FLIP.
//!
//! The goldens are lavapipe renders (Mesa 22.3.6, llvmpipe, Debian 12) of the default scene at
//! t = 0.5, 860 × 540, MSAA 4, D24S8, the project's teapot and marble. A missing golden fails; a
//! mismatch writes `<stage>-actual.png` and `<stage>-difference.png` (the FLIP map) to
//! `target/tmp/test-output/`. After an intended change, rewrite them with
//! `REFLECTOR_BLESS=1 cargo test --release --test suite golden::` and look at every image before committing.

use std::path::PathBuf;

use crate::common::*;
use planar_reflector::backend::vulkan::offscreen::OffscreenSettings;
use planar_reflector::image_compare::compare;
use planar_reflector::output::write_png;
use planar_reflector::scene::{Scene, Stage};

/// Mean FLIP allowed against a golden. lavapipe renders its own goldens bit for bit (mean 0); the
/// bound leaves room for another LLVM's floating-point contraction, which moves specular
/// highlights by a level or two, and stays below what a changed state produces: the stencil test
/// switched off in stage 3 measures 0.016 (`the_golden_comparison_catches_a_broken_stencil_state`).
const MEAN_FLIP_THRESHOLD: f32 = 0.005;
/// Pixels allowed over FLIP 0.5 against a golden: a mean cannot see a local defect (at 0.005
/// over 464 400 pixels some 2 300 fully wrong pixels would pass). A highlight moved by a level or
/// two stays far below 0.5; 50 pixels (0.01 %) is a short broken edge.
const MAX_PIXELS_OVER_HALF: usize = 50;

/// Times that show what the seed's figures show: the teapot high above the floor for parts 1–3
/// (its reflection reaching past the quad's near edge), crossing the floor for part 4.
fn golden_time(stage: Stage) -> f32 {
    match stage {
        Stage::Oblique => 0.25,
        _ => 1.4,
    }
}

fn golden_path(stage: Stage) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("stage{}.png", stage.number()))
}

#[test]
fn every_stage_matches_its_golden_image() {
    let bless = std::env::var_os("REFLECTOR_BLESS").is_some();
    let mut failures = Vec::new();
    with_validated_context(|ctx| {
        let mut offscreen = offscreen(ctx, OffscreenSettings::default(), &seed_texture());
        for stage in Stage::ALL {
            let actual = offscreen
                .render(&Scene::default(), stage, golden_time(stage))
                .unwrap()
                .color;
            let path = golden_path(stage);
            if bless {
                write_png(&path, &actual).unwrap();
                continue;
            }
            let Ok(golden) = image::open(&path) else {
                failures.push(format!(
                    "{} is missing: run REFLECTOR_BLESS=1 cargo test --release --test suite golden::",
                    path.display()
                ));
                continue;
            };
            let golden = golden.to_rgba8();
            let comparison = compare(&golden, &actual);
            let over = comparison.count_over(0.5);
            if comparison.mean_flip > MEAN_FLIP_THRESHOLD || over > MAX_PIXELS_OVER_HALF {
                let out = output_dir();
                let name = format!("stage{}", stage.number());
                write_png(&out.join(format!("{name}-actual.png")), &actual).unwrap();
                comparison
                    .flip_map
                    .save(out.join(format!("{name}-difference.png")))
                    .unwrap();
                failures.push(format!(
                    "stage {}: mean FLIP {:.5} (bound {MEAN_FLIP_THRESHOLD}), {over} pixels over FLIP 0.5 (bound {MAX_PIXELS_OVER_HALF}) (images in {})",
                    stage.number(),
                    comparison.mean_flip,
                    out.display()
                ));
            }
        }
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The comparison can fail: stage 3 drawn with the reflected teapot's stencil test off (the
/// leak of stage 2) is outside the threshold of the stage 3 golden.
#[test]
fn the_golden_comparison_catches_a_broken_stencil_state() {
    let golden = image::open(golden_path(Stage::Stencil)).unwrap().to_rgba8();
    let actual = with_validated_context(|ctx| {
        let mut offscreen = broken_stencil_offscreen(ctx);
        let time = golden_time(Stage::Stencil);
        offscreen
            .render(&Scene::default(), Stage::Stencil, time)
            .unwrap()
            .color
    });
    let c = compare(&golden, &actual);
    // Both bounds see it on their own.
    assert!(
        c.mean_flip > MEAN_FLIP_THRESHOLD && c.count_over(0.5) > MAX_PIXELS_OVER_HALF,
        "mean FLIP {}, {} pixels over 0.5",
        c.mean_flip,
        c.count_over(0.5)
    );
}
