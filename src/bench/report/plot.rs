//! Benchmark plots (frame time against a setting, or a Pareto front of quality against time) as
//! data, drawn by plotters into an in-memory bitmap and written as PNG like every other output.
//!
//! Text uses egui's embedded Ubuntu Light font through ab_glyph, so a plot looks the same on every
//! machine and needs no system fonts. Log axes take their ticks from [`ticks`], and point labels
//! their places from [`labels`].

mod labels;
mod ticks;

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use image::RgbaImage;
use plotters::backend::RGBPixel;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::element::MultiLineText;
use plotters::prelude::*;

use labels::{place_labels, LabelRequest, PixelBox};
use ticks::{log_ticks, tick_label, Axis};

use crate::{output, Error, Result};

/// One set of points with its legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Empty, or one label per point, drawn beside it (e.g. the setting a Pareto point stands for).
    pub point_labels: Vec<String>,
    /// Join the points, in their order, with a line.
    pub line: bool,
    /// Draw thicker, to stand out (a Pareto front among all measured settings).
    pub highlight: bool,
}

impl Series {
    /// A line through `points` in their order, unlabelled, drawn plainly; `None` without points
    /// (a series with nothing to draw has no legend entry either).
    pub fn line(label: String, points: Vec<(f64, f64)>) -> Option<Series> {
        (!points.is_empty()).then_some(Series {
            label,
            points,
            point_labels: Vec::new(),
            line: true,
            highlight: false,
        })
    }
}

/// A chart of series on two axes, each linear or logarithmic. Series are drawn in order, so a
/// later one lies on top of an earlier one; each gets the next colour of the palette.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

/// Smaller plots leave no room between the axis labels and the legend.
const MIN_SIZE: (u32, u32) = (200, 150);
/// Larger plots are surely a mistake (16384 x 16384 is already 800 MB of pixels); plotters'
/// `u32` pixel count would overflow not far above.
const MAX_SIDE: u32 = 16384;

/// Matplotlib's "tab10" palette: ten colours told apart easily, also in print. An eleventh series
/// repeats the first colour.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The font family every text of the plot uses; plotters' default for axis labels.
const FONT: &str = "sans-serif";

/// Draws `plot` into a `width` x `height` image.
///
/// Fails, naming the series, for a point that is not finite, for a non-positive value on a log
/// axis, and for a `point_labels` list that is neither empty nor one per point.
pub fn render_plot(plot: &Plot, width: u32, height: u32) -> Result<RgbaImage> {
    check_size(width, height)?;
    for series in &plot.series {
        check_series(plot, series)?;
    }
    register_font()?;

    let values = |coordinate: fn(&(f64, f64)) -> f64| {
        let series = plot.series.iter();
        series.flat_map(move |s| s.points.iter().map(coordinate))
    };
    let x_range = axis_range(values(|p| p.0), plot.log_x);
    let y_range = axis_range(values(|p| p.1), plot.log_y);
    let mut rgb = vec![0; width as usize * height as usize * 3];
    {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut rgb, (width, height))
            .map_err(drawing_failed)?;
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(drawing_failed)?;
        // The axis types differ, so each combination is its own instance of `draw_chart`.
        let linear = |range: Range<f64>| RangedCoordf64::from(range);
        let log = |range: Range<f64>, axis| {
            let ticks = log_ticks(range.clone(), axis);
            LogCoord::from(range.log_scale())
                .with_key_points(ticks.labelled)
                .with_light_points(ticks.minor)
        };
        let (x_axis, y_axis) = axis_lengths(plot, width, height);
        match (plot.log_x, plot.log_y) {
            (false, false) => draw_chart(&root, plot, linear(x_range), linear(y_range)),
            (false, true) => draw_chart(&root, plot, linear(x_range), log(y_range, y_axis)),
            (true, false) => draw_chart(&root, plot, log(x_range, x_axis), linear(y_range)),
            (true, true) => draw_chart(&root, plot, log(x_range, x_axis), log(y_range, y_axis)),
        }?;
        root.present().map_err(drawing_failed)?;
    }
    let rgba = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], u8::MAX])
        .collect();
    RgbaImage::from_raw(width, height, rgba)
        .ok_or_else(|| Error::Plot("the plot's pixel buffer has the wrong size".into()))
}

/// Renders `plot` (see [`render_plot`]) and writes it as PNG through a temporary file.
pub fn write_plot_png(path: &Path, plot: &Plot, width: u32, height: u32) -> Result<()> {
    // Refuse a wrong extension before the drawing work.
    output::require_png(path)?;
    let image = render_plot(plot, width, height)?;
    output::write_png(path, &image)
}

