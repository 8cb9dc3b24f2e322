//! Executing a [`FramePlan`] on wgpu: one render pass per planned pass on its target with the
//! plan's size, operations and clears, one `draw_indexed` of an instance range per planned draw,
//! binding only what changes from one draw to the next (the model is the Vulkan renderer's
//! `FrameRecorder`), and the plan's timestamps where passes begin and end.

use crate::culling::PixelRect;
use crate::plan::bound::Bound;
use crate::plan::meshes::index_range;
use crate::plan::{
    self, FramePlan, Geometry, LoadOp, Moment, PassKind, PassPlan, StoreOp, TargetKind,
};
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

/// The frame's bind group as a pass has bound it: the world block with its textures, and the
/// command slot's offset (a culled draw's own where the adapter has no
/// indirect-first-instance: `indirect`), both bound by one call.
#[derive(Default)]
struct BoundSet {
    world: Option<(plan::WorldBlock, u32, Option<u32>)>,
    slot: Option<u32>,
}

/// The attachments of a scene pass.
struct Attachments<'a> {
    color: &'a wgpu::TextureView,
    resolve: Option<&'a wgpu::TextureView>,
    color_store: wgpu::StoreOp,
    depth: &'a wgpu::TextureView,
}

impl WgpuRenderer {
    /// Records the plan's passes into `encoder`, the final one into `output`, with the
    /// timestamps of frame slot `slot`; the frame's data must have been written.
    pub(super) fn record_passes(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &FramePlan,
        output: &wgpu::TextureView,
        slot: usize,
    ) -> Result<()> {
        let at = |moment: Moment| {
            plan.timestamps
                .iter()
                .find(|s| s.at == moment)
                .map(|s| s.index)
        };
        // The frame starts with its compute passes (the animation, the GPU's culling), timed
        // with the frame; without any, with its first render pass.
        let queries = self.timestamps.get(slot).map(|t| &t.queries);
        let start = queries.zip(at(Moment::FrameStart));
        let started = self.record_instances(encoder, plan, start);
        for (index, pass) in plan.passes.iter().enumerate() {
            let frame_start = at(Moment::FrameStart).filter(|_| index == 0 && !started);
            let begins = at(Moment::BeforePass(index)).or(frame_start);
            let ends = at(Moment::AfterPass(index));
            let timestamps = match self.timestamps.get(slot) {
                Some(t) if begins.is_some() || ends.is_some() => {
                    Some(wgpu::RenderPassTimestampWrites {
                        query_set: &t.queries,
                        beginning_of_pass_write_index: begins,
                        end_of_pass_write_index: ends,
                    })
                }
                _ => None,
            };
            if pass.kind == PassKind::Downsample {
                let r = self.reflection_target(pass)?;
                let levels = (&r.levels[..], &r.pyramid_groups[..]);
                self.pyramid
                    .record_level(encoder, levels, pass.level, timestamps);
                continue;
            }
            if pass.kind == PassKind::BlurResolve {
                let r = self.reflection_target(pass)?;
                let group = r.blur_resolve_group.as_ref().ok_or_else(|| {
                    Error::Unsupported("wgpu: a blur resolve of a single-sample target".into())
                })?;
                self.pyramid
                    .record_blur_resolve(encoder, (&r.levels[0], group), timestamps);
                continue;
            }
            let attachments = self.attachments(pass, output)?;
            let mut rpass = self.begin(encoder, pass, &attachments, timestamps);
            let mut bound = (Bound::default(), BoundSet::default());
            let full = PixelRect::full(pass.size.0, pass.size.1);
            for draw in &pass.draws {
                let scissor = draw.scissor.unwrap_or(full);
                self.draw(&mut rpass, draw, scissor, &mut bound)?;
            }
        }
        Ok(())
    }

