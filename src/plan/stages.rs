//! The passes of the seed's four stages with its one mirror, as the builder drafts them (the
//! recursive frame's are `super::recursion`'s), and the frame's world blocks.

use super::{
    Builder, Drafted, Draw, Geometry, PassKind, PipelineId, TextureTarget, ViewTest, WorldBlock,
    MASK,
};
use crate::culling::{self, PixelRect};
use crate::frame::world_through;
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
            target: None,
        }
    }

    /// A reflection-texture pass drawing into `target`.
    pub(super) fn texture(
        draws: Vec<Draw>,
        reflection_draws: usize,
        target: TextureTarget,
    ) -> Drafted {
        Drafted {
            target: Some(target),
            ..Drafted::new(PassKind::ReflectionTexture, draws, reflection_draws)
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

    /// Stages 1–3 with several mirrors, at depth 1: each stage's technique for every mirror,
    /// mirror by mirror in the scene's order. Stage 1 draws each mirror's reflected objects
    /// everywhere; stage 2 then blends every mirror over them; stage 3 draws each mirror's mask
    /// (stencil 1), its reflection inside it, and the mask again with 0, so that the next
    /// mirror's reflection stays inside its own. Only mirrors seen from the front reflect;
    /// every mirror on screen is blended, and in stage 3 only those are masked and reflect.
    /// Returns the pass and the world blocks it adds.
    pub(super) fn stage_for_mirrors(&mut self) -> (Vec<Drafted>, Vec<WorldUniforms>) {
        let frame = self.frame;
        let (stage, cull) = (frame.stage, self.options.cull);
        let (mut draws, mut extra) = (Vec::new(), Vec::new());
        let seen: Vec<(usize, Option<PixelRect>)> = (0..frame.mirrors.len())
            .filter_map(|i| {
                let corners = &frame.mirrors[i].corners;
                let (w, h) = (self.options.width, self.options.height);
                let rect = culling::screen_rect(frame.clip_from_world, corners, w, h);
                (rect.is_some() || !cull).then_some((i, rect.filter(|_| cull)))
            })
            .collect();
        // Unmasked (stages 1 and 2), a reflection shows wherever it falls, whether its mirror is
        // on screen or not; masked, only inside its mirror.
        let masked = stage == Stage::Stencil;
        for index in 0..frame.mirrors.len() {
            let on_screen = seen.iter().find(|(i, _)| *i == index);
            if frame.mirrors[index].plane.w <= 0.0 || (masked && on_screen.is_none()) {
                continue;
            }
            let scissor = on_screen.and_then(|&(_, rect)| rect).filter(|_| masked);
            self.stats.reflections[0] += 1;
            if masked {
                draws.push(self.quad_draw(PipelineId::Mask, index, WorldBlock::REAL, scissor));
            }
            if frame.reflection {
                let pipeline = match masked {
                    true => PipelineId::ReflectedMasked,
                    false => PipelineId::Reflected,
                };
                let world = push_world(&mut extra, self.mirror_world(index));
                draws.extend(self.reflected_draws_of(index, pipeline, world, scissor));
            }
            if masked {
                let mut unmask = self.quad_draw(PipelineId::Mask, index, WorldBlock::REAL, scissor);
                unmask.stencil_reference = 0;
                draws.push(unmask);
            }
        }
        let reflection_draws = draws.len();
        if stage != Stage::Mirror {
            for &(index, _) in &seen {
                let surface = super::recursion::surface_block(frame.real, &frame.mirrors[index]);
                let world = push_world(&mut extra, surface);
                draws.push(self.quad_draw(PipelineId::MirrorBlended, index, world, None));
            }
        }
        draws.extend(self.real_draws());
        (vec![Drafted::single(draws, reflection_draws)], extra)
    }

    /// The real world reflected in mirror `index`, drawn with the ordinary projection.
    fn mirror_world(&self, index: usize) -> WorldUniforms {
        let (frame, mirror) = (self.frame, &self.frame.mirrors[index]);
        let transform = mirror.reflection;
        world_through(
            &frame.real,
            frame.light,
            transform,
            frame.clip_from_world,
            -mirror.plane,
        )
    }

    /// Mirror `index`'s reflected objects with `pipeline` in `world`: those its reflection can
    /// show (in the frustum and, in stage 3, in the mirror's portal), at the meshes `--lod auto`
    /// picks for its view.
    fn reflected_draws_of(
        &mut self,
        index: usize,
        pipeline: PipelineId,
        world: WorldBlock,
        scissor: Option<PixelRect>,
    ) -> Vec<Draw> {
        let frame = self.frame;
        let mirror = &frame.mirrors[index];
        let transform = mirror.reflection;
        let portal = culling::portal_planes(&mirror.corners);
        let portal = (frame.stage == Stage::Stencil).then_some(&portal);
        let test = ViewTest::through(transform, &self.frustum, portal, None);
        let weight = crate::lod::view_weight([(mirror.alpha, mirror.fresnel)]);
        let meshes = self.view_meshes(transform, weight, false);
        self.object_draws(pipeline, world, scissor, meshes, test)
    }

    /// Mirror `index`'s quad with `pipeline` in `world` (stencil reference 1).
    fn quad_draw(
        &mut self,
        pipeline: PipelineId,
        index: usize,
        world: WorldBlock,
        scissor: Option<PixelRect>,
    ) -> Draw {
        let counts = match pipeline {
            PipelineId::Mask => &mut self.stats.reflection,
            _ => &mut self.stats.main,
        };
        counts.draws += 1;
        counts.instances += 1;
        counts.triangles += 2;
        Draw {
            pipeline,
            world,
            geometry: Geometry::MirrorQuad,
            instances: index as u32..index as u32 + 1,
            scissor,
            stencil_reference: MASK,
            texture: Some(self.frame.mirrors[index].texture),
            reflection: None,
            culled: None,
        }
    }

    /// Stage 4 with one mirror at depth 1, by the mirror's method (its own, else the frame's);
    /// a rough mirror's texture gets its pyramid.
    pub(super) fn oblique_stage(&mut self, sight: &Sight) -> Vec<Drafted> {
        let (method, reflection, cull) = (sight.method, self.frame.reflection, self.options.cull);
        // Without reflected objects (a frame drawn without the reflection) the mask has nothing
        // to keep in, so culling drops the whole pass.
        let reflects = method.is_some() && sight.mirror_seen && reflection;
        let first = &self.frame.mirrors[0];
        let texture = self.textured(first);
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
            let mut ground = self.ground_draw(PipelineId::MirrorSampled, None);
            ground.reflection = Some(0);
            let mut frame = vec![ground];
            frame.extend(self.real_draws());
            let target = TextureTarget {
                slot: 0,
                scale: first
                    .reflection_scale
                    .unwrap_or(self.options.reflection_scale),
                blur,
                stencil: 1,
            };
            return vec![
                Drafted::texture(draws, reflection_draws, target),
                Drafted::single(frame, 0),
            ];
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
            return vec![
                Drafted::new(PassKind::Reflection, draws, reflection_draws),
                Drafted::new(PassKind::Composition, composed, 0),
            ];
        }
        // Nothing to reflect: no mask, no reflection pass, depth never cleared twice.
        self.stats.reflection.skipped += self.frame.object_count() as u32;
        let mut draws = Vec::new();
        if sight.mirror_seen {
            draws.push(self.ground_draw(PipelineId::MirrorBlended, None));
        }
        draws.extend(self.real_draws());
        vec![Drafted::single(draws, 0)]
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
        // The recursion's blocks drawn into a reflection texture carry that target's size.
        let size = target_size(self.options.width, self.options.height);
        for world in worlds.iter_mut().filter(|w| w.target_size == [0.0; 4]) {
            world.target_size = size;
        }
        let texture_method = self.textured(&frame.mirrors[0])
            && frame.stage == Stage::Oblique
            && !self.stats.recursive;
        if texture_method {
            // The texture method's reflected objects leave their blur factor in the reflection
            // texture's alpha. Stages 1–3 and the recursion draw reflections into the frame
            // itself, whose alpha stays opaque.
            for world in &mut worlds[1..] {
                world.writes_blur = 1;
                world.blur_plane = world.clip_plane;
            }
        }
        worlds
    }
}

/// Appends `world` to the blocks after the plan's three and names it.
fn push_world(extra: &mut Vec<WorldUniforms>, world: WorldUniforms) -> WorldBlock {
    extra.push(world);
    WorldBlock(2 + extra.len() as u32)
}
