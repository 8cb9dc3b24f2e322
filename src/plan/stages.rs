//! The passes of the seed's four stages with its one mirror, as the builder drafts them (the
//! recursive frame's are `super::recursion`'s), and the frame's world blocks.

use super::{Builder, Drafted, Draw, PassKind, PipelineId, ReflectionMethod, WorldBlock};
use crate::culling::PixelRect;
use crate::gpu_data::{target_size, WorldUniforms};
use crate::scene::{ClipMethod, Stage};

/// How the frame sees its mirror.
pub(super) struct Sight {
    /// Stage 4's clip method; `None` in stages 1–3 and where nothing is reflected.
    pub(super) method: Option<ClipMethod>,
    /// The mirror is on screen (always, without culling).
    pub(super) mirror_seen: bool,
    /// The mirror's screen rectangle, where culling scissors to it.
    pub(super) scissor: Option<PixelRect>,
}

impl Drafted {
    pub(super) fn new(kind: PassKind, draws: Vec<Draw>, reflection_draws: usize) -> Drafted {
        Drafted {
            kind,
            draws,
            reflection_draws,
        }
    }

    pub(super) fn single(draws: Vec<Draw>, reflection_draws: usize) -> Drafted {
        Drafted::new(PassKind::Single, draws, reflection_draws)
    }
}

impl Builder<'_> {
    /// Stages 1 and 2: the reflection everywhere, then (stage 2) the mirror blended over it.
    pub(super) fn one_pass_stage(&mut self, sight: &Sight) -> Vec<Drafted> {
        let mut draws = Vec::new();
        if self.frame.reflection {
            draws = self.reflected_draws(PipelineId::Reflected, WorldBlock::MIRRORED, None);
        }
        let reflection_draws = draws.len();
        if self.frame.stage == Stage::Blend && sight.mirror_seen {
            draws.push(self.ground_draw(PipelineId::MirrorBlended, None));
        }
        draws.extend(self.real_draws());
        vec![Drafted::single(draws, reflection_draws)]
    }

    /// Stage 3: the mask, the reflection inside it, the mirror blended over it.
    pub(super) fn stencil_stage(&mut self, sight: &Sight) -> Vec<Drafted> {
        let mut draws = Vec::new();
        if sight.mirror_seen {
            draws.push(self.ground_draw(PipelineId::Mask, sight.scissor));
            if self.frame.reflection {
                draws.extend(self.reflected_draws(
                    PipelineId::ReflectedMasked,
                    WorldBlock::MIRRORED,
                    sight.scissor,
                ));
            }
        }
        let reflection_draws = draws.len();
        if sight.mirror_seen {
            draws.push(self.ground_draw(PipelineId::MirrorBlended, None));
        }
        draws.extend(self.real_draws());
        vec![Drafted::single(draws, reflection_draws)]
    }

    /// Stage 4 with one mirror at depth 1, by either method; and whether the reflection is
    /// rough (its texture then gets a pyramid).
    pub(super) fn oblique_stage(&mut self, sight: &Sight) -> (Vec<Drafted>, bool) {
        let (method, reflection, cull) = (sight.method, self.frame.reflection, self.options.cull);
        // Without reflected objects (a frame drawn without the reflection) the mask has nothing
        // to keep in, so culling drops the whole pass.
        let reflects = method.is_some() && sight.mirror_seen && reflection;
        let texture = self.options.method == ReflectionMethod::Texture;
        if texture && (reflects || !cull) {
            // The reflected objects into their texture (no mask: its stencil is cleared to 1),
            // then the frame in one pass with the mirror sampling it. A rough mirror's blur reads
            // the texture beyond the mirror's own pixels, so the reflection is then drawn beyond
            // the mirror's scissor too.
            let blur = self.frame.real.lobe_angle > 0.0;
            let scissor = if blur { None } else { sight.scissor };
            let draws = match method {
                Some(method) if reflection => {
                    self.stats.reflections[0] = 1;
                    let (pipeline, world) = Self::reflected_pipeline(method);
                    self.reflected_draws(pipeline, world, scissor)
                }
                _ => Vec::new(),
            };
            let reflection_draws = draws.len();
            let mut frame = vec![self.ground_draw(PipelineId::MirrorSampled, None)];
            frame.extend(self.real_draws());
            let passes = vec![
                Drafted::new(PassKind::ReflectionTexture, draws, reflection_draws),
                Drafted::single(frame, 0),
            ];
            return (passes, blur);
        }
        if reflects || !cull {
            let mut draws = vec![self.ground_draw(PipelineId::Mask, sight.scissor)];
            if let (Some(method), true) = (method, reflection) {
                self.stats.reflections[0] = 1;
                let (pipeline, world) = Self::reflected_pipeline(method);
                draws.extend(self.reflected_draws(pipeline, world, sight.scissor));
            }
            let reflection_draws = draws.len();
            let mut composed = vec![self.ground_draw(PipelineId::MirrorBlended, None)];
            composed.extend(self.real_draws());
            let passes = vec![
                Drafted::new(PassKind::Reflection, draws, reflection_draws),
                Drafted::new(PassKind::Composition, composed, 0),
            ];
            return (passes, false);
        }
        // Nothing to reflect: no mask, no reflection pass, depth never cleared twice.
        self.stats.reflection.skipped += self.frame.objects.len() as u32;
        let mut draws = Vec::new();
        if sight.mirror_seen {
            draws.push(self.ground_draw(PipelineId::MirrorBlended, None));
        }
        draws.extend(self.real_draws());
        (vec![Drafted::single(draws, 0)], false)
    }

    /// The frame's world blocks: the real world, the mirror world with the ordinary and with the
    /// oblique projection, then the recursion's `extra`; each with the target's size.
    pub(super) fn worlds(&self, extra: Vec<WorldUniforms>) -> Vec<WorldUniforms> {
        let frame = self.frame;
        let mut worlds = vec![
            frame.real,
            frame.mirrored,
            frame.mirrored_oblique.unwrap_or(frame.mirrored),
        ];
        worlds.extend(extra);
        let size = target_size(self.options.width, self.options.height);
        for world in &mut worlds {
            world.target_size = size;
        }
        let texture_method = self.options.method == ReflectionMethod::Texture
            && frame.stage == Stage::Oblique
            && !self.stats.recursive;
        if texture_method {
            // The texture method's reflected objects leave their blur factor in the reflection
            // texture's alpha. Stages 1–3 and the recursion draw reflections into the frame
            // itself, whose alpha stays opaque.
            for world in &mut worlds[1..] {
                world.writes_blur = 1;
            }
        }
        worlds
    }
}
