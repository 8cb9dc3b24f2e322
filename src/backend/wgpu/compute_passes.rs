//! The frame's compute passes on wgpu, before its first render pass (as the Vulkan renderer's
//! `compute_pipeline`): the animation (`shaders/animate.wgsl`), which turns the scene's objects
//! kept on the GPU into the frame's instances, and the culling (`--cull gpu`,
//! `shaders/cull.wgsl`), which compacts each object draw's survivors and writes its indirect
//! command. Their bind groups are `frame_data`'s; wgpu orders each pass's writes before the
//! passes and draws that read them.

use super::indirect::IndirectBase;
use super::WgpuRenderer;
use crate::gpu_data::ANIMATE_GROUP;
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

/// One compute pass's bind group layout and pipeline.
pub(super) struct ComputePass {
    pub(super) layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl ComputePass {
    fn new(
        device: &wgpu::Device,
        (label, entry): (&str, &str),
        (shader, constants): (wgpu::ShaderModuleDescriptor<'_>, &[(&str, f64)]),
        entries: &[wgpu::BindGroupLayoutEntry],
    ) -> ComputePass {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries,
        });
        let shader = device.create_shader_module(shader);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pipeline_layout),
            module: &shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            cache: None,
        });
        ComputePass { layout, pipeline }
    }
}

/// The animation and the culling.
pub(super) struct ComputePasses {
    pub(super) animate: ComputePass,
    pub(super) cull: ComputePass,
}

impl ComputePasses {
    /// The passes, the culling writing its commands where `base` says.
    pub(super) fn new(device: &wgpu::Device, base: IndirectBase) -> ComputePasses {
        let compute = wgpu::ShaderStages::COMPUTE;
        let animate = ComputePass::new(
            device,
            ("animation", "animate"),
            (wgpu::include_wgsl!("../../../shaders/animate.wgsl"), &[]),
            &[
                storage_entry(0, compute, true),
                storage_entry(1, compute, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: compute,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        );
        let cull = ComputePass::new(
            device,
            ("culling", "cull"),
            (
                wgpu::include_wgsl!("../../../shaders/cull.wgsl"),
                &base.constants(),
            ),
            &[
                storage_entry(0, compute, true),
                storage_entry(1, compute, true),
                storage_entry(2, compute, true),
                storage_entry(3, compute, true),
                storage_entry(4, compute, false),
                storage_entry(5, compute, false),
                storage_entry(6, compute, true),
                storage_entry(7, compute, true),
            ],
        );
        ComputePasses { animate, cull }
    }
}

impl WgpuRenderer {
    /// Records what makes the instances and drawn instances ready: the animation, then the
    /// culling pass where the plan culls on the GPU, else the copy of the CPU's list. The first
    /// compute pass writes timestamp `start` (the frame's first) at its beginning; returns
    /// whether one did.
    pub(super) fn record_instances(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &FramePlan,
        mut start: Option<(&wgpu::QuerySet, u32)>,
    ) -> bool {
        let timed = start.is_some();
        let mut pass = |label: &str, compute: &ComputePass, group: &wgpu::BindGroup, n: u32| {
            let timestamp_writes =
                start
                    .take()
                    .map(|(query_set, index)| wgpu::ComputePassTimestampWrites {
                        query_set,
                        beginning_of_pass_write_index: Some(index),
                        end_of_pass_write_index: None,
                    });
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes,
            });
            pass.set_pipeline(&compute.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(n, 1, 1);
        };
        let objects = plan.objects.data.len() as u32;
        if objects > 0 {
            let group = self.frame_data.animate_group();
            pass(
                "animation",
                &self.passes.animate,
                group,
                objects.div_ceil(ANIMATE_GROUP),
            );
        }
        let groups = plan.culling.groups.len() as u32;
        if groups > 0 {
            pass(
                "culling",
                &self.passes.cull,
                self.frame_data.cull_group(),
                groups,
            );
            // What each output drew, for the frame's counts.
            self.frame_data
                .copy_commands_out(encoder, plan.culling.outputs.len());
        } else {
            self.frame_data.copy_listed(encoder, plan);
        }
        timed && (objects > 0 || groups > 0)
    }
}
