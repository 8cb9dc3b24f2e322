//! Recording one frame's plan into a command buffer: each pass begun on its target with the
//! plan's size and clears, its draws binding only what changes from one draw to the next, the
//! pyramid's passes (the blur resolve, the downsamples), and the plan's timestamps where it
//! places them.

use ash::vk;

use super::reflection_targets::set_index;
use super::Renderer;
use crate::backend::vulkan::framebuffers::Framebuffers;
use crate::backend::vulkan::vk::passes::whole_viewport;
use crate::backend::vulkan::vk::timing::TimestampMarks;
use crate::culling::PixelRect;
use crate::gpu_data::DrawCommand;
use crate::plan::bound::Bound;
use crate::plan::meshes::index_range;
use crate::plan::{self, FramePlan, Geometry, Moment, PassKind, PassPlan, Timestamp};

/// Records one frame's commands.
pub(super) struct FrameRecorder<'a> {
    pub(super) renderer: &'a Renderer,
    pub(super) cmd: vk::CommandBuffer,
    pub(super) framebuffers: &'a Framebuffers,
    /// Per mirror texture and reflection target (`set_index`).
    pub(super) sets: &'a [vk::DescriptorSet],
    /// The frame slot the frame's data is in.
    pub(super) slot: usize,
    /// The slot's buffer of the GPU culling's indirect commands, and their offset in it.
    pub(super) indirect: (vk::Buffer, u64),
    pub(super) marks: Option<TimestampMarks>,
}

