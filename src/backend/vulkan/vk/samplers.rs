//! The samplers: the ground's (repeat, as the texture filter says), the reflection texture's
//! (clamped, trilinear) and the pyramid's (clamped, one level). Each caller owns and destroys
//! the sampler it makes.

use ash::vk;

use super::Context;
use crate::error::VkResultExt;
use crate::texture_filter::{self, TextureFilter};
use crate::Result;

/// Repeat addressing and linear filtering, as the seed samples its ground, with `filter`'s use
/// of the mip chain (`texture_filter` says what each does).
pub fn ground_sampler(ctx: &Context, filter: TextureFilter) -> Result<vk::Sampler> {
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

/// Linear and clamped to the edge, trilinear between levels: the reflection texture is read at
/// the screen position of a ground fragment, which the texture covers exactly, at level 0 for a
/// sharp mirror and at the level of its blur for a rough one.
pub fn reflection_sampler(ctx: &Context) -> Result<vk::Sampler> {
    linear_clamped_sampler(ctx, true)
}

/// Linear and clamped to the edge; between levels too where `mipmapped`, else level 0 alone.
pub fn linear_clamped_sampler(ctx: &Context, mipmapped: bool) -> Result<vk::Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .mipmap_mode(if mipmapped {
            vk::SamplerMipmapMode::LINEAR
        } else {
            vk::SamplerMipmapMode::NEAREST
        })
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .max_lod(if mipmapped { vk::LOD_CLAMP_NONE } else { 0.0 });
    // SAFETY: valid create info; the caller destroys it.
    Ok(unsafe {
        ctx.device
            .create_sampler(&info, None)
            .named("vkCreateSampler")?
    })
}
