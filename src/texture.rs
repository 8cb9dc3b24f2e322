//! The ground texture the project ships: procedural marble, so nothing of the course's image is
//! copied. Veins are `sin` of a diagonal ramp displaced by fractal value noise (Perlin's marble,
//! 1985), coloured from a grey-blue stone to white. Deterministic and tileable: the noise lattice
//! wraps at the image size, so the `repeat` sampler shows no seam.

use image::{Rgba, RgbaImage};

/// Size of the committed `assets/ground.png`.
pub const DEFAULT_SIZE: u32 = 512;

/// Lattice cells of the coarsest octave across the image.
const BASE_CELLS: u32 = 4;
const OCTAVES: u32 = 6;

/// Generates the marble texture, `size × size` pixels.
pub fn marble(size: u32) -> RgbaImage {
    let stone = [0.47, 0.55, 0.66];
    let vein = [0.93, 0.95, 0.97];
    RgbaImage::from_fn(size, size, |x, y| {
        let u = x as f64 / size as f64;
        let v = y as f64 / size as f64;
        let turbulence = fractal_noise(u, v);
        // Integer frequencies along both axes keep the ramp periodic over the tile.
        let phase = std::f64::consts::TAU * (3.0 * u + 2.0 * v) + 9.0 * turbulence;
        // Veins along the sine's zero crossings, sharpened into thin lines.
        let w = (1.0 - phase.sin().abs()).powf(10.0);
        // A second, finer noise mottles the stone.
        let mottle = 0.85 + 0.3 * fractal_noise(u * 3.0 + 0.37, v * 3.0 + 0.61);
        let mut rgb = [0u8; 3];
        for (c, out) in rgb.iter_mut().enumerate() {
            let value = (stone[c] * mottle) * (1.0 - w) + vein[c] * w;
            *out = (value.clamp(0.0, 1.0) * 255.0).round() as u8;
        }
        Rgba([rgb[0], rgb[1], rgb[2], 255])
    })
}

/// Sum of octaves of periodic value noise on the unit square, in about 0..1.
fn fractal_noise(u: f64, v: f64) -> f64 {
    let mut sum = 0.0;
    let mut amplitude = 0.5;
    let mut norm = 0.0;
    for octave in 0..OCTAVES {
        let cells = BASE_CELLS << octave;
        sum += amplitude * value_noise(u * cells as f64, v * cells as f64, cells, octave);
        norm += amplitude;
        amplitude *= 0.5;
    }
    sum / norm
}

/// Smoothly interpolated lattice values, wrapping every `period` cells.
fn value_noise(x: f64, y: f64, period: u32, seed: u32) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (smooth(fx), smooth(fy));
    let cell = |i: f64, j: f64| {
        let i = (i as i64).rem_euclid(period as i64) as u32;
        let j = (j as i64).rem_euclid(period as i64) as u32;
        lattice(i, j, seed)
    };
    let top = cell(x0, y0) * (1.0 - sx) + cell(x0 + 1.0, y0) * sx;
    let bottom = cell(x0, y0 + 1.0) * (1.0 - sx) + cell(x0 + 1.0, y0 + 1.0) * sx;
    top * (1.0 - sy) + bottom * sy
}

/// A lattice value in 0..1 from an integer hash (a 32-bit finaliser in the style of MurmurHash3).
fn lattice(i: u32, j: u32, seed: u32) -> f64 {
    let mut h =
        i.wrapping_mul(0x8da6_b343) ^ j.wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h as f64 / u32::MAX as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Neighbours across the wrap differ on average no more than neighbours inside the tile.
    #[test]
    fn marble_tiles_without_a_seam() {
        let n = 128;
        let image = marble(n);
        let mean_step = |x0: u32, x1: u32| -> f64 {
            (0..n)
                .map(|y| diff(image.get_pixel(x0, y), image.get_pixel(x1, y)) as f64)
                .sum::<f64>()
                / n as f64
        };
        let inside = (0..n - 1).map(|x| mean_step(x, x + 1)).sum::<f64>() / (n - 1) as f64;
        let across_x = mean_step(n - 1, 0);
        let rows = |y0: u32, y1: u32| -> f64 {
            (0..n)
                .map(|x| diff(image.get_pixel(x, y0), image.get_pixel(x, y1)) as f64)
                .sum::<f64>()
                / n as f64
        };
        let across_y = rows(n - 1, 0);
        assert!(
            across_x < 2.0 * inside && across_y < 2.0 * inside,
            "{across_x} {across_y} vs {inside}"
        );
    }

    #[test]
    fn committed_asset_is_the_generators_output() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/ground.png");
        let committed = image::open(path).expect("assets/ground.png").to_rgba8();
        assert!(
            committed == marble(DEFAULT_SIZE),
            "assets/ground.png is stale: run `reflector texture --out assets/ground.png`"
        );
    }

    fn diff(a: &Rgba<u8>, b: &Rgba<u8>) -> u8 {
        (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap()
    }
}
