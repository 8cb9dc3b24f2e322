//! The error of a rendered frame against the reference: FLIP (mean and 99th percentile), PSNR,
//! and the share of pixels whose class of surface differs.
//!
//! A pixel's class is the surface that covers most of it: an object seen directly, an object seen
//! in the mirror, the bare ground, or the background. The reference counts its samples; a
//! rasterizer's coverage comes from two renders of a *class scene* (the same geometry with flat
//! colours), which read its own coverage out of its MSAA resolve:
//! - objects unlit red `(1, 0, 0)`, the ground a flat green `(0, 1, 0)` at alpha ½, black
//!   background: a pixel's red is `object + ½·reflection`, its green `½·ground`;
//! - the same without the reflection: red is `object` alone.
//!
//! So `object = r₂`, `reflection = 2(r₁ − r₂)`, `ground = 2g₁`, exactly the fractions of samples
//! the reference counts, up to 8-bit rounding.

use glam::Vec3;
use image::{Rgba, RgbaImage};

use crate::assets::SceneAssets;
use crate::image_compare;
use crate::scene::{Material, Scene};

/// The fractions of a pixel covered by an object seen directly, by an object seen in the mirror,
/// and by the ground (the reflection's pixels are ground pixels too).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coverage {
    pub object: f32,
    pub reflection: f32,
    pub ground: f32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelClass {
    Object,
    Reflection,
    Ground,
    Background,
}

impl Coverage {
    /// The class with the largest share; ties go to the earlier of object, reflection, ground,
    /// background.
    pub fn class(&self) -> PixelClass {
        let shares = [
            (PixelClass::Object, self.object),
            (PixelClass::Reflection, self.reflection),
            (PixelClass::Ground, self.ground - self.reflection),
            (PixelClass::Background, 1.0 - self.object - self.ground),
        ];
        shares
            .into_iter()
            .fold(
                (PixelClass::Background, f32::MIN),
                |best, (class, share)| {
                    if share > best.1 + 1e-4 {
                        (class, share)
                    } else {
                        best
                    }
                },
            )
            .0
    }
}

/// The ground's alpha in the class scene.
const CLASS_ALPHA: f32 = 0.5;

/// The class scene of `scene`: the same geometry and camera, flat colours (see the module).
pub fn class_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    for object in &mut s.objects {
        object.material = Material {
            base_color: Vec3::X,
            kd: 0.0,
            ks: 0.0,
            shininess: 1.0,
        };
    }
    // Ambient 1 and no emitted light: an object's colour is its base colour, wherever it is.
    s.light.ambient = 1.0;
    s.light.emitted = 0.0;
    s.reflector.alpha = CLASS_ALPHA;
    // Every mirror in the one flat texture of the class assets.
    s.ground_texture = None;
    for mirror in &mut s.more_mirrors {
        mirror.reflector.alpha = CLASS_ALPHA;
        mirror.texture = None;
    }
    s.clear_color = [0.0, 0.0, 0.0, 1.0];
    s
}

/// The class scene's assets: the meshes as they are, a flat green texture.
pub fn class_assets(assets: &SceneAssets) -> SceneAssets {
    SceneAssets {
        meshes: assets.meshes.clone(),
        textures: vec![RgbaImage::from_pixel(1, 1, Rgba([0, 255, 0, 255]))],
    }
}

/// Each pixel's coverage from the class scene rendered with and without the reflection.
pub fn coverage_from_class_renders(with: &RgbaImage, without: &RgbaImage) -> Vec<Coverage> {
    assert_eq!(
        with.dimensions(),
        without.dimensions(),
        "class renders differ in size"
    );
    with.pixels()
        .zip(without.pixels())
        .map(|(a, b)| {
            let unit = |v: u8| v as f32 / 255.0;
            Coverage {
                object: unit(b[0]),
                reflection: (2.0 * (unit(a[0]) - unit(b[0]))).clamp(0.0, 1.0),
                ground: (unit(a[1]) / CLASS_ALPHA).clamp(0.0, 1.0),
            }
        })
        .collect()
}

