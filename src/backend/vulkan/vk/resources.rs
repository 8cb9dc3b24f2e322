//! Buffers and images with their memory from gpu-allocator. Each is destroyed explicitly with
//! `destroy(&Context)` by its owner (Vulkan objects need the device to be destroyed, and the
//! owner knows when the GPU is done with them).

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::Context;
use crate::error::VkResultExt;
use crate::{Error, Result};

pub struct Buffer {
    pub raw: vk::Buffer,
    pub size: vk::DeviceSize,
    allocation: Option<Allocation>,
}

impl Buffer {
    /// No buffer: a placeholder for an owner under construction; `destroy` ignores it.
    pub fn null() -> Buffer {
        Buffer {
            raw: vk::Buffer::null(),
            size: 0,
            allocation: None,
        }
    }

    pub fn new(
        ctx: &Context,
        name: &str,
        size: vk::DeviceSize,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        ctx.before_allocation(name)?;
        // SAFETY: valid create info; destroyed in `destroy`.
        let raw = unsafe {
            ctx.device
                .create_buffer(&info, None)
                .named("vkCreateBuffer")?
        };
        // SAFETY: `raw` is a live buffer.
        let requirements = unsafe { ctx.device.get_buffer_memory_requirements(raw) };
        let allocation = ctx.with_allocator(|a| {
            a.allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
        });
        let allocation = match allocation {
            Ok(allocation) => allocation,
            Err(err) => {
                // SAFETY: unused buffer.
                unsafe { ctx.device.destroy_buffer(raw, None) };
                return Err(err.into());
            }
        };
        let mut buffer = Buffer {
            raw,
            size,
            allocation: Some(allocation),
        };
        let alloc = buffer.allocation.as_ref().unwrap();
        // SAFETY: memory from the allocator for this buffer's requirements.
        if let Err(err) = unsafe {
            ctx.device
                .bind_buffer_memory(raw, alloc.memory(), alloc.offset())
        } {
            buffer.destroy(ctx);
            return Err(Error::Vulkan {
                call: "vkBindBufferMemory",
                result: err,
            });
        }
        Ok(buffer)
    }

    /// A host-visible buffer filled with `bytes`.
    pub fn with_data(
        ctx: &Context,
        name: &str,
        usage: vk::BufferUsageFlags,
        bytes: &[u8],
    ) -> Result<Buffer> {
        let mut buffer = Buffer::new(
            ctx,
            name,
            bytes.len().max(4) as vk::DeviceSize,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        buffer.write(0, bytes);
        Ok(buffer)
    }

    /// Copies `bytes` into the mapped buffer at `offset`.
    pub fn write(&mut self, offset: usize, bytes: &[u8]) {
        let mapped = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .expect("write to a host-visible buffer");
        mapped[offset..offset + bytes.len()].copy_from_slice(bytes);
    }

    /// The mapped contents, writable (host-visible buffers only).
    pub fn mapped_mut(&mut self) -> &mut [u8] {
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .expect("write to a host-visible buffer")
    }

    /// The mapped contents (host-visible buffers only).
    pub fn read(&self) -> &[u8] {
        let mapped = self
            .allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .expect("read from a host-visible buffer");
        &mapped[..self.size as usize]
    }

    pub fn destroy(&mut self, ctx: &Context) {
        if let Some(allocation) = self.allocation.take() {
            // SAFETY: the owner guarantees the GPU no longer uses the buffer.
            unsafe { ctx.device.destroy_buffer(self.raw, None) };
            let _ = ctx.with_allocator(|a| a.free(allocation));
        }
    }
}

/// A 2D image with one view covering all its aspects (or the aspect asked for).
pub struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub samples: vk::SampleCountFlags,
    pub mip_levels: u32,
    allocation: Option<Allocation>,
}

pub struct ImageDesc<'a> {
    pub name: &'a str,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub samples: vk::SampleCountFlags,
    pub usage: vk::ImageUsageFlags,
    pub aspect: vk::ImageAspectFlags,
    /// Mip levels (1: the image alone); the view covers them all.
    pub mip_levels: u32,
}

