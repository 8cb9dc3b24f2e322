//! The work a planar reflector skips, each skip checked against the unculled frame: the image must
//! be the same pixel for pixel (culling only drops draws that produce no fragment, and scissors
//! only pixels the mask never covers, so any conformant device gives identical images; lavapipe
//! does), and the plan must say it skipped something, so that the test cannot pass by culling
//! nothing. A deliberately wrong plan (the scissor shrunk into the mirror) must be caught.

use crate::common::*;
use glam::DVec3;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::plan::{Cull, PassKind, PlanStats};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;

fn settings() -> OffscreenSettings {
    OffscreenSettings {
        width: W,
        height: H,
        ..OffscreenSettings::default()
    }
}

fn frame(scene: &Scene, stage: Stage, time: f32) -> FrameState {
    FrameState::new(scene, stage, time, W as f32 / H as f32)
}

/// Renders `frame` unculled and culled on the CPU and on the GPU; returns the CPU-culled plan's
/// statistics after checking the three images are identical.
fn culled_equals_unculled(r: &mut OffscreenRenderer, frame: &FrameState, what: &str) -> PlanStats {
    r.set_culling(false);
    let reference = r.render_frame(frame).unwrap();
    // The GPU's culling (`tests/gpu_culling.rs`) must keep the image too.
    r.set_cull(Cull::Gpu);
    let gpu = r.render_frame(frame).unwrap();
    r.set_culling(true);
    let culled = r.render_frame(frame).unwrap();
    for (on, image) in [("CPU", &culled), ("GPU", &gpu)] {
        let differing = differing(&reference.color, &image.color)
            .iter()
            .filter(|d| **d)
            .count();
        assert_eq!(
            differing, 0,
            "{what}: culling on the {on} changed {differing} pixels"
        );
    }
    // The GPU's counts, read back, keep at least what the CPU keeps.
    let (c, g) = (culled.stats, gpu.stats);
    assert!(
        g.reflection.instances >= c.reflection.instances,
        "{what}: {c:?} {g:?}"
    );
    assert!(g.main.instances >= c.main.instances, "{what}: {c:?} {g:?}");
    culled.stats
}

/// A grid of teapots seen from the seed's camera: many reflections lie outside the mirror's
/// portal, some teapots are off screen.
fn grid() -> Scene {
    let mut scene = Scene::teapots(49);
    scene.camera.eye = DVec3::new(0.0, 0.2, 0.4);
    scene
}

#[test]
fn reflections_outside_the_portal_are_skipped_without_changing_the_image() {
    with_validated_context(|ctx| {
        let scene = grid();
        // A coarser teapot: the culling is of its bounds, which hardly move; the frames are
        // three times faster to draw on lavapipe.
        let mut assets = assets_of(&scene);
        assets.meshes = vec![planar_reflector::teapot::tessellate(4)];
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let mut skipped = 0;
        for stage in Stage::ALL {
            for time in [0.0, 0.7, 1.4] {
                let s = culled_equals_unculled(&mut r, &frame(&scene, stage, time), "grid");
                skipped += s.reflection.skipped + s.main.skipped;
            }
        }
        assert!(
            skipped > 0,
            "nothing was culled: the test would prove nothing"
        );
    });
}

/// The same with a second mirror, a wall behind the grid, in stages 1–3, where each mirror's
/// reflection is culled on its own (its portal in stage 3).
#[test]
fn each_mirrors_reflection_is_culled_without_changing_stages_1_to_3() {
    with_validated_context(|ctx| {
        let mut scene = grid();
        scene.more_mirrors.push(planar_reflector::scene::Mirror {
            reflector: planar_reflector::scene::Reflector::placed(
                DVec3::new(0.0, 0.5, -6.0),
                glam::Vec3::ZERO,
                [3.0, 2.0],
            ),
            texture: None,
        });
        let assets = assets_of(&scene);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let mut skipped = 0;
        for stage in [Stage::Mirror, Stage::Blend, Stage::Stencil] {
            let s = culled_equals_unculled(&mut r, &frame(&scene, stage, 0.7), "two mirrors");
            assert_eq!(s.reflections_per_level(), &[2], "{stage:?}");
            skipped += s.reflection.skipped;
        }
        assert!(skipped > 0, "no reflection was culled");
    });
}

#[test]
fn objects_behind_the_camera_are_skipped_in_both_passes() {
    with_validated_context(|ctx| {
        let mut scene = Scene::default();
        let mut behind = scene.objects[0];
        behind.position = DVec3::new(0.3, 0.0, 6.0);
        scene.objects.push(behind);
        let assets = assets_of(&scene);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let s = culled_equals_unculled(&mut r, &frame(&scene, Stage::Oblique, 1.4), "behind");
        assert_eq!(s.main.skipped, 1, "{s:?}");
        assert_eq!(s.reflection.skipped, 1, "{s:?}");
    });
}

#[test]
fn submerged_objects_are_not_reflected_in_stage_4() {
    with_validated_context(|ctx| {
        let scene = Scene::default();
        let assets = assets_of(&scene);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        // t = 0: the teapot is wholly under the floor.
        let s = culled_equals_unculled(&mut r, &frame(&scene, Stage::Oblique, 0.0), "submerged");
        assert_eq!(s.reflection.skipped, 1, "{s:?}");
    });
}

