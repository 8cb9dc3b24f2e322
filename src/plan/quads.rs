//! A draw of one mirror's quad as the recursive frame makes them (`super::recursion`): the
//! enter, leave, back and sampled quads differ only in pipeline, world, scissor and reference.

use super::{Draw, Geometry, PipelineId, WorldBlock};
use crate::culling::PixelRect;
use crate::frame::MirrorView;

/// How a draw of one mirror's quad is made: its pipeline, world block, scissor and stencil
/// reference; [`QuadDraw::of`] names the mirror (its instance and texture).
pub(super) struct QuadDraw {
    pipeline: PipelineId,
    world: WorldBlock,
    scissor: Option<PixelRect>,
    stencil_reference: u32,
}

impl QuadDraw {
    pub(super) fn new(
        pipeline: PipelineId,
        world: WorldBlock,
        scissor: Option<PixelRect>,
        stencil_reference: u32,
    ) -> QuadDraw {
        QuadDraw {
            pipeline,
            world,
            scissor,
            stencil_reference,
        }
    }

    /// The draw of mirror `index`'s quad, with its texture and no reflection target.
    pub(super) fn of(self, index: usize, mirror: &MirrorView) -> Draw {
        Draw {
            pipeline: self.pipeline,
            world: self.world,
            geometry: Geometry::MirrorQuad,
            instances: index as u32..index as u32 + 1,
            scissor: self.scissor,
            stencil_reference: self.stencil_reference,
            texture: Some(mirror.texture),
            reflection: None,
            culled: None,
        }
    }
}
