//! The hard cases of planar reflection, each with its defined behaviour, rendered on the GPU with
//! validation on. "Reflection pixels" are where a frame differs from itself without the
//! reflected teapot; the footprint is the ground quad's, from the frame's matrices.

use crate::common::*;
use glam::{DVec3, Vec3};
use image::RgbaImage;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::coverage::Coverage;
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::reference::{ReferenceOptions, ReferenceScene};
use planar_reflector::scene::{ClipChoice, ClipMethod, Scene, Stage, OBLIQUE_CONDITION_LIMIT};

const W: u32 = 430;
const H: u32 = 270;

fn settings() -> OffscreenSettings {
    OffscreenSettings {
        width: W,
        height: H,
        ..OffscreenSettings::default()
    }
}

fn frame(scene: &Scene, time: f32, clip: ClipChoice) -> FrameState {
    FrameState::new(scene, Stage::Oblique, time, W as f32 / H as f32).with_clip(clip)
}

struct Rendered {
    image: RgbaImage,
    /// The same frame without the reflected teapot.
    without: RgbaImage,
    inside: usize,
    outside: usize,
}

fn render(r: &mut OffscreenRenderer, f: &FrameState) -> Rendered {
    let image = r.render_frame(f).unwrap().color;
    let without = r
        .render_frame(&f.clone().without_reflection())
        .unwrap()
        .color;
    let footprint = ground_footprint(f, W, H, 1.5);
    let (mut inside, mut outside) = (0, 0);
    for (changed, c) in differing(&image, &without).into_iter().zip(footprint) {
        match (changed, c) {
            (true, Coverage::Inside) => inside += 1,
            (true, Coverage::Outside) => outside += 1,
            _ => {}
        }
    }
    Rendered {
        image,
        without,
        inside,
        outside,
    }
}

fn eye_above_mirror(height: f32) -> Scene {
    let mut scene = Scene::default();
    scene.camera.eye = DVec3::new(0.0, -1.0 + height as f64, 1.0);
    scene.camera.look_at = DVec3::new(0.0, -1.3, -3.0);
    scene
}

/// ρ grows as 1/h when the eye nears the plane. At 10⁻¹ and 10⁻³ the oblique matrix is kept
/// (ρ ≈ 0.8 and 74); at 10⁻⁵ (ρ ≈ 7400) `Auto` falls back to clip distances. At every height the
/// method chosen is held to the ray-traced reference of the same frame, not to another method
/// (at 10⁻⁵ that other method would be itself).
#[test]
fn eye_near_the_mirror_falls_back_when_ill_conditioned() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        for (height, expected) in [
            (1e-1, ClipMethod::Oblique),
            (1e-3, ClipMethod::Oblique),
            (1e-5, ClipMethod::ClipDistance),
        ] {
            let scene = eye_above_mirror(height);
            let auto = frame(&scene, 1.4, ClipChoice::Auto);
            let rho = auto.oblique_conditioning.unwrap();
            assert_eq!(
                r.clip_method(&auto),
                Some(expected),
                "h = {height}: ρ = {rho}"
            );
            assert_eq!(
                rho > OBLIQUE_CONDITION_LIMIT,
                expected != ClipMethod::Oblique
            );
            let chosen = render(&mut r, &auto);
            assert_eq!(
                chosen.outside, 0,
                "h = {height}: reflection outside the mirror"
            );
            against_reference(&scene, &auto, &chosen.image, &format!("h = {height}"));
        }
    });
}

