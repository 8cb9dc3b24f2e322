//! The rough reflection's pyramid on the device (`crate::gloss`): after the texture method's
//! reflection pass, each level of the reflection texture is drawn from the one above it by
//! `shaders/downsample.frag`, one small render pass per level, so that the ground can read a
//! blur of any width with `textureLod`.
//!
//! Ownership: the [`PyramidPipeline`] (render pass, layouts, pipeline, sampler) is the
//! renderer's, made once; the [`PyramidLevels`] (a view, framebuffer and descriptor set per
//! level) belong to the reflection target whose texture they name, and go with it.
//!
//! Synchronization, in the render pass's dependencies: into a level's pass, earlier colour
//! writes (the finer level, drawn by the previous pass) before this pass's fragment shader reads
//! them, and earlier fragment shaders (the previous frame's ground, reading this level) before
//! this pass overwrites it; out of it, its writes before later fragment shaders (the next level's
//! pass, the ground). Each level is left in `SHADER_READ_ONLY_OPTIMAL` by its pass.

use ash::vk;

use super::vk::passes::whole_viewport;
use super::vk::pipelines::{shader_module, spirv};
use super::vk::resources::Image;
use super::vk::samplers::linear_clamped_sampler;
use super::vk::Context;
use crate::error::VkResultExt;
use crate::{Error, Result};

/// Levels of a full chain for `extent` ([`crate::gloss::pyramid_levels`]).
pub fn mip_levels(extent: vk::Extent2D) -> u32 {
    crate::gloss::pyramid_levels(extent.width, extent.height)
}

/// The size of level `level` of an image of `extent` ([`crate::gloss::level_size`]).
pub fn level_extent(extent: vk::Extent2D, level: u32) -> vk::Extent2D {
    let (width, height) = crate::gloss::level_size((extent.width, extent.height), level);
    vk::Extent2D { width, height }
}

/// Made once per renderer; destroyed by it after every target that used it.
pub struct PyramidPipeline {
    pub render_pass: vk::RenderPass,
    pub set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// Linear and clamped, one level: each set's view is a single level.
    sampler: vk::Sampler,
}

impl PyramidPipeline {
    pub fn null() -> PyramidPipeline {
        PyramidPipeline {
            render_pass: vk::RenderPass::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            sampler: vk::Sampler::null(),
        }
    }

    /// For reflection textures of `format`. On failure nothing is left behind.
    pub fn new(ctx: &Context, format: vk::Format) -> Result<PyramidPipeline> {
        let mut this = PyramidPipeline::null();
        match this.fill(ctx, format) {
            Ok(()) => Ok(this),
            Err(err) => {
                this.destroy(ctx);
                Err(err)
            }
        }
    }

    fn fill(&mut self, ctx: &Context, format: vk::Format) -> Result<()> {
        let device = &ctx.device;
        self.render_pass = create_render_pass(ctx, format)?;
        let bindings = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create infos; everything made here is destroyed in `destroy`.
        unsafe {
            self.set_layout = device
                .create_descriptor_set_layout(&info, None)
                .named("vkCreateDescriptorSetLayout")?;
            let set_layouts = [self.set_layout];
            let info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
            self.layout = device
                .create_pipeline_layout(&info, None)
                .named("vkCreatePipelineLayout")?;
        }
        self.sampler = linear_clamped_sampler(ctx, false)?;
        self.pipeline = create_pipeline(ctx, self.layout, self.render_pass)?;
        Ok(())
    }

    pub fn destroy(&mut self, ctx: &Context) {
        // SAFETY: no pending command buffer uses these; null handles are ignored.
        unsafe {
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_sampler(self.sampler, None);
            ctx.device.destroy_pipeline_layout(self.layout, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
            ctx.device.destroy_render_pass(self.render_pass, None);
        }
        *self = PyramidPipeline::null();
    }
}

/// A view of each level of a reflection texture, and for each level below the first a
/// framebuffer and a descriptor set that samples the level above. Owned by the reflection
/// target; destroyed with it.
pub struct PyramidLevels {
    /// One level each; `views[0]` is what the reflection pass draws or resolves into.
    pub views: Vec<vk::ImageView>,
    /// The framebuffers are these levels' (destroyed here); the sets go with the pool.
    pub passes: LevelPasses,
    pool: vk::DescriptorPool,
}

/// What recording the pyramid needs: handles owned by a [`PyramidLevels`], copied into the
/// frame's `Framebuffers`, which never outlive the attachments that own the levels.
#[derive(Clone, Debug, Default)]
pub struct LevelPasses {
    /// `framebuffers[k - 1]` draws level `k`.
    framebuffers: Vec<vk::Framebuffer>,
    /// `sets[k - 1]` samples level `k - 1`.
    sets: Vec<vk::DescriptorSet>,
    extent: vk::Extent2D,
}

impl PyramidLevels {
    /// For `texture` (every level of it). On failure nothing is left behind.
    pub fn new(ctx: &Context, pipeline: &PyramidPipeline, texture: &Image) -> Result<Self> {
        let mut this = PyramidLevels {
            views: Vec::new(),
            passes: LevelPasses {
                extent: texture.extent,
                ..LevelPasses::default()
            },
            pool: vk::DescriptorPool::null(),
        };
        match this.fill(ctx, pipeline, texture) {
            Ok(()) => Ok(this),
            Err(err) => {
                this.destroy(ctx);
                Err(err)
            }
        }
    }

