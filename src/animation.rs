//! The frame's animation, evaluated the same way on the CPU and on the GPU
//! (`shaders/animate.comp`, `shaders/animate.wgsl`): every object's jump from its parameters and
//! the frame's time, and its eye-relative placement from its position and the eye, each kept in
//! two floats (high and low parts). `gpu_data::ObjectData::instance` applies them to an object.
//!
//! Only f32 additions, subtractions and multiplications are used, in one order, and the shaders
//! mark them `precise` (no fused multiply-add): Vulkan and WebGPU round each of these correctly,
//! so the GPU's instances are the CPU's to the bit, and the CPU's culling, levels of detail and
//! reference see exactly what is drawn. The sine is a polynomial after a reduction by π rather
//! than a driver's `sin`, whose error the specifications leave near 2⁻¹¹.

use glam::{DVec3, Vec3};

/// π in two parts (Cody and Waite): `PI_HI` has 8 significant bits, so `k · PI_HI` is exact for
/// |k| < 2¹⁶ and the reduction's first step loses nothing.
const PI_HI: f32 = 3.140_625;
const PI_LO: f32 = 9.676_536e-4;
const INV_PI: f32 = std::f32::consts::FRAC_1_PI;

/// sin r on [−π/2, π/2]: Taylor's odd terms to r¹³ (truncation under 7·10⁻¹⁰), Horner's form.
const SIN: [f32; 6] = [
    -1.666_666_7e-1,
    8.333_333e-3,
    -1.984_127e-4,
    2.755_732e-6,
    -2.505_210_8e-8,
    1.605_904_4e-10,
];

/// |sin x| in f32, the jump's curve: `x − kπ` with the nearest k, then the polynomial. Within
/// 2·10⁻⁷ of the true value for |x| up to 10³ (tested against f64); the f32 time itself is
/// coarser than that beyond.
pub fn abs_sin(x: f32) -> f32 {
    let k = (x * INV_PI + 0.5).floor();
    let r = (x - k * PI_HI) - k * PI_LO;
    let r2 = r * r;
    let mut p = SIN[5];
    for c in SIN[..5].iter().rev() {
        p = p * r2 + c;
    }
    (r + r * (r2 * p)).abs()
}

/// A point in two floats: `hi` its f32 rounding, `lo` the f32 rounding of what remains.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Split {
    pub hi: Vec3,
    pub lo: Vec3,
}

impl Split {
    pub fn new(p: DVec3) -> Split {
        let hi = p.as_vec3();
        Split {
            hi,
            lo: (p - hi.as_dvec3()).as_vec3(),
        }
    }

    /// `self − eye` in f32: the high parts' difference first (exact where they are within a
    /// factor of two, as an object near a far eye is), then the low parts'.
    pub fn relative_to(self, eye: Split) -> Vec3 {
        (self.hi - eye.hi) + (self.lo - eye.lo)
    }
}

/// The jump's height at `time` of an object's `[base_y, amplitude, phase, _]` (a fixed object's
/// amplitude is 0, its height `base_y`).
pub fn height(jump: [f32; 4], time: f32) -> f32 {
    jump[0] + jump[1] * abs_sin(time + jump[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sine_is_within_two_tenths_of_a_millionth_of_f64s() {
        let mut worst = 0f64;
        for i in -200_000..=200_000 {
            let x = i as f32 * 0.005;
            let exact = (x as f64).sin().abs();
            worst = worst.max((abs_sin(x) as f64 - exact).abs());
        }
        assert!(worst < 2e-7, "{worst}");
    }

    #[test]
    fn pi_hi_times_small_integers_is_exact() {
        for k in [1f32, 17.0, 1000.0, 4095.0] {
            assert_eq!((k * PI_HI) as f64, k as f64 * PI_HI as f64);
        }
        assert!((PI_HI as f64 + PI_LO as f64 - std::f64::consts::PI).abs() < 1e-10);
    }

    #[test]
    fn a_split_point_keeps_f64s_precision_far_from_the_origin() {
        let p = DVec3::new(1e7 + 0.123_456_7, -3.5e6 + 0.25, 12.75);
        let eye = DVec3::new(1e7 - 2.0, -3.5e6 + 1.0, 10.0);
        let relative = Split::new(p).relative_to(Split::new(eye));
        assert!((relative.as_dvec3() - (p - eye)).abs().max_element() < 1e-6);
        // One f32 of the position alone would be a whole unit off at 10⁷.
        assert!((p.as_vec3() - eye.as_vec3()).as_dvec3().distance(p - eye) > 0.05);
    }
}