/// Looking at the mirror from behind: no reflection is drawn (not a wrong one), the ground is.
#[test]
fn eye_below_the_mirror_skips_the_reflection_and_draws_the_ground() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &flat_texture());
        let mut scene = Scene::default();
        scene.camera.eye = DVec3::new(0.0, -1.6, 1.0);
        scene.camera.look_at = DVec3::new(0.0, -1.0, -3.0);
        for clip in [ClipChoice::Auto, ClipChoice::Forced(ClipMethod::Discard)] {
            let f = frame(&scene, 1.4, clip);
            assert!(!f.mirror_in_front);
            assert_eq!(r.clip_method(&f), None);
            let result = render(&mut r, &f);
            assert_eq!(result.inside + result.outside, 0, "a reflection was drawn");
            let footprint = ground_footprint(&f, W, H, 1.5);
            let expected = blend(scene.reflector.alpha, FLAT.map(f32::from), clear_255());
            let ground = result
                .image
                .pixels()
                .zip(&footprint)
                .filter(|(p, c)| **c == Coverage::Inside && max_abs_difference(p, expected) <= 2.0)
                .count();
            assert!(ground > 1000, "the ground is not drawn ({ground} pixels)");
        }
    });
}

/// `image` of `frame` of `scene` held to the ray-traced reference of the same frame: mean FLIP
/// under 0.01 and under 0.5 % of the pixels over FLIP 0.5. Returns the mean FLIP.
fn against_reference(scene: &Scene, frame: &FrameState, image: &RgbaImage, what: &str) -> f32 {
    let c = compare(&reference(scene, frame), image);
    let over = c.count_over(0.5);
    println!(
        "{what}: mean FLIP {} against the reference, {over} pixels over 0.5",
        c.mean_flip
    );
    assert!(
        c.mean_flip < 0.01 && over < (W * H) as usize / 200,
        "{what}: mean FLIP {} against the reference, {over} pixels over 0.5",
        c.mean_flip
    );
    c.mean_flip
}

/// The ray-traced reference of `frame` of `scene`, 16 samples per pixel.
fn reference(scene: &Scene, frame: &FrameState) -> RgbaImage {
    ReferenceScene::new(scene, &seed_assets(&seed_texture()), 32)
        .unwrap()
        .render(frame, W, H, &ReferenceOptions { spp: 16, seed: 0 })
        .unwrap()
        .image
}

/// The reflection alone held to the reference's: the mean FLIP over the pixels where either
/// shows the reflected teapot (where its frame differs from the same frame without it), under
/// `bound`. A whole-frame mean cannot see a small reflection wrong: the grazing view's is about
/// 0.1 % of the frame. Returns the mean FLIP and the pixels it is taken over.
fn reflection_against_reference(
    scene: &Scene,
    frame: &FrameState,
    drawn: &Rendered,
    bound: f64,
    what: &str,
) -> (f64, usize) {
    let traced_image = reference(scene, frame);
    let traced_without = reference(scene, &frame.clone().without_reflection());
    let shown = differing(&drawn.image, &drawn.without);
    let traced = differing(&traced_image, &traced_without);
    let pixels: Vec<usize> = (0..shown.len())
        .filter(|&i| shown[i] || traced[i])
        .collect();
    let flip = compare(&traced_image, &drawn.image).flip;
    let mean = pixels.iter().map(|&i| flip[i] as f64).sum::<f64>() / pixels.len().max(1) as f64;
    println!(
        "{what}: the reflection's {} pixels at mean FLIP {mean} against the reference's",
        pixels.len()
    );
    assert!(
        mean < bound,
        "{what}: the reflection's {} pixels at mean FLIP {mean} against the reference's",
        pixels.len()
    );
    (mean, pixels.len())
}

