//! The texture method's reflection target: the reflected objects are drawn into images of their
//! own, at the reflection scale of the frame's size, and the ground samples the single-sample
//! texture (resolved from the multisampled colour, or drawn into directly at one sample) where
//! each of its fragments is on screen. The same formats and samples as the frame's attachments,
//! so the frame's pipelines draw into it. The texture has a full mip chain, the rough mirror's
//! pyramid (`super::pyramid`): the reflection pass draws level 0, the pyramid's passes the rest
//! (and, multisampled, the blur resolve reads the samples the reflection pass kept, the
//! multisampled colour then left in `SHADER_READ_ONLY_OPTIMAL`).

use std::sync::Arc;

use ash::vk;

use super::pyramid::{mip_levels, PyramidPipeline};
use super::pyramid_levels::PyramidLevels;
use super::vk::attachments::Attachments;
use super::vk::passes::TargetFormat;
use super::vk::resources::{color_image_barrier, Image, ImageDesc};
use super::vk::Context;
use crate::error::VkResultExt;
use crate::Result;

/// Owns its images and its reflection pass's framebuffer; destroyed with it (the owner has
/// waited for the frames that used them).
pub struct ReflectionTarget {
    // Fields in reverse creation order.
    /// The reflection-texture pass's, drawing into level 0.
    pub framebuffer: vk::Framebuffer,
    /// Multisampled colour (at more than one sample) and depth-stencil: the frame's kind of
    /// attachments, at this target's extent.
    attachments: Attachments,
    /// A view, framebuffer and set per level of the texture.
    pub levels: PyramidLevels,
    /// Single sample, every level, sampled by the ground.
    pub texture: Image,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl ReflectionTarget {
    /// A target of `extent` for `render_pass` (the reflection-texture pass's), its pyramid's
    /// levels made for `pyramid`.
    pub fn new(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        extent: vk::Extent2D,
        pyramid: &PyramidPipeline,
        render_pass: vk::RenderPass,
    ) -> Result<Self> {
        let mip_levels = mip_levels(extent);
        let mut texture = Image::new(
            ctx,
            &ImageDesc {
                name: "reflection texture",
                format: target.color_format,
                extent,
                samples: vk::SampleCountFlags::TYPE_1,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
                aspect: vk::ImageAspectFlags::COLOR,
                mip_levels,
            },
        )?;
        let made = ready_for_sampling(ctx, &texture)
            // Nothing of the reflection target's is read back.
            .and_then(|()| {
                let target = TargetFormat {
                    stencil_readback: false,
                    ..*target
                };
                Attachments::sampled(ctx, &target, extent)
            })
            .and_then(|attachments| {
                let samples = attachments.color.as_ref().map(|c| c.view);
                PyramidLevels::new(ctx, pyramid, &texture, samples)
                    .map(|levels| (attachments, levels))
            });
        let mut this = match made {
            Ok((attachments, levels)) => ReflectionTarget {
                framebuffer: vk::Framebuffer::null(),
                attachments,
                levels,
                texture,
                extent,
                ctx: ctx.clone(),
            },
            Err(err) => {
                texture.destroy(ctx);
                return Err(err);
            }
        };
        // On failure `this` drops what was made.
        this.framebuffer = this.create_framebuffer(render_pass)?;
        Ok(this)
    }

    /// The reflection pass's framebuffer over this target's views.
    fn create_framebuffer(&self, render_pass: vk::RenderPass) -> Result<vk::Framebuffer> {
        let views = self.views();
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass)
            .attachments(&views)
            .width(self.extent.width)
            .height(self.extent.height)
            .layers(1);
        // SAFETY: views of live images matching the pass's attachments.
        unsafe {
            self.ctx
                .device
                .create_framebuffer(&info, None)
                .named("vkCreateFramebuffer")
        }
    }

    /// The views of the reflection pass's framebuffer, in its attachment order (colour,
    /// depth-stencil, resolve target).
    pub fn views(&self) -> Vec<vk::ImageView> {
        let depth_stencil = self.attachments.depth_stencil.view;
        let first_level = self.levels.views[0];
        match &self.attachments.color {
            Some(color) => vec![color.view, depth_stencil, first_level],
            None => vec![first_level, depth_stencil],
        }
    }
}

/// Every level of `texture` into the layout it is sampled in. Every pipeline's layout names the
/// texture (binding 3), and the validation layer holds a descriptor a shader declares to its
/// layout even where a specialization constant leaves it unread: the texture starts out so (a
/// sharp frame's ground reads only the first level, and a rough one's every level is drawn
/// before).
fn ready_for_sampling(ctx: &Context, texture: &Image) -> Result<()> {
    ctx.submit_and_wait(|cmd| {
        let mut barrier = color_image_barrier(
            texture.raw,
            (
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            ),
            (vk::AccessFlags::empty(), vk::AccessFlags::SHADER_READ),
        );
        barrier.subresource_range.level_count = texture.mip_levels;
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
}

impl Drop for ReflectionTarget {
    fn drop(&mut self) {
        // The attachments destroy themselves as a field, after this.
        let ctx = self.ctx.clone();
        // SAFETY: the owner has waited for the frames that used it; null is ignored.
        unsafe { ctx.device.destroy_framebuffer(self.framebuffer, None) };
        self.levels.destroy(&ctx);
        self.texture.destroy(&ctx);
    }
}
