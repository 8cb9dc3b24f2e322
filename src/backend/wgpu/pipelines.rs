//! The plan's pipeline states ([`crate::plan::states`]) in WebGPU's terms: one render pipeline
//! per [`PipelineId`], all sharing one bind group layout. There is no state table here; every
//! pipeline is a translation of its [`PipelineState`].

use std::num::NonZeroU64;

use crate::gpu_data::{GroundVertex, InstanceData, MeshVertex, WorldUniforms};
use crate::plan::states::{states_with, StencilCompare, StencilOp};
use crate::plan::{DepthTest, PipelineId, PipelineState, Shaders, StencilUse};

use super::indirect::IndirectBase;
use super::DEPTH_FORMAT;
use wgpu::VertexFormat::{Float32x2, Float32x3};

/// Indexed by [`PipelineId::index`]. `ReflectedClipDistance` and `LevelClipDistance` have none:
/// WebGPU has no clip distances, and a plan built with `clip_distance: false` never names them.
pub(super) type Pipelines = [Option<wgpu::RenderPipeline>; PipelineId::ALL.len()];

/// The frame's one bind group: 0 the world block (dynamic offset), 1 the ground texture, 2 the
/// instances, 3 the ground sampler, 4 and 5 the texture method's reflection texture and its
/// sampler, 6 the drawn instances, 7 a culled draw's command slot (`shaders/scene.wgsl`).
pub(super) fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let size = |bytes: usize| NonZeroU64::new(bytes as u64);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("frame"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: size(std::mem::size_of::<WorldUniforms>()),
                },
                count: None,
            },
            texture_entry(1),
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: size(std::mem::size_of::<InstanceData>()),
                },
                count: None,
            },
            sampler_entry(3),
            texture_entry(4),
            sampler_entry(5),
            super::compute_passes::storage_entry(6, wgpu::ShaderStages::VERTEX, true),
            // A culled draw's command slot (`indirect`), by dynamic offset.
            wgpu::BindGroupLayoutEntry {
                binding: 7,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: NonZeroU64::new(super::indirect::SLOT_BINDING_SIZE),
                },
                count: None,
            },
        ],
    })
}

/// A filterable 2D texture read by the fragment stage.
pub(super) fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A filtering sampler for the fragment stage.
pub(super) fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// Every pipeline the plan can name, from the table with `overrides` applied, drawing into
/// `target`: a colour format and a sample count.
pub(super) fn create_pipelines(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    (target, base): ((wgpu::TextureFormat, u32), IndirectBase),
    overrides: &[(PipelineId, PipelineState)],
) -> Pipelines {
    let states = states_with(overrides);
    let shaders = (layout, shader, base);
    PipelineId::ALL.map(|id| {
        (!id.uses_clip_distance())
            .then(|| create_pipeline(device, shaders, states[id.index()], target))
    })
}

/// Whether the fragment stage discards behind the clip plane. A state asking for clip distances
/// (only an override can) gets the discard method, WebGPU's stand-in for them.
fn discards(shaders: Shaders) -> bool {
    matches!(shaders, Shaders::MeshDiscard | Shaders::MeshClipDistance)
}

/// Source alpha over one minus source alpha; alpha: one over one minus source alpha.
const BLEND: wgpu::BlendState = wgpu::BlendState {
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

fn color_target(state: &PipelineState, format: wgpu::TextureFormat) -> wgpu::ColorTargetState {
    wgpu::ColorTargetState {
        format,
        blend: state.blend.then_some(BLEND),
        write_mask: if state.color_write {
            wgpu::ColorWrites::ALL
        } else {
            wgpu::ColorWrites::empty()
        },
    }
}

/// Both faces alike (nothing is culled); the reference is each draw's.
fn stencil_state(stencil: StencilUse) -> wgpu::StencilState {
    let Some(ops) = stencil.ops() else {
        return wgpu::StencilState::default();
    };
    let face = wgpu::StencilFaceState {
        compare: match ops.compare {
            StencilCompare::Always => wgpu::CompareFunction::Always,
            StencilCompare::Equal => wgpu::CompareFunction::Equal,
        },
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op: wgpu::StencilOperation::Keep,
        pass_op: match ops.pass {
            StencilOp::Keep => wgpu::StencilOperation::Keep,
            StencilOp::Replace => wgpu::StencilOperation::Replace,
            StencilOp::Increment => wgpu::StencilOperation::IncrementClamp,
            StencilOp::Decrement => wgpu::StencilOperation::DecrementClamp,
        },
    };
    wgpu::StencilState {
        front: face,
        back: face,
        read_mask: ops.compare_mask,
        write_mask: ops.write_mask,
    }
}

fn depth_stencil(state: &PipelineState) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(state.depth_write),
        depth_compare: Some(match state.depth_test {
            DepthTest::Less => wgpu::CompareFunction::Less,
            DepthTest::Always => wgpu::CompareFunction::Always,
        }),
        stencil: stencil_state(state.stencil),
        bias: Default::default(),
    }
}

