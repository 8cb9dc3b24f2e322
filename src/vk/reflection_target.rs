//! The texture method's reflection target: the reflected objects are drawn into images of their
//! own, at the reflection scale of the frame's size, and the ground samples the single-sample
//! texture (resolved from the multisampled colour, or drawn into directly at one sample) where
//! each of its fragments is on screen. The same formats and samples as the frame's attachments,
//! so the frame's pipelines draw into it.

use std::sync::Arc;

use ash::vk;

use super::framebuffers::Attachments;
use super::passes::TargetFormat;
use super::resources::{color_image_barrier, Image, ImageDesc};
use super::Context;
use crate::error::VkResultExt;
use crate::Result;

/// Owns its images; destroyed with it (the owner has waited for the frames that used them).
pub struct ReflectionTarget {
    // Fields in reverse creation order.
    /// Multisampled colour (at more than one sample) and depth-stencil: the frame's kind of
    /// attachments, at this target's extent.
    attachments: Attachments,
    /// Single sample, sampled by the ground.
    pub texture: Image,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl ReflectionTarget {
    pub fn new(ctx: &Arc<Context>, target: &TargetFormat, extent: vk::Extent2D) -> Result<Self> {
        let mut texture = Image::new(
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
        // Every pipeline's layout names the texture (binding 3), and the validation layer holds
        // a descriptor a shader declares to its layout even where a specialization constant
        // leaves it unread: the texture starts out in the layout it is sampled in.
        let raw = texture.raw;
        let made = ctx
            .submit_and_wait(|cmd| {
                let barrier = color_image_barrier(
                    raw,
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
            })
            // Nothing of the reflection target's is read back.
            .and_then(|()| {
                let target = TargetFormat {
                    stencil_readback: false,
                    ..*target
                };
                Attachments::new(ctx, &target, extent, None)
            });
        match made {
            Ok(attachments) => Ok(ReflectionTarget {
                attachments,
                texture,
                extent,
                ctx: ctx.clone(),
            }),
            Err(err) => {
                texture.destroy(ctx);
                Err(err)
            }
        }
    }

    /// The views of the reflection pass's framebuffer, in its attachment order (colour,
    /// depth-stencil, resolve target).
    pub fn views(&self) -> Vec<vk::ImageView> {
        let depth_stencil = self.attachments.depth_stencil.view;
        match &self.attachments.color {
            Some(color) => vec![color.view, depth_stencil, self.texture.view],
            None => vec![self.texture.view, depth_stencil],
        }
    }
}

impl Drop for ReflectionTarget {
    fn drop(&mut self) {
        // The attachments destroy themselves as a field, after this.
        self.texture.destroy(&self.ctx.clone());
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
