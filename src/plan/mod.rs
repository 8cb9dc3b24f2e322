//! The frame as data: its passes (what each clears, loads and stores) and, per pass, the ordered
//! draws with their pipeline state, world and instances. Built once per frame from a
//! [`FrameState`] by plain code, executed by the Vulkan and the wgpu backend alike, and tested
//! without a GPU.
//!
//! Building the plan is also where a planar reflector skips work (each skip conservative, so the
//! image is the unculled one):
//! - the reflected draws take only the objects whose mirror image lies in the view frustum and,
//!   from stage 3 on, within the mirror's portal (the pyramid from the eye through the mirror's
//!   edges); in stage 4 also only those that reach above the mirror plane, since the rest is
//!   clipped;
//! - the mask and the reflected draws are scissored to the mirror's screen rectangle;
//! - with the mirror off screen or seen from behind, stage 4 draws no reflection pass at all;
//! - the real objects are culled against the view frustum.

pub mod bound;
mod check;
pub mod meshes;
mod options;
mod passes;
mod recursion;
pub mod states;
pub mod view_test;

use std::ops::Range;
use std::sync::Arc;

use crate::culling::{self, Bounds, PixelRect, Sphere};
use crate::frame::FrameState;
use crate::gpu_data::{InstanceData, WorldUniforms};
use crate::scene::{ClipMethod, Stage};
use crate::scene_objects::{order_by, ResidentObjects};

/// What the GPU's animation pass needs of a frame besides the objects: the eye in two floats
/// and the time (`crate::animation`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Animation {
    pub eye: crate::animation::Split,
    pub time: f32,
}

impl Animation {
    /// The animation pass's constants for `count` objects whose instances start at `first`.
    pub fn constants(self, first: u32, count: u32) -> crate::gpu_data::AnimateConstants {
        crate::gpu_data::AnimateConstants {
            eye_hi: self.eye.hi.extend(0.0).to_array(),
            eye_lo: self.eye.lo.extend(0.0).to_array(),
            time: self.time,
            first,
            count,
            unused: 0,
        }
    }
}
pub use check::{check_choices, Choices, RoughStencil};
pub use options::{reflection_size, Cull, PlanOptions, ReflectionMethod};
pub use passes::{
    Clears, LoadOp, Moment, PassKind, PassOps, StoreOp, TargetKind, Timestamp, TIMESTAMPS,
};
pub use recursion::{tag_reference, MAX_REFLECTION_TARGETS};
pub use states::{
    recorded_level, state_of, states_with, DepthTest, PipelineId, PipelineState, Shaders,
    StencilUse, LEVEL_BITS,
};
pub use stats::{DrawCounts, PlanStats};
pub use view_test::ViewTest;

/// The reflection scale's range (`--reflection-scale`).
pub const REFLECTION_SCALES: std::ops::RangeInclusive<f32> = 0.25..=1.0;

/// Which world uniform block a draw reads: an index into [`FramePlan::worlds`]. The first three
/// are always there; the recursive frame adds one per virtual view and per mirror surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WorldBlock(pub u32);

impl WorldBlock {
    pub const REAL: WorldBlock = WorldBlock(0);
    /// The mirror world with the ordinary projection.
    pub const MIRRORED: WorldBlock = WorldBlock(1);
    /// The mirror world with Lengyel's oblique projection.
    pub const MIRRORED_OBLIQUE: WorldBlock = WorldBlock(2);

    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a draw rasterizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// A mirror's quad (the seed's ground is the first mirror).
    MirrorQuad,
    /// A mesh of the scene, by index.
    Mesh(u32),
    /// One triangle over the whole target, from no vertex buffer (the recursive frame's clear).
    Screen,
}

