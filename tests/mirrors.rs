//! Several mirrors and mirrors in mirrors (`plan::recursion`): the nested images of two facing
//! mirrors and their sizes, the stencil's recorded level at every pixel against the mirrors'
//! projected footprints, each level's oblique plane, a tilted mirror and the recursive frames
//! against the reference, and a broken clear that the footprint check must catch.

use crate::common;

use std::sync::Arc;

use glam::{DMat4, DVec2, DVec3};
use image::{GrayImage, RgbaImage};

use crate::common::*;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::plan::{self, state_of, MeshInfo, PipelineId, PlanOptions, StencilUse};
use planar_reflector::reference::{ReferenceOptions, ReferenceScene};
use planar_reflector::scene::{Reflector, Scene, Stage};
use planar_reflector::scene_file;

const W: u32 = 480;
const H: u32 = 300;
/// The teapot's pose in every frame here: its jump frozen.
const TIME: f32 = 0.0;

fn scene_asset(name: &str) -> Scene {
    scene_file::load(&scene_path(name)).unwrap()
}

/// The hall of mirrors, its jump frozen, its mirrors at `alpha`.
fn facing_mirrors(alpha: f32) -> Scene {
    let mut scene = scene_asset("facing-mirrors.toml");
    scene.set_jumps(false);
    for i in 0..scene.mirror_count() {
        scene.mirror_mut(i).alpha = alpha;
    }
    scene
}

fn frame(scene: &Scene, depth: u32) -> FrameState {
    FrameState::new(scene, Stage::Oblique, TIME, W as f32 / H as f32).with_depth(depth)
}

fn settings(stencil_readback: bool) -> OffscreenSettings {
    OffscreenSettings {
        width: W,
        height: H,
        samples: 1,
        stencil_readback,
        ..OffscreenSettings::default()
    }
}

/// The image and the stencil of `frame`, on a validated device.
fn render(
    ctx: &Arc<planar_reflector::backend::vulkan::vk::Context>,
    assets: &SceneAssets,
    frame: &FrameState,
    overrides: &[(PipelineId, plan::PipelineState)],
) -> (RgbaImage, GrayImage) {
    let mut renderer =
        OffscreenRenderer::with_overrides(ctx.clone(), settings(true), assets, overrides).unwrap();
    let capture = renderer.render_frame(frame).unwrap();
    (capture.color, capture.stencil.unwrap())
}

/// The level the recursion must record at a pixel: how many mirrors its ray meets from the
/// front, bouncing off each, up to `depth + 1` (the last level's mirrors are drawn, not
/// reflected), and the path of mirrors it takes (each index + 1, a digit in base 17). The
/// geometry alone: the frames checked against it have no objects.
fn expected_path(frame: &FrameState, x: u32, y: u32) -> (u32, u64) {
    let bounces = frame.depth as usize + 1;
    let path = common::walk::ray_walk(frame, (W, H), f64::INFINITY, (x, y), bounces);
    let digits = path.iter().fold(0u64, |p, &i| p * 17 + i as u64 + 1);
    (path.len() as u32, digits)
}

/// Pixels whose recorded level (the stencil's high four bits) differs from the footprints', away
/// from footprint edges (a pixel with a neighbour whose ray takes another path of mirrors is an
/// edge: its centre may fall either side of the rasterized edge, or on the line where two
/// mirrors meet), and the number of pixels checked.
fn level_mismatches(frame: &FrameState, stencil: &GrayImage) -> (usize, usize, [usize; 16]) {
    let expected: Vec<(u32, u64)> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| expected_path(frame, x, y))
        .collect();
    let at = |x: u32, y: u32| expected[(y * W + x) as usize];
    let (mut wrong, mut checked) = (0, 0);
    let mut per_level = [0usize; 16];
    for y in 1..H - 1 {
        for x in 1..W - 1 {
            let (level, path) = at(x, y);
            let edge = (0..9).any(|k| at(x + k % 3 - 1, y + k / 3 - 1).1 != path);
            if edge {
                continue;
            }
            checked += 1;
            per_level[level as usize] += 1;
            if (stencil.get_pixel(x, y)[0] >> 4) as u32 != level {
                wrong += 1;
            }
        }
    }
    (wrong, checked, per_level)
}

