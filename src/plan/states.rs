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
    MirrorBlended,
    /// The real objects.
    Object,
    /// The texture method's ground: opaque, its texture mixed with the reflection texture
    /// sampled where the fragment is on screen.
    MirrorSampled,
    /// The recursive frame (`super::recursion`): a mirror's quad entering its region (level
    /// `L` to `L + 1`), ...
    MirrorEnter,
    /// ... the region cleared to the clear colour and the far depth (a triangle over the target,
    /// cut by the scissor and the stencil), its level tagged, ...
    MirrorClear,
    /// ... and the quad blended over the region's reflection, leaving it (back to `L`).
    MirrorLeave,
    /// A mirror a view through mirrors sees from behind: its texture blended over the view's
    /// clear colour, masked to the view's level, its depth written (as the camera's view draws
    /// the mirrors it sees from behind with `MirrorBlended`).
    MirrorBack,
    /// The objects of a view behind an even number of mirrors (not mirrored), masked to its
    /// level, clipped by the oblique plane, a clip distance or discard.
    LevelMasked,
    LevelClipDistance,
    LevelDiscard,
    /// A mirror drawn by the texture method in the recursive frame: its quad sampling its view's
    /// reflection texture, opaque, masked to the level of the view it is seen in, tagging the
    /// level it shows (its reference's high bits) for the read-back, as the stencil method's
    /// clear tags its region.
    MirrorSampledLevel,
}

impl PipelineId {
    pub const ALL: [PipelineId; 16] = [
        PipelineId::Mask,
        PipelineId::Reflected,
        PipelineId::ReflectedMasked,
        PipelineId::ReflectedClipDistance,
        PipelineId::ReflectedDiscard,
        PipelineId::MirrorBlended,
        PipelineId::Object,
        PipelineId::MirrorSampled,
        PipelineId::MirrorEnter,
        PipelineId::MirrorClear,
        PipelineId::MirrorLeave,
        PipelineId::MirrorBack,
        PipelineId::LevelMasked,
        PipelineId::LevelClipDistance,
        PipelineId::LevelDiscard,
        PipelineId::MirrorSampledLevel,
    ];

    /// Whether its vertex shader writes `gl_ClipDistance`, which a device may lack (wgpu has
    /// none): the backends do not build it there.
    pub fn uses_clip_distance(self) -> bool {
        matches!(
            self,
            PipelineId::ReflectedClipDistance | PipelineId::LevelClipDistance
        )
    }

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
    Mirror,
    /// The ground sampling the reflection texture (the texture method).
    MirrorSampled,
    /// One triangle over the target painting the clear colour at the far depth
    /// (`shaders/clear.vert`).
    MirrorClear,
}

/// How a draw uses the stencil, both faces alike, with the draw's reference `r`. The low four
/// bits ([`LEVEL_BITS`]) count levels; the high four (the tag bits) hold the level of the mirror
/// last drawn at each pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilUse {
    Off,
    /// ALWAYS / REPLACE with `r` (1, the seed's mask), all bits.
    WriteMask,
    /// Level bits EQUAL `r`, no writes.
    InsideMask,
    /// Level bits EQUAL `r`, INCREMENT the level bits where depth passes.
    Enter,
    /// Level bits EQUAL `r`'s, REPLACE the tag bits with `r`'s.
    TagLevel,
    /// Level bits EQUAL `r`, DECREMENT the level bits.
    Leave,
}

/// The stencil bits that count levels; the other four are the tag bits.
pub const LEVEL_BITS: u32 = 0x0F;

/// The level of reflection a pixel's stencil `value` records once a frame is drawn. In stage 4's
/// recursive frame (`FrameState::recursive`) every mirror entered is left again, so the level
/// bits are back at 0 and the tag bits hold the level of the mirror last drawn there; elsewhere
/// the single mirror's mask (1) marks level 1 and anything else is level 0.
pub fn recorded_level(value: u32, recursive: bool) -> u32 {
    match recursive {
        true => value >> 4,
        false => u32::from(value == super::MASK),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilCompare {
    Always,
    Equal,
}

/// What a passing fragment does to the stencil (a failing one keeps it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilOp {
    Keep,
    Replace,
    /// Clamped; with the level bits at most 14 it never carries into the tag bits.
    Increment,
    /// Clamped; applied to a level of at least 1 it never borrows from the tag bits.
    Decrement,
}

/// A stencil use as both backends set it: the test, the operation where depth passes too, and
/// the masks (the reference is the draw's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StencilOps {
    pub compare: StencilCompare,
    pub pass: StencilOp,
    pub compare_mask: u32,
    pub write_mask: u32,
}

impl StencilUse {
    /// `None` for no stencil test.
    pub fn ops(self) -> Option<StencilOps> {
        let ops = |compare, pass, compare_mask, write_mask| StencilOps {
            compare,
            pass,
            compare_mask,
            write_mask,
        };
        use StencilCompare::*;
        Some(match self {
            StencilUse::Off => return None,
            StencilUse::WriteMask => ops(Always, StencilOp::Replace, 0xFF, 0xFF),
            StencilUse::InsideMask => ops(Equal, StencilOp::Keep, LEVEL_BITS, 0),
            StencilUse::Enter => ops(Equal, StencilOp::Increment, LEVEL_BITS, LEVEL_BITS),
            StencilUse::TagLevel => ops(Equal, StencilOp::Replace, LEVEL_BITS, !LEVEL_BITS & 0xFF),
            StencilUse::Leave => ops(Equal, StencilOp::Decrement, LEVEL_BITS, LEVEL_BITS),
        })
    }
}

/// How a draw tests depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthTest {
    Less,
    /// The recursive frame's clear and leave, which own every pixel their level marks.
    Always,
}

/// The states that set the scene's pipelines apart. Every draw tests depth with LESS but the
/// recursive frame's clear and leave.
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
    pub depth_test: DepthTest,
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
        depth_test: DepthTest::Less,
        stencil,
        mirrored,
    }
}

/// The same, depth tested with ALWAYS.
const fn always(state: PipelineState) -> PipelineState {
    PipelineState {
        depth_test: DepthTest::Always,
        ..state
    }
}

/// The table, in the order of [`PipelineId::ALL`]. The mask writes no depth so that the
/// reflection can lie behind it.
pub const PIPELINES: [PipelineState; PipelineId::ALL.len()] = {
    use Shaders::*;
    use StencilUse::*;
    [
        //    shaders            colour blend  depth  stencil     mirrored
        state(Mirror, false, false, false, WriteMask, false),
        state(Mesh, true, false, true, Off, true),
        state(Mesh, true, false, true, InsideMask, true),
        state(MeshClipDistance, true, false, true, InsideMask, true),
        state(MeshDiscard, true, false, true, InsideMask, true),
        state(Mirror, true, true, true, Off, false),
        state(Mesh, true, false, true, Off, false),
        state(MirrorSampled, true, false, true, Off, false),
        state(Mirror, false, false, false, Enter, false),
        always(state(MirrorClear, true, false, true, TagLevel, false)),
        always(state(Mirror, true, true, true, Leave, false)),
        state(Mirror, true, true, true, InsideMask, false),
        state(Mesh, true, false, true, InsideMask, false),
        state(MeshClipDistance, true, false, true, InsideMask, false),
        state(MeshDiscard, true, false, true, InsideMask, false),
        state(MirrorSampled, true, false, true, TagLevel, false),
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
        assert!(state_of(PipelineId::MirrorBlended).blend);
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
