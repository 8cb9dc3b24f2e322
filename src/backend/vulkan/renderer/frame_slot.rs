//! A frame-in-flight slot: the buffers one frame writes and the descriptor sets that name them.
//!
//! - A host-visible buffer the CPU writes each frame: the world blocks (dynamic offsets), the
//!   objects once each (the mirrors' quads first), the instance list (what each mesh draw's
//!   instance draws, as the CPU lists it), and the GPU culling's tests and groups.
//! - A device-local buffer: the drawn instances the mesh draws read, and the culling's indirect
//!   commands. Culled on the CPU (or not at all) the list is copied into it; culled on the GPU,
//!   `shaders/cull.comp` compacts each draw's survivors into it and writes its command.
//!
//! Ownership: the slot's buffers are the renderer's and are replaced, never shared, when a plan
//! needs more room; its sets come from the renderer's pool and go with it.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::reflection_targets::SETS_PER_TEXTURE;
use super::{align, Renderer};
use crate::backend::vulkan::cull_pipeline::CULL_BINDINGS;
use crate::backend::vulkan::vk::resources::Buffer;
use crate::error::VkResultExt;
use crate::gpu_data::{CullGroupData, CullTest, DrawCommand, InstanceData, WorldUniforms};
use crate::plan::{FrameLayout, FramePlan, FrameSizes};
use crate::Result;

/// Where each array lies in the slot's buffers: the host-visible one as the plan lays it out,
/// then the device-local one's drawn instances and commands.
#[derive(Clone, Copy, Debug, Default)]
struct SlotLayout {
    host: FrameLayout,
    commands: u64,
    device_size: u64,
}

impl SlotLayout {
    fn new(sizes: &FrameSizes, uniform_stride: u64, alignment: u64) -> SlotLayout {
        let commands = align((sizes.instances.max(1) * 4) as u64, alignment);
        SlotLayout {
            host: sizes.layout(uniform_stride, alignment),
            commands,
            device_size: commands + (sizes.groups.max(1) * size_of::<DrawCommand>()) as u64,
        }
    }
}

pub(super) struct FrameSlot {
    host: Buffer,
    device: Buffer,
    /// The culling's commands copied back after the pass, for what the GPU drew per draw.
    readback: Buffer,
    /// How many groups the slot's last frame culled on the GPU (and copied back).
    culled_groups: std::cell::Cell<usize>,
    sizes: FrameSizes,
    layout: SlotLayout,
    /// Per mirror texture and reflection target (`reflection_targets::set_index`).
    pub(super) sets: Vec<vk::DescriptorSet>,
    /// The culling pass's.
    cull_set: vk::DescriptorSet,
}

impl FrameSlot {
    /// The device-local buffer and the offset of the culling's commands in it.
    pub(super) fn indirect(&self) -> (vk::Buffer, u64) {
        (self.device.raw, self.layout.commands)
    }

    /// The instances each draw of the slot's last frame culled on the GPU drew, by group;
    /// empty where it culled on the CPU. Valid once that frame has finished.
    pub(super) fn gpu_drawn(&self) -> Vec<u32> {
        let commands: &[DrawCommand] = bytemuck::cast_slice(
            &self.readback.read()[..self.culled_groups.get() * size_of::<DrawCommand>()],
        );
        commands.iter().map(|c| c.instance_count).collect()
    }

    pub(super) fn destroy(&mut self, ctx: &crate::backend::vulkan::vk::Context) {
        self.host.destroy(ctx);
        self.device.destroy(ctx);
        self.readback.destroy(ctx);
    }
}

