//! Filling device-local buffers and images through staging buffers, each upload made visible to
//! the stage that reads it.

use ash::vk;
use gpu_allocator::MemoryLocation;
use image::RgbaImage;

use super::resources::{color_image_barrier, whole_image_copy, Buffer, Image, ImageDesc};
use super::Context;
use crate::assets;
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

/// The ground texture as `R8G8B8A8_UNORM` (sampled as stored, like the seed's canvas), flipped in
/// y on upload so that uv (0, 0) is the image's bottom-left corner.
/// A texture larger than the device's `maxImageDimension2D` is scaled to fit
/// ([`assets::fit_texture`]).
pub fn upload_texture(ctx: &Context, texture: &RgbaImage) -> Result<Image> {
    let texture = assets::fit_texture(texture, ctx.properties.limits.max_image_dimension2_d);
    let texture = texture.as_ref();
    let (width, height) = texture.dimensions();
    let flipped = assets::rows_bottom_up(texture);
    let mut staging = Buffer::with_data(
        ctx,
        "texture staging",
        vk::BufferUsageFlags::TRANSFER_SRC,
        &flipped,
    )?;
    let result = Image::new(
        ctx,
        &ImageDesc {
            name: "ground texture",
            format: vk::Format::R8G8B8A8_UNORM,
            extent: vk::Extent2D { width, height },
            samples: vk::SampleCountFlags::TYPE_1,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            aspect: vk::ImageAspectFlags::COLOR,
        },
    )
    .and_then(|mut image| {
        let copied = ctx.submit_and_wait(|cmd| {
            record_texture_copy(
                ctx,
                cmd,
                staging.raw,
                image.raw,
                [0, 0],
                (width, height),
                vk::ImageLayout::UNDEFINED,
            );
        });
        match copied {
            Ok(()) => Ok(image),
            Err(err) => {
                image.destroy(ctx);
                Err(err)
            }
        }
    });
    staging.destroy(ctx);
    result
}

/// Records a copy of `width × height` texels from `staging` into `image` at `offset`, leaving
/// the image in `SHADER_READ_ONLY_OPTIMAL` for fragment shaders. `old_layout` is the image's
/// layout now (`UNDEFINED` for a fresh one, which discards nothing that matters). The first
/// barrier waits for earlier fragment shaders (an image still sampled by frames in flight), the
/// second makes the copy visible to the fragment shaders after it.
pub fn record_texture_copy(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    staging: vk::Buffer,
    image: vk::Image,
    offset: [i32; 2],
    (width, height): (u32, u32),
    old_layout: vk::ImageLayout,
) {
    let to_transfer = color_image_barrier(
        image,
        (old_layout, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
        (vk::AccessFlags::empty(), vk::AccessFlags::TRANSFER_WRITE),
    );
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
    );
    let region = whole_image_copy(vk::ImageAspectFlags::COLOR, vk::Extent2D { width, height })
        .image_offset(vk::Offset3D {
            x: offset[0],
            y: offset[1],
            z: 0,
        });
    // SAFETY: recording outside a render pass; the buffer holds width × height texels and the
    // region lies inside the image (the callers' deltas and textures do).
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
            &[region],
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
