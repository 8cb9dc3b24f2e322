//! The Vulkan renderer of the scene: it owns the render passes, pipelines, meshes, texture and
//! uniforms, and records a frame into [`Framebuffers`] made for the output image it is given. The
//! offscreen capture, the tests and the window all draw through [`Renderer::record`].

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;
use image::RgbaImage;

use crate::assets;
use crate::gpu_data::{DrawConstants, ShadingUniforms, GROUND_INDICES, GROUND_QUAD};
use crate::scene::{ClipMethod, DrawTransform, FrameState, Stage};
use crate::teapot::Mesh;
use crate::vk::passes::{create_render_pass, PassKind, TargetFormat};
use crate::vk::pipelines::{create_pipelines, PipelineId, PipelineLayout, PipelineState};
use crate::vk::resources::{
    color_image_barrier, whole_image_copy, Buffer, Image, ImageDesc, DEPTH_STENCIL,
};
use crate::vk::timing::TimestampMarks;
use crate::vk::Context;
use crate::Result;

/// Which world's shading block a draw reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum World {
    Real = 0,
    Mirrored = 1,
}

pub struct Renderer {
    // Fields in reverse creation order; `Drop` destroys them top to bottom.
    uniforms: Buffer,
    uniform_stride: u64,
    frames_in_flight: usize,
    descriptor_pool: vk::DescriptorPool,
    descriptor_set: vk::DescriptorSet,
    sampler: vk::Sampler,
    texture: Image,
    ground_indices: Buffer,
    ground_vertices: Buffer,
    mesh_indices: Buffer,
    mesh_vertices: Buffer,
    mesh_index_count: u32,
    pipelines: HashMap<(PassKind, PipelineId), vk::Pipeline>,
    layout: PipelineLayout,
    render_passes: HashMap<PassKind, vk::RenderPass>,
    target: TargetFormat,
    ctx: Arc<Context>,
}

impl Renderer {
    /// `frames_in_flight` uniform slots are kept so that a frame's uniforms are not overwritten
    /// while an earlier frame may still read them. `overrides` replaces pipeline states of the
    /// table (tests only: a deliberately broken state must be caught).
    pub fn new(
        ctx: Arc<Context>,
        target: TargetFormat,
        mesh: &Mesh,
        texture: &RgbaImage,
        frames_in_flight: usize,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<Renderer> {
        let min_align = ctx
            .properties
            .limits
            .min_uniform_buffer_offset_alignment
            .max(1);
        let uniform_stride =
            (std::mem::size_of::<ShadingUniforms>() as u64).div_ceil(min_align) * min_align;
        let frames_in_flight = frames_in_flight.max(1);
        // Start from null handles and fill in: if a step fails, dropping the partial renderer
        // destroys what was made.
        let mut renderer = Renderer {
            uniforms: Buffer::null(),
            uniform_stride,
            frames_in_flight,
            descriptor_pool: vk::DescriptorPool::null(),
            descriptor_set: vk::DescriptorSet::null(),
            sampler: vk::Sampler::null(),
            texture: Image::null(),
            ground_indices: Buffer::null(),
            ground_vertices: Buffer::null(),
            mesh_indices: Buffer::null(),
            mesh_vertices: Buffer::null(),
            mesh_index_count: mesh.indices.len() as u32,
            pipelines: HashMap::new(),
            layout: PipelineLayout::null(),
            render_passes: HashMap::new(),
            target,
            ctx: ctx.clone(),
        };
        renderer.uniforms = Buffer::new(
            &ctx,
            "shading uniforms",
            uniform_stride * 2 * frames_in_flight as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        renderer.texture = upload_texture(&ctx, texture)?;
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
        renderer.mesh_indices = upload_buffer(
            &ctx,
            "mesh indices",
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&mesh.indices),
        )?;
        renderer.mesh_vertices = upload_buffer(
            &ctx,
            "mesh vertices",
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&mesh.vertices),
        )?;
        renderer.layout = PipelineLayout::new(&ctx)?;
        for kind in PassKind::ALL {
            let pass = create_render_pass(&ctx, &target, kind)?;
            renderer.render_passes.insert(kind, pass);
        }
        let passes: Vec<_> = renderer
            .render_passes
            .iter()
            .map(|(k, p)| (*k, *p))
            .collect();
        renderer.pipelines =
            create_pipelines(&ctx, &renderer.layout, &passes, target.samples, overrides)?;
        renderer.sampler = create_sampler(&ctx)?;
        renderer.create_descriptors()?;
        Ok(renderer)
    }

