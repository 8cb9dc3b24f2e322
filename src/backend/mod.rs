//! The two backends that execute a [`crate::plan::FramePlan`]: [`vulkan`] (raw Vulkan on ash)
//! and `wgpu` (WebGPU through wgpu, feature `wgpu`). Neither reaches into the other
//! (`tests/module_graph.rs`); what both use (the plan, the frame, the shaders' data, the
//! capture, [`crate::vulkan_loader`], which keeps the Vulkan drivers loaded for both) lives
//! beside them, outside this module.
//!
//! Each offers the same calls: build a renderer for a scene's assets and a target
//! (`OffscreenRenderer::new`, `WgpuRenderer::new`), plan a frame for it (`plan`, checked),
//! switch culling (`set_culling`), and render a frame and read it back (`render_frame`). For a
//! window each records a plan into a target it did not make: the Vulkan `Renderer::record` into
//! a swapchain image's framebuffers, `WgpuRenderer::record` into a surface texture's view.

#[cfg(not(target_arch = "wasm32"))]
pub mod vulkan;

#[cfg(feature = "wgpu")]
pub mod wgpu;
