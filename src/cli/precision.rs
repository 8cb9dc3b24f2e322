//! `reflector precision`: the depth-precision table of docs/precision.md.

use anyhow::{bail, Result};
use clap::Parser;

use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::DepthFormat;
use planar_reflector::frame::FrameState;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{ClipChoice, ClipMethod, Scene, Stage};

use super::args::*;
use super::commands::context;
use crate::{Cli, Command};

/// The default scene and the hard cases of `tests/hard_cases.rs`, as `render` flags.
pub(crate) const PRECISION_CASES: [(&str, &str); 11] = [
    ("seed view", "--time 1.4"),
    ("eye 1e-1 above the mirror", "--time 1.4 --eye 0,-0.9,1 --look-at 0,-1.3,-3"),
    ("eye 1e-3 above the mirror", "--time 1.4 --eye 0,-0.999,1 --look-at 0,-1.3,-3"),
    ("eye 1e-5 above the mirror", "--time 1.4 --eye 0,-0.99999,1 --look-at 0,-1.3,-3"),
    (
        "eye 1e-5 above, near plane 1e-6, looking down",
        "--time 1.4 --eye 0,-0.99999,-2 --look-at 0,-2,-4 --mirror-size 40x48 --teapot 0,0,-6 --near 0.000001",
    ),
    ("eye below the mirror", "--time 1.4 --eye 0,-1.6,1 --look-at 0,-1,-3"),
    ("grazing view, 0.1 degree", "--time 1.4 --eye 0,-0.99,1 --look-at 0,-0.99698,-2.99999"),
    ("teapot near the far plane", "--time 0.9 --mirror-size 40x48 --teapot 0,0,-45 --teapot-scale 1"),
    ("scene moved by 1e6", "--time 1.4 --offset 1000000,1000000,1000000"),
    ("contact, y(t) = -1.4", "--time 0.2241"),
    ("mirror tilted 15 degrees", "--time 1.2 --mirror-tilt 15"),
];

/// The frame size every case is drawn at, which the heading names.
const SIZE: (u32, u32) = (430, 270);

pub(crate) fn precision_table(device: &DeviceArgs) -> Result<String> {
    let ctx = context(device)?;
    let log = ctx.validation_log();
    let mut table = table_heading(&ctx.gpu.name);
    let mut renderers = Vec::new();
    for format in [DepthFormat::D24S8, DepthFormat::D32S8] {
        let settings = OffscreenSettings {
            width: SIZE.0,
            height: SIZE.1,
            samples: 4,
            depth_format: Some(format),
            stencil_readback: false,
            render: RenderOptions::default(),
        };
        let assets = SceneAssets::load(&Scene::default())?;
        renderers.push(OffscreenRenderer::new(ctx.clone(), settings, &assets)?);
    }
    for (name, flags) in PRECISION_CASES {
        table += &case_row(&mut renderers, name, flags)?;
    }
    drop(renderers);
    drop(ctx);
    if let Some(first) = log.errors().first() {
        bail!("the validation layer reported an error: {first}");
    }
    Ok(table)
}

/// What the table measures and on which device, then the Markdown table's header.
fn table_heading(device_name: &str) -> String {
    use std::fmt::Write as _;
    let (width, height) = SIZE;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "Depth precision at the reflected teapot (the mirror image of the lid's apex): the world distance one depth step spans \
         along the view ray, with the ordinary projection P and the oblique P′, and the pixels where \
         the oblique image differs from the clip-distance method's ({width}×{height}, MSAA 4, stage 4).\n\n\
         Made by `reflector precision --out docs/precision.md` on {}.\n",
        device_name
    );
    let _ = writeln!(
        table,
        "| case | `render` flags | auto method | ρ | D24 step, P | D24 step, P′ | D32F step, P | D32F step, P′ | differing px, D24 | differing px, D32F |\n\
         | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    table
}

/// The table's line for the case `name` of these `render` flags: the auto method, the oblique
/// matrix's conditioning, the depth steps and, per renderer, the pixels oblique clipping changes.
fn case_row(renderers: &mut [OffscreenRenderer], name: &str, flags: &str) -> Result<String> {
    use planar_reflector::precision::depth_steps;
    use std::fmt::Write as _;
    let sci = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2e}"));
    let argv = ["reflector", "render", "--out", "unused.png"]
        .into_iter()
        .chain(flags.split_whitespace());
    let Some(Command::Render(args)) = Cli::try_parse_from(argv)?.command else {
        unreachable!("the cases are render flags");
    };
    let f = &args.frame;
    let frame = f.load()?;
    let aspect = SIZE.0 as f32 / SIZE.1 as f32;
    let state = FrameState::new(&frame.scene, Stage::Oblique, f.time, aspect);
    let method = renderers[0].clip_method(&state);
    let steps = depth_steps(&frame.scene, f.time, aspect);
    let mut differing = Vec::new();
    for renderer in renderers.iter_mut() {
        differing.push(differing_pixels(renderer, &state)?);
    }
    let mut row = String::new();
    let _ = writeln!(
        row,
        "| {name} | `{flags}` | {} | {} | {} | {} | {} | {} | {} | {} |",
        method.map_or("no reflection", ClipMethod::name),
        state
            .oblique_conditioning
            .map_or("n/a".to_string(), |r| format!("{r:.3}")),
        sci(Some(steps.ordinary_d24)),
        sci(steps.oblique_d24),
        sci(Some(steps.ordinary_d32f)),
        sci(steps.oblique_d32f),
        differing[0],
        differing[1],
    );
    Ok(row)
}

/// The pixels where the oblique-clipped frame differs from the clip-distance one, or "n/a"
/// where the frame has no oblique matrix or the mirror is behind the camera.
fn differing_pixels(renderer: &mut OffscreenRenderer, state: &FrameState) -> Result<String> {
    if state.mirrored_oblique.is_none() || !state.mirror_in_front {
        return Ok("n/a".to_string());
    }
    let oblique = renderer
        .render_frame(
            &state
                .clone()
                .with_clip(ClipChoice::Forced(ClipMethod::Oblique)),
        )?
        .color;
    let clipped = renderer
        .render_frame(
            &state
                .clone()
                .with_clip(ClipChoice::Forced(ClipMethod::ClipDistance)),
        )?
        .color;
    let n = oblique
        .pixels()
        .zip(clipped.pixels())
        .filter(|(a, b)| a != b)
        .count();
    Ok(n.to_string())
}