    pub fn target_format(&self) -> &TargetFormat {
        &self.target
    }

    fn create_descriptors(&mut self) -> Result<()> {
        let ctx = &self.ctx;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: 1,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid create infos; the pool is destroyed in `Drop`.
        unsafe {
            self.descriptor_pool = ctx.device.create_descriptor_pool(&pool_info, None)?;
            let layouts = [self.layout.set_layout];
            let alloc = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(self.descriptor_pool)
                .set_layouts(&layouts);
            self.descriptor_set = ctx.device.allocate_descriptor_sets(&alloc)?[0];
            let buffer_info = [vk::DescriptorBufferInfo {
                buffer: self.uniforms.raw,
                offset: 0,
                range: std::mem::size_of::<ShadingUniforms>() as u64,
            }];
            let image_info = [vk::DescriptorImageInfo {
                sampler: self.sampler,
                image_view: self.texture.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let writes = [
                vk::WriteDescriptorSet::default()
                    .dst_set(self.descriptor_set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC)
                    .buffer_info(&buffer_info),
                vk::WriteDescriptorSet::default()
                    .dst_set(self.descriptor_set)
                    .dst_binding(1)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&image_info),
            ];
            ctx.device.update_descriptor_sets(&writes, &[]);
        }
        Ok(())
    }

    /// Makes the attachments for outputs of `extent`.
    pub fn create_attachments(&self, extent: vk::Extent2D) -> Result<Attachments> {
        Attachments::new(self, extent)
    }

    /// Makes the framebuffers for drawing into `output` (an image view of the target's colour
    /// format and the attachments' extent, in any layout: each frame clears or resolves into it).
    pub fn create_framebuffers(
        &self,
        attachments: &Attachments,
        output: vk::ImageView,
    ) -> Result<Framebuffers> {
        Framebuffers::new(self, attachments, output)
    }

    /// Records the frame: the passes of `frame.stage` into `framebuffers`. `slot` (below
    /// `frames_in_flight`) picks the uniform slice this frame writes; the caller guarantees that
    /// the frame that last used it has finished. With `marks`, three timestamps are written: the
    /// frame's start, the end of the mask and reflection draws, the frame's end.
    pub fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        framebuffers: &Framebuffers,
        frame: &FrameState,
        slot: usize,
        marks: Option<TimestampMarks>,
    ) {
        assert!(slot < self.frames_in_flight, "uniform slot out of range");
        let base = slot as u64 * 2 * self.uniform_stride;
        let offsets = [
            base + World::Real as u64 * self.uniform_stride,
            base + World::Mirrored as u64 * self.uniform_stride,
        ];
        self.uniforms
            .write(offsets[0] as usize, bytemuck::bytes_of(&frame.real_shading));
        self.uniforms.write(
            offsets[1] as usize,
            bytemuck::bytes_of(&frame.mirrored_shading),
        );
        let recorder = FrameRecorder {
            renderer: self,
            cmd,
            framebuffers,
            uniform_offsets: [offsets[0] as u32, offsets[1] as u32],
            marks,
        };
        if let Some(m) = marks {
            // SAFETY: recording, outside a render pass.
            unsafe {
                self.ctx
                    .device
                    .cmd_reset_query_pool(cmd, m.pool, m.first, 3);
            }
            recorder.mark(0, vk::PipelineStageFlags::TOP_OF_PIPE);
        }
        recorder.record(frame);
        recorder.mark(2, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
    }

    /// The clip method stage 4 uses for `frame` on this device (`None`: nothing reflected).
    pub fn clip_method(&self, frame: &FrameState) -> Option<ClipMethod> {
        frame.clip_method(self.ctx.shader_clip_distance)
    }

    fn pipeline(&self, kind: PassKind, id: PipelineId) -> vk::Pipeline {
        self.pipelines[&(kind, id)]
    }
}

/// Records one frame's commands.
struct FrameRecorder<'a> {
    renderer: &'a Renderer,
    cmd: vk::CommandBuffer,
    framebuffers: &'a Framebuffers,
    uniform_offsets: [u32; 2],
    marks: Option<TimestampMarks>,
}