#[test]
fn each_pixel_records_the_level_of_the_mirror_footprints_it_lies_in() {
    let checks = [
        ("facing-mirrors.toml", 4, 6),
        ("floor-and-wall.toml", 2, 3),
        // One mirror at depth 2: the recursive frame (a mirror does not see itself).
        ("wall-mirror.toml", 2, 2),
    ];
    with_validated_context(|ctx| {
        for (name, depth, levels) in checks {
            let mut scene = scene_asset(name);
            scene.objects.clear();
            let assets = assets_of(&scene);
            let frame = frame(&scene, depth);
            let (_, stencil) = render(ctx, &assets, &frame, &[]);
            let (wrong, checked, per_level) = level_mismatches(&frame, &stencil);
            println!("{name} --depth {depth}: {wrong} of {checked} wrong; per level {per_level:?}");
            assert_eq!(wrong, 0, "{name}: {wrong} pixels record the wrong level");
            // Every level the geometry has is on screen, each in more than a few pixels.
            let seen = per_level.iter().filter(|&&n| n > 20).count();
            assert_eq!(seen, levels, "{name}: levels on screen {per_level:?}");
            // The level bits are back to 0 everywhere: every leave undid its enter.
            assert!(stencil.pixels().all(|p| p[0] & 0x0F == 0));
        }
    });
}

/// The test that must fail: the clear inside a mirror drawn without its stencil test paints (and
/// records) the whole scissor rectangle, not the mirror's footprint.
#[test]
fn a_clear_without_its_stencil_test_is_caught_by_the_footprints() {
    let mut scene = scene_asset("floor-and-wall.toml");
    scene.objects.clear();
    let assets = assets_of(&scene);
    let frame = frame(&scene, 2);
    let mut broken = state_of(PipelineId::MirrorClear);
    broken.stencil = StencilUse::Off;
    with_validated_context(|ctx| {
        let (_, stencil) = render(ctx, &assets, &frame, &[(PipelineId::MirrorClear, broken)]);
        let (wrong, checked, _) = level_mismatches(&frame, &stencil);
        println!("broken clear: {wrong} of {checked} wrong");
        assert!(wrong > checked / 20, "{wrong} of {checked}");
    });
}

/// The screen box of the teapot's vertices seen through `transform` (the product of the
/// reflections along a path), in pixels: `(min, max)`.
fn projected_box(
    frame: &FrameState,
    transform: DMat4,
    mesh: &planar_reflector::teapot::Mesh,
) -> (DVec2, DVec2) {
    let model = transform * frame.objects()[0].model().as_dmat4();
    let mut lo = DVec2::splat(f64::MAX);
    let mut hi = DVec2::splat(f64::MIN);
    for v in &mesh.vertices {
        let p = DVec3::from_array(v.position.map(f64::from));
        let clip = frame.clip_from_world * model.transform_point3(p).extend(1.0);
        let pixel = DVec2::new(
            (clip.x / clip.w + 1.0) * 0.5 * W as f64,
            (clip.y / clip.w + 1.0) * 0.5 * H as f64,
        );
        lo = lo.min(pixel);
        hi = hi.max(pixel);
    }
    (lo, hi)
}

