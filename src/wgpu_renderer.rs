//! The same scene on wgpu, the seed's own API (WebGPU) run natively: WGSL shaders
//! (`shaders/scene.wgsl`), `Depth24PlusStencil8`, and the seed's passes and pipeline states. It
//! shares the scene, its math and the asset loading with the Vulkan renderer, not its Vulkan code,
//! so a difference between the two images is a bug in one of them or a precision effect.

use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use image::{GrayImage, RgbaImage};
use wgpu::util::DeviceExt as _;

use crate::capture::{Capture, FrameTiming};
use crate::gpu_data::{
    DrawConstants, GroundVertex, MeshVertex, ShadingUniforms, GROUND_INDICES, GROUND_QUAD,
};
use crate::scene::{ClipMethod, DrawTransform, FrameState, Stage};
use crate::teapot::Mesh;
use crate::{Error, Result};

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The seed's four pipelines (and the unmasked reflection of parts 1 and 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum WgpuPipeline {
    Mask,
    ReflectedTeapot,
    ReflectedTeapotMasked,
    ReflectedTeapotDiscard,
    Ground,
    Teapot,
}

/// The states the pipelines differ in, in WebGPU's terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WgpuState {
    pub ground_shaders: bool,
    /// The discard method (WGSL's `DISCARD_BEHIND_PLANE` override).
    pub discard: bool,
    pub write_mask: wgpu::ColorWrites,
    pub blend: Option<wgpu::BlendState>,
    pub depth_write: bool,
    /// `None`: stencil test off. Otherwise compare and pass operation, both faces, ref 1.
    pub stencil: Option<(wgpu::CompareFunction, wgpu::StencilOperation)>,
}

const GROUND_BLEND: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::SrcAlpha,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
};

pub fn wgpu_state(pipeline: WgpuPipeline) -> WgpuState {
    use wgpu::{ColorWrites, CompareFunction, StencilOperation};
    match pipeline {
        WgpuPipeline::Mask => WgpuState {
            ground_shaders: true,
            discard: false,
            write_mask: ColorWrites::empty(),
            blend: None,
            depth_write: false,
            stencil: Some((CompareFunction::Always, StencilOperation::Replace)),
        },
        WgpuPipeline::ReflectedTeapot | WgpuPipeline::Teapot => WgpuState {
            ground_shaders: false,
            discard: false,
            write_mask: ColorWrites::ALL,
            blend: None,
            depth_write: true,
            stencil: None,
        },
        WgpuPipeline::ReflectedTeapotMasked | WgpuPipeline::ReflectedTeapotDiscard => WgpuState {
            ground_shaders: false,
            discard: pipeline == WgpuPipeline::ReflectedTeapotDiscard,
            write_mask: ColorWrites::ALL,
            blend: None,
            depth_write: true,
            stencil: Some((CompareFunction::Equal, StencilOperation::Keep)),
        },
        WgpuPipeline::Ground => WgpuState {
            ground_shaders: true,
            discard: false,
            write_mask: ColorWrites::ALL,
            blend: Some(GROUND_BLEND),
            depth_write: true,
            stencil: None,
        },
    }
}

const ALL_PIPELINES: [WgpuPipeline; 6] = [
    WgpuPipeline::Mask,
    WgpuPipeline::ReflectedTeapot,
    WgpuPipeline::ReflectedTeapotMasked,
    WgpuPipeline::ReflectedTeapotDiscard,
    WgpuPipeline::Ground,
    WgpuPipeline::Teapot,
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WgpuSettings {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// Read the stencil back (single-sample only: WebGPU cannot copy a multisampled texture).
    pub stencil_readback: bool,
}

/// Up to this many draws a frame, each with its slice of the draw uniforms.
const MAX_DRAWS: u64 = 8;

pub struct WgpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    settings: WgpuSettings,
    pipelines: HashMap<WgpuPipeline, wgpu::RenderPipeline>,
    shading_group: wgpu::BindGroup,
    draw_group: wgpu::BindGroup,
    shading_buffer: wgpu::Buffer,
    draw_buffer: wgpu::Buffer,
    alignment: u64,
    mesh_vertices: wgpu::Buffer,
    mesh_indices: wgpu::Buffer,
    mesh_index_count: u32,
    ground_vertices: wgpu::Buffer,
    ground_indices: wgpu::Buffer,
    multisampled: Option<wgpu::TextureView>,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
    depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
    color_readback: wgpu::Buffer,
    stencil_readback: Option<wgpu::Buffer>,
    timestamps: Option<WgpuTimestamps>,
    errors: Arc<Mutex<Vec<String>>>,
}

