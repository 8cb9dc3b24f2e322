//! The renderer's pool of reflection targets: the texture method's, one per reflection texture
//! a frame draws (`FramePlan::reflection_targets`, by slot). The pool keeps what it has made and
//! grows when a plan asks for more; a slot whose size changes (a resized window, another scale)
//! is made again. A change waits for the device to be idle: every frame slot's descriptor sets
//! name the targets. Each frame slot holds, per mirror texture, one set per reflection slot and
//! one more that names none (binding 3 the ground texture, a valid image no draw samples there),
//! for the draws that sample no reflection: a target may not be bound in the pass that draws it.

use ash::vk;

use super::Renderer;
use crate::backend::vulkan::reflection_target::ReflectionTarget;
use crate::error::VkResultExt;
use crate::plan::{PassKind, MAX_REFLECTION_TARGETS};
use crate::{Error, Result};

/// Descriptor sets per mirror texture in a frame slot: one naming no reflection target, then one
/// per slot of the pool.
pub(super) const SETS_PER_TEXTURE: usize = MAX_REFLECTION_TARGETS + 1;

/// The set of a frame slot for a draw of mirror texture `texture` sampling `reflection`.
pub(super) fn set_index(texture: u32, reflection: Option<u32>) -> usize {
    texture as usize * SETS_PER_TEXTURE + reflection.map_or(0, |slot| slot as usize + 1)
}

impl Renderer {
    /// Makes the reflection targets of `sizes` (by slot) that the pool lacks or holds at another
    /// size, and points every frame slot's sets at them. The caller may be recording a command
    /// buffer; none submitted may be pending on a replaced target (waited for here).
    pub(super) fn ensure_reflection_targets(&mut self, sizes: &[(u32, u32)]) -> Result<()> {
        if sizes.len() > MAX_REFLECTION_TARGETS {
            return Err(Error::Unsupported(format!(
                "a frame of {} reflection textures: the renderer holds {MAX_REFLECTION_TARGETS}",
                sizes.len()
            )));
        }
        let stale = |targets: &[ReflectionTarget], slot: usize, (width, height): (u32, u32)| {
            targets
                .get(slot)
                .is_none_or(|t| t.extent != vk::Extent2D { width, height })
        };
        let changed: Vec<usize> = (0..sizes.len())
            .filter(|&slot| stale(&self.reflection_targets, slot, sizes[slot]))
            .collect();
        if changed.is_empty() {
            return Ok(());
        }
        // SAFETY: the device is live; pending frames' sets may name a target replaced below.
        unsafe {
            self.ctx
                .device
                .device_wait_idle()
                .named("vkDeviceWaitIdle")?
        };
        for slot in changed {
            let (width, height) = sizes[slot];
            let made = ReflectionTarget::new(
                &self.ctx,
                &self.target,
                vk::Extent2D { width, height },
                &self.pyramid,
                self.render_passes.kind(PassKind::ReflectionTexture),
            )?;
            match self.reflection_targets.get_mut(slot) {
                Some(old) => *old = made,
                None => self.reflection_targets.push(made),
            }
        }
        for frame_slot in 0..self.slots.len() {
            self.write_reflection_bindings(frame_slot);
        }
        Ok(())
    }

    /// Points frame slot `index`'s sets' binding 3 at the reflection target each names (the
    /// ground texture for the sets of no target and of slots the pool has not made).
    pub(super) fn write_reflection_bindings(&self, index: usize) {
        self.stale();
        let none = self.textures[0].view;
        for (k, set) in self.slots[index].sets.iter().enumerate() {
            let view = match k % SETS_PER_TEXTURE {
                0 => none,
                slot => self
                    .reflection_targets
                    .get(slot - 1)
                    .map_or(none, |t| t.texture.view),
            };
            let image_info = [vk::DescriptorImageInfo {
                sampler: self.reflection_sampler,
                image_view: view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = [vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(3)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&image_info)];
            // SAFETY: no pending command buffer uses this set (the callers' guarantee).
            unsafe { self.ctx.device.update_descriptor_sets(&write, &[]) };
        }
    }
}
