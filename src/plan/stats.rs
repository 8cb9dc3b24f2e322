//! What a frame's plan drew and skipped, per pass and per level of reflection.

use crate::culling::PixelRect;

/// What a pass of the frame drew and skipped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DrawCounts {
    pub draws: u32,
    pub instances: u32,
    pub skipped: u32,
    pub triangles: u64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanStats {
    /// The mask and the reflected objects.
    pub reflection: DrawCounts,
    /// The ground and the real objects.
    pub main: DrawCounts,
    /// The mirror's screen rectangle, where it is on screen.
    pub mirror_rect: Option<PixelRect>,
    /// The reflections (virtual views) drawn at each level, level 1 first: the seed's frame
    /// draws one at level 1 where it reflects at all.
    pub reflections: [u32; crate::frame::MAX_DEPTH as usize],
    /// Mirror regions the recursion entered but did not look through because the frame had
    /// reached [`super::MAX_VIEWS`] (the views behind those are not counted).
    pub over_budget: u32,
    /// Views through mirrors of the texture method drawn by the stencil method (sharp) because
    /// the frame had drawn [`super::recursion::MAX_REFLECTION_TARGETS`] reflection textures.
    pub sharpened: u32,
    /// The frame is the recursion's one pass (`recursion`): its parts interleave, so only its
    /// total is timed.
    pub recursive: bool,
}

impl PlanStats {
    /// The counts of the reflection's draws where `reflection`, else of the main pass's.
    pub fn view_mut(&mut self, reflection: bool) -> &mut DrawCounts {
        match reflection {
            true => &mut self.reflection,
            false => &mut self.main,
        }
    }

    /// Reflections drawn at levels 1, 2, …, up to the deepest drawn.
    pub fn reflections_per_level(&self) -> &[u32] {
        let deepest = self
            .reflections
            .iter()
            .rposition(|&n| n > 0)
            .map_or(0, |i| i + 1);
        &self.reflections[..deepest]
    }

    /// The reflections per level in words: "2 at level 1, 1 at level 2", or "none".
    pub fn reflections_text(&self) -> String {
        let levels: Vec<String> = self
            .reflections_per_level()
            .iter()
            .enumerate()
            .map(|(i, n)| format!("{n} at level {}", i + 1))
            .collect();
        if levels.is_empty() {
            "none".into()
        } else {
            levels.join(", ")
        }
    }
}