/// A view 0.1° below the mirror's plane from 0.05 above it, and the plane edge-on (the eye in
/// it): the first reflects the teapot's foot inside the mirror only, as the reference does (the
/// whole frame, and the reflection's own pixels); the second reflects nothing; neither errs.
#[test]
fn grazing_and_edge_on_views() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        // A long mirror and a large teapot standing on it 80 away: from 0.05 above the plane
        // the rays meet the mirror at under 2°, and the teapot's lowest two units are seen in it.
        let mut grazing = Scene::default();
        grazing.reflector.origin = DVec3::new(-30.0, -1.0, -1.0);
        grazing.reflector.u_edge = Vec3::new(60.0, 0.0, 0.0);
        grazing.reflector.v_edge = Vec3::new(0.0, 0.0, -200.0);
        grazing.objects[0].position = DVec3::new(0.0, -1.0, -80.0);
        grazing.objects[0].scale = Vec3::splat(4.0);
        grazing.objects[0].jump = None;
        grazing.camera.far = 300.0;
        grazing.camera.eye = DVec3::new(0.0, -0.95, 1.0);
        let angle = 0.1f64.to_radians();
        grazing.camera.look_at =
            grazing.camera.eye + DVec3::new(0.0, -angle.sin(), -angle.cos()) * 4.0;
        let f = frame(&grazing, 1.4, ClipChoice::Auto);
        assert!(r.clip_method(&f).is_some());
        let result = render(&mut r, &f);
        assert_eq!(result.outside, 0);
        assert!(
            result.inside > 40,
            "the grazing view reflects only {} pixels",
            result.inside
        );
        against_reference(&grazing, &f, &result.image, "grazing");
        // Lavapipe: 0.067 over about 200 pixels, nearly all on the teapot's outline.
        reflection_against_reference(&grazing, &f, &result, 0.15, "grazing");

        let mut edge_on = Scene::default();
        edge_on.camera.eye = DVec3::new(0.0, -1.0, 1.0);
        edge_on.camera.look_at = DVec3::new(0.0, -1.0, -3.0);
        let f = frame(&edge_on, 1.4, ClipChoice::Auto);
        assert!(!f.mirror_in_front);
        let result = render(&mut r, &f);
        assert_eq!(result.inside + result.outside, 0);
    });
}

/// A reflected teapot near the far plane of the original frustum (45 of 50 units away) over a
/// long mirror: the oblique frustum's skewed far plane passes through Lengyel's corner Q and
/// keeps all of it (`C′z ≥ 0` here: the kept side lies ahead), so the oblique image equals the
/// clip-distance one.
#[test]
fn far_plane_skew_keeps_a_distant_reflection() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let mut scene = Scene::default();
        scene.reflector.origin = DVec3::new(-20.0, -1.0, -1.0);
        scene.reflector.u_edge = Vec3::new(40.0, 0.0, 0.0);
        scene.reflector.v_edge = Vec3::new(0.0, 0.0, -48.0);
        scene.objects[0].position = DVec3::new(0.0, 0.0, -45.0);
        scene.objects[0].scale = Vec3::ONE;
        let oblique = render(
            &mut r,
            &frame(&scene, 0.9, ClipChoice::Forced(ClipMethod::Oblique)),
        );
        let clipped = render(
            &mut r,
            &frame(&scene, 0.9, ClipChoice::Forced(ClipMethod::ClipDistance)),
        );
        assert!(clipped.inside > 100, "no reflection to compare");
        let ratio = oblique.inside as f64 / clipped.inside as f64;
        assert!(
            (0.98..=1.02).contains(&ratio),
            "oblique keeps {ratio} of the reflection"
        );
        assert!(compare(&clipped.image, &oblique.image).mean_flip < 0.005);
    });
}

/// The whole scene moved by 10³, 10⁵, 10⁶ and 10⁷ units along the diagonal. Positions are f64
/// and frames are composed around the eye, so the image is the one at the origin: mean FLIP
/// under 0.001 and the reflection's pixel count within 0.5 %.
#[test]
fn large_coordinates_keep_the_reflection_in_place() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let base = Scene::default();
        let reference = render(&mut r, &frame(&base, 0.5, ClipChoice::Auto));
        for offset in [1e3f64, 1e5, 1e6, 1e7] {
            let t = DVec3::splat(offset);
            let mut scene = base.clone();
            scene.translate(t);
            let moved = render(&mut r, &frame(&scene, 0.5, ClipChoice::Auto));
            let c = compare(&reference.image, &moved.image);
            let ratio = moved.inside as f64 / reference.inside as f64;
            assert!(
                c.mean_flip < 1e-3,
                "offset {offset}: mean FLIP {}",
                c.mean_flip
            );
            assert!(
                (0.995..=1.005).contains(&ratio),
                "offset {offset}: reflection ×{ratio}"
            );
        }
    });
}

