//! A reflection target's share of the pyramid (`super::pyramid`): a view of each level of its
//! texture, a framebuffer and set per pass, and the recording of those passes.

use ash::vk;

use super::pyramid::{level_extent, PyramidPipeline, ScreenPass};
use super::vk::passes::whole_viewport;
use super::vk::resources::Image;
use super::vk::Context;
use crate::error::VkResultExt;
use crate::Result;

/// A view of each level of a reflection texture; for each level below the first a framebuffer
/// and a descriptor set that samples the level above; and in a multisampled frame the first
/// level's framebuffer for the blur resolve, with a set naming the multisampled colour. Owned
/// by the reflection target; destroyed with it.
pub struct PyramidLevels {
    /// One level each; `views[0]` is what the reflection pass draws or resolves into.
    pub views: Vec<vk::ImageView>,
    /// The framebuffers are these levels' (destroyed here); the sets go with the pool.
    pub passes: LevelPasses,
    pool: vk::DescriptorPool,
}

/// What recording the pyramid needs: handles owned by a [`PyramidLevels`].
#[derive(Clone, Debug, Default)]
pub struct LevelPasses {
    /// `framebuffers[k - 1]` draws level `k`.
    framebuffers: Vec<vk::Framebuffer>,
    /// `sets[k - 1]` samples level `k - 1`.
    sets: Vec<vk::DescriptorSet>,
    /// The blur resolve's framebuffer (the first level) and set (the multisampled colour).
    blur_resolve: Option<(vk::Framebuffer, vk::DescriptorSet)>,
    extent: vk::Extent2D,
}

impl PyramidLevels {
    /// For `texture` (every level of it), and the blur resolve from `samples`, the
    /// multisampled colour's view, where there is one. On failure nothing is left behind.
    pub fn new(
        ctx: &Context,
        pipeline: &PyramidPipeline,
        texture: &Image,
        samples: Option<vk::ImageView>,
    ) -> Result<Self> {
        let mut this = PyramidLevels {
            views: Vec::new(),
            passes: LevelPasses {
                extent: texture.extent,
                ..LevelPasses::default()
            },
            pool: vk::DescriptorPool::null(),
        };
        match this.fill(ctx, pipeline, texture, samples) {
            Ok(()) => Ok(this),
            Err(err) => {
                this.destroy(ctx);
                Err(err)
            }
        }
    }

    fn fill(
        &mut self,
        ctx: &Context,
        pipeline: &PyramidPipeline,
        texture: &Image,
        samples: Option<vk::ImageView>,
    ) -> Result<()> {
        let levels = texture.mip_levels;
        for level in 0..levels {
            self.views.push(level_view(ctx, texture, level)?);
        }
        for level in 1..levels {
            let extent = level_extent(texture.extent, level);
            let view = self.views[level as usize];
            let framebuffer = framebuffer(ctx, &pipeline.downsample, view, extent)?;
            self.passes.framebuffers.push(framebuffer);
        }
        let resolves = samples.is_some() as u32;
        let set_count = levels - 1 + resolves;
        if set_count == 0 {
            return Ok(());
        }
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: (levels - 1).max(1),
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLED_IMAGE,
                descriptor_count: resolves.max(1),
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(set_count)
            .pool_sizes(&sizes);
        let mut layouts = vec![pipeline.downsample.set_layout; levels as usize - 1];
        layouts.extend(samples.map(|_| pipeline.blur_resolve.set_layout));
        // SAFETY: valid create infos; the pool (and its sets) destroyed in `destroy`.
        let mut sets = unsafe {
            self.pool = ctx
                .device
                .create_descriptor_pool(&info, None)
                .named("vkCreateDescriptorPool")?;
            let alloc = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(self.pool)
                .set_layouts(&layouts);
            ctx.device
                .allocate_descriptor_sets(&alloc)
                .named("vkAllocateDescriptorSets")?
        };
        if let Some(view) = samples {
            let set = sets.pop().expect("the blur resolve's set was allocated");
            write_image(ctx, set, (vk::DescriptorType::SAMPLED_IMAGE, view), None);
            let framebuffer =
                framebuffer(ctx, &pipeline.blur_resolve, self.views[0], texture.extent);
            self.passes.blur_resolve = Some((framebuffer?, set));
        }
        for (k, &set) in sets.iter().enumerate() {
            let image = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, self.views[k]);
            write_image(ctx, set, image, Some(pipeline.sampler));
        }
        self.passes.sets = sets;
        Ok(())
    }

    pub fn destroy(&mut self, ctx: &Context) {
        let framebuffers = self.passes.framebuffers.iter();
        let resolve = self.passes.blur_resolve.iter().map(|(f, _)| f);
        // SAFETY: the owner has waited for the frames that used these; null handles are ignored.
        unsafe {
            ctx.device.destroy_descriptor_pool(self.pool, None);
            for &framebuffer in framebuffers.chain(resolve) {
                ctx.device.destroy_framebuffer(framebuffer, None);
            }
            for &view in &self.views {
                ctx.device.destroy_image_view(view, None);
            }
        }
        self.pool = vk::DescriptorPool::null();
        self.passes = LevelPasses::default();
        self.views.clear();
    }
}

