//! Executing a [`FramePlan`] on wgpu: one render pass per planned pass with the plan's load and
//! store operations, one `draw_indexed` of an instance range per planned draw, binding only what
//! changes from one draw to the next (the model is the Vulkan renderer's `FrameRecorder`).

use crate::culling::PixelRect;
use crate::plan::bound::Bound;
use crate::plan::meshes::index_range;
use crate::plan::{self, FramePlan, Geometry, LoadOp, PassKind, StoreOp};
use crate::{Error, Result};

use super::WgpuRenderer;

/// The plan's load operation; WebGPU has no "don't care" load, a clear stands in for it.
fn load<V>(op: LoadOp, clear: V) -> wgpu::LoadOp<V> {
    match op {
        LoadOp::Load => wgpu::LoadOp::Load,
        LoadOp::Clear | LoadOp::DontCare => wgpu::LoadOp::Clear(clear),
    }
}

fn store(op: StoreOp) -> wgpu::StoreOp {
    match op {
        StoreOp::Store => wgpu::StoreOp::Store,
        StoreOp::DontCare => wgpu::StoreOp::Discard,
    }
}

impl WgpuRenderer {
    /// Records the plan's passes into `encoder`; the frame's data must have been written.
    pub(super) fn record_passes(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &FramePlan,
    ) -> Result<()> {
        let c = plan.clear_color;
        let clear = wgpu::Color {
            r: c[0] as f64,
            g: c[1] as f64,
            b: c[2] as f64,
            a: c[3] as f64,
        };
        let frame_size = (self.settings.width, self.settings.height);
        let targets = &self.targets;
        let pass_count = plan.passes.len();
        for (index, pass) in plan.passes.iter().enumerate() {
            let ops = pass.kind.ops(self.settings.stencil_readback);
            // The texture method's reflection pass draws into its own target, resolved into the
            // texture the ground samples, its scissors scaled from the frame's; its stencil
            // starts at 1, inside the mask everywhere.
            let reflection = match (pass.kind, &targets.reflection) {
                (PassKind::ReflectionTexture, Some(r)) => Some(r),
                (PassKind::ReflectionTexture, None) => {
                    return Err(Error::Unsupported(
                        "wgpu: a reflection-texture pass without its target".into(),
                    ))
                }
                _ => None,
            };
            let size = reflection.map_or(frame_size, |r| (r.width, r.height));
            let full = PixelRect::full(size.0, size.1);
            // A multisampled final pass resolves into the output; its samples are needed no
            // further.
            let (view, resolve_target, color_store) = match (reflection, &targets.multisampled) {
                (Some(r), _) => match &r.multisampled {
                    Some(ms) => (ms, Some(&r.levels[0]), wgpu::StoreOp::Discard),
                    None => (&r.levels[0], None, wgpu::StoreOp::Store),
                },
                (None, Some(ms)) if pass.kind.is_final() => {
                    (ms, Some(&targets.output_view), wgpu::StoreOp::Discard)
                }
                (None, Some(ms)) => (ms, None, store(ops.color.1)),
                (None, None) => (&targets.output_view, None, store(ops.color.1)),
            };
            let depth_view = reflection.map_or(&targets.depth_view, |r| &r.depth_view);
            // Only the frame's total is timed: splitting it where the reflection ends would take
            // a timestamp inside a pass in stages 1–3, beyond WebGPU (wgpu's native
            // TIMESTAMP_QUERY_INSIDE_PASSES).
            let timestamp_writes =
                self.timestamps
                    .as_ref()
                    .map(|t| wgpu::RenderPassTimestampWrites {
                        query_set: &t.queries,
                        beginning_of_pass_write_index: (index == 0).then_some(0),
                        end_of_pass_write_index: (index + 1 == pass_count).then_some(1),
                    });
            let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(match pass.kind {
                    PassKind::Single => "single pass",
                    PassKind::Reflection => "reflection pass",
                    PassKind::Composition => "composition pass",
                    PassKind::ReflectionTexture => "reflection texture pass",
                }),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: load(ops.color.0, clear),
                        store: color_store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: load(ops.depth.0, 1.0),
                        store: store(ops.depth.1),
                    }),
                    stencil_ops: Some(wgpu::Operations {
                        load: load(ops.stencil.0, u32::from(reflection.is_some())),
                        store: store(ops.stencil.1),
                    }),
                }),
                timestamp_writes,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let mut bound = Bound::default();
            for draw in &pass.draws {
                let scissor = draw.scissor.map_or(full, |s| {
                    if reflection.is_some() {
                        s.scaled(frame_size, size)
                    } else {
                        s
                    }
                });
                self.draw(&mut rpass, draw, scissor, reflection.is_some(), &mut bound)?;
            }
            drop(rpass);
            if let (Some(r), Some(pyramid), true) = (reflection, &self.pyramid, plan.blur) {
                pyramid.record(encoder, &r.levels);
            }
        }
        Ok(())
    }

    fn draw(
        &self,
        rpass: &mut wgpu::RenderPass<'_>,
        draw: &plan::Draw,
        scissor: PixelRect,
        drawing_reflection: bool,
        bound: &mut Bound,
    ) -> Result<()> {
        let changes = bound.changes(draw, scissor);
        if let Some(id) = changes.pipeline {
            let pipeline = self.pipelines[id.index()].as_ref().ok_or_else(|| {
                Error::Unsupported(format!(
                    "wgpu has no {id:?} pipeline (WebGPU has no clip distances)"
                ))
            })?;
            rpass.set_pipeline(pipeline);
        }
        if let Some((world, texture)) = changes.world {
            let data = &self.frame_data;
            rpass.set_bind_group(
                0,
                data.group(texture, drawing_reflection),
                &[data.world_offset(world)],
            );
        }
        if let Some(reference) = changes.stencil_reference {
            rpass.set_stencil_reference(reference);
        }
        if let Some(scissor) = changes.scissor {
            // The plan's rectangles are in y-down pixels, WebGPU's framebuffer coordinates too.
            rpass.set_scissor_rect(scissor.x, scissor.y, scissor.width, scissor.height);
        }
        if draw.geometry == Geometry::Screen {
            // Its vertices come from their index: no buffers, no index.
            rpass.draw(0..3, 0..1);
            return Ok(());
        }
        if let Some(ground) = changes.ground_buffers {
            if ground {
                rpass.set_vertex_buffer(0, self.ground_vertices.slice(..));
                rpass.set_index_buffer(self.ground_indices.slice(..), wgpu::IndexFormat::Uint16);
            } else {
                rpass.set_vertex_buffer(0, self.mesh_vertices.slice(..));
                rpass.set_index_buffer(self.mesh_indices.slice(..), wgpu::IndexFormat::Uint32);
            }
        }
        let range = index_range(draw.geometry, &self.meshes);
        rpass.draw_indexed(
            range.first_index..range.first_index + range.index_count,
            range.base_vertex,
            draw.instances.clone(),
        );
        Ok(())
    }
}
