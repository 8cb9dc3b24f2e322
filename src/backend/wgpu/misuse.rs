//! Deliberate misuses of the renderer's device, for the tests that prove a validation error
//! fails the frame (or the renderer's [`WgpuRenderer::finish`]).

use ash::vk;

use super::WgpuRenderer;

/// A misuse, each caught by a different check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Misuse {
    /// A queue write past a buffer's end: wgpu-core's validation.
    BufferWriteOutOfRange,
    /// A Vulkan buffer of size 0 made on wgpu's device: only the Khronos layer sees it.
    ZeroSizedVulkanBuffer,
    /// A Vulkan buffer made on wgpu's device and never destroyed: the layer's report at
    /// device destruction.
    LeakedVulkanBuffer,
}

impl WgpuRenderer {
    /// Commits `misuse` on the renderer's device (tests only).
    pub fn misuse(&self, misuse: Misuse) {
        let _scope = self.validation.enter();
        match misuse {
            Misuse::BufferWriteOutOfRange => {
                let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("misuse: written past its end"),
                    size: 16,
                    usage: wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                self.queue.write_buffer(&buffer, 8, &[0; 16]);
            }
            Misuse::ZeroSizedVulkanBuffer => {
                if let Some(buffer) = self.raw_buffer(0) {
                    self.destroy_raw_buffer(buffer);
                }
            }
            Misuse::LeakedVulkanBuffer => {
                let _leaked = self.raw_buffer(16);
            }
        }
    }

    /// A Vulkan buffer of `size` bytes on the device wgpu opened, if the call succeeded.
    fn raw_buffer(&self, size: u64) -> Option<vk::Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(vk::BufferUsageFlags::TRANSFER_DST);
        // SAFETY: the device is wgpu's Vulkan device, alive while `self` is; a buffer without
        // memory is never used.
        unsafe {
            let hal = self.device.as_hal::<wgpu::hal::api::Vulkan>()?;
            hal.raw_device().create_buffer(&info, None).ok()
        }
    }

    fn destroy_raw_buffer(&self, buffer: vk::Buffer) {
        // SAFETY: `buffer` was made on this device by `raw_buffer` and nothing uses it.
        unsafe {
            if let Some(hal) = self.device.as_hal::<wgpu::hal::api::Vulkan>() {
                hal.raw_device().destroy_buffer(buffer, None);
            }
        }
    }
}
