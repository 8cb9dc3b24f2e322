//! The sweep's plot: time against mean FLIP, every setting and each resolution's Pareto front,
//! drawn from a run's rows (`sweep::points`) or again from the CSV a run wrote (`reflector bench --replot`), so a
//! committed sweep's plot follows the plotting code without measuring again.

use super::pareto;
use super::report::{Plot, Series};
use super::setting::{Backend, Hundredths, Level, Setting};
use crate::backend::vulkan::vk::DepthFormat;
use crate::plan::ReflectionMethod;
use crate::scene::ClipMethod;
use crate::texture_filter::TextureFilter;
use crate::{Error, Result};

/// One setting on the plot.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotPoint {
    pub size: (u32, u32),
    /// The GPU's median time, or the frame's where the queue had no timestamps.
    pub time_ms: f64,
    pub flip_mean: f64,
    pub label: String,
}

/// Per resolution (in the order met), the indices of the points on its front.
pub fn fronts(points: &[PlotPoint]) -> Vec<((u32, u32), Vec<usize>)> {
    let mut sizes: Vec<(u32, u32)> = Vec::new();
    for p in points {
        if !sizes.contains(&p.size) {
            sizes.push(p.size);
        }
    }
    sizes
        .into_iter()
        .map(|size| {
            let members: Vec<usize> = (0..points.len())
                .filter(|&i| points[i].size == size)
                .collect();
            let at: Vec<(f64, f64)> = members
                .iter()
                .map(|&i| (points[i].time_ms, points[i].flip_mean))
                .collect();
            let front = pareto::front(&at).into_iter().map(|k| members[k]);
            (size, front.collect())
        })
        .collect()
}

/// Time against mean FLIP on `device`: every setting, and each resolution's front drawn and
/// labelled; `timestamps` says whether the times are the GPU's.
pub fn plot(points: &[PlotPoint], device: &str, timestamps: bool) -> Plot {
    let mut series = Vec::new();
    let fronts = fronts(points);
    for (size, _) in &fronts {
        series.push(Series {
            label: format!("{}x{} settings", size.0, size.1),
            points: points
                .iter()
                .filter(|p| p.size == *size)
                .map(|p| (p.time_ms, p.flip_mean))
                .collect(),
            point_labels: Vec::new(),
            line: false,
            highlight: false,
        });
    }
    for (size, front) in &fronts {
        series.push(Series {
            label: format!("{}x{} Pareto front", size.0, size.1),
            points: front
                .iter()
                .map(|&i| (points[i].time_ms, points[i].flip_mean))
                .collect(),
            point_labels: front.iter().map(|&i| points[i].label.clone()).collect(),
            line: true,
            highlight: true,
        });
    }
    Plot {
        title: format!("Speed against error on {device}"),
        x_label: if timestamps {
            "GPU time per frame, median (ms)".into()
        } else {
            "frame time, median (ms)".into()
        },
        y_label: "mean FLIP against the ray-traced reference".into(),
        log_x: true,
        log_y: true,
        series,
    }
}

/// The columns of `sweep.csv` the plot is drawn from, by the names `sweep::table` writes
/// (a test there holds them to its columns): the setting's ten, the two times, the error.
pub const READ_COLUMNS: [&str; 13] = [
    "backend",
    "msaa",
    "level",
    "depth_format",
    "clip",
    "texture_filter",
    "method",
    "roughness",
    "width",
    "height",
    "gpu_ms_p50",
    "frame_ms_p50",
    "flip_mean",
];

