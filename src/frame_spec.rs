//! What a command is asked to draw, and the one function that turns it into the frame drawn.
//!
//! `render`, both kinds of `compare`, the three benchmarks, `soak` and the window all compose
//! their frames through [`drawn_frame`] (a [`FrameSpec`]'s [`FrameSpec::frame`] calls it), so a
//! frame flag reaches every command that draws or measures or none: a measuring command cannot
//! measure another frame than the one `render` draws for the same flags.

use crate::assets::SceneAssets;
use crate::frame::FrameState;
use crate::lod::Lod;
use crate::plan;
use crate::render_options::RenderOptions;
use crate::scene::{ClipChoice, Scene, Stage};
use crate::{Error, Result};

/// What decides a frame of a scene beyond the scene itself and the time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameChoices {
    pub stage: Stage,
    pub clip: ClipChoice,
    /// Levels of reflection (`--depth`).
    pub depth: u32,
}

impl Default for FrameChoices {
    /// The seed's finished technique: stage 4, `--clip auto`, one level.
    fn default() -> Self {
        FrameChoices {
            stage: Stage::Oblique,
            clip: ClipChoice::Auto,
            depth: 1,
        }
    }
}

/// The frame a rasterizer draws of `scene` at `time` on a `width × height` target: the scene's
/// matrices with the choices applied and, with `lod`, each object's tessellation chosen for it
/// (culled on the GPU, `cull`, the culling pass chooses them per view).
pub fn drawn_frame(
    scene: &Scene,
    choices: FrameChoices,
    lod: Option<&Lod>,
    cull: plan::Cull,
    time: f32,
    (width, height): (u32, u32),
) -> FrameState {
    let mut frame = FrameState::new(scene, choices.stage, time, width as f32 / height as f32)
        .with_clip(choices.clip)
        .with_depth(choices.depth);
    match lod {
        Some(lod) if cull == plan::Cull::Gpu => lod.attach(&mut frame, height, true),
        Some(lod) => {
            lod.apply(&mut frame, height);
        }
        None => {}
    }
    frame
}

/// A scene with everything the frame flags decide: the frame's choices, how the renderers draw
/// it, the meshes and textures it needs, and `--lod auto`'s table.
#[derive(Clone, Debug)]
pub struct FrameSpec {
    pub scene: Scene,
    pub choices: FrameChoices,
    /// Texture filtering, the reflection method and its scale.
    pub render: RenderOptions,
    /// The scene's meshes and textures; with `lod`, every level of the teapot too.
    pub assets: SceneAssets,
    pub lod: Option<Lod>,
}

impl FrameSpec {
    /// `scene` drawn as the seed's finished technique with the renderers' defaults, checked.
    pub fn new(scene: Scene, assets: SceneAssets) -> Result<FrameSpec> {
        let spec = FrameSpec {
            scene,
            choices: FrameChoices::default(),
            render: RenderOptions::default(),
            assets,
            lod: None,
        };
        spec.check()?;
        Ok(spec)
    }

    /// The frame the rasterizers draw at `time` on a target of `size`.
    pub fn frame(&self, time: f32, size: (u32, u32)) -> FrameState {
        let cull = self.render.cull;
        drawn_frame(
            &self.scene,
            self.choices,
            self.lod.as_ref(),
            cull,
            time,
            size,
        )
    }

    /// The same frame for the ray-traced reference, which traces the exact surfaces: `--lod`
    /// is the rasterizers' choice, so the objects keep their meshes as the scene names them.
    pub fn traced_frame(&self, time: f32, size: (u32, u32)) -> FrameState {
        drawn_frame(
            &self.scene,
            self.choices,
            None,
            self.render.cull,
            time,
            size,
        )
    }

    /// The same spec with `depth` levels of reflection.
    pub fn with_depth(mut self, depth: u32) -> FrameSpec {
        self.choices.depth = depth;
        self
    }

    /// The same spec of another scene with its own assets (the accuracy's class scene): the
    /// level-of-detail table still applies, since the meshes are the same.
    pub fn with_scene(&self, scene: Scene, assets: SceneAssets) -> FrameSpec {
        FrameSpec {
            scene,
            assets,
            ..self.clone()
        }
    }

    /// Refuses what no renderer draws, in one line naming the flag or the mirror.
    pub fn check(&self) -> Result<()> {
        FrameSpec::check_choices(&self.scene, self.choices, &self.render)
    }

    /// [`FrameSpec::check`] before the assets are loaded, so that a refused frame loads nothing.
    pub fn check_choices(
        scene: &Scene,
        choices: FrameChoices,
        render: &RenderOptions,
    ) -> Result<()> {
        let refuse = |line: String| Err(Error::InvalidArgument(line));
        if scene.camera.far <= scene.camera.near {
            return refuse("--far must be greater than --near".into());
        }
        let mirrors = (0..scene.mirror_count()).map(|i| {
            let m = scene.mirror(i);
            (m.roughness, m.method)
        });
        plan::check_choices(&plan::Choices {
            stage: choices.stage,
            depth: choices.depth,
            rough_stencil: plan::RoughStencil::first(mirrors, render.method),
        })?;
        render.check()
    }
}
