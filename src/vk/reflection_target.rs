//! The texture method's reflection target: the reflected objects are drawn into images of their
//! own, at the reflection scale of the frame's size, and the ground samples the single-sample
//! texture (resolved from the multisampled colour, or drawn into directly at one sample) where
//! each of its fragments is on screen. The same formats and samples as the frame's attachments,
//! so the frame's pipelines draw into it.

use std::sync::Arc;

use ash::vk;

use super::passes::TargetFormat;
use super::resources::{color_image_barrier, Image, ImageDesc, DEPTH_STENCIL};
use super::Context;
use crate::error::VkResultExt;
use crate::Result;

/// Owns its images; destroyed with it (the owner has waited for the frames that used them).
pub struct ReflectionTarget {
    // Fields in reverse creation order.
    /// Multisampled colour; `None` at one sample, where the texture is the colour attachment.
    pub color: Option<Image>,
    pub depth_stencil: Image,
    /// Single sample, sampled by the ground.
    pub texture: Image,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl ReflectionTarget {
    pub fn new(ctx: &Arc<Context>, target: &TargetFormat, extent: vk::Extent2D) -> Result<Self> {
        let mut this = ReflectionTarget {
            color: None,
            depth_stencil: Image::null(),
            texture: Image::null(),
            extent,
            ctx: ctx.clone(),
        };
        this.texture = Image::new(
            ctx,
            &ImageDesc {
                name: "reflection texture",
                format: target.color_format,
                extent,
                samples: vk::SampleCountFlags::TYPE_1,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
                aspect: vk::ImageAspectFlags::COLOR,
                mip_levels: 1,
            },
        )?;
        this.depth_stencil = Image::new(
            ctx,
            &ImageDesc {
                name: "reflection depth-stencil",
                format: target.depth_format,
                extent,
                samples: target.samples,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                aspect: DEPTH_STENCIL,
                mip_levels: 1,
            },
        )?;
        // Every pipeline's layout names the texture (binding 3), and the validation layer holds
        // a descriptor a shader declares to its layout even where a specialization constant
        // leaves it unread: the texture starts out in the layout it is sampled in.
        let texture = this.texture.raw;
        ctx.submit_and_wait(|cmd| {
            let barrier = color_image_barrier(
                texture,
                (
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                ),
                (vk::AccessFlags::empty(), vk::AccessFlags::SHADER_READ),
            );
            // SAFETY: recording into a fresh command buffer; the image is live.
            unsafe {
                ctx.device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[barrier],
                );
            }
        })?;
        if target.multisampled() {
            this.color = Some(Image::new(
                ctx,
                &ImageDesc {
                    name: "reflection multisampled colour",
                    format: target.color_format,
                    extent,
                    samples: target.samples,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    aspect: vk::ImageAspectFlags::COLOR,
                    mip_levels: 1,
                },
            )?);
        }
        Ok(this)
    }

    /// The views of the reflection pass's framebuffer, in its attachment order (colour,
    /// depth-stencil, resolve target).
    pub fn views(&self) -> Vec<vk::ImageView> {
        match &self.color {
            Some(color) => vec![color.view, self.depth_stencil.view, self.texture.view],
            None => vec![self.texture.view, self.depth_stencil.view],
        }
    }
}

impl Drop for ReflectionTarget {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        if let Some(image) = &mut self.color {
            image.destroy(&ctx);
        }
        self.depth_stencil.destroy(&ctx);
        self.texture.destroy(&ctx);
    }
}

/// Linear and clamped to the edge, one level: the reflection texture is read at the screen
/// position of a ground fragment, which the texture covers exactly.
pub fn create_reflection_sampler(ctx: &Context) -> Result<vk::Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .max_lod(0.0);
    // SAFETY: valid create info; the renderer destroys it.
    Ok(unsafe {
        ctx.device
            .create_sampler(&info, None)
            .named("vkCreateSampler")?
    })
}
