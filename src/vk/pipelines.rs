//! The scene's pipelines as a table of the states that differ between them.

use std::collections::HashMap;
use std::io::Cursor;

use ash::vk;

use super::passes::PassKind;
use super::Context;
use crate::gpu_data::{DrawConstants, GroundVertex, MeshVertex};
use crate::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PipelineId {
    /// The ground into stencil only: marks where the mirror is.
    Mask,
    /// The reflected teapot everywhere (stages 1 and 2).
    ReflectedTeapot,
    /// The reflected teapot where the mask is (stages 3 and 4).
    ReflectedTeapotMasked,
    /// Stage 4's fallbacks: clipped at the plane by `gl_ClipDistance`, or by `discard`.
    ReflectedTeapotClipDistance,
    ReflectedTeapotDiscard,
    /// The textured ground, blended over the reflection.
    Ground,
    /// The real teapot.
    Teapot,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shaders {
    Mesh,
    /// The mesh with `gl_ClipDistance[0]` against the clip plane.
    MeshClipDistance,
    /// The mesh with its fragments behind the clip plane discarded.
    MeshDiscard,
    Ground,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilUse {
    Off,
    /// ALWAYS / REPLACE with reference 1, both faces.
    WriteMask,
    /// EQUAL 1, both faces, no writes.
    InsideMask,
}

/// The states that set the scene's pipelines apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PipelineState {
    pub shaders: Shaders,
    pub color_write: bool,
    pub blend: bool,
    pub depth_write: bool,
    pub stencil: StencilUse,
    /// No draw culls. The Utah teapot is an open surface (the gap between lid and rim, the spout's
    /// mouth) whose inside shows through, so culling back faces would punch holes; the ground is
    /// seen from both sides. Were culling on, the reflected teapot would need the opposite face
    /// culled: `det R = −1` turns its counter-clockwise triangles clockwise on screen.
    pub cull: vk::CullModeFlags,
}

/// Every draw tests depth with LESS; the mask writes no depth so the reflection can lie behind it.
pub const PIPELINES: [(PipelineId, PipelineState); 7] = [
    (
        PipelineId::Mask,
        PipelineState {
            shaders: Shaders::Ground,
            color_write: false,
            blend: false,
            depth_write: false,
            stencil: StencilUse::WriteMask,
            cull: vk::CullModeFlags::NONE,
        },
    ),
    (
        PipelineId::ReflectedTeapot,
        PipelineState {
            shaders: Shaders::Mesh,
            color_write: true,
            blend: false,
            depth_write: true,
            stencil: StencilUse::Off,
            cull: vk::CullModeFlags::NONE,
        },
    ),
    (
        PipelineId::ReflectedTeapotMasked,
        PipelineState {
            shaders: Shaders::Mesh,
            color_write: true,
            blend: false,
            depth_write: true,
            stencil: StencilUse::InsideMask,
            cull: vk::CullModeFlags::NONE,
        },
    ),
    (
        PipelineId::ReflectedTeapotClipDistance,
        PipelineState {
            shaders: Shaders::MeshClipDistance,
            color_write: true,
            blend: false,
            depth_write: true,
            stencil: StencilUse::InsideMask,
            cull: vk::CullModeFlags::NONE,
        },
    ),
    (
        PipelineId::ReflectedTeapotDiscard,
        PipelineState {
            shaders: Shaders::MeshDiscard,
            color_write: true,
            blend: false,
            depth_write: true,
            stencil: StencilUse::InsideMask,
            cull: vk::CullModeFlags::NONE,
        },
    ),
    (
        PipelineId::Ground,
        PipelineState {
            shaders: Shaders::Ground,
            color_write: true,
            blend: true,
            depth_write: true,
            stencil: StencilUse::Off,
            cull: vk::CullModeFlags::NONE,
        },
    ),
    (
        PipelineId::Teapot,
        PipelineState {
            shaders: Shaders::Mesh,
            color_write: true,
            blend: false,
            depth_write: true,
            stencil: StencilUse::Off,
            cull: vk::CullModeFlags::NONE,
        },
    ),
];

/// Which pipelines each pass draws with.
pub fn pipelines_of(kind: PassKind) -> &'static [PipelineId] {
    match kind {
        PassKind::Single => &[
            PipelineId::Mask,
            PipelineId::ReflectedTeapot,
            PipelineId::ReflectedTeapotMasked,
            PipelineId::Ground,
            PipelineId::Teapot,
        ],
        PassKind::Reflection => &[
            PipelineId::Mask,
            PipelineId::ReflectedTeapotMasked,
            PipelineId::ReflectedTeapotClipDistance,
            PipelineId::ReflectedTeapotDiscard,
        ],
        PassKind::Composition => &[PipelineId::Ground, PipelineId::Teapot],
    }
}

pub fn state_of(id: PipelineId) -> PipelineState {
    PIPELINES
        .iter()
        .find(|(i, _)| *i == id)
        .map(|(_, s)| *s)
        .expect("every pipeline id is in the table")
}

