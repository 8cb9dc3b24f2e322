//! Comparing two renders: NVIDIA FLIP (the `nv-flip` crate) and plain channel statistics.

use image::{Rgb, RgbImage, RgbaImage};

/// FLIP's viewing condition: a 0.7 m wide 4K monitor seen from 0.7 m, FLIP's default (67 pixels
/// per degree).
pub const PIXELS_PER_DEGREE: f32 = 67.0;

#[derive(Clone, Debug)]
pub struct Comparison {
    pub mean_flip: f32,
    pub p99_flip: f32,
    pub max_channel_difference: u8,
    /// Fraction of pixels where some channel differs by more than 2/255.
    pub fraction_over_2: f64,
    pub psnr_db: f64,
    /// FLIP error map, coloured with the magma palette.
    pub flip_map: RgbImage,
    /// Each pixel's FLIP error, row by row.
    pub flip: Vec<f32>,
}

impl Comparison {
    /// Pixels whose FLIP error exceeds `level`: a local defect that a mean hides.
    pub fn count_over(&self, level: f32) -> usize {
        self.flip.iter().filter(|&&e| e > level).count()
    }
}

/// Compares `test` with `reference` (same size, RGB; alpha is ignored: renders are opaque).
pub fn compare(reference: &RgbaImage, test: &RgbaImage) -> Comparison {
    assert_eq!(
        reference.dimensions(),
        test.dimensions(),
        "images differ in size"
    );
    let (w, h) = reference.dimensions();
    let rgb = |image: &RgbaImage| -> Vec<u8> {
        image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect()
    };
    let (reference_rgb, test_rgb) = (rgb(reference), rgb(test));
    let flip = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, &reference_rgb),
        nv_flip::FlipImageRgb8::with_data(w, h, &test_rgb),
        PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&flip);
    let flip_values = flip.to_vec();
    let flip_map = flip.apply_color_lut(&nv_flip::magma_lut());
    let flip_map = RgbImage::from_raw(w, h, flip_map.to_vec()).expect("FLIP map size");

    let mut max_channel_difference = 0u8;
    let mut over = 0usize;
    let mut squared = 0f64;
    for (a, b) in reference_rgb.chunks_exact(3).zip(test_rgb.chunks_exact(3)) {
        let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
        max_channel_difference = max_channel_difference.max(d);
        over += (d > 2) as usize;
        squared += (0..3)
            .map(|c| (a[c] as f64 - b[c] as f64).powi(2))
            .sum::<f64>();
    }
    let mse = squared / (3.0 * (w * h) as f64);
    Comparison {
        mean_flip: pool.mean(),
        p99_flip: pool.get_percentile(0.99, true),
        max_channel_difference,
        fraction_over_2: over as f64 / (w * h) as f64,
        psnr_db: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (255.0f64 * 255.0 / mse).log10()
        },
        flip_map,
        flip: flip_values,
    }
}

/// Per-pixel absolute difference, scaled up by `gain` to be visible.
pub fn difference_image(a: &RgbaImage, b: &RgbaImage, gain: u8) -> RgbImage {
    RgbImage::from_fn(a.width(), a.height(), |x, y| {
        let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
        Rgb([0, 1, 2].map(|c| p[c].abs_diff(q[c]).saturating_mul(gain)))
    })
}
