//! The drafted passes made executable: each with its target level and size, operations and
//! clears, its scissors in its own pixels, the pyramid's passes after a rough reflection's
//! texture (the blur factors' resolve where the frame is multisampled, then the downsample
//! passes), and where the frame's timestamps go.

use super::{
    reflection_size, Clears, Drafted, Moment, PassKind, PassPlan, PlanOptions, StoreOp, Timestamp,
};
use crate::gloss::{level_size, pyramid_levels};

/// The executable passes, the frame's timestamps among them, and the reflection targets' sizes.
pub(super) struct Finished {
    pub(super) passes: Vec<PassPlan>,
    pub(super) timestamps: Vec<Timestamp>,
    /// By slot.
    pub(super) targets: Vec<(u32, u32)>,
}

/// The passes of the drafts: a reflection-texture pass at its target's size, its scissors
/// scaled to it, and its pyramid after it where a rough mirror samples it.
pub(super) fn passes(
    drafts: Vec<Drafted>,
    clear_color: [f32; 4],
    options: &PlanOptions,
) -> Finished {
    let frame = (options.width, options.height);
    let mut passes = Vec::with_capacity(drafts.len());
    let mut targets = Vec::new();
    // Where the reflection ends: after the last reflection texture (or the first pass of the
    // stencil method), or inside the single pass; the pyramid's end, after its last level.
    let mut reflection_end = None;
    let mut pyramid_end = None;
    for draft in drafts {
        let index = passes.len();
        let size = match draft.target {
            Some(t) => reflection_size(options.width, options.height, t.scale),
            None => frame,
        };
        let mut draws = draft.draws;
        if let Some(t) = draft.target {
            for draw in &mut draws {
                draw.scissor = draw.scissor.map(|r| r.scaled(frame, size));
            }
            let slot = t.slot as usize;
            if targets.len() <= slot {
                targets.resize(slot + 1, size);
            }
            targets[slot] = size;
            reflection_end = Some(Moment::AfterPass(index));
        }
        reflection_end = reflection_end.or(match draft.kind {
            PassKind::Reflection => Some(Moment::AfterPass(index)),
            _ => Some(Moment::InPass {
                pass: index,
                draw: draft.reflection_draws,
            }),
        });
        let blur = draft.target.filter(|t| t.blur);
        let mut ops = draft.kind.ops(options.stencil_readback);
        if blur.is_some() && options.multisampled {
            // For the blur resolve.
            ops.samples = StoreOp::Store;
        }
        passes.push(PassPlan {
            kind: draft.kind,
            level: 0,
            slot: draft.target.map_or(0, |t| t.slot),
            size,
            ops,
            clears: Clears {
                color: clear_color,
                depth: 1.0,
                stencil: draft.target.map_or(0, |t| t.stencil),
            },
            draws,
        });
        let Some(target) = blur else {
            continue;
        };
        push_pyramid(&mut passes, size, target.slot, options);
        if passes.len() > index + 1 {
            pyramid_end = Some(Moment::AfterPass(passes.len() - 1));
        }
    }
    // A pyramid that ends before the last reflection texture does not end the frame's pyramids.
    if let (Some(Moment::AfterPass(p)), Some(Moment::AfterPass(r))) = (pyramid_end, reflection_end)
    {
        if p < r {
            pyramid_end = None;
        }
    }
    let timestamps = timestamps(&passes, reflection_end, pyramid_end, options);
    Finished {
        passes,
        timestamps,
        targets,
    }
}

/// The pyramid of reflection target `slot`, of `size` at level 0: the blur factors' resolve of a
/// multisampled frame, then a downsample pass per level below the first.
fn push_pyramid(passes: &mut Vec<PassPlan>, size: (u32, u32), slot: u32, options: &PlanOptions) {
    let resolve = options.multisampled.then_some((PassKind::BlurResolve, 0));
    let levels = (1..pyramid_levels(size.0, size.1)).map(|level| (PassKind::Downsample, level));
    for (kind, level) in resolve.into_iter().chain(levels) {
        passes.push(PassPlan {
            kind,
            level,
            slot,
            size: level_size(size, level),
            ops: kind.ops(options.stencil_readback),
            clears: Clears {
                color: [0.0; 4],
                depth: 1.0,
                stencil: 0,
            },
            draws: Vec::new(),
        });
    }
}

/// The frame's timestamps: its start, the reflection's end, the pyramid's end (the reflection's
/// without one), its end; only the first and the last where the reflection ends inside a pass
/// and the backend cannot write there.
fn timestamps(
    passes: &[PassPlan],
    reflection_end: Option<Moment>,
    pyramid_end: Option<Moment>,
    options: &PlanOptions,
) -> Vec<Timestamp> {
    let last = Moment::AfterPass(passes.len() - 1);
    let ends = match reflection_end {
        Some(Moment::InPass { .. }) if !options.timestamps_in_passes => None,
        // A pass end holds one timestamp where WebGPU writes them: with no pyramid, the next
        // pass's beginning stands for it, the same instant.
        Some(Moment::AfterPass(pass)) => Some((
            Moment::AfterPass(pass),
            pyramid_end.unwrap_or(Moment::BeforePass(pass + 1)),
        )),
        Some(end) => Some((end, end)),
        None => None,
    };
    let mut marks = vec![Moment::FrameStart];
    if let Some((reflection, pyramid)) = ends {
        marks.extend([reflection, pyramid]);
    }
    marks.push(last);
    let indices: &[u32] = if marks.len() == 4 {
        &[0, 1, 2, 3]
    } else {
        &[0, 3]
    };
    indices
        .iter()
        .zip(marks)
        .map(|(&index, at)| Timestamp { index, at })
        .collect()
}
