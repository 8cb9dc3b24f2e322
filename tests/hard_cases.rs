//! The hard cases of planar reflection, each with its defined behaviour, rendered on the GPU with
//! validation on. "Reflection pixels" are where a frame differs from itself without the
//! reflected teapot; the footprint is the ground quad's, from the frame's matrices.

mod common;

use common::*;
use glam::Vec3;
use image::RgbaImage;
use planar_reflector::coverage::Coverage;
use planar_reflector::frame::FrameState;
use planar_reflector::image_compare::compare;
use planar_reflector::offscreen::{OffscreenRenderer, OffscreenSettings};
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
        inside,
        outside,
    }
}

fn eye_above_mirror(height: f32) -> Scene {
    let mut scene = Scene::default();
    scene.camera.eye = Vec3::new(0.0, -1.0 + height, 1.0);
    scene.camera.look_at = Vec3::new(0.0, -1.3, -3.0);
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
            let reference = ReferenceScene::new(&scene, &seed_assets(&seed_texture()), 32)
                .unwrap()
                .render(&auto, W, H, &ReferenceOptions { spp: 16, seed: 0 })
                .unwrap();
            let c = compare(&reference.image, &chosen.image);
            let over = c.count_over(0.5);
            println!(
                "h = {height}: mean FLIP {} against the reference, {over} pixels over 0.5",
                c.mean_flip
            );
            assert!(
                c.mean_flip < 0.01 && over < (W * H) as usize / 200,
                "h = {height}: mean FLIP {} against the reference, {over} pixels over 0.5",
                c.mean_flip
            );
        }
    });
}

/// Looking at the mirror from behind: no reflection is drawn (not a wrong one), the ground is.
#[test]
fn eye_below_the_mirror_skips_the_reflection_and_draws_the_ground() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &flat_texture());
        let mut scene = Scene::default();
        scene.camera.eye = Vec3::new(0.0, -1.6, 1.0);
        scene.camera.look_at = Vec3::new(0.0, -1.0, -3.0);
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

/// A view 0.1° below the mirror's plane, and the plane edge-on (the eye in it): the first
/// reflects inside the mirror only, the second reflects nothing; neither errs.
#[test]
fn grazing_and_edge_on_views() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let mut grazing = Scene::default();
        grazing.camera.eye = Vec3::new(0.0, -0.99, 1.0);
        let angle = 0.1f32.to_radians();
        grazing.camera.look_at =
            grazing.camera.eye + Vec3::new(0.0, -angle.sin(), -angle.cos()) * 4.0;
        let f = frame(&grazing, 1.4, ClipChoice::Auto);
        assert!(r.clip_method(&f).is_some());
        let result = render(&mut r, &f);
        assert_eq!(result.outside, 0);

        let mut edge_on = Scene::default();
        edge_on.camera.eye = Vec3::new(0.0, -1.0, 1.0);
        edge_on.camera.look_at = Vec3::new(0.0, -1.0, -3.0);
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
        scene.reflector.origin = Vec3::new(-20.0, -1.0, -1.0);
        scene.reflector.u_edge = Vec3::new(40.0, 0.0, 0.0);
        scene.reflector.v_edge = Vec3::new(0.0, 0.0, -48.0);
        scene.objects[0].position = Vec3::new(0.0, 0.0, -45.0);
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

/// The whole scene moved by 10³, 10⁵ and 10⁶ units. Frames are composed in f64 around the eye,
/// so the image is the one at the origin: mean FLIP under 0.001 and the reflection's pixel count
/// within 0.5 %. (The offsets are exact in the scene's f32 positions.)
#[test]
fn large_coordinates_keep_the_reflection_in_place() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, settings(), &seed_texture());
        let base = Scene::default();
        let reference = render(&mut r, &frame(&base, 0.5, ClipChoice::Auto));
        for offset in [1e3f32, 1e5, 1e6] {
            let t = Vec3::splat(offset);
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
/// follow it; the reflection stays inside the mirror and the methods agree.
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
        let clipped = render(
            &mut r,
            &frame(&scene, 1.2, ClipChoice::Forced(ClipMethod::ClipDistance)),
        );
        assert!(compare(&clipped.image, &oblique.image).mean_flip < 0.005);
    });
}
