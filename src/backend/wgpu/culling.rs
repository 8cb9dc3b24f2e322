//! The GPU's culling pass on wgpu (`--cull gpu`, `shaders/cull.wgsl`): a compute pipeline whose
//! bind group names the frame's objects, candidates, tests and groups and its drawn instances and
//! indirect commands (`frame_data`). Recorded before the frame's first render pass, one workgroup
//! per object draw; wgpu orders its writes before the draws that read them.

use super::WgpuRenderer;
use crate::plan::FramePlan;

/// A read-only (or read-write) storage buffer entry of `binding` for `visibility`.
pub(super) fn storage_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    read_only: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The culling pass's layout and pipeline.
pub(super) struct CullPass {
    pub(super) layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl CullPass {
    pub(super) fn new(device: &wgpu::Device) -> CullPass {
        let compute = wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("culling"),
            entries: &[
                storage_entry(0, compute, true),
                storage_entry(1, compute, true),
                storage_entry(2, compute, true),
                storage_entry(3, compute, true),
                storage_entry(4, compute, false),
                storage_entry(5, compute, false),
            ],
        });
        let shader = device.create_shader_module(wgpu::include_wgsl!("../../../shaders/cull.wgsl"));
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("culling"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("culling"),
            layout: Some(&pipeline_layout),
            module: &shader,
            entry_point: Some("cull"),
            compilation_options: Default::default(),
            cache: None,
        });
        CullPass { layout, pipeline }
    }
}

impl WgpuRenderer {
    /// Records what makes the drawn instances ready: the culling pass where the plan culls on
    /// the GPU (writing timestamp `start`, the frame's first, at its beginning), else the copy of
    /// the CPU's list.
    pub(super) fn record_instances(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &FramePlan,
        start: Option<(&wgpu::QuerySet, u32)>,
    ) {
        let groups = plan.culling.groups.len() as u32;
        if groups == 0 {
            self.frame_data.copy_listed(encoder, plan);
            return;
        }
        let timestamp_writes = start.map(|(query_set, index)| wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(index),
            end_of_pass_write_index: None,
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("culling"),
            timestamp_writes,
        });
        pass.set_pipeline(&self.culling.pipeline);
        pass.set_bind_group(0, self.frame_data.cull_group(), &[]);
        pass.dispatch_workgroups(groups, 1, 1);
        drop(pass);
        // What each group drew, for the frame's counts.
        self.frame_data.copy_commands_out(encoder, groups as usize);
    }
}
