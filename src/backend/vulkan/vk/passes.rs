//! The render passes of the frame.
//!
//! Stages 1–3 draw in one pass ([`PassKind::Single`]). Stage 4 splits the frame in two passes that
//! share the colour and depth-stencil attachments:
//! - [`PassKind::Reflection`] clears colour, depth and stencil; draws the mask and the reflected
//!   objects; stores colour (depth is dead: the oblique projection's depths mean nothing to the
//!   main view; stencil is kept only where it is read back);
//! - [`PassKind::Composition`] loads colour (and stencil where it is read back), clears depth,
//!   draws the ground and the objects, and resolves the multisampled colour into the output.
//!
//! The texture method's [`PassKind::ReflectionTexture`] clears colour, depth and stencil (to 1,
//! so the masked pipelines draw everywhere), draws the reflected objects at the reflection
//! texture's size, and resolves (or, at one sample, leaves) its colour in the texture, in
//! `SHADER_READ_ONLY_OPTIMAL`, for the frame's single pass to sample.
//!
//! The load and store operations are the plan's ([`PassKind::ops`]).
//!
//! Attachments, in framebuffer order: 0 colour (multisampled, or the output itself at 1 sample),
//! 1 depth-stencil, 2 the output as resolve target (multisampled only), 3 a single-sample
//! depth-stencil resolve target (multisampled and stencil read-back only; stencil and depth
//! resolved with `SAMPLE_ZERO`, Vulkan 1.2's depth-stencil resolve).
//!
//! Dependencies. Into every pass, from earlier commands (`EXTERNAL → 0`): colour writes and
//! depth-stencil writes (late fragment tests: store ops and resolves happen there or in colour
//! output) before this pass's load ops, clears and tests (early and late fragment tests, colour
//! output), and earlier transfers (a read-back of the previous frame) before the new writes. This is
//! what makes pass 2's loads see pass 1's stores, the hazard of wgpu issue 5231. Out of the final
//! pass (`0 → EXTERNAL`): colour and depth-stencil writes, resolves included, before the consumer
//! of the output (transfer for read-back, the presentation engine's semaphore for a swapchain).
//! The reflection pass has the same outgoing dependency, so that the four passes stay
//! compatible and one pipeline per state serves them all.

use ash::vk;

use super::Context;
use crate::Result;

use crate::error::VkResultExt;
pub use crate::plan::PassKind;
use crate::plan::{LoadOp, PassOps, StoreOp, TargetKind};

/// What the passes need to know of the target they draw into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetFormat {
    pub color_format: vk::Format,
    pub depth_format: vk::Format,
    pub samples: vk::SampleCountFlags,
    /// The output image's layout after the frame.
    pub output_layout: vk::ImageLayout,
    /// The stage and access that consume the output after the frame.
    pub output_consumer: (vk::PipelineStageFlags, vk::AccessFlags),
    /// Keep the final stencil in a single-sample image for `vkCmdCopyImageToBuffer`.
    pub stencil_readback: bool,
}

impl TargetFormat {
    pub fn multisampled(&self) -> bool {
        self.samples != vk::SampleCountFlags::TYPE_1
    }

    /// Attachment count of `kind`'s framebuffer.
    pub fn attachment_count(&self, kind: PassKind) -> usize {
        if kind.target() == TargetKind::ReflectionTexture {
            // Colour (multisampled, or the texture itself), depth-stencil, the texture resolved.
            return if self.multisampled() { 3 } else { 2 };
        }
        match (
            self.multisampled() && kind.is_final(),
            self.stencil_readback,
        ) {
            (false, _) => 2,
            (true, false) => 3,
            (true, true) => 4,
        }
    }

    /// Layout the depth-stencil attachment is left in by a final pass.
    pub fn depth_final_layout(&self) -> vk::ImageLayout {
        if self.stencil_readback && !self.multisampled() {
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL
        } else {
            vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
        }
    }
}

/// The viewport over all of a target of `extent`, depth 0 to 1.
pub fn whole_viewport(extent: vk::Extent2D) -> vk::Viewport {
    vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    }
}

