//! What of a plan a frame's recorded commands depend on, so that a backend can record a frame
//! once and submit it again: the passes and their draws, the timestamps and the reflection
//! targets, and the sizes of what the compute passes and copies cover. Everything else a plan
//! holds (the world blocks, the culling's tests, groups and outputs, the quads, the animation's
//! time and eye, the list's contents) is data the backend writes into buffers each frame.

use super::{ClipMethod, FramePlan, PassPlan, Timestamp};

#[derive(Clone, Debug, PartialEq)]
pub struct PlanCommands {
    passes: Vec<PassPlan>,
    timestamps: Vec<Timestamp>,
    reflection_targets: Vec<(u32, u32)>,
    clip_method: Option<ClipMethod>,
    /// Quads, object slots, listed instances, objects animated, culling groups and outputs.
    counts: [usize; 6],
}

impl FramePlan {
    /// What this plan's recorded commands depend on.
    pub fn commands(&self) -> PlanCommands {
        PlanCommands {
            passes: self.passes.clone(),
            timestamps: self.timestamps.clone(),
            reflection_targets: self.reflection_targets.clone(),
            clip_method: self.clip_method,
            counts: self.command_counts(),
        }
    }

    fn command_counts(&self) -> [usize; 6] {
        [
            self.mirror_quads.len(),
            self.object_slots as usize,
            self.instance_objects.len(),
            self.objects.data.len(),
            self.culling.groups.len(),
            self.culling.outputs.len(),
        ]
    }

    /// Whether `recorded`, another plan's commands, record this plan's frame.
    pub fn records_as(&self, recorded: &PlanCommands) -> bool {
        recorded.counts == self.command_counts()
            && recorded.passes == self.passes
            && recorded.timestamps == self.timestamps
            && recorded.reflection_targets == self.reflection_targets
            && recorded.clip_method == self.clip_method
    }
}
