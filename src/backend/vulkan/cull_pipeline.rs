//! The GPU's culling pass (`--cull gpu`, `shaders/cull.comp`): one compute pipeline whose set
//! names a frame slot's objects, candidates, tests and groups (host-written) and its drawn
//! instances and indirect commands (device-local). Before the frame's first render pass, one
//! workgroup per object draw compacts the draw's survivors and writes its command.
//!
//! Ownership: the renderer makes the pipeline once and destroys it after its frame slots, whose
//! sets (one each, from the renderer's pool) have this layout.

use ash::vk;

use super::vk::pipelines::{shader_module, spirv};
use super::vk::Context;
use crate::error::VkResultExt;
use crate::Result;

/// The storage buffers of the pass's set, in binding order.
pub const CULL_BINDINGS: u32 = 6;

pub struct CullPipeline {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pub pipeline: vk::Pipeline,
}

impl CullPipeline {
    pub fn null() -> CullPipeline {
        CullPipeline {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
        }
    }

    /// Makes the layouts and the pipeline; on an error, what was made is destroyed.
    pub fn new(ctx: &Context) -> Result<CullPipeline> {
        let mut made = CullPipeline::null();
        match made.create(ctx) {
            Ok(()) => Ok(made),
            Err(err) => {
                made.destroy(ctx);
                Err(err)
            }
        }
    }

    fn create(&mut self, ctx: &Context) -> Result<()> {
        let bindings: Vec<_> = (0..CULL_BINDINGS)
            .map(|binding| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create infos; each handle is destroyed in `destroy`.
        unsafe {
            self.set_layout = ctx
                .device
                .create_descriptor_set_layout(&info, None)
                .named("vkCreateDescriptorSetLayout")?;
            let set_layouts = [self.set_layout];
            let layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
            self.layout = ctx
                .device
                .create_pipeline_layout(&layout_info, None)
                .named("vkCreatePipelineLayout")?;
        }
        let module = shader_module(ctx, spirv!("cull.comp"))?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(self.layout)];
        // SAFETY: valid create info; the module is no longer needed once the pipeline is made.
        let made = unsafe {
            let made = ctx
                .device
                .create_compute_pipelines(vk::PipelineCache::null(), &info, None);
            ctx.device.destroy_shader_module(module, None);
            made
        };
        self.pipeline = made
            .map_err(|(_, err)| err)
            .named("vkCreateComputePipelines")?[0];
        Ok(())
    }

    /// Records the pass: `groups` workgroups reading and writing `set`, and the barrier that
    /// makes their writes visible to the draws' indirect reads and vertex shaders and to the
    /// copy that reads the commands back.
    pub fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        groups: u32,
    ) {
        let device = &ctx.device;
        let done = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(
                vk::AccessFlags::INDIRECT_COMMAND_READ
                    | vk::AccessFlags::SHADER_READ
                    | vk::AccessFlags::TRANSFER_READ,
            )];
        // SAFETY: recording outside a render pass; the set's buffers live as long as its slot.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.pipeline);
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[set],
                &[],
            );
            device.cmd_dispatch(cmd, groups, 1, 1);
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::DRAW_INDIRECT
                    | vk::PipelineStageFlags::VERTEX_SHADER
                    | vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &done,
                &[],
                &[],
            );
        }
    }

    pub fn destroy(&mut self, ctx: &Context) {
        // SAFETY: no pending work uses them; null handles are ignored.
        unsafe {
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline_layout(self.layout, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
        *self = CullPipeline::null();
    }
}
