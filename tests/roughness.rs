//! Rough reflections (`--roughness R`, the texture method; `src/gloss.rs`): in both backends the
//! edge of a pillar's reflection widens strictly with R where the pillar stands high above the
//! mirror and stays sharp where it touches it, the width follows the lobe's model, nothing off
//! the mirror changes, and the rasterized blur agrees with the reference's traced lobe. The edge
//! measure is shown to notice a blur that ignores the height (a uniform one).

use glam::{DVec3, DVec4};
use image::RgbaImage;

use crate::common::*;
use planar_reflector::assets::SceneAssets;
use planar_reflector::coverage::Coverage;
use planar_reflector::frame::FrameState;
use planar_reflector::gloss;
use planar_reflector::image_compare::compare;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::reference::{ReferenceOptions, ReferenceScene};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const W: u32 = 430;
const H: u32 = 270;
const ROUGHNESS: [f32; 4] = [0.0, 0.25, 0.5, 1.0];
/// The pillar's front face, its left edge, and the heights the edge is measured at: just above
/// the contact, and high up.
const FRONT_Z: f64 = -2.75;
const LEFT_X: f64 = -0.25;
const NEAR_CONTACT: f64 = 0.04;
const HIGH: f64 = 1.0;

fn texture_method() -> RenderOptions {
    RenderOptions {
        method: ReflectionMethod::Texture,
        ..RenderOptions::default()
    }
}

fn pillar(roughness: f32) -> Scene {
    let mut scene = planar_reflector::scene_file::load(&scene_path("pillar.toml"))
        .expect("assets/scenes/pillar.toml loads");
    scene.reflector.roughness = roughness;
    scene
}

fn frame(scene: &Scene) -> FrameState {
    FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32)
}

/// Each scene's frame from both backends, with the texture method at scale 1.
fn renders(scenes: &[Scene], assets: &SceneAssets) -> Vec<[RgbaImage; 2]> {
    let frames: Vec<FrameState> = scenes.iter().map(frame).collect();
    render_both((W, H), texture_method(), assets, &frames)
}

/// Where the reflection of the world point `p` (above the mirror y = −1) lands on screen, in
/// pixels, for the frame of an eye at `eye`.
fn reflected_pixel(frame: &FrameState, eye: DVec3, p: DVec3) -> (f64, f64) {
    let mirrored = DVec3::new(p.x, -2.0 - p.y, p.z) - eye;
    let clip = frame.clip_from_world * DVec4::new(mirrored.x, mirrored.y, mirrored.z, 1.0);
    let ndc = (clip.x / clip.w, clip.y / clip.w);
    (
        (ndc.0 + 1.0) * 0.5 * W as f64,
        (ndc.1 + 1.0) * 0.5 * H as f64,
    )
}

/// The 10–90 % width in pixels of the rising edge of luminance along row `y` within
/// `x ± 24`, and the edge's contrast.
fn edge_width(image: &RgbaImage, x: f64, y: f64) -> (u32, f64) {
    edge_width_within(image, x, y, 24)
}

/// The same within `x ± half`.
pub(crate) fn edge_width_within(image: &RgbaImage, x: f64, y: f64, half: u32) -> (u32, f64) {
    let row = y.round() as u32;
    let luminance = |px: u32| {
        let p = image.get_pixel(px, row);
        0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
    };
    let span: Vec<f64> = (x as u32 - half..x as u32 + half).map(luminance).collect();
    let (lo, hi) = span
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let first_over = |t: f64| span.iter().position(|&v| v > lo + t * (hi - lo)).unwrap();
    ((first_over(0.9) - first_over(0.1)) as u32, hi - lo)
}

/// The edge's widths near the contact and high up in `image`, a frame of `scene`.
fn widths(image: &RgbaImage, scene: &Scene) -> [(u32, f64); 2] {
    let (f, eye) = (frame(scene), scene.camera.eye);
    [NEAR_CONTACT, HIGH].map(|h| {
        let (x, y) = reflected_pixel(&f, eye, DVec3::new(LEFT_X, -1.0 + h, FRONT_Z));
        edge_width(image, x, y)
    })
}

/// The lobe's blur in pixels at height `h` above the mirror, at roughness `r`.
fn lobe_sigma(scene: &Scene, r: f32, h: f64) -> f64 {
    lobe_sigma_at(scene, r, h, H)
}

