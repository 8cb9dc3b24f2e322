//! The frame's compute passes, before its first render pass: one pipeline of storage buffers
//! and push constants each.
//!
//! - The animation (`shaders/animate.comp`): the scene's objects, kept on the GPU, into the
//!   frame's instances, one invocation per object ([`ANIMATE`]).
//! - The culling (`--cull gpu`, `shaders/cull.comp`): the instances, candidates, tests,
//!   groups and the scene's order into the drawn instances and indirect commands, one workgroup per object draw,
//!   which compacts the draw's survivors and writes its command ([`CULL`]).
//!
//! Ownership: the renderer makes the pipelines once and destroys them after its frame slots,
//! whose sets (one per pass each, from the renderer's pool) have these layouts.

use ash::vk;

use super::vk::pipelines::{shader_module, spirv};
use super::vk::Context;
use crate::error::VkResultExt;
use crate::Result;

/// What a compute pass is made of: its shader and its set's storage buffers (bindings 0 to
/// `bindings − 1`). No push constants: everything a pass reads per frame is in buffers, so
/// that a recorded frame can be submitted again.
pub struct ComputeShader {
    pub spirv: &'static [u8],
    pub bindings: u32,
}

pub const ANIMATE: ComputeShader = ComputeShader {
    spirv: spirv!("animate.comp"),
    bindings: 3,
};

pub const CULL: ComputeShader = ComputeShader {
    spirv: spirv!("cull.comp"),
    bindings: 8,
};

pub struct ComputePipeline {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pub pipeline: vk::Pipeline,
}

impl ComputePipeline {
    pub fn null() -> ComputePipeline {
        ComputePipeline {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
        }
    }

    /// Makes the layouts and the pipeline; on an error, what was made is destroyed.
    pub fn new(ctx: &Context, shader: &ComputeShader) -> Result<ComputePipeline> {
        let mut made = ComputePipeline::null();
        match made.create(ctx, shader) {
            Ok(()) => Ok(made),
            Err(err) => {
                made.destroy(ctx);
                Err(err)
            }
        }
    }

    fn create(&mut self, ctx: &Context, shader: &ComputeShader) -> Result<()> {
        let bindings: Vec<_> = (0..shader.bindings)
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
        let module = shader_module(ctx, shader.spirv)?;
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
    /// makes their writes visible to `readers`' reads (`access`).
    pub fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        groups: u32,
        (readers, access): (vk::PipelineStageFlags, vk::AccessFlags),
    ) {
        let device = &ctx.device;
        let done = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(access)];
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
                readers,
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
        *self = ComputePipeline::null();
    }
}