/// One instanced draw.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Draw {
    pub pipeline: PipelineId,
    pub world: WorldBlock,
    pub geometry: Geometry,
    /// Range into the frame's instance array ([`FramePlan::instance_objects`] after the ground).
    pub instances: Range<u32>,
    /// `None`: the whole target.
    pub scissor: Option<PixelRect>,
    /// The stencil reference the draw tests and writes with (1 in the single mirror's frame; the
    /// recursive frame's level, see `recursion`).
    pub stencil_reference: u32,
    /// The mirror texture a ground draw samples (an index into the scene's distinct textures);
    /// `None` for meshes.
    pub texture: Option<u32>,
    /// The reflection target a sampling draw reads (an index into
    /// [`FramePlan::reflection_targets`]); `None` for every other draw, which the backends bind
    /// with no reflection target (a target may not be sampled in the pass that draws it).
    pub reflection: Option<u32>,
    /// With the GPU's culling, the output ([`Culling::outputs`]) whose survivors the draw
    /// draws: an indirect draw of instances within `instances`. `None`: a direct draw of
    /// `instances`.
    pub culled: Option<u32>,
}

/// What the GPU culls before the frame (`--cull gpu`): for each object draw of the plan, a group
/// of candidate instances and the view test they are held to, and the outputs (indirect draws)
/// its survivors go to: one, or one per level where the GPU picks the levels (`--lod auto`).
/// The GPU compacts each output's survivors in order to the front of its instance range, so the
/// frame draws what the CPU's culling draws, in the same order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Culling {
    pub tests: Vec<ViewTest>,
    pub groups: Vec<CullGroup>,
    pub outputs: Vec<CullOutput>,
}

/// Where a GPU culling group's candidates come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Candidates {
    /// The frame's list ([`FramePlan::drawn_instances`]) from this index: instance indices.
    Listed(u32),
    /// The scene's objects in mesh order ([`ResidentObjects::by_mesh`], which the GPU keeps
    /// with the objects) from this index: the plan lists nothing per object.
    Scene(u32),
}

/// One object draw's candidates (of one mesh), its view's test, and its outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct CullGroup {
    /// Index into [`Culling::tests`].
    pub test: u32,
    /// The mesh the objects name: its levels are the outputs where the GPU picks them.
    pub mesh: u32,
    pub count: u32,
    pub candidates: Candidates,
    /// Into [`Culling::outputs`], coarsest level first.
    pub outputs: Range<u32>,
    /// It draws a reflection (counted in [`PlanStats::reflection`]), not the real world.
    pub reflection: bool,
    /// The triangles the plan's statistics count for its candidates before the GPU's counts
    /// are read back: none where the GPU picks their levels.
    pub counted_triangles: u64,
}

/// One indirect draw of a culling group: a mesh (the group's, or one of its levels) and the
/// group's instance range, one slot a candidate, which its outputs share: the GPU places each
/// output's survivors after those of the outputs before it (its command's first instance). The
/// plan's draw of it names its index ([`Draw::culled`]), which is also its command's.
#[derive(Clone, Debug, PartialEq)]
pub struct CullOutput {
    pub mesh: u32,
    pub instances: Range<u32>,
    /// The level's geometric error (model units); 0 for a group of one output.
    pub error: f64,
}

/// One render pass: its target, size, operations and clears, and its draws in order.
#[derive(Clone, Debug, PartialEq)]
pub struct PassPlan {
    pub kind: PassKind,
    /// The mip level of the target it draws (the pyramid's levels; 0 otherwise).
    pub level: u32,
    /// The reflection target a reflection-texture or downsample pass draws (an index into
    /// [`FramePlan::reflection_targets`]; 0 for the frame's passes).
    pub slot: u32,
    /// Its render area and viewport: the whole target at `level`.
    pub size: (u32, u32),
    pub ops: PassOps,
    pub clears: Clears,
    /// In this pass's pixels. A downsample pass has none: it draws one triangle over its level.
    pub draws: Vec<Draw>,
}

/// The most virtual views the recursive frame draws. Past it the deepest are dropped first, and
/// at the level where it runs out the largest regions keep their views (`recursion::view_tree`).
pub const MAX_VIEWS: usize = 256;

