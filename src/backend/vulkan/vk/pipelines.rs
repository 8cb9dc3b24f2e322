//! The scene's pipelines, made from the plan's table of states (`crate::plan::states`): one per
//! [`PipelineId`], created against the single-pass render pass and used in every pass, since all
//! four are compatible (same attachments' formats and samples, one subpass each, for which
//! Vulkan ignores the resolve attachments in compatibility).

use std::io::Cursor;

use ash::vk;

use super::Context;
use crate::error::VkResultExt;
use crate::gpu_data::{GroundVertex, MeshVertex};
use crate::plan::states::{
    states_with, DepthTest, PipelineId, PipelineState, Shaders, StencilCompare, StencilOp,
};
use crate::{Error, Result};

/// The pipelines, indexed by [`PipelineId::index`]; null where the device lacks what one needs
/// (clip distances).
pub type Pipelines = [vk::Pipeline; PipelineId::ALL.len()];

/// Set 0: binding 0 the world block (dynamic offset: the real world, or the mirror world with the
/// ordinary or the oblique projection), binding 1 the ground texture, binding 2 the frame's
/// objects (a storage buffer, one per frame in flight), binding 3 the texture method's
/// reflection texture, binding 4 the object each mesh draw's instance draws (listed by the CPU,
/// or compacted by the GPU's culling). No push constants: per-draw data is the instance range of an instanced
/// draw.
pub struct PipelineLayout {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
}

impl PipelineLayout {
    /// No layout: a placeholder for an owner under construction; `destroy` ignores it.
    pub fn null() -> PipelineLayout {
        PipelineLayout {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
        }
    }

