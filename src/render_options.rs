//! What a renderer of either backend does beyond the scene and the target: how the ground's
//! texture is filtered (`texture_filter`), how stage 4 composes the reflection
//! ([`ReflectionMethod`]) and where the objects are culled ([`plan::Cull`]).

use crate::plan::{self, ReflectionMethod};
use crate::texture_filter::TextureFilter;
use crate::{Error, Result};

/// What a renderer does beyond the scene and the target: how the ground's texture is filtered,
/// and how stage 4 composes the reflection (with the texture method, at what scale of the
/// frame's size the reflection is drawn, in [`plan::REFLECTION_SCALES`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// `None`: the best the device has.
    pub texture_filter: Option<TextureFilter>,
    pub method: ReflectionMethod,
    pub reflection_scale: f32,
    /// Where the objects each view cannot show are culled (`--cull`).
    pub cull: plan::Cull,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            texture_filter: None,
            method: ReflectionMethod::Stencil,
            reflection_scale: 1.0,
            cull: plan::Cull::Cpu,
        }
    }
}

impl RenderOptions {
    /// Refuses a reflection scale outside its range.
    pub fn check(&self) -> Result<()> {
        if !plan::REFLECTION_SCALES.contains(&self.reflection_scale) {
            return Err(Error::InvalidArgument(format!(
                "--reflection-scale must be in [{}, {}], got {}",
                plan::REFLECTION_SCALES.start(),
                plan::REFLECTION_SCALES.end(),
                self.reflection_scale
            )));
        }
        Ok(())
    }

    /// The reflection texture's size for a `width × height` frame (at least a pixel a side).
    pub fn reflection_extent(&self, width: u32, height: u32) -> (u32, u32) {
        plan::reflection_size(width, height, self.reflection_scale)
    }
}
