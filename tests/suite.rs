//! The integration tests, one module per concern, built as one test binary: linking the renderer and
//! its dependencies once instead of once per file is what keeps a fresh `cargo test --release` short
//! (see README, Quick start). `cargo test --release --test suite golden::` runs one module.

#[cfg(not(feature = "wgpu"))]
compile_error!(
    "the tests cover both backends: run them with the default features (`cargo test --release`)"
);

mod common;

mod animation;
mod backends;
mod bad_input;
mod bench_levels;
mod cli;
mod cli_outputs;
mod code_size;
mod culling;
mod faults;
mod frame_flags;
mod fresnel;
mod fuzz;
mod golden;
mod gpu_culling;
mod gpu_levels;
mod hard_cases;
mod instances;
mod limits;
mod lod_views;
mod mirror_features;
mod mirrors;
mod module_graph;
mod oblique_properties;
mod opaque;
mod properties;
mod recorded_frames;
mod reference;
mod reflection_method;
mod replot;
mod rough_levels;
mod rough_mirrors;
mod roughness;
mod scene_file;
mod shading;
mod texture_filter;
mod textured_mirrors;
mod window;
mod window_cull;
