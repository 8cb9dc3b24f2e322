//! The per-frame data on the GPU, as in the Vulkan renderer (`renderer::frame_slot`): one
//! buffer the queue writes each frame (the plan's world blocks, the mirrors' quads, the
//! instance list, the GPU culling's tests and groups); the scene's objects, written only when a
//! frame brings other objects; the frame's instances (the quads, then the objects as the
//! animation pass evaluates them) and the animation's constants; the drawn instances the mesh
//! draws read (copied from the list, or compacted by the culling pass) and the culling's
//! indirect commands; and the bind groups that name them with each mirror texture. A draw picks
//! its world block by dynamic offset and its instances by instance range.

use std::num::NonZeroU64;
use std::sync::Arc;

use crate::gpu_data::InstanceData;
use crate::gpu_data::{AnimateConstants, CullGroupData, CullOutputData, CullTest, DrawCommand};
use crate::gpu_data::{ObjectData, WorldUniforms};
use crate::plan::meshes::IndexRange;
use crate::plan::{FrameLayout, FramePlan, FrameSizes, MeshInfo, ViewTest, WorldBlock};
use crate::scene_objects::ResidentObjects;
use crate::Result;

use super::indirect::{IndirectBase, SLOT_BINDING_SIZE};

type Layout = FrameLayout;

/// The frame's buffers, made together and replaced together when a plan needs more room.
struct Buffers {
    frame: wgpu::Buffer,
    /// The quads, then the animated objects.
    instances: wgpu::Buffer,
    drawn: wgpu::Buffer,
    commands: wgpu::Buffer,
    /// The commands copied for the CPU after the culling pass: what each group drew.
    commands_read: wgpu::Buffer,
}

pub(super) struct FrameData {
    buffers: Buffers,
    sizes: FrameSizes,
    layout: Layout,
    /// Per mirror texture: the bind group that names no reflection target (the ground texture
    /// in its place: a texture may not be bound and drawn into in one pass), then one per
    /// reflection target.
    groups: Vec<Vec<wgpu::BindGroup>>,
    /// The culling pass's.
    cull_group: wgpu::BindGroup,
    /// The scene's objects and their order by mesh, the objects they hold (kept, so that the
    /// address is not reused) and room for how many.
    resident: Resident,
    /// The animation pass's bind group.
    animate_group: wgpu::BindGroup,
    uniform_stride: u64,
    /// Where a culled draw's first instance is, and so where each command is.
    base: IndirectBase,
    /// The bytes of the next write, kept so that a frame allocates nothing.
    staging: Vec<u8>,
    layout_of_groups: wgpu::BindGroupLayout,
    cull_layout: wgpu::BindGroupLayout,
    animate_layout: wgpu::BindGroupLayout,
    /// The mirrors' distinct textures; the first is the ground's.
    textures: Vec<wgpu::TextureView>,
    sampler: wgpu::Sampler,
    /// The texture method's reflection targets' textures, by slot, and their sampler.
    reflections: (Vec<wgpu::TextureView>, wgpu::Sampler),
}

struct Resident {
    objects: wgpu::Buffer,
    order: wgpu::Buffer,
    held: Option<Arc<ResidentObjects>>,
    capacity: usize,
}

impl Resident {
    fn new(device: &wgpu::Device, capacity: usize) -> Resident {
        let buffer = |label: &str, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (capacity.max(1) * size) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Resident {
            objects: buffer("scene objects", size_of::<ObjectData>()),
            order: buffer("scene objects by mesh", 4),
            held: None,
            capacity,
        }
    }
}

fn align(value: u64, alignment: u64) -> u64 {
    value.div_ceil(alignment.max(1)) * alignment.max(1)
}

/// The scene's matrices map to Vulkan's clip space, y down. WebGPU's points y up (wgpu draws with
/// a flipped viewport on Vulkan), so the wgpu renderer negates clip-space y: row 1 of
/// `clip_from_world`. Negation is exact and commutes with every rounding on the way to the
/// viewport, so pixels land where Vulkan's do, to the bit; depth (0..1) and w are the same in both,
/// so the oblique near plane is unchanged, and nothing else in the block is in clip space.
pub(super) fn webgpu_clip(world: &WorldUniforms) -> WorldUniforms {
    let mut flipped = *world;
    // Column-major: row 1 is element 1 of each column.
    for column in 0..4 {
        flipped.clip_from_world[4 * column + 1] = -world.clip_from_world[4 * column + 1];
    }
    flipped
}