/// A pipeline's entry points and its vertex layout's stride, second attribute's format and
/// offset (the first is the position at 0).
struct Stages {
    vs: &'static str,
    fs: &'static str,
    stride: usize,
    second: (wgpu::VertexFormat, usize),
}

/// The entry points and vertex layout of `shaders`: a mirror's quad (position, uv), its
/// screen-wide clear (the same layout, unused: no buffers) or a mesh (position, normal).
fn stages(shaders: Shaders) -> Stages {
    let (vs, fs) = match shaders {
        Shaders::MirrorClear => ("vs_clear", "fs_clear"),
        Shaders::Mirror | Shaders::MirrorSampled => ("vs_ground", "fs_ground"),
        _ => ("vs_mesh", "fs_mesh"),
    };
    let (stride, second) = match vs {
        "vs_mesh" => (
            std::mem::size_of::<MeshVertex>(),
            (Float32x3, std::mem::offset_of!(MeshVertex, normal)),
        ),
        _ => (
            std::mem::size_of::<GroundVertex>(),
            (Float32x2, std::mem::offset_of!(GroundVertex, uv)),
        ),
    };
    Stages {
        vs,
        fs,
        stride,
        second,
    }
}

fn create_pipeline(
    device: &wgpu::Device,
    (layout, shader, base): (&wgpu::PipelineLayout, &wgpu::ShaderModule, IndirectBase),
    state: PipelineState,
    (format, samples): (wgpu::TextureFormat, u32),
) -> wgpu::RenderPipeline {
    let clear = state.shaders == Shaders::MirrorClear;
    let Stages {
        vs,
        fs,
        stride,
        second: (second, second_offset),
    } = stages(state.shaders);
    let attributes = [
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x3,
            offset: 0,
            shader_location: 0,
        },
        wgpu::VertexAttribute {
            format: second,
            offset: second_offset as u64,
            shader_location: 1,
        },
    ];
    let constants: &[(&str, f64)] = if discards(state.shaders) {
        &[("DISCARD_BEHIND_PLANE", 1.0)]
    } else if state.shaders == Shaders::MirrorSampled {
        &[("SAMPLE_REFLECTION", 1.0)]
    } else {
        &[]
    };
    // The clear's triangle comes from the vertex index alone.
    let buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: stride as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &attributes,
    })];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(vs),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &base.constants()[1..],
                ..Default::default()
            },
            buffers: &buffers[..usize::from(!clear)],
        },
        // No culling (see `PipelineState`); the winding sets the facing two-sided shading uses.
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: if state.mirrored {
                wgpu::FrontFace::Cw
            } else {
                wgpu::FrontFace::Ccw
            },
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(depth_stencil(&state)),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(fs),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            targets: &[Some(color_target(&state, format))],
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::state_of;

    const OUTPUT: wgpu::TextureFormat = crate::backend::wgpu::OUTPUT_FORMAT;

    #[test]
    fn the_mask_writes_stencil_and_nothing_else() {
        let mask = state_of(PipelineId::Mask);
        let stencil = stencil_state(mask.stencil);
        assert_eq!(stencil.front, stencil.back);
        assert_eq!(stencil.front.compare, wgpu::CompareFunction::Always);
        assert_eq!(stencil.front.pass_op, wgpu::StencilOperation::Replace);
        assert_eq!(stencil.write_mask, 0xff);
        assert_eq!(
            color_target(&mask, OUTPUT).write_mask,
            wgpu::ColorWrites::empty()
        );
        assert_eq!(depth_stencil(&mask).depth_write_enabled, Some(false));
    }

    #[test]
    fn the_masked_reflection_tests_equal_and_writes_no_stencil() {
        let stencil = stencil_state(state_of(PipelineId::ReflectedMasked).stencil);
        assert_eq!(stencil.back.compare, wgpu::CompareFunction::Equal);
        assert_eq!(stencil.back.pass_op, wgpu::StencilOperation::Keep);
        assert_eq!(stencil.write_mask, 0);
        assert_eq!(stencil.read_mask, 0x0F);
        assert!(stencil.is_enabled());
        assert!(!stencil_state(StencilUse::Off).is_enabled());
    }

    #[test]
    fn only_the_ground_blends_and_only_discard_pipelines_discard() {
        for id in PipelineId::ALL {
            let state = state_of(id);
            assert_eq!(
                color_target(&state, OUTPUT).blend.is_some(),
                matches!(
                    id,
                    PipelineId::MirrorBlended | PipelineId::MirrorLeave | PipelineId::MirrorBack
                )
            );
            assert_eq!(
                discards(state.shaders),
                matches!(
                    id,
                    PipelineId::ReflectedDiscard
                        | PipelineId::ReflectedClipDistance
                        | PipelineId::LevelDiscard
                        | PipelineId::LevelClipDistance
                )
            );
        }
    }
}
