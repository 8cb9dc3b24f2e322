//! The window's screenshots: the scene copied out of the swapchain image before the panel is
//! drawn over it (or after, with the panel), and read back as RGBA.

use ash::vk;
use image::RgbaImage;

use super::WindowGpu;
use crate::backend::vulkan::vk::resources::{color_image_barrier, whole_image_copy};

impl WindowGpu {
    /// Copies swapchain image `image` into the screenshot buffer and returns it to the layout it
    /// was in: `COLOR_ATTACHMENT_OPTIMAL` after the scene passes (the overlay pass follows), or,
    /// `with_panel`, `PRESENT_SRC_KHR` after the overlay pass (the present follows).
    pub(super) fn record_screenshot_copy(
        &self,
        cmd: vk::CommandBuffer,
        image: usize,
        with_panel: bool,
    ) {
        let device = &self.ctx.device;
        let raw = self.swapchain.images[image];
        let buffer = self.screenshot_buffer.as_ref().expect("checked by caller");
        let extent = self.swapchain.extent;
        let region = [whole_image_copy(vk::ImageAspectFlags::COLOR, extent)];
        let (layout, src_stage, next_stage, next_access) = if with_panel {
            // The overlay pass's final transition is ordered before its external dependency's
            // BOTTOM_OF_PIPE, which this barrier's first scope chains with.
            (
                vk::ImageLayout::PRESENT_SRC_KHR,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                    | vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                vk::AccessFlags::empty(),
            )
        } else {
            (
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            )
        };
        // SAFETY: recording outside a render pass; `layout` is the last pass's final layout.
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                src_stage,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[color_image_barrier(
                    raw,
                    (layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
                    (
                        vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                        vk::AccessFlags::TRANSFER_READ,
                    ),
                )],
            );
            device.cmd_copy_image_to_buffer(
                cmd,
                raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &region,
            );
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                next_stage | vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(vk::AccessFlags::HOST_READ)],
                &[],
                &[color_image_barrier(
                    raw,
                    (vk::ImageLayout::TRANSFER_SRC_OPTIMAL, layout),
                    (vk::AccessFlags::empty(), next_access),
                )],
            );
        }
    }

    /// The screenshot buffer as RGBA (swapchain images are often BGRA).
    pub(super) fn read_screenshot(&self) -> RgbaImage {
        let extent = self.swapchain.extent;
        let mut bytes = self
            .screenshot_buffer
            .as_ref()
            .expect("checked by caller")
            .read()
            .to_vec();
        if matches!(
            self.swapchain.format.format,
            vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB
        ) {
            for pixel in bytes.chunks_exact_mut(4) {
                pixel.swap(0, 2);
            }
        }
        RgbaImage::from_raw(extent.width, extent.height, bytes).expect("screenshot size")
    }
}