fn binding<'a>(buffer: &'a wgpu::Buffer, offset: u64, end: u64) -> wgpu::BindingResource<'a> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer,
        offset,
        size: NonZeroU64::new(end - offset),
    })
}

fn entry(binding: u32, resource: wgpu::BindingResource<'_>) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource }
}

impl FrameData {
    pub(super) fn new(
        device: &wgpu::Device,
        [layout, cull_layout, animate_layout]: [wgpu::BindGroupLayout; 3],
        textures: Vec<wgpu::TextureView>,
        (sampler, reflection_sampler): (wgpu::Sampler, wgpu::Sampler),
        base: IndirectBase,
    ) -> FrameData {
        let limits = device.limits();
        let uniform_stride = align(
            std::mem::size_of::<WorldUniforms>() as u64,
            limits.min_uniform_buffer_offset_alignment as u64,
        );
        let sizes = FrameSizes::INITIAL;
        let layout_of = sizes.layout(
            uniform_stride,
            limits.min_storage_buffer_offset_alignment as u64,
        );
        let buffers = Self::create_buffers(device, (&sizes, base), &layout_of);
        let resident = Resident::new(device, 64);
        let cull_group =
            Self::create_cull_group(device, &cull_layout, (&buffers, &resident), &layout_of);
        let animate_group = animate_group(
            device,
            &animate_layout,
            (&resident.objects, &buffers.instances),
            (&buffers.frame, layout_of.animation),
        );
        let mut data = FrameData {
            buffers,
            sizes,
            layout: layout_of,
            groups: Vec::new(),
            cull_group,
            resident,
            animate_group,
            uniform_stride,
            base,
            staging: Vec::new(),
            layout_of_groups: layout,
            cull_layout,
            animate_layout,
            textures,
            sampler,
            reflections: (Vec::new(), reflection_sampler),
        };
        data.groups = data.create_groups(device);
        data
    }

    /// Buffers of `sizes`, and the groups naming them.
    fn grow(&mut self, device: &wgpu::Device, sizes: FrameSizes) {
        let alignment = device.limits().min_storage_buffer_offset_alignment as u64;
        self.layout = sizes.layout(self.uniform_stride, alignment);
        self.sizes = sizes;
        self.buffers = Self::create_buffers(device, (&sizes, self.base), &self.layout);
        self.groups = self.create_groups(device);
        self.write_compute_groups(device);
    }

    /// The compute passes' groups, for the buffers as they are now.
    fn write_compute_groups(&mut self, device: &wgpu::Device) {
        self.animate_group = animate_group(
            device,
            &self.animate_layout,
            (&self.resident.objects, &self.buffers.instances),
            (&self.buffers.frame, self.layout.animation),
        );
        let buffers = (&self.buffers, &self.resident);
        self.cull_group = Self::create_cull_group(device, &self.cull_layout, buffers, &self.layout);
    }

    /// Writes `objects` where the buffer holds others, growing it first where they do not fit.
    fn write_resident(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        objects: &Arc<ResidentObjects>,
    ) {
        if self
            .resident
            .held
            .as_ref()
            .is_some_and(|h| Arc::ptr_eq(h, objects))
        {
            return;
        }
        let needed = objects.data.len();
        if needed > self.resident.capacity {
            self.resident = Resident::new(device, needed.next_power_of_two());
            self.write_compute_groups(device);
        }
        if needed > 0 {
            let r = &self.resident;
            queue.write_buffer(&r.objects, 0, bytemuck::cast_slice(&objects.data));
            queue.write_buffer(&r.order, 0, bytemuck::cast_slice(&objects.by_mesh));
        }
        self.resident.held = Some(objects.clone());
    }

