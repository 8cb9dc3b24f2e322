//! The rough reflection's pyramid on the device (`crate::gloss`): after the texture method's
//! reflection pass, each level of the reflection texture is drawn from the one above it by
//! `shaders/downsample.frag`, one small render pass per level, so that the ground can read a
//! blur of any width with `textureLod`. In a multisampled frame a pass before them,
//! `shaders/blur_resolve.frag`, gives each texel of the first level the least of its samples' blur
//! factors (`PassKind::BlurResolve` says why), from the multisampled colour the reflection pass
//! kept, writing the alpha alone.
//!
//! Ownership: the [`PyramidPipeline`] (its two [`ScreenPass`]es and the sampler) is the
//! renderer's, made once; the `PyramidLevels` (`super::pyramid_levels`: a view, framebuffer and
//! descriptor set per level) belong to the reflection target whose texture they name, and go
//! with it.
//!
//! Synchronization, in the render passes' dependencies: into a level's pass, earlier colour
//! writes (the finer level, drawn by the previous pass or resolved by the reflection pass, and
//! the multisampled colour it stored) before this pass's fragment shader reads them or its load
//! op reads the level, and earlier fragment shaders (the previous frame's ground, reading this
//! level) before this pass overwrites it; out of it, its writes before later fragment shaders
//! (the next level's pass, the ground). Each level is left in `SHADER_READ_ONLY_OPTIMAL`.

use ash::vk;

use super::vk::pipelines::{shader_module, spirv};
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
    /// A level from the one above it, sampled through `sampler`.
    pub downsample: ScreenPass,
    /// The first level's blur factors from the multisampled colour (fetched, no sampler).
    pub blur_resolve: ScreenPass,
    /// Linear and clamped, one level: each downsample set's view is a single level.
    pub sampler: vk::Sampler,
}

/// One triangle over one single-sample colour attachment, reading one image through set 0
/// binding 0: a render pass, its set and pipeline layouts, and the pipeline.
pub struct ScreenPass {
    pub render_pass: vk::RenderPass,
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pub pipeline: vk::Pipeline,
}

/// What tells one [`ScreenPass`] from the other.
struct ScreenPassDesc {
    fragment: &'static [u8],
    descriptor: vk::DescriptorType,
    /// Whether the attachment keeps its contents (and so is written through `write_mask` alone).
    loads: bool,
    write_mask: vk::ColorComponentFlags,
}

impl PyramidPipeline {
    pub fn null() -> PyramidPipeline {
        PyramidPipeline {
            downsample: ScreenPass::null(),
            blur_resolve: ScreenPass::null(),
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
        let downsample = ScreenPassDesc {
            fragment: spirv!("downsample.frag"),
            descriptor: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            loads: false,
            write_mask: vk::ColorComponentFlags::RGBA,
        };
        self.downsample.fill(ctx, format, &downsample)?;
        let blur_resolve = ScreenPassDesc {
            fragment: spirv!("blur_resolve.frag"),
            descriptor: vk::DescriptorType::SAMPLED_IMAGE,
            loads: true,
            write_mask: vk::ColorComponentFlags::A,
        };
        self.blur_resolve.fill(ctx, format, &blur_resolve)?;
        self.sampler = linear_clamped_sampler(ctx, false)?;
        Ok(())
    }

    pub fn destroy(&mut self, ctx: &Context) {
        // SAFETY: no pending command buffer uses it; null is ignored.
        unsafe { ctx.device.destroy_sampler(self.sampler, None) };
        self.downsample.destroy(ctx);
        self.blur_resolve.destroy(ctx);
        *self = PyramidPipeline::null();
    }
}

impl ScreenPass {
    fn null() -> ScreenPass {
        ScreenPass {
            render_pass: vk::RenderPass::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
        }
    }

    /// Makes what `desc` describes for attachments of `format`; on failure the caller destroys
    /// what was made.
    fn fill(&mut self, ctx: &Context, format: vk::Format, desc: &ScreenPassDesc) -> Result<()> {
        let device = &ctx.device;
        self.render_pass = create_render_pass(ctx, format, desc.loads)?;
        let bindings = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(desc.descriptor)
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
        self.pipeline = create_pipeline(ctx, self, desc)?;
        Ok(())
    }

    fn destroy(&mut self, ctx: &Context) {
        // SAFETY: no pending command buffer uses these; null handles are ignored.
        unsafe {
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline_layout(self.layout, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
            ctx.device.destroy_render_pass(self.render_pass, None);
        }
        *self = ScreenPass::null();
    }
}

/// One colour attachment, its old contents discarded (or loaded, where `loads`), left for
/// sampling.
fn create_render_pass(ctx: &Context, format: vk::Format, loads: bool) -> Result<vk::RenderPass> {
    let (load_op, initial_layout) = if loads {
        // Left so by the reflection pass's resolve.
        (
            vk::AttachmentLoadOp::LOAD,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        )
    } else {
        (vk::AttachmentLoadOp::DONT_CARE, vk::ImageLayout::UNDEFINED)
    };
    let attachments = [vk::AttachmentDescription2::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(load_op)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(initial_layout)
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
                vk::AccessFlags::COLOR_ATTACHMENT_READ
                    | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::SHADER_READ,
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
    pass: &ScreenPass,
    desc: &ScreenPassDesc,
) -> Result<vk::Pipeline> {
    let device = &ctx.device;
    let vert = shader_module(ctx, spirv!("downsample.vert"))?;
    let frag = match shader_module(ctx, desc.fragment) {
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
        color_write_mask: desc.write_mask,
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
        .layout(pass.layout)
        .render_pass(pass.render_pass)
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
