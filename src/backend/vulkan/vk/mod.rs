//! Vulkan, one module per concept: the context (instance, validation messenger, device, queue,
//! allocator), buffers and images, uploads, the ground texture, samplers, attachments and
//! framebuffers, render passes,
//! pipelines, the swapchain and timestamps.

pub mod attachments;
pub mod context;
mod device_choice;
pub mod faults;
mod instance;
pub mod passes;
pub mod pipelines;
pub mod resources;
pub mod samplers;
pub mod swapchain;
pub mod timing;
pub mod upload;
pub mod validation;

pub use context::{Context, ContextOptions, DepthFormat, GpuInfo, ValidationLog};
