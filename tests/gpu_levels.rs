//! `--lod auto` picked on the GPU (`--cull gpu`): the culling pass applies the CPU's rule per
//! object and per view, so every object each view draws is drawn at the level the CPU's rule
//! picks for it there, and the image is the CPU-picked, CPU-culled one, pixel for pixel and
//! stencil for stencil, in the seed's frame and in the recursion, in both backends. A rule held
//! to the wrong budget must be caught.

use std::collections::BTreeMap;
use std::ops::Range;

use crate::common::*;
use glam::DVec3;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::lod::Lod;
use planar_reflector::plan::{Cull, FramePlan, Geometry};
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;

fn settings() -> OffscreenSettings {
    stencil_settings(W, H)
}

/// One view of a plan as drawn: where it drew (pass, pipeline, world, stencil reference and
/// scissor) and each object it drew with the mesh it drew it with.
#[derive(Debug)]
struct ViewDrawn {
    key: String,
    meshes: BTreeMap<u32, u32>,
}

/// The views of `plan`'s last frame, in order, each a run of consecutive object draws with one
/// key; those that drew nothing left out. `drawn` is the frame's drawn instances read back,
/// `ranges` what each GPU culling output drew of them (its command's).
fn views_drawn(plan: &FramePlan, drawn: &[u32], ranges: &[Range<u32>]) -> Vec<ViewDrawn> {
    let mut views: Vec<ViewDrawn> = Vec::new();
    for (p, pass) in plan.passes.iter().enumerate() {
        for draw in &pass.draws {
            let Geometry::Mesh(mesh) = draw.geometry else {
                continue;
            };
            let key = format!(
                "pass {p} {:?} world {} reference {} {:?}",
                draw.pipeline, draw.world.0, draw.stencil_reference, draw.scissor
            );
            let range = match draw.culled {
                Some(output) => ranges[output as usize].clone(),
                None => draw.instances.clone(),
            };
            assert!(
                draw.instances.start <= range.start && range.end <= draw.instances.end,
                "an output drew outside its draw's instances"
            );
            if views.last().is_none_or(|v| v.key != key) {
                views.push(ViewDrawn {
                    key,
                    meshes: BTreeMap::new(),
                });
            }
            let view = views.last_mut().unwrap();
            for &instance in &drawn[range.start as usize..range.end as usize] {
                let again = view.meshes.insert(instance - plan.mirrors, mesh);
                assert!(again.is_none(), "object {instance} drawn twice in a view");
            }
        }
    }
    views.retain(|v| !v.meshes.is_empty());
    views
}

/// Draws `frame_cpu` (levels picked on the CPU) culled on the CPU, and `frame_gpu` (levels
/// left to the GPU) culled on the GPU, with `tamper` applied to the GPU's plan; returns, over
/// all views, how many of the objects both drew the GPU drew at another level, how many of the
/// CPU's the GPU did not draw at all (a coarser level has smaller bounds), and how many both
/// drew.
fn levels_against_cpu(
    r: &mut OffscreenRenderer,
    (frame_cpu, frame_gpu): (&FrameState, &FrameState),
    tamper: impl Fn(&mut FramePlan),
    what: &str,
) -> (usize, usize, usize) {
    r.set_cull(Cull::Cpu);
    let cpu_plan = r.plan(frame_cpu).unwrap();
    let cpu = r.render_planned(&cpu_plan).unwrap();
    let cpu_drawn = r.gpu_drawn_instances(cpu_plan.instance_count()).unwrap();
    let cpu_views = views_drawn(&cpu_plan, &cpu_drawn, &[]);
    r.set_cull(Cull::Gpu);
    let mut gpu_plan = r.plan(frame_gpu).unwrap();
    assert!(
        gpu_plan.culling.outputs.len() > gpu_plan.culling.groups.len(),
        "{what}: the GPU picks no levels"
    );
    assert!(
        gpu_plan.instance_objects.is_empty(),
        "{what}: objects listed"
    );
    tamper(&mut gpu_plan);
    let gpu = r.render_planned(&gpu_plan).unwrap();
    let ranges = r.gpu_drawn_ranges();
    assert_eq!(ranges.len(), gpu_plan.culling.outputs.len(), "{what}");
    let gpu_drawn = r.gpu_drawn_instances(gpu_plan.instance_count()).unwrap();
    let gpu_views = views_drawn(&gpu_plan, &gpu_drawn, &ranges);
    let keys = |views: &[ViewDrawn]| views.iter().map(|v| v.key.clone()).collect::<Vec<_>>();
    assert_eq!(
        keys(&cpu_views),
        keys(&gpu_views),
        "{what}: other views drawn"
    );
    let (mut differ, mut dropped, mut both) = (0, 0, 0);
    let mut levels = std::collections::BTreeSet::new();
    for (c, g) in cpu_views.iter().zip(&gpu_views) {
        for (object, mesh) in &c.meshes {
            let Some(gpu_mesh) = g.meshes.get(object) else {
                println!("{what}: the GPU dropped object {object} of {}", c.key);
                dropped += 1;
                continue;
            };
            both += 1;
            differ += usize::from(gpu_mesh != mesh);
            levels.insert(*mesh);
        }
    }
    println!(
        "{what}: {both} objects drawn by both in {} views, at {} meshes; {differ} at another \
         level, {dropped} dropped by the GPU",
        cpu_views.len(),
        levels.len()
    );
    assert!(
        levels.len() >= 3,
        "{what}: too few levels to tell ({levels:?})"
    );
    if differ == 0 && dropped == 0 {
        let n = differing(&cpu.color, &gpu.color)
            .iter()
            .filter(|d| **d)
            .count();
        assert_eq!(n, 0, "{what}: levels picked on the GPU changed {n} pixels");
        assert_eq!(cpu.stencil, gpu.stencil, "{what}: the stencil changed");
    }
    (differ, dropped, both)
}