struct WgpuTimestamps {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
}

/// The scene's matrices map to Vulkan's clip space, y down. WebGPU's normalized device
/// coordinates point y up (wgpu flips the viewport for Vulkan itself), so the wgpu renderer negates
/// clip-space y. Depth (0..1) and w are the same in both, so the oblique near plane is unchanged.
fn webgpu_clip(draw: DrawTransform) -> DrawTransform {
    let flip_y = glam::Mat4::from_scale(glam::Vec3::new(1.0, -1.0, 1.0));
    DrawTransform {
        clip_from_model: flip_y * draw.clip_from_model,
        ..draw
    }
}

/// Bytes per row of a buffer copy, padded to WebGPU's 256-byte alignment.
fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

fn wgpu_error(what: &str, err: impl std::fmt::Display) -> Error {
    Error::Unsupported(format!("wgpu: {what}: {err}"))
}

/// The Vulkan adapters wgpu sees, optionally filtered by a name substring.
pub fn vulkan_adapters(instance: &wgpu::Instance, gpu: Option<&str>) -> Vec<wgpu::Adapter> {
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
    adapters
        .into_iter()
        .filter(|a| {
            gpu.is_none_or(|s| a.get_info().name.to_lowercase().contains(&s.to_lowercase()))
        })
        .collect()
}

