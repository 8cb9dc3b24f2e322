//! The Vulkan renderer of a scene: it owns the render passes, pipelines, meshes, texture and the
//! per-frame uniforms and instances, and executes a frame's [`FramePlan`] into [`Framebuffers`]
//! made for the output image it is given. The offscreen capture, the tests and the window all draw
//! through [`Renderer::record`].
//!
//! Each draw of the plan is one `vkCmdDrawIndexed` of an instance range: every mesh of the scene
//! lives in one vertex and one index buffer (a mesh is an index range and a vertex offset), the
//! instances of a frame in a host-visible storage buffer of its frame-in-flight slot, the three
//! world blocks before them, picked by a dynamic offset. Pipeline, descriptor set, buffers and
//! scissor are bound only when they change from one draw to the next.

use std::sync::Arc;

use ash::vk;

use crate::assets::SceneAssets;

use crate::backend::vulkan::compute_pipeline::{ComputePipeline, ANIMATE, CULL};
use crate::backend::vulkan::framebuffers::Framebuffers;
use crate::backend::vulkan::ground_texture::upload_texture;
use crate::backend::vulkan::pyramid::PyramidPipeline;
use crate::backend::vulkan::reflection_target::ReflectionTarget;
use crate::backend::vulkan::render_targets::RenderTargets;
use crate::backend::vulkan::vk::passes::{ScenePasses, TargetFormat};
use crate::backend::vulkan::vk::pipelines::{
    create_pipelines, destroy_pipelines, PipelineLayout, Pipelines,
};
use crate::backend::vulkan::vk::resources::{Buffer, Image};
use crate::backend::vulkan::vk::samplers::{ground_sampler, reflection_sampler};
use crate::backend::vulkan::vk::timing::{TimestampMarks, MARKS};
use crate::backend::vulkan::vk::upload::upload_buffer;
use crate::backend::vulkan::vk::Context;
use crate::frame::FrameState;
use crate::gpu_data::{WorldUniforms, GROUND_INDICES, GROUND_QUAD};
use crate::plan::meshes::{IndexRange, PackedMeshes};
use crate::plan::{self, Cull, FramePlan, MeshInfo, PassKind, PlanOptions};
use crate::plan::{PipelineId, PipelineState, ReflectionMethod};
use crate::render_options::RenderOptions;
use crate::scene::ClipMethod;
use crate::texture_filter::TextureFilter;
use crate::Result;

mod frame_slot;
mod record;
mod reflection_targets;
mod resident_objects;
use frame_slot::FrameSlot;
use record::FrameRecorder;

pub struct Renderer {
    // Fields in reverse creation order; `Drop` destroys them top to bottom.
    /// The texture method's targets by slot (`reflection_targets`), made as plans ask.
    reflection_targets: Vec<ReflectionTarget>,
    slots: Vec<FrameSlot>,
    uniform_stride: u64,
    descriptor_pool: vk::DescriptorPool,
    /// Linear, clamped: the texture method's reflection texture, sampled at screen positions.
    reflection_sampler: vk::Sampler,
    /// The texture method's pyramid pipeline.
    pyramid: PyramidPipeline,
    /// Counts every change that makes recorded commands stale: a descriptor set written, a
    /// reflection target made, an upload of the scene's objects staged or recorded. A caller
    /// that records a frame once may submit it again while this stays where it was before the
    /// recording (and the plan's commands are the same, `FramePlan::commands`).
    generation: std::cell::Cell<u64>,
    /// The GPU's culling pass (`--cull gpu`); the slots' culling sets have its layout.
    cull: ComputePipeline,
    /// The animation pass; the slots' animation sets have its layout.
    animate: ComputePipeline,
    sampler: vk::Sampler,
    /// The mirrors' distinct textures (`Scene::mirror_textures`); the first is the ground's.
    textures: Vec<Image>,
    ground_indices: Buffer,
    ground_vertices: Buffer,
    mesh_indices: Buffer,
    mesh_vertices: Buffer,
    meshes: Vec<IndexRange>,
    mesh_info: Vec<MeshInfo>,
    pipelines: Pipelines,
    layout: PipelineLayout,
    render_passes: ScenePasses,
    target: TargetFormat,
    texture_filter: TextureFilter,
    /// The options made with (the texture filter as asked for; `texture_filter` is resolved).
    options: RenderOptions,
    ctx: Arc<Context>,
}

