//! The frames no plan draws, refused in one line before anything is planned or recorded: the
//! rules of stages, mirrors, levels and methods that every command and the window apply.

use super::{PlanOptions, ReflectionMethod};
use crate::frame::FrameState;
use crate::scene::Stage;
use crate::{Error, Result};

/// What the stage and method rules look at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choices {
    pub stage: Stage,
    pub depth: u32,
    /// The first mirror that is rough and drawn by the stencil method (its own choice or the
    /// frame's): its index in the scene (0 is the first), its roughness, and whether the method
    /// is its own.
    pub rough_stencil: Option<RoughStencil>,
}

/// A rough mirror drawn by the stencil method, which has no blur.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughStencil {
    pub mirror: usize,
    pub roughness: f32,
    /// Its `method = "stencil"` is its own (else the frame's `--method`).
    pub own: bool,
}

impl RoughStencil {
    /// The first of `mirrors` (roughness, own method) that is rough and drawn by the stencil
    /// method, `method` the frame's.
    pub fn first(
        mirrors: impl IntoIterator<Item = (f32, Option<ReflectionMethod>)>,
        method: ReflectionMethod,
    ) -> Option<RoughStencil> {
        mirrors
            .into_iter()
            .enumerate()
            .find(|(_, (r, own))| *r > 0.0 && own.unwrap_or(method) == ReflectionMethod::Stencil)
            .map(|(mirror, (roughness, own))| RoughStencil {
                mirror,
                roughness,
                own: own.is_some(),
            })
    }
}

/// Refuses the choices no plan draws, in one line naming the flag or the mirror.
pub fn check_choices(c: &Choices) -> Result<()> {
    let refuse = |line: String| Err(Error::InvalidArgument(line));
    if let Some(r) = c.rough_stencil {
        let why = "the blur is a pyramid of the reflection texture";
        return refuse(match (r.mirror, r.own) {
            (0, false) => format!(
                "a rough mirror (roughness {}) needs --method texture: {why}",
                r.roughness
            ),
            (i, own) => format!(
                "mirror {} is rough (roughness {}) but drawn by the stencil method{}: a rough \
                 mirror needs method = \"texture\" ({why})",
                i + 1,
                r.roughness,
                if own { "" } else { " (--method)" },
            ),
        });
    }
    let depth = c.depth;
    if c.stage != Stage::Oblique && depth != 1 {
        // Stages 1–3 draw every mirror at depth 1 (`Builder::stage_for_mirrors`); the method
        // is stage 4's.
        return refuse(format!(
            "--depth {depth}: stages 1–3 show one level of reflection (mirrors in mirrors are \
             stage 4's); use --stage 4"
        ));
    }
    Ok(())
}

/// Refuses a frame no plan of `options` draws: the choice rules, and a mirror texture the
/// renderer does not have.
pub fn check(frame: &FrameState, options: &PlanOptions) -> Result<()> {
    let mirrors = frame.mirrors.iter().map(|m| {
        let roughness = crate::gloss::roughness_of(m.lobe_angle);
        (roughness, m.method)
    });
    check_choices(&Choices {
        stage: frame.stage,
        depth: frame.depth,
        rough_stencil: RoughStencil::first(mirrors, options.method),
    })?;
    frame.check_textures(options.textures as usize)
}