/// The same on a target `height` pixels tall, the mirror at y = −1.
pub(crate) fn lobe_sigma_at(scene: &Scene, r: f32, h: f64, height: u32) -> f64 {
    let h_eye = scene.camera.eye.y + 1.0;
    let focal_y = 1.0 / (scene.camera.fov_y_degrees as f64 * 0.5).to_radians().tan();
    gloss::blur_pixels(r, h, h_eye, focal_y, height)
}

/// Asserts the edge widths `measured` ([near contact, high up] per roughness of `roughness`,
/// the first 0) in `backend`'s frames: an edge found (contrast over `contrast`), sharp at R = 0,
/// widening high up with R, and at contact within `lobe_near(R)`'s allowance and far sharper
/// than high up.
pub(crate) fn assert_edges(
    backend: usize,
    measured: &[[(u32, f64); 2]],
    roughness: &[f32],
    contrast: (f64, f64),
    lobe_near: impl Fn(f32) -> f64,
) {
    println!("backend {backend}: [near contact, high up] (width px, contrast) by R: {measured:?}");
    for m in measured {
        assert!(
            m[0].1 > contrast.0 && m[1].1 > contrast.1,
            "no edge found: {measured:?}"
        );
    }
    let sharp = measured[0];
    assert!(
        sharp[0].0 <= 2 && sharp[1].0 <= 2,
        "R = 0 is not sharp: {sharp:?}"
    );
    for pair in measured.windows(2) {
        assert!(
            pair[1][1].0 > pair[0][1].0,
            "backend {backend}: the high edge does not widen with R: {measured:?}"
        );
    }
    for (m, &r) in measured.iter().zip(roughness) {
        contact_stays_sharp(m[0].0, sharp[0].0, lobe_near(r)).unwrap();
        // And far sharper than high up.
        assert!(r == 0.0 || 4 * m[0].0 <= m[1].0, "R = {r}: {m:?}");
    }
}

/// Holds the contact's edge sharp: within a pixel and a half of the sharp mirror's and of the
/// lobe's own there (a Gaussian edge's 10–90 % width is 2.563 σ), a fraction of a pixel at R = 1.
pub(crate) fn contact_stays_sharp(
    near: u32,
    sharp_near: u32,
    lobe_near: f64,
) -> Result<(), String> {
    let allowed = sharp_near as f64 + 2.563 * lobe_near + 1.5;
    if near as f64 > allowed {
        return Err(format!(
            "the edge at contact is {near} px wide, the sharp mirror's {sharp_near}, allowed \
             {allowed:.1}"
        ));
    }
    Ok(())
}

#[test]
fn the_edge_widens_with_roughness_high_up_and_stays_sharp_at_contact() {
    let scenes: Vec<Scene> = ROUGHNESS.iter().map(|&r| pillar(r)).collect();
    let assets = assets_of(&scenes[0]);
    let images = renders(&scenes, &assets);
    for backend in 0..2 {
        let measured: Vec<[(u32, f64); 2]> = images
            .iter()
            .map(|i| widths(&i[backend], &scenes[0]))
            .collect();
        let lobe = |r| lobe_sigma(&scenes[0], r, NEAR_CONTACT);
        assert_edges(backend, &measured, &ROUGHNESS, (60.0, 60.0), lobe);
    }
}

#[test]
fn the_width_high_up_follows_the_lobe() {
    // The edge of the pillar's reflection high up against the lobe's Gaussian there (10–90 %
    // width 2.563 σ). The pyramid blurs the clear-colour side of the edge by the least factor
    // nearby, which lies lower on the pillar, so the edge is narrower than the lobe's by up to
    // 40 % (src/gloss.rs; the reference comparison below measures what that costs).
    let scene = pillar(0.5);
    let assets = assets_of(&scene);
    let images = renders(std::slice::from_ref(&scene), &assets);
    let sigma = lobe_sigma(&scene, 0.5, HIGH);
    for (backend, image) in images[0].iter().enumerate() {
        let [_, (width, _)] = widths(image, &scene);
        let expected = 2.563 * sigma;
        println!("backend {backend}: width {width} px, the lobe's {expected:.1} px (σ {sigma:.2})");
        assert!(
            (0.6 * expected..=1.1 * expected + 1.0).contains(&(width as f64)),
            "width {width} px, the lobe's {expected:.1}"
        );
    }
}