/// A view of level `level` of `texture`; the caller destroys it.
fn level_view(ctx: &Context, texture: &Image, level: u32) -> Result<vk::ImageView> {
    let info = vk::ImageViewCreateInfo::default()
        .image(texture.raw)
        .view_type(vk::ImageViewType::TYPE_2D)
        .format(texture.format)
        .subresource_range(vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: level,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        });
    // SAFETY: a live image with this level.
    unsafe {
        ctx.device
            .create_image_view(&info, None)
            .named("vkCreateImageView")
    }
}

/// `pass`'s framebuffer over `view` of `extent`; the caller destroys it.
fn framebuffer(
    ctx: &Context,
    pass: &ScreenPass,
    view: vk::ImageView,
    extent: vk::Extent2D,
) -> Result<vk::Framebuffer> {
    let attachments = [view];
    let info = vk::FramebufferCreateInfo::default()
        .render_pass(pass.render_pass)
        .attachments(&attachments)
        .width(extent.width)
        .height(extent.height)
        .layers(1);
    // SAFETY: a view matching the pass's one attachment.
    unsafe {
        ctx.device
            .create_framebuffer(&info, None)
            .named("vkCreateFramebuffer")
    }
}

/// Points `set`'s binding 0 at `view`, read in `SHADER_READ_ONLY_OPTIMAL`.
fn write_image(
    ctx: &Context,
    set: vk::DescriptorSet,
    (descriptor, view): (vk::DescriptorType, vk::ImageView),
    sampler: Option<vk::Sampler>,
) {
    let image_info = [vk::DescriptorImageInfo {
        sampler: sampler.unwrap_or_default(),
        image_view: view,
        image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    }];
    let write = [vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(0)
        .descriptor_type(descriptor)
        .image_info(&image_info)];
    // SAFETY: a fresh set no command buffer uses.
    unsafe { ctx.device.update_descriptor_sets(&write, &[]) };
}

impl LevelPasses {
    /// Records the pass that draws level `level` (from 1) from the one above it.
    pub fn record_level(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        pipeline: &PyramidPipeline,
        level: u32,
    ) {
        let k = (level as usize).wrapping_sub(1);
        let (Some(&framebuffer), Some(&set)) = (self.framebuffers.get(k), self.sets.get(k)) else {
            debug_assert!(false, "the plan's level {level} is not among the target's");
            return;
        };
        let extent = level_extent(self.extent, level);
        record(ctx, cmd, &pipeline.downsample, (framebuffer, set), extent);
    }

    /// Records the blur resolve into the first level.
    pub fn record_blur_resolve(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        pipeline: &PyramidPipeline,
    ) {
        let Some(resolve) = self.blur_resolve else {
            debug_assert!(false, "a blur resolve planned for a single-sample target");
            return;
        };
        record(ctx, cmd, &pipeline.blur_resolve, resolve, self.extent);
    }
}

/// Records `pass` into `framebuffer` of `extent`, reading `set`: one triangle over it all.
fn record(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    pass: &ScreenPass,
    (framebuffer, set): (vk::Framebuffer, vk::DescriptorSet),
    extent: vk::Extent2D,
) {
    let device = &ctx.device;
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent,
    };
    let begin = vk::RenderPassBeginInfo::default()
        .render_pass(pass.render_pass)
        .framebuffer(framebuffer)
        .render_area(area);
    let viewport = [whole_viewport(extent)];
    // SAFETY: recording outside a render pass; the framebuffer, set and pipeline live as long
    // as the target and the renderer.
    unsafe {
        device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pass.pipeline);
        device.cmd_set_viewport(cmd, 0, &viewport);
        device.cmd_set_scissor(cmd, 0, &[area]);
        device.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            pass.layout,
            0,
            &[set],
            &[],
        );
        device.cmd_draw(cmd, 3, 1, 0, 0);
        device.cmd_end_render_pass(cmd);
    }
}
