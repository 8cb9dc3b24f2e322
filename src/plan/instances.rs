//! What a frame's instances need of the device and of the plan: the storage buffer they fit in,
//! the meshes a view draws them with, and the projection a world block draws with.

use std::sync::Arc;

use super::meshes::IndexRange;
use super::Candidates;
use super::{Animation, FramePlan, MeshInfo};
use crate::gpu_data::{CullGroupData, CullOutputData, InstanceData, WorldUniforms, NOT_SCENE};

/// A point (or a centre and radius) as the GPU reads it.
fn point(p: glam::DVec3, w: f64) -> [f32; 4] {
    [p.x as f32, p.y as f32, p.z as f32, w as f32]
}

impl FramePlan {
    /// Refuses a frame whose objects or instance list do not fit in one storage buffer of
    /// `max_instances` objects (the device's range, [`FramePlan::instances_within`]), before
    /// anything of it is recorded.
    pub fn check_instances(&self, max_instances: usize) -> crate::Result<()> {
        let (objects, listed) = (self.object_count(), self.instance_count());
        let object_size = std::mem::size_of::<InstanceData>();
        let max_listed = max_instances.saturating_mul(object_size / 4);
        if objects > max_instances || listed > max_listed {
            return Err(crate::Error::Unsupported(format!(
                "the frame has {objects} objects and draws {listed} instances, more than the \
                 device's largest storage buffer holds ({max_instances} objects of \
                 {object_size} bytes, {max_listed} instances of 4): draw fewer objects, \
                 mirrors or levels (--depth)"
            )));
        }
        Ok(())
    }

    /// The instances a backend that draws through [`FramePlan::drawn_instances`] holds, each
    /// once: the mirrors' quads, then every object of the frame as the animation evaluates it
    /// (the GPU evaluates them itself; this is the CPU's same arithmetic).
    pub fn objects_with_quads(&self) -> impl Iterator<Item = InstanceData> + '_ {
        let Animation { eye, time } = self.animation;
        let objects = self.objects.data.iter().map(move |o| o.instance(eye, time));
        self.mirror_quads.iter().copied().chain(objects)
    }

    /// How many [`FramePlan::objects_with_quads`] yields.
    pub fn object_count(&self) -> usize {
        self.mirror_quads.len() + self.objects.data.len()
    }

    /// What each instance of the frame draws, as an index into
    /// [`FramePlan::objects_with_quads`]: the quads themselves, then the listed objects.
    pub fn drawn_instances(&self) -> impl Iterator<Item = u32> + '_ {
        let quads = self.mirrors;
        (0..quads).chain(self.instance_objects.iter().map(move |&o| quads + o))
    }

    /// The GPU culling pass's groups, with the bounds of the meshes the objects name.
    pub fn cull_groups<'a>(
        &'a self,
        meshes: &'a [MeshInfo],
    ) -> impl Iterator<Item = CullGroupData> + 'a {
        self.culling.groups.iter().map(|group| {
            let bounds = meshes[group.mesh as usize].bounds;
            CullGroupData {
                sphere: point(bounds.center, bounds.radius),
                test: group.test,
                count: group.count,
                candidates: match group.candidates {
                    Candidates::Listed(from) | Candidates::Scene(from) => from,
                },
                scene_base: match group.candidates {
                    Candidates::Listed(_) => NOT_SCENE,
                    Candidates::Scene(_) => self.mirrors,
                },
                first_output: group.outputs.start,
                outputs: group.outputs.end - group.outputs.start,
                unused: [0; 2],
            }
        })
    }

    /// The GPU culling pass's outputs, with their meshes' bounds and index ranges.
    pub fn cull_outputs<'a>(
        &'a self,
        ranges: &'a [IndexRange],
        meshes: &'a [MeshInfo],
    ) -> impl Iterator<Item = CullOutputData> + 'a {
        self.culling.outputs.iter().map(|output| {
            let mesh = &meshes[output.mesh as usize];
            let range = &ranges[output.mesh as usize];
            CullOutputData {
                sphere: point(mesh.bounds.center, mesh.bounds.radius),
                box_lo: point(mesh.extent.lo, 0.0),
                box_hi: point(mesh.extent.hi, 0.0),
                error: output.error as f32,
                index_count: range.index_count,
                first_index: range.first_index,
                vertex_offset: range.base_vertex,
                first: output.instances.start,
                unused: [0; 3],
            }
        })
    }

    /// The plan's statistics with what the GPU's culling drew, `drawn[o]` instances of output
    /// `o` (read back from its commands), in place of its candidates: the culled ones counted
    /// as skipped, the drawn ones' triangles at their levels.
    pub fn stats_drawn(&self, drawn: &[u32], meshes: &[MeshInfo]) -> super::PlanStats {
        super::stats_drawn(self.stats, &self.culling, drawn, meshes)
    }

    /// How many instances a storage buffer of `max_bytes` holds.
    pub fn instances_within(max_bytes: u64) -> usize {
        (max_bytes / std::mem::size_of::<InstanceData>() as u64) as usize
    }
}

/// How much of each of a frame's arrays a backend that draws through
/// [`FramePlan::drawn_instances`] holds (or a frame needs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameSizes {
    pub worlds: usize,
    /// The mirrors' quads, which the CPU writes.
    pub quads: usize,
    /// The quads and the objects: the instances the GPU's animation completes.
    pub objects: usize,
    pub instances: usize,
    pub tests: usize,
    pub groups: usize,
    /// The culling's outputs: its indirect draws.
    pub outputs: usize,
}

impl FrameSizes {
    /// Room for a first frame: the single mirror's has three world blocks.
    pub const INITIAL: FrameSizes = FrameSizes {
        worlds: 4,
        quads: 4,
        objects: 64,
        instances: 64,
        tests: 4,
        groups: 4,
        outputs: 4,
    };

