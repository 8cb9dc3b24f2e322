//! Summary statistics of benchmark samples (frame times, pass times).
//!
//! Percentiles use linear interpolation between closest ranks, the definition of numpy's default
//! (`method="linear"`, type 7 of Hyndman and Fan 1996): for `n` sorted samples `x[0..n]` the
//! `p`-th percentile lies at rank `h = (n - 1) * p / 100` and is
//! `x[floor(h)] + (h - floor(h)) * (x[floor(h) + 1] - x[floor(h)])`. So the 50th percentile is the
//! usual median, and a single sample is every percentile of itself.
//!
//! A NaN sample (or an infinite one) makes the statistics `None`: a timing that is not a number
//! means the measurement failed, and sorting it silently to one end would hide that.

/// The 5th, 50th and 95th percentile of a set of samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    pub p5: f64,
    pub p50: f64,
    pub p95: f64,
}

/// The 5th, 50th and 95th percentile of `samples` (any order), by linear interpolation between
/// closest ranks as in the module docs. `None` for no samples or for a NaN or infinite sample.
pub fn percentiles(samples: &[f64]) -> Option<Percentiles> {
    let sorted = sorted_finite(samples)?;
    Some(Percentiles {
        p5: quantile(&sorted, 0.05),
        p50: quantile(&sorted, 0.50),
        p95: quantile(&sorted, 0.95),
    })
}

/// The median (50th percentile) of `samples`: the middle sample for an odd count, the mean of the
/// two middle ones for an even count. `None` for no samples or for a NaN or infinite sample.
pub fn median(samples: &[f64]) -> Option<f64> {
    sorted_finite(samples).map(|sorted| quantile(&sorted, 0.5))
}

/// A sorted copy of `samples`, or `None` if there are none or one is not finite.
fn sorted_finite(samples: &[f64]) -> Option<Vec<f64>> {
    if samples.is_empty() || samples.iter().any(|s| !s.is_finite()) {
        return None;
    }
    let mut sorted = samples.to_vec();
    sorted.sort_by(f64::total_cmp);
    Some(sorted)
}

/// The `q`-quantile (`0 <= q <= 1`) of non-empty, sorted, finite samples.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let rank = (sorted.len() - 1) as f64 * q;
    let below = rank.floor() as usize;
    let above = (below + 1).min(sorted.len() - 1);
    let fraction = rank - below as f64;
    sorted[below] + fraction * (sorted[above] - sorted[below])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_close(actual: f64, expected: f64) {
        assert!(
            (actual - expected).abs() < 1e-12,
            "{actual} is not {expected}"
        );
    }

    fn assert_percentiles(samples: &[f64], expected: [f64; 3]) {
        let p = percentiles(samples).unwrap();
        assert_close(p.p5, expected[0]);
        assert_close(p.p50, expected[1]);
        assert_close(p.p95, expected[2]);
    }

    // Expected values are numpy.percentile(samples, [5, 50, 95]) with the default method.
    #[test]
    fn percentiles_of_an_even_count_interpolate_between_ranks() {
        assert_percentiles(&[4.0, 1.0, 3.0, 2.0], [1.15, 2.5, 3.85]);
        assert_percentiles(&[10.0, 20.0], [10.5, 15.0, 19.5]);
    }

    #[test]
    fn percentiles_of_an_odd_count_hit_the_middle_sample() {
        assert_percentiles(&[5.0, 1.0, 4.0, 2.0, 3.0], [1.2, 3.0, 4.8]);
    }

    #[test]
    fn one_sample_is_every_percentile() {
        assert_percentiles(&[7.5], [7.5, 7.5, 7.5]);
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), Some(2.5));
        assert_eq!(median(&[-1.0]), Some(-1.0));
    }

    #[test]
    fn no_samples_have_no_statistics() {
        assert_eq!(percentiles(&[]), None);
        assert_eq!(median(&[]), None);
    }

    #[test]
    fn nan_and_infinite_samples_are_refused() {
        assert_eq!(percentiles(&[1.0, f64::NAN, 2.0]), None);
        assert_eq!(median(&[f64::NAN]), None);
        assert_eq!(percentiles(&[1.0, f64::INFINITY]), None);
    }
}