    fn create_buffers(
        device: &wgpu::Device,
        (sizes, base): (&FrameSizes, IndirectBase),
        layout: &Layout,
    ) -> Buffers {
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        Buffers {
            frame: buffer(
                "frame worlds, quads and instance lists",
                layout.size,
                U::UNIFORM | U::STORAGE | U::COPY_DST | U::COPY_SRC,
            ),
            instances: buffer(
                "frame instances",
                (sizes.objects.max(1) * size_of::<InstanceData>()) as u64,
                U::STORAGE | U::COPY_DST | U::COPY_SRC,
            ),
            drawn: buffer(
                "frame drawn instances",
                (sizes.instances.max(1) * 4) as u64,
                U::STORAGE | U::COPY_DST,
            ),
            // Read as uniforms too, by the draws that find their start there.
            commands: buffer(
                "frame indirect draws",
                base.buffer_size(sizes.outputs),
                U::STORAGE | U::INDIRECT | U::UNIFORM | U::COPY_SRC,
            ),
            commands_read: buffer(
                "frame indirect draws read back",
                base.buffer_size(sizes.outputs),
                U::COPY_DST | U::MAP_READ,
            ),
        }
    }

    fn create_cull_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        (buffers, resident): (&Buffers, &Resident),
        at: &Layout,
    ) -> wgpu::BindGroup {
        let frame = &buffers.frame;
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("culling"),
            layout,
            entries: &[
                entry(0, buffers.instances.as_entire_binding()),
                entry(1, binding(frame, at.candidates, at.tests)),
                entry(2, binding(frame, at.tests, at.groups)),
                entry(3, binding(frame, at.groups, at.outputs)),
                entry(4, buffers.drawn.as_entire_binding()),
                entry(5, buffers.commands.as_entire_binding()),
                entry(6, resident.order.as_entire_binding()),
                entry(7, binding(frame, at.outputs, at.size)),
            ],
        })
    }

    fn create_groups(&self, device: &wgpu::Device) -> Vec<Vec<wgpu::BindGroup>> {
        let frame = &self.buffers.frame;
        let world_size = std::mem::size_of::<WorldUniforms>() as u64;
        let group = |texture: &wgpu::TextureView, reflection_view: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame"),
                layout: &self.layout_of_groups,
                entries: &[
                    entry(0, binding(frame, 0, world_size)),
                    entry(1, wgpu::BindingResource::TextureView(texture)),
                    entry(2, self.buffers.instances.as_entire_binding()),
                    entry(3, wgpu::BindingResource::Sampler(&self.sampler)),
                    entry(4, wgpu::BindingResource::TextureView(reflection_view)),
                    entry(5, wgpu::BindingResource::Sampler(&self.reflections.1)),
                    entry(6, self.buffers.drawn.as_entire_binding()),
                    entry(7, binding(&self.buffers.commands, 0, SLOT_BINDING_SIZE)),
                ],
            })
        };
        self.textures
            .iter()
            .map(|texture| {
                let targets = self.reflections.0.iter().map(|view| group(texture, view));
                std::iter::once(group(texture, texture))
                    .chain(targets)
                    .collect()
            })
            .collect()
    }

    /// Writes the plan's world blocks (y flipped for WebGPU), objects, instance list and
    /// culling, growing the buffers first if the frame needs more room than they hold. The
    /// queue orders the write before the next submission and after the previous one, so one
    /// buffer serves every frame.
    pub(super) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        plan: &FramePlan,
        (ranges, meshes): (&[IndexRange], &[MeshInfo]),
    ) -> Result<()> {
        let max_instances =
            FramePlan::instances_within(device.limits().max_storage_buffer_binding_size);
        plan.check_instances(max_instances)?;
        if let Some(sizes) = self.sizes.grown(&FrameSizes::of(plan), max_instances) {
            self.grow(device, sizes);
        }
        self.write_resident(device, queue, &plan.objects);
        let objects = plan.objects.data.len() as u32;
        let constants = plan.animation.constants(plan.mirrors, objects);
        let at = self.layout;
        queue.write_buffer(
            &self.buffers.frame,
            at.animation,
            bytemuck::bytes_of(&constants),
        );
        let stride = self.uniform_stride as usize;
        let staging = &mut self.staging;
        staging.clear();
        staging.resize(plan.worlds.len() * stride, 0);
        for (i, world) in plan.worlds.iter().enumerate() {
            let world = webgpu_clip(world);
            staging[i * stride..i * stride + std::mem::size_of::<WorldUniforms>()]
                .copy_from_slice(bytemuck::bytes_of(&world));
        }
        queue.write_buffer(&self.buffers.frame, 0, staging);
        // Each array where the layout places it; the queue copies the bytes at once.
        let frame = &self.buffers.frame;
        let mut put = |offset: u64, bytes: &mut dyn Iterator<Item = &[u8]>| {
            staging.clear();
            bytes.for_each(|b| staging.extend_from_slice(b));
            if !staging.is_empty() {
                queue.write_buffer(frame, offset, staging);
            }
        };
        let quads: &[u8] = bytemuck::cast_slice(&plan.mirror_quads);
        if !quads.is_empty() {
            queue.write_buffer(&self.buffers.instances, 0, quads);
        }
        let listed: Vec<u32> = plan.drawn_instances().collect();
        put(
            at.candidates,
            &mut std::iter::once(bytemuck::cast_slice(&listed)),
        );
        let tests: Vec<CullTest> = plan.culling.tests.iter().map(ViewTest::gpu).collect();
        put(at.tests, &mut std::iter::once(bytemuck::cast_slice(&tests)));
        let groups: Vec<CullGroupData> = plan.cull_groups(meshes).collect();
        put(
            at.groups,
            &mut std::iter::once(bytemuck::cast_slice(&groups)),
        );
        let outputs: Vec<CullOutputData> = plan.cull_outputs(ranges, meshes).collect();
        put(
            at.outputs,
            &mut std::iter::once(bytemuck::cast_slice(&outputs)),
        );
        Ok(())
    }

    /// Records what makes the drawn instances ready for the frame's draws where the CPU listed
    /// them (culled or not): a copy of the list. The GPU's culling writes them itself.
    pub(super) fn copy_listed(&self, encoder: &mut wgpu::CommandEncoder, plan: &FramePlan) {
        let bytes = (plan.instance_count() * 4) as u64;
        if plan.culling.groups.is_empty() && bytes > 0 {
            let (frame, drawn) = (&self.buffers.frame, &self.buffers.drawn);
            encoder.copy_buffer_to_buffer(frame, self.layout.candidates, drawn, 0, bytes);
        }
    }

    /// The first `count` instances of the last frame (the quads, then the objects as its
    /// animation evaluated them), read back once it has finished: what its draws read.
    pub(super) fn read_instances(
        &self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        count: usize,
    ) -> Result<Vec<InstanceData>> {
        let bytes = (count * size_of::<InstanceData>()) as u64;
        if bytes == 0 {
            return Ok(Vec::new());
        }
        let read = super::readback::readback_buffer(device, "instances read back", bytes);
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.buffers.instances, 0, &read, 0, bytes);
        let submission = queue.submit([encoder.finish()]);
        let row = bytes as u32;
        let data = super::readback::read_rows(device, &read, (row, 1), Some(submission))?;
        Ok(bytemuck::pod_collect_to_vec(&data))
    }

    /// The animation pass's bind group.
    pub(super) fn animate_group(&self) -> &wgpu::BindGroup {
        &self.animate_group
    }

    /// The culling pass's bind group.
    pub(super) fn cull_group(&self) -> &wgpu::BindGroup {
        &self.cull_group
    }

    /// The culling's indirect commands, by output.
    pub(super) fn commands(&self) -> &wgpu::Buffer {
        &self.buffers.commands
    }

    /// Where output `output`'s command is, in [`FrameData::commands`].
    pub(super) fn command_offset(&self, output: u32) -> u64 {
        self.base.command_offset(output as usize)
    }

    /// The dynamic offset of a draw's command slot ([`IndirectBase::draw_offset`]).
    pub(super) fn slot_offset(&self, culled: Option<u32>) -> u32 {
        self.base.draw_offset(culled)
    }

    /// Records the copy of the first `outputs` commands for [`FrameData::read_drawn`].
    pub(super) fn copy_commands_out(&self, encoder: &mut wgpu::CommandEncoder, outputs: usize) {
        let bytes = self.base.command_offset(outputs);
        let b = &self.buffers;
        encoder.copy_buffer_to_buffer(&b.commands, 0, &b.commands_read, 0, bytes);
    }

    /// What each of the last frame's `outputs` culled on the GPU drew, once the frame has
    /// finished (the device is polled until it has, as for the frame's image).
    pub(super) fn read_drawn(&self, device: &wgpu::Device, outputs: usize) -> Result<Vec<u32>> {
        let row = self.base.command_offset(outputs) as u32;
        let bytes =
            super::readback::read_rows(device, &self.buffers.commands_read, (row, 1), None)?;
        let command = |output: usize| {
            let at = self.base.command_offset(output) as usize;
            bytemuck::pod_read_unaligned::<DrawCommand>(&bytes[at..at + size_of::<DrawCommand>()])
        };
        Ok((0..outputs).map(|o| command(o).instance_count).collect())
    }

    /// Names `views` as the reflection targets' textures, by slot, in the bind groups.
    pub(super) fn set_reflections(&mut self, device: &wgpu::Device, views: Vec<wgpu::TextureView>) {
        self.reflections.0 = views;
        self.groups = self.create_groups(device);
    }

    /// The bind group of mirror texture `texture` sampling reflection target `reflection`
    /// (`None`: none, the ground texture in its place).
    pub(super) fn group(&self, texture: u32, reflection: Option<u32>) -> Result<&wgpu::BindGroup> {
        let index = reflection.map_or(0, |slot| slot as usize + 1);
        self.groups[texture as usize].get(index).ok_or_else(|| {
            super::wgpu_error(
                "recording a frame",
                format!("reflection target {index} is not among the renderer's"),
            )
        })
    }

    /// How many mirror textures the renderer has.
    pub(super) fn textures(&self) -> usize {
        self.textures.len()
    }

    /// The dynamic offset of `world`'s block.
    pub(super) fn world_offset(&self, world: WorldBlock) -> u32 {
        (world.index() as u64 * self.uniform_stride) as u32
    }
}

