//! The framebuffers that bind a frame's render targets with an output image, one per pass.

use std::sync::Arc;

use ash::vk;

use super::render_targets::RenderTargets;
use super::vk::passes::{PassKind, ScenePasses, TargetFormat};
use super::vk::Context;
use crate::error::VkResultExt;
use crate::plan::TargetKind;
use crate::Result;

/// A framebuffer for each pass of the frame's target, drawing into one output image with shared
/// [`RenderTargets`] (the reflection targets' are their own).
pub struct Framebuffers {
    /// Indexed by [`PassKind::index`]; null for the reflection-texture pass.
    framebuffers: [vk::Framebuffer; PassKind::SCENE.len()],
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl Framebuffers {
    pub fn new(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        render_passes: &ScenePasses,
        targets: &RenderTargets,
        output: vk::ImageView,
    ) -> Result<Self> {
        let attachments = &targets.attachments;
        let extent = attachments.extent;
        let mut this = Framebuffers {
            framebuffers: [vk::Framebuffer::null(); PassKind::SCENE.len()],
            extent,
            ctx: ctx.clone(),
        };
        for kind in PassKind::SCENE {
            if kind.target() == TargetKind::ReflectionTexture {
                continue;
            }
            let views = attachments.views(target, kind, output);
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(render_passes.kind(kind))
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
