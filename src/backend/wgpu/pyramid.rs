//! The rough reflection's pyramid on wgpu (`crate::gloss`, the Vulkan renderer's
//! `vulkan::pyramid`): after the texture method's reflection pass, in a multisampled frame the
//! blur resolve (the least of each texel's samples' blur factors into the first level's alpha,
//! `PassKind::BlurResolve`), then each level of the reflection texture drawn from the one above,
//! by `shaders/downsample.wgsl`, one render pass per level. wgpu orders the passes' writes
//! before the reads that follow them, level by level.

use super::pipelines::{sampler_entry, texture_entry};

/// The pipelines, made once per renderer; each reflection target has its bind groups
/// ([`Pyramid::groups`], [`Pyramid::blur_resolve_group`]).
pub(super) struct Pyramid {
    downsample: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    blur_resolve: wgpu::RenderPipeline,
    blur_resolve_layout: wgpu::BindGroupLayout,
}

/// A multisampled texture the fragment stage loads from, at `binding`.
fn samples_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: true,
        },
        count: None,
    }
}

/// One triangle over a single-sample target of `format` from `shader`'s `vs_main` and
/// `fragment`, with `layout`, writing the channels of `write_mask`.
fn screen_pipeline(
    device: &wgpu::Device,
    (shader, fragment): (&wgpu::ShaderModule, &str),
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    write_mask: wgpu::ColorWrites,
) -> wgpu::RenderPipeline {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(fragment),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(fragment),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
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
        let blur_resolve_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("blur resolve"),
                entries: &[samples_entry(2)],
            });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("pyramid level"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Pyramid {
            downsample: screen_pipeline(
                device,
                (&shader, "fs_main"),
                &layout,
                format,
                wgpu::ColorWrites::ALL,
            ),
            blur_resolve: screen_pipeline(
                device,
                (&shader, "fs_blur_resolve"),
                &blur_resolve_layout,
                format,
                wgpu::ColorWrites::ALPHA,
            ),
            layout,
            sampler,
            blur_resolve_layout,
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

    /// The blur resolve's bind group, naming the multisampled colour `samples`.
    pub(super) fn blur_resolve_group(
        &self,
        device: &wgpu::Device,
        samples: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blur resolve"),
            layout: &self.blur_resolve_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(samples),
            }],
        })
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
        // Every texel is drawn; WebGPU has no "don't care" load.
        let load = wgpu::LoadOp::Clear(wgpu::Color::BLACK);
        let pass = (&self.downsample, "pyramid level", load);
        record(encoder, pass, (view, group), timestamp_writes);
    }

    /// Records the blur resolve into `first` (the first level) from the samples `group` names.
    pub(super) fn record_blur_resolve(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        (first, group): (&wgpu::TextureView, &wgpu::BindGroup),
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        // The resolved colour stays; the pipeline writes the alpha alone.
        let pass = (&self.blur_resolve, "blur resolve", wgpu::LoadOp::Load);
        record(encoder, pass, (first, group), timestamp_writes);
    }
}

/// One pass of `pipeline` into `view`, loading it as `load`, with `group` bound: one triangle.
fn record(
    encoder: &mut wgpu::CommandEncoder,
    (pipeline, label, load): (&wgpu::RenderPipeline, &str, wgpu::LoadOp<wgpu::Color>),
    (view, group): (&wgpu::TextureView, &wgpu::BindGroup),
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    rpass.set_pipeline(pipeline);
    rpass.set_bind_group(0, group, &[]);
    rpass.draw(0..3, 0..1);
}
