//! `reflector compare`: the same frame from the Vulkan renderer and the wgpu renderer on one
//! adapter, compared image against image and stencil against stencil, with each backend's times.

use std::sync::Arc;

use image::{GrayImage, RgbImage, RgbaImage};

use crate::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use crate::backend::vulkan::vk::{Context, ContextOptions};
use crate::backend::wgpu::{WgpuRenderer, WgpuSettings};
use crate::bench::stats::median;
use crate::capture::Capture;
use crate::frame::FrameState;
use crate::frame_spec::FrameSpec;
use crate::image_compare::{compare, Comparison};
use crate::scene::Stage;
use crate::{Error, Result};

#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// What both backends draw: the frame `render` draws of these flags (`FrameSpec::frame`).
    pub spec: FrameSpec,
    pub time: f32,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// Frames timed per backend (after two warm-up frames); medians are reported.
    pub frames: usize,
    pub gpu: Option<String>,
    pub validation: bool,
}

/// Medians over the timed frames, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimingSummary {
    pub cpu_ms: f64,
    pub frame_ms: f64,
    pub gpu_ms: Option<f64>,
}

pub struct CompareReport {
    pub vulkan_device: String,
    pub wgpu_adapter: String,
    pub image: Comparison,
    /// Pixels whose stencil value differs, compared at MSAA 1 (WebGPU cannot copy a
    /// multisampled stencil aspect), and the pixels of Vulkan's stencil inside a mirror: at a
    /// recorded level of 1 or more.
    pub stencil_differing: usize,
    pub stencil_inside: usize,
    /// Each stencil value met, with its pixel count in Vulkan's and in wgpu's stencil.
    pub stencil_values: Vec<(u8, usize, usize)>,
    /// Each level of reflection from 0 to the deepest met, decoded from the values
    /// ([`crate::plan::recorded_level`]: the recursion keeps it in the tag bits; at `--depth` D
    /// the last level's mirrors are drawn, not reflected, and record D + 1), with its pixel
    /// count in Vulkan's and in wgpu's stencil.
    pub stencil_levels: Vec<(u32, usize, usize)>,
    pub vulkan: TimingSummary,
    pub wgpu: TimingSummary,
    pub vulkan_image: RgbaImage,
    pub wgpu_image: RgbaImage,
}

impl CompareReport {
    pub fn stencils_agree(&self) -> bool {
        self.stencil_differing == 0
    }

    /// A compact difference image: |Vulkan − wgpu| per channel, scaled ×16.
    pub fn difference_image(&self) -> RgbImage {
        crate::image_compare::difference_image(&self.vulkan_image, &self.wgpu_image, 16)
    }

    pub fn to_table(&self, options: &CompareOptions) -> String {
        let ms = |v: f64| format!("{v:.3}");
        let gpu = |v: Option<f64>| v.map_or("n/a".to_string(), ms);
        let c = &self.image;
        format!(
            "frame: stage {}, t = {}, {}x{}, MSAA {}, {} timed frames\n\
             Vulkan device: {}\n\
             wgpu adapter:  {}\n\
             \n\
             mean FLIP                 {:.6}\n\
             99th-percentile FLIP      {:.6}\n\
             PSNR                      {} dB\n\
             max channel difference    {}/255\n\
             pixels off by > 2/255     {:.4} %\n\
             stencil masks (MSAA 1)    {} ({} differing of {} inside)\n\
             stencil levels (MSAA 1)   {}\n\
             \n\
             median per frame          CPU record+submit   frame wall   GPU\n\
             Vulkan (ms)               {:>17}   {:>10}   {:>6}\n\
             wgpu (ms)                 {:>17}   {:>10}   {:>6}\n",
            options.spec.choices.stage.number(),
            options.time,
            options.width,
            options.height,
            options.samples,
            options.frames,
            self.vulkan_device,
            self.wgpu_adapter,
            c.mean_flip,
            c.p99_flip,
            if c.psnr_db.is_finite() {
                format!("{:.2}", c.psnr_db)
            } else {
                "inf".into()
            },
            c.max_channel_difference,
            100.0 * c.fraction_over_2,
            if self.stencils_agree() {
                "identical"
            } else {
                "DIFFER"
            },
            self.stencil_differing,
            self.stencil_inside,
            self.stencil_levels_text(),
            ms(self.vulkan.cpu_ms),
            ms(self.vulkan.frame_ms),
            gpu(self.vulkan.gpu_ms),
            ms(self.wgpu.cpu_ms),
            ms(self.wgpu.frame_ms),
            gpu(self.wgpu.gpu_ms),
        )
    }

    /// "level L: Vulkan pixels / wgpu pixels" for each level up to the deepest met.
    fn stencil_levels_text(&self) -> String {
        let levels: Vec<String> = self
            .stencil_levels
            .iter()
            .map(|(level, vulkan, wgpu)| format!("level {level}: {vulkan} / {wgpu} px"))
            .collect();
        levels.join(", ")
    }

