//! The table of pipeline states: the one place that says how each draw of the frame tests,
//! writes and blends. Both backends translate these states into their API's; neither has a table
//! of its own.

/// Every pipeline the frame draws with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PipelineId {
    /// The ground into stencil only: marks where the mirror is.
    Mask,
    /// The reflected objects everywhere (stages 1 and 2).
    Reflected,
    /// The reflected objects where the mask is (stages 3 and 4).
    ReflectedMasked,
    /// Stage 4's fallbacks: clipped at the plane by `gl_ClipDistance`, or by `discard`.
    ReflectedClipDistance,
    ReflectedDiscard,
    /// The textured ground, blended over the reflection.
    Ground,
    /// The real objects.
    Object,
    /// The texture method's ground: opaque, its texture mixed with the reflection texture
    /// sampled where the fragment is on screen.
    GroundReflected,
}

impl PipelineId {
    pub const ALL: [PipelineId; 8] = [
        PipelineId::Mask,
        PipelineId::Reflected,
        PipelineId::ReflectedMasked,
        PipelineId::ReflectedClipDistance,
        PipelineId::ReflectedDiscard,
        PipelineId::Ground,
        PipelineId::Object,
        PipelineId::GroundReflected,
    ];

    /// Position in [`PipelineId::ALL`], for enum-indexed arrays.
    pub fn index(self) -> usize {
        self as usize
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shaders {
    Mesh,
    /// The mesh with `gl_ClipDistance[0]` against the clip plane.
    MeshClipDistance,
    /// The mesh with its fragments behind the clip plane discarded.
    MeshDiscard,
    Ground,
    /// The ground sampling the reflection texture (the texture method).
    GroundReflected,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilUse {
    Off,
    /// ALWAYS / REPLACE with reference 1, both faces.
    WriteMask,
    /// EQUAL 1, both faces, no writes.
    InsideMask,
}

/// The states that set the scene's pipelines apart. Every draw tests depth with LESS.
///
/// No draw culls. The Utah teapot is an open surface (the gap between lid and rim, the spout's
/// mouth) whose inside shows through, so culling back faces would punch holes; the ground is seen
/// from both sides. The inside is shaded with the normal turned toward the viewer: a back face
/// (`gl_FrontFacing` false, inverted for an instance whose placement mirrors) flips the
/// interpolated normal. `det R = −1` turns the reflected
/// objects' counter-clockwise triangles clockwise on screen, so their pipelines take the
/// clockwise ones as front faces (`mirrored`), and the facing means in the reflection what it
/// means in the real draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PipelineState {
    pub shaders: Shaders,
    pub color_write: bool,
    /// Source alpha over one minus source alpha (alpha: one, one minus source alpha).
    pub blend: bool,
    pub depth_write: bool,
    pub stencil: StencilUse,
    /// Drawn through the reflection: clockwise triangles are the front faces.
    pub mirrored: bool,
}

const fn state(
    shaders: Shaders,
    color_write: bool,
    blend: bool,
    depth_write: bool,
    stencil: StencilUse,
    mirrored: bool,
) -> PipelineState {
    PipelineState {
        shaders,
        color_write,
        blend,
        depth_write,
        stencil,
        mirrored,
    }
}

/// The table, in the order of [`PipelineId::ALL`]. The mask writes no depth so that the
/// reflection can lie behind it.
pub const PIPELINES: [PipelineState; PipelineId::ALL.len()] = {
    use Shaders::*;
    use StencilUse::*;
    [
        //    shaders            colour blend  depth  stencil     mirrored
        state(Ground, false, false, false, WriteMask, false),
        state(Mesh, true, false, true, Off, true),
        state(Mesh, true, false, true, InsideMask, true),
        state(MeshClipDistance, true, false, true, InsideMask, true),
        state(MeshDiscard, true, false, true, InsideMask, true),
        state(Ground, true, true, true, Off, false),
        state(Mesh, true, false, true, Off, false),
        state(GroundReflected, true, false, true, Off, false),
    ]
};

pub fn state_of(id: PipelineId) -> PipelineState {
    PIPELINES[id.index()]
}

/// The table with some states replaced (tests break one on purpose to prove they notice).
pub fn states_with(
    overrides: &[(PipelineId, PipelineState)],
) -> [PipelineState; PipelineId::ALL.len()] {
    let mut states = PIPELINES;
    for &(id, state) in overrides {
        states[id.index()] = state;
    }
    states
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_index_the_table_in_order() {
        for (i, id) in PipelineId::ALL.iter().enumerate() {
            assert_eq!(id.index(), i);
        }
        assert_eq!(state_of(PipelineId::Mask).stencil, StencilUse::WriteMask);
        assert!(!state_of(PipelineId::Mask).color_write);
        assert!(state_of(PipelineId::Ground).blend);
        assert_eq!(
            state_of(PipelineId::ReflectedMasked).stencil,
            StencilUse::InsideMask
        );
        for id in PipelineId::ALL {
            let reflected = matches!(
                id,
                PipelineId::Reflected
                    | PipelineId::ReflectedMasked
                    | PipelineId::ReflectedClipDistance
                    | PipelineId::ReflectedDiscard
            );
            assert_eq!(state_of(id).mirrored, reflected, "{id:?}");
        }
    }
}
