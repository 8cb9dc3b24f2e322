//! The render passes a frame can have, what each clears, loads and stores, which target it
//! draws into, and where the frame's timestamps are written.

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
    /// The rough reflection's pyramid: one pass per level below the first, each drawing one
    /// triangle over its level that averages the level above (`crate::gloss`).
    Downsample,
    /// A multisampled rough reflection's blur factors, before its pyramid: each pixel of the
    /// texture's first level takes the least of its samples' factors ρ (the alpha) from the
    /// multisampled colour its reflection pass kept (`PassOps::samples`). The resolve averages
    /// them, and an edge pixel's mean with the clear colour's 1 would blur the reflection beside
    /// it as if it stood far from the mirror.
    BlurResolve,
}

impl PassKind {
    /// The passes that draw the scene, with its depth-stencil attachment and pipelines.
    pub const SCENE: [PassKind; 4] = [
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
        matches!(self, PassKind::Single | PassKind::Composition)
    }

    /// The target the pass draws into.
    pub fn target(self) -> TargetKind {
        match self {
            PassKind::Single | PassKind::Reflection | PassKind::Composition => TargetKind::Frame,
            PassKind::ReflectionTexture | PassKind::Downsample | PassKind::BlurResolve => {
                TargetKind::ReflectionTexture
            }
        }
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
                samples: StoreOp::DontCare,
            },
            // Its stencil is cleared to 1, inside the mask everywhere: the mirror's shape masks
            // the texture where the ground samples it.
            PassKind::ReflectionTexture => PassOps {
                color: (LoadOp::Clear, StoreOp::Store),
                depth: (LoadOp::Clear, StoreOp::DontCare),
                stencil: (LoadOp::Clear, StoreOp::DontCare),
                samples: StoreOp::DontCare,
            },
            // Every texel of the level is drawn; it has no depth-stencil attachment.
            PassKind::Downsample => PassOps {
                color: (LoadOp::DontCare, StoreOp::Store),
                depth: (LoadOp::DontCare, StoreOp::DontCare),
                stencil: (LoadOp::DontCare, StoreOp::DontCare),
                samples: StoreOp::DontCare,
            },
            // Only the alpha is written; the resolved colour stays.
            PassKind::BlurResolve => PassOps {
                color: (LoadOp::Load, StoreOp::Store),
                depth: (LoadOp::DontCare, StoreOp::DontCare),
                stencil: (LoadOp::DontCare, StoreOp::DontCare),
                samples: StoreOp::DontCare,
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
                samples: StoreOp::DontCare,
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
    /// The multisampled colour of a pass that resolves it: kept only for a later pass that
    /// reads the samples ([`PassKind::BlurResolve`]).
    pub samples: StoreOp,
}

/// The images a pass can draw into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TargetKind {
    /// The frame's colour (multisampled where the frame is) and depth-stencil attachments.
    Frame,
    /// The texture method's reflection texture (with a depth-stencil attachment of its own at
    /// level 0; the pyramid's levels below have none).
    ReflectionTexture,
}

/// What a pass clears its attachments to (where its operations clear them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clears {
    pub color: [f32; 4],
    pub depth: f32,
    pub stencil: u32,
}

/// The timestamps a frame writes, by index: its start, the end of its reflection, the end of
/// the rough reflection's pyramid, its end. Where the reflection's end falls inside a pass and
/// the backend cannot write there, only the first and the last are written.
pub const TIMESTAMPS: u32 = 4;

/// Where a timestamp is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Moment {
    /// Before the first pass, once the frame's output may be written (a window's frame has
    /// waited for its image then).
    FrameStart,
    /// Before pass `pass` begins, when the work before it has finished.
    BeforePass(usize),
    /// Inside pass `pass`, when its draws before `draw` have finished.
    InPass { pass: usize, draw: usize },
    /// After pass `pass` ends, when its work has finished.
    AfterPass(usize),
}

/// One timestamp of the frame: its index (below [`TIMESTAMPS`]) and where it is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timestamp {
    pub index: u32,
    pub at: Moment,
}