impl WgpuRenderer {
    /// `overrides` replaces pipeline states (tests break one on purpose).
    pub fn new(
        gpu: Option<&str>,
        validation: bool,
        settings: WgpuSettings,
        mesh: &Mesh,
        texture: &RgbaImage,
        overrides: &[(WgpuPipeline, WgpuState)],
    ) -> Result<WgpuRenderer> {
        if settings.stencil_readback && settings.samples != 1 {
            return Err(Error::InvalidArgument(
                "wgpu reads the stencil back only at MSAA 1 (WebGPU cannot copy a multisampled texture)".into(),
            ));
        }
        // VALIDATION turns on wgpu's checks and the Khronos layer, whose messages wgpu-hal logs.
        // Not DEBUG: its shader debug info names WGSL as the OpSource language, which the
        // 1.3.239 layer of Debian 12 predates and rejects as invalid SPIR-V.
        let mut flags = wgpu::InstanceFlags::empty();
        if validation {
            flags |= wgpu::InstanceFlags::VALIDATION;
        }
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            flags,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = vulkan_adapters(&instance, gpu)
            .into_iter()
            .max_by_key(|a| match a.get_info().device_type {
                wgpu::DeviceType::DiscreteGpu => 4,
                wgpu::DeviceType::IntegratedGpu => 3,
                wgpu::DeviceType::VirtualGpu => 2,
                wgpu::DeviceType::Cpu => 1,
                wgpu::DeviceType::Other => 0,
            })
            .ok_or_else(|| {
                Error::Unsupported(match gpu {
                    Some(s) => format!("wgpu: no Vulkan adapter matches --gpu {s:?}"),
                    None => "wgpu: no Vulkan adapter".into(),
                })
            })?;
        let adapter_info = adapter.get_info();
        let sample_flags = adapter.get_texture_format_features(OUTPUT_FORMAT).flags;
        let depth_flags = adapter.get_texture_format_features(DEPTH_FORMAT).flags;
        if settings.samples != 1
            && !(sample_flags.sample_count_supported(settings.samples)
                && depth_flags.sample_count_supported(settings.samples))
        {
            return Err(Error::Unsupported(format!(
                "wgpu on {} does not support --msaa {}",
                adapter_info.name, settings.samples
            )));
        }
        let timestamps_available = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let required_features = if timestamps_available {
            wgpu::Features::TIMESTAMP_QUERY
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("planar-reflector"),
            required_features,
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| wgpu_error("cannot open the device", e))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |err: wgpu::Error| {
            if let Ok(mut errors) = sink.lock() {
                errors.push(err.to_string());
            }
        }));

        let shader = device.create_shader_module(wgpu::include_wgsl!("../shaders/scene.wgsl"));
        let alignment = device.limits().min_uniform_buffer_offset_alignment as u64;
        let shading_size = std::mem::size_of::<ShadingUniforms>() as u64;
        let draw_size = std::mem::size_of::<DrawConstants>() as u64;
        let shading_stride = shading_size.div_ceil(alignment) * alignment;
        let draw_stride = draw_size.div_ceil(alignment) * alignment;
        let shading_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shading"),
            size: 2 * shading_stride,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let draw_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("draws"),
            size: MAX_DRAWS * draw_stride,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_entry = |binding, size: u64| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: NonZeroU64::new(size),
            },
            count: None,
        };
        let shading_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shading"),
            entries: &[
                uniform_entry(0, shading_size),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("draw"),
            entries: &[uniform_entry(0, draw_size)],
        });

        // The ground texture, flipped in y on upload as the seed does.
        let (tw, th) = texture.dimensions();
        let flipped = crate::assets::rows_bottom_up(texture);
        let ground_texture = device.create_texture_with_data(
            &queue,
            &wgpu::TextureDescriptor {
                label: Some("ground"),
                size: wgpu::Extent3d {
                    width: tw,
                    height: th,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &flipped,
        );
        let ground_view = ground_texture.create_view(&Default::default());
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("ground"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        fn binding(buffer: &wgpu::Buffer, size: u64) -> wgpu::BindingResource<'_> {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer,
                offset: 0,
                size: NonZeroU64::new(size),
            })
        }
        let shading_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shading"),
            layout: &shading_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: binding(&shading_buffer, shading_size),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&ground_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("draw"),
            layout: &draw_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: binding(&draw_buffer, draw_size),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&shading_layout), Some(&draw_layout)],
            immediate_size: 0,
        });

        let mut pipelines = HashMap::new();
        for id in ALL_PIPELINES {
            let state = overrides
                .iter()
                .find(|(o, _)| *o == id)
                .map_or_else(|| wgpu_state(id), |(_, s)| *s);
            pipelines.insert(
                id,
                create_pipeline(&device, &layout, &shader, state, settings.samples),
            );
        }

        let vertex_buffer = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let mesh_vertices = vertex_buffer(
            "mesh vertices",
            bytemuck::cast_slice(&mesh.vertices),
            wgpu::BufferUsages::VERTEX,
        );
        let mesh_indices = vertex_buffer(
            "mesh indices",
            bytemuck::cast_slice(&mesh.indices),
            wgpu::BufferUsages::INDEX,
        );
        let ground_vertices = vertex_buffer(
            "ground vertices",
            bytemuck::cast_slice(&GROUND_QUAD),
            wgpu::BufferUsages::VERTEX,
        );
        // Index buffers are padded to 4 bytes in WebGPU.
        let mut ground_index_bytes = bytemuck::cast_slice::<u16, u8>(&GROUND_INDICES).to_vec();
        ground_index_bytes.resize(ground_index_bytes.len().div_ceil(4) * 4, 0);
        let ground_indices = vertex_buffer(
            "ground indices",
            &ground_index_bytes,
            wgpu::BufferUsages::INDEX,
        );

        let size = wgpu::Extent3d {
            width: settings.width,
            height: settings.height,
            depth_or_array_layers: 1,
        };
        let target = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let output = target(
            "output",
            OUTPUT_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let output_view = output.create_view(&Default::default());
        let multisampled = (settings.samples > 1).then(|| {
            target(
                "multisampled colour",
                OUTPUT_FORMAT,
                settings.samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let mut depth_usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if settings.stencil_readback {
            depth_usage |= wgpu::TextureUsages::COPY_SRC;
        }
        let depth = target("depth-stencil", DEPTH_FORMAT, settings.samples, depth_usage);
        let depth_view = depth.create_view(&Default::default());
        let readback = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        };
        let rows = settings.height as u64;
        let color_readback = readback(
            "colour read-back",
            padded_row(settings.width * 4) as u64 * rows,
        );
        let stencil_readback = settings.stencil_readback.then(|| {
            readback(
                "stencil read-back",
                padded_row(settings.width) as u64 * rows,
            )
        });
        let timestamps = timestamps_available.then(|| WgpuTimestamps {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("frame timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: readback("timestamp read-back", 16),
            period_ns: queue.get_timestamp_period(),
        });

        Ok(WgpuRenderer {
            device,
            queue,
            adapter_info,
            settings,
            pipelines,
            shading_group,
            draw_group,
            shading_buffer,
            draw_buffer,
            alignment,
            mesh_vertices,
            mesh_indices,
            mesh_index_count: mesh.indices.len() as u32,
            ground_vertices,
            ground_indices,
            multisampled,
            output,
            output_view,
            depth,
            depth_view,
            color_readback,
            stencil_readback,
            timestamps,
            errors,
        })
    }

    /// wgpu validation errors reported so far (Vulkan layer messages go to the log).
    pub fn errors(&self) -> Vec<String> {
        self.errors.lock().map(|e| e.clone()).unwrap_or_default()
    }

    fn stride(&self, size: usize) -> u64 {
        (size as u64).div_ceil(self.alignment) * self.alignment
    }

    /// Renders a prepared frame and reads it back.
    pub fn render_frame(&mut self, frame: &FrameState) -> Result<Capture> {
        let started = Instant::now();
        let shading_stride = self.stride(std::mem::size_of::<ShadingUniforms>());
        let draw_stride = self.stride(std::mem::size_of::<DrawConstants>());
        self.queue.write_buffer(
            &self.shading_buffer,
            0,
            bytemuck::bytes_of(&frame.real_shading),
        );
        self.queue.write_buffer(
            &self.shading_buffer,
            shading_stride,
            bytemuck::bytes_of(&frame.mirrored_shading),
        );

        // The frame's draws, in order, each (pass, pipeline, world, draw, ground?).
        use WgpuPipeline::*;
        // WebGPU has no clip distances: the discard method stands in for them.
        let method = frame.clip_method(false);
        let reflected = frame.reflected_draw(method);
        let clipped_reflection = match method {
            Some(ClipMethod::Discard | ClipMethod::ClipDistance) => ReflectedTeapotDiscard,
            _ => ReflectedTeapotMasked,
        };
        let mut passes: Vec<Vec<(WgpuPipeline, usize, DrawTransform, bool)>> = Vec::new();
        let ground = |p| (p, 0, frame.ground, true);
        let teapot = (Teapot, 0, frame.teapot, false);
        let mirror = |p| reflected.map(|d| (p, 1, d, false));
        match frame.stage {
            Stage::Mirror => passes.push(
                mirror(ReflectedTeapot)
                    .into_iter()
                    .chain([teapot])
                    .collect(),
            ),
            Stage::Blend => passes.push(
                mirror(ReflectedTeapot)
                    .into_iter()
                    .chain([ground(Ground), teapot])
                    .collect(),
            ),
            Stage::Stencil => passes.push(
                [ground(Mask)]
                    .into_iter()
                    .chain(mirror(ReflectedTeapotMasked))
                    .chain([ground(Ground), teapot])
                    .collect(),
            ),
            Stage::Oblique => {
                passes.push(
                    [ground(Mask)]
                        .into_iter()
                        .chain(mirror(clipped_reflection))
                        .collect(),
                );
                passes.push(vec![ground(Ground), teapot]);
            }
        }
        let mut slot = 0u64;
        for pass in &passes {
            for (_, _, draw, _) in pass {
                let constants = DrawConstants::from(webgpu_clip(*draw));
                self.queue.write_buffer(
                    &self.draw_buffer,
                    slot * draw_stride,
                    bytemuck::bytes_of(&constants),
                );
                slot += 1;
            }
        }
        assert!(slot <= MAX_DRAWS);

        let mut encoder = self.device.create_command_encoder(&Default::default());
        let c = frame.clear_color;
        let clear = wgpu::Color {
            r: c[0] as f64,
            g: c[1] as f64,
            b: c[2] as f64,
            a: c[3] as f64,
        };
        let pass_count = passes.len();
        let mut slot = 0u64;
        for (index, pass) in passes.iter().enumerate() {
            let first = index == 0;
            let last = index + 1 == pass_count;
            let (view, resolve_target) = match &self.multisampled {
                Some(ms) => (ms, last.then_some(&self.output_view)),
                None => (&self.output_view, None),
            };
            let timestamp_writes =
                self.timestamps
                    .as_ref()
                    .map(|t| wgpu::RenderPassTimestampWrites {
                        query_set: &t.queries,
                        beginning_of_pass_write_index: first.then_some(0),
                        end_of_pass_write_index: last.then_some(1),
                    });
            let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(if first {
                    "reflection pass"
                } else {
                    "composition pass"
                }),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: if first {
                            wgpu::LoadOp::Clear(clear)
                        } else {
                            wgpu::LoadOp::Load
                        },
                        store: if last && self.multisampled.is_some() {
                            wgpu::StoreOp::Discard
                        } else {
                            wgpu::StoreOp::Store
                        },
                    },
                })],
                // Part 4: the second pass clears depth and loads the stencil of the first.
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: Some(wgpu::Operations {
                        load: if first {
                            wgpu::LoadOp::Clear(0)
                        } else {
                            wgpu::LoadOp::Load
                        },
                        store: wgpu::StoreOp::Store,
                    }),
                }),
                timestamp_writes,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            rpass.set_stencil_reference(1);
            rpass.set_bind_group(1, &self.draw_group, &[0]);
            for &(pipeline, world, _, is_ground) in pass {
                rpass.set_pipeline(&self.pipelines[&pipeline]);
                rpass.set_bind_group(
                    0,
                    &self.shading_group,
                    &[(world as u64 * shading_stride) as u32],
                );
                rpass.set_bind_group(1, &self.draw_group, &[(slot * draw_stride) as u32]);
                slot += 1;
                if is_ground {
                    rpass.set_vertex_buffer(0, self.ground_vertices.slice(..));
                    rpass
                        .set_index_buffer(self.ground_indices.slice(..), wgpu::IndexFormat::Uint16);
                    rpass.draw_indexed(0..GROUND_INDICES.len() as u32, 0, 0..1);
                } else {
                    rpass.set_vertex_buffer(0, self.mesh_vertices.slice(..));
                    rpass.set_index_buffer(self.mesh_indices.slice(..), wgpu::IndexFormat::Uint32);
                    rpass.draw_indexed(0..self.mesh_index_count, 0, 0..1);
                }
            }
        }

        let (w, h) = (self.settings.width, self.settings.height);
        let extent = wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        };
        let copy = |encoder: &mut wgpu::CommandEncoder, texture, aspect, buffer, row| {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(h),
                    },
                },
                extent,
            );
        };
        copy(
            &mut encoder,
            &self.output,
            wgpu::TextureAspect::All,
            &self.color_readback,
            padded_row(w * 4),
        );
        if let Some(stencil) = &self.stencil_readback {
            copy(
                &mut encoder,
                &self.depth,
                wgpu::TextureAspect::StencilOnly,
                stencil,
                padded_row(w),
            );
        }
        if let Some(t) = &self.timestamps {
            encoder.resolve_query_set(&t.queries, 0..2, &t.resolve, 0);
            encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, 16);
        }
        self.queue.submit([encoder.finish()]);
        let cpu_ms = started.elapsed().as_secs_f64() * 1e3;

        let color = read_rows(&self.device, &self.color_readback, w * 4, h)?;
        let color = RgbaImage::from_raw(w, h, color).expect("colour read-back size");
        let stencil = match &self.stencil_readback {
            Some(buffer) => Some(
                GrayImage::from_raw(w, h, read_rows(&self.device, buffer, w, h)?)
                    .expect("stencil read-back size"),
            ),
            None => None,
        };
        let gpu_ms = match &self.timestamps {
            Some(t) => {
                let bytes = read_rows(&self.device, &t.readback, 16, 1)?;
                let ticks: [u64; 2] = bytemuck::pod_read_unaligned(&bytes);
                Some(ticks[1].wrapping_sub(ticks[0]) as f64 * t.period_ns as f64 * 1e-6)
            }
            None => None,
        };
        let errors = self.errors();
        if let Some(first) = errors.first() {
            return Err(wgpu_error("validation error", first));
        }
        Ok(Capture {
            color,
            stencil,
            timing: FrameTiming {
                cpu_ms,
                frame_ms: started.elapsed().as_secs_f64() * 1e3,
                gpu_ms,
                passes: None,
            },
        })
    }
}

