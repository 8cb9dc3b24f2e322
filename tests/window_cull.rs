//! The window culled on the GPU (`--cull gpu`), under Xvfb: its frame is the CPU-culled one,
//! with `--lod auto`'s levels picked on the GPU in place of the CPU.

use crate::common::off_by_more_than;
use crate::common::xvfb::screenshot;

/// Culled on the GPU (`--cull gpu`), each window draws what it draws culled on the CPU, pixel
/// for pixel, over a grid of teapots many of which the culling drops, at the levels `--lod auto`
/// picks (on the GPU in the one, on the CPU in the other).
#[test]
fn the_windows_cull_on_the_gpu_to_the_cpu_culled_frame() {
    for backend in ["vulkan", "wgpu"] {
        let shot = |cull| {
            let args = [
                "--backend",
                backend,
                "--time",
                "0.7",
                "--teapots",
                "49",
                "--cull",
                cull,
                "--lod",
                "auto",
            ];
            screenshot(&format!("cull-{cull}-{backend}.png"), &args)
        };
        assert_eq!(
            off_by_more_than(&shot("cpu"), &shot("gpu"), 0),
            0,
            "{backend}"
        );
    }
}