impl FrameRecorder<'_> {
    /// Writes the plan's timestamps at `at`, if the frame is timed.
    fn mark(&self, timestamps: &[Timestamp], at: Moment) {
        let Some(m) = self.marks else { return };
        // The frame's start waits for its output (a window's acquired image) at colour output;
        // every other mark, for the work before it.
        let stage = if at == Moment::FrameStart {
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        } else {
            vk::PipelineStageFlags::BOTTOM_OF_PIPE
        };
        for t in timestamps.iter().filter(|t| t.at == at) {
            // SAFETY: the query was reset at the start of the frame.
            unsafe {
                self.renderer.ctx.device.cmd_write_timestamp(
                    self.cmd,
                    stage,
                    m.pool,
                    m.first + t.index,
                );
            }
        }
    }

    pub(super) fn record(&self, plan: &FramePlan) {
        let marks = &plan.timestamps;
        self.mark(marks, Moment::FrameStart);
        // The drawn instances: the GPU's culling pass, timed with the frame, or the CPU's list.
        self.renderer.record_instances(self.cmd, self.slot, plan);
        for (index, pass) in plan.passes.iter().enumerate() {
            self.mark(marks, Moment::BeforePass(index));
            let r = self.renderer;
            let target = r.reflection_targets.get(pass.slot as usize);
            match (pass.kind, target.map(|t| &t.levels.passes)) {
                (PassKind::Downsample, Some(levels)) => {
                    levels.record_level(&r.ctx, self.cmd, &r.pyramid, pass.level);
                }
                (PassKind::BlurResolve, Some(levels)) => {
                    levels.record_blur_resolve(&r.ctx, self.cmd, &r.pyramid);
                }
                (PassKind::Downsample | PassKind::BlurResolve, None) => {
                    debug_assert!(false, "a pyramid pass of a target the pool has not made");
                }
                _ => self.record_pass(plan, index, pass),
            }
            self.mark(marks, Moment::AfterPass(index));
        }
    }

    fn record_pass(&self, plan: &FramePlan, index: usize, pass: &PassPlan) {
        let device = &self.renderer.ctx.device;
        let extent = vk::Extent2D {
            width: pass.size.0,
            height: pass.size.1,
        };
        let full = PixelRect::full(extent.width, extent.height);
        let clears = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: pass.clears.color,
                },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: pass.clears.depth,
                    stencil: pass.clears.stencil,
                },
            },
        ];
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.renderer.render_passes.of(pass.kind, &pass.ops))
            .framebuffer(self.framebuffer(pass))
            .render_area(rect(full))
            .clear_values(&clears);
        let viewport = [whole_viewport(extent)];
        // SAFETY: the command buffer is recording, outside a render pass.
        unsafe {
            device.cmd_begin_render_pass(self.cmd, &begin, vk::SubpassContents::INLINE);
            device.cmd_set_viewport(self.cmd, 0, &viewport);
        }
        let mut bound = Bound::default();
        for (i, draw) in pass.draws.iter().enumerate() {
            self.mark(
                &plan.timestamps,
                Moment::InPass {
                    pass: index,
                    draw: i,
                },
            );
            self.draw(draw, draw.scissor.unwrap_or(full), &mut bound);
        }
        let end = Moment::InPass {
            pass: index,
            draw: pass.draws.len(),
        };
        self.mark(&plan.timestamps, end);
        // SAFETY: inside the render pass begun above.
        unsafe { device.cmd_end_render_pass(self.cmd) };
    }

    /// The framebuffer `pass` draws into: its reflection target's, or the frame's.
    fn framebuffer(&self, pass: &PassPlan) -> vk::Framebuffer {
        match pass.kind {
            PassKind::ReflectionTexture => self
                .renderer
                .reflection_targets
                .get(pass.slot as usize)
                .map_or(vk::Framebuffer::null(), |t| t.framebuffer),
            kind => self.framebuffers.of(kind),
        }
    }

    fn draw(&self, draw: &plan::Draw, scissor: PixelRect, bound: &mut Bound) {
        let r = self.renderer;
        let device = &r.ctx.device;
        // SAFETY: recording inside a render pass compatible with every pipeline; the buffers and
        // the set live as long as the renderer.
        unsafe {
            let changes = bound.changes(draw, scissor);
            if let Some(pipeline) = changes.pipeline {
                device.cmd_bind_pipeline(
                    self.cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    r.pipelines[pipeline.index()],
                );
            }
            if let Some((world, texture, reflection)) = changes.world {
                let offsets = [(world.index() as u64 * r.uniform_stride) as u32];
                device.cmd_bind_descriptor_sets(
                    self.cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    r.layout.layout,
                    0,
                    &[self.sets[set_index(texture, reflection)]],
                    &offsets,
                );
            }
            if let Some(reference) = changes.stencil_reference {
                device.cmd_set_stencil_reference(
                    self.cmd,
                    vk::StencilFaceFlags::FRONT_AND_BACK,
                    reference,
                );
            }
            if let Some(scissor) = changes.scissor {
                device.cmd_set_scissor(self.cmd, 0, &[rect(scissor)]);
            }
            if draw.geometry == Geometry::Screen {
                // Its vertices come from their index: no buffers, no index.
                device.cmd_draw(self.cmd, 3, 1, 0, 0);
                return;
            }
            if let Some(ground) = changes.quad_buffers {
                let (vertices, indices, index_type) = if ground {
                    (&r.ground_vertices, &r.ground_indices, vk::IndexType::UINT16)
                } else {
                    (&r.mesh_vertices, &r.mesh_indices, vk::IndexType::UINT32)
                };
                device.cmd_bind_vertex_buffers(self.cmd, 0, &[vertices.raw], &[0]);
                device.cmd_bind_index_buffer(self.cmd, indices.raw, 0, index_type);
            }
            if let Some(output) = draw.culled {
                // The culling pass wrote the output's survivors and its command.
                let (buffer, commands) = self.indirect;
                let size = std::mem::size_of::<DrawCommand>() as u64;
                let offset = commands + output as u64 * size;
                device.cmd_draw_indexed_indirect(self.cmd, buffer, offset, 1, size as u32);
                return;
            }
            let range = index_range(draw.geometry, &r.meshes);
            device.cmd_draw_indexed(
                self.cmd,
                range.index_count,
                draw.instances.end - draw.instances.start,
                range.first_index,
                range.base_vertex,
                draw.instances.start,
            );
        }
    }
}

fn rect(r: PixelRect) -> vk::Rect2D {
    vk::Rect2D {
        offset: vk::Offset2D {
            x: r.x as i32,
            y: r.y as i32,
        },
        extent: vk::Extent2D {
            width: r.width,
            height: r.height,
        },
    }
}
