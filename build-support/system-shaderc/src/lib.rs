//! Nothing to call: this crate exists for its build script.
//!
//! `shaderc-sys` links the system's `libshaderc_combined.a` where one is installed (here with its
//! `prefer-static-linking` feature) and builds shaderc from source otherwise. Debian's archive
//! holds shaderc alone, not the glslang and SPIRV-Tools it calls, so a build script linked against
//! it fails with undefined glslang symbols. `build.rs` adds those archives to the link of every
//! crate that depends on this one (the renderer's `build.rs`), and adds nothing when there is no
//! system shaderc, where `shaderc-sys` builds its own.