    pub fn new(ctx: &Context) -> Result<PipelineLayout> {
        let bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            vk::DescriptorSetLayoutBinding::default()
                .binding(2)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX),
            vk::DescriptorSetLayoutBinding::default()
                .binding(3)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            vk::DescriptorSetLayoutBinding::default()
                .binding(4)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX),
        ];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create infos; destroyed in `destroy`.
        unsafe {
            let set_layout = ctx
                .device
                .create_descriptor_set_layout(&info, None)
                .named("vkCreateDescriptorSetLayout")?;
            let set_layouts = [set_layout];
            let layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
            match ctx.device.create_pipeline_layout(&layout_info, None) {
                Ok(layout) => Ok(PipelineLayout { set_layout, layout }),
                Err(err) => {
                    ctx.device.destroy_descriptor_set_layout(set_layout, None);
                    Err(Error::Vulkan {
                        call: "vkCreatePipelineLayout",
                        result: err,
                    })
                }
            }
        }
    }

    pub fn destroy(&self, ctx: &Context) {
        // SAFETY: no pipeline or set of this layout is in use.
        unsafe {
            ctx.device.destroy_pipeline_layout(self.layout, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

struct ShaderModules {
    mesh_clip_vert: vk::ShaderModule,
    mesh_vert: vk::ShaderModule,
    mesh_frag: vk::ShaderModule,
    ground_vert: vk::ShaderModule,
    ground_frag: vk::ShaderModule,
    clear_vert: vk::ShaderModule,
    clear_frag: vk::ShaderModule,
}

pub(crate) fn shader_module(ctx: &Context, spirv: &[u8]) -> Result<vk::ShaderModule> {
    let words = ash::util::read_spv(&mut Cursor::new(spirv)).expect("build.rs writes valid SPIR-V");
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    // SAFETY: valid SPIR-V from shaderc.
    Ok(unsafe {
        ctx.device
            .create_shader_module(&info, None)
            .named("vkCreateShaderModule")?
    })
}

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}
pub(crate) use spirv;

impl ShaderModules {
    fn new(ctx: &Context) -> Result<ShaderModules> {
        let mut modules = Vec::with_capacity(7);
        for spirv in [
            &spirv!("mesh_clip.vert")[..],
            &spirv!("mesh.vert")[..],
            &spirv!("mesh.frag")[..],
            &spirv!("ground.vert")[..],
            &spirv!("ground.frag")[..],
            &spirv!("clear.vert")[..],
            &spirv!("clear.frag")[..],
        ] {
            match shader_module(ctx, spirv) {
                Ok(module) => modules.push(module),
                Err(err) => {
                    for module in modules {
                        // SAFETY: unused module.
                        unsafe { ctx.device.destroy_shader_module(module, None) };
                    }
                    return Err(err);
                }
            }
        }
        Ok(ShaderModules {
            mesh_clip_vert: modules[0],
            mesh_vert: modules[1],
            mesh_frag: modules[2],
            ground_vert: modules[3],
            ground_frag: modules[4],
            clear_vert: modules[5],
            clear_frag: modules[6],
        })
    }

    fn destroy(&self, ctx: &Context) {
        for module in [
            self.mesh_clip_vert,
            self.mesh_vert,
            self.mesh_frag,
            self.ground_vert,
            self.ground_frag,
            self.clear_vert,
            self.clear_frag,
        ] {
            // SAFETY: pipelines keep no reference to their modules once created.
            unsafe { ctx.device.destroy_shader_module(module, None) };
        }
    }
}

/// Creates every pipeline of the table against `render_pass` (any pass of the frame: they are
/// compatible). `overrides` replaces table entries: tests break a state on purpose to prove they
/// notice. On failure nothing is left behind.
pub fn create_pipelines(
    ctx: &Context,
    layout: &PipelineLayout,
    render_pass: vk::RenderPass,
    samples: vk::SampleCountFlags,
    overrides: &[(PipelineId, PipelineState)],
) -> Result<Pipelines> {
    let modules = ShaderModules::new(ctx)?;
    let states = states_with(overrides);
    let mut pipelines: Pipelines = [vk::Pipeline::null(); PipelineId::ALL.len()];
    let mut result = Ok(());
    for id in PipelineId::ALL {
        if id.uses_clip_distance() && !ctx.shader_clip_distance {
            continue;
        }
        match create_pipeline(
            ctx,
            layout,
            &modules,
            render_pass,
            samples,
            states[id.index()],
        ) {
            Ok(pipeline) => pipelines[id.index()] = pipeline,
            Err(err) => {
                result = Err(err);
                break;
            }
        }
    }
    modules.destroy(ctx);
    if let Err(err) = result {
        destroy_pipelines(ctx, &pipelines);
        return Err(err);
    }
    Ok(pipelines)
}

pub fn destroy_pipelines(ctx: &Context, pipelines: &Pipelines) {
    for &pipeline in pipelines {
        // SAFETY: no command buffer that uses it is pending; null handles are ignored.
        unsafe { ctx.device.destroy_pipeline(pipeline, None) };
    }
}

/// The states left dynamic, set while recording: the viewport, the scissor and the stencil
/// reference.
const DYNAMIC_STATES: [vk::DynamicState; 3] = [
    vk::DynamicState::VIEWPORT,
    vk::DynamicState::SCISSOR,
    vk::DynamicState::STENCIL_REFERENCE,
];

/// Creates one pipeline of the table: `state`'s shaders, vertex layout and fixed-function states,
/// with the viewport, scissor and stencil reference left dynamic.
fn create_pipeline(
    ctx: &Context,
    layout: &PipelineLayout,
    modules: &ShaderModules,
    render_pass: vk::RenderPass,
    samples: vk::SampleCountFlags,
    state: PipelineState,
) -> Result<vk::Pipeline> {
    // Fragment constant 0 (a 32-bit bool): mesh.frag's DISCARD_BEHIND_PLANE, ground.frag's
    // SAMPLE_REFLECTION.
    let discard = [u32::from(matches!(
        state.shaders,
        Shaders::MeshDiscard | Shaders::MirrorSampled
    ))];
    let entries = [vk::SpecializationMapEntry {
        constant_id: 0,
        offset: 0,
        size: 4,
    }];
    let specialization = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(bytemuck::cast_slice(&discard));
    let stages = shader_stages(modules, state.shaders, &specialization);
    let (bindings, attributes) = vertex_layout(state.shaders);
    // The clear's triangle comes from the vertex index alone.
    let vertex_input = if state.shaders == Shaders::MirrorClear {
        vk::PipelineVertexInputStateCreateInfo::default()
    } else {
        vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes)
    };
    let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let rasterization = rasterization_state(state.mirrored);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
    let depth_stencil = depth_stencil_state(&state);
    let blend = [blend_attachment(&state)];
    let color_blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&DYNAMIC_STATES);
    let info = [vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&rasterization)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth_stencil)
        .color_blend_state(&color_blend)
        .dynamic_state(&dynamic)
        .layout(layout.layout)
        .render_pass(render_pass)
        .subpass(0)];
    // SAFETY: every state struct lives until the call returns.
    let pipelines = unsafe {
        ctx.device
            .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
            .map_err(|(_, result)| Error::Vulkan {
                call: "vkCreateGraphicsPipelines",
                result,
            })?
    };
    Ok(pipelines[0])
}

/// The vertex and fragment stages that draw `shaders`, the fragment one specialized.
fn shader_stages<'a>(
    modules: &ShaderModules,
    shaders: Shaders,
    specialization: &'a vk::SpecializationInfo<'a>,
) -> [vk::PipelineShaderStageCreateInfo<'a>; 2] {
    let (vert, frag) = match shaders {
        Shaders::Mesh | Shaders::MeshDiscard => (modules.mesh_vert, modules.mesh_frag),
        Shaders::MeshClipDistance => (modules.mesh_clip_vert, modules.mesh_frag),
        Shaders::Mirror | Shaders::MirrorSampled => (modules.ground_vert, modules.ground_frag),
        Shaders::MirrorClear => (modules.clear_vert, modules.clear_frag),
    };
    [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main")
            .specialization_info(specialization),
    ]
}