fn align(value: u64, alignment: u64) -> u64 {
    value.div_ceil(alignment.max(1)) * alignment.max(1)
}

impl Renderer {
    /// `frames_in_flight` slots of uniforms and instances are kept so that a frame's data is not
    /// overwritten while an earlier frame may still read it. `overrides` replaces pipeline states
    /// of the table (tests only: a deliberately broken state must be caught).
    pub fn new(
        ctx: Arc<Context>,
        target: TargetFormat,
        assets: &SceneAssets,
        options: RenderOptions,
        frames_in_flight: usize,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<Renderer> {
        options.check()?;
        let texture_filter =
            TextureFilter::resolve(options.texture_filter, ctx.sampler_anisotropy)?;
        let limits = &ctx.properties.limits;
        let uniform_stride = align(
            std::mem::size_of::<WorldUniforms>() as u64,
            limits.min_uniform_buffer_offset_alignment,
        );
        // Start from null handles and fill in: if a step fails, dropping the partial renderer
        // destroys what was made.
        let mut renderer = Renderer {
            reflection_targets: Vec::new(),
            slots: Vec::new(),
            uniform_stride,
            descriptor_pool: vk::DescriptorPool::null(),
            sampler: vk::Sampler::null(),
            textures: Vec::new(),
            ground_indices: Buffer::null(),
            ground_vertices: Buffer::null(),
            mesh_indices: Buffer::null(),
            mesh_vertices: Buffer::null(),
            meshes: Vec::new(),
            mesh_info: Vec::new(),
            pipelines: [vk::Pipeline::null(); PipelineId::ALL.len()],
            layout: PipelineLayout::null(),
            render_passes: ScenePasses::null(),
            target,
            texture_filter,
            options,
            reflection_sampler: vk::Sampler::null(),
            pyramid: PyramidPipeline::null(),
            generation: std::cell::Cell::new(0),
            cull: ComputePipeline::null(),
            animate: ComputePipeline::null(),
            ctx: ctx.clone(),
        };
        renderer.upload_meshes(assets)?;
        for texture in &assets.textures {
            let image = upload_texture(&ctx, texture, texture_filter)?;
            renderer.textures.push(image);
        }
        renderer.ground_indices = upload_buffer(
            &ctx,
            "ground indices",
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&GROUND_INDICES),
        )?;
        renderer.ground_vertices = upload_buffer(
            &ctx,
            "ground vertices",
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&GROUND_QUAD),
        )?;
        renderer.layout = PipelineLayout::new(&ctx)?;
        renderer.render_passes = ScenePasses::new(&ctx, &target)?;
        renderer.pipelines = create_pipelines(
            &ctx,
            &renderer.layout,
            renderer.render_passes.kind(PassKind::Single),
            target.samples,
            overrides,
        )?;
        renderer.sampler = ground_sampler(&ctx, texture_filter)?;
        renderer.reflection_sampler = reflection_sampler(&ctx)?;
        // Any mirror may be drawn by the texture method (its scene's choice or the frame's).
        renderer.pyramid = PyramidPipeline::new(&ctx, target.color_format)?;
        renderer.cull = ComputePipeline::new(&ctx, &CULL)?;
        renderer.animate = ComputePipeline::new(&ctx, &ANIMATE)?;
        renderer.create_slots(frames_in_flight.max(1))?;
        Ok(renderer)
    }

    /// Every mesh into one vertex and one index buffer.
    fn upload_meshes(&mut self, assets: &SceneAssets) -> Result<()> {
        let PackedMeshes {
            vertices,
            indices,
            ranges,
            info,
        } = PackedMeshes::new(&assets.meshes);
        self.meshes = ranges;
        self.mesh_info = info;
        self.mesh_indices = upload_buffer(
            &self.ctx,
            "mesh indices",
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&indices),
        )?;
        self.mesh_vertices = upload_buffer(
            &self.ctx,
            "mesh vertices",
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vertices),
        )?;
        Ok(())
    }

    /// How the ground's texture is filtered (the requested filter, resolved for the device).
    pub fn texture_filter(&self) -> TextureFilter {
        self.texture_filter
    }

    /// How stage 4 composes the reflection, and the texture method's scale.
    pub fn method(&self) -> (ReflectionMethod, f32) {
        (self.options.method, self.options.reflection_scale)
    }

    /// Where the renderer's options cull the objects (`--cull`).
    pub fn cull(&self) -> Cull {
        self.options.cull
    }

    pub fn target_format(&self) -> &TargetFormat {
        &self.target
    }

    /// The scene's meshes as the plan sees them.
    pub fn mesh_info(&self) -> &[MeshInfo] {
        &self.mesh_info
    }

    /// Makes the render targets for outputs of `extent` (the reflection targets are the
    /// renderer's, made as plans ask).
    pub fn create_targets(&mut self, extent: vk::Extent2D) -> Result<RenderTargets> {
        RenderTargets::new(&self.ctx, &self.target, extent)
    }

    /// Makes the framebuffers for drawing into `output` (an image view of the target's colour
    /// format and the targets' extent, in any layout: each frame clears or resolves into it).
    pub fn create_framebuffers(
        &self,
        targets: &RenderTargets,
        output: vk::ImageView,
    ) -> Result<Framebuffers> {
        Framebuffers::new(
            &self.ctx,
            &self.target,
            &self.render_passes,
            targets,
            output,
        )
    }

    /// The plan of `frame` on this device for a `width × height` target, checked: a frame this
    /// renderer cannot draw (a rule of stages and methods, a texture it does not have, more
    /// instances than a storage buffer holds) is refused before anything is acquired or
    /// recorded for it.
    pub fn plan(
        &self,
        frame: &FrameState,
        (width, height): (u32, u32),
        cull: Cull,
    ) -> Result<FramePlan> {
        plan::checked(
            frame,
            &self.mesh_info,
            &self.plan_options((width, height), cull),
        )
    }

    fn plan_options(&self, (width, height): (u32, u32), cull: Cull) -> PlanOptions {
        PlanOptions {
            width,
            height,
            clip_distance: self.ctx.shader_clip_distance,
            cull: cull != Cull::Off,
            gpu_cull: cull == Cull::Gpu,
            method: self.options.method,
            reflection_scale: self.options.reflection_scale,
            stencil_readback: self.target.stencil_readback,
            multisampled: self.target.multisampled(),
            timestamps_in_passes: true,
            max_instances: self.max_instances(),
            textures: self.textures.len() as u32,
        }
    }

    /// A plan of `frame`'s target that draws nothing but its clear colour: what the window
    /// shows of a frame the plan refuses.
    pub fn cleared_plan(&self, frame: &FrameState, size: (u32, u32)) -> FramePlan {
        plan::cleared(frame, &self.plan_options(size, Cull::Cpu))
    }

    /// The most instances one frame's storage buffer holds on this device.
    fn max_instances(&self) -> usize {
        FramePlan::instances_within(self.ctx.properties.limits.max_storage_buffer_range as u64)
    }

    /// Records `plan` (made by [`Renderer::plan`] for the framebuffers' size) into
    /// `framebuffers`: [`Renderer::prepare`], then [`Renderer::record_commands`].
    pub fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        framebuffers: &Framebuffers,
        plan: &FramePlan,
        slot: usize,
        marks: Option<TimestampMarks>,
    ) -> Result<()> {
        self.prepare(slot, plan)?;
        self.record_commands(cmd, framebuffers, plan, slot, marks);
        Ok(())
    }

    /// Makes room for `plan` and writes its data into frame slot `slot` (below the renderer's
    /// frames in flight); the caller guarantees that the frame that last used the slot has
    /// finished. Returns the renderer's generation after it (see `generation`).
    pub fn prepare(&mut self, slot: usize, plan: &FramePlan) -> Result<u64> {
        assert!(slot < self.slots.len(), "frame slot out of range");
        self.fit_slot(slot, plan)?;
        self.ensure_reflection_targets(&plan.reflection_targets)?;
        self.write_slot(slot, plan);
        Ok(self.generation.get())
    }

    /// Records the commands of `plan`, prepared in `slot`, into `framebuffers`; with `marks`,
    /// the plan's timestamps are written.
    pub fn record_commands(
        &self,
        cmd: vk::CommandBuffer,
        framebuffers: &Framebuffers,
        plan: &FramePlan,
        slot: usize,
        marks: Option<TimestampMarks>,
    ) {
        let recorder = FrameRecorder {
            renderer: self,
            cmd,
            framebuffers,
            sets: &self.slots[slot].sets,
            slot,
            indirect: self.slots[slot].indirect(),
            marks,
        };
        if let Some(m) = marks {
            // SAFETY: recording, outside a render pass.
            unsafe {
                self.ctx
                    .device
                    .cmd_reset_query_pool(cmd, m.pool, m.first, MARKS);
            }
        }
        recorder.record(plan);
    }

    /// Notes a change that makes recorded commands stale.
    fn stale(&self) {
        self.generation.set(self.generation.get() + 1);
    }

    /// The instances each GPU-culled draw of slot `slot`'s last frame drew, by culling output
    /// ([`FramePlan::culling`]); empty where that frame culled on the CPU. The caller
    /// guarantees the frame has finished (a window reads a slot when it comes round again).
    pub fn gpu_drawn(&self, slot: usize) -> Vec<u32> {
        let commands = self.slots[slot].gpu_commands();
        commands.iter().map(|c| c.instance_count).collect()
    }

    /// The instances each GPU-culled draw of slot `slot`'s last frame drew, by culling output:
    /// the range of drawn instances its command names. As [`Renderer::gpu_drawn`].
    pub fn gpu_drawn_ranges(&self, slot: usize) -> Vec<std::ops::Range<u32>> {
        let commands = self.slots[slot].gpu_commands();
        let range = |c: &crate::gpu_data::DrawCommand| {
            c.first_instance..c.first_instance + c.instance_count
        };
        commands.iter().map(range).collect()
    }

    /// The clip method stage 4 uses for `frame` on this device (`None`: nothing reflected).
    pub fn clip_method(&self, frame: &FrameState) -> Option<ClipMethod> {
        frame.clip_method(self.ctx.shader_clip_distance)
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        // SAFETY: the owner of the renderer has waited for its frames; null handles are ignored.
        unsafe {
            let _ = ctx.device.device_wait_idle();
        }
        // First, as the first field: their framebuffers name the reflection pass, their levels'
        // sets the pyramid's layout.
        self.reflection_targets.clear();
        for slot in &mut self.slots {
            slot.destroy(&ctx);
        }
        // SAFETY: as above; the sets go with their pool.
        unsafe {
            ctx.device
                .destroy_descriptor_pool(self.descriptor_pool, None);
            ctx.device.destroy_sampler(self.sampler, None);
            ctx.device.destroy_sampler(self.reflection_sampler, None);
        }
        self.pyramid.destroy(&ctx);
        self.cull.destroy(&ctx);
        self.animate.destroy(&ctx);
        destroy_pipelines(&ctx, &self.pipelines);
        self.render_passes.destroy(&ctx);
        self.layout.destroy(&ctx);
        for texture in &mut self.textures {
            texture.destroy(&ctx);
        }
        for buffer in [
            &mut self.ground_indices,
            &mut self.ground_vertices,
            &mut self.mesh_indices,
            &mut self.mesh_vertices,
        ] {
            buffer.destroy(&ctx);
        }
    }
}