impl Renderer {
    /// Makes the descriptor pool and `count` slots at their first sizes.
    pub(super) fn create_slots(&mut self, count: usize) -> Result<()> {
        let ctx = &self.ctx;
        let textures = self.textures.len();
        let graphics = (count * textures * SETS_PER_TEXTURE) as u32;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                descriptor_count: graphics,
            },
            // The ground texture and the reflection texture.
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: 2 * graphics,
            },
            // The objects and the drawn instances; the culling pass's buffers.
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 2 * graphics + count as u32 * CULL_BINDINGS,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(graphics + count as u32)
            .pool_sizes(&sizes);
        // SAFETY: valid create info; the pool is destroyed in `Drop`.
        self.descriptor_pool = unsafe {
            ctx.device
                .create_descriptor_pool(&pool_info, None)
                .named("vkCreateDescriptorPool")?
        };
        let mut layouts = vec![self.layout.set_layout; textures * SETS_PER_TEXTURE];
        layouts.push(self.cull.set_layout);
        for _ in 0..count {
            let alloc = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(self.descriptor_pool)
                .set_layouts(&layouts);
            // SAFETY: the pool has room for these sets of these layouts per slot.
            let mut sets = unsafe {
                self.ctx
                    .device
                    .allocate_descriptor_sets(&alloc)
                    .named("vkAllocateDescriptorSets")?
            };
            let cull_set = sets.pop().expect("the culling set was allocated");
            self.slots.push(FrameSlot {
                host: Buffer::null(),
                device: Buffer::null(),
                readback: Buffer::null(),
                culled_groups: std::cell::Cell::new(0),
                sizes: FrameSizes::default(),
                layout: SlotLayout::default(),
                sets,
                cull_set,
            });
            let slot = self.slots.len() - 1;
            self.grow_slot(slot, FrameSizes::INITIAL)?;
        }
        Ok(())
    }

    /// Grows slot `index` where `plan` needs more room than it holds. The caller guarantees
    /// that no pending frame uses the slot.
    pub(super) fn fit_slot(&mut self, index: usize, plan: &FramePlan) -> Result<()> {
        plan.check_instances(self.max_instances())?;
        let max = self.max_instances();
        match self.slots[index].sizes.grown(&FrameSizes::of(plan), max) {
            Some(sizes) => self.grow_slot(index, sizes),
            None => Ok(()),
        }
    }

    /// Replaces slot `index`'s buffers by ones of `sizes` and points its sets at them.
    fn grow_slot(&mut self, index: usize, sizes: FrameSizes) -> Result<()> {
        let ctx = &self.ctx;
        let alignment = ctx.properties.limits.min_storage_buffer_offset_alignment;
        let layout = SlotLayout::new(&sizes, self.uniform_stride, alignment);
        let host = Buffer::new(
            ctx,
            "frame uniforms, objects and instances",
            layout.host.size,
            vk::BufferUsageFlags::UNIFORM_BUFFER
                | vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let device = match Buffer::new(
            ctx,
            "frame drawn instances and indirect draws",
            layout.device_size,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC
                | vk::BufferUsageFlags::INDIRECT_BUFFER,
            MemoryLocation::GpuOnly,
        ) {
            Ok(device) => device,
            Err(err) => {
                let mut host = host;
                host.destroy(ctx);
                return Err(err);
            }
        };
        let readback = Buffer::new(
            ctx,
            "frame indirect draws read back",
            (sizes.groups * size_of::<DrawCommand>()) as u64,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        );
        let readback = match readback {
            Ok(readback) => readback,
            Err(err) => {
                let (mut host, mut device) = (host, device);
                host.destroy(ctx);
                device.destroy(ctx);
                return Err(err);
            }
        };
        let slot = &mut self.slots[index];
        for (kept, made) in [
            (&mut slot.host, host),
            (&mut slot.device, device),
            (&mut slot.readback, readback),
        ] {
            let mut old = std::mem::replace(kept, made);
            old.destroy(&self.ctx);
        }
        slot.sizes = sizes;
        slot.layout = layout;
        self.write_slot_sets(index);
        self.write_reflection_bindings(index);
        Ok(())
    }

    /// Points slot `index`'s sets at its buffers (and the graphics sets at their textures).
    fn write_slot_sets(&self, index: usize) {
        let slot = &self.slots[index];
        let (host, device, layout) = (slot.host.raw, slot.device.raw, &slot.layout);
        let info = |buffer: vk::Buffer, offset: u64, range: u64| {
            [vk::DescriptorBufferInfo {
                buffer,
                offset,
                range,
            }]
        };
        let world = info(host, 0, size_of::<WorldUniforms>() as u64);
        let objects = info(
            host,
            layout.host.objects,
            layout.host.candidates - layout.host.objects,
        );
        let drawn = info(device, 0, layout.commands.max(4));
        for (k, set) in slot.sets.iter().enumerate() {
            let texture = &self.textures[k / SETS_PER_TEXTURE];
            let image_info = [vk::DescriptorImageInfo {
                sampler: self.sampler,
                image_view: texture.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = |binding: u32, ty: vk::DescriptorType| {
                vk::WriteDescriptorSet::default()
                    .dst_set(*set)
                    .dst_binding(binding)
                    .descriptor_type(ty)
            };
            let storage = vk::DescriptorType::STORAGE_BUFFER;
            let writes = [
                write(0, vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC).buffer_info(&world),
                write(1, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&image_info),
                write(2, storage).buffer_info(&objects),
                write(4, storage).buffer_info(&drawn),
            ];
            // SAFETY: no pending command buffer uses this set (the callers' guarantee).
            unsafe { self.ctx.device.update_descriptor_sets(&writes, &[]) };
        }
        self.write_cull_set(index);
    }

    /// Points slot `index`'s culling set at its buffers, in `shaders/cull.comp`'s order.
    fn write_cull_set(&self, index: usize) {
        let slot = &self.slots[index];
        let (host, device, at) = (slot.host.raw, slot.device.raw, &slot.layout);
        let h = &at.host;
        // (buffer, start, end): each array to the next one's start.
        let regions = [
            (host, h.objects, h.candidates),
            (host, h.candidates, h.tests),
            (host, h.tests, h.groups),
            (host, h.groups, h.size),
            (device, 0, at.commands),
            (device, at.commands, at.device_size),
        ];
        let buffers: Vec<[vk::DescriptorBufferInfo; 1]> = regions
            .iter()
            .map(|&(buffer, start, end)| {
                [vk::DescriptorBufferInfo {
                    buffer,
                    offset: start,
                    range: end - start,
                }]
            })
            .collect();
        let writes: Vec<_> = buffers
            .iter()
            .enumerate()
            .map(|(binding, buffer)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(slot.cull_set)
                    .dst_binding(binding as u32)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(buffer)
            })
            .collect();
        // SAFETY: no pending command buffer uses this set (the callers' guarantee).
        unsafe { self.ctx.device.update_descriptor_sets(&writes, &[]) };
    }

    /// The frame's world blocks, objects, instance list and culling into the slot's mapped
    /// buffer.
    pub(super) fn write_slot(&mut self, index: usize, plan: &FramePlan) {
        let stride = self.uniform_stride as usize;
        let slot = &mut self.slots[index];
        let layout = slot.layout;
        let mapped = slot.host.mapped_mut();
        for (i, world) in plan.worlds.iter().enumerate() {
            mapped[i * stride..i * stride + size_of::<WorldUniforms>()]
                .copy_from_slice(bytemuck::bytes_of(world));
        }
        fn region<T: bytemuck::Pod>(mapped: &mut [u8], offset: u64, count: usize) -> &mut [T] {
            let start = offset as usize;
            bytemuck::cast_slice_mut(&mut mapped[start..start + count * size_of::<T>()])
        }
        let objects = region::<InstanceData>(mapped, layout.host.objects, plan.object_count());
        for (dst, src) in objects.iter_mut().zip(plan.objects_with_quads()) {
            *dst = *src;
        }
        let listed = region::<u32>(mapped, layout.host.candidates, plan.instance_count());
        for (dst, src) in listed.iter_mut().zip(plan.drawn_instances()) {
            *dst = src;
        }
        let tests = region::<CullTest>(mapped, layout.host.tests, plan.culling.tests.len());
        for (dst, src) in tests.iter_mut().zip(&plan.culling.tests) {
            *dst = src.gpu();
        }
        let groups = region::<CullGroupData>(mapped, layout.host.groups, plan.culling.groups.len());
        for (dst, src) in groups
            .iter_mut()
            .zip(plan.cull_groups(&self.meshes, &self.mesh_info))
        {
            *dst = src;
        }
    }

    /// Records what makes the slot's drawn instances ready for the frame's draws: the culling
    /// pass where the plan culls on the GPU, else a copy of the CPU's list. Outside a render
    /// pass, before the first.
    pub(super) fn record_instances(&self, cmd: vk::CommandBuffer, index: usize, plan: &FramePlan) {
        let groups = plan.culling.groups.len();
        let device = &self.ctx.device;
        let slot = &self.slots[index];
        slot.culled_groups.set(groups);
        // The previous frame of this slot read the drawn instances and commands; the fence the
        // caller waited for ordered it on the host, this orders it on the queue.
        let before = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_READ | vk::AccessFlags::INDIRECT_COMMAND_READ)
            .dst_access_mask(vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE)];
        // SAFETY: recording, outside a render pass; the buffers live as long as the slot.
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::VERTEX_SHADER | vk::PipelineStageFlags::DRAW_INDIRECT,
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &before,
                &[],
                &[],
            );
        }
        if groups > 0 {
            self.cull
                .record(&self.ctx, cmd, slot.cull_set, groups as u32);
            let copy = [vk::BufferCopy {
                src_offset: slot.layout.commands,
                dst_offset: 0,
                size: (groups * size_of::<DrawCommand>()) as u64,
            }];
            // SAFETY: the culling pass's barrier made its writes visible to transfers; the
            // host reads the copy once the frame's fence has signalled.
            unsafe { device.cmd_copy_buffer(cmd, slot.device.raw, slot.readback.raw, &copy) };
            return;
        }
        let bytes = (plan.instance_count() * 4) as u64;
        if bytes == 0 {
            return;
        }
        let copy = [vk::BufferCopy {
            src_offset: slot.layout.host.candidates,
            dst_offset: 0,
            size: bytes,
        }];
        let done = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::SHADER_READ)];
        // SAFETY: as above; both regions hold `bytes`.
        unsafe {
            device.cmd_copy_buffer(cmd, slot.host.raw, slot.device.raw, &copy);
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::VERTEX_SHADER,
                vk::DependencyFlags::empty(),
                &done,
                &[],
                &[],
            );
        }
    }
}
