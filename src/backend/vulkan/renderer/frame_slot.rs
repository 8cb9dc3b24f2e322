//! A frame-in-flight slot: the buffers one frame writes and the descriptor sets that name them.
//!
//! - A host-visible buffer the CPU writes each frame: the world blocks (dynamic offsets), the
//!   mirrors' quads, the instance list (what each mesh draw's instance draws, as the CPU lists
//!   it), and the GPU culling's tests, groups and outputs.
//! - The scene's objects, device-local, uploaded only when a frame brings other objects
//!   (`resident_objects`).
//! - A device-local buffer of the frame's instances: the quads copied from the host, then every
//!   object as `shaders/animate.comp` evaluates it from the scene's objects, the eye and the
//!   time.
//! - A device-local buffer: the drawn instances the mesh draws read, and the culling's indirect
//!   commands. Culled on the CPU (or not at all) the list is copied into it; culled on the GPU,
//!   `shaders/cull.comp` compacts each draw's survivors into it and writes its command.
//!
//! Ownership: the slot's buffers are the renderer's and are replaced, never shared, when a plan
//! needs more room; its sets come from the renderer's pool and go with it.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::reflection_targets::SETS_PER_TEXTURE;
use super::resident_objects::ResidentCopy;
use super::{align, Renderer};
use crate::backend::vulkan::compute_pipeline::{ANIMATE, CULL};
use crate::backend::vulkan::vk::resources::Buffer;
use crate::backend::vulkan::vk::Context;
use crate::error::VkResultExt;
use crate::gpu_data::InstanceData;
use crate::gpu_data::{AnimateConstants, CullGroupData, CullOutputData, CullTest, DrawCommand};
use crate::gpu_data::{WorldUniforms, ANIMATE_GROUP};
use crate::plan::{FrameLayout, FramePlan, FrameSizes};
use crate::Result;

/// Where each array lies in the slot's buffers: the host-visible one as the plan lays it out,
/// the instances' size, then the device-local one's drawn instances and commands.
#[derive(Clone, Copy, Debug, Default)]
struct SlotLayout {
    host: FrameLayout,
    instances_size: u64,
    commands: u64,
    device_size: u64,
}

impl SlotLayout {
    fn new(sizes: &FrameSizes, uniform_stride: u64, alignment: u64) -> SlotLayout {
        let commands = align((sizes.instances.max(1) * 4) as u64, alignment);
        SlotLayout {
            host: sizes.layout(uniform_stride, alignment),
            instances_size: (sizes.objects.max(1) * size_of::<InstanceData>()) as u64,
            commands,
            device_size: commands + (sizes.outputs.max(1) * size_of::<DrawCommand>()) as u64,
        }
    }
}

/// Buffers of `specs` (name, size, usage, memory), all or none: on an error the ones made are
/// destroyed.
fn make_buffers<const N: usize>(
    ctx: &Context,
    specs: [(&str, u64, vk::BufferUsageFlags, MemoryLocation); N],
) -> Result<[Buffer; N]> {
    let mut made: Vec<Buffer> = Vec::with_capacity(N);
    for (name, size, usage, location) in specs {
        match Buffer::new(ctx, name, size, usage, location) {
            Ok(buffer) => made.push(buffer),
            Err(err) => {
                for mut buffer in made {
                    buffer.destroy(ctx);
                }
                return Err(err);
            }
        }
    }
    Ok(made.try_into().ok().expect("one buffer per spec"))
}

pub(super) struct FrameSlot {
    host: Buffer,
    /// The frame's instances: the quads, then the animated objects.
    instances: Buffer,
    /// The scene's objects the animation reads.
    resident: ResidentCopy,
    device: Buffer,
    /// The culling's commands copied back after the pass, for what the GPU drew per draw.
    readback: Buffer,
    /// How many outputs (indirect draws) the slot's last frame culled on the GPU (and copied
    /// back).
    culled_outputs: std::cell::Cell<usize>,
    sizes: FrameSizes,
    layout: SlotLayout,
    /// Per mirror texture and reflection target (`reflection_targets::set_index`).
    pub(super) sets: Vec<vk::DescriptorSet>,
    /// The culling pass's.
    cull_set: vk::DescriptorSet,
    /// The animation pass's.
    animate_set: vk::DescriptorSet,
}