fn check_size(width: u32, height: u32) -> Result<()> {
    let (min_width, min_height) = MIN_SIZE;
    if (min_width..=MAX_SIDE).contains(&width) && (min_height..=MAX_SIDE).contains(&height) {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "a plot of {width}x{height} pixels: the size must be from \
             {min_width}x{min_height} to {MAX_SIDE}x{MAX_SIDE}"
        )))
    }
}

fn check_series(plot: &Plot, series: &Series) -> Result<()> {
    let refuse = |what: String| {
        Err(Error::InvalidArgument(format!(
            "plot {:?}, series {:?}: {what}",
            plot.title, series.label
        )))
    };
    if !series.point_labels.is_empty() && series.point_labels.len() != series.points.len() {
        return refuse(format!(
            "{} point labels for {} points",
            series.point_labels.len(),
            series.points.len()
        ));
    }
    for &(x, y) in &series.points {
        if !x.is_finite() || !y.is_finite() {
            return refuse(format!("the point ({x}, {y}) is not finite"));
        }
        if plot.log_x && x <= 0.0 {
            return refuse(format!(
                "the point ({x}, {y}) has an x of at most 0, which the log x axis cannot show"
            ));
        }
        if plot.log_y && y <= 0.0 {
            return refuse(format!(
                "the point ({x}, {y}) has a y of at most 0, which the log y axis cannot show"
            ));
        }
    }
    Ok(())
}

/// The range an axis shows: the data's, widened by 5 % on each side (in decades on a log axis)
/// so that no point sits on the frame. A single value gets a range around it, and no values at
/// all a unit range, so an empty plot still draws its axes.
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> Range<f64> {
    let (low, high) = values
        .map(|v| if log { v.log10() } else { v })
        .fold(None, |range: Option<(f64, f64)>, v| match range {
            None => Some((v, v)),
            Some((low, high)) => Some((low.min(v), high.max(v))),
        })
        .unwrap_or((0.0, 1.0));
    let span = high - low;
    let margin = if span > 0.0 {
        0.05 * span
    } else if log {
        // Half a decade each side of a single value.
        0.5
    } else if low == 0.0 {
        1.0
    } else {
        // 10 % of a single value on each side.
        0.1 * low.abs()
    };
    let (low, high) = (low - margin, high + margin);
    if log {
        10f64.powf(low)..10f64.powf(high)
    } else {
        low..high
    }
}

/// Room around the plotting area: the chart's margin, the axes' label areas and the caption.
const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 44;
const Y_LABEL_AREA: u32 = 64;
const CAPTION_FONT: u32 = 22;

/// The axes' lengths on screen, for their ticks: the image less the room around the plotting
/// area, the caption counted at twice its font size so that the estimate errs short.
fn axis_lengths(plot: &Plot, width: u32, height: u32) -> (Axis, Axis) {
    let caption = if plot.title.is_empty() {
        0
    } else {
        2 * CAPTION_FONT
    };
    let x = width.saturating_sub(2 * MARGIN + Y_LABEL_AREA);
    let y = height.saturating_sub(2 * MARGIN + X_LABEL_AREA + caption);
    (
        Axis {
            pixels: x as f64,
            horizontal: true,
        },
        Axis {
            pixels: y as f64,
            horizontal: false,
        },
    )
}

fn draw_chart<X, Y>(
    root: &DrawingArea<BitMapBackend<'_, RGBPixel>, plotters::coord::Shift>,
    plot: &Plot,
    x: X,
    y: Y,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, (FONT, CAPTION_FONT))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x, y)
        .map_err(drawing_failed)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&plot.x_label)
        .y_desc(&plot.y_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15));
    // The log axes' ticks are round numbers, written without trailing zeros.
    if plot.log_x {
        mesh.x_label_formatter(&tick_label);
    }
    if plot.log_y {
        mesh.y_label_formatter(&tick_label);
    }
    mesh.draw().map_err(drawing_failed)?;

    for (index, series) in plot.series.iter().enumerate() {
        let colour = PALETTE[index % PALETTE.len()];
        let stroke = if series.highlight { 3 } else { 1 };
        let radius = marker_radius(series);
        let line = colour.stroke_width(stroke);
        let marker = colour.filled();
        if series.line {
            chart
                .draw_series(LineSeries::new(series.points.iter().copied(), line))
                .map_err(drawing_failed)?;
        }
        let legend_line = series.line;
        chart
            .draw_series(PointSeries::<_, _, Circle<_, _>, _>::new(
                series.points.iter().copied(),
                radius,
                marker,
            ))
            .map_err(drawing_failed)?
            .label(series.label.as_str())
            .legend(move |(x, y)| {
                let swatch = if legend_line { 20 } else { 0 };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (swatch, 0)], line)
                    + Circle::new((swatch / 2, 0), radius, marker)
            });
    }
    draw_point_labels(root, &chart, plot)?;

    if !plot.series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(drawing_failed)?;
    }
    Ok(())
}

