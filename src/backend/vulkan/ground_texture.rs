//! The ground's texture on the device: its levels uploaded once (its sampler: `samplers`).

use ash::vk;
use image::RgbaImage;

use super::vk::resources::{whole_image_copy, Buffer, Image, ImageDesc};
use super::vk::upload::record_texture_copy;
use super::vk::Context;
use crate::assets;
use crate::texture_filter::{self, TextureFilter};
use crate::Result;

/// The ground texture as `R8G8B8A8_UNORM` (sampled as stored, like the seed's canvas), flipped in
/// y on upload so that uv (0, 0) is the image's bottom-left corner, with its mip chain where
/// `filter` reads one ([`texture_filter::mip_chain`]). A texture larger than the device's
/// `maxImageDimension2D` is scaled to fit ([`assets::fit_texture`]).
pub fn upload_texture(ctx: &Context, texture: &RgbaImage, filter: TextureFilter) -> Result<Image> {
    let texture = assets::fit_texture(texture, ctx.properties.limits.max_image_dimension2_d);
    let chain = texture_filter::mip_chain(texture.as_ref(), filter.mipmapped());
    let (width, height) = chain[0].dimensions();
    let mut bytes = Vec::new();
    let mut regions = Vec::with_capacity(chain.len());
    for (level, image) in chain.iter().enumerate() {
        let (w, h) = image.dimensions();
        regions.push(
            whole_image_copy(
                vk::ImageAspectFlags::COLOR,
                vk::Extent2D {
                    width: w,
                    height: h,
                },
            )
            .buffer_offset(bytes.len() as vk::DeviceSize)
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: level as u32,
                base_array_layer: 0,
                layer_count: 1,
            }),
        );
        bytes.extend_from_slice(&assets::rows_bottom_up(image));
    }
    let mut staging = Buffer::with_data(
        ctx,
        "texture staging",
        vk::BufferUsageFlags::TRANSFER_SRC,
        &bytes,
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
            mip_levels: chain.len() as u32,
        },
    )
    .and_then(|mut image| {
        let copied = ctx.submit_and_wait(|cmd| {
            record_texture_copy(
                ctx,
                cmd,
                staging.raw,
                (image.raw, image.mip_levels),
                &regions,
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