impl FrameRecorder<'_> {
    /// Writes timestamp `index` of the frame, if it is timed.
    fn mark(&self, index: u32, stage: vk::PipelineStageFlags) {
        if let Some(m) = self.marks {
            // SAFETY: the query was reset at the start of the frame.
            unsafe {
                self.renderer.ctx.device.cmd_write_timestamp(
                    self.cmd,
                    stage,
                    m.pool,
                    m.first + index,
                );
            }
        }
    }

    fn record(&self, frame: &FrameState) {
        use PipelineId::*;
        let method = self.renderer.clip_method(frame);
        let reflected = frame.reflected_draw(method);
        let clipped_reflection = match method {
            Some(ClipMethod::ClipDistance) => ReflectedTeapotClipDistance,
            Some(ClipMethod::Discard) => ReflectedTeapotDiscard,
            _ => ReflectedTeapotMasked,
        };
        let end_of_reflection = || self.mark(1, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
        match frame.stage {
            Stage::Mirror => self.pass(PassKind::Single, frame, |r| {
                r.draw_reflected(PassKind::Single, ReflectedTeapot, reflected);
                end_of_reflection();
                r.draw_mesh(PassKind::Single, Teapot, World::Real, frame.teapot);
            }),
            Stage::Blend => self.pass(PassKind::Single, frame, |r| {
                r.draw_reflected(PassKind::Single, ReflectedTeapot, reflected);
                end_of_reflection();
                r.draw_ground(PassKind::Single, Ground, frame.ground);
                r.draw_mesh(PassKind::Single, Teapot, World::Real, frame.teapot);
            }),
            Stage::Stencil => self.pass(PassKind::Single, frame, |r| {
                r.draw_ground(PassKind::Single, Mask, frame.ground);
                r.draw_reflected(PassKind::Single, ReflectedTeapotMasked, reflected);
                end_of_reflection();
                r.draw_ground(PassKind::Single, Ground, frame.ground);
                r.draw_mesh(PassKind::Single, Teapot, World::Real, frame.teapot);
            }),
            Stage::Oblique => {
                self.pass(PassKind::Reflection, frame, |r| {
                    r.draw_ground(PassKind::Reflection, Mask, frame.ground);
                    r.draw_reflected(PassKind::Reflection, clipped_reflection, reflected);
                });
                end_of_reflection();
                // The oblique projection's depths are not the main view's: pass 2 clears depth
                // and keeps colour and stencil.
                self.pass(PassKind::Composition, frame, |r| {
                    r.draw_ground(PassKind::Composition, Ground, frame.ground);
                    r.draw_mesh(PassKind::Composition, Teapot, World::Real, frame.teapot);
                });
            }
        }
    }

    fn pass(&self, kind: PassKind, frame: &FrameState, draws: impl FnOnce(&Self)) {
        let device = &self.renderer.ctx.device;
        let extent = self.framebuffers.extent;
        let clears = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: frame.clear_color,
                },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            },
        ];
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.renderer.render_passes[&kind])
            .framebuffer(self.framebuffers.framebuffers[&kind])
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            })
            .clear_values(&clears);
        let viewport = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let scissor = [vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        }];
        // SAFETY: the command buffer is recording, outside a render pass.
        unsafe {
            device.cmd_begin_render_pass(self.cmd, &begin, vk::SubpassContents::INLINE);
            device.cmd_set_viewport(self.cmd, 0, &viewport);
            device.cmd_set_scissor(self.cmd, 0, &scissor);
        }
        draws(self);
        // SAFETY: inside the render pass begun above.
        unsafe { device.cmd_end_render_pass(self.cmd) };
    }

    fn bind(&self, kind: PassKind, id: PipelineId, world: World, draw: DrawTransform) {
        let device = &self.renderer.ctx.device;
        let constants = DrawConstants::from(draw);
        let offsets = [self.uniform_offsets[world as usize]];
        // SAFETY: recording inside a render pass compatible with the pipeline.
        unsafe {
            device.cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.renderer.pipeline(kind, id),
            );
            device.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.renderer.layout.layout,
                0,
                &[self.renderer.descriptor_set],
                &offsets,
            );
            device.cmd_push_constants(
                self.cmd,
                self.renderer.layout.layout,
                vk::ShaderStageFlags::VERTEX,
                0,
                bytemuck::bytes_of(&constants),
            );
        }
    }

    fn draw_mesh(&self, kind: PassKind, id: PipelineId, world: World, draw: DrawTransform) {
        let r = self.renderer;
        self.bind(kind, id, world, draw);
        // SAFETY: buffers live as long as the renderer.
        unsafe {
            r.ctx
                .device
                .cmd_bind_vertex_buffers(self.cmd, 0, &[r.mesh_vertices.raw], &[0]);
            r.ctx.device.cmd_bind_index_buffer(
                self.cmd,
                r.mesh_indices.raw,
                0,
                vk::IndexType::UINT32,
            );
            r.ctx
                .device
                .cmd_draw_indexed(self.cmd, r.mesh_index_count, 1, 0, 0, 0);
        }
    }

    /// The reflected teapot, lit in the mirror world; nothing when there is no valid reflection.
    fn draw_reflected(&self, kind: PassKind, id: PipelineId, draw: Option<DrawTransform>) {
        if let Some(draw) = draw {
            self.draw_mesh(kind, id, World::Mirrored, draw);
        }
    }

    fn draw_ground(&self, kind: PassKind, id: PipelineId, draw: DrawTransform) {
        let r = self.renderer;
        self.bind(kind, id, World::Real, draw);
        // SAFETY: buffers live as long as the renderer.
        unsafe {
            r.ctx
                .device
                .cmd_bind_vertex_buffers(self.cmd, 0, &[r.ground_vertices.raw], &[0]);
            r.ctx.device.cmd_bind_index_buffer(
                self.cmd,
                r.ground_indices.raw,
                0,
                vk::IndexType::UINT16,
            );
            r.ctx
                .device
                .cmd_draw_indexed(self.cmd, GROUND_INDICES.len() as u32, 1, 0, 0, 0);
        }
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        // SAFETY: the owner of the renderer has waited for its frames; null handles are ignored.
        unsafe {
            let _ = ctx.device.device_wait_idle();
            ctx.device
                .destroy_descriptor_pool(self.descriptor_pool, None);
            ctx.device.destroy_sampler(self.sampler, None);
            for pipeline in self.pipelines.values() {
                ctx.device.destroy_pipeline(*pipeline, None);
            }
            for pass in self.render_passes.values() {
                ctx.device.destroy_render_pass(*pass, None);
            }
        }
        self.layout.destroy(&ctx);
        self.uniforms.destroy(&ctx);
        self.texture.destroy(&ctx);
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

/// The attachments a frame draws into besides its output: multisampled colour, depth-stencil and
/// the depth-stencil resolve target. One set serves every output of the same extent (all the
/// swapchain's images): frames on one queue use them in turn, ordered by the passes'
/// `EXTERNAL → 0` dependencies.
pub struct Attachments {
    // Fields in reverse creation order.
    /// Single-sample depth-stencil the final stencil is resolved into (multisampled read-back).
    pub depth_resolve: Option<Image>,
    pub depth_stencil: Image,
    /// Multisampled colour; `None` at one sample, where the output is the colour attachment.
    pub color: Option<Image>,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl Attachments {
    fn new(renderer: &Renderer, extent: vk::Extent2D) -> Result<Self> {
        let ctx = &renderer.ctx;
        let target = &renderer.target;
        let mut depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        if target.stencil_readback && !target.multisampled() {
            depth_usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let mut this = Attachments {
            depth_resolve: None,
            depth_stencil: Image::null(),
            color: None,
            extent,
            ctx: ctx.clone(),
        };
        this.depth_stencil = Image::new(
            ctx,
            &ImageDesc {
                name: "depth-stencil",
                format: target.depth_format,
                extent,
                samples: target.samples,
                usage: depth_usage,
                aspect: DEPTH_STENCIL,
            },
        )?;
        if target.multisampled() {
            this.color = Some(Image::new(
                ctx,
                &ImageDesc {
                    name: "multisampled colour",
                    format: target.color_format,
                    extent,
                    samples: target.samples,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    aspect: vk::ImageAspectFlags::COLOR,
                },
            )?);
            if target.stencil_readback {
                this.depth_resolve = Some(Image::new(
                    ctx,
                    &ImageDesc {
                        name: "depth-stencil resolve",
                        format: target.depth_format,
                        extent,
                        samples: vk::SampleCountFlags::TYPE_1,
                        usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                            | vk::ImageUsageFlags::TRANSFER_SRC,
                        aspect: DEPTH_STENCIL,
                    },
                )?);
            }
        }
        Ok(this)
    }

    /// The single-sample image that holds the final stencil, if the target reads it back.
    pub fn stencil_source(&self) -> &Image {
        self.depth_resolve.as_ref().unwrap_or(&self.depth_stencil)
    }
}

impl Drop for Attachments {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        if let Some(image) = &mut self.depth_resolve {
            image.destroy(&ctx);
        }
        self.depth_stencil.destroy(&ctx);
        if let Some(image) = &mut self.color {
            image.destroy(&ctx);
        }
    }
}

/// A framebuffer for each pass, drawing into one output image with shared [`Attachments`].
pub struct Framebuffers {
    framebuffers: HashMap<PassKind, vk::Framebuffer>,
    pub extent: vk::Extent2D,
    ctx: Arc<Context>,
}

impl Framebuffers {
    fn new(renderer: &Renderer, attachments: &Attachments, output: vk::ImageView) -> Result<Self> {
        let ctx = &renderer.ctx;
        let target = &renderer.target;
        let extent = attachments.extent;
        let mut this = Framebuffers {
            framebuffers: HashMap::new(),
            extent,
            ctx: ctx.clone(),
        };
        for kind in PassKind::ALL {
            let mut views = match &attachments.color {
                Some(color) => vec![color.view, attachments.depth_stencil.view, output],
                None => vec![output, attachments.depth_stencil.view],
            };
            if let Some(resolve) = &attachments.depth_resolve {
                views.push(resolve.view);
            }
            views.truncate(target.attachment_count(kind));
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(renderer.render_passes[&kind])
                .attachments(&views)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: views of live images matching the pass's attachments.
            let framebuffer = unsafe { ctx.device.create_framebuffer(&info, None)? };
            this.framebuffers.insert(kind, framebuffer);
        }
        Ok(this)
    }
}

impl Drop for Framebuffers {
    fn drop(&mut self) {
        // SAFETY: the owner has waited for the frames that used these framebuffers.
        unsafe {
            for framebuffer in self.framebuffers.values() {
                self.ctx.device.destroy_framebuffer(*framebuffer, None);
            }
        }
    }
}

/// A device-local buffer filled through a staging buffer.
fn upload_buffer(
    ctx: &Context,
    name: &str,
    usage: vk::BufferUsageFlags,
    bytes: &[u8],
) -> Result<Buffer> {
    let mut staging = Buffer::with_data(ctx, "staging", vk::BufferUsageFlags::TRANSFER_SRC, bytes)?;
    let result = Buffer::new(
        ctx,
        name,
        staging.size,
        usage | vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuOnly,
    )
    .and_then(|mut buffer| {
        let copied = ctx.submit_and_wait(|cmd| {
            let region = [vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: staging.size,
            }];
            // SAFETY: both buffers are live and large enough.
            unsafe {
                ctx.device
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &region)
            };
        });
        match copied {
            Ok(()) => Ok(buffer),
            Err(err) => {
                buffer.destroy(ctx);
                Err(err)
            }
        }
    });
    staging.destroy(ctx);
    result
}

