//! Rough reflections (`--roughness R`): the glossy lobe the reference traces, and the Gaussian
//! pyramid of the reflection texture that the rasterizers approximate it with.
//!
//! **The lobe.** A rough mirror scatters the ideal reflected direction into an isotropic Gaussian
//! of angular standard deviation `σθ = R · MAX_LOBE_ANGLE` per axis (the reference samples
//! exactly that, `crate::reference`). A point at distance `L` along the reflected ray is then
//! spread over `L·σθ` across the ray; in the virtual image the mirror makes of it, seen from the
//! eye at distance `D + L` (`D` to the mirror point), that is an angle `σθ·ρ` with
//! `ρ = L / (D + L) = h / (h + h_eye)`, by similar triangles, where `h` is the point's distance to
//! the mirror plane and `h_eye` the eye's. On screen the blur is a Gaussian of
//! `σ = σθ · ρ · f` pixels, `f = P₁₁ · height / 2` the focal length in pixels: zero at contact
//! (`h = 0`, a real glossy reflection's sharp contact), growing with the height above the mirror.
//!
//! **The pyramid, and why not a separable Gaussian.** The width changes per pixel, from zero to
//! tens of pixels (R = 1 at 860 × 540 reaches about 40 px), and a separable Gaussian costs taps in
//! proportion to its width, per pixel, twice; it is also not separable once the width varies. A
//! mip chain of the reflection texture, each level filtered down from the one before, costs a
//! third of a full-size pass whatever the width, and a pixel picks its own width by picking a
//! level: `textureLod` between two levels. Each level is made from the finer one with the
//! separable `[1 3 3 1] / 8` kernel (four bilinear taps at ±0.75 texel), whose variance of
//! 0.75 texel² per level, plus the bilinear reconstruction's, makes level `k` read bilinearly a
//! blur of variance `5/12 · 4ᵏ − 1/4` level-0 texels² ([`level_sigma`]).
//!
//! **Whose width.** The reflection pass writes each pixel's `ρ` into the texture's alpha (the
//! clear colour's is 1: nothing reflected, infinitely far), and the chain keeps in alpha the
//! *least* `ρ` of each level's 4 × 4 footprint. A ground fragment where something is reflected
//! blurs with its own `ρ`. Where nothing is, it takes the `ρ` of the finest level that has a
//! reflection among the 2 × 2 texels around it (their least factors, weighted bilinearly over the
//! texels that hold one, mixed toward the next level as that weight falls, so that it changes
//! smoothly between pixels): that level is as coarse as the distance to the nearest reflection,
//! so the factor is a local one. This is what a glossy reflection does, seen as depth of field
//! focused on the mirror: a reflection spreads over the clear colour by its own blur, not the
//! clear colour's (which is the widest there is). A gather with the pixel's own width instead,
//! the first version, smeared an object touching the mirror 24 px outward at the contact of
//! `assets/scenes/pillar.toml` at R = 0.5, where the reference's edge is 2 px wide (0 to 2 px
//! now, `tests/roughness.rs`); the least of a fixed footprint over every pixel, the second, kept
//! the far end of the pillar sharp too; a discrete choice of level drew rectangles into the blur.
//! What remains is measured against the reference's lobe (`reflector compare --against reference
//! --method texture --roughness R`, README).
//!
//! The shaders (`shaders/ground.frag`, `shaders/downsample.frag`, `shaders/scene.wgsl`,
//! `shaders/downsample.wgsl`) compute the same; this module is their twin for tests and docs.

use glam::DVec3;

/// The lobe's angular standard deviation at R = 1, in radians (about 11.5°).
pub const MAX_LOBE_ANGLE: f64 = 0.2;

