//! The framebuffers that bind a frame's render targets with an output image, one per pass.

use std::sync::Arc;

use ash::vk;

use super::pyramid::LevelPasses;
use super::render_targets::RenderTargets;
use super::vk::passes::{PassKind, TargetFormat};
use super::vk::Context;
use crate::error::VkResultExt;
use crate::plan::TargetKind;
use crate::Result;

/// A framebuffer for each pass, drawing into one output image with shared [`RenderTargets`].
pub struct Framebuffers {
    /// Indexed by [`PassKind::index`].
    framebuffers: [vk::Framebuffer; PassKind::SCENE.len()],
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
        render_passes: &[vk::RenderPass; PassKind::SCENE.len()],
        targets: &RenderTargets,
        output: vk::ImageView,
    ) -> Result<Self> {
        let (attachments, reflection) = (&targets.attachments, &targets.reflection);
        let extent = attachments.extent;
        let mut this = Framebuffers {
            framebuffers: [vk::Framebuffer::null(); PassKind::SCENE.len()],
            reflection_extent: reflection.as_ref().map(|r| r.extent),
            pyramid: reflection.as_ref().map(|r| r.levels.passes.clone()),
            extent,
            ctx: ctx.clone(),
        };
        for kind in PassKind::SCENE {
            let (views, extent) = if kind.target() == TargetKind::ReflectionTexture {
                match reflection {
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