/// The scene's render passes, all compatible (one pipeline per state serves them all): one per
/// kind of [`PassKind::SCENE`], and the texture method's reflection pass that keeps its
/// multisampled colour for the blur resolve ([`PassOps::samples`]), the other's framebuffers
/// serving it. Owned by the renderer; destroyed by it after every framebuffer and pipeline.
pub struct ScenePasses {
    by_kind: [vk::RenderPass; PassKind::SCENE.len()],
    keeping_samples: vk::RenderPass,
}

impl ScenePasses {
    pub fn null() -> ScenePasses {
        ScenePasses {
            by_kind: [vk::RenderPass::null(); PassKind::SCENE.len()],
            keeping_samples: vk::RenderPass::null(),
        }
    }

    /// The passes drawing into `target`. On failure nothing is left behind.
    pub fn new(ctx: &Context, target: &TargetFormat) -> Result<ScenePasses> {
        let mut this = ScenePasses::null();
        let mut fill = || -> Result<()> {
            for kind in PassKind::SCENE {
                this.by_kind[kind.index()] =
                    create_render_pass(ctx, target, kind, StoreOp::DontCare)?;
            }
            this.keeping_samples =
                create_render_pass(ctx, target, PassKind::ReflectionTexture, StoreOp::Store)?;
            Ok(())
        };
        match fill() {
            Ok(()) => Ok(this),
            Err(err) => {
                this.destroy(ctx);
                Err(err)
            }
        }
    }

    /// The pass of `kind` with the plan's `ops`.
    pub fn of(&self, kind: PassKind, ops: &PassOps) -> vk::RenderPass {
        if kind == PassKind::ReflectionTexture && ops.samples == StoreOp::Store {
            self.keeping_samples
        } else {
            self.kind(kind)
        }
    }

    /// The pass of `kind` that keeps no samples: what framebuffers and pipelines are made for.
    pub fn kind(&self, kind: PassKind) -> vk::RenderPass {
        self.by_kind[kind.index()]
    }

    pub fn destroy(&mut self, ctx: &Context) {
        for pass in self.by_kind.into_iter().chain([self.keeping_samples]) {
            // SAFETY: no framebuffer, pipeline or pending command buffer uses it any more; null
            // is ignored.
            unsafe { ctx.device.destroy_render_pass(pass, None) };
        }
        *self = ScenePasses::null();
    }
}

/// The render pass of `kind` drawing into `target`: its attachments from the plan's operations
/// ([`PassKind::ops`], a multisampled colour it resolves stored as `samples` says), resolves
/// where the pass is multisampled and hands its colour on, and the dependencies every pass
/// shares.
fn create_render_pass(
    ctx: &Context,
    target: &TargetFormat,
    kind: PassKind,
    samples: StoreOp,
) -> Result<vk::RenderPass> {
    let shape = Shape::of(target, kind, samples);
    let mut attachments = vec![
        color_attachment(target, &shape),
        depth_attachment(target, &shape),
    ];
    let color_refs = [reference(0, COLOR_LAYOUT, vk::ImageAspectFlags::COLOR)];
    let depth_ref = reference(1, DEPTH_LAYOUT, DEPTH_STENCIL);
    let resolve_ref = [reference(2, COLOR_LAYOUT, vk::ImageAspectFlags::COLOR)];
    let depth_resolve_ref = reference(3, DEPTH_LAYOUT, DEPTH_STENCIL);
    let mut subpass = vk::SubpassDescription2::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_refs)
        .depth_stencil_attachment(&depth_ref);
    // SAMPLE_ZERO is the one mode every Vulkan 1.2 device supports for both aspects.
    let mut depth_resolve = vk::SubpassDescriptionDepthStencilResolve::default()
        .depth_resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
        .stencil_resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
        .depth_stencil_resolve_attachment(&depth_resolve_ref);
    if shape.resolves {
        attachments.push(single_sample(target.color_format, shape.resolved_layout));
        subpass = subpass.resolve_attachments(&resolve_ref);
        if target.stencil_readback && !shape.texture {
            // Only the stencil is kept: read-back copies it.
            let stencil = single_sample(target.depth_format, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::STORE);
            attachments.push(stencil);
            subpass = subpass.push_next(&mut depth_resolve);
        }
    }
    create(ctx, &attachments, &[subpass], &dependencies(target))
}

