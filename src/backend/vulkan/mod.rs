//! The Vulkan backend. [`vk`] holds one module per Vulkan concept (context, device, resources,
//! uploads, samplers, attachments, render passes, pipelines, swapchain, timestamps); the
//! modules here use them for this renderer's targets and passes: the GPU culling pass, the ground textures, the reflection
//! target and its pyramid, the render targets of a frame and their framebuffers. [`renderer`]
//! executes a plan into framebuffers it is given (the window's swapchain images or the
//! offscreen target), and [`offscreen`] is the headless target with read-back that
//! `reflector render` and the tests use.

pub mod compute_pipeline;
pub mod framebuffers;
pub mod ground_texture;
pub mod offscreen;
pub mod pyramid;
pub mod pyramid_levels;
pub mod reflection_target;
pub mod render_targets;
pub mod renderer;
pub mod vk;