/// Maps `buffer`, copies out `height` rows of `row_bytes` (dropping the row padding), unmaps.
fn read_rows(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    row_bytes: u32,
    height: u32,
) -> Result<Vec<u8>> {
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        let _ = sender.send(result);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| wgpu_error("waiting for the frame", e))?;
    receiver
        .recv()
        .map_err(|e| wgpu_error("mapping the read-back buffer", e))?
        .map_err(|e| wgpu_error("mapping the read-back buffer", e))?;
    let padded = if height == 1 {
        row_bytes as usize
    } else {
        padded_row(row_bytes) as usize
    };
    let mut out = Vec::with_capacity(row_bytes as usize * height as usize);
    {
        let mapped = slice
            .get_mapped_range()
            .map_err(|e| wgpu_error("reading the read-back buffer", e))?;
        for row in 0..height as usize {
            out.extend_from_slice(&mapped[row * padded..row * padded + row_bytes as usize]);
        }
    }
    buffer.unmap();
    Ok(out)
}

fn create_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    state: WgpuState,
    samples: u32,
) -> wgpu::RenderPipeline {
    let (vs, fs, stride, second) = if state.ground_shaders {
        (
            "vs_ground",
            "fs_ground",
            std::mem::size_of::<GroundVertex>(),
            wgpu::VertexFormat::Float32x2,
        )
    } else {
        (
            "vs_mesh",
            "fs_mesh",
            std::mem::size_of::<MeshVertex>(),
            wgpu::VertexFormat::Float32x3,
        )
    };
    let attributes = [
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x3,
            offset: 0,
            shader_location: 0,
        },
        wgpu::VertexAttribute {
            format: second,
            offset: 12,
            shader_location: 1,
        },
    ];
    let stencil_face = match state.stencil {
        Some((compare, pass_op)) => wgpu::StencilFaceState {
            compare,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op,
        },
        None => wgpu::StencilFaceState::IGNORE,
    };
    let write_mask = match state.stencil {
        Some((_, wgpu::StencilOperation::Keep)) | None => 0,
        Some(_) => 0xff,
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: stride as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(state.depth_write),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: wgpu::StencilState {
                front: stencil_face,
                back: stencil_face,
                read_mask: 0xff,
                write_mask,
            },
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(fs),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: if state.discard {
                    &[("DISCARD_BEHIND_PLANE", 1.0)]
                } else {
                    &[]
                },
                ..Default::default()
            },
            targets: &[Some(wgpu::ColorTargetState {
                format: OUTPUT_FORMAT,
                blend: state.blend,
                write_mask: state.write_mask,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}