/// The teapot crossing the floor (y(t) = −1.4): the oblique near plane clips exactly at the
/// mirror, as clip distances and discard do per pixel, so the water line is the same in all three
/// within a one-pixel band: differing pixels at most twice the teapot's width on screen.
#[test]
fn contact_at_the_water_line_has_no_gap_or_double_band() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let time = (0.4f32 / 1.8).asin();
        let scene = Scene::default();
        assert!((scene.objects[0].jump.unwrap().height(time) + 1.4).abs() < 1e-5);
        let oblique = render(
            &mut r,
            &frame(&scene, time, ClipChoice::Forced(ClipMethod::Oblique)),
        );
        let teapot_width = {
            let f = frame(&scene, time, ClipChoice::Auto);
            let (min, max) = teapot_screen_box(&f, W, H);
            (max.x - min.x) as usize
        };
        for method in [ClipMethod::ClipDistance, ClipMethod::Discard] {
            let other = render(&mut r, &frame(&scene, time, ClipChoice::Forced(method)));
            let band = differing(&oblique.image, &other.image)
                .iter()
                .filter(|d| **d)
                .count();
            assert!(band <= 2 * teapot_width, "{method:?}: {band} pixels differ");
        }
        // And the submerged half really is clipped: unclipped, far more is reflected.
        let unclipped = render(
            &mut r,
            &frame(&scene, time, ClipChoice::Forced(ClipMethod::None)),
        );
        assert!(unclipped.inside > oblique.inside + 200);
    });
}

/// A mirror tilted 15° about the x axis: the plane, the reflection matrix and the clip plane all
/// follow it; the reflection stays inside the mirror, and each clip method's frame, and its
/// reflection's own pixels, agree with the reference's.
#[test]
fn a_tilted_mirror() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let mut scene = Scene::default();
        let tilt = 15f32.to_radians();
        scene.reflector.v_edge = Vec3::new(0.0, 4.0 * tilt.sin(), -4.0 * tilt.cos());
        let f = frame(&scene, 1.2, ClipChoice::Auto);
        assert_eq!(r.clip_method(&f), Some(ClipMethod::Oblique));
        let oblique = render(&mut r, &f);
        assert_eq!(oblique.outside, 0);
        assert!(oblique.inside > 500);
        against_reference(&scene, &f, &oblique.image, "tilted, oblique");
        // Lavapipe: 0.037 over about 2100 pixels, each clip method.
        reflection_against_reference(&scene, &f, &oblique, 0.08, "tilted, oblique");
        let clipped = frame(&scene, 1.2, ClipChoice::Forced(ClipMethod::ClipDistance));
        let clipped_drawn = render(&mut r, &clipped);
        against_reference(
            &scene,
            &clipped,
            &clipped_drawn.image,
            "tilted, clip distance",
        );
        reflection_against_reference(
            &scene,
            &clipped,
            &clipped_drawn,
            1.0,
            "tilted, clip distance",
        );
    });
}

/// `scene` turned by `degrees` about the y axis through the origin: camera, light, mirrors and
/// objects (whose own turns are about y alone, so that the turns add).
fn turned_about_y(mut scene: Scene, degrees: f64) -> Scene {
    let turn = glam::DMat3::from_rotation_y(degrees.to_radians());
    let point = |p: DVec3| turn * p;
    let edge = |e: Vec3| (turn * e.as_dvec3()).as_vec3();
    scene.camera.eye = point(scene.camera.eye);
    scene.camera.look_at = point(scene.camera.look_at);
    scene.light.position = point(scene.light.position);
    for i in 0..scene.mirror_count() {
        let m = scene.mirror_mut(i);
        (m.origin, m.u_edge, m.v_edge) = (point(m.origin), edge(m.u_edge), edge(m.v_edge));
    }
    for o in &mut scene.objects {
        assert!(o.rotation_degrees.x == 0.0 && o.rotation_degrees.z == 0.0);
        o.position = point(o.position);
        o.rotation_degrees.y += degrees as f32;
    }
    scene
}