/// A marker's radius: larger for a highlighted series.
fn marker_radius(series: &Series) -> i32 {
    if series.highlight {
        5
    } else {
        3
    }
}

/// The point labels, each beside its point where it overlaps no other label, no labelled point
/// and not the legend, else left out ([`place_labels`]); black because the light font in a pale
/// series colour is hard to read.
fn draw_point_labels<X, Y>(
    root: &DrawingArea<BitMapBackend<'_, RGBPixel>, plotters::coord::Shift>,
    chart: &ChartContext<'_, BitMapBackend<'_, RGBPixel>, Cartesian2d<X, Y>>,
    plot: &Plot,
) -> Result<()>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let text = TextStyle::from((FONT, 12).into_font()).color(&BLACK);
    let mut requests = Vec::new();
    let mut texts = Vec::new();
    for series in &plot.series {
        for (point, label) in series.points.iter().zip(&series.point_labels) {
            requests.push(LabelRequest {
                point: chart.backend_coord(point),
                radius: marker_radius(series),
                size: root
                    .estimate_text_size(label, &text)
                    .map_err(drawing_failed)?,
            });
            texts.push(label);
        }
    }
    let (x, y) = chart.plotting_area().get_pixel_range();
    let bounds = PixelBox {
        x0: x.start,
        y0: y.start,
        x1: x.end,
        y1: y.end,
    };
    let mut obstacles: Vec<PixelBox> = requests
        .iter()
        .map(|r| PixelBox::around(r.point, r.radius))
        .collect();
    obstacles.extend(legend_box(plot, bounds)?);
    let placed = place_labels(&requests, bounds, &obstacles);
    for (label, place) in texts.into_iter().zip(placed) {
        if let Some(place) = place {
            let element = Text::new(label.as_str(), (place.x0, place.y0), text.clone());
            root.draw(&element).map_err(drawing_failed)?;
        }
    }
    Ok(())
}

/// Where the legend will be: plotters' layout of `configure_series_labels` at the upper left
/// (5 px from the plotting area's corner, 10 px margins, 30 px for the swatches).
fn legend_box(plot: &Plot, area: PixelBox) -> Result<Option<PixelBox>> {
    if plot.series.is_empty() {
        return Ok(None);
    }
    let font: TextStyle = (FONT, 13).into_font().into();
    let mut lines = MultiLineText::<_, &str>::new((0, 0), &font);
    for series in &plot.series {
        lines.push_line(series.label.as_str());
    }
    let (width, height) = lines.estimate_dimension().map_err(drawing_failed)?;
    let (x0, y0) = (area.x0 + 5, area.y0 + 5);
    Ok(Some(PixelBox {
        x0,
        y0,
        x1: x0 + width + 30 + 20,
        y1: y0 + height + 20,
    }))
}

/// Registers the embedded font with plotters, once per process (its font table is global).
fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .is_ok()
    });
    if registered {
        Ok(())
    } else {
        Err(Error::Plot(
            "the embedded Ubuntu Light font cannot be parsed".into(),
        ))
    }
}

