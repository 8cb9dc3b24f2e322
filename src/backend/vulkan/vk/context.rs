//! The Vulkan context: instance with the validation messenger, the chosen physical device, the
//! logical device and its graphics queue, and the memory allocator.
//!
//! Validation: `VK_LAYER_KHRONOS_validation` with a debug-utils messenger chained into instance
//! creation (so instance creation and destruction are covered too) and synchronization validation
//! enabled through `VkValidationFeaturesEXT` (the 1.3.239 layer of Debian 12 predates
//! `VK_EXT_layer_settings`). The callback only records messages into a [`ValidationLog`] shared
//! with the caller, which outlives the context so that leak reports at `vkDestroyDevice` are seen.

use std::ffi::CStr;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

pub use super::device_choice::GpuInfo;
use super::device_choice::{self, ChosenDevice};
use super::faults::Faults;
use super::instance::{
    create_instance, create_messenger, create_surface, messenger_create_info, validation_wanted,
    DebugMessenger, InstanceObjects,
};
pub use super::instance::{Validation, WindowHandles};
pub use super::validation::{ValidationLog, ValidationMessage};
use crate::error::VkResultExt;
use crate::{Error, Result};

#[derive(Clone, Debug)]
pub struct ContextOptions {
    pub validation: Validation,
    /// Case-insensitive substring of the device name; `None` picks the best device.
    pub gpu: Option<String>,
    pub instance_extensions: Vec<&'static CStr>,
    pub device_extensions: Vec<&'static CStr>,
    /// Tests only: allocations and submissions to fail on purpose.
    pub faults: Option<Arc<Faults>>,
    /// A window to present to: the context makes its surface (`Context::surface`) and takes only
    /// a device and queue family that can present to it.
    pub window: Option<WindowHandles>,
}

impl Default for ContextOptions {
    fn default() -> Self {
        ContextOptions {
            validation: if cfg!(debug_assertions) {
                Validation::IfAvailable
            } else {
                Validation::Off
            },
            gpu: None,
            instance_extensions: Vec::new(),
            device_extensions: Vec::new(),
            faults: None,
            window: None,
        }
    }
}

impl ContextOptions {
    /// For measurements and comparisons: validation exactly as asked (required or off, never the
    /// debug builds' default, which would distort timings), on the device `gpu` names.
    pub fn measuring(gpu: Option<String>, validation: bool) -> ContextOptions {
        ContextOptions {
            validation: if validation {
                Validation::Required
            } else {
                Validation::Off
            },
            gpu,
            ..ContextOptions::default()
        }
    }
}

/// The depth-stencil formats the renderer supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthFormat {
    D24S8,
    D32S8,
}

impl DepthFormat {
    pub fn vk(self) -> vk::Format {
        match self {
            DepthFormat::D24S8 => vk::Format::D24_UNORM_S8_UINT,
            DepthFormat::D32S8 => vk::Format::D32_SFLOAT_S8_UINT,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            DepthFormat::D24S8 => "d24s8",
            DepthFormat::D32S8 => "d32s8",
        }
    }
}

pub struct Context {
    // Fields in reverse creation order; `Drop` destroys them top to bottom.
    allocator: Mutex<Option<Allocator>>,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub physical_device: vk::PhysicalDevice,
    pub gpu: GpuInfo,
    /// Every device the instance reported, the chosen one included.
    pub all_gpus: Vec<GpuInfo>,
    pub properties: vk::PhysicalDeviceProperties,
    /// `shaderClipDistance`, enabled where the device has it (the clip-distance method).
    pub shader_clip_distance: bool,
    /// `samplerAnisotropy`, enabled where the device has it (anisotropic texture filtering).
    pub sampler_anisotropy: bool,
    debug: Option<DebugMessenger>,
    pub instance: ash::Instance,
    pub entry: ash::Entry,
    validation: Arc<ValidationLog>,
    validation_enabled: bool,
    faults: Option<Arc<Faults>>,
    /// The window's surface (null without one), destroyed with the context, after everything made
    /// from it (a swapchain holds an `Arc<Context>`).
    pub surface: vk::SurfaceKHR,
    surface_loader: ash::khr::surface::Instance,
}

impl Context {
    /// Makes the instance (validated as `options` asks), the window's surface where there is a
    /// window, the device with its queue, and the allocator.
    pub fn new(options: &ContextOptions) -> Result<Context> {
        crate::vulkan_loader::keep_drivers_loaded();
        // SAFETY: loading the system's Vulkan loader; nothing else runs during the load.
        let entry = unsafe { ash::Entry::load()? };
        let validation = Arc::new(ValidationLog::default());
        let validation_enabled = validation_wanted(&entry, options.validation)?;
        let mut messenger_info = messenger_create_info(&validation);
        let instance = create_instance(
            &entry,
            &options.instance_extensions,
            validation_enabled,
            &mut messenger_info,
        )?;
        let debug = if validation_enabled {
            Some(create_messenger(&entry, &instance, &messenger_info)?)
        } else {
            None
        };
        let surface_loader = ash::khr::surface::Instance::new(&entry, &instance);
        let surface = match options.window {
            Some(window) => create_surface(&entry, &instance, debug.as_ref(), window)?,
            None => vk::SurfaceKHR::null(),
        };
        let objects = InstanceObjects {
            entry,
            instance,
            debug,
            surface_loader,
            surface,
        };

        // From here on, a failure must destroy what was made: build the rest in a helper.
        match choose_device(&objects, options) {
            Ok(chosen) => Context::with_device(
                objects,
                chosen,
                validation,
                validation_enabled,
                options.faults.clone(),
            ),
            Err(err) => {
                // SAFETY: the surface, messenger and instance have no other users.
                unsafe { objects.destroy() };
                Err(err)
            }
        }
    }

