//! Vulkan, one module per concept: the context (instance, validation messenger, device, queue,
//! allocator), buffers and images, render passes, and pipelines.

pub mod context;
pub mod passes;
pub mod pipelines;
pub mod resources;
pub mod swapchain;
pub mod timing;

pub use context::{Context, ContextOptions, DepthFormat, GpuInfo, ValidationLog};
