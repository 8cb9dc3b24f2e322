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
use crate::plan::{LoadOp, StoreOp};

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
        if kind == PassKind::ReflectionTexture {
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

pub fn create_render_pass(
    ctx: &Context,
    target: &TargetFormat,
    kind: PassKind,
) -> Result<vk::RenderPass> {
    use vk::AttachmentLoadOp as Load;
    use vk::AttachmentStoreOp as Store;
    use vk::ImageLayout as Layout;

    let multisampled = target.multisampled();
    let clears_color = kind != PassKind::Composition;
    // The texture method's reflection pass resolves into its texture, which the next pass samples.
    let texture = kind == PassKind::ReflectionTexture;
    let resolves = multisampled && (kind.is_final() || texture);
    let resolved_layout = if texture {
        Layout::SHADER_READ_ONLY_OPTIMAL
    } else {
        target.output_layout
    };
    let color_attachment_layout = Layout::COLOR_ATTACHMENT_OPTIMAL;
    let depth_attachment_layout = Layout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL;

    let color = vk::AttachmentDescription2::default()
        .format(target.color_format)
        .samples(target.samples)
        .load_op(if clears_color {
            Load::CLEAR
        } else {
            Load::LOAD
        })
        // A multisampled colour attachment is only needed beyond a pass that does not resolve it.
        .store_op(if resolves {
            Store::DONT_CARE
        } else {
            Store::STORE
        })
        .stencil_load_op(Load::DONT_CARE)
        .stencil_store_op(Store::DONT_CARE)
        .initial_layout(if clears_color {
            Layout::UNDEFINED
        } else {
            color_attachment_layout
        })
        .final_layout(if !multisampled && (kind.is_final() || texture) {
            resolved_layout
        } else {
            color_attachment_layout
        });

    // The plan's operations; a multisampled final pass needs no stored stencil beyond the
    // single-sample resolve that read-back copies from.
    let ops = kind.ops(target.stencil_readback);
    let stencil_load = match ops.stencil.0 {
        LoadOp::Clear => Load::CLEAR,
        LoadOp::Load => Load::LOAD,
        LoadOp::DontCare => Load::DONT_CARE,
    };
    let keeps_stencil = ops.stencil.1 == StoreOp::Store && !(multisampled && kind.is_final());
    let depth_stencil = vk::AttachmentDescription2::default()
        .format(target.depth_format)
        .samples(target.samples)
        .load_op(Load::CLEAR)
        .store_op(Store::DONT_CARE)
        .stencil_load_op(stencil_load)
        .stencil_store_op(if keeps_stencil {
            Store::STORE
        } else {
            Store::DONT_CARE
        })
        .initial_layout(if kind == PassKind::Composition {
            depth_attachment_layout
        } else {
            Layout::UNDEFINED
        })
        .final_layout(if kind.is_final() {
            target.depth_final_layout()
        } else {
            depth_attachment_layout
        });

    let mut attachments = vec![color, depth_stencil];
    let resolve_ref;
    let depth_resolve_ref;
    let color_refs = [vk::AttachmentReference2::default()
        .attachment(0)
        .layout(color_attachment_layout)
        .aspect_mask(vk::ImageAspectFlags::COLOR)];
    let depth_ref = vk::AttachmentReference2::default()
        .attachment(1)
        .layout(depth_attachment_layout)
        .aspect_mask(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL);
    let mut subpass = vk::SubpassDescription2::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_refs)
        .depth_stencil_attachment(&depth_ref);

    let mut depth_resolve;
    if resolves {
        attachments.push(
            vk::AttachmentDescription2::default()
                .format(target.color_format)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(Load::DONT_CARE)
                .store_op(Store::STORE)
                .stencil_load_op(Load::DONT_CARE)
                .stencil_store_op(Store::DONT_CARE)
                .initial_layout(Layout::UNDEFINED)
                .final_layout(resolved_layout),
        );
        resolve_ref = [vk::AttachmentReference2::default()
            .attachment(2)
            .layout(color_attachment_layout)
            .aspect_mask(vk::ImageAspectFlags::COLOR)];
        subpass = subpass.resolve_attachments(&resolve_ref);
        if target.stencil_readback && !texture {
            attachments.push(
                vk::AttachmentDescription2::default()
                    .format(target.depth_format)
                    .samples(vk::SampleCountFlags::TYPE_1)
                    .load_op(Load::DONT_CARE)
                    .store_op(Store::DONT_CARE)
                    .stencil_load_op(Load::DONT_CARE)
                    .stencil_store_op(Store::STORE)
                    .initial_layout(Layout::UNDEFINED)
                    .final_layout(Layout::TRANSFER_SRC_OPTIMAL),
            );
            depth_resolve_ref = vk::AttachmentReference2::default()
                .attachment(3)
                .layout(depth_attachment_layout)
                .aspect_mask(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL);
            // SAMPLE_ZERO is the one mode every Vulkan 1.2 device supports for both aspects.
            depth_resolve = vk::SubpassDescriptionDepthStencilResolve::default()
                .depth_resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
                .stencil_resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
                .depth_stencil_resolve_attachment(&depth_resolve_ref);
            subpass = subpass.push_next(&mut depth_resolve);
        }
    }

    // Legacy stage and access masks: `VkMemoryBarrier2` in a dependency needs synchronization2,
    // which Vulkan 1.2 devices need not have.
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let attachment_writes =
        vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
    // Earlier fragment shaders too: the texture method's reflection pass overwrites the texture
    // the previous frame's ground sampled (an execution dependency suffices for that hazard).
    let mut dependencies = vec![vk::SubpassDependency2::default()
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
        )];
    // Every pass carries the same outgoing dependency, the reflection passes too: one pipeline
    // serves all four passes only if they are compatible, and compatible render passes have
    // identical dependencies. It orders the pass's writes (resolves included) before the output's
    // consumer and before fragment shaders' reads: the texture method's ground samples the
    // reflection texture. For the stencil method's reflection pass the next pass's incoming
    // dependency already orders its writes before anything that reads them.
    {
        let (consumer_stage, consumer_access) = target.output_consumer;
        dependencies.push(
            vk::SubpassDependency2::default()
                .src_subpass(0)
                .dst_subpass(vk::SUBPASS_EXTERNAL)
                .src_stage_mask(attachment_stages)
                .src_access_mask(attachment_writes)
                .dst_stage_mask(consumer_stage | vk::PipelineStageFlags::FRAGMENT_SHADER)
                .dst_access_mask(consumer_access | vk::AccessFlags::SHADER_READ),
        );
    }
    let subpasses = [subpass];
    let info = vk::RenderPassCreateInfo2::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: every array the create info points to lives until the call returns.
    Ok(unsafe {
        ctx.device
            .create_render_pass2(&info, None)
            .named("vkCreateRenderPass2")?
    })
}
