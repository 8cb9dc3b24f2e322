//! The attachments a frame draws into besides its output: multisampled colour, depth-stencil
//! and the depth-stencil resolve target, at one extent.

use std::sync::Arc;

use ash::vk;

use super::passes::{PassKind, TargetFormat};
use super::resources::{Image, ImageDesc, DEPTH_STENCIL};
use super::Context;
use crate::Result;

/// The attachments a frame draws into besides its output: multisampled colour, depth-stencil and
/// the depth-stencil resolve target. One set serves every output of the same extent (all the
/// swapchain's images): frames on one queue use them in turn, ordered by the passes'
/// `EXTERNAL → 0` dependencies.
pub struct Attachments {
    // Fields in reverse creation order.
    /// Single-sample depth-stencil the final stencil is resolved into (multisampled read-back).
    pub depth_resolve: Option<Image>,
    pub depth_stencil: Image,
    /// Multisampled colour; `None` at one sample, where the output is the colour attachment.
    pub color: Option<Image>,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl Attachments {
    pub fn new(ctx: &Arc<Context>, target: &TargetFormat, extent: vk::Extent2D) -> Result<Self> {
        Attachments::with_color_usage(ctx, target, extent, vk::ImageUsageFlags::empty())
    }

    /// A reflection target's: its multisampled colour is also sampled (by the blur resolve,
    /// `crate::backend::vulkan::pyramid`).
    pub fn sampled(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        extent: vk::Extent2D,
    ) -> Result<Self> {
        Attachments::with_color_usage(ctx, target, extent, vk::ImageUsageFlags::SAMPLED)
    }

    fn with_color_usage(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        extent: vk::Extent2D,
        color_usage: vk::ImageUsageFlags,
    ) -> Result<Self> {
        let mut depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        if target.stencil_readback && !target.multisampled() {
            depth_usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let mut this = Attachments {
            depth_resolve: None,
            depth_stencil: Image::null(),
            color: None,
            extent,
            ctx: ctx.clone(),
        };
        this.depth_stencil = Image::new(
            ctx,
            &ImageDesc {
                name: "depth-stencil",
                format: target.depth_format,
                extent,
                samples: target.samples,
                usage: depth_usage,
                aspect: DEPTH_STENCIL,
                mip_levels: 1,
            },
        )?;
        if target.multisampled() {
            this.color = Some(Image::new(
                ctx,
                &ImageDesc {
                    name: "multisampled colour",
                    format: target.color_format,
                    extent,
                    samples: target.samples,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | color_usage,
                    aspect: vk::ImageAspectFlags::COLOR,
                    mip_levels: 1,
                },
            )?);
            if target.stencil_readback {
                this.depth_resolve = Some(Image::new(
                    ctx,
                    &ImageDesc {
                        name: "depth-stencil resolve",
                        format: target.depth_format,
                        extent,
                        samples: vk::SampleCountFlags::TYPE_1,
                        usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                            | vk::ImageUsageFlags::TRANSFER_SRC,
                        aspect: DEPTH_STENCIL,
                        mip_levels: 1,
                    },
                )?);
            }
        }
        Ok(this)
    }

    /// The single-sample image that holds the final stencil, if the target reads it back.
    pub fn stencil_source(&self) -> &Image {
        self.depth_resolve.as_ref().unwrap_or(&self.depth_stencil)
    }
}

impl Drop for Attachments {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        if let Some(image) = &mut self.depth_resolve {
            image.destroy(&ctx);
        }
        self.depth_stencil.destroy(&ctx);
        if let Some(image) = &mut self.color {
            image.destroy(&ctx);
        }
    }
}

impl Attachments {
    /// The views `kind`'s framebuffer binds, `output` among them.
    pub(crate) fn views(
        &self,
        target: &TargetFormat,
        kind: PassKind,
        output: vk::ImageView,
    ) -> Vec<vk::ImageView> {
        {
            let mut views = match &self.color {
                Some(color) => vec![color.view, self.depth_stencil.view, output],
                None => vec![output, self.depth_stencil.view],
            };
            if let Some(resolve) = &self.depth_resolve {
                views.push(resolve.view);
            }
            views.truncate(target.attachment_count(kind));
            views
        }
    }
}
