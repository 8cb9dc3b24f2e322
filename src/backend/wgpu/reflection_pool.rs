//! The wgpu renderer's reflection targets, by slot (the Vulkan renderer's
//! `renderer::reflection_targets`): kept from frame to frame, grown when a plan asks for more,
//! a slot made again when its size changes. wgpu keeps a replaced target alive for the frames
//! that still use it.

use super::targets::ReflectionTargets;
use super::WgpuRenderer;
use crate::plan::MAX_REFLECTION_TARGETS;
use crate::{Error, Result};

impl WgpuRenderer {
    /// Makes the targets of `sizes` (by slot) the pool lacks or holds at another size, and names
    /// them in the frame's bind groups.
    pub(super) fn ensure_reflection_targets(&mut self, sizes: &[(u32, u32)]) -> Result<()> {
        if sizes.len() > MAX_REFLECTION_TARGETS {
            return Err(Error::Unsupported(format!(
                "wgpu: a frame of {} reflection textures: the renderer holds \
                 {MAX_REFLECTION_TARGETS}",
                sizes.len()
            )));
        }
        let pool = &mut self.reflection_targets;
        let mut changed = false;
        for (slot, &size) in sizes.iter().enumerate() {
            if pool.get(slot).is_some_and(|t| t.size == size) {
                continue;
            }
            let target = (self.output.format(), self.settings.samples);
            let made = ReflectionTargets::new(&self.device, size, target, &self.pyramid);
            match pool.get_mut(slot) {
                Some(old) => *old = made,
                None => pool.push(made),
            }
            changed = true;
        }
        if changed {
            let views = pool.iter().map(|t| t.texture_view.clone()).collect();
            self.frame_data.set_reflections(&self.device, views);
        }
        Ok(())
    }
}
