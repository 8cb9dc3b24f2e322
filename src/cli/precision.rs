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

pub(crate) fn precision_table(device: &DeviceArgs) -> Result<String> {
    use planar_reflector::precision::depth_steps;
    use std::fmt::Write as _;
    let (width, height) = (430u32, 270u32);
    let ctx = context(device)?;
    let log = ctx.validation_log();
    let mut table = String::new();
    let _ = writeln!(
        table,
        "Depth precision at the reflected teapot (the mirror image of the lid's apex): the world distance one depth step spans \
         along the view ray, with the ordinary projection P and the oblique P′, and the pixels where \
         the oblique image differs from the clip-distance method's ({width}×{height}, MSAA 4, stage 4).\n\n\
         Made by `reflector precision --out docs/precision.md` on {}.\n",
        ctx.gpu.name
    );
    let _ = writeln!(
        table,
        "| case | `render` flags | auto method | ρ | D24 step, P | D24 step, P′ | D32F step, P | D32F step, P′ | differing px, D24 | differing px, D32F |\n\
         | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    let mut renderers = Vec::new();
    for format in [DepthFormat::D24S8, DepthFormat::D32S8] {
        let settings = OffscreenSettings {
            width,
            height,
            samples: 4,
            depth_format: Some(format),
            stencil_readback: false,
            render: RenderOptions::default(),
        };
        let assets = SceneAssets::load(&Scene::default())?;
        renderers.push(OffscreenRenderer::new(ctx.clone(), settings, &assets)?);
    }
    let sci = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2e}"));
    for (name, flags) in PRECISION_CASES {
        let argv = ["reflector", "render", "--out", "unused.png"]
            .into_iter()
            .chain(flags.split_whitespace());
        let Some(Command::Render(args)) = Cli::try_parse_from(argv)?.command else {
            unreachable!("the cases are render flags");
        };
        let f = &args.frame;
        let frame = f.load()?;
        let aspect = width as f32 / height as f32;
        let state = FrameState::new(&frame.scene, Stage::Oblique, f.time, aspect);
        let method = renderers[0].clip_method(&state);
        let steps = depth_steps(&frame.scene, f.time, aspect);
        let mut differing = Vec::new();
        for renderer in &mut renderers {
            if state.mirrored_oblique.is_none() || !state.mirror_in_front {
                differing.push("n/a".to_string());
                continue;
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
            differing.push(n.to_string());
        }
        let _ = writeln!(
            table,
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
    }
    drop(renderers);
    drop(ctx);
    if let Some(first) = log.errors().first() {
        bail!("the validation layer reported an error: {first}");
    }
    Ok(table)
}