/// Scenes whose mirrors face every way: the seed's floor placed turned about all three axes, the
/// wall mirror turned 23° about y and the hall of mirrors 37°, drawn at depth 1, 1 and 3.
fn turned_scenes() -> Vec<(&'static str, Scene, u32)> {
    let floor = Scene {
        reflector: planar_reflector::scene::Reflector {
            alpha: 0.5,
            ..planar_reflector::scene::Reflector::placed(
                DVec3::new(0.1, -1.0, -3.0),
                Vec3::new(-80.0, 23.0, 7.0),
                [4.0, 4.0],
            )
        },
        ..Scene::default()
    };
    let load = |name| planar_reflector::scene_file::load(&scene_path(name)).unwrap();
    vec![
        ("turned floor", floor, 1),
        (
            "turned wall",
            turned_about_y(load("wall-mirror.toml"), 23.0),
            1,
        ),
        (
            "turned hall",
            turned_about_y(load("facing-mirrors.toml"), 37.0),
            3,
        ),
    ]
}

/// Every mirror of `turned_scenes` moved with its scene by offsets up to 10⁷ (none of them
/// exact in f32) draws what it draws at the origin: in Vulkan, wgpu and the reference, at most
/// 0.05 % of the pixels differ by more than 2 levels and the mean FLIP stays under 10⁻³. The
/// placements are f64 and every frame is composed around the eye, so nothing is rounded at the
/// offset's magnitude.
#[test]
fn far_mirrors_of_every_orientation_draw_what_they_draw_at_the_origin() {
    let offsets = [
        DVec3::new(1.0e3 + 0.3, -2.0e2 - 0.7, 5.0e2 + 0.1),
        DVec3::new(1.0e5 + 0.37, 3.0e4 + 0.11, -7.0e4 - 0.53),
        DVec3::new(-1.0e6 - 0.29, 1.0e6 + 0.61, 2.0e6 + 0.07),
        DVec3::new(1.0e7 + 0.43, -5.0e6 - 0.17, 3.0e6 + 0.89),
    ];
    let limit = (W * H) as usize / 2000;
    let mut report = Vec::new();
    for (name, scene, depth) in turned_scenes() {
        let assets = assets_of(&scene);
        let at = |s: &Scene| {
            FrameState::new(s, Stage::Oblique, 0.9, W as f32 / H as f32).with_depth(depth)
        };
        let moved: Vec<Scene> = offsets
            .iter()
            .map(|&o| {
                let mut s = scene.clone();
                s.translate(o);
                s
            })
            .collect();
        let frames: Vec<FrameState> = std::iter::once(at(&scene))
            .chain(moved.iter().map(at))
            .collect();
        let rendered = render_both((W, H), Default::default(), &assets, &frames);
        let traced = ReferenceScene::new(&scene, &assets, 16).unwrap();
        let options = ReferenceOptions { spp: 1, seed: 0 };
        let trace = |f: &FrameState| traced.render(f, W, H, &options).unwrap().image;
        let origin_trace = trace(&frames[0]);
        for (offset, (frame, images)) in offsets.iter().zip(frames.iter().zip(&rendered).skip(1)) {
            let pairs = [
                ("Vulkan", &rendered[0][0], &images[0]),
                ("wgpu", &rendered[0][1], &images[1]),
            ];
            let far_trace = trace(frame);
            for (who, origin, far) in
                pairs
                    .into_iter()
                    .chain([("reference", &origin_trace, &far_trace)])
            {
                let off = off_by_more_than(origin, far, 2);
                let mean = compare(origin, far).mean_flip;
                report.push(format!(
                    "{name} at {offset:?}, {who}: {off} px off by > 2 levels, mean FLIP {mean:.2e}"
                ));
                assert!(
                    off <= limit && mean < 1e-3,
                    "{name} at {offset:?}, {who}: {off} pixels off by more than 2 levels (limit {limit}), mean FLIP {mean}"
                );
            }
        }
    }
    println!("{}", report.join("\n"));
}
