//! How a draw the GPU culled finds its survivors in `drawn`. Where the adapter has
//! indirect-first-instance, its indirect command's first instance says where they start, and
//! the vertex shader's instance index counts from there. Without it (WebGPU's optional feature;
//! a command's first instance must then be 0), the culling writes each command into a slot of
//! its own, a uniform offset apart, with the start in the word after the command, and each
//! culled draw binds its slot as a uniform by dynamic offset: one bind a draw, and a frame
//! still has one draw an output, however many objects it culls. Slot 0 stays zero: the draws
//! the CPU listed bind it, and their instance ranges start where they always do.

use crate::gpu_data::DrawCommand;

/// Where a culled draw's first instance is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum IndirectBase {
    /// In the command.
    FirstInstance,
    /// In a uniform: the command's slot, `stride` bytes apart.
    Uniform { stride: u32 },
}

/// The bytes a draw reads of its slot: the command and the start, padded to a `vec4` pair.
pub(super) const SLOT_BINDING_SIZE: u64 = 32;

impl IndirectBase {
    /// The first instance where `device` has indirect-first-instance and `wanted` (the
    /// settings may leave it unused, to test the fallback where the adapter has it), else the
    /// uniform, at the device's uniform offset alignment.
    pub(super) fn of(device: &wgpu::Device, wanted: bool) -> IndirectBase {
        let has = device
            .features()
            .contains(wgpu::Features::INDIRECT_FIRST_INSTANCE);
        if has && wanted {
            return IndirectBase::FirstInstance;
        }
        let alignment = device.limits().min_uniform_buffer_offset_alignment;
        IndirectBase::Uniform {
            stride: alignment.max(SLOT_BINDING_SIZE as u32),
        }
    }

    /// Bytes from one command to the next.
    pub(super) fn stride(self) -> u64 {
        match self {
            IndirectBase::FirstInstance => size_of::<DrawCommand>() as u64,
            IndirectBase::Uniform { stride } => stride as u64,
        }
    }

    /// Where output `output`'s command is, in bytes.
    pub(super) fn command_offset(self, output: usize) -> u64 {
        (output + self.first_slot()) as u64 * self.stride()
    }

    /// The bytes of the commands of `outputs` outputs, with the zero slot before them.
    pub(super) fn buffer_size(self, outputs: usize) -> u64 {
        (self.command_offset(outputs) + SLOT_BINDING_SIZE).max(self.stride())
    }

    /// The dynamic offset a draw binds its slot at: its output's, or (for a draw the CPU
    /// listed, or with the first instance in the command) the zero slot's.
    pub(super) fn draw_offset(self, culled: Option<u32>) -> u32 {
        match (self, culled) {
            (IndirectBase::Uniform { .. }, Some(output)) => {
                self.command_offset(output as usize) as u32
            }
            _ => 0,
        }
    }

    /// The pipeline constants of the culling (`cull.wgsl`) and of the mesh draws
    /// (`scene.wgsl`, whose own constant is the second).
    pub(super) fn constants(self) -> [(&'static str, f64); 2] {
        let words = self.stride() / 4;
        let in_uniform = matches!(self, IndirectBase::Uniform { .. });
        [
            ("COMMAND_WORDS", words as f64),
            ("BASE_IN_UNIFORM", f64::from(u8::from(in_uniform))),
        ]
    }

    fn first_slot(self) -> usize {
        usize::from(matches!(self, IndirectBase::Uniform { .. }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The uniform slots sit a whole alignment apart after the zero slot, so that each is a
    /// valid dynamic offset; the commands with their first instance are packed.
    #[test]
    fn slots_are_aligned_and_the_first_is_left_zero() {
        let packed = IndirectBase::FirstInstance;
        assert_eq!(packed.command_offset(3), 60);
        assert_eq!(packed.draw_offset(Some(3)), 0);
        assert_eq!(packed.buffer_size(1), 52);
        let uniform = IndirectBase::Uniform { stride: 256 };
        assert_eq!(uniform.command_offset(0), 256);
        assert_eq!(uniform.draw_offset(Some(2)), 768);
        assert_eq!(uniform.draw_offset(None), 0);
        assert_eq!(uniform.buffer_size(2), 768 + SLOT_BINDING_SIZE);
        assert_eq!(uniform.constants()[0], ("COMMAND_WORDS", 64.0));
        assert_eq!(uniform.constants()[1], ("BASE_IN_UNIFORM", 1.0));
    }
}
