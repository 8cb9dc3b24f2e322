//! The drafted passes made executable: each with its target level and size, operations and
//! clears, its scissors in its own pixels, the pyramid's downsample passes after a rough
//! reflection's texture, and where the frame's timestamps go.

use super::{reflection_size, Clears, Drafted, Moment, PassKind, PassPlan, PlanOptions, Timestamp};
use crate::gloss::{level_size, pyramid_levels};

/// The passes of the drafts, and the frame's timestamps among them.
pub(super) fn passes(
    drafts: Vec<Drafted>,
    blur: bool,
    clear_color: [f32; 4],
    options: &PlanOptions,
) -> (Vec<PassPlan>, Vec<Timestamp>) {
    let frame = (options.width, options.height);
    let texture = reflection_size(options.width, options.height, options.reflection_scale);
    let mut passes = Vec::with_capacity(drafts.len());
    // Where the reflection ends: after a pass of its own, or inside the single pass.
    let mut reflection_end = None;
    let mut pyramid_end = None;
    for draft in drafts {
        let own_target = draft.kind == PassKind::ReflectionTexture;
        let size = if own_target { texture } else { frame };
        let mut draws = draft.draws;
        if own_target {
            for draw in &mut draws {
                draw.scissor = draw.scissor.map(|r| r.scaled(frame, texture));
            }
        }
        let index = passes.len();
        reflection_end = reflection_end.or(match draft.kind {
            PassKind::Reflection | PassKind::ReflectionTexture => Some(Moment::AfterPass(index)),
            _ => Some(Moment::InPass {
                pass: index,
                draw: draft.reflection_draws,
            }),
        });
        passes.push(PassPlan {
            kind: draft.kind,
            level: 0,
            size,
            ops: draft.kind.ops(options.stencil_readback),
            clears: Clears {
                color: clear_color,
                depth: 1.0,
                // The reflection texture's stencil starts inside the mask everywhere: the
                // mirror's shape masks the texture where the ground samples it.
                stencil: u32::from(own_target),
            },
            draws,
        });
        if own_target && blur {
            for level in 1..pyramid_levels(texture.0, texture.1) {
                passes.push(PassPlan {
                    kind: PassKind::Downsample,
                    level,
                    size: level_size(texture, level),
                    ops: PassKind::Downsample.ops(options.stencil_readback),
                    clears: Clears {
                        color: [0.0; 4],
                        depth: 1.0,
                        stencil: 0,
                    },
                    draws: Vec::new(),
                });
            }
            pyramid_end = (passes.len() > index + 1).then(|| Moment::AfterPass(passes.len() - 1));
        }
    }
    let timestamps = timestamps(&passes, reflection_end, pyramid_end, options);
    (passes, timestamps)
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