/// A frame's error against the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorFigures {
    pub flip_mean: f32,
    pub flip_p99: f32,
    pub psnr_db: f64,
    /// The share of pixels whose class differs from the reference's, 0 to 1.
    pub class_mismatch: f64,
    /// Mean FLIP over the pixels of each of the reference's classes (object, reflection, ground,
    /// background; NaN for a class with no pixel): where the error comes from.
    pub flip_by_class: [f32; 4],
    /// Pixels with a FLIP error over 0.5, out of every pixel.
    pub share_over_half: f64,
}

/// `test` (with its coverage) against the reference's image and coverage.
pub fn error_figures(
    reference: &RgbaImage,
    reference_coverage: &[Coverage],
    test: &RgbaImage,
    test_coverage: &[Coverage],
) -> ErrorFigures {
    let comparison = image_compare::compare(reference, test);
    let mut sums = [0f64; 4];
    let mut counts = [0usize; 4];
    for (e, c) in comparison.flip.iter().zip(reference_coverage) {
        let k = c.class() as usize;
        sums[k] += *e as f64;
        counts[k] += 1;
    }
    ErrorFigures {
        flip_mean: comparison.mean_flip,
        flip_p99: comparison.p99_flip,
        psnr_db: comparison.psnr_db,
        class_mismatch: class_mismatch(reference_coverage, test_coverage),
        flip_by_class: std::array::from_fn(|k| (sums[k] / counts[k] as f64) as f32),
        share_over_half: comparison.count_over(0.5) as f64 / comparison.flip.len().max(1) as f64,
    }
}

pub fn class_mismatch(a: &[Coverage], b: &[Coverage]) -> f64 {
    assert_eq!(a.len(), b.len(), "coverage maps differ in size");
    let differing = a
        .iter()
        .zip(b)
        .filter(|(a, b)| a.class() != b.class())
        .count();
    differing as f64 / a.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(r: u8, g: u8) -> RgbaImage {
        RgbaImage::from_pixel(1, 1, Rgba([r, g, 0, 255]))
    }

    #[test]
    fn class_renders_decode_into_coverage() {
        // A pixel half reflection, half bare ground: red ½·½, green ½; without the reflection
        // no red.
        let c = coverage_from_class_renders(&pixel(64, 128), &pixel(0, 128))[0];
        assert!((c.object).abs() < 1e-6);
        assert!((c.reflection - 0.5).abs() < 0.01, "{c:?}");
        assert!((c.ground - 1.0).abs() < 0.01, "{c:?}");
        // An object pixel: red 1 in both.
        let c = coverage_from_class_renders(&pixel(255, 0), &pixel(255, 0))[0];
        assert_eq!(c.class(), PixelClass::Object);
        // Background.
        let c = coverage_from_class_renders(&pixel(0, 0), &pixel(0, 0))[0];
        assert_eq!(c.class(), PixelClass::Background);
    }

    #[test]
    fn the_largest_share_names_the_class() {
        let c = |object, reflection, ground| Coverage {
            object,
            reflection,
            ground,
        };
        assert_eq!(c(0.6, 0.0, 0.4).class(), PixelClass::Object);
        assert_eq!(c(0.0, 0.7, 1.0).class(), PixelClass::Reflection);
        assert_eq!(c(0.0, 0.3, 1.0).class(), PixelClass::Ground);
        assert_eq!(c(0.2, 0.0, 0.3).class(), PixelClass::Background);
        assert_eq!(
            class_mismatch(
                &[c(1.0, 0.0, 0.0), c(0.0, 0.0, 1.0)],
                &[c(1.0, 0.0, 0.0), c(0.0, 0.0, 0.0)]
            ),
            0.5
        );
    }

    #[test]
    fn the_class_scene_keeps_the_geometry_and_flattens_the_colours() {
        let scene = Scene::default();
        let class = class_scene(&scene);
        assert_eq!(class.camera, scene.camera);
        assert_eq!(class.reflector.model(), scene.reflector.model());
        assert_eq!(class.objects.len(), scene.objects.len());
        assert_eq!(class.objects[0].position, scene.objects[0].position);
        assert_eq!(class.objects[0].material.base_color, Vec3::X);
        assert_eq!(class.light.emitted, 0.0);
    }
}
