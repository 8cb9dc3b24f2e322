//! Adds glslang and SPIRV-Tools to the link where `shaderc-sys` will use a system shaderc.
//!
//! The search mirrors `shaderc-sys`: `SHADERC_LIB_DIR` if set, else pkg-config's `shaderc`. Where
//! that directory holds `libshaderc_combined.a`, the archives below must be there too (Debian:
//! `glslang-dev` and `spirv-tools`); a missing one fails the build naming it and the package.

use std::path::{Path, PathBuf};

/// The archives `libshaderc_combined.a` needs, in link order, with the Debian package of each.
const ARCHIVES: [(&str, &str); 8] = [
    ("glslang", "glslang-dev"),
    ("MachineIndependent", "glslang-dev"),
    ("GenericCodeGen", "glslang-dev"),
    ("OSDependent", "glslang-dev"),
    ("OGLCompiler", "glslang-dev"),
    ("SPIRV", "glslang-dev"),
    ("SPIRV-Tools-opt", "spirv-tools"),
    ("SPIRV-Tools", "spirv-tools"),
];

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    let Some(dir) = shaderc_dir() else {
        return;
    };
    if !dir.join("libshaderc_combined.a").is_file() {
        return;
    }
    let missing: Vec<String> = ARCHIVES
        .iter()
        .filter(|(name, _)| !dir.join(format!("lib{name}.a")).is_file())
        .map(|(name, package)| format!("lib{name}.a (Debian package {package})"))
        .collect();
    if !missing.is_empty() {
        panic!(
            "{} has libshaderc_combined.a but not {}; install them, or remove the system shaderc \
             to build it from source",
            dir.display(),
            missing.join(", ")
        );
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    // Repeated after shaderc so that order-sensitive linkers resolve glslang from it.
    println!("cargo:rustc-link-lib=static=shaderc_combined");
    for (name, _) in ARCHIVES {
        println!("cargo:rustc-link-lib=static={name}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}

fn shaderc_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("SHADERC_LIB_DIR") {
        return Some(PathBuf::from(dir));
    }
    let library = pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("shaderc")
        .ok()?;
    library
        .link_paths
        .first()
        .cloned()
        .or_else(|| multiarch_dir().filter(|dir| dir.is_dir()))
}

/// Debian's library directory, which pkg-config leaves out of `link_paths` as a system path.
fn multiarch_dir() -> Option<PathBuf> {
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").ok()?;
    let triple = match arch.as_str() {
        "x86_64" => "x86_64-linux-gnu",
        "aarch64" => "aarch64-linux-gnu",
        "x86" => "i386-linux-gnu",
        _ => return None,
    };
    Some(Path::new("/usr/lib").join(triple))
}