impl FrameSlot {
    /// The device-local buffer and the offset of the culling's commands in it.
    pub(super) fn indirect(&self) -> (vk::Buffer, u64) {
        (self.device.raw, self.layout.commands)
    }

    /// The indirect draws the slot's last frame culled on the GPU drew, by output; empty where
    /// it culled on the CPU. Valid once that frame has finished.
    pub(super) fn gpu_commands(&self) -> Vec<DrawCommand> {
        let bytes = &self.readback.read()[..self.culled_outputs.get() * size_of::<DrawCommand>()];
        bytemuck::pod_collect_to_vec(bytes)
    }

    /// The frame's instances (`Renderer::read_instances` reads them back).
    pub(super) fn instances(&self) -> &Buffer {
        &self.instances
    }

    pub(super) fn destroy(&mut self, ctx: &Context) {
        self.host.destroy(ctx);
        self.instances.destroy(ctx);
        self.resident.destroy(ctx);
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
            // The instances and the drawn instances; the compute passes' buffers.
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 2 * graphics + count as u32 * (CULL.bindings + ANIMATE.bindings),
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(graphics + 2 * count as u32)
            .pool_sizes(&sizes);
        // SAFETY: valid create info; the pool is destroyed in `Drop`.
        self.descriptor_pool = unsafe {
            ctx.device
                .create_descriptor_pool(&pool_info, None)
                .named("vkCreateDescriptorPool")?
        };
        let mut layouts = vec![self.layout.set_layout; textures * SETS_PER_TEXTURE];
        layouts.push(self.cull.set_layout);
        layouts.push(self.animate.set_layout);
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
            let animate_set = sets.pop().expect("the animation set was allocated");
            let cull_set = sets.pop().expect("the culling set was allocated");
            self.slots.push(FrameSlot {
                host: Buffer::null(),
                instances: Buffer::null(),
                resident: ResidentCopy::null(),
                device: Buffer::null(),
                readback: Buffer::null(),
                culled_outputs: std::cell::Cell::new(0),
                sizes: FrameSizes::default(),
                layout: SlotLayout::default(),
                sets,
                cull_set,
                animate_set,
            });
            let slot = self.slots.len() - 1;
            self.slots[slot].resident.fit(&self.ctx, 0)?;
            self.grow_slot(slot, FrameSizes::INITIAL)?;
        }
        Ok(())
    }

    /// Grows slot `index` where `plan` needs more room than it holds. The caller guarantees
    /// that no pending frame uses the slot.
    pub(super) fn fit_slot(&mut self, index: usize, plan: &FramePlan) -> Result<()> {
        plan.check_instances(self.max_instances())?;
        let max = self.max_instances();
        if self.slots[index]
            .resident
            .fit(&self.ctx, plan.objects.data.len())?
        {
            self.write_animate_set(index);
            self.write_cull_set(index);
        }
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
        use vk::BufferUsageFlags as U;
        let [host, instances, device, readback] = make_buffers(
            ctx,
            [
                (
                    "frame uniforms, quads and instance lists",
                    layout.host.size,
                    U::UNIFORM_BUFFER | U::STORAGE_BUFFER | U::TRANSFER_SRC,
                    MemoryLocation::CpuToGpu,
                ),
                (
                    "frame instances",
                    layout.instances_size,
                    // The source of `Renderer::read_instances`.
                    U::STORAGE_BUFFER | U::TRANSFER_DST | U::TRANSFER_SRC,
                    MemoryLocation::GpuOnly,
                ),
                (
                    "frame drawn instances and indirect draws",
                    layout.device_size,
                    U::STORAGE_BUFFER | U::TRANSFER_DST | U::TRANSFER_SRC | U::INDIRECT_BUFFER,
                    MemoryLocation::GpuOnly,
                ),
                (
                    "frame indirect draws read back",
                    (sizes.outputs * size_of::<DrawCommand>()) as u64,
                    U::TRANSFER_DST,
                    MemoryLocation::GpuToCpu,
                ),
            ],
        )?;
        let slot = &mut self.slots[index];
        for (kept, made) in [
            (&mut slot.host, host),
            (&mut slot.instances, instances),
            (&mut slot.device, device),
            (&mut slot.readback, readback),
        ] {
            let mut old = std::mem::replace(kept, made);
            old.destroy(&self.ctx);
        }
        slot.sizes = sizes;
        slot.layout = layout;
        self.write_slot_sets(index);
        self.write_animate_set(index);
        self.write_reflection_bindings(index);
        Ok(())
    }

    /// Points slot `index`'s sets at its buffers (and the graphics sets at their textures).
    fn write_slot_sets(&self, index: usize) {
        self.stale();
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
        let objects = info(slot.instances.raw, 0, layout.instances_size);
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
        self.stale();
        let slot = &self.slots[index];
        let (host, device, at) = (slot.host.raw, slot.device.raw, &slot.layout);
        let h = &at.host;
        let order = slot.resident.order_range();
        // (buffer, start, end): each array to the next one's start.
        let regions = [
            (slot.instances.raw, 0, at.instances_size),
            (host, h.candidates, h.tests),
            (host, h.tests, h.groups),
            (host, h.groups, h.outputs),
            (device, 0, at.commands),
            (device, at.commands, at.device_size),
            (slot.resident.buffer.raw, order.0, order.0 + order.1),
            (host, h.outputs, h.size),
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

    /// Points slot `index`'s animation set at its objects, instances and constants.
    fn write_animate_set(&self, index: usize) {
        self.stale();
        let slot = &self.slots[index];
        let buffers = [
            [vk::DescriptorBufferInfo {
                buffer: slot.resident.buffer.raw,
                offset: 0,
                range: slot.resident.objects_size(),
            }],
            [vk::DescriptorBufferInfo {
                buffer: slot.instances.raw,
                offset: 0,
                range: slot.layout.instances_size,
            }],
            [vk::DescriptorBufferInfo {
                buffer: slot.host.raw,
                offset: slot.layout.host.animation,
                range: size_of::<AnimateConstants>() as u64,
            }],
        ];
        let write = |binding: usize| {
            vk::WriteDescriptorSet::default()
                .dst_set(slot.animate_set)
                .dst_binding(binding as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&buffers[binding])
        };
        let writes = [write(0), write(1), write(2)];
        // SAFETY: no pending command buffer uses this set (the callers' guarantee).
        unsafe { self.ctx.device.update_descriptor_sets(&writes, &[]) };
    }

    /// The frame's world blocks, quads, instance list and culling into the slot's mapped
    /// buffer, and the scene's objects into its staging buffer where they changed.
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
        let objects = plan.objects.data.len() as u32;
        region::<AnimateConstants>(mapped, layout.host.animation, 1)[0] =
            plan.animation.constants(plan.mirrors, objects);
        let quads = region::<InstanceData>(mapped, layout.host.quads, plan.mirror_quads.len());
        quads.copy_from_slice(&plan.mirror_quads);
        let listed = region::<u32>(mapped, layout.host.candidates, plan.instance_count());
        for (dst, src) in listed.iter_mut().zip(plan.drawn_instances()) {
            *dst = src;
        }
        let tests = region::<CullTest>(mapped, layout.host.tests, plan.culling.tests.len());
        for (dst, src) in tests.iter_mut().zip(&plan.culling.tests) {
            *dst = src.gpu();
        }
        let groups = region::<CullGroupData>(mapped, layout.host.groups, plan.culling.groups.len());
        for (dst, src) in groups.iter_mut().zip(plan.cull_groups(&self.mesh_info)) {
            *dst = src;
        }
        let outputs = plan.culling.outputs.len();
        let outputs = region::<CullOutputData>(mapped, layout.host.outputs, outputs);
        for (dst, src) in outputs
            .iter_mut()
            .zip(plan.cull_outputs(&self.meshes, &self.mesh_info))
        {
            *dst = src;
        }
        if self.slots[index].resident.stage(&plan.objects) {
            self.stale();
        }
    }

    /// Records the slot's instances for the frame: the scene's objects where they changed, the
    /// quads, and the animation of every object.
    fn record_animation(&self, cmd: vk::CommandBuffer, slot: &FrameSlot, plan: &FramePlan) {
        let device = &self.ctx.device;
        // The previous frame of this slot read the instances, drawn instances and commands, and
        // its animation the objects; the fence the caller waited for ordered it on the host,
        // this orders it on the queue.
        let before = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_READ | vk::AccessFlags::INDIRECT_COMMAND_READ)
            .dst_access_mask(vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE)];
        // The objects and quads copied, for the animation and the ground's vertex shader.
        let copied = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE)];
        let quads = [vk::BufferCopy {
            src_offset: slot.layout.host.quads,
            dst_offset: 0,
            size: (plan.mirror_quads.len() * size_of::<InstanceData>()) as u64,
        }];
        // SAFETY: recording, outside a render pass; the buffers live as long as the slot and
        // hold the regions copied (`fit_slot` made room for the plan).
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::VERTEX_SHADER
                    | vk::PipelineStageFlags::DRAW_INDIRECT
                    | vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &before,
                &[],
                &[],
            );
            if slot.resident.record_upload(&self.ctx, cmd) {
                // A later frame must not copy the objects again.
                self.stale();
            }
            if quads[0].size > 0 {
                device.cmd_copy_buffer(cmd, slot.host.raw, slot.instances.raw, &quads);
            }
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::VERTEX_SHADER,
                vk::DependencyFlags::empty(),
                &copied,
                &[],
                &[],
            );
        }
        let count = plan.objects.data.len() as u32;
        if count > 0 {
            self.animate.record(
                &self.ctx,
                cmd,
                slot.animate_set,
                count.div_ceil(ANIMATE_GROUP),
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::VERTEX_SHADER,
                    vk::AccessFlags::SHADER_READ,
                ),
            );
        }
    }

    /// Records what makes the slot's instances and drawn instances ready for the frame's draws:
    /// the scene's objects where they changed, the quads, the animation, then the culling pass
    /// where the plan culls on the GPU, else a copy of the CPU's list. Outside a render pass,
    /// before the first.
    pub(super) fn record_instances(&self, cmd: vk::CommandBuffer, index: usize, plan: &FramePlan) {
        let groups = plan.culling.groups.len();
        let outputs = plan.culling.outputs.len();
        let device = &self.ctx.device;
        let slot = &self.slots[index];
        slot.culled_outputs.set(outputs);
        self.record_animation(cmd, slot, plan);
        if groups > 0 {
            self.cull.record(
                &self.ctx,
                cmd,
                slot.cull_set,
                groups as u32,
                (
                    vk::PipelineStageFlags::DRAW_INDIRECT
                        | vk::PipelineStageFlags::VERTEX_SHADER
                        | vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::INDIRECT_COMMAND_READ
                        | vk::AccessFlags::SHADER_READ
                        | vk::AccessFlags::TRANSFER_READ,
                ),
            );
            let copy = [vk::BufferCopy {
                src_offset: slot.layout.commands,
                dst_offset: 0,
                size: (outputs * size_of::<DrawCommand>()) as u64,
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