/// A mesh as the plan needs it: its bounds (model space) and its triangle count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshInfo {
    /// For the frustum and portal tests.
    pub bounds: Sphere,
    /// For the test against the mirror plane, where a sphere would keep much that is submerged.
    pub extent: Bounds,
    pub triangles: u32,
}

impl MeshInfo {
    pub fn of(mesh: &crate::teapot::Mesh) -> MeshInfo {
        MeshInfo {
            bounds: Sphere::of_mesh(mesh),
            extent: Bounds::of_mesh(mesh),
            triangles: mesh.indices.len() as u32 / 3,
        }
    }
}

/// The frame to execute: everything a backend needs, so that it makes no decision of its own.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    pub passes: Vec<PassPlan>,
    /// The frame's timestamps in the order they are written (all [`TIMESTAMPS`] of them, or the
    /// first and the last where the backend cannot write inside a pass).
    pub timestamps: Vec<Timestamp>,
    /// The mirrors' quads lead the instance array, one each (the first is the ground).
    pub mirrors: u32,
    /// The instance list after the mirrors' quads: object indices into
    /// [`FrameState::objects`], so that instance `mirrors + k` is object `instance_objects[k]`
    /// where the CPU lists what each draw draws (culled or not). With the GPU's culling it
    /// holds the candidates of the groups that are not the scene's order, and the culling
    /// writes the instances.
    pub instance_objects: Vec<u32>,
    /// The instances the draws name after the quads: the list's length where the CPU lists
    /// them; every candidate of every group with the GPU's culling.
    pub object_slots: u32,
    /// The mirrors' quads, the first instances.
    pub mirror_quads: Vec<InstanceData>,
    /// The scene's objects as the GPU keeps them (shared, not copied), which
    /// [`FramePlan::instance_objects`] lists; a backend uploads them when they change and
    /// evaluates the frame's instances from them with [`FramePlan::animation`].
    pub objects: Arc<ResidentObjects>,
    pub animation: Animation,
    /// Indexed by [`WorldBlock`], each with the frame's target size.
    pub worlds: Vec<WorldUniforms>,
    /// Stage 4's clip method; `None` in stages 1–3 and where nothing is reflected.
    pub clip_method: Option<ClipMethod>,
    /// The size of each reflection target the frame draws into, by slot (the texture method's
    /// targets; empty with the stencil method). A backend keeps a pool of at least these.
    pub reflection_targets: Vec<(u32, u32)>,
    /// The GPU's culling of the object draws; empty where the CPU culls (or nothing is culled).
    pub culling: Culling,
    pub stats: PlanStats,
}

impl FramePlan {
    /// The frame's instances the draws name: every mirror's quad, then the object slots.
    pub fn instance_count(&self) -> usize {
        self.mirror_quads.len() + self.object_slots as usize
    }

    /// Whether the frame builds the rough reflection's pyramid.
    pub fn downsamples(&self) -> bool {
        self.passes.iter().any(|p| p.kind == PassKind::Downsample)
    }
}

/// Builds the frame's plan from its state, the scene's meshes and the target. It draws what
/// [`check`] accepts: a refused frame may plan what the target cannot draw.
pub fn build(frame: &FrameState, meshes: &[MeshInfo], options: &PlanOptions) -> FramePlan {
    Builder::new(frame, meshes, options).build()
}

/// A plan that clears the target to the frame's clear colour and draws nothing.
pub fn cleared(frame: &FrameState, options: &PlanOptions) -> FramePlan {
    Builder::new(frame, &[], options).finish(vec![Drafted::single(Vec::new(), 0)], None, Vec::new())
}

/// Checks the frame and plans it: the call every backend and the window make.
pub fn checked(
    frame: &FrameState,
    meshes: &[MeshInfo],
    options: &PlanOptions,
) -> crate::Result<FramePlan> {
    check(frame, options)?;
    let plan = build(frame, meshes, options);
    plan.check_instances(options.max_instances)?;
    Ok(plan)
}

