//! Compiles every GLSL shader under `shaders/` to SPIR-V in `OUT_DIR` with shaderc.
//!
//! The shader stage comes from the file extension (`.vert`, `.frag`). A compile error fails the
//! build with shaderc's message, which names the file and the line. No `.spv` is committed: the
//! renderer embeds the files written here with `include_bytes!`.

use std::path::{Path, PathBuf};

// Linked for its build script alone: it completes the link of a system shaderc (see its docs).
use system_shaderc as _;

fn main() {
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let shader_dir = Path::new("shaders");
    println!("cargo:rerun-if-changed=shaders");

    let compiler = shaderc::Compiler::new().expect("shaderc compiler is available");
    let mut sources: Vec<PathBuf> = std::fs::read_dir(shader_dir)
        .expect("shaders/ exists")
        .map(|entry| entry.expect("readable shaders/ entry").path())
        .filter(|path| matches!(extension(path), Some("vert" | "frag" | "comp" | "glsl")))
        .collect();
    sources.sort();

    let mut failures = Vec::new();
    for path in &sources {
        println!("cargo:rerun-if-changed={}", path.display());
        let kind = match extension(path) {
            Some("vert") => shaderc::ShaderKind::Vertex,
            Some("frag") => shaderc::ShaderKind::Fragment,
            Some("comp") => shaderc::ShaderKind::Compute,
            // `.glsl` files are included by others, not compiled on their own.
            _ => continue,
        };
        let source = std::fs::read_to_string(path).expect("readable shader source");
        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_2 as u32,
        );
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_warnings_as_errors();
        let dir = shader_dir.to_path_buf();
        options.set_include_callback(move |name, _, _, _| {
            let included = dir.join(name);
            std::fs::read_to_string(&included)
                .map(|content| shaderc::ResolvedInclude {
                    resolved_name: included.display().to_string(),
                    content,
                })
                .map_err(|err| format!("{}: {err}", included.display()))
        });
        let file_name = path.display().to_string();
        match compiler.compile_into_spirv(&source, kind, &file_name, "main", Some(&options)) {
            Ok(artifact) => {
                let out = out_dir.join(format!(
                    "{}.spv",
                    path.file_name().unwrap().to_string_lossy()
                ));
                std::fs::write(&out, artifact.as_binary_u8()).expect("writable OUT_DIR");
            }
            // shaderc formats errors as `file:line: error: ...`.
            Err(err) => failures.push(err.to_string()),
        }
    }
    if !failures.is_empty() {
        for failure in &failures {
            for line in failure.lines() {
                println!("cargo:warning={line}");
            }
        }
        panic!("GLSL compilation failed:\n{}", failures.join("\n"));
    }
}

fn extension(path: &Path) -> Option<&str> {
    path.extension().and_then(|ext| ext.to_str())
}