/// Set 0: binding 0 the shading block (dynamic offset: real or mirror world), binding 1 the
/// ground texture. One push-constant block for the vertex stage.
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
        ];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create infos; destroyed in `destroy`.
        unsafe {
            let set_layout = ctx.device.create_descriptor_set_layout(&info, None)?;
            let set_layouts = [set_layout];
            let ranges = [vk::PushConstantRange::default()
                .stage_flags(vk::ShaderStageFlags::VERTEX)
                .offset(0)
                .size(std::mem::size_of::<DrawConstants>() as u32)];
            let layout_info = vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&ranges);
            match ctx.device.create_pipeline_layout(&layout_info, None) {
                Ok(layout) => Ok(PipelineLayout { set_layout, layout }),
                Err(err) => {
                    ctx.device.destroy_descriptor_set_layout(set_layout, None);
                    Err(err.into())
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
}

fn shader_module(ctx: &Context, spirv: &[u8]) -> Result<vk::ShaderModule> {
    let words = ash::util::read_spv(&mut Cursor::new(spirv)).expect("build.rs writes valid SPIR-V");
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    // SAFETY: valid SPIR-V from shaderc.
    Ok(unsafe { ctx.device.create_shader_module(&info, None)? })
}

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

impl ShaderModules {
    fn new(ctx: &Context) -> Result<ShaderModules> {
        let mut modules = Vec::with_capacity(5);
        for spirv in [
            &spirv!("teapot_clip.vert")[..],
            &spirv!("teapot.vert")[..],
            &spirv!("teapot.frag")[..],
            &spirv!("ground.vert")[..],
            &spirv!("ground.frag")[..],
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
        })
    }

    fn destroy(&self, ctx: &Context) {
        for module in [
            self.mesh_clip_vert,
            self.mesh_vert,
            self.mesh_frag,
            self.ground_vert,
            self.ground_frag,
        ] {
            // SAFETY: pipelines keep no reference to their modules once created.
            unsafe { ctx.device.destroy_shader_module(module, None) };
        }
    }
}

/// Creates every pipeline of every pass in `render_passes`.
/// `overrides` replaces table entries: tests break a state on purpose to prove they notice.
pub fn create_pipelines(
    ctx: &Context,
    layout: &PipelineLayout,
    render_passes: &[(PassKind, vk::RenderPass)],
    samples: vk::SampleCountFlags,
    overrides: &[(PipelineId, PipelineState)],
) -> Result<HashMap<(PassKind, PipelineId), vk::Pipeline>> {
    let modules = ShaderModules::new(ctx)?;
    let mut pipelines = HashMap::new();
    let mut result = Ok(());
    'outer: for &(kind, render_pass) in render_passes {
        for &id in pipelines_of(kind) {
            if id == PipelineId::ReflectedTeapotClipDistance && !ctx.shader_clip_distance {
                continue;
            }
            let state = overrides
                .iter()
                .find(|(o, _)| *o == id)
                .map_or_else(|| state_of(id), |(_, state)| *state);
            match create_pipeline(ctx, layout, &modules, render_pass, samples, state) {
                Ok(pipeline) => {
                    pipelines.insert((kind, id), pipeline);
                }
                Err(err) => {
                    result = Err(err);
                    break 'outer;
                }
            }
        }
    }
    modules.destroy(ctx);
    if let Err(err) = result {
        for pipeline in pipelines.into_values() {
            // SAFETY: unused pipeline.
            unsafe { ctx.device.destroy_pipeline(pipeline, None) };
        }
        return Err(err);
    }
    Ok(pipelines)
}

fn create_pipeline(
    ctx: &Context,
    layout: &PipelineLayout,
    modules: &ShaderModules,
    render_pass: vk::RenderPass,
    samples: vk::SampleCountFlags,
    state: PipelineState,
) -> Result<vk::Pipeline> {
    let (vert, frag) = match state.shaders {
        Shaders::Mesh | Shaders::MeshDiscard => (modules.mesh_vert, modules.mesh_frag),
        Shaders::MeshClipDistance => (modules.mesh_clip_vert, modules.mesh_frag),
        Shaders::Ground => (modules.ground_vert, modules.ground_frag),
    };
    // teapot.frag's constant 0: DISCARD_BEHIND_PLANE (a 32-bit bool).
    let discard = [u32::from(state.shaders == Shaders::MeshDiscard)];
    let entries = [vk::SpecializationMapEntry {
        constant_id: 0,
        offset: 0,
        size: 4,
    }];
    let specialization = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(bytemuck::cast_slice(&discard));
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main")
            .specialization_info(&specialization),
    ];
    let (stride, second_format, second_offset) = match state.shaders {
        Shaders::Mesh | Shaders::MeshClipDistance | Shaders::MeshDiscard => (
            std::mem::size_of::<MeshVertex>(),
            vk::Format::R32G32B32_SFLOAT,
            std::mem::offset_of!(MeshVertex, normal),
        ),
        Shaders::Ground => (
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
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(state.cull)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
    let stencil = match state.stencil {
        StencilUse::Off => vk::StencilOpState::default(),
        StencilUse::WriteMask => vk::StencilOpState {
            fail_op: vk::StencilOp::KEEP,
            pass_op: vk::StencilOp::REPLACE,
            depth_fail_op: vk::StencilOp::KEEP,
            compare_op: vk::CompareOp::ALWAYS,
            compare_mask: 0xff,
            write_mask: 0xff,
            reference: 1,
        },
        StencilUse::InsideMask => vk::StencilOpState {
            fail_op: vk::StencilOp::KEEP,
            pass_op: vk::StencilOp::KEEP,
            depth_fail_op: vk::StencilOp::KEEP,
            compare_op: vk::CompareOp::EQUAL,
            compare_mask: 0xff,
            write_mask: 0,
            reference: 1,
        },
    };
    let depth_stencil = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(state.depth_write)
        .depth_compare_op(vk::CompareOp::LESS)
        .stencil_test_enable(state.stencil != StencilUse::Off)
        .front(stencil)
        .back(stencil);
    let blend = [vk::PipelineColorBlendAttachmentState {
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
            .map_err(|(_, err)| err)?
    };
    Ok(pipelines[0])
}
