//! The library's error type. Every variant reads as one line a user can act on.

use std::path::PathBuf;

#[cfg(not(target_arch = "wasm32"))]
use ash::vk;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A Vulkan call that failed, named as the specification names it.
    #[cfg(not(target_arch = "wasm32"))]
    #[error("{call} failed: {result:?} ({result})")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },
    /// A failing Vulkan call at a boundary that names itself (submissions, allocations).
    #[cfg(not(target_arch = "wasm32"))]
    #[error("{call} failed for {what}: {result:?} ({result})")]
    VulkanCall {
        call: &'static str,
        what: String,
        result: vk::Result,
    },
    #[cfg(not(target_arch = "wasm32"))]
    #[error("GPU memory allocation failed: {0}")]
    Allocation(#[from] gpu_allocator::AllocationError),
    #[cfg(not(target_arch = "wasm32"))]
    #[error("cannot load the Vulkan loader (libvulkan.so.1): {0}; install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers libvulkan1`")]
    Loader(#[from] ash::LoadingError),
    /// A device or layer lacks what was asked for; the message names what would work.
    #[error("{0}")]
    Unsupported(String),
    /// The window system or the panel's renderer failed at `what`; the cause follows in the chain.
    #[error("{what}")]
    Window {
        what: &'static str,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    /// A wgpu command or setting in a build without the `wgpu` feature.
    #[error("this reflector was built without the wgpu backend (`--no-default-features`): build it with `cargo build --release`")]
    WithoutWgpu,
    /// A flag or parameter out of its range; the message names the valid values.
    #[error("{0}")]
    InvalidArgument(String),
    /// A mesh or image file that is missing or cannot be decoded.
    #[error("{}: {message}", path.display())]
    Asset { path: PathBuf, message: String },
    /// Plotters could not draw a benchmark plot (a font or buffer problem, not the user's data).
    #[error("cannot draw the plot: {0}")]
    Plot(String),
    /// A scene file that does not parse or holds a value out of range, at a line and column
    /// (1-based, the column in characters) of the file.
    #[error("{}:{line}:{column}: {message}", path.display())]
    SceneFile {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// Reading or writing a file failed. The cause is in the message, not in the error chain
    /// (`error` is deliberately not a `source`), so the one line a user reads does not say it
    /// twice.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    // The native windows' (the web build has none of its own yet).
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    pub(crate) fn window(
        what: &'static str,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Error::Window {
            what,
            source: Box::new(source),
        }
    }

    pub(crate) fn asset(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::Asset {
            path: path.into(),
            message: message.to_string(),
        }
    }
}

/// Names the Vulkan call a `vk::Result` came from, so that no failure reaches the user as a bare
/// result code. There is deliberately no `From<vk::Result>` for [`Error`]: `?` on an unnamed
/// call does not compile.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) trait VkResultExt<T> {
    fn named(self, call: &'static str) -> Result<T>;
}

#[cfg(not(target_arch = "wasm32"))]
impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn named(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan { call, result })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_call_names_itself_and_its_result() {
        let err = Err::<(), _>(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY)
            .named("vkCreateImage")
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "vkCreateImage failed: ERROR_OUT_OF_DEVICE_MEMORY ({})",
                vk::Result::ERROR_OUT_OF_DEVICE_MEMORY
            )
        );
    }
}