    /// Takes the device's queue and makes the allocator, completing the context; where the
    /// allocator fails, dropping the context destroys the device and everything before it.
    fn with_device(
        objects: InstanceObjects,
        chosen: ChosenDevice,
        validation: Arc<ValidationLog>,
        validation_enabled: bool,
        faults: Option<Arc<Faults>>,
    ) -> Result<Context> {
        let (device, queue_family) = (chosen.device, chosen.queue_family);
        // SAFETY: the queue family was requested with one queue.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: objects.instance.clone(),
            device: device.clone(),
            physical_device: chosen.physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let InstanceObjects {
            entry,
            instance,
            debug,
            surface_loader,
            surface,
        } = objects;
        let context = Context {
            allocator: Mutex::new(None),
            device,
            queue,
            queue_family,
            physical_device: chosen.physical_device,
            gpu: chosen.gpu,
            all_gpus: chosen.all_gpus,
            properties: chosen.properties,
            shader_clip_distance: chosen.features.shader_clip_distance == vk::TRUE,
            sampler_anisotropy: chosen.features.sampler_anisotropy == vk::TRUE,
            debug,
            instance,
            entry,
            validation,
            validation_enabled,
            faults,
            surface,
            surface_loader,
        };
        // Dropping `context` on error cleans up the device and instance.
        *context.allocator.lock().unwrap() = Some(allocator?);
        log::info!("device: {}", context.gpu);
        Ok(context)
    }

    /// Before each memory allocation: fails where a test injected a fault.
    pub(crate) fn before_allocation(&self, name: &str) -> Result<()> {
        self.faults.as_ref().map_or(Ok(()), |f| f.allocation(name))
    }

    /// Before each queue submission of `what`: fails where a test injected a lost device.
    pub(crate) fn before_submit(&self, what: &str) -> Result<()> {
        self.faults.as_ref().map_or(Ok(()), |f| f.submit(what))
    }

    /// The log the validation layer writes into; it outlives the context.
    pub fn validation_log(&self) -> Arc<ValidationLog> {
        self.validation.clone()
    }

    pub fn validation_enabled(&self) -> bool {
        self.validation_enabled
    }

    /// Runs `f` with the allocator.
    pub fn with_allocator<T>(&self, f: impl FnOnce(&mut Allocator) -> T) -> T {
        let mut guard = self.allocator.lock().unwrap_or_else(|p| p.into_inner());
        f(guard
            .as_mut()
            .expect("the allocator lives as long as the context"))
    }

    /// Device memory held by live allocations, in bytes (gpu-allocator's report).
    pub fn allocated_bytes(&self) -> u64 {
        self.with_allocator(|a| a.generate_report().total_allocated_bytes)
    }

    /// `D24_UNORM_S8_UINT` where the device supports it as an optimal-tiling depth-stencil
    /// attachment, else `D32_SFLOAT_S8_UINT` with a log line; `requested` forces one. Copying
    /// out of it (`TRANSFER_SRC`) is asked of the format only where the stencil is `read_back`.
    pub fn choose_depth_format(
        &self,
        requested: Option<DepthFormat>,
        read_back: bool,
    ) -> Result<DepthFormat> {
        let needed = if read_back {
            vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT | vk::FormatFeatureFlags::TRANSFER_SRC
        } else {
            vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT
        };
        let supported = |format: DepthFormat| {
            // SAFETY: plain query.
            let props = unsafe {
                self.instance
                    .get_physical_device_format_properties(self.physical_device, format.vk())
            };
            props.optimal_tiling_features.contains(needed)
        };
        match requested {
            Some(format) if supported(format) => Ok(format),
            Some(format) => Err(Error::Unsupported(format!(
                "{} does not support --depth-format {} as a depth-stencil attachment; try {}",
                self.gpu.name,
                format.name(),
                [DepthFormat::D24S8, DepthFormat::D32S8]
                    .into_iter()
                    .filter(|&f| supported(f))
                    .map(DepthFormat::name)
                    .collect::<Vec<_>>()
                    .join(" or ")
            ))),
            None if supported(DepthFormat::D24S8) => Ok(DepthFormat::D24S8),
            None if supported(DepthFormat::D32S8) => {
                log::info!("D24_UNORM_S8_UINT is not supported: falling back to D32_SFLOAT_S8_UINT");
                Ok(DepthFormat::D32S8)
            }
            None => Err(Error::Unsupported(format!(
                "{} supports neither D24_UNORM_S8_UINT nor D32_SFLOAT_S8_UINT as a depth-stencil attachment",
                self.gpu.name
            ))),
        }
    }