/// `vkCreateRenderPass2` of these attachments, subpasses and dependencies.
pub(crate) fn create(
    ctx: &Context,
    attachments: &[vk::AttachmentDescription2],
    subpasses: &[vk::SubpassDescription2],
    dependencies: &[vk::SubpassDependency2],
) -> Result<vk::RenderPass> {
    let info = vk::RenderPassCreateInfo2::default()
        .attachments(attachments)
        .subpasses(subpasses)
        .dependencies(dependencies);
    // SAFETY: every array the create info points to lives until the call returns.
    Ok(unsafe {
        ctx.device
            .create_render_pass2(&info, None)
            .named("vkCreateRenderPass2")?
    })
}

const COLOR_LAYOUT: vk::ImageLayout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
const DEPTH_LAYOUT: vk::ImageLayout = vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
const DEPTH_STENCIL: vk::ImageAspectFlags = vk::ImageAspectFlags::from_raw(
    vk::ImageAspectFlags::DEPTH.as_raw() | vk::ImageAspectFlags::STENCIL.as_raw(),
);

/// What decides a pass's attachments: the plan's operations and where its colour goes.
struct Shape {
    kind: PassKind,
    ops: PassOps,
    multisampled: bool,
    /// The texture method's reflection pass: its colour is sampled by the next pass.
    texture: bool,
    /// The multisampled colour is resolved into a single-sample image the pass hands on.
    resolves: bool,
    /// The layout the handed-on colour is left in.
    resolved_layout: vk::ImageLayout,
}

impl Shape {
    fn of(target: &TargetFormat, kind: PassKind, samples: StoreOp) -> Shape {
        let multisampled = target.multisampled();
        let texture = kind.target() == TargetKind::ReflectionTexture;
        Shape {
            kind,
            ops: PassOps {
                samples,
                ..kind.ops(target.stencil_readback)
            },
            multisampled,
            texture,
            resolves: multisampled && (kind.is_final() || texture),
            resolved_layout: if texture {
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            } else {
                target.output_layout
            },
        }
    }
}

fn load(op: LoadOp) -> vk::AttachmentLoadOp {
    match op {
        LoadOp::Clear => vk::AttachmentLoadOp::CLEAR,
        LoadOp::Load => vk::AttachmentLoadOp::LOAD,
        LoadOp::DontCare => vk::AttachmentLoadOp::DONT_CARE,
    }
}

fn store(op: StoreOp) -> vk::AttachmentStoreOp {
    match op {
        StoreOp::Store => vk::AttachmentStoreOp::STORE,
        StoreOp::DontCare => vk::AttachmentStoreOp::DONT_CARE,
    }
}

/// The colour attachment: loaded and stored as the plan says, except that a multisampled colour
/// the pass resolves is kept only for a pass that reads its samples (left then for sampling).
fn color_attachment(target: &TargetFormat, shape: &Shape) -> vk::AttachmentDescription2<'static> {
    let (load_op, store_op) = shape.ops.color;
    let loads = load_op == LoadOp::Load;
    let keeps_samples = shape.resolves && shape.ops.samples == StoreOp::Store;
    let hands_on = !shape.multisampled && (shape.kind.is_final() || shape.texture);
    vk::AttachmentDescription2::default()
        .format(target.color_format)
        .samples(target.samples)
        .load_op(load(load_op))
        .store_op(if shape.resolves {
            store(shape.ops.samples)
        } else {
            store(store_op)
        })
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(if loads {
            COLOR_LAYOUT
        } else {
            vk::ImageLayout::UNDEFINED
        })
        .final_layout(if hands_on {
            shape.resolved_layout
        } else if keeps_samples {
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
        } else {
            COLOR_LAYOUT
        })
}