/// Plotters fails only on text it cannot lay out or a buffer of the wrong size, both our bugs
/// rather than the user's; the message is kept for the report.
fn drawing_failed(err: impl std::fmt::Display) -> Error {
    Error::Plot(err.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame_times() -> Plot {
        Plot {
            title: "Frame time against resolution".into(),
            x_label: "pixels".into(),
            y_label: "ms".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series {
                    label: "vulkan".into(),
                    points: vec![(1.0, 2.0), (2.0, 3.5), (4.0, 7.0)],
                    point_labels: vec!["720p".into(), "1080p".into(), "4k".into()],
                    line: true,
                    highlight: true,
                },
                Series {
                    label: "wgpu".into(),
                    points: vec![(1.0, 2.5), (2.0, 4.0), (4.0, 8.0)],
                    point_labels: Vec::new(),
                    line: false,
                    highlight: false,
                },
            ],
        }
    }

    /// Pixels of exactly `colour` inside the plot area (away from the title, axes and margins).
    fn pixels_of(image: &RgbaImage, colour: RGBColor) -> usize {
        let (w, h) = image.dimensions();
        let inside = |x: u32, y: u32| x > 80 && x < w - 12 && y > 40 && y < h - 56;
        image
            .enumerate_pixels()
            .filter(|&(x, y, p)| inside(x, y) && p.0 == [colour.0, colour.1, colour.2, 255])
            .count()
    }

    #[test]
    fn renders_at_the_requested_size_with_each_series_in_its_colour() {
        let image = render_plot(&frame_times(), 640, 400).unwrap();
        assert_eq!(image.dimensions(), (640, 400));
        assert!(
            pixels_of(&image, PALETTE[0]) > 50,
            "the first series is missing"
        );
        assert!(
            pixels_of(&image, PALETTE[1]) > 20,
            "the second series is missing"
        );
    }

    #[test]
    fn a_changed_series_changes_the_plot() {
        let before = render_plot(&frame_times(), 400, 300).unwrap();
        let mut moved = frame_times();
        moved.series[1].points[1].1 = 6.0;
        let after = render_plot(&moved, 400, 300).unwrap();
        assert_ne!(before, after);
        assert_eq!(before, render_plot(&frame_times(), 400, 300).unwrap());
    }

    #[test]
    fn text_is_drawn_with_the_embedded_font() {
        let mut untitled = frame_times();
        untitled.title.clear();
        let titled = render_plot(&frame_times(), 400, 300).unwrap();
        assert_ne!(titled, render_plot(&untitled, 400, 300).unwrap());
    }

    #[test]
    fn log_axes_render_positive_data() {
        let mut plot = frame_times();
        plot.log_x = true;
        plot.log_y = true;
        let image = render_plot(&plot, 400, 300).unwrap();
        assert!(pixels_of(&image, PALETTE[0]) > 20);
    }

    #[test]
    fn a_log_axis_refuses_a_zero_naming_the_series() {
        let mut plot = frame_times();
        plot.log_y = true;
        plot.series[1].points[0].1 = 0.0;
        let err = render_plot(&plot, 400, 300).unwrap_err().to_string();
        assert!(
            err.contains("\"wgpu\"") && err.contains("log y axis"),
            "{err}"
        );
    }

    #[test]
    fn non_finite_points_and_mismatched_labels_are_refused() {
        let mut plot = frame_times();
        plot.series[0].points[2].0 = f64::NAN;
        let err = render_plot(&plot, 400, 300).unwrap_err().to_string();
        assert!(err.contains("not finite"), "{err}");
        let mut plot = frame_times();
        plot.series[0].point_labels.pop();
        let err = render_plot(&plot, 400, 300).unwrap_err().to_string();
        assert!(err.contains("2 point labels for 3 points"), "{err}");
    }

    #[test]
    fn an_empty_plot_still_draws_its_axes_and_tiny_sizes_are_refused() {
        let mut plot = frame_times();
        plot.series.clear();
        let image = render_plot(&plot, 300, 200).unwrap();
        assert!(image.pixels().any(|p| p.0 != [255, 255, 255, 255]));
        assert!(render_plot(&frame_times(), 10, 10).is_err());
        assert!(render_plot(&frame_times(), 400, MAX_SIDE + 1).is_err());
    }

    #[test]
    fn axis_ranges_leave_a_margin_around_the_data() {
        let range = axis_range([1.0, 3.0].into_iter(), false);
        assert!((range.start - 0.9).abs() < 1e-12 && (range.end - 3.1).abs() < 1e-12);
        let range = axis_range([10.0, 1000.0].into_iter(), true);
        assert!((range.start.log10() - 0.9).abs() < 1e-12);
        assert!((range.end.log10() - 3.1).abs() < 1e-12);
        assert_eq!(axis_range([5.0].into_iter(), false), 4.5..5.5);
        assert_eq!(axis_range([0.0].into_iter(), false), -1.0..1.0);
    }

    #[test]
    fn writes_a_png_and_nothing_into_a_missing_folder() {
        let dir = std::env::temp_dir().join(format!("reflector-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("frame-times.png");
        write_plot_png(&path, &frame_times(), 320, 240).unwrap();
        assert_eq!(image::open(&path).unwrap().width(), 320);
        let missing = dir.join("missing").join("frame-times.png");
        assert!(write_plot_png(&missing, &frame_times(), 320, 240).is_err());
        assert!(!missing.exists() && !missing.parent().unwrap().exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
