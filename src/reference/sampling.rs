//! Stratified sample positions inside a pixel, deterministic for a seed: an n × n grid of
//! strata, one uniformly jittered point in each, from a counter-based hash (SplitMix64), so
//! every pixel's samples are the same whatever thread computes them.

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from 53 bits of a hash.
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The strata per side for `spp` samples, which must be a square.
pub fn strata(spp: u32) -> Option<u32> {
    let n = (spp as f64).sqrt().round() as u32;
    (n >= 1 && n * n == spp).then_some(n)
}

/// Sample `k` of `n × n` in pixel `(x, y)`: its offset inside the pixel, each coordinate in [0, 1).
pub fn offset(seed: u64, x: u32, y: u32, k: u32, n: u32) -> (f64, f64) {
    let key = mix(seed ^ mix(((y as u64) << 32 | x as u64) ^ mix(k as u64)));
    let (jx, jy) = (unit(key), unit(mix(key)));
    let (i, j) = (k % n, k / n);
    ((i as f64 + jx) / n as f64, (j as f64 + jy) / n as f64)
}

/// The uniform 2-D sample a rough mirror scatters sample `k` of pixel `(x, y)` by: stratified
/// over the n × n grid too, its stratum a per-pixel permutation of `k` (multiplying by a prime
/// larger than any grid, plus an offset, is a bijection modulo n²), jittered independently of
/// the pixel offset.
pub fn lobe(seed: u64, x: u32, y: u32, k: u32, n: u32) -> (f64, f64) {
    let cells = u64::from(n * n);
    let shift = mix(seed ^ 0x6c6f_6265 ^ ((y as u64) << 32 | x as u64)) % cells;
    let stratum = ((u64::from(k) * 7919 + shift) % cells) as u32;
    offset(seed ^ 0x676c_6f73_7379, x, y, stratum, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_stratum_holds_exactly_one_sample() {
        let n = 8;
        let mut seen = vec![0; (n * n) as usize];
        for k in 0..n * n {
            let (u, v) = offset(7, 3, 5, k, n);
            assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
            seen[((v * n as f64) as u32 * n + (u * n as f64) as u32) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1), "{seen:?}");
    }

    #[test]
    fn samples_depend_on_seed_and_pixel_only() {
        assert_eq!(offset(1, 2, 3, 4, 8), offset(1, 2, 3, 4, 8));
        assert_ne!(offset(1, 2, 3, 4, 8), offset(2, 2, 3, 4, 8));
        assert_ne!(offset(1, 2, 3, 4, 8), offset(1, 3, 2, 4, 8));
    }

    #[test]
    fn the_lobe_samples_of_a_pixel_cover_every_stratum_once() {
        let n = 8;
        let mut seen = [false; 64];
        for k in 0..64 {
            let (u, v) = lobe(3, 5, 7, k, n);
            let cell = (v * 8.0) as usize * 8 + (u * 8.0) as usize;
            assert!(!seen[cell], "stratum {cell} twice");
            seen[cell] = true;
        }
        assert_ne!(lobe(3, 5, 7, 0, n), offset(3, 5, 7, 0, n));
    }

    #[test]
    fn only_squares_stratify() {
        assert_eq!(strata(64), Some(8));
        assert_eq!(strata(1), Some(1));
        assert_eq!(strata(48), None);
        assert_eq!(strata(0), None);
    }
}