/// The box of pixels recorded at `level` that are not the clear colour.
fn measured_box(
    image: &RgbaImage,
    stencil: &GrayImage,
    level: u32,
    clear: [f32; 3],
) -> Option<(DVec2, DVec2)> {
    let mut found: Option<(DVec2, DVec2)> = None;
    for (x, y, p) in image.enumerate_pixels() {
        if (stencil.get_pixel(x, y)[0] >> 4) as u32 != level || max_abs_difference(p, clear) < 12.0
        {
            continue;
        }
        let (lo, hi) = (
            DVec2::new(x as f64, y as f64),
            DVec2::new(x as f64 + 1.0, y as f64 + 1.0),
        );
        found = Some(found.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
    }
    found
}

#[test]
fn two_facing_mirrors_show_k_nested_images_that_shrink_as_the_geometry_says() {
    const K: u32 = 4;
    let scene = facing_mirrors(0.0);
    let assets = assets_of(&scene);
    let frame = frame(&scene, K);
    let clear = [
        scene.clear_color[0] * 255.0,
        scene.clear_color[1] * 255.0,
        scene.clear_color[2] * 255.0,
    ];
    let mesh = &assets.meshes[0];
    with_validated_context(|ctx| {
        let (image, stencil) = render(ctx, &assets, &frame, &[]);
        image.save(output_dir().join("mirrors-facing.png")).unwrap();
        let mut transform = DMat4::IDENTITY;
        let mut heights = Vec::new();
        for level in 0..=K {
            // The camera faces the first mirror: the path alternates from it.
            if level > 0 {
                transform *= frame.mirrors[((level - 1) % 2) as usize].reflection;
            }
            let (lo, hi) = projected_box(&frame, transform, mesh);
            let (mlo, mhi) = measured_box(&image, &stencil, level, clear)
                .unwrap_or_else(|| panic!("no teapot at level {level}"));
            println!("level {level}: projected {lo:.1}..{hi:.1}, drawn {mlo:.1}..{mhi:.1}");
            // The rasterized silhouette covers pixel centres inside the projected outline.
            for (p, m) in [(lo, mlo), (hi, mhi)] {
                assert!(
                    (p - m).abs().max_element() <= 1.5,
                    "level {level}: {p} against {m}"
                );
            }
            heights.push(hi.y - lo.y);
        }
        for pair in heights.windows(2) {
            assert!(pair[1] < 0.9 * pair[0], "images do not shrink: {heights:?}");
        }
        // Past the last level the mirrors show nothing reflected.
        assert!(measured_box(&image, &stencil, K + 1, clear).is_none());
    });
}

/// Each level's oblique projection puts its near plane on the image of the mirror the level is
/// seen through: a point is clipped exactly where it lies on the camera's side of that plane.
#[test]
fn every_levels_oblique_plane_keeps_nothing_in_front_of_its_mirror() {
    let scene = facing_mirrors(0.15);
    let frame = frame(&scene, 4);
    let mesh = assets_of(&scene).meshes.remove(0);
    let plan = plan::build(
        &frame,
        &[MeshInfo::of(&mesh)],
        &PlanOptions {
            width: W,
            height: H,
            clip_distance: true,
            cull: true,
            method: plan::ReflectionMethod::Stencil,
            ..PlanOptions::new(0, 0)
        },
    );
    assert_eq!(plan.stats.reflections_per_level(), &[1, 1, 1, 1]);
    let views: Vec<_> = plan.worlds[3..]
        .iter()
        .filter(|w| {
            w.clip_plane != [0.0, 0.0, 0.0, 1.0]
                && w.world_transform != glam::Mat4::IDENTITY.to_cols_array()
        })
        .collect();
    assert!(views.len() >= 4, "{} views", views.len());
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut random = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for world in views {
        let clip_from_world = glam::Mat4::from_cols_array(&world.clip_from_world).as_dmat4();
        let plane = glam::Vec4::from_array(world.clip_plane).as_dvec4();
        let mut clipped = 0;
        for _ in 0..2000 {
            let p = DVec3::new(random() - 0.5, random() - 0.5, -random()) * 30.0;
            let side = plane.dot(p.extend(1.0));
            if side.abs() < 1e-3 {
                continue;
            }
            let z = (clip_from_world * p.extend(1.0)).z;
            assert_eq!(
                z < 0.0,
                side < 0.0,
                "point {p} at {side} from the plane, clip z {z}"
            );
            clipped += usize::from(z < 0.0);
        }
        assert!(clipped > 0, "no point in front of the mirror was sampled");
    }
}

/// The reference's image of `scene` at `depth`, 64 samples per pixel.
fn trace(scene: &Scene, assets: &SceneAssets, depth: u32) -> RgbaImage {
    ReferenceScene::new(scene, assets, 64)
        .unwrap()
        .render(&frame(scene, depth), W, H, &ReferenceOptions::default())
        .unwrap()
        .image
}

/// A W × H renderer at the defaults (MSAA 4).
fn renderer(
    ctx: &Arc<planar_reflector::backend::vulkan::vk::Context>,
    assets: &SceneAssets,
) -> OffscreenRenderer {
    let settings = OffscreenSettings {
        width: W,
        height: H,
        ..OffscreenSettings::default()
    };
    OffscreenRenderer::new(ctx.clone(), settings, assets).unwrap()
}

fn vulkan(
    ctx: &Arc<planar_reflector::backend::vulkan::vk::Context>,
    scene: &Scene,
    assets: &SceneAssets,
    depth: u32,
) -> RgbaImage {
    let mut renderer = renderer(ctx, assets);
    renderer.render_frame(&frame(scene, depth)).unwrap().color
}

#[test]
fn a_tilted_mirror_and_the_recursive_frames_match_the_reference() {
    // The wall mirror turned 25° about y and tipped 15° back, alone: the seed's two passes.
    let mut tilted = scene_asset("wall-mirror.toml");
    tilted.set_jumps(false);
    let centre = tilted.reflector.centre();
    tilted.reflector = Reflector {
        alpha: tilted.reflector.alpha,
        ..Reflector::placed(centre, glam::Vec3::new(-15.0, 25.0, 0.0), [5.0, 3.5])
    };
    let mut facing = facing_mirrors(0.15);
    facing.set_jumps(false);
    let mut corner = scene_asset("floor-and-wall.toml");
    corner.set_jumps(false);
    // (scene, depth, mean FLIP bound, p99 FLIP bound, share of pixels over FLIP 0.5)
    let cases = [
        ("tilted wall mirror", &tilted, 1, 0.01, 0.4, 0.001),
        ("facing mirrors", &facing, 4, 0.008, 0.4, 0.001),
        ("floor and wall", &corner, 2, 0.015, 0.15, 0.001),
    ];
    with_validated_context(|ctx| {
        for (name, scene, depth, mean, p99, over) in cases {
            let assets = assets_of(scene);
            let reference = trace(scene, &assets, depth);
            let image = vulkan(ctx, scene, &assets, depth);
            let c = compare(&reference, &image);
            let share = c.count_over(0.5) as f64 / (W * H) as f64;
            println!(
                "{name}: mean FLIP {:.4}, p99 {:.3}, over 0.5 {:.4}",
                c.mean_flip, c.p99_flip, share
            );
            assert!(c.mean_flip < mean, "{name}: mean FLIP {}", c.mean_flip);
            assert!(c.p99_flip < p99, "{name}: p99 FLIP {}", c.p99_flip);
            assert!(share < over, "{name}: {share} over 0.5");
        }
    });
}

/// Nothing beyond a view's far plane is drawn, mirrors as objects: with the far plane at 9 the
/// hall of mirrors' second image of the near mirror (some 13 away through the far one) lies
/// beyond it, so the rasterizer clips that mirror and the reference must not draw it either.
/// Held to the reference within the recursive frames' bounds above.
#[test]
fn a_mirror_beyond_a_views_far_plane_is_drawn_by_neither() {
    let mut scene = facing_mirrors(0.6);
    scene.camera.far = 9.0;
    let assets = assets_of(&scene);
    let reference = trace(&scene, &assets, 3);
    let image = with_validated_context(|ctx| vulkan(ctx, &scene, &assets, 3));
    let c = compare(&reference, &image);
    let share = c.count_over(0.5) as f64 / (W * H) as f64;
    println!(
        "far plane 9: mean FLIP {:.4}, p99 {:.3}, over 0.5 {share:.4}",
        c.mean_flip, c.p99_flip
    );
    assert!(c.mean_flip < 0.008, "mean FLIP {}", c.mean_flip);
    assert!(c.p99_flip < 0.4, "p99 FLIP {}", c.p99_flip);
    assert!(share < 0.001, "{share} over 0.5");
}

/// The wgpu backend executes the same recursive plan: its images agree with Vulkan's (at edges
/// the two MSAA resolves may differ by a level or two) and its stencil, at one sample, is
/// Vulkan's to the bit.
#[test]
fn wgpu_draws_the_recursive_frames_as_vulkan_does() {
    let cases = [
        (scene_path("facing-mirrors.toml"), 4),
        (scene_path("floor-and-wall.toml"), 2),
        (test_scene_path("back-in-floor.toml"), 2),
    ];
    for (path, depth) in cases {
        let name = path.file_name().unwrap().to_string_lossy();
        let mut scene = scene_file::load(&path).unwrap();
        scene.set_jumps(false);
        let assets = assets_of(&scene);
        let frames = [frame(&scene, depth)];
        let [vulkan, wgpu] = render_both((W, H), Default::default(), &assets, &frames).remove(0);
        let differing = off_by_more_than(&vulkan, &wgpu, 2);
        println!("{name}: {differing} pixels differ by more than 2 levels");
        assert!(differing <= (W * H / 1000) as usize, "{name}: {differing}");
        let vulkan_stencil = with_validated_context(|ctx| render(ctx, &assets, &frames[0], &[]).1);
        let mut w = planar_reflector::backend::wgpu::WgpuRenderer::new(
            None,
            true,
            planar_reflector::backend::wgpu::WgpuSettings {
                width: W,
                height: H,
                samples: 1,
                stencil_readback: true,
                indirect_first_instance: true,
                render: Default::default(),
            },
            &assets,
            &[],
        )
        .unwrap();
        let wgpu_stencil = w.render_frame(&frames[0]).unwrap().stencil.unwrap();
        w.finish().unwrap();
        assert_eq!(
            planar_reflector::compare::stencil_difference(&vulkan_stencil, &wgpu_stencil),
            0,
            "{name}: the stencils differ"
        );
    }
}

/// A mirror seen from behind inside a view through a mirror is drawn as the camera's view draws
/// one, its texture over the clear colour: a panel standing on a floor mirror, the camera behind
/// the panel (`tests/scenes/back-in-floor.toml`), shows the panel's back in the floor. The frame
/// matches the reference within the recursive frames' bounds; with the back's draw writing
/// nothing (views skipping such mirrors, as they did) the reflected back is missing and the
/// frame must fail them.
#[test]
fn a_mirror_seen_from_behind_in_a_mirror_is_drawn_as_the_reference_traces_it() {
    let mut scene = scene_file::load(&test_scene_path("back-in-floor.toml")).unwrap();
    scene.set_jumps(false);
    let assets = assets_of(&scene);
    let reference = trace(&scene, &assets, 2);
    let skipped = plan::PipelineState {
        color_write: false,
        depth_write: false,
        ..state_of(PipelineId::MirrorBack)
    };
    let (drawn, without) = with_validated_context(|ctx| {
        let drawn = vulkan(ctx, &scene, &assets, 2);
        let settings = OffscreenSettings {
            width: W,
            height: H,
            ..OffscreenSettings::default()
        };
        let overrides = [(PipelineId::MirrorBack, skipped)];
        let mut r =
            OffscreenRenderer::with_overrides(ctx.clone(), settings, &assets, &overrides).unwrap();
        (drawn, r.render_frame(&frame(&scene, 2)).unwrap().color)
    });
    let (c, broken) = (compare(&reference, &drawn), compare(&reference, &without));
    let share = |c: &planar_reflector::image_compare::Comparison, level| {
        c.count_over(level) as f64 / (W * H) as f64
    };
    println!(
        "drawn: mean FLIP {:.4}, p99 {:.3}, over 0.2 {:.4}; without the back: mean {:.4}, p99 {:.3}, over 0.2 {:.4}",
        c.mean_flip,
        c.p99_flip,
        share(&c, 0.2),
        broken.mean_flip,
        broken.p99_flip,
        share(&broken, 0.2)
    );
    // The p99 bound is looser than the other scenes': much of this frame is the textures' fine
    // cracks seen at a distance, which the reference's samples and the mipmapped, MSAA
    // rasterizer filter differently. Pixels over 0.2 set the two frames apart: the missing
    // back leaves some 5 % of the frame wrong.
    assert!(c.mean_flip < 0.015, "mean FLIP {}", c.mean_flip);
    assert!(c.p99_flip < 0.25, "p99 FLIP {}", c.p99_flip);
    assert!(share(&c, 0.5) < 0.001, "{} over 0.5", share(&c, 0.5));
    assert!(share(&c, 0.2) < 0.002, "{} over 0.2", share(&c, 0.2));
    assert!(
        share(&broken, 0.2) > 0.01,
        "without the back: {}",
        share(&broken, 0.2)
    );
}

/// A reference stopped one level short is far from the frame where the last level's teapot is.
#[test]
fn the_reference_one_level_short_does_not_match() {
    let scene = facing_mirrors(0.15);
    let assets = assets_of(&scene);
    with_validated_context(|ctx| {
        let image = vulkan(ctx, &scene, &assets, 2);
        let short = compare(&trace(&scene, &assets, 1), &image);
        let full = compare(&trace(&scene, &assets, 2), &image);
        println!(
            "over FLIP 0.5: {} against depth 1, {} against depth 2",
            short.count_over(0.5),
            full.count_over(0.5)
        );
        assert!(short.count_over(0.5) > 4 * full.count_over(0.5) + 50);
    });
}

/// One mirror at depth 2 takes the recursive frame (one pass, objects first, the mirror's region
/// cleared by a quad) where depth 1 takes the seed's two passes: the images agree but for edge
/// samples resolved in another order.
#[test]
fn the_recursive_frame_of_one_mirror_is_the_seeds_frame() {
    let scene = Scene::default();
    let assets = assets_of(&scene);
    with_validated_context(|ctx| {
        for time in [0.3, 1.2, 2.0] {
            let mut renderer = renderer(ctx, &assets);
            let at = |depth| {
                FrameState::new(&scene, Stage::Oblique, time, W as f32 / H as f32).with_depth(depth)
            };
            let seed = renderer.render_frame(&at(1)).unwrap();
            let recursive = renderer.render_frame(&at(2)).unwrap();
            assert!(recursive.stats.recursive && !seed.stats.recursive);
            assert_eq!(recursive.stats.reflections_per_level(), &[1]);
            assert_eq!(seed.stats.reflections_per_level(), &[1]);
            let differing = off_by_more_than(&seed.color, &recursive.color, 2);
            println!("t = {time}: {differing} pixels differ by more than 2 levels");
            assert!(
                differing <= (W * H / 1000) as usize,
                "t = {time}: {differing}"
            );
        }
    });
}