pub use check::check;

/// The ground's instance index (first in the array).
const GROUND: Range<u32> = 0..1;

/// The stencil reference of the single mirror's frame: its mask is 1.
const MASK: u32 = 1;

struct Builder<'a> {
    frame: &'a FrameState,
    meshes: &'a [MeshInfo],
    options: &'a PlanOptions,
    /// Object indices ordered by mesh, so each mesh's visible objects are contiguous.
    by_mesh: Arc<[u32]>,
    /// The same by the mesh of each object's reflection, where that differs (`--lod auto`).
    by_reflected_mesh: Option<Arc<[u32]>>,
    instance_objects: Vec<u32>,
    /// The object slots the draws so far name ([`FramePlan::object_slots`]).
    slots: u32,
    stats: PlanStats,
    /// The GPU's culling, as the draws name it (`--cull gpu`).
    gpu_culling: Culling,
    frustum: [culling::Plane; 6],
    /// The frustum the reflection is drawn with: the ordinary one, or the oblique projection's,
    /// whose far plane lies beyond the ordinary one in places. Culling keeps what the drawn
    /// frustum holds, so that it changes no pixel.
    reflected_frustum: [culling::Plane; 6],
    portal: [culling::Plane; 4],
    /// The eye on the mirror's plane sees no portal.
    eye_off_plane: bool,
    /// The first object's instance: after the mirrors' quads.
    first_object: u32,
}

impl<'a> Builder<'a> {
    fn new(frame: &'a FrameState, meshes: &'a [MeshInfo], options: &'a PlanOptions) -> Self {
        // The objects' own meshes are the scene's unless `--lod auto` chose others.
        let resident = &frame.resident;
        let by_mesh = match Arc::ptr_eq(&frame.object_meshes, &resident.meshes) {
            true => resident.by_mesh.clone(),
            false => order_by(&frame.object_meshes),
        };
        Builder {
            frame,
            meshes,
            options,
            by_mesh,
            by_reflected_mesh: frame.reflected_meshes.as_deref().map(order_by),
            instance_objects: Vec::new(),
            slots: 0,
            stats: PlanStats::default(),
            gpu_culling: Culling::default(),
            frustum: culling::frustum_planes(frame.clip_from_world),
            reflected_frustum: culling::frustum_planes(frame.clip_from_world),
            portal: culling::portal_planes(&frame.mirrors[0].corners),
            eye_off_plane: frame.mirrors[0].plane.w.abs() > 1e-12,
            first_object: frame.mirrors.len() as u32,
        }
    }

    /// Stage 4's reflected pipeline and world for a clip method.
    fn reflected_pipeline(method: ClipMethod) -> (PipelineId, WorldBlock) {
        match method {
            ClipMethod::Oblique => (PipelineId::ReflectedMasked, WorldBlock::MIRRORED_OBLIQUE),
            ClipMethod::ClipDistance => (PipelineId::ReflectedClipDistance, WorldBlock::MIRRORED),
            ClipMethod::Discard => (PipelineId::ReflectedDiscard, WorldBlock::MIRRORED),
            ClipMethod::None => (PipelineId::ReflectedMasked, WorldBlock::MIRRORED),
        }
    }

    fn ground_draw(&mut self, pipeline: PipelineId, scissor: Option<PixelRect>) -> Draw {
        let counts = if pipeline == PipelineId::Mask {
            &mut self.stats.reflection
        } else {
            &mut self.stats.main
        };
        counts.draws += 1;
        counts.instances += 1;
        counts.triangles += 2;
        Draw {
            pipeline,
            world: WorldBlock::REAL,
            geometry: Geometry::MirrorQuad,
            instances: GROUND,
            scissor,
            stencil_reference: MASK,
            texture: Some(self.frame.mirrors[0].texture),
            reflection: None,
            culled: None,
        }
    }

