//! The render passes a frame can have, and what each clears, loads and stores.

/// The render passes a frame can have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassKind {
    /// Stages 1–3, and stage 4 without a reflection: everything in one pass.
    Single,
    /// Stage 4's first pass: the mask and the reflection.
    Reflection,
    /// Stage 4's second pass: the ground and the real objects over the reflection, depth cleared.
    Composition,
    /// The texture method's first pass: the reflected objects into the reflection texture, at its
    /// own size (the frame's times the reflection scale); a `Single` pass follows.
    ReflectionTexture,
}

impl PassKind {
    pub const ALL: [PassKind; 4] = [
        PassKind::Single,
        PassKind::Reflection,
        PassKind::Composition,
        PassKind::ReflectionTexture,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether this pass ends the frame (and so resolves and hands the output on).
    pub fn is_final(self) -> bool {
        !matches!(self, PassKind::Reflection | PassKind::ReflectionTexture)
    }

    /// The pass's attachment operations, at their cheapest: depth is never stored (the oblique
    /// projection's depths mean nothing to the main view, and nothing reads depth after the
    /// frame); stencil is kept past a pass only where the frame's stencil is read back, since
    /// the composition pass does not test it.
    pub fn ops(self, stencil_readback: bool) -> PassOps {
        let kept = if stencil_readback {
            StoreOp::Store
        } else {
            StoreOp::DontCare
        };
        match self {
            PassKind::Single | PassKind::Reflection => PassOps {
                color: (LoadOp::Clear, StoreOp::Store),
                depth: (LoadOp::Clear, StoreOp::DontCare),
                stencil: (LoadOp::Clear, kept),
            },
            // Its stencil is cleared to 1, inside the mask everywhere: the mirror's shape masks
            // the texture where the ground samples it.
            PassKind::ReflectionTexture => PassOps {
                color: (LoadOp::Clear, StoreOp::Store),
                depth: (LoadOp::Clear, StoreOp::DontCare),
                stencil: (LoadOp::Clear, StoreOp::DontCare),
            },
            PassKind::Composition => PassOps {
                color: (LoadOp::Load, StoreOp::Store),
                depth: (LoadOp::Clear, StoreOp::DontCare),
                stencil: (
                    if stencil_readback {
                        LoadOp::Load
                    } else {
                        LoadOp::DontCare
                    },
                    kept,
                ),
            },
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadOp {
    Clear,
    Load,
    DontCare,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreOp {
    Store,
    DontCare,
}

/// Load and store operations of a pass's colour, depth and stencil.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassOps {
    pub color: (LoadOp, StoreOp),
    pub depth: (LoadOp, StoreOp),
    pub stencil: (LoadOp, StoreOp),
}