/// The frame of `scene` at `time` with its levels picked on the CPU, and the same frame with
/// them left to the GPU.
fn frames(scene: &Scene, lod: &Lod, time: f32, depth: u32) -> (FrameState, FrameState) {
    let frame = FrameState::new(scene, Stage::Oblique, time, W as f32 / H as f32).with_depth(depth);
    let mut cpu = frame.clone();
    lod.apply(&mut cpu, H);
    let mut gpu = frame;
    lod.attach(&mut gpu, H, true);
    (cpu, gpu)
}

#[test]
fn the_gpu_picks_the_levels_the_cpu_rule_picks_in_every_view() {
    with_validated_context(|ctx| {
        // The seed's frame over the benchmark's grid, then shipped scenes' recursions.
        let mut grid = Scene::teapots(400);
        grid.camera.eye = DVec3::new(0.0, 0.2, 0.4);
        for (name, depth, time) in [
            ("grid", 1, 0.3),
            ("floor-and-wall.toml", 1, 0.4),
            ("floor-and-wall.toml", 3, 0.9),
            ("facing-mirrors.toml", 4, 0.2),
        ] {
            let scene = match name {
                "grid" => grid.clone(),
                _ => crowded(name),
            };
            let (assets, lod) = Lod::new(&scene, &assets_of(&scene), 0.5);
            let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
            let (cpu, gpu) = frames(&scene, &lod, time, depth);
            let what = format!("{name}, depth {depth}");
            let (differ, dropped, _) = levels_against_cpu(&mut r, (&cpu, &gpu), |_| {}, &what);
            assert_eq!(differ, 0, "{what}: the GPU picked other levels");
            assert_eq!(dropped, 0, "{what}: the GPU dropped objects the CPU keeps");
        }
    });
}

#[test]
fn a_level_rule_held_to_another_budget_is_caught() {
    with_validated_context(|ctx| {
        let scene = crowded("floor-and-wall.toml");
        let (assets, lod) = Lod::new(&scene, &assets_of(&scene), 0.5);
        let mut r = OffscreenRenderer::new(ctx.clone(), settings(), &assets).unwrap();
        let (cpu, gpu) = frames(&scene, &lod, 0.4, 1);
        // The broken rule: four times the budget, so the GPU draws coarser levels.
        let coarser = |plan: &mut FramePlan| {
            for test in &mut plan.culling.tests {
                test.lod.as_mut().expect("a rule per view").budget *= 4.0;
            }
        };
        let (differ, _, both) = levels_against_cpu(&mut r, (&cpu, &gpu), coarser, "budget × 4");
        assert!(
            differ * 4 > both,
            "a rule with four times the budget went unnoticed ({differ} of {both})"
        );
    });
}

/// In wgpu, with the draws finding their survivors through the commands' first instance and,
/// as on adapters without indirect-first-instance, through each draw's command slot bound as a
/// uniform (`backend::wgpu::indirect`): the same image as the CPU's levels either way.
#[test]
fn wgpu_draws_the_levels_it_picks_on_the_gpu_as_the_cpu_picked_image() {
    let scene = crowded("floor-and-wall.toml");
    let (assets, lod) = Lod::new(&scene, &assets_of(&scene), 0.5);
    let (cpu, gpu) = frames(&scene, &lod, 0.9, 3);
    for first_instance in [true, false] {
        let mut r = wgpu_stencil_with(W, H, &assets, first_instance);
        r.set_cull(Cull::Cpu);
        let on_cpu = r.render_frame(&cpu).unwrap();
        r.set_cull(Cull::Gpu);
        let on_gpu = r.render_frame(&gpu).unwrap();
        let what = format!("wgpu (indirect first instance: {first_instance})");
        let n = differing(&on_cpu.color, &on_gpu.color)
            .iter()
            .filter(|d| **d)
            .count();
        assert_eq!(n, 0, "{what}: levels picked on the GPU changed {n} pixels");
        assert_eq!(
            on_cpu.stencil, on_gpu.stencil,
            "{what}: the stencil changed"
        );
        // The same triangles (the GPU's counts read back), but for the few objects its f32
        // test keeps at its slack.
        let triangles = |c: &planar_reflector::capture::Capture| {
            c.stats.main.triangles + c.stats.reflection.triangles
        };
        let (a, b) = (triangles(&on_cpu) as f64, triangles(&on_gpu) as f64);
        assert!(a > 0.0, "{what}: nothing drawn");
        assert!(
            (a - b).abs() <= 0.02 * a,
            "{what}: triangles {a} on the CPU, {b} on the GPU"
        );
        r.finish().unwrap();
    }
}