    fn build(mut self) -> FramePlan {
        let frame = self.frame;
        let cull = self.options.cull;
        let mirror_rect = culling::screen_rect(
            frame.clip_from_world,
            &frame.mirrors[0].corners,
            self.options.width,
            self.options.height,
        );
        self.stats.mirror_rect = mirror_rect;
        let method = match frame.stage {
            Stage::Oblique => frame.clip_method(self.options.clip_distance),
            _ => None,
        };
        if let (Some(ClipMethod::Oblique), Some(world)) = (method, frame.mirrored_oblique) {
            self.reflected_frustum = culling::frustum_planes(world_clip(&world));
        }
        let mirror_seen = !cull || mirror_rect.is_some();
        let scissor = if cull { mirror_rect } else { None };
        let sight = Sight {
            method,
            mirror_seen,
            scissor,
        };
        let mut extra_worlds = Vec::new();
        let mut method = method;
        let passes = match frame.stage {
            Stage::Oblique if frame.recursive() => {
                let recursion = self.recursive_frame();
                self.stats.recursive = true;
                method = recursion.first_method;
                extra_worlds = recursion.worlds;
                let mut passes = recursion.passes;
                passes.push(Drafted::single(recursion.draws, 0));
                passes
            }
            _ if frame.stage != Stage::Oblique && frame.mirrors.len() > 1 => {
                let (passes, worlds) = self.stage_for_mirrors();
                extra_worlds = worlds;
                passes
            }
            Stage::Mirror | Stage::Blend => self.one_pass_stage(&sight),
            Stage::Stencil => self.stencil_stage(&sight),
            Stage::Oblique => self.oblique_stage(&sight),
        };
        self.finish(passes, method, extra_worlds)
    }

    /// The plan of the drafted passes: the world blocks (the recursion's `extra` after the
    /// three), the instance data in upload order, the passes' sizes and the timestamps.
    fn finish(
        self,
        passes: Vec<Drafted>,
        method: Option<ClipMethod>,
        extra: Vec<WorldUniforms>,
    ) -> FramePlan {
        let frame = self.frame;
        let worlds = self.worlds(extra);
        let finished = finish::passes(passes, frame.clear_color, self.options);
        FramePlan {
            passes: finished.passes,
            timestamps: finished.timestamps,
            reflection_targets: finished.targets,
            mirrors: frame.mirrors.len() as u32,
            instance_objects: self.instance_objects,
            object_slots: self.slots,
            mirror_quads: frame.mirrors.iter().map(|m| m.ground).collect(),
            objects: frame.resident.clone(),
            animation: Animation {
                eye: frame.eye,
                time: frame.time,
            },
            worlds,
            clip_method: method,
            culling: self.gpu_culling,
            stats: self.stats,
        }
    }
}

/// A pass as the builder drafts it: its kind, its draws in the frame's pixels, and how many
/// of them draw the reflection (the mask and the reflected objects).
struct Drafted {
    kind: PassKind,
    draws: Vec<Draw>,
    reflection_draws: usize,
    /// A reflection-texture pass's target; `None` for the frame's passes.
    target: Option<TextureTarget>,
}

/// The reflection target a drafted reflection-texture pass draws into.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TextureTarget {
    slot: u32,
    /// Of the frame's size ([`REFLECTION_SCALES`]).
    scale: f32,
    /// A rough mirror samples it: its pyramid follows.
    blur: bool,
    /// What its stencil is cleared to: the level of the view it holds (1 for the single
    /// mirror's, where the masked pipelines then draw everywhere).
    stencil: u32,
}

mod commands;
mod finish;
mod instances;
mod object_draws;
mod quads;
mod stages;
mod stats;
pub use commands::PlanCommands;
pub use instances::{stats_drawn, FrameLayout, FrameSizes};
use instances::{world_clip, MeshChoice};
use stages::Sight;

#[cfg(test)]
mod tests;