/// The animation pass's bind group: the objects, the instances and the constants (in the
/// frame's buffer at `at`).
fn animate_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    (objects, instances): (&wgpu::Buffer, &wgpu::Buffer),
    (frame, at): (&wgpu::Buffer, u64),
) -> wgpu::BindGroup {
    let constants = size_of::<AnimateConstants>() as u64;
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("animation"),
        layout,
        entries: &[
            entry(0, objects.as_entire_binding()),
            entry(1, instances.as_entire_binding()),
            entry(2, binding(frame, at, at + constants)),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat4, Vec4};

    #[test]
    fn the_flip_negates_clip_y_and_nothing_else() {
        let m = Mat4::perspective_rh(1.0, 1.6, 0.1, 100.0)
            * Mat4::from_rotation_x(0.3)
            * Mat4::from_translation(glam::Vec3::new(0.5, -1.0, 2.0));
        let world = WorldUniforms {
            clip_from_world: m.to_cols_array(),
            world_transform: Mat4::IDENTITY.to_cols_array(),
            light_position: [1.0, 2.0, 3.0, 1.0],
            light_emitted: 0.5,
            light_ambient: 0.25,
            mirror_alpha: 0.75,
            fresnel: 0,
            clip_plane: [0.0, 1.0, 0.0, 1.0],
            target_size: [0.0; 4],
            lobe_angle: 0.1,
            projection_y: 1.5,
            writes_blur: 1,
            gloss_unused: 0.0,
            background: [0.0; 4],
            blur_plane: [0.0, 0.0, 0.0, 1.0],
        };
        let flipped = webgpu_clip(&world);
        let p = Vec4::new(0.3, -0.7, -5.0, 1.0);
        let (a, b) = (m * p, Mat4::from_cols_array(&flipped.clip_from_world) * p);
        assert_eq!((b.x, b.y, b.z, b.w), (a.x, -a.y, a.z, a.w));
        assert_eq!(
            WorldUniforms {
                clip_from_world: world.clip_from_world,
                ..flipped
            },
            world
        );
    }
}