    /// Sample counts usable for both colour and depth-stencil framebuffer attachments.
    pub fn supported_sample_counts(&self) -> Vec<u32> {
        let limits = &self.properties.limits;
        let flags = limits.framebuffer_color_sample_counts
            & limits.framebuffer_depth_sample_counts
            & limits.framebuffer_stencil_sample_counts;
        [1u32, 2, 4, 8, 16, 32, 64]
            .into_iter()
            .filter(|&n| flags.contains(vk::SampleCountFlags::from_raw(n)))
            .collect()
    }

    /// The sample count as a flag, or an error listing the counts the device has.
    pub fn sample_count(&self, samples: u32) -> Result<vk::SampleCountFlags> {
        let supported = self.supported_sample_counts();
        if supported.contains(&samples) {
            Ok(vk::SampleCountFlags::from_raw(samples))
        } else {
            Err(Error::Unsupported(format!(
                "{} does not support --msaa {samples}; supported: {}",
                self.gpu.name,
                supported
                    .iter()
                    .map(u32::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            )))
        }
    }

    /// A command pool of the queue's family with `flags`; the caller destroys it.
    pub fn create_command_pool(
        &self,
        flags: vk::CommandPoolCreateFlags,
    ) -> Result<vk::CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(self.queue_family)
            .flags(flags);
        // SAFETY: a valid create info; the pool is the caller's to destroy.
        unsafe { self.device.create_command_pool(&info, None) }.named("vkCreateCommandPool")
    }

    /// `count` primary command buffers from `pool` (freed with it).
    pub fn allocate_command_buffers(
        &self,
        pool: vk::CommandPool,
        count: u32,
    ) -> Result<Vec<vk::CommandBuffer>> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(count);
        // SAFETY: `pool` is a live pool of this device.
        unsafe { self.device.allocate_command_buffers(&info) }.named("vkAllocateCommandBuffers")
    }

    /// Records commands with `record`, submits them and waits for them to finish.
    pub fn submit_and_wait(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        let pool = self.create_command_pool(vk::CommandPoolCreateFlags::TRANSIENT)?;
        // SAFETY: the pool and fence are destroyed below, after the wait.
        unsafe {
            let result = (|| -> Result<()> {
                let cmd = self.allocate_command_buffers(pool, 1)?[0];
                let begin = vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
                self.device
                    .begin_command_buffer(cmd, &begin)
                    .named("vkBeginCommandBuffer")?;
                record(cmd);
                self.device
                    .end_command_buffer(cmd)
                    .named("vkEndCommandBuffer")?;
                let fence = self
                    .device
                    .create_fence(&vk::FenceCreateInfo::default(), None)
                    .named("vkCreateFence")?;
                let cmds = [cmd];
                let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
                let submitted = self.before_submit("an upload").and_then(|()| {
                    self.device
                        .queue_submit(self.queue, &submit, fence)
                        .map_err(|result| Error::VulkanCall {
                            call: "vkQueueSubmit",
                            what: "an upload".into(),
                            result,
                        })?;
                    self.device
                        .wait_for_fences(&[fence], true, u64::MAX)
                        .map_err(|result| Error::VulkanCall {
                            call: "vkWaitForFences",
                            what: "an upload".into(),
                            result,
                        })
                });
                self.device.destroy_fence(fence, None);
                submitted
            })();
            self.device.destroy_command_pool(pool, None);
            result
        }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: every object made from the device is destroyed by its owner before the
        // context (they hold an `Arc<Context>`); waiting first covers work still in flight.
        unsafe {
            let _ = self.device.device_wait_idle();
            drop(
                self.allocator
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .take(),
            );
            self.device.destroy_device(None);
            if self.surface != vk::SurfaceKHR::null() {
                self.surface_loader.destroy_surface(self.surface, None);
            }
            if let Some(debug) = self.debug.take() {
                debug
                    .loader
                    .destroy_debug_utils_messenger(debug.messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Chooses and creates the device; with a window, only a queue family that can present to its
/// surface is taken.
fn choose_device(objects: &InstanceObjects, options: &ContextOptions) -> Result<ChosenDevice> {
    let presents = |pd: vk::PhysicalDevice, family: u32| {
        // SAFETY: plain query on a live surface; an error counts as no support.
        unsafe {
            objects
                .surface_loader
                .get_physical_device_surface_support(pd, family, objects.surface)
        }
        .unwrap_or(false)
    };
    let present_check: Option<&dyn Fn(vk::PhysicalDevice, u32) -> bool> = options
        .window
        .map(|_| &presents as &dyn Fn(vk::PhysicalDevice, u32) -> bool);
    device_choice::create_device(
        &objects.instance,
        options.gpu.as_deref(),
        &options.device_extensions,
        present_check,
    )
}