    /// The views a scene pass draws into: the reflection texture's (resolved into its first
    /// level where multisampled) or the frame's (resolved into `output` at the frame's end).
    fn attachments<'a>(
        &'a self,
        pass: &PassPlan,
        output: &'a wgpu::TextureView,
    ) -> Result<Attachments<'a>> {
        let targets = &self.targets;
        if pass.kind.target() == TargetKind::ReflectionTexture {
            let r = self.reflection_target(pass)?;
            let (color, resolve, color_store) = match &r.multisampled {
                // Kept where a blur resolve reads the samples.
                Some(ms) => (ms, Some(&r.levels[0]), store(pass.ops.samples)),
                None => (&r.levels[0], None, wgpu::StoreOp::Store),
            };
            return Ok(Attachments {
                color,
                resolve,
                color_store,
                depth: &r.depth_view,
            });
        }
        // A multisampled final pass resolves into the output; its samples are needed no further.
        let (color, resolve, color_store) = match &targets.multisampled {
            Some(ms) if pass.kind.is_final() => (ms, Some(output), wgpu::StoreOp::Discard),
            Some(ms) => (ms, None, store(pass.ops.color.1)),
            None => (output, None, store(pass.ops.color.1)),
        };
        Ok(Attachments {
            color,
            resolve,
            color_store,
            depth: &targets.depth_view,
        })
    }

    /// The reflection target a reflection-texture or downsample pass draws into.
    fn reflection_target(&self, pass: &PassPlan) -> Result<&super::targets::ReflectionTargets> {
        self.reflection_targets
            .get(pass.slot as usize)
            .ok_or_else(|| {
                Error::Unsupported(format!(
                    "wgpu: a {:?} pass of reflection target {} the renderer has not made",
                    pass.kind, pass.slot
                ))
            })
    }

    fn begin<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        pass: &PassPlan,
        attachments: &Attachments<'_>,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> wgpu::RenderPass<'e> {
        let (ops, clears) = (&pass.ops, &pass.clears);
        let c = clears.color;
        let color = wgpu::Color {
            r: c[0] as f64,
            g: c[1] as f64,
            b: c[2] as f64,
            a: c[3] as f64,
        };
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(match pass.kind {
                PassKind::Single => "single pass",
                PassKind::Reflection => "reflection pass",
                PassKind::Composition => "composition pass",
                PassKind::ReflectionTexture => "reflection texture pass",
                PassKind::Downsample => "pyramid level",
                PassKind::BlurResolve => "blur resolve",
            }),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: attachments.color,
                depth_slice: None,
                resolve_target: attachments.resolve,
                ops: wgpu::Operations {
                    load: load(ops.color.0, color),
                    store: attachments.color_store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: attachments.depth,
                depth_ops: Some(wgpu::Operations {
                    load: load(ops.depth.0, clears.depth),
                    store: store(ops.depth.1),
                }),
                stencil_ops: Some(wgpu::Operations {
                    load: load(ops.stencil.0, clears.stencil),
                    store: store(ops.stencil.1),
                }),
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }

    fn draw(
        &self,
        rpass: &mut wgpu::RenderPass<'_>,
        draw: &plan::Draw,
        scissor: PixelRect,
        (bound, set): &mut (Bound, BoundSet),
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
        let data = &self.frame_data;
        let slot = data.slot_offset(draw.culled);
        if let Some(world) = changes.world {
            set.world = Some(world);
        }
        if changes.world.is_some() || set.slot != Some(slot) {
            let (world, texture, reflection) = set.world.expect("the first draw binds its world");
            let group = data.group(texture, reflection)?;
            rpass.set_bind_group(0, group, &[data.world_offset(world), slot]);
            set.slot = Some(slot);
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
        if let Some(ground) = changes.quad_buffers {
            if ground {
                rpass.set_vertex_buffer(0, self.geometry.ground_vertices.slice(..));
                rpass.set_index_buffer(
                    self.geometry.ground_indices.slice(..),
                    wgpu::IndexFormat::Uint16,
                );
            } else {
                rpass.set_vertex_buffer(0, self.geometry.mesh_vertices.slice(..));
                rpass.set_index_buffer(
                    self.geometry.mesh_indices.slice(..),
                    wgpu::IndexFormat::Uint32,
                );
            }
        }
        if let Some(output) = draw.culled {
            // The culling pass wrote the output's survivors and its command.
            let offset = self.frame_data.command_offset(output);
            rpass.draw_indexed_indirect(self.frame_data.commands(), offset);
            return Ok(());
        }
        let range = index_range(draw.geometry, &self.geometry.meshes);
        rpass.draw_indexed(
            range.first_index..range.first_index + range.index_count,
            range.base_vertex,
            draw.instances.clone(),
        );
        Ok(())
    }
}