/// The depth-stencil attachment, as the plan says; a multisampled final pass needs no stored
/// stencil beyond the single-sample resolve that read-back copies from.
fn depth_attachment(target: &TargetFormat, shape: &Shape) -> vk::AttachmentDescription2<'static> {
    let ops = shape.ops;
    let final_pass = shape.kind.is_final();
    let keeps_stencil = ops.stencil.1 == StoreOp::Store && !(shape.multisampled && final_pass);
    let loads = ops.depth.0 == LoadOp::Load || ops.stencil.0 == LoadOp::Load;
    vk::AttachmentDescription2::default()
        .format(target.depth_format)
        .samples(target.samples)
        .load_op(load(ops.depth.0))
        .store_op(store(ops.depth.1))
        .stencil_load_op(load(ops.stencil.0))
        .stencil_store_op(if keeps_stencil {
            vk::AttachmentStoreOp::STORE
        } else {
            vk::AttachmentStoreOp::DONT_CARE
        })
        .initial_layout(if loads {
            DEPTH_LAYOUT
        } else {
            vk::ImageLayout::UNDEFINED
        })
        .final_layout(if final_pass {
            target.depth_final_layout()
        } else {
            DEPTH_LAYOUT
        })
}

/// A single-sample resolve target of `format`, written whole, left in `final_layout`.
fn single_sample(
    format: vk::Format,
    final_layout: vk::ImageLayout,
) -> vk::AttachmentDescription2<'static> {
    vk::AttachmentDescription2::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(final_layout)
}

fn reference(
    attachment: u32,
    layout: vk::ImageLayout,
    aspect: vk::ImageAspectFlags,
) -> vk::AttachmentReference2<'static> {
    vk::AttachmentReference2::default()
        .attachment(attachment)
        .layout(layout)
        .aspect_mask(aspect)
}

/// The dependencies every pass has (the module docs say why each).
fn dependencies(target: &TargetFormat) -> [vk::SubpassDependency2<'static>; 2] {
    // Legacy stage and access masks: `VkMemoryBarrier2` in a dependency needs synchronization2,
    // which Vulkan 1.2 devices need not have.
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let attachment_writes =
        vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
    // Earlier fragment shaders too: the texture method's reflection pass overwrites the texture
    // the previous frame's ground sampled (an execution dependency suffices for that hazard).
    let incoming = vk::SubpassDependency2::default()
        .src_subpass(vk::SUBPASS_EXTERNAL)
        .dst_subpass(0)
        .src_stage_mask(
            attachment_stages
                | vk::PipelineStageFlags::TRANSFER
                | vk::PipelineStageFlags::FRAGMENT_SHADER,
        )
        .src_access_mask(attachment_writes)
        .dst_stage_mask(attachment_stages)
        .dst_access_mask(
            attachment_writes
                | vk::AccessFlags::COLOR_ATTACHMENT_READ
                | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
        );
    // Every pass carries the same outgoing dependency, the reflection passes too: one pipeline
    // serves all four passes only if they are compatible, and compatible render passes have
    // identical dependencies. It orders the pass's writes (resolves included) before the output's
    // consumer and before fragment shaders' reads: the texture method's ground samples the
    // reflection texture. For the stencil method's reflection pass the next pass's incoming
    // dependency already orders its writes before anything that reads them.
    let (consumer_stage, consumer_access) = target.output_consumer;
    let outgoing = vk::SubpassDependency2::default()
        .src_subpass(0)
        .dst_subpass(vk::SUBPASS_EXTERNAL)
        .src_stage_mask(attachment_stages)
        .src_access_mask(attachment_writes)
        .dst_stage_mask(consumer_stage | vk::PipelineStageFlags::FRAGMENT_SHADER)
        .dst_access_mask(consumer_access | vk::AccessFlags::SHADER_READ);
    [incoming, outgoing]
}
