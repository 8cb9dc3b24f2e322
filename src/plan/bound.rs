//! What a backend has bound while it records a pass, so that each draw binds only what changes.
//! Both backends record the plan's draws through it; each then issues its own API's calls for
//! the parts [`Bound::changes`] returns.

use super::{Draw, Geometry, PipelineId, WorldBlock};
use crate::culling::PixelRect;

/// The state bound in the current pass: a new pass starts with nothing bound.
#[derive(Default)]
pub struct Bound {
    pipeline: Option<PipelineId>,
    /// The world, the mirror texture and the reflection target of the bound set (bind group).
    world: Option<(WorldBlock, u32, Option<u32>)>,
    /// The ground's vertex and index buffers (`true`) or the meshes' (`false`).
    quad_buffers: Option<bool>,
    scissor: Option<PixelRect>,
    stencil_reference: Option<u32>,
}

/// What a draw must bind before it is issued: `None` where the bound state serves.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Changes {
    pub pipeline: Option<PipelineId>,
    /// The world block, and the mirror texture and reflection target whose set holds it.
    pub world: Option<(WorldBlock, u32, Option<u32>)>,
    pub stencil_reference: Option<u32>,
    pub scissor: Option<PixelRect>,
    /// The ground's buffers (`true`) or the meshes' (`false`); never for a screen triangle,
    /// which reads none.
    pub quad_buffers: Option<bool>,
}

impl Bound {
    /// What `draw`, cut to `scissor`, changes; the state then holds it as bound.
    pub fn changes(&mut self, draw: &Draw, scissor: PixelRect) -> Changes {
        // A mesh samples no mirror texture: any bound set serves it.
        let texture = draw.texture.or(self.world.map(|(_, t, _)| t)).unwrap_or(0);
        // A draw that samples no reflection target keeps the bound one: one sampled in this pass
        // is never the target it draws into.
        let reflection = draw.reflection.or(self.world.and_then(|(_, _, r)| r));
        let buffers = match draw.geometry {
            Geometry::Screen => None,
            geometry => Some(geometry == Geometry::MirrorQuad),
        };
        Changes {
            pipeline: update(&mut self.pipeline, draw.pipeline),
            world: update(&mut self.world, (draw.world, texture, reflection)),
            stencil_reference: update(&mut self.stencil_reference, draw.stencil_reference),
            scissor: update(&mut self.scissor, scissor),
            quad_buffers: buffers.and_then(|ground| update(&mut self.quad_buffers, ground)),
        }
    }
}

/// `Some(value)` where it differs from what `bound` holds, which then holds it.
fn update<T: Copy + PartialEq>(bound: &mut Option<T>, value: T) -> Option<T> {
    (*bound != Some(value)).then(|| {
        *bound = Some(value);
        value
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draw(pipeline: PipelineId, geometry: Geometry, texture: Option<u32>) -> Draw {
        Draw {
            pipeline,
            world: WorldBlock::REAL,
            geometry,
            instances: 0..1,
            scissor: None,
            stencil_reference: 0,
            texture,
            reflection: None,
            culled: None,
        }
    }

    /// A draw binds what the one before it left otherwise; a mesh keeps the bound texture, and a
    /// screen triangle leaves the buffers alone.
    #[test]
    fn a_draw_binds_only_what_changes() {
        let full = PixelRect {
            x: 0,
            y: 0,
            width: 8,
            height: 8,
        };
        let mut bound = Bound::default();
        let first = bound.changes(
            &draw(PipelineId::MirrorBlended, Geometry::MirrorQuad, Some(2)),
            full,
        );
        assert_eq!(first.pipeline, Some(PipelineId::MirrorBlended));
        assert_eq!(first.world, Some((WorldBlock::REAL, 2, None)));
        assert_eq!(first.quad_buffers, Some(true));
        let again = bound.changes(
            &draw(PipelineId::MirrorBlended, Geometry::MirrorQuad, Some(2)),
            full,
        );
        assert_eq!(again, Changes::default());
        let mesh = bound.changes(&draw(PipelineId::Object, Geometry::Mesh(0), None), full);
        assert_eq!(mesh.world, None, "a mesh keeps the bound texture");
        assert_eq!(mesh.quad_buffers, Some(false));
        let screen = bound.changes(&draw(PipelineId::MirrorClear, Geometry::Screen, None), full);
        assert_eq!(screen.quad_buffers, None);
        assert_eq!(screen.pipeline, Some(PipelineId::MirrorClear));
        // A sampling quad binds its reflection target; the draws after it keep it.
        let sampling = Draw {
            reflection: Some(3),
            culled: None,
            ..draw(
                PipelineId::MirrorSampledLevel,
                Geometry::MirrorQuad,
                Some(2),
            )
        };
        let sampled = bound.changes(&sampling, full);
        assert_eq!(sampled.world, Some((WorldBlock::REAL, 2, Some(3))));
        let after = bound.changes(&draw(PipelineId::Object, Geometry::Mesh(0), None), full);
        assert_eq!(
            after.world, None,
            "a mesh keeps the bound reflection target"
        );
    }
}
