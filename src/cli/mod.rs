//! The `reflector` command line, apart from `main`: the arguments, the commands and the
//! precision table.

pub(crate) mod against_reference;
pub(crate) mod args;
pub(crate) mod commands;
pub(crate) mod frame_load;
pub(crate) mod parsers;
pub(crate) mod precision;
pub(crate) mod soak;
#[cfg(feature = "wgpu")]
pub(crate) mod wgpu;
#[cfg(not(feature = "wgpu"))]
#[path = "without_wgpu.rs"]
pub(crate) mod wgpu;