    pub fn to_json(&self, options: &CompareOptions) -> String {
        let timing = |t: &TimingSummary| serde_json::json!({"cpu_ms": t.cpu_ms, "frame_ms": t.frame_ms, "gpu_ms": t.gpu_ms});
        let c = &self.image;
        let values: Vec<_> = self
            .stencil_values
            .iter()
            .map(
                |(v, vulkan, wgpu)| serde_json::json!({"value": v, "vulkan": vulkan, "wgpu": wgpu}),
            )
            .collect();
        let levels: Vec<_> = self
            .stencil_levels
            .iter()
            .map(|(level, vulkan, wgpu)| {
                serde_json::json!({"level": level, "vulkan": vulkan, "wgpu": wgpu})
            })
            .collect();
        serde_json::json!({
            "stage": options.spec.choices.stage.number(),
            "depth": options.spec.choices.depth,
            "time": options.time,
            "width": options.width,
            "height": options.height,
            "msaa": options.samples,
            "frames": options.frames,
            "vulkan_device": self.vulkan_device,
            "wgpu_adapter": self.wgpu_adapter,
            "mean_flip": c.mean_flip,
            "p99_flip": c.p99_flip,
            "psnr_db": c.psnr_db.is_finite().then_some(c.psnr_db),
            "max_channel_difference": c.max_channel_difference,
            "fraction_over_2_255": c.fraction_over_2,
            "stencil_msaa": 1,
            "stencil_identical": self.stencils_agree(),
            "stencil_differing_pixels": self.stencil_differing,
            "stencil_inside_pixels": self.stencil_inside,
            "stencil_values": values,
            "stencil_levels": levels,
            "vulkan": timing(&self.vulkan),
            "wgpu": timing(&self.wgpu),
        })
        .to_string()
    }
}

/// Each stencil value met in `a` or `b`, with its pixel count in each.
pub fn stencil_values(a: &GrayImage, b: &GrayImage) -> Vec<(u8, usize, usize)> {
    let mut counts = [[0usize; 2]; 256];
    for (p, q) in a.pixels().zip(b.pixels()) {
        counts[p[0] as usize][0] += 1;
        counts[q[0] as usize][1] += 1;
    }
    (0..=255u8)
        .zip(counts)
        .filter(|(_, [x, y])| x + y > 0)
        .map(|(v, [x, y])| (v, x, y))
        .collect()
}

/// The pixels at each level of reflection, 0 to the deepest met, of `values` (as
/// [`stencil_values`] counts them) in a frame that is `recursive` or not.
pub fn stencil_levels(values: &[(u8, usize, usize)], recursive: bool) -> Vec<(u32, usize, usize)> {
    let level = |value: u8| crate::plan::recorded_level(value as u32, recursive);
    let deepest = values.iter().map(|&(v, _, _)| level(v)).max().unwrap_or(0);
    (0..=deepest)
        .map(|l| {
            let at = values.iter().filter(|&&(v, _, _)| level(v) == l);
            let (vulkan, wgpu) = at.fold((0, 0), |(a, b), &(_, x, y)| (a + x, b + y));
            (l, vulkan, wgpu)
        })
        .collect()
}

fn summarize(captures: &[Capture]) -> TimingSummary {
    let cpu: Vec<f64> = captures.iter().map(|c| c.timing.cpu_ms).collect();
    let frame: Vec<f64> = captures.iter().map(|c| c.timing.frame_ms).collect();
    let gpu: Vec<f64> = captures.iter().filter_map(|c| c.timing.gpu_ms).collect();
    TimingSummary {
        cpu_ms: median(&cpu).unwrap_or(0.0),
        frame_ms: median(&frame).unwrap_or(0.0),
        gpu_ms: if gpu.len() == captures.len() {
            median(&gpu)
        } else {
            None
        },
    }
}

/// Renders `frames + 2` frames, returning the last `frames` captures (the first two warm up).
fn timed(frames: usize, mut render: impl FnMut() -> Result<Capture>) -> Result<Vec<Capture>> {
    let mut captures = Vec::with_capacity(frames);
    for i in 0..frames.max(1) + 2 {
        let capture = render()?;
        if i >= 2 {
            captures.push(capture);
        }
    }
    Ok(captures)
}

pub fn stencil_difference(a: &GrayImage, b: &GrayImage) -> usize {
    a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count()
}

/// The pipeline states the wgpu side draws with in place of the plan's (empty in the command).
type Overrides<'a> = &'a [(crate::plan::PipelineId, crate::plan::PipelineState)];

/// One backend's draws of the frame: the timed frames and the stencil of an MSAA 1 frame.
struct Drawn {
    captures: Vec<Capture>,
    stencil: GrayImage,
}

