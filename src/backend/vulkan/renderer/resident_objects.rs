//! A frame slot's copy of the scene's objects on the GPU (`scene_objects::ResidentObjects`): the
//! objects, then their order by mesh, in one device-local buffer filled from a host-visible
//! staging buffer by a copy at the start of the first frame that brings objects other than the
//! ones it holds, and left alone by every later frame of the same objects. The animation pass
//! reads the objects, the culling pass the order.
//!
//! Ownership: the slot's, like its other buffers; both buffers are replaced (never shared) when
//! the objects outgrow them, at a time when no pending frame uses the slot (the callers').

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::backend::vulkan::vk::resources::{record_transfers_to_host, Buffer};
use crate::backend::vulkan::vk::Context;
use crate::gpu_data::{InstanceData, ObjectData};
use crate::scene_objects::ResidentObjects;
use crate::Result;

pub(super) struct ResidentCopy {
    pub(super) buffer: Buffer,
    staging: Buffer,
    /// How many objects the buffers hold room for.
    capacity: usize,
    /// The objects the buffer holds (or will, once `pending` is copied); kept so that the
    /// address cannot be reused by other objects.
    held: Option<Arc<ResidentObjects>>,
    /// Bytes of objects and of order written to the staging buffer, which the next frame
    /// copies.
    pending: std::cell::Cell<(u64, u64)>,
}

impl ResidentCopy {
    pub(super) fn null() -> ResidentCopy {
        ResidentCopy {
            buffer: Buffer::null(),
            staging: Buffer::null(),
            capacity: 0,
            held: None,
            pending: std::cell::Cell::new((0, 0)),
        }
    }

    /// The objects' part of the buffer: its size in bytes (the order follows). A capacity of
    /// at least 64 keeps the order at an offset any storage alignment (at most 256) divides.
    pub(super) fn objects_size(&self) -> u64 {
        (self.capacity * size_of::<ObjectData>()) as u64
    }

    /// The order's part of the buffer: its offset and size in bytes.
    pub(super) fn order_range(&self) -> (u64, u64) {
        (self.objects_size(), (self.capacity * 4) as u64)
    }

    /// Makes room for `needed` objects where the buffers hold less (or none yet); true where
    /// they were replaced (the sets that name the buffer must be written again).
    pub(super) fn fit(&mut self, ctx: &Context, needed: usize) -> Result<bool> {
        if needed <= self.capacity && self.buffer.raw != vk::Buffer::null() {
            return Ok(false);
        }
        let capacity = needed.next_power_of_two().max(64);
        let bytes = (capacity * (size_of::<ObjectData>() + 4)) as u64;
        let buffer = Buffer::new(
            ctx,
            "scene objects",
            bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let staging = match Buffer::new(
            ctx,
            "scene objects staging",
            bytes,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        ) {
            Ok(staging) => staging,
            Err(err) => {
                let mut buffer = buffer;
                buffer.destroy(ctx);
                return Err(err);
            }
        };
        self.destroy(ctx);
        *self = ResidentCopy {
            buffer,
            staging,
            capacity,
            held: None,
            pending: std::cell::Cell::new((0, 0)),
        };
        Ok(true)
    }

    /// Stages `objects` for the next frame's copy unless the buffer holds them already; true
    /// where it staged them. The buffers have room ([`ResidentCopy::fit`]).
    pub(super) fn stage(&mut self, objects: &Arc<ResidentObjects>) -> bool {
        if self.held.as_ref().is_some_and(|h| Arc::ptr_eq(h, objects)) {
            return false;
        }
        let data: &[u8] = bytemuck::cast_slice(&objects.data);
        let order: &[u8] = bytemuck::cast_slice(&objects.by_mesh);
        self.staging.write(0, data);
        self.staging.write(self.objects_size() as usize, order);
        self.pending.set((data.len() as u64, order.len() as u64));
        self.held = Some(objects.clone());
        true
    }

    /// Records the staged copy, if any (true where it did); the caller's barrier makes it
    /// visible to the animation.
    pub(super) fn record_upload(&self, ctx: &Context, cmd: vk::CommandBuffer) -> bool {
        let (data, order) = self.pending.replace((0, 0));
        if data == 0 {
            return false;
        }
        let at = self.objects_size();
        let copy = [
            vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: data,
            },
            vk::BufferCopy {
                src_offset: at,
                dst_offset: at,
                size: order,
            },
        ];
        // SAFETY: recording outside a render pass; both buffers hold the regions and live
        // as long as the slot, which no pending frame uses while this one is recorded.
        unsafe {
            ctx.device
                .cmd_copy_buffer(cmd, self.staging.raw, self.buffer.raw, &copy)
        };
        true
    }

    pub(super) fn destroy(&mut self, ctx: &Context) {
        self.buffer.destroy(ctx);
        self.staging.destroy(ctx);
        self.held = None;
        self.capacity = 0;
    }
}

impl super::Renderer {
    /// The first `count` instances of slot `index`'s last frame (the quads, then the objects
    /// as its animation evaluated them), read back from the GPU: what its draws read. The
    /// caller has waited for that frame.
    pub fn read_instances(&self, index: usize, count: usize) -> Result<Vec<InstanceData>> {
        let bytes = (count * size_of::<InstanceData>()) as u64;
        let data = self.read_back(self.slots[index].instances().raw, bytes)?;
        Ok(bytemuck::pod_collect_to_vec(&data))
    }

    /// The first `count` drawn instances of slot `index`'s last frame (instance indices: the
    /// culling's survivors where it culled on the GPU, in its outputs' ranges), read back. The
    /// caller has waited for that frame.
    pub fn read_drawn(&self, index: usize, count: usize) -> Result<Vec<u32>> {
        let data = self.read_back(self.slots[index].indirect().0, count as u64 * 4)?;
        Ok(bytemuck::pod_collect_to_vec(&data))
    }

    /// The first `bytes` of `source`, which the GPU wrote by shaders or copies in an earlier
    /// submission.
    fn read_back(&self, source: vk::Buffer, bytes: u64) -> Result<Vec<u8>> {
        let ctx = &self.ctx;
        if bytes == 0 {
            return Ok(Vec::new());
        }
        let mut read = Buffer::new(
            ctx,
            "read back",
            bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let copied = ctx.submit_and_wait(|cmd| {
            let written = [vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
            let region = [vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: bytes,
            }];
            // SAFETY: both buffers are live and hold `bytes`; the barriers order the frame's
            // writes (an earlier submission) before the copy and the copy before the host.
            unsafe {
                let device = &ctx.device;
                device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &written,
                    &[],
                    &[],
                );
                device.cmd_copy_buffer(cmd, source, read.raw, &region);
            }
            record_transfers_to_host(&ctx.device, cmd);
        });
        let data = copied.map(|()| read.read().to_vec());
        read.destroy(ctx);
        data
    }
}
