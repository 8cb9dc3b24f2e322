//! Recording one frame's plan into a command buffer: its passes, with their clears, viewports
//! and scissors (the texture method's reflection pass at its texture's size), and its draws,
//! binding only what changes from one draw to the next.

use ash::vk;

use super::Renderer;
use crate::culling::PixelRect;
use crate::plan::bound::Bound;
use crate::plan::meshes::index_range;
use crate::plan::{self, FramePlan, Geometry, PassKind};
use crate::vk::framebuffers::Framebuffers;
use crate::vk::passes::whole_viewport;
use crate::vk::timing::TimestampMarks;

/// Records one frame's commands.
pub(super) struct FrameRecorder<'a> {
    pub(super) renderer: &'a Renderer,
    pub(super) cmd: vk::CommandBuffer,
    pub(super) framebuffers: &'a Framebuffers,
    /// One per mirror texture.
    pub(super) sets: &'a [vk::DescriptorSet],
    pub(super) marks: Option<TimestampMarks>,
}

impl FrameRecorder<'_> {
    /// Writes timestamp `index` of the frame, if it is timed.
    pub(super) fn mark(&self, index: u32, stage: vk::PipelineStageFlags) {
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

    pub(super) fn record(&self, plan: &FramePlan) {
        let device = &self.renderer.ctx.device;
        let frame_extent = self.framebuffers.extent;
        let mut reflection_marked = false;
        for pass in &plan.passes {
            // The texture method's reflection pass draws at the texture's size, its scissors
            // scaled from the frame's; its stencil starts at 1, inside the mask everywhere.
            let texture = pass.kind == PassKind::ReflectionTexture;
            let extent = match (texture, self.framebuffers.reflection_extent) {
                (true, Some(extent)) => extent,
                _ => frame_extent,
            };
            let full = PixelRect::full(extent.width, extent.height);
            let scale = |r: PixelRect| {
                if texture {
                    r.scaled(
                        (frame_extent.width, frame_extent.height),
                        (extent.width, extent.height),
                    )
                } else {
                    r
                }
            };
            let clears = [
                vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: plan.clear_color,
                    },
                },
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: u32::from(texture),
                    },
                },
            ];
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(self.renderer.render_passes[pass.kind.index()])
                .framebuffer(self.framebuffers.of(pass.kind))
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
                if pass.kind == PassKind::Single && i == pass.reflection_draws {
                    self.end_reflection(&mut reflection_marked);
                }
                let scissor = draw.scissor.map_or(full, scale);
                self.draw(draw, scissor, &mut bound);
            }
            if pass.kind == PassKind::Single && pass.draws.len() == pass.reflection_draws {
                self.end_reflection(&mut reflection_marked);
            }
            // SAFETY: inside the render pass begun above.
            unsafe { device.cmd_end_render_pass(self.cmd) };
            match pass.kind {
                PassKind::Reflection => self.end_reflection(&mut reflection_marked),
                PassKind::ReflectionTexture => {
                    self.mark(1, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
                    if plan.blur {
                        if let Some(pyramid) = &self.framebuffers.pyramid {
                            pyramid.record(&self.renderer.ctx, self.cmd, &self.renderer.pyramid);
                        }
                    }
                    self.mark(2, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
                    reflection_marked = true;
                }
                _ => {}
            }
        }
        self.end_reflection(&mut reflection_marked);
    }

    /// Marks the reflection's end, once, and the pyramid's at the same point (this frame has
    /// none).
    fn end_reflection(&self, marked: &mut bool) {
        if !*marked {
            self.mark(1, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            self.mark(2, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            *marked = true;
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
            if let Some((world, texture)) = changes.world {
                let offsets = [(world.index() as u64 * r.uniform_stride) as u32];
                device.cmd_bind_descriptor_sets(
                    self.cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    r.layout.layout,
                    0,
                    &[self.sets[texture as usize]],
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
            if let Some(ground) = changes.ground_buffers {
                let (vertices, indices, index_type) = if ground {
                    (&r.ground_vertices, &r.ground_indices, vk::IndexType::UINT16)
                } else {
                    (&r.mesh_vertices, &r.mesh_indices, vk::IndexType::UINT32)
                };
                device.cmd_bind_vertex_buffers(self.cmd, 0, &[vertices.raw], &[0]);
                device.cmd_bind_index_buffer(self.cmd, indices.raw, 0, index_type);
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
