//! The images a frame of one extent draws into besides its output: the [`Attachments`] and,
//! with the texture method, the [`ReflectionTarget`]. Owns both; the owner has waited for the
//! frames that used them before dropping it.

use std::sync::Arc;

use ash::vk;

use super::pyramid::PyramidPipeline;
use super::reflection_target::ReflectionTarget;
use super::vk::attachments::Attachments;
use super::vk::passes::TargetFormat;
use super::vk::resources::Image;
use super::vk::Context;
use crate::Result;

pub struct RenderTargets {
    // Fields in reverse creation order.
    /// The texture method's reflection target (its own extent).
    pub reflection: Option<Box<ReflectionTarget>>,
    pub attachments: Attachments,
}

impl RenderTargets {
    /// The attachments of `extent`; with `reflection`, also the texture method's reflection
    /// target of that extent, its pyramid's levels made for that pipeline.
    pub fn new(
        ctx: &Arc<Context>,
        target: &TargetFormat,
        extent: vk::Extent2D,
        reflection: Option<(vk::Extent2D, &PyramidPipeline)>,
    ) -> Result<Self> {
        let attachments = Attachments::new(ctx, target, extent)?;
        let reflection = match reflection {
            Some((extent, pyramid)) => Some(Box::new(ReflectionTarget::new(
                ctx, target, extent, pyramid,
            )?)),
            None => None,
        };
        Ok(RenderTargets {
            reflection,
            attachments,
        })
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.attachments.extent
    }

    /// The single-sample image that holds the final stencil, if the target reads it back.
    pub fn stencil_source(&self) -> &Image {
        self.attachments.stencil_source()
    }

    /// The texture method's reflection texture, where the targets have one.
    pub fn reflection_texture(&self) -> Option<&Image> {
        self.reflection.as_ref().map(|r| &r.texture)
    }
}