/// The pyramid's levels for a reflection texture of `width` × `height`: its full mip chain,
/// down to one texel on the longer side. Both backends make the texture with this many.
pub fn pyramid_levels(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The size of level `level` of a chain whose level 0 is `size`: halved, rounded down, at least
/// a texel a side (the mip rule of Vulkan and WebGPU).
pub fn level_size(size: (u32, u32), level: u32) -> (u32, u32) {
    ((size.0 >> level).max(1), (size.1 >> level).max(1))
}

/// The roughness whose lobe is `angle` ([`lobe_angle`]'s inverse).
pub fn roughness_of(angle: f32) -> f32 {
    angle / MAX_LOBE_ANGLE as f32
}

/// The lobe's angular standard deviation per axis, radians, at roughness `r` in [0, 1].
pub fn lobe_angle(r: f32) -> f32 {
    r * MAX_LOBE_ANGLE as f32
}

/// The standard deviation, in level-0 texels, of the blur that reading pyramid level `k`
/// bilinearly amounts to.
pub fn level_sigma(k: f64) -> f64 {
    (5.0 / 12.0 * 4f64.powf(k) - 0.25).sqrt()
}

/// The level to read for a blur of `sigma` level-0 texels, the inverse of [`level_sigma`],
/// clamped to the pyramid's `levels`: 0 below level 0's own blur (0.41 texel).
pub fn lod_for_sigma(sigma: f64, levels: u32) -> f64 {
    let k = 0.5 * ((sigma * sigma + 0.25) / (5.0 / 12.0)).log2();
    k.clamp(0.0, f64::from(levels.max(1) - 1))
}

/// `ρ = h / (h + h_eye)`: the blur's factor at a point `h` from the mirror plane (behind it, in
/// the virtual image), the eye `h_eye` in front of it.
pub fn blur_factor(h: f64, h_eye: f64) -> f64 {
    let h = h.max(0.0);
    if h + h_eye <= 0.0 {
        return 0.0;
    }
    h / (h + h_eye)
}

/// The screen-space blur in pixels of the reflection of a point `h` above the mirror, the eye
/// `h_eye` above it, at roughness `r`, for a projection with `P₁₁ = focal_y` and `height` pixels.
pub fn blur_pixels(r: f32, h: f64, h_eye: f64, focal_y: f64, height: u32) -> f64 {
    f64::from(lobe_angle(r)) * blur_factor(h, h_eye) * focal_y * f64::from(height) * 0.5
}

/// The lobe: `mirror` (a unit direction leaving the mirror, whose unit front normal is `normal`)
/// scattered at the uniform sample `u` by a 2-D Gaussian of standard deviation `angle` in the
/// plane normal to it (Box–Muller), which for small angles is an angle of `angle` per axis. A
/// direction scattered below the mirror is reflected back above it. `angle` 0: `mirror` itself.
pub fn scatter(mirror: DVec3, normal: DVec3, angle: f64, u: (f64, f64)) -> DVec3 {
    if angle <= 0.0 {
        return mirror;
    }
    let (t1, t2) = mirror.any_orthonormal_pair();
    let radius = angle * (-2.0 * (1.0 - u.0).ln()).sqrt();
    let (sin, cos) = (std::f64::consts::TAU * u.1).sin_cos();
    let scattered = (mirror + radius * (cos * t1 + sin * t2)).normalize();
    let below = normal.dot(scattered);
    if below < 0.0 {
        scattered - 2.0 * below * normal
    } else {
        scattered
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pyramid of a 1-D signal as the downsample shader makes it: each level from the finer
    /// with `[1 3 3 1] / 8` centred between two texels, edges clamped.
    fn downsample(level: &[f64]) -> Vec<f64> {
        let at = |i: isize| level[i.clamp(0, level.len() as isize - 1) as usize];
        (0..level.len() / 2)
            .map(|j| {
                let j = 2 * j as isize;
                (at(j - 1) + 3.0 * at(j) + 3.0 * at(j + 1) + at(j + 2)) / 8.0
            })
            .collect()
    }

    /// Reads `level` (of `scale` level-0 texels per texel) linearly at level-0 position `x`.
    fn linear(level: &[f64], scale: f64, x: f64) -> f64 {
        let t = x / scale - 0.5;
        let i = t.floor();
        let f = t - i;
        let at = |i: f64| level[(i as isize).clamp(0, level.len() as isize - 1) as usize];
        at(i) * (1.0 - f) + at(i + 1.0) * f
    }

    #[test]
    fn each_level_blurs_by_the_stated_sigma() {
        // The response of the pyramid to an impulse at texel c, read at level-0 positions around
        // it: its variance, averaged over the impulse's place within a coarse texel, is the
        // blur's.
        let n = 1024;
        for k in 1..=5u32 {
            let scale = f64::from(1u32 << k);
            let mut variance = 0.0;
            let places = 1 << k;
            for p in 0..places {
                let c = n / 2 + p;
                let mut level = vec![0.0; n];
                level[c] = 1.0;
                for _ in 0..k {
                    level = downsample(&level);
                }
                let centre = c as f64 + 0.5;
                let (mut sum, mut moment) = (0.0, 0.0);
                for x in 0..n {
                    let x = x as f64 + 0.5;
                    let w = linear(&level, scale, x);
                    sum += w;
                    moment += w * (x - centre).powi(2);
                }
                variance += moment / sum;
            }
            let sigma = (variance / places as f64).sqrt();
            let stated = level_sigma(f64::from(k));
            assert!(
                (sigma / stated - 1.0).abs() < 0.06,
                "level {k}: measured {sigma:.3}, stated {stated:.3}"
            );
        }
    }

    #[test]
    fn the_lobe_scatters_by_its_angle_per_axis() {
        let normal = DVec3::Y;
        let mirror = DVec3::new(0.0, 1.0, -1.0).normalize();
        assert_eq!(scatter(mirror, normal, 0.0, (0.3, 0.7)), mirror);
        let (t1, t2) = mirror.any_orthonormal_pair();
        let angle = 0.05;
        let n = 200;
        let (mut s1, mut s2, mut cross) = (0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let u = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                let d = scatter(mirror, normal, angle, u);
                let (a, b) = (
                    d.dot(t1).atan2(d.dot(mirror)),
                    d.dot(t2).atan2(d.dot(mirror)),
                );
                s1 += a * a;
                s2 += b * b;
                cross += a * b;
            }
        }
        let count = (n * n) as f64;
        for s in [s1, s2] {
            let sigma = (s / count).sqrt();
            assert!((sigma / angle - 1.0).abs() < 0.02, "σ = {sigma}");
        }
        assert!((cross / count).abs() < 1e-3 * angle * angle);
        // Far from the normal, a wide lobe's tail folds back above the mirror.
        let grazing = DVec3::new(0.0, 0.05, -1.0).normalize();
        for i in 0..100 {
            let d = scatter(grazing, normal, 0.2, (i as f64 / 100.0, 0.75));
            assert!(d.y >= 0.0 && (d.length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_level_inverts_the_sigma_and_clamps() {
        for k in [0.0, 0.5, 1.0, 2.7, 6.0] {
            assert!((lod_for_sigma(level_sigma(k), 10) - k).abs() < 1e-9);
        }
        assert_eq!(lod_for_sigma(0.0, 10), 0.0);
        assert_eq!(lod_for_sigma(1e6, 8), 7.0);
    }

    #[test]
    fn contact_is_sharp_and_the_blur_grows_with_height_and_roughness() {
        assert_eq!(blur_pixels(1.0, 0.0, 2.0, 1.5, 540), 0.0);
        assert_eq!(blur_pixels(0.0, 1.0, 2.0, 1.5, 540), 0.0);
        let heights: Vec<f64> = (0..8)
            .map(|i| blur_pixels(0.5, f64::from(i) * 0.25, 2.0, 1.5, 540))
            .collect();
        assert!(heights.windows(2).all(|w| w[0] < w[1]), "{heights:?}");
        assert!(blur_pixels(1.0, 1.0, 2.0, 1.5, 540) > blur_pixels(0.5, 1.0, 2.0, 1.5, 540));
        // Far behind the mirror, the blur is the lobe's angle itself.
        assert!((blur_factor(1e12, 2.0) - 1.0).abs() < 1e-9);
    }
}
