//! The commands' wgpu parts: `render --backend wgpu` and `compare --against wgpu` (the
//! `wgpu` feature; `without_wgpu.rs` stands in for this file without it).

use anyhow::{bail, Result};

use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::capture::Capture;
use planar_reflector::compare::{self, CompareOptions};
use planar_reflector::frame::FrameState;
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::output::write_png;
use planar_reflector::scene::ClipMethod;

use super::args::{CompareArgs, RenderArgs};

/// `render --backend wgpu`: `state`, a frame of `frame`, drawn by the wgpu renderer.
pub(crate) fn render(
    args: &RenderArgs,
    frame: &FrameSpec,
    state: &FrameState,
    validation: bool,
) -> Result<(Capture, Option<ClipMethod>)> {
    let f = &args.frame;
    if args.depth_format.is_some() {
        bail!("--depth-format applies to the Vulkan backend; wgpu uses Depth24PlusStencil8");
    }
    let settings = WgpuSettings {
        width: f.size.0,
        height: f.size.1,
        samples: f.msaa,
        stencil_readback: false,
        indirect_first_instance: true,
        render: frame.render,
    };
    let mut renderer = WgpuRenderer::new(
        f.device.gpu.as_deref(),
        validation,
        settings,
        &frame.assets,
        &[],
    )?;
    let capture = renderer.render_frame(state)?;
    renderer.finish()?;
    Ok((capture, state.clip_method(false)))
}

/// `compare --against wgpu`: `frame` from both backends, their difference and timings.
pub(crate) fn compare(args: &CompareArgs, frame: FrameSpec) -> Result<()> {
    let f = &args.frame;
    let options = CompareOptions {
        spec: frame,
        time: f.time,
        width: f.size.0,
        height: f.size.1,
        samples: f.msaa,
        frames: args.frames as usize,
        gpu: f.device.gpu.clone(),
        validation: f.device.validation,
    };
    let report = compare::run(&options, &[])?;
    if let Some(path) = &args.frame_out {
        write_png(path, &report.vulkan_image)?;
    }
    if let Some(diff) = &args.diff {
        let image = image::DynamicImage::ImageRgb8(report.difference_image()).to_rgba8();
        write_png(diff, &image)?;
    }
    if args.json {
        println!("{}", report.to_json(&options));
    } else {
        print!("{}", report.to_table(&options));
    }
    Ok(())
}
