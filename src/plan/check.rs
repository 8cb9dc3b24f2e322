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
    pub mirrors: usize,
    pub depth: u32,
    pub method: ReflectionMethod,
    /// The first mirror's roughness.
    pub roughness: f32,
    /// The first of the other mirrors that is rough, by index in the scene (0 is the first).
    pub rough_other: Option<usize>,
}

/// Refuses the choices no plan draws, in one line naming the flag or the mirror.
pub fn check_choices(c: &Choices) -> Result<()> {
    let refuse = |line: String| Err(Error::InvalidArgument(line));
    let texture = c.method == ReflectionMethod::Texture;
    if c.roughness > 0.0 && !texture {
        return refuse(format!(
            "a rough mirror (roughness {}) needs --method texture: the blur is a pyramid of the \
             reflection texture",
            c.roughness
        ));
    }
    if let Some(i) = c.rough_other {
        return refuse(format!(
            "mirror {} is rough: a rough mirror needs --method texture, which reflects one mirror",
            i + 1
        ));
    }
    let (mirrors, depth) = (c.mirrors, c.depth);
    if c.stage != Stage::Oblique {
        // Stages 1–3 draw every mirror at depth 1 (`Builder::stage_for_mirrors`); the method
        // is stage 4's.
        return match depth {
            1 => Ok(()),
            _ => refuse(format!(
                "--depth {depth}: stages 1–3 show one level of reflection (mirrors in mirrors \
                 are stage 4's); use --stage 4"
            )),
        };
    }
    let recursive = mirrors > 1 || depth > 1;
    if recursive && texture {
        return refuse(format!(
            "{mirrors} mirror(s) at --depth {depth}: --method texture reflects one mirror at \
             depth 1; use --method stencil"
        ));
    }
    Ok(())
}

/// Refuses a frame no plan of `options` draws: the choice rules, and a mirror texture the
/// renderer does not have.
pub fn check(frame: &FrameState, options: &PlanOptions) -> Result<()> {
    check_choices(&Choices {
        stage: frame.stage,
        mirrors: frame.mirrors.len(),
        depth: frame.depth,
        method: options.method,
        roughness: crate::gloss::roughness_of(frame.real.lobe_angle),
        rough_other: None,
    })?;
    frame.check_textures(options.textures as usize)
}