#[test]
fn no_reflection_pass_when_the_mirror_is_behind_or_off_screen() {
    with_validated_context(|ctx| {
        let mut below = Scene::default();
        below.camera.eye = DVec3::new(0.0, -1.6, 1.0);
        below.camera.look_at = DVec3::new(0.0, -1.0, -3.0);
        let mut away = Scene::default();
        away.camera.look_at = DVec3::new(0.0, 1.5, 5.0);
        let assets = assets_of(&below);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        for (scene, what) in [
            (below, "mirror seen from behind"),
            (away, "mirror off screen"),
        ] {
            let f = frame(&scene, Stage::Oblique, 1.4);
            r.set_culling(true);
            let plan = r.plan(&f).unwrap();
            assert_eq!(plan.passes.len(), 1, "{what}");
            assert_eq!(plan.passes[0].kind, PassKind::Single, "{what}");
            culled_equals_unculled(&mut r, &f, what);
        }
    });
}

#[test]
fn the_scissor_is_the_mirrors_rectangle_and_a_smaller_one_is_caught() {
    with_validated_context(|ctx| {
        let scene = Scene::default();
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let f = frame(&scene, Stage::Oblique, 1.4);
        let s = culled_equals_unculled(&mut r, &f, "scissor");
        let rect = s.mirror_rect.expect("the mirror is on screen");
        assert!(rect.area() < (W * H) as u64 / 2, "{rect:?}");
        // The broken plan: the reflection scissored 20 pixels short on every side.
        r.set_culling(true);
        let mut plan = r.plan(&f).unwrap();
        for draw in &mut plan.passes[0].draws {
            let mut small = draw.scissor.expect("scissored");
            small.x += 20;
            small.y += 20;
            small.width -= 40;
            small.height -= 40;
            draw.scissor = Some(small);
        }
        let good = r.render_frame(&f).unwrap().color;
        let broken = r.render_planned(&plan).unwrap().color;
        let n = differing(&good, &broken).iter().filter(|d| **d).count();
        assert!(
            n > 100,
            "a scissor cutting into the mirror went unnoticed ({n} pixels)"
        );
    });
}

#[test]
fn the_wgpu_backend_culls_the_same_on_the_cpu_and_the_gpu_and_keeps_its_image() {
    let scene = grid();
    let assets = assets_of(&scene);
    let mut r = WgpuRenderer::new(
        None,
        true,
        WgpuSettings {
            width: W,
            height: H,
            samples: 4,
            stencil_readback: false,
            indirect_first_instance: true,
            render: RenderOptions::default(),
        },
        &assets,
        &[],
    )
    .unwrap();
    let mut skipped = 0;
    for stage in [Stage::Stencil, Stage::Oblique] {
        let f = frame(&scene, stage, 0.7);
        r.set_culling(false);
        let reference = r.render_frame(&f).unwrap();
        r.set_cull(Cull::Gpu);
        let gpu = r.render_frame(&f).unwrap();
        r.set_culling(true);
        let culled = r.render_frame(&f).unwrap();
        for (on, image) in [("CPU", &culled), ("GPU", &gpu)] {
            let n = differing(&reference.color, &image.color)
                .iter()
                .filter(|d| **d)
                .count();
            assert_eq!(
                n, 0,
                "stage {stage:?}: culling on the {on} changed {n} pixels"
            );
        }
        skipped += culled.stats.reflection.skipped;
    }
    assert!(skipped > 0);
    r.finish().unwrap();
}

/// Reflections the oblique projection draws beyond the ordinary far plane: Lengyel's far plane
/// is skewed and reaches past the ordinary one in places. Culling keeps what the drawn frustum
/// holds, so the culled frame is the unculled one at a camera where some reflected teapots lie
/// in that extra volume (the test first checks there are some).
#[test]
fn culling_keeps_what_the_oblique_frustum_draws_past_the_far_plane() {
    use planar_reflector::culling::{frustum_planes, outside_any, Sphere};
    let mut scene = Scene::default();
    scene.reflector.origin = DVec3::new(-15.0, -1.0, -1.0);
    scene.reflector.u_edge = glam::Vec3::new(30.0, 0.0, 0.0);
    scene.reflector.v_edge = glam::Vec3::new(0.0, 0.0, -30.0);
    scene.camera.far = 9.0;
    scene.camera.look_at = DVec3::new(0.0, -1.5, -3.0);
    let teapot = scene.objects[0];
    scene.objects = (0..60)
        .map(|i| {
            let mut o = teapot;
            o.position = DVec3::new(
                (i % 10) as f64 * 1.6 - 7.2,
                -1.0,
                -3.0 - (i / 10) as f64 * 1.4,
            );
            o.jump = None;
            o
        })
        .collect();
    let f = frame(&scene, Stage::Oblique, 0.0);
    let oblique = f.mirrored_oblique.expect("the camera is above the mirror");
    let drawn = frustum_planes(glam::Mat4::from_cols_array(&oblique.clip_from_world).as_dmat4());
    let ordinary = frustum_planes(f.clip_from_world);
    let bounds = Sphere::of_mesh(&seed_mesh());
    let gained = (0..f.objects().len())
        .filter(|&i| {
            let model = f.objects()[i].model().as_dmat4();
            let s = bounds.transformed(f.mirrors[0].reflection * model);
            outside_any(&ordinary, &s) && !outside_any(&drawn, &s)
        })
        .count();
    assert!(
        gained > 0,
        "no reflection lies where only the oblique frustum reaches"
    );
    with_validated_context(|ctx| {
        let assets = assets_of(&scene);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let stats = culled_equals_unculled(&mut r, &f, "past the far plane");
        println!(
            "{gained} reflections only the oblique frustum holds; {} skipped",
            stats.reflection.skipped
        );
        assert!(
            stats.reflection.skipped + stats.main.skipped > 0,
            "nothing was culled"
        );
    });
}