/// The points of a `sweep.csv`, and whether every row has a GPU time. A malformed file is
/// refused by its line and column.
pub fn points_from_csv(text: &str) -> Result<(Vec<PlotPoint>, bool)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad(1, "the file is empty"))?
        .split(',')
        .collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| bad(1, &format!("no column {name:?}: not a sweep.csv")))
    };
    let at: Vec<usize> = READ_COLUMNS
        .iter()
        .map(|n| column(n))
        .collect::<Result<_>>()?;
    let (mut points, mut timestamps) = (Vec::new(), true);
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
        let fields: Vec<&str> = line.split(',').collect();
        let field = |k: usize| fields.get(at[k]).copied().unwrap_or("");
        let row = i + 2;
        let setting = setting_of(field).map_err(|e| bad(row, &e))?;
        let number = |k: usize| {
            field(k)
                .parse::<f64>()
                .map_err(|_| bad(row, &format!("{}: not a number", READ_COLUMNS[k])))
        };
        let gpu = (!field(10).is_empty()).then(|| number(10)).transpose()?;
        timestamps &= gpu.is_some();
        points.push(PlotPoint {
            size: (setting.width, setting.height),
            time_ms: gpu.map_or_else(|| number(11), Ok)?,
            flip_mean: number(12)?,
            label: setting.label(),
        });
    }
    if points.is_empty() {
        return Err(bad(2, "no rows"));
    }
    Ok((points, timestamps))
}

fn bad(line: usize, message: &str) -> Error {
    Error::InvalidArgument(format!("sweep CSV line {line}: {message}"))
}

/// A row's setting from its first ten columns, as `sweep::table` writes them.
fn setting_of<'a>(field: impl Fn(usize) -> &'a str) -> std::result::Result<Setting, String> {
    let named = |k: usize, what: &str| format!("{what} {:?} is not one the sweep writes", field(k));
    let int = |k: usize, what: &str| field(k).parse::<u32>().map_err(|_| named(k, what));
    let backend = match field(0) {
        "vulkan" => Backend::Vulkan,
        "wgpu" => Backend::Wgpu,
        _ => return Err(named(0, "backend")),
    };
    let level = match field(2).strip_prefix("auto:") {
        Some(px) => Level::Auto {
            budget_centipixels: px
                .parse::<f64>()
                .map(|v| (v * 100.0).round() as u32)
                .map_err(|_| named(2, "level"))?,
        },
        None => Level::Fixed(int(2, "level")?),
    };
    let depth_format = match field(3) {
        "D24S8" => Some(DepthFormat::D24S8),
        "D32S8" => Some(DepthFormat::D32S8),
        "Depth24PlusStencil8" => None,
        _ => return Err(named(3, "depth format")),
    };
    let clip = [
        ClipMethod::Oblique,
        ClipMethod::ClipDistance,
        ClipMethod::Discard,
        ClipMethod::None,
    ]
    .into_iter()
    .find(|&c| {
        Setting {
            clip: c,
            ..Setting::DEFAULT
        }
        .clip_name()
            == field(4)
    })
    .ok_or_else(|| named(4, "clip"))?;
    let texture_filter = TextureFilter::ALL
        .into_iter()
        .find(|f| f.name() == field(5))
        .ok_or_else(|| named(5, "texture filter"))?;
    let (method, reflection_scale) = match field(6).strip_prefix("texture ") {
        Some(scale) => (
            ReflectionMethod::Texture,
            scale
                .parse::<f32>()
                .map(Hundredths::of)
                .map_err(|_| named(6, "method"))?,
        ),
        None if field(6) == "stencil" => (ReflectionMethod::Stencil, Hundredths::FULL),
        None => return Err(named(6, "method")),
    };
    let roughness = field(7).parse::<f32>().map_err(|_| named(7, "roughness"))?;
    Ok(Setting {
        backend,
        samples: int(1, "msaa")?,
        level,
        depth_format,
        clip,
        texture_filter,
        method,
        reflection_scale,
        roughness: Hundredths::of(roughness),
        // The sweep culls on the CPU (its CSV has no column for it).
        cull: crate::plan::Cull::Cpu,
        indirect_first_instance: true,
        width: int(8, "width")?,
        height: int(9, "height")?,
    })
}