impl Image {
    /// No image: a placeholder for an owner under construction; `destroy` ignores it.
    pub fn null() -> Image {
        Image {
            raw: vk::Image::null(),
            view: vk::ImageView::null(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            samples: vk::SampleCountFlags::TYPE_1,
            mip_levels: 1,
            allocation: None,
        }
    }

    pub fn new(ctx: &Context, desc: &ImageDesc<'_>) -> Result<Image> {
        let info = image_create_info(desc);
        ctx.before_allocation(desc.name)?;
        // SAFETY: valid create info; destroyed in `destroy`.
        let raw = unsafe {
            ctx.device
                .create_image(&info, None)
                .named("vkCreateImage")?
        };
        // SAFETY: `raw` is a live image.
        let requirements = unsafe { ctx.device.get_image_memory_requirements(raw) };
        let allocation = ctx.with_allocator(|a| {
            a.allocate(&AllocationCreateDesc {
                name: desc.name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
        });
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            format: desc.format,
            extent: desc.extent,
            samples: desc.samples,
            mip_levels: desc.mip_levels,
            allocation: None,
        };
        match allocation {
            Ok(allocation) => image.allocation = Some(allocation),
            Err(err) => {
                // SAFETY: unused image.
                unsafe { ctx.device.destroy_image(raw, None) };
                return Err(err.into());
            }
        }
        let alloc = image.allocation.as_ref().unwrap();
        // SAFETY: memory from the allocator for this image's requirements.
        let bound = unsafe {
            ctx.device
                .bind_image_memory(raw, alloc.memory(), alloc.offset())
        }
        .named("vkBindImageMemory");
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(vk::ImageSubresourceRange {
                level_count: desc.mip_levels,
                ..subresource_range(desc.aspect)
            });
        // SAFETY: the image is bound to memory when `bound` is Ok.
        let view = bound.and_then(|()| {
            unsafe { ctx.device.create_image_view(&view_info, None) }.named("vkCreateImageView")
        });
        match view {
            Ok(view) => {
                image.view = view;
                Ok(image)
            }
            Err(err) => {
                image.destroy(ctx);
                Err(err)
            }
        }
    }

    pub fn destroy(&mut self, ctx: &Context) {
        if let Some(allocation) = self.allocation.take() {
            // SAFETY: the owner guarantees the GPU no longer uses the image.
            unsafe {
                if self.view != vk::ImageView::null() {
                    ctx.device.destroy_image_view(self.view, None);
                }
                ctx.device.destroy_image(self.raw, None);
            }
            let _ = ctx.with_allocator(|a| a.free(allocation));
        }
    }
}

/// A single-layer, optimally tiled 2D image as `desc` describes it, starting undefined.
fn image_create_info(desc: &ImageDesc<'_>) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(desc.format)
        .extent(vk::Extent3D {
            width: desc.extent.width,
            height: desc.extent.height,
            depth: 1,
        })
        .mip_levels(desc.mip_levels)
        .array_layers(1)
        .samples(desc.samples)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(desc.usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
}

pub fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A layout transition of a whole single-level colour image, with its access masks.
pub fn color_image_barrier(
    image: vk::Image,
    (old, new): (vk::ImageLayout, vk::ImageLayout),
    (src_access, dst_access): (vk::AccessFlags, vk::AccessFlags),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .old_layout(old)
        .new_layout(new)
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(subresource_range(vk::ImageAspectFlags::COLOR))
}

/// A copy of one aspect of a whole single-level image to or from a tightly packed buffer.
pub fn whole_image_copy(aspect: vk::ImageAspectFlags, extent: vk::Extent2D) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: aspect,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        })
}

/// The aspects of a depth-stencil format.
pub const DEPTH_STENCIL: vk::ImageAspectFlags = vk::ImageAspectFlags::from_raw(
    vk::ImageAspectFlags::DEPTH.as_raw() | vk::ImageAspectFlags::STENCIL.as_raw(),
);

/// Records the barrier that makes the transfers before it visible to the host once the
/// submission's fence has signalled (a read-back's last command).
pub fn record_transfers_to_host(device: &ash::Device, cmd: vk::CommandBuffer) {
    let to_host = [vk::MemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::HOST_READ)];
    // SAFETY: `cmd` is recording, outside a render pass.
    unsafe {
        device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::HOST,
            vk::DependencyFlags::empty(),
            &to_host,
            &[],
            &[],
        );
    }
}
