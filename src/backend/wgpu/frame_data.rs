//! The per-frame data on the GPU: the plan's world blocks and the frame's instance array in
//! one buffer, and the bind groups that name them with each mirror texture. As in the Vulkan
//! renderer, a draw picks its world block by dynamic offset and its instances by instance range.

use std::num::NonZeroU64;

use crate::gpu_data::{InstanceData, WorldUniforms};
use crate::plan::{FramePlan, WorldBlock};
use crate::Result;

/// Instances the buffer holds before it first grows.
const INITIAL_INSTANCES: usize = 64;
/// World blocks the buffer holds before it first grows.
const INITIAL_WORLDS: usize = 4;

pub(super) struct FrameData {
    /// `worlds` world blocks `uniform_stride` apart, then the instances from
    /// `instances_offset`.
    buffer: wgpu::Buffer,
    /// Instances the buffer holds.
    capacity: usize,
    worlds: usize,
    /// Per mirror texture: the bind group that names no reflection target (the ground texture
    /// in its place: a texture may not be bound and drawn into in one pass), then one per
    /// reflection target.
    groups: Vec<Vec<wgpu::BindGroup>>,
    uniform_stride: u64,
    instances_offset: u64,
    /// The bytes of the next write, kept so that a frame allocates nothing.
    staging: Vec<u8>,
    layout: wgpu::BindGroupLayout,
    /// The mirrors' distinct textures; the first is the ground's.
    textures: Vec<wgpu::TextureView>,
    sampler: wgpu::Sampler,
    /// The texture method's reflection targets' textures, by slot, and their sampler.
    reflections: (Vec<wgpu::TextureView>, wgpu::Sampler),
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

impl FrameData {
    pub(super) fn new(
        device: &wgpu::Device,
        layout: wgpu::BindGroupLayout,
        textures: Vec<wgpu::TextureView>,
        sampler: wgpu::Sampler,
        reflection_sampler: wgpu::Sampler,
    ) -> FrameData {
        let limits = device.limits();
        let uniform_stride = align(
            std::mem::size_of::<WorldUniforms>() as u64,
            limits.min_uniform_buffer_offset_alignment as u64,
        );
        let mut data = FrameData {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: 16,
                usage: wgpu::BufferUsages::UNIFORM,
                mapped_at_creation: false,
            }),
            capacity: 0,
            worlds: 0,
            groups: Vec::new(),
            uniform_stride,
            instances_offset: 0,
            staging: Vec::new(),
            layout,
            textures,
            sampler,
            reflections: (Vec::new(), reflection_sampler),
        };
        data.grow(device, INITIAL_WORLDS, INITIAL_INSTANCES);
        data
    }

    /// A buffer for `worlds` world blocks and `capacity` instances, and the groups naming it.
    fn grow(&mut self, device: &wgpu::Device, worlds: usize, capacity: usize) {
        let instances_offset = align(
            worlds as u64 * self.uniform_stride,
            device.limits().min_storage_buffer_offset_alignment as u64,
        );
        let (buffer, groups) = Self::create(
            device,
            &self.layout,
            (&self.textures, &self.sampler),
            (&self.reflections.0, &self.reflections.1),
            instances_offset,
            capacity,
        );
        self.buffer = buffer;
        self.groups = groups;
        self.capacity = capacity;
        self.worlds = worlds;
        self.instances_offset = instances_offset;
    }

    fn create(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        (textures, sampler): (&[wgpu::TextureView], &wgpu::Sampler),
        reflection: (&[wgpu::TextureView], &wgpu::Sampler),
        instances_offset: u64,
        capacity: usize,
    ) -> (wgpu::Buffer, Vec<Vec<wgpu::BindGroup>>) {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame worlds and instances"),
            size: instances_offset + (capacity * std::mem::size_of::<InstanceData>()) as u64,
            usage: wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = |texture: &wgpu::TextureView, reflection_view: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &buffer,
                            offset: 0,
                            size: NonZeroU64::new(std::mem::size_of::<WorldUniforms>() as u64),
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(texture),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        // The rest of the buffer: the shader's array is as long as the capacity.
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &buffer,
                            offset: instances_offset,
                            size: None,
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::Sampler(sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::TextureView(reflection_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wgpu::BindingResource::Sampler(reflection.1),
                    },
                ],
            })
        };
        let groups = textures
            .iter()
            .map(|texture| {
                let targets = reflection.0.iter().map(|view| group(texture, view));
                std::iter::once(group(texture, texture))
                    .chain(targets)
                    .collect()
            })
            .collect();
        (buffer, groups)
    }

    /// Writes the plan's world blocks (y flipped for WebGPU) and the frame's instances, growing
    /// the buffer first if the frame has more instances than it holds. The queue orders the write
    /// before the next submission and after the previous one, so one buffer serves every frame.
    pub(super) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        plan: &FramePlan,
    ) -> Result<()> {
        let needed = plan.instance_count();
        let max_instances =
            FramePlan::instances_within(device.limits().max_storage_buffer_binding_size);
        if let Some((worlds, capacity)) =
            plan.grown_sizes((self.worlds, self.capacity), max_instances)?
        {
            self.grow(device, worlds, capacity);
        }
        let stride = self.uniform_stride as usize;
        let offset = self.instances_offset as usize;
        let instance_size = std::mem::size_of::<InstanceData>();
        self.staging.clear();
        self.staging.resize(offset + needed * instance_size, 0);
        for (i, world) in plan.worlds.iter().enumerate() {
            let world = webgpu_clip(world);
            self.staging[i * stride..i * stride + std::mem::size_of::<WorldUniforms>()]
                .copy_from_slice(bytemuck::bytes_of(&world));
        }
        // Byte-wise: a Vec<u8> promises no alignment for a cast.
        for (i, instance) in plan.instances().enumerate() {
            let at = offset + i * instance_size;
            self.staging[at..at + instance_size].copy_from_slice(bytemuck::bytes_of(instance));
        }
        queue.write_buffer(&self.buffer, 0, &self.staging);
        Ok(())
    }

    /// Names `views` as the reflection targets' textures, by slot, in the bind groups.
    pub(super) fn set_reflections(&mut self, device: &wgpu::Device, views: Vec<wgpu::TextureView>) {
        self.reflections.0 = views;
        self.grow(device, self.worlds, self.capacity);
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
