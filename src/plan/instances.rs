//! What a frame's instances need of the device and of the plan: the storage buffer they fit in,
//! the meshes a view draws them with, and the projection a world block draws with.

use std::rc::Rc;

use super::FramePlan;
use crate::gpu_data::{InstanceData, WorldUniforms};

impl FramePlan {
    /// The (world blocks, instances) a frame slot holding `(worlds, instances)` must grow to
    /// for this plan, each to a power of two so that growth is rare, the instances to no more
    /// than `max_instances` (the device's storage-buffer range); `None` where it fits.
    pub fn grown_sizes(
        &self,
        (worlds, instances): (usize, usize),
        max_instances: usize,
    ) -> crate::Result<Option<(usize, usize)>> {
        self.check_instances(max_instances)?;
        let needed = self.instance_count();
        Ok((needed > instances || self.worlds.len() > worlds).then(|| {
            (
                worlds.max(self.worlds.len().next_power_of_two()),
                instances.max(needed.next_power_of_two().min(max_instances)),
            )
        }))
    }

    /// Refuses a frame whose instances do not fit in one storage buffer of `max_instances`,
    /// before anything of it is recorded.
    pub fn check_instances(&self, max_instances: usize) -> crate::Result<()> {
        let needed = self.instance_count();
        if needed > max_instances {
            return Err(crate::Error::Unsupported(format!(
                "the frame draws {needed} instances, more than the device's largest storage \
                 buffer holds ({max_instances} of {} bytes): draw fewer objects, mirrors or \
                 levels (--depth)",
                std::mem::size_of::<InstanceData>()
            )));
        }
        Ok(())
    }

    /// How many instances a storage buffer of `max_bytes` holds.
    pub fn instances_within(max_bytes: u64) -> usize {
        (max_bytes / std::mem::size_of::<InstanceData>() as u64) as usize
    }
}

/// The clip-from-world matrix a world block draws with, as the GPU reads it (f32).
pub(crate) fn world_clip(world: &WorldUniforms) -> glam::DMat4 {
    glam::Mat4::from_cols_array(&world.clip_from_world).as_dmat4()
}

/// A view's own mesh per object, and the objects in the order of those meshes.
pub(crate) struct MeshChoice {
    pub(super) mesh_of: Vec<u32>,
    pub(super) order: Rc<[u32]>,
}

impl MeshChoice {
    pub(crate) fn new(mesh_of: Vec<u32>) -> MeshChoice {
        let mut order: Vec<u32> = (0..mesh_of.len() as u32).collect();
        order.sort_by_key(|&i| mesh_of[i as usize]);
        MeshChoice {
            mesh_of,
            order: order.into(),
        }
    }
}
