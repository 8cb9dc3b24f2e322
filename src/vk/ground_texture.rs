//! The ground's texture on the device: its levels uploaded once, and the sampler that reads them
//! as the texture filter says (`texture_filter`).

use ash::vk;
use image::RgbaImage;

use super::resources::{whole_image_copy, Buffer, Image, ImageDesc};
use super::upload::record_texture_copy;
use super::Context;
use crate::assets;
use crate::error::VkResultExt;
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

/// Repeat addressing and linear filtering, as the seed samples its ground, with `filter`'s use
/// of the mip chain (`texture_filter` says what each does).
pub fn create_sampler(ctx: &Context, filter: TextureFilter) -> Result<vk::Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .address_mode_u(vk::SamplerAddressMode::REPEAT)
        .address_mode_v(vk::SamplerAddressMode::REPEAT)
        .address_mode_w(vk::SamplerAddressMode::REPEAT);
    let info = match filter {
        TextureFilter::Bilinear => info
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .max_lod(0.0),
        TextureFilter::Trilinear | TextureFilter::Anisotropic => info
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .max_lod(vk::LOD_CLAMP_NONE),
    };
    let info = if filter == TextureFilter::Anisotropic {
        info.anisotropy_enable(true).max_anisotropy(
            texture_filter::MAX_ANISOTROPY.min(ctx.properties.limits.max_sampler_anisotropy),
        )
    } else {
        info
    };
    // SAFETY: valid create info; destroyed with the renderer.
    Ok(unsafe {
        ctx.device
            .create_sampler(&info, None)
            .named("vkCreateSampler")?
    })
}
