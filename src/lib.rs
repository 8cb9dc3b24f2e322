//! planar-reflector: real-time planar reflections on raw Vulkan.
//!
//! The scene of the seed report (a jumping Utah teapot over a semi-transparent, textured ground
//! quad) drawn with a reflection matrix, alpha blending, a stencil mask and Lengyel's oblique
//! near-plane clipping.
//!
//! A map, in the order a newcomer reads it (the README's layout section says the same per file):
//! - the scene and its math, free of any GPU API: [`scene`], [`scene_file`], [`mirror`],
//!   [`teapot`], [`assets`], [`texture`];
//! - the frame: [`frame`] (a scene at a time as instances and world blocks), [`frame_spec`]
//!   (what the flags ask for), [`lod`] and [`view_lod`], [`culling`];
//! - [`plan`]: the frame as data, every pass, target, draw and timestamp, built once and checked
//!   once; the backends only execute it;
//! - what both backends share: [`gpu_data`] (the shaders' interface), [`render_options`],
//!   [`texture_filter`], [`fresnel`], [`gloss`], [`capture`], [`vulkan_loader`];
//! - [`backend`]: the two that execute a plan, with the same calls and nothing of each other:
//!   `backend::vulkan` ([`backend::vulkan::vk`], one module per Vulkan concept; its renderer,
//!   which executes a plan into a target it is given; the offscreen target with read-back) and
//!   `backend::wgpu` (feature `wgpu`); `compare` sets them side by side, with
//!   [`image_compare`];
//! - [`window`]: the demo, on either backend (`--backend vulkan|wgpu`);
//! - the ground truth and the measurements: [`reference`](mod@reference), [`accuracy`], [`precision`],
//!   [`coverage`], [`bench`](mod@bench), [`memory`]; the command is `src/main.rs` and `src/cli`.

#[cfg(not(target_arch = "wasm32"))]
pub mod accuracy;
pub mod animation;
pub mod assets;
pub mod backend;
#[cfg(not(target_arch = "wasm32"))]
pub mod bench;
pub mod capture;
pub mod clustered_mesh;
#[cfg(feature = "wgpu")]
#[cfg(not(target_arch = "wasm32"))]
pub mod compare;
#[cfg(not(target_arch = "wasm32"))]
pub mod coverage;
pub mod culling;
pub mod error;
pub mod frame;
pub mod frame_spec;
pub mod fresnel;
pub mod gloss;
pub mod gpu_data;
#[cfg(not(target_arch = "wasm32"))]
pub mod image_compare;
pub mod lod;
#[cfg(not(target_arch = "wasm32"))]
pub mod memory;
pub mod mirror;
pub mod object;
pub mod orbit;
pub mod output;
pub mod plan;
#[cfg(not(target_arch = "wasm32"))]
pub mod precision;
#[cfg(not(target_arch = "wasm32"))]
pub mod reference;
pub mod render_options;
pub mod scene;
pub mod scene_file;
pub mod scene_objects;
pub mod teapot;
#[cfg(test)]
mod temp_folder;
pub mod texture;
pub mod texture_filter;
pub mod view_lod;
#[cfg(not(target_arch = "wasm32"))]
pub mod vulkan_loader;
#[cfg(not(target_arch = "wasm32"))]
pub mod window;

pub use error::{Error, Result};
