//! Ticks of a logarithmic axis: 1-2-5 in each decade where that gives a few labels, every
//! digit (1 to 9) where the range holds too few of those, evenly spaced values where it is
//! narrower still, and fewer decades where the labels would touch.

use std::ops::Range;

/// The ticks of an axis: the labelled ones and, between them, those with a light grid line only.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    pub labelled: Vec<f64>,
    pub minor: Vec<f64>,
}

/// An axis as the ticks see it: its length on screen and which way its labels run.
#[derive(Debug, Clone, Copy)]
pub struct Axis {
    pub pixels: f64,
    /// Labels side by side (an x axis), so their widths must fit between ticks; otherwise
    /// stacked (a y axis), so their height must.
    pub horizontal: bool,
}

/// A label's width per character and its height, in pixels, for the plots' 13 px font (an
/// overestimate: digits of Ubuntu Light at 13 px are about 6.5 px wide).
const CHAR_WIDTH: f64 = 7.0;
const LABEL_HEIGHT: f64 = 13.0;
/// Free space kept between two labels.
const LABEL_GAP: f64 = 8.0;
/// Fewer 1-2-5 labels than this and the digits of each decade are labelled instead.
const MIN_LABELS: usize = 3;

/// The digits labelled in each decade, densest first.
const DIGITS: [&[u32]; 3] = [&[1, 2, 3, 4, 5, 6, 7, 8, 9], &[1, 2, 5], &[1]];

/// The ticks of a log axis over `range` (positive, increasing), laid out along `axis`.
pub fn log_ticks(range: Range<f64>, axis: Axis) -> Ticks {
    let fits = |ticks: &[f64]| labels_fit(ticks, &range, axis);
    let every_digit = in_decades(&range, DIGITS[0], 1);
    let one_two_five = in_decades(&range, DIGITS[1], 1);
    let labelled = if every_digit.len() < 2 {
        evenly_spaced(&range, axis)
    } else if one_two_five.len() < MIN_LABELS && fits(&every_digit) {
        every_digit
    } else if fits(&one_two_five) {
        one_two_five
    } else {
        // Powers of ten, every 1, 2, 5, 10, 20, … decades, until the labels fit.
        let strides = (0..).flat_map(|e| [1, 2, 5].map(|m| m * 10i32.pow(e)));
        strides
            .map(|stride| in_decades(&range, DIGITS[2], stride))
            .find(|ticks| fits(ticks) || ticks.len() <= 2)
            .expect("a stride past the range leaves at most one tick")
    };
    // A light line at every digit where decades are wide enough for them, else at each power.
    let decade_pixels = axis.pixels / (range.end / range.start).log10();
    let light = if decade_pixels >= 40.0 {
        in_decades(&range, DIGITS[0], 1)
    } else {
        in_decades(&range, DIGITS[2], 1)
    };
    let minor = light
        .into_iter()
        .filter(|v| !labelled.contains(v))
        .collect();
    Ticks { labelled, minor }
}