/// Renders and compares. With `wgpu_overrides` empty this is the command's run; tests pass a
/// broken state to the wgpu side to show the comparison catches it.
pub fn run(
    options: &CompareOptions,
    wgpu_overrides: &[(crate::plan::PipelineId, crate::plan::PipelineState)],
) -> Result<CompareReport> {
    let frame = options
        .spec
        .frame(options.time, (options.width, options.height));
    let (vulkan, vulkan_device) = draw_vulkan(options, &frame)?;
    let (wgpu, wgpu_adapter) = draw_wgpu(options, &frame, &vulkan_device, wgpu_overrides)?;

    let vulkan_image = vulkan.captures.last().expect("frames").color.clone();
    let wgpu_image = wgpu.captures.last().expect("frames").color.clone();
    let values = stencil_values(&vulkan.stencil, &wgpu.stencil);
    // Stage 4 draws the recursion's stencil, the other stages the single mirror's mask.
    let recursive = frame.stage == Stage::Oblique && frame.recursive();
    let levels = stencil_levels(&values, recursive);
    Ok(CompareReport {
        vulkan_device,
        wgpu_adapter,
        image: compare(&vulkan_image, &wgpu_image),
        stencil_differing: stencil_difference(&vulkan.stencil, &wgpu.stencil),
        stencil_inside: levels.iter().skip(1).map(|&(_, vulkan, _)| vulkan).sum(),
        stencil_values: values,
        stencil_levels: levels,
        vulkan: summarize(&vulkan.captures),
        wgpu: summarize(&wgpu.captures),
        vulkan_image,
        wgpu_image,
    })
}

/// The Vulkan renderer's timed frames and MSAA 1 stencil, with the device's name; a
/// validation error fails the comparison.
fn draw_vulkan(options: &CompareOptions, frame: &FrameState) -> Result<(Drawn, String)> {
    let ctx = Arc::new(Context::new(&ContextOptions::measuring(
        options.gpu.clone(),
        options.validation,
    ))?);
    let log = ctx.validation_log();
    let assets = &options.spec.assets;
    let vk_settings = OffscreenSettings {
        width: options.width,
        height: options.height,
        samples: options.samples,
        depth_format: None,
        stencil_readback: false,
        render: options.spec.render,
    };
    let drawn = {
        let mut offscreen = OffscreenRenderer::new(ctx.clone(), vk_settings, assets)?;
        let captures = timed(options.frames, || offscreen.render_frame(frame))?;
        drop(offscreen);
        let mut single = OffscreenRenderer::new(
            ctx.clone(),
            OffscreenSettings {
                samples: 1,
                stencil_readback: true,
                ..vk_settings
            },
            assets,
        )?;
        let stencil = single
            .render_frame(frame)?
            .stencil
            .expect("stencil read back");
        Drawn { captures, stencil }
    };
    let vulkan_device = ctx.gpu.name.clone();
    drop(ctx);
    let errors = log.errors();
    if let Some(first) = errors.first() {
        return Err(Error::Unsupported(format!(
            "Vulkan validation reported {} error(s); the first: {first}",
            errors.len()
        )));
    }
    Ok((drawn, vulkan_device))
}

/// The wgpu renderer's timed frames and MSAA 1 stencil on the adapter Vulkan used (by
/// `--gpu`, else by its name), with the adapter's name; another adapter fails the comparison.
fn draw_wgpu(
    options: &CompareOptions,
    frame: &FrameState,
    vulkan_device: &str,
    wgpu_overrides: Overrides,
) -> Result<(Drawn, String)> {
    let assets = &options.spec.assets;
    let gpu = options.gpu.as_deref().or(Some(vulkan_device));
    let wgpu_settings = WgpuSettings {
        width: options.width,
        height: options.height,
        samples: options.samples,
        stencil_readback: false,
        indirect_first_instance: true,
        render: options.spec.render,
    };
    let mut wgpu = WgpuRenderer::new(
        gpu,
        options.validation,
        wgpu_settings,
        assets,
        wgpu_overrides,
    )?;
    let wgpu_adapter = wgpu.adapter_info.name.clone();
    if wgpu_adapter != vulkan_device {
        return Err(Error::Unsupported(format!(
            "the backends chose different devices ({vulkan_device} and {wgpu_adapter}): pass --gpu"
        )));
    }
    let captures = timed(options.frames, || wgpu.render_frame(frame))?;
    wgpu.finish()?;
    let mut wgpu_single = WgpuRenderer::new(
        gpu,
        options.validation,
        WgpuSettings {
            samples: 1,
            stencil_readback: true,
            ..wgpu_settings
        },
        assets,
        wgpu_overrides,
    )?;
    let stencil = wgpu_single
        .render_frame(frame)?
        .stencil
        .expect("stencil read back");
    wgpu_single.finish()?;
    Ok((Drawn { captures, stencil }, wgpu_adapter))
}
