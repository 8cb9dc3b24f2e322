//! planar-reflector: real-time planar reflections on raw Vulkan.
//!
//! The scene of the seed report (a jumping Utah teapot over a semi-transparent, textured ground
//! quad) drawn with a reflection matrix, alpha blending, a stencil mask and Lengyel's oblique
//! near-plane clipping.
//!
//! Layout: [`scene`] and [`mirror`] are the scene and its math and know nothing of Vulkan;
//! [`assets`], [`teapot`] and [`texture`] load and make the meshes and images; [`vk`] holds one
//! module per Vulkan concept; [`renderer`] records the frame into a target it is given, and
//! [`offscreen`] is the headless target with read-back that `reflector render` and the tests use.

pub mod accuracy;
pub mod assets;
pub mod bench;
pub mod capture;
#[cfg(feature = "wgpu")]
pub mod compare;
pub mod coverage;
pub mod culling;
pub mod error;
pub mod frame;
pub mod frame_spec;
pub mod fresnel;
pub mod gloss;
pub mod gpu_data;
pub mod image_compare;
pub mod lod;
pub mod memory;
pub mod mirror;
pub mod offscreen;
pub mod output;
pub mod plan;
pub mod precision;
pub mod reference;
pub mod render_options;
pub mod renderer;
pub mod scene;
pub mod scene_file;
pub mod teapot;
pub mod texture;
pub mod texture_filter;
pub mod view_lod;
pub mod vk;
#[cfg(feature = "wgpu")]
pub mod wgpu_renderer;
pub mod window;

pub use error::{Error, Result};
