//! The GPU's culling (`--cull gpu`) against the CPU's and against no culling: the same image,
//! pixel for pixel (and the same stencil), in the recursion and far from the origin (the seed's
//! stages over a grid of teapots are `tests/culling.rs`', whose every case runs the GPU too); the GPU keeps at least what the CPU keeps and culls all but a few of what the
//! CPU culls, so that the test cannot pass by culling nothing. A culling pass held to a wrong
//! test must be caught.

use crate::common::*;
use glam::DVec3;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::lod::Lod;
use planar_reflector::plan::{Candidates, Cull, CullGroup};
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;

fn settings() -> OffscreenSettings {
    stencil_settings(W, H)
}

/// A grid of teapots seen from the seed's camera: many reflections lie outside the mirror's
/// portal, some teapots are off screen, some below the mirror.
fn grid() -> Scene {
    let mut scene = Scene::teapots(49);
    scene.camera.eye = DVec3::new(0.0, 0.2, 0.4);
    scene
}

/// What one frame drew with each culling, and how many object instances each drew.
struct Drawn {
    /// Object instances the CPU's culling drew.
    cpu: usize,
    /// Object instances the GPU's culling drew (read back from its indirect commands).
    gpu: usize,
    /// Candidates the GPU's culling tested: every object in every draw.
    candidates: usize,
}

/// Renders `frame` unculled, culled on the CPU and culled on the GPU; checks that the three
/// colours and stencils are identical and returns what each culling drew.
fn all_three_equal(r: &mut OffscreenRenderer, frame: &FrameState, what: &str) -> Drawn {
    let mut images = Vec::new();
    let mut drawn = Drawn {
        cpu: 0,
        gpu: 0,
        candidates: 0,
    };
    for cull in [Cull::Off, Cull::Cpu, Cull::Gpu] {
        r.set_cull(cull);
        let plan = r.plan(frame).unwrap();
        let capture = r.render_planned(&plan).unwrap();
        match cull {
            Cull::Cpu => drawn.cpu = plan.instance_objects.len(),
            Cull::Gpu => {
                let counts = r.gpu_drawn();
                assert_eq!(counts.len(), plan.culling.outputs.len(), "{what}");
                drawn.gpu = counts.iter().map(|&n| n as usize).sum();
                drawn.candidates = plan.object_slots as usize;
            }
            Cull::Off => assert!(plan.culling.groups.is_empty(), "{what}"),
        }
        images.push(capture);
    }
    for (name, image) in [("CPU", &images[1]), ("GPU", &images[2])] {
        let n = differing(&images[0].color, &image.color)
            .iter()
            .filter(|d| **d)
            .count();
        assert_eq!(n, 0, "{what}: culling on the {name} changed {n} pixels");
        assert_eq!(
            images[0].stencil, image.stencil,
            "{what}: culling on the {name} changed the stencil"
        );
    }
    println!(
        "{what}: CPU drew {} of {}, GPU {}",
        drawn.cpu, drawn.candidates, drawn.gpu
    );
    assert!(
        drawn.gpu >= drawn.cpu,
        "{what}: the GPU kept less than the CPU"
    );
    drawn
}

/// Every frame here: the GPU keeps what the CPU keeps, culls what it culls but for a few
/// objects at the f32 test's slack, and culled something.
fn check_totals(frames: &[Drawn], what: &str) {
    let cpu: usize = frames.iter().map(|d| d.cpu).sum();
    let gpu: usize = frames.iter().map(|d| d.gpu).sum();
    let candidates: usize = frames.iter().map(|d| d.candidates).sum();
    assert!(
        gpu < candidates,
        "{what}: the GPU culled nothing ({gpu} of {candidates})"
    );
    assert!(
        gpu - cpu <= 1 + cpu / 100,
        "{what}: the GPU kept {gpu} where the CPU kept {cpu} (of {candidates})"
    );
}

#[test]
fn gpu_culling_draws_the_cpu_culled_image_in_the_recursion_and_far_away() {
    with_validated_context(|ctx| {
        let cases = [
            ("facing-mirrors.toml", 4, DVec3::ZERO),
            ("floor-and-wall.toml", 3, DVec3::ZERO),
            ("grid.toml", 2, DVec3::ZERO),
            (
                "floor-and-wall.toml",
                2,
                DVec3::new(1.0e7 + 0.43, -5.0e6, 3.0e6),
            ),
        ];
        let mut frames = Vec::new();
        for (name, depth, offset) in cases {
            let mut scene = crowded(name);
            scene.translate(offset);
            let assets = assets_of(&scene);
            let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
            let f =
                FrameState::new(&scene, Stage::Oblique, 0.9, W as f32 / H as f32).with_depth(depth);
            let what = format!("{name} at depth {depth}, offset {offset}");
            frames.push(all_three_equal(&mut r, &f, &what));
        }
        check_totals(&frames, "recursion");
    });
}

