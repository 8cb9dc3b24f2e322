//! The rough reflection's pyramid on wgpu (`crate::gloss`, the Vulkan renderer's
//! `vk::pyramid`): after the texture method's reflection pass, each level of the reflection
//! texture drawn from the one above by `shaders/downsample.wgsl`, one render pass per level.
//! wgpu orders the passes' writes before the reads that follow them, level by level.

use super::pipelines::{sampler_entry, texture_entry};

/// The pipeline, made once per renderer; each reflection target has its bind groups
/// ([`Pyramid::groups`]).
pub(super) struct Pyramid {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

impl Pyramid {
    /// For reflection textures of `format`.
    pub(super) fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Pyramid {
        let shader =
            device.create_shader_module(wgpu::include_wgsl!("../../../shaders/downsample.wgsl"));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("pyramid level"),
            entries: &[texture_entry(0), sampler_entry(1)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pyramid"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("pyramid"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("pyramid level"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Pyramid {
            pipeline,
            layout,
            sampler,
        }
    }

    /// A bind group per level of `levels` below the first: `groups[k - 1]` samples level
    /// `k - 1`.
    pub(super) fn groups(
        &self,
        device: &wgpu::Device,
        levels: &[wgpu::TextureView],
    ) -> Vec<wgpu::BindGroup> {
        levels[..levels.len().saturating_sub(1)]
            .iter()
            .map(|finer| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("pyramid level"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(finer),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&self.sampler),
                        },
                    ],
                })
            })
            .collect()
    }

    /// Records the pass that draws level `level` (from 1) of `levels` from the one above it,
    /// with `groups` made for them.
    pub(super) fn record_level(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        (levels, groups): (&[wgpu::TextureView], &[wgpu::BindGroup]),
        level: u32,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let k = level as usize;
        let (Some(group), Some(view)) = (groups.get(k.wrapping_sub(1)), levels.get(k)) else {
            debug_assert!(false, "the plan's level {level} is not among the target's");
            return;
        };
        let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("pyramid level"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    // Every texel is drawn; WebGPU has no "don't care" load.
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        rpass.set_pipeline(&self.pipeline);
        rpass.set_bind_group(0, group, &[]);
        rpass.draw(0..3, 0..1);
    }
}