    fn fill(&mut self, ctx: &Context, pipeline: &PyramidPipeline, texture: &Image) -> Result<()> {
        let device = &ctx.device;
        let levels = texture.mip_levels;
        for level in 0..levels {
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
            // SAFETY: a live image with this level; destroyed in `destroy`.
            let view = unsafe {
                device
                    .create_image_view(&info, None)
                    .named("vkCreateImageView")?
            };
            self.views.push(view);
        }
        for level in 1..levels {
            let extent = level_extent(texture.extent, level);
            let attachments = [self.views[level as usize]];
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(pipeline.render_pass)
                .attachments(&attachments)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: a view matching the pass's one attachment; destroyed in `destroy`.
            let framebuffer = unsafe {
                device
                    .create_framebuffer(&info, None)
                    .named("vkCreateFramebuffer")?
            };
            self.passes.framebuffers.push(framebuffer);
        }
        if levels < 2 {
            return Ok(());
        }
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: levels - 1,
        }];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(levels - 1)
            .pool_sizes(&sizes);
        let layouts = vec![pipeline.set_layout; levels as usize - 1];
        // SAFETY: valid create infos; the pool (and its sets) destroyed in `destroy`.
        unsafe {
            self.pool = device
                .create_descriptor_pool(&info, None)
                .named("vkCreateDescriptorPool")?;
            let alloc = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(self.pool)
                .set_layouts(&layouts);
            self.passes.sets = device
                .allocate_descriptor_sets(&alloc)
                .named("vkAllocateDescriptorSets")?;
        }
        for (k, &set) in self.passes.sets.iter().enumerate() {
            let image_info = [vk::DescriptorImageInfo {
                sampler: pipeline.sampler,
                image_view: self.views[k],
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = [vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&image_info)];
            // SAFETY: a fresh set no command buffer uses.
            unsafe { device.update_descriptor_sets(&write, &[]) };
        }
        Ok(())
    }

    pub fn destroy(&mut self, ctx: &Context) {
        // SAFETY: the owner has waited for the frames that used these; null handles are ignored.
        unsafe {
            ctx.device.destroy_descriptor_pool(self.pool, None);
            for &framebuffer in &self.passes.framebuffers {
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

impl LevelPasses {
    /// Records the pass that draws level `level` (from 1) from the one above it.
    pub fn record_level(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        pipeline: &PyramidPipeline,
        level: u32,
    ) {
        let device = &ctx.device;
        let k = (level as usize).wrapping_sub(1);
        let (Some(&framebuffer), Some(&set)) = (self.framebuffers.get(k), self.sets.get(k)) else {
            debug_assert!(false, "the plan's level {level} is not among the target's");
            return;
        };
        let extent = level_extent(self.extent, level);
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        };
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(pipeline.render_pass)
            .framebuffer(framebuffer)
            .render_area(area);
        let viewport = [whole_viewport(extent)];
        // SAFETY: recording outside a render pass; the framebuffer, set and pipeline live as
        // long as the target and the renderer.
        unsafe {
            device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.pipeline);
            device.cmd_set_viewport(cmd, 0, &viewport);
            device.cmd_set_scissor(cmd, 0, &[area]);
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.layout,
                0,
                &[set],
                &[],
            );
            device.cmd_draw(cmd, 3, 1, 0, 0);
            device.cmd_end_render_pass(cmd);
        }
    }
}

/// One colour attachment, its old contents discarded, left for sampling.
fn create_render_pass(ctx: &Context, format: vk::Format) -> Result<vk::RenderPass> {
    let attachments = [vk::AttachmentDescription2::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
    let color_refs = [vk::AttachmentReference2::default()
        .attachment(0)
        .layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .aspect_mask(vk::ImageAspectFlags::COLOR)];
    let subpasses = [vk::SubpassDescription2::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_refs)];
    let stages =
        vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::FRAGMENT_SHADER;
    let dependencies = [
        vk::SubpassDependency2::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(stages)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(stages)
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::SHADER_READ,
            ),
        vk::SubpassDependency2::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::FRAGMENT_SHADER)
            .dst_access_mask(vk::AccessFlags::SHADER_READ),
    ];
    super::vk::passes::create(ctx, &attachments, &subpasses, &dependencies)
}

fn create_pipeline(
    ctx: &Context,
    layout: vk::PipelineLayout,
    render_pass: vk::RenderPass,
) -> Result<vk::Pipeline> {
    let device = &ctx.device;
    let vert = shader_module(ctx, spirv!("downsample.vert"))?;
    let frag = match shader_module(ctx, spirv!("downsample.frag")) {
        Ok(frag) => frag,
        Err(err) => {
            // SAFETY: unused module.
            unsafe { device.destroy_shader_module(vert, None) };
            return Err(err);
        }
    };
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main"),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
    let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let blend = [vk::PipelineColorBlendAttachmentState {
        color_write_mask: vk::ColorComponentFlags::RGBA,
        ..Default::default()
    }];
    let color_blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let info = [vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&rasterization)
        .multisample_state(&multisample)
        .color_blend_state(&color_blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .render_pass(render_pass)
        .subpass(0)];
    // SAFETY: every state struct lives until the call returns.
    let made = unsafe {
        device
            .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
            .map_err(|(_, result)| Error::Vulkan {
                call: "vkCreateGraphicsPipelines",
                result,
            })
    };
    // SAFETY: pipelines keep no reference to their modules once created.
    unsafe {
        device.destroy_shader_module(vert, None);
        device.destroy_shader_module(frag, None);
    }
    Ok(made?[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_chain_ends_at_one_texel() {
        let extent = vk::Extent2D {
            width: 860,
            height: 540,
        };
        let levels = mip_levels(extent);
        assert_eq!(levels, 10);
        assert_eq!(
            level_extent(extent, levels - 1),
            vk::Extent2D {
                width: 1,
                height: 1
            }
        );
        assert_eq!(level_extent(extent, 3).width, 107);
        assert_eq!(mip_levels(vk::Extent2D::default()), 1);
    }
}
