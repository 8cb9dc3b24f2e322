//! The images a frame of one extent draws into besides its output: the [`Attachments`]. The
//! texture method's reflection targets are the renderer's (`Renderer::reflection_targets`),
//! made for the sizes each plan asks for. Owns them; the owner has waited for the frames that
//! used them before dropping it.

use std::sync::Arc;

use ash::vk;

use super::vk::attachments::Attachments;
use super::vk::passes::TargetFormat;
use super::vk::resources::Image;
use super::vk::Context;
use crate::Result;

pub struct RenderTargets {
    pub attachments: Attachments,
}

impl RenderTargets {
    /// The attachments of `extent`.
    pub fn new(ctx: &Arc<Context>, target: &TargetFormat, extent: vk::Extent2D) -> Result<Self> {
        Ok(RenderTargets {
            attachments: Attachments::new(ctx, target, extent)?,
        })
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.attachments.extent
    }

    /// The single-sample image that holds the final stencil, if the target reads it back.
    pub fn stencil_source(&self) -> &Image {
        self.attachments.stencil_source()
    }
}