#[test]
fn the_measure_notices_a_blur_that_ignores_the_height() {
    // The sharp mirror's frame blurred uniformly by the high edge's blur at R = 1: its contact
    // widens, and the check above must say so.
    let scene = pillar(0.0);
    let assets = assets_of(&scene);
    let images = renders(std::slice::from_ref(&scene), &assets);
    let sigma = lobe_sigma(&scene, 1.0, HIGH);
    let sharp = &images[0][0];
    let uniform = image::imageops::blur(sharp, sigma as f32);
    let [(sharp_near, _), _] = widths(sharp, &scene);
    let [(near, _), _] = widths(&uniform, &scene);
    println!("contact: sharp {sharp_near} px, uniformly blurred {near} px");
    assert!(contact_stays_sharp(near, sharp_near, lobe_sigma(&scene, 1.0, NEAR_CONTACT)).is_err());
}

#[test]
fn roughness_changes_only_the_mirror_and_both_backends_agree() {
    let scenes = [Scene::default(), {
        let mut s = Scene::default();
        s.reflector.roughness = 1.0;
        s
    }];
    let assets = seed_assets(&seed_texture());
    let images = renders(&scenes, &assets);
    let f = frame(&scenes[0]);
    let footprint = ground_footprint(&f, W, H, 1.5);
    for (backend, (sharp, rough)) in images[0].iter().zip(&images[1]).enumerate() {
        let outside_changed = differing(sharp, rough)
            .iter()
            .zip(&footprint)
            .filter(|(d, c)| **d && **c == Coverage::Outside)
            .count();
        assert_eq!(
            outside_changed, 0,
            "backend {backend}: pixels off the mirror changed"
        );
        let inside_changed = differing(sharp, rough).iter().filter(|d| **d).count();
        assert!(
            inside_changed > 1000,
            "R = 1 changed only {inside_changed} pixels"
        );
    }
    let c = compare(&images[1][0], &images[1][1]);
    assert!(
        c.mean_flip < 1e-3 && c.count_over(0.5) == 0,
        "the backends differ at R = 1: mean FLIP {}, {} over 0.5",
        c.mean_flip,
        c.count_over(0.5)
    );
}

#[test]
fn the_rough_reflection_agrees_with_the_reference_lobe() {
    // The seed's frame at R = 0.5 against the reference tracing the lobe (256 spp), and the
    // pillar's, whose reflection is all blur. Bounds from the lavapipe measurement with margin
    // (mean FLIP 0.0057 and 6 pixels over 0.5 for the seed's, 0.0076 and 6 for the pillar's).
    for (scene, mean_bound, over_bound) in [
        (
            {
                let mut s = Scene::default();
                s.reflector.roughness = 0.5;
                s
            },
            0.008,
            30,
        ),
        (pillar(0.5), 0.010, 40),
    ] {
        let assets = assets_of(&scene);
        let images = renders(std::slice::from_ref(&scene), &assets);
        let reference = ReferenceScene::new(&scene, &assets, 64)
            .unwrap()
            .render(
                &frame(&scene),
                W,
                H,
                &ReferenceOptions { spp: 256, seed: 0 },
            )
            .unwrap();
        for (backend, image) in images[0].iter().enumerate() {
            let c = compare(&reference.image, image);
            println!(
                "backend {backend}: mean FLIP {:.4}, p99 {:.3}, over 0.5: {}",
                c.mean_flip,
                c.p99_flip,
                c.count_over(0.5)
            );
            assert!(c.mean_flip < mean_bound, "mean FLIP {}", c.mean_flip);
            assert!(
                c.count_over(0.5) < over_bound,
                "{} over 0.5",
                c.count_over(0.5)
            );
        }
    }
}

#[test]
fn a_rough_mirror_needs_the_texture_method_and_a_roughness_in_range() {
    let never = scratch_path("roughness", "never.png");
    let never_arg = never.to_str().unwrap();
    let out = run_reflector(&["render", "--roughness", "0.5", "--out", never_arg]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("needs --method texture"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    let out = run_reflector(&[
        "render",
        "--method",
        "texture",
        "--roughness",
        "1.5",
        "--out",
        never_arg,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("expected a number from 0 to 1"), "{stderr}");
    let dir = never.parent().unwrap();
    let file = dir.join("rough.toml");
    std::fs::write(&file, "[reflector]\nroughness = -0.25\n").unwrap();
    let out = run_reflector(&[
        "render",
        "--scene",
        file.to_str().unwrap(),
        "--method",
        "texture",
        "--out",
        never_arg,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("rough.toml:2:13") && stderr.contains("roughness must be in [0, 1]"),
        "{stderr}"
    );
    assert!(!never.exists(), "a refused render wrote its output");
}