/// With `--lod auto` every view draws its own levels, whose candidates the plan lists (the
/// scene's order, which the GPU keeps, is of the scene's own meshes): the same image again.
#[test]
fn gpu_culling_of_views_with_their_own_levels_draws_the_cpu_culled_image() {
    with_validated_context(|ctx| {
        let scene = crowded("floor-and-wall.toml");
        let (assets, lod) = Lod::new(&scene, &assets_of(&scene), 0.5);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let mut f = FrameState::new(&scene, Stage::Oblique, 0.9, W as f32 / H as f32).with_depth(3);
        lod.apply(&mut f, H);
        r.set_cull(Cull::Gpu);
        let plan = r.plan(&f).unwrap();
        let listed = |g: &&CullGroup| matches!(g.candidates, Candidates::Listed(_));
        assert!(plan.culling.groups.iter().filter(listed).count() > 0);
        let drawn = all_three_equal(&mut r, &f, "floor-and-wall, --lod auto, depth 3");
        check_totals(&[drawn], "levels of detail");
    });
}

#[test]
fn a_culling_pass_held_to_a_wrong_test_is_caught() {
    with_validated_context(|ctx| {
        let scene = grid();
        let assets = assets_of(&scene);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let f = FrameState::new(&scene, Stage::Oblique, 0.3, W as f32 / H as f32);
        r.set_cull(Cull::Gpu);
        let good = r.render_frame(&f).unwrap().color;
        // The broken plan: every test's first plane (the frustum's left) moved a unit inward,
        // so the GPU drops objects the view shows.
        let mut plan = r.plan(&f).unwrap();
        assert!(!plan.culling.tests.is_empty());
        for test in &mut plan.culling.tests {
            let n = test.planes[0].truncate().length();
            test.planes[0].w -= n;
        }
        let broken = r.render_planned(&plan).unwrap().color;
        let n = differing(&good, &broken).iter().filter(|d| **d).count();
        assert!(
            n > 100,
            "a culling test cutting into the view went unnoticed ({n} px)"
        );
    });
}

#[test]
fn wgpu_culls_on_the_gpu_to_the_cpu_culled_image_in_the_recursion() {
    let scene = crowded("facing-mirrors.toml");
    let assets = assets_of(&scene);
    let mut r = wgpu_stencil(W, H, &assets);
    let f = FrameState::new(&scene, Stage::Oblique, 0.9, W as f32 / H as f32).with_depth(4);
    let mut images = Vec::new();
    for cull in [Cull::Off, Cull::Cpu, Cull::Gpu] {
        r.set_cull(cull);
        images.push(r.render_frame(&f).unwrap());
    }
    // Its counts, read back from the indirect draws, are the CPU's.
    let (cpu, gpu) = (images[1].stats, images[2].stats);
    assert_eq!(cpu.reflection.instances, gpu.reflection.instances);
    assert_eq!(cpu.main.triangles, gpu.main.triangles);
    for (on, image) in [("CPU", &images[1]), ("GPU", &images[2])] {
        let n = differing(&images[0].color, &image.color)
            .iter()
            .filter(|d| **d)
            .count();
        assert_eq!(n, 0, "wgpu: culling on the {on} changed {n} pixels");
        assert_eq!(images[0].stencil, image.stencil, "wgpu, {on}: the stencil");
    }
    r.finish().unwrap();
}

/// Over a jumping grid of 2 500 coarse teapots, many of them crossing the mirror's plane, the
/// GPU keeps every object the CPU keeps in each view (it adds the CPU's slack to its own), at
/// every one of a dozen times: the counts read back from its indirect draws, per pass.
#[test]
fn the_gpu_keeps_what_the_cpu_keeps_as_a_grid_jumps_through_the_mirror() {
    with_validated_context(|ctx| {
        let scene = Scene::teapots(2500);
        let mut assets = assets_of(&scene);
        assets.meshes = vec![planar_reflector::teapot::tessellate(2)];
        let small = OffscreenSettings {
            width: 96,
            height: 60,
            samples: 1,
            ..settings()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), small, &assets).unwrap();
        let (mut cpu_kept, mut gpu_kept) = (0, 0);
        for k in 0..12 {
            let f = FrameState::new(&scene, Stage::Oblique, 0.13 * k as f32, 96.0 / 60.0);
            r.set_cull(Cull::Cpu);
            let cpu = r.render_frame(&f).unwrap().stats;
            r.set_cull(Cull::Gpu);
            let gpu = r.render_frame(&f).unwrap().stats;
            for (pass, c, g) in [
                ("reflection", cpu.reflection, gpu.reflection),
                ("main", cpu.main, gpu.main),
            ] {
                assert!(
                    g.instances >= c.instances,
                    "t = {}: the GPU kept {} of the {pass} pass's objects, the CPU {}",
                    0.13 * k as f32,
                    g.instances,
                    c.instances
                );
            }
            cpu_kept += cpu.reflection.instances;
            gpu_kept += gpu.reflection.instances;
            assert!(cpu.reflection.skipped > 0, "nothing culled at frame {k}");
        }
        println!("reflections kept over 12 frames: CPU {cpu_kept}, GPU {gpu_kept}");
    });
}