/// The vertex buffer binding and attributes `shaders` read: the position, then the mesh's normal
/// or the ground's texture coordinate.
fn vertex_layout(
    shaders: Shaders,
) -> (
    [vk::VertexInputBindingDescription; 1],
    [vk::VertexInputAttributeDescription; 2],
) {
    let (stride, second_format, second_offset) = match shaders {
        Shaders::Mesh | Shaders::MeshClipDistance | Shaders::MeshDiscard => (
            std::mem::size_of::<MeshVertex>(),
            vk::Format::R32G32B32_SFLOAT,
            std::mem::offset_of!(MeshVertex, normal),
        ),
        Shaders::Mirror | Shaders::MirrorSampled | Shaders::MirrorClear => (
            std::mem::size_of::<GroundVertex>(),
            vk::Format::R32G32_SFLOAT,
            std::mem::offset_of!(GroundVertex, uv),
        ),
    };
    let bindings = [vk::VertexInputBindingDescription::default()
        .binding(0)
        .stride(stride as u32)
        .input_rate(vk::VertexInputRate::VERTEX)];
    let attributes = [
        vk::VertexInputAttributeDescription::default()
            .location(0)
            .binding(0)
            .format(vk::Format::R32G32B32_SFLOAT)
            .offset(0),
        vk::VertexInputAttributeDescription::default()
            .location(1)
            .binding(0)
            .format(second_format)
            .offset(second_offset as u32),
    ];
    (bindings, attributes)
}

/// Filled triangles without culling; `mirrored` draws see the mirror image, whose front faces
/// are clockwise.
fn rasterization_state(mirrored: bool) -> vk::PipelineRasterizationStateCreateInfo<'static> {
    vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(if mirrored {
            vk::FrontFace::CLOCKWISE
        } else {
            vk::FrontFace::COUNTER_CLOCKWISE
        })
        .line_width(1.0)
}

/// The depth test and write of `state`, and its stencil test, the same for both faces.
fn depth_stencil_state(state: &PipelineState) -> vk::PipelineDepthStencilStateCreateInfo<'static> {
    let stencil = stencil_op_state(state);
    vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(state.depth_write)
        .depth_compare_op(match state.depth_test {
            DepthTest::Less => vk::CompareOp::LESS,
            DepthTest::Always => vk::CompareOp::ALWAYS,
        })
        .stencil_test_enable(state.stencil.ops().is_some())
        .front(stencil)
        .back(stencil)
}

/// The stencil ops of `state` in Vulkan's terms (defaults where it has no stencil test).
fn stencil_op_state(state: &PipelineState) -> vk::StencilOpState {
    // The reference is dynamic: each draw sets its own.
    state
        .stencil
        .ops()
        .map_or_else(vk::StencilOpState::default, |ops| {
            let pass_op = match ops.pass {
                StencilOp::Keep => vk::StencilOp::KEEP,
                StencilOp::Replace => vk::StencilOp::REPLACE,
                StencilOp::Increment => vk::StencilOp::INCREMENT_AND_CLAMP,
                StencilOp::Decrement => vk::StencilOp::DECREMENT_AND_CLAMP,
            };
            vk::StencilOpState {
                fail_op: vk::StencilOp::KEEP,
                pass_op,
                depth_fail_op: vk::StencilOp::KEEP,
                compare_op: match ops.compare {
                    StencilCompare::Always => vk::CompareOp::ALWAYS,
                    StencilCompare::Equal => vk::CompareOp::EQUAL,
                },
                compare_mask: ops.compare_mask,
                write_mask: ops.write_mask,
                reference: 0,
            }
        })
}

/// The colour attachment's blending (source alpha over, where `state` blends) and write mask.
fn blend_attachment(state: &PipelineState) -> vk::PipelineColorBlendAttachmentState {
    vk::PipelineColorBlendAttachmentState {
        blend_enable: state.blend.into(),
        src_color_blend_factor: vk::BlendFactor::SRC_ALPHA,
        dst_color_blend_factor: vk::BlendFactor::ONE_MINUS_SRC_ALPHA,
        color_blend_op: vk::BlendOp::ADD,
        src_alpha_blend_factor: vk::BlendFactor::ONE,
        dst_alpha_blend_factor: vk::BlendFactor::ONE_MINUS_SRC_ALPHA,
        alpha_blend_op: vk::BlendOp::ADD,
        color_write_mask: if state.color_write {
            vk::ColorComponentFlags::RGBA
        } else {
            vk::ColorComponentFlags::empty()
        },
    }
}