    pub fn of(plan: &FramePlan) -> FrameSizes {
        FrameSizes {
            worlds: plan.worlds.len(),
            quads: plan.mirror_quads.len(),
            objects: plan.object_count(),
            instances: plan.instance_count(),
            tests: plan.culling.tests.len(),
            groups: plan.culling.groups.len(),
            outputs: plan.culling.outputs.len(),
        }
    }

    fn fields(&self) -> [usize; 7] {
        [
            self.worlds,
            self.quads,
            self.objects,
            self.instances,
            self.tests,
            self.groups,
            self.outputs,
        ]
    }

    /// The sizes to grow to for `needed`, each to a power of two so that growth is rare, the
    /// objects to no more than `max_instances` and the instance list to no more than its
    /// bytes' worth of 4-byte indices (so that no binding passes the device's storage range);
    /// `None` where it fits. The caller has checked the plan ([`FramePlan::check_instances`]).
    pub fn grown(&self, needed: &FrameSizes, max_instances: usize) -> Option<FrameSizes> {
        let fits = self
            .fields()
            .iter()
            .zip(needed.fields())
            .all(|(h, n)| n <= *h);
        let grow = |held: usize, need: usize| held.max(need.next_power_of_two());
        let max_listed = max_instances.saturating_mul(size_of::<InstanceData>() / 4);
        (!fits).then(|| FrameSizes {
            worlds: grow(self.worlds, needed.worlds),
            quads: grow(self.quads, needed.quads),
            objects: grow(self.objects, needed.objects).min(max_instances.max(needed.objects)),
            instances: grow(self.instances, needed.instances).min(max_listed.max(needed.instances)),
            tests: grow(self.tests, needed.tests),
            groups: grow(self.groups, needed.groups),
            outputs: grow(self.outputs, needed.outputs),
        })
    }
}

/// Where each of a frame's arrays lies in the buffer the CPU writes, after `worlds` world blocks
/// `uniform_stride` apart, each array at the storage-offset `alignment`: the animation's
/// constants (at an offset both a uniform and a storage binding may start at), the mirrors'
/// quads, the instance list, the culling's tests, its groups and its outputs. (The objects'
/// instances are the GPU's, in a buffer of their own.)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameLayout {
    pub animation: u64,
    pub quads: u64,
    pub candidates: u64,
    pub tests: u64,
    pub groups: u64,
    pub outputs: u64,
    /// The buffer's size.
    pub size: u64,
}

impl FrameSizes {
    /// The layout of a buffer holding these sizes (each array at least one element long, so
    /// that every binding has a size).
    pub fn layout(&self, uniform_stride: u64, alignment: u64) -> FrameLayout {
        let align = |v: u64| v.div_ceil(alignment.max(1)) * alignment.max(1);
        let bytes = |n: usize, of: usize| (n.max(1) * of) as u64;
        // A multiple of the stride (of the uniform alignment) and of the storage alignment.
        let (a, b) = (uniform_stride.max(1), alignment.max(1));
        let (mut x, mut y) = (a, b);
        while y != 0 {
            (x, y) = (y, x % y);
        }
        let both = a / x * b;
        let animation = (self.worlds as u64 * uniform_stride).div_ceil(both) * both;
        let quads = align(animation + size_of::<crate::gpu_data::AnimateConstants>() as u64);
        let candidates = align(quads + bytes(self.quads, size_of::<InstanceData>()));
        let tests = align(candidates + bytes(self.instances, 4));
        let groups = align(tests + bytes(self.tests, size_of::<crate::gpu_data::CullTest>()));
        let outputs = align(groups + bytes(self.groups, size_of::<CullGroupData>()));
        FrameLayout {
            animation,
            quads,
            candidates,
            tests,
            groups,
            outputs,
            size: outputs + bytes(self.outputs, size_of::<CullOutputData>()),
        }
    }
}

/// `stats` of a plan whose GPU `culling` drew `drawn[o]` instances of output `o` (read back
/// from its commands) in place of their groups' candidates: the culled ones counted as
/// skipped, the drawn ones' triangles at the meshes they drew. A window keeps a frame's culling
/// to count it once it has finished.
pub fn stats_drawn(
    mut stats: super::PlanStats,
    culling: &super::Culling,
    drawn: &[u32],
    meshes: &[MeshInfo],
) -> super::PlanStats {
    for group in &culling.groups {
        let counts = stats.view_mut(group.reflection);
        let outputs = group.outputs.start as usize..group.outputs.end as usize;
        let mut kept = 0;
        counts.triangles -= group.counted_triangles;
        for (output, &n) in culling.outputs[outputs.clone()].iter().zip(&drawn[outputs]) {
            kept += n;
            counts.triangles += n as u64 * meshes[output.mesh as usize].triangles as u64;
        }
        let culled = group.count.saturating_sub(kept);
        counts.instances -= culled;
        counts.skipped += culled;
    }
    stats
}

/// The clip-from-world matrix a world block draws with, as the GPU reads it (f32).
pub(crate) fn world_clip(world: &WorldUniforms) -> glam::DMat4 {
    glam::Mat4::from_cols_array(&world.clip_from_world).as_dmat4()
}

/// A view's own mesh per object, and the objects in the order of those meshes.
pub(crate) struct MeshChoice {
    pub(super) mesh_of: Vec<u32>,
    pub(super) order: Arc<[u32]>,
}

impl MeshChoice {
    pub(crate) fn new(mesh_of: Vec<u32>) -> MeshChoice {
        MeshChoice {
            order: crate::scene_objects::order_by(&mesh_of),
            mesh_of,
        }
    }
}
