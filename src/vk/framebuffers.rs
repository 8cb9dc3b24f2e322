//! The images a frame draws into besides its output, and the framebuffers that bind them with an
//! output image for each pass.

use std::sync::Arc;

use ash::vk;

use super::passes::{PassKind, TargetFormat};
use super::pyramid::{LevelPasses, PyramidPipeline};
use super::reflection_target::ReflectionTarget;
use super::resources::{Image, ImageDesc, DEPTH_STENCIL};
use super::Context;
use crate::error::VkResultExt;
use crate::Result;

/// The attachments a frame draws into besides its output: multisampled colour, depth-stencil and
/// the depth-stencil resolve target. One set serves every output of the same extent (all the
/// swapchain's images): frames on one queue use them in turn, ordered by the passes'
/// `EXTERNAL → 0` dependencies.
pub struct Attachments {
    // Fields in reverse creation order.
    /// The texture method's reflection target (its own extent).
    pub reflection: Option<Box<ReflectionTarget>>,
    /// Single-sample depth-stencil the final stencil is resolved into (multisampled read-back).
    pub depth_resolve: Option<Image>,
    pub depth_stencil: Image,
    /// Multisampled colour; `None` at one sample, where the output is the colour attachment.
    pub color: Option<Image>,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl Attachments {
    /// With `reflection`, also the texture method's reflection target of that extent, its
    /// pyramid's levels made for that pipeline.
    pub fn new(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        extent: vk::Extent2D,
        reflection: Option<(vk::Extent2D, &PyramidPipeline)>,
    ) -> Result<Self> {
        let mut depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        if target.stencil_readback && !target.multisampled() {
            depth_usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let mut this = Attachments {
            reflection: None,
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
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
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
        if let Some((extent, pyramid)) = reflection {
            this.reflection = Some(Box::new(ReflectionTarget::new(
                ctx, target, extent, pyramid,
            )?));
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

/// A framebuffer for each pass, drawing into one output image with shared [`Attachments`].
pub struct Framebuffers {
    /// Indexed by [`PassKind::index`].
    framebuffers: [vk::Framebuffer; PassKind::ALL.len()],
    /// The reflection texture's, where the texture method has one.
    pub reflection_extent: Option<vk::Extent2D>,
    /// The passes of the reflection texture's pyramid, where there is one: handles the
    /// attachments own, and these framebuffers never outlive them.
    pub pyramid: Option<LevelPasses>,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl Framebuffers {
    pub fn new(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        render_passes: &[vk::RenderPass; PassKind::ALL.len()],
        attachments: &Attachments,
        output: vk::ImageView,
    ) -> Result<Self> {
        let extent = attachments.extent;
        let mut this = Framebuffers {
            framebuffers: [vk::Framebuffer::null(); PassKind::ALL.len()],
            reflection_extent: attachments.reflection.as_ref().map(|r| r.extent),
            pyramid: attachments
                .reflection
                .as_ref()
                .map(|r| r.levels.passes.clone()),
            extent,
            ctx: ctx.clone(),
        };
        for kind in PassKind::ALL {
            let (views, extent) = if kind == PassKind::ReflectionTexture {
                match &attachments.reflection {
                    Some(reflection) => (reflection.views(), reflection.extent),
                    None => continue,
                }
            } else {
                (attachments.views(target, kind, output), extent)
            };
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(render_passes[kind.index()])
                .attachments(&views)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: views of live images matching the pass's attachments.
            let framebuffer = unsafe {
                ctx.device
                    .create_framebuffer(&info, None)
                    .named("vkCreateFramebuffer")?
            };
            this.framebuffers[kind.index()] = framebuffer;
        }
        Ok(this)
    }
}

impl Attachments {
    /// The views `kind`'s framebuffer binds, `output` among them.
    fn views(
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

    /// The texture method's reflection texture, where the attachments have one.
    pub fn reflection_texture(&self) -> Option<&Image> {
        self.reflection.as_ref().map(|r| &r.texture)
    }
}

impl Drop for Framebuffers {
    fn drop(&mut self) {
        // SAFETY: the owner has waited for the frames that used these framebuffers.
        unsafe {
            for framebuffer in self.framebuffers {
                self.ctx.device.destroy_framebuffer(framebuffer, None);
            }
        }
    }
}

impl Framebuffers {
    pub fn of(&self, kind: PassKind) -> vk::Framebuffer {
        self.framebuffers[kind.index()]
    }
}