/// The text of a tick: plain decimals from 0.0001 to a million, else the exponent form (1e-5).
pub fn tick_label(value: &f64) -> String {
    let magnitude = value.abs();
    if magnitude == 0.0 || (1e-4..1e6).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// `digit · 10^exponent`, rounded once, so that its shortest decimal is the digits alone
/// (`6 / 1000` is the double nearest 0.006; `6 · 0.001` is not).
fn scaled(digit: u64, exponent: i32) -> f64 {
    let power = 10f64.powi(exponent.abs());
    if exponent >= 0 {
        digit as f64 * power
    } else {
        digit as f64 / power
    }
}

/// The values `d · 10^e` inside `range` for each digit `d`, for every `stride`-th decade `e`.
fn in_decades(range: &Range<f64>, digits: &[u32], stride: i32) -> Vec<f64> {
    let first = range.start.log10().floor() as i32;
    let last = range.end.log10().ceil() as i32;
    let first = first.div_euclid(stride) * stride;
    (first..=last)
        .step_by(stride as usize)
        .flat_map(|e| digits.iter().map(move |&d| scaled(d as u64, e)))
        .filter(|v| range.contains(v))
        .collect()
}

/// For a range narrower than a digit's step: multiples of a 1-2-5 step giving two to six labels,
/// the smallest such step whose labels fit.
fn evenly_spaced(range: &Range<f64>, axis: Axis) -> Vec<f64> {
    let span = range.end - range.start;
    let base = (span / 6.0).log10().floor() as i32;
    let steps = (base..base + 3).flat_map(|e| [1, 2, 5].map(|m| (m, e)));
    let ticks = |(m, e): (u64, i32)| {
        let step = scaled(m, e);
        let first = (range.start / step).ceil() as u64;
        let last = (range.end / step).floor() as u64;
        (first..=last)
            .map(|k| scaled(k * m, e))
            .filter(|v| range.contains(v))
            .collect::<Vec<f64>>()
    };
    let candidates: Vec<Vec<f64>> = steps
        .map(ticks)
        .filter(|t| (2..=7).contains(&t.len()))
        .collect();
    let fitting = candidates.iter().find(|t| labels_fit(t, range, axis));
    fitting.or(candidates.last()).cloned().unwrap_or_default()
}

/// Whether the labels of `ticks` along `axis` leave [`LABEL_GAP`] between neighbours.
fn labels_fit(ticks: &[f64], range: &Range<f64>, axis: Axis) -> bool {
    let position =
        |v: f64| axis.pixels * (v / range.start).log10() / (range.end / range.start).log10();
    let extent = |v: f64| {
        if axis.horizontal {
            CHAR_WIDTH * tick_label(&v).chars().count() as f64
        } else {
            LABEL_HEIGHT
        }
    };
    ticks.windows(2).all(|pair| {
        let between = position(pair[1]) - position(pair[0]);
        between >= (extent(pair[0]) + extent(pair[1])) / 2.0 + LABEL_GAP
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const X: Axis = Axis {
        pixels: 1300.0,
        horizontal: true,
    };
    const Y: Axis = Axis {
        pixels: 780.0,
        horizontal: false,
    };

    fn labels(ticks: &[f64]) -> Vec<String> {
        ticks.iter().map(tick_label).collect()
    }

    #[test]
    fn a_range_within_one_decade_labels_its_digits() {
        // The speed-against-error plot's errors, 0.0036 to 0.0075, with the axis's margins.
        let ticks = log_ticks(0.0034..0.0078, Y);
        assert_eq!(
            labels(&ticks.labelled),
            ["0.004", "0.005", "0.006", "0.007"]
        );
        let ticks = log_ticks(0.0031..0.016, Y);
        assert!(ticks.labelled.len() >= MIN_LABELS, "{:?}", ticks.labelled);
        assert!(ticks.labelled.contains(&0.01), "{:?}", ticks.labelled);
    }

    #[test]
    fn decades_get_one_two_five_and_light_lines_at_the_other_digits() {
        let ticks = log_ticks(0.04..3.0, X);
        assert_eq!(
            labels(&ticks.labelled),
            ["0.05", "0.1", "0.2", "0.5", "1", "2"]
        );
        assert!(ticks.minor.contains(&0.3) && ticks.minor.contains(&0.04));
        assert!(ticks.minor.iter().all(|v| !ticks.labelled.contains(v)));
    }

    #[test]
    fn a_range_narrower_than_a_digit_gets_evenly_spaced_labels() {
        let ticks = log_ticks(3.61..3.72, Y);
        let text = labels(&ticks.labelled);
        assert!(text.len() >= 2, "{text:?}");
        assert!(ticks.labelled.iter().all(|v| (3.61..3.72).contains(v)));
        let mut distinct = text.clone();
        distinct.dedup();
        assert_eq!(distinct, text, "two ticks read the same");
    }

    #[test]
    fn many_decades_on_a_short_axis_are_thinned_until_labels_fit() {
        let short = Axis {
            pixels: 300.0,
            horizontal: true,
        };
        let range = 1e-3..1e9;
        let ticks = log_ticks(range.clone(), short);
        assert!(ticks.labelled.len() >= 2, "{:?}", ticks.labelled);
        assert!(
            labels_fit(&ticks.labelled, &range, short),
            "{:?}",
            ticks.labelled
        );
        assert!(ticks.labelled.iter().all(|v| v.log10().fract() == 0.0));
    }

    #[test]
    fn every_range_gets_two_labels_that_fit_inside_it() {
        for (low, high) in [
            (1.0, 1.0001),
            (0.5, 0.9),
            (7.0, 70.0),
            (0.02, 5e4),
            (1e-9, 1e-8),
        ] {
            for axis in [X, Y] {
                let ticks = log_ticks(low..high, axis);
                assert!(
                    ticks.labelled.len() >= 2,
                    "{low}..{high}: {:?}",
                    ticks.labelled
                );
                assert!(ticks.labelled.iter().all(|v| (low..high).contains(v)));
                assert!(ticks.labelled.windows(2).all(|p| p[0] < p[1]));
                assert!(labels_fit(&ticks.labelled, &(low..high), axis));
            }
        }
    }

    #[test]
    fn labels_read_as_their_digits() {
        assert_eq!(tick_label(&scaled(6, -3)), "0.006");
        assert_eq!(tick_label(&scaled(2, 1)), "20");
        assert_eq!(tick_label(&scaled(1, -5)), "1e-5");
        assert_eq!(tick_label(&scaled(5, 7)), "5e7");
        assert_eq!(tick_label(&scaled(3615, -3)), "3.615");
    }
}
