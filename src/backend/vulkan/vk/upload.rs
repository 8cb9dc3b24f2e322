//! Filling device-local buffers and images through staging buffers, each upload made visible to
//! the stage that reads it.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::resources::{color_image_barrier, subresource_range, Buffer};
use super::Context;
use crate::Result;

/// A device-local buffer filled through a staging buffer.
pub fn upload_buffer(
    ctx: &Context,
    name: &str,
    usage: vk::BufferUsageFlags,
    bytes: &[u8],
) -> Result<Buffer> {
    let mut staging = Buffer::with_data(ctx, "staging", vk::BufferUsageFlags::TRANSFER_SRC, bytes)?;
    let result = Buffer::new(
        ctx,
        name,
        staging.size,
        usage | vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuOnly,
    )
    .and_then(|mut buffer| {
        let copied = ctx.submit_and_wait(|cmd| {
            let region = [vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: staging.size,
            }];
            // The fence wait after the submit makes the copy available to the host, not visible
            // to vertex input: the passes' EXTERNAL dependencies cover attachments only, so the
            // copy's writes are made visible to vertex and index fetches here.
            let visible = [vk::BufferMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(
                    vk::AccessFlags::VERTEX_ATTRIBUTE_READ | vk::AccessFlags::INDEX_READ,
                )
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(buffer.raw)
                .offset(0)
                .size(vk::WHOLE_SIZE)];
            // SAFETY: both buffers are live and large enough.
            unsafe {
                ctx.device
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &region);
                ctx.device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::VERTEX_INPUT,
                    vk::DependencyFlags::empty(),
                    &[],
                    &visible,
                    &[],
                );
            };
        });
        match copied {
            Ok(()) => Ok(buffer),
            Err(err) => {
                buffer.destroy(ctx);
                Err(err)
            }
        }
    });
    staging.destroy(ctx);
    result
}

/// Records the copies `regions` from `staging` into `image` (with its `levels` mip levels),
/// leaving all its levels in `SHADER_READ_ONLY_OPTIMAL` for fragment shaders. `old_layout` is
/// the image's layout now (`UNDEFINED` for a fresh one). The first barrier waits for earlier
/// fragment shaders (an image still sampled by frames in flight), the second makes the copies
/// visible to the fragment shaders after them.
pub fn record_texture_copy(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    staging: vk::Buffer,
    (image, levels): (vk::Image, u32),
    regions: &[vk::BufferImageCopy],
    old_layout: vk::ImageLayout,
) {
    let range = vk::ImageSubresourceRange {
        level_count: levels,
        ..subresource_range(vk::ImageAspectFlags::COLOR)
    };
    let to_transfer = color_image_barrier(
        image,
        (old_layout, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
        (vk::AccessFlags::empty(), vk::AccessFlags::TRANSFER_WRITE),
    )
    .subresource_range(range);
    let to_shader = color_image_barrier(
        image,
        (
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        ),
        (
            vk::AccessFlags::TRANSFER_WRITE,
            vk::AccessFlags::SHADER_READ,
        ),
    )
    .subresource_range(range);
    // SAFETY: recording outside a render pass; the regions lie inside the buffer and the image
    // (the callers' deltas and mip chains do).
    unsafe {
        ctx.device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::FRAGMENT_SHADER,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_transfer],
        );
        ctx.device.cmd_copy_buffer_to_image(
            cmd,
            staging,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            regions,
        );
        ctx.device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::FRAGMENT_SHADER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_shader],
        );
    }
}