/// The ground texture as `R8G8B8A8_UNORM` (sampled as stored, like the seed's canvas), flipped in
/// y on upload so that uv (0, 0) is the image's bottom-left corner.
fn upload_texture(ctx: &Context, texture: &RgbaImage) -> Result<Image> {
    let (width, height) = texture.dimensions();
    let flipped = assets::rows_bottom_up(texture);
    let mut staging = Buffer::with_data(
        ctx,
        "texture staging",
        vk::BufferUsageFlags::TRANSFER_SRC,
        &flipped,
    )?;
    let result = Image::new(
        ctx,
        &ImageDesc {
            name: "ground texture",
            format: vk::Format::R8G8B8A8_UNORM,
            extent: vk::Extent2D { width, height },
            samples: vk::SampleCountFlags::TYPE_1,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            aspect: vk::ImageAspectFlags::COLOR,
        },
    )
    .and_then(|mut image| {
        let copied = ctx.submit_and_wait(|cmd| {
            let to_transfer = [color_image_barrier(
                image.raw,
                (
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                ),
                (vk::AccessFlags::empty(), vk::AccessFlags::TRANSFER_WRITE),
            )];
            let region = [whole_image_copy(
                vk::ImageAspectFlags::COLOR,
                vk::Extent2D { width, height },
            )];
            let to_shader = [color_image_barrier(
                image.raw,
                (
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                ),
                (
                    vk::AccessFlags::TRANSFER_WRITE,
                    vk::AccessFlags::SHADER_READ,
                ),
            )];
            // SAFETY: recording into a fresh command buffer; image and staging are live.
            unsafe {
                let d = &ctx.device;
                d.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &to_transfer,
                );
                d.cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw,
                    image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &region,
                );
                d.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &to_shader,
                );
            }
        });
        match copied {
            Ok(()) => Ok(image),
            Err(err) => {
                image.destroy(ctx);
                Err(err)
            }
        }
    });
    staging.destroy(ctx);
    result
}

/// Linear filtering and repeat addressing, as the seed samples its ground.
fn create_sampler(ctx: &Context) -> Result<vk::Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::REPEAT)
        .address_mode_v(vk::SamplerAddressMode::REPEAT)
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .max_lod(0.0);
    // SAFETY: valid create info; destroyed with the renderer.
    Ok(unsafe { ctx.device.create_sampler(&info, None)? })
}
