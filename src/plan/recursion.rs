//! Stage 4 with several mirrors, and mirrors seen in mirrors: Kilgard's stencil technique with the
//! stencil counting levels, drawn depth first in one pass; a mirror of the texture method draws
//! the view through it into a reflection texture of its own instead (below).
//!
//! A view at level `L` (the camera itself at 0, a virtual camera behind `L` mirrors otherwise)
//! draws, in order:
//! 1. its objects, where the stencil's level bits (the low four) equal `L`;
//! 2. for each mirror it sees from the front, inside its parent's screen rectangle:
//!    - **enter**: the mirror's quad where the level is `L`, depth-tested against what the view
//!      drew so far, incrementing the level to `L + 1` (no colour, no depth);
//!    - **clear**: where the level is `L + 1`, the clear colour and the far depth (the seed's
//!      depth clear between the reflection and the main pass, here only inside this mirror: a
//!      triangle over the target, cut by the scissor and the stencil), and
//!      `L + 1` into the stencil's high four bits, which so keep the level of the mirror last
//!      drawn at each pixel (the one seen there) for the read-back;
//!    - the view through the mirror at level `L + 1`, recursively, up to `--depth`;
//!    - **leave**: the mirror's quad blended over its reflection with its alpha (and Fresnel),
//!      writing its depth, where the level is `L + 1`, decrementing it back to `L`.
//!
//! The view through mirror `m` from a view whose world transform is `W` (the product of the
//! reflections along its path) has the transform `W·R_m`; it is clipped by the image of `m`'s
//! plane in the parent view, `−W⁻ᵀ·(n, d)`, with Lengyel's oblique near plane where that is well
//! conditioned, else the fallback `auto` picks (each view on its own). A mirror the view's
//! virtual eye is behind is drawn first in the view, its texture over the clear colour masked to
//! the view's level (as the camera's view draws the mirrors it sees from behind), and has no
//! region; a mirror is skipped where it lies wholly behind the mirror the view is seen through,
//! or where its image falls outside the parent's screen rectangle. Siblings share a
//! stencil value: the depth-first order finishes one mirror's region (leave restores the level)
//! before the next one enters, so each is masked alone, and the eight bits are left for levels.
//! With one mirror at depth 1 the frame is the seed's two passes instead (`super::Builder`).
//!
//! **Mirrors of the texture method.** The view through such a mirror is drafted as a pass of its
//! own into a reflection target (a slot of the frame's pool, [`MAX_REFLECTION_TARGETS`] at most),
//! its stencil cleared to the view's level so that the same level tests hold inside it, its
//! world blocks carrying the target's size and the mirror's plane the blur factors are measured
//! from; its own textured mirrors become passes before it, its stencil mirrors recurse inside
//! it. The region then draws one quad, [`PipelineId::MirrorSampledLevel`], sampling the texture
//! where the parent's level is, blurred by the mirror's own lobe, and tagging the level it shows.

use glam::{DMat4, DVec3};

use super::quads::QuadDraw;
use super::{
    Builder, Drafted, Draw, Geometry, PipelineId, ReflectionMethod, TextureTarget, ViewTest,
    WorldBlock, MAX_VIEWS,
};
use crate::culling::{self, PixelRect};
use crate::frame::{oblique_clip, resolve_clip, world_through, MirrorView};
use crate::gpu_data::WorldUniforms;
use crate::mirror;
use crate::scene::ClipMethod;

/// The recursive frame's draws and the world blocks it adds after the plan's three.
pub(super) struct Recursion {
    /// The draws of the pass being drafted: the frame's, or a reflection texture's.
    pub(super) draws: Vec<Draw>,
    /// The reflection textures' passes, each before the pass that samples it.
    pub(super) passes: Vec<Drafted>,
    pub(super) worlds: Vec<WorldUniforms>,
    /// The clip method of the first view through a mirror, for the frame's report.
    pub(super) first_method: Option<ClipMethod>,
    /// The reflection texture being drafted into; `None`: the frame.
    into: Option<Into>,
    /// Reflection targets given out so far (a texture's slot is taken before its view's own
    /// textures are drafted, so slots count in the order the views are entered).
    slots: u32,
}

/// A reflection texture being drafted: what every world block drawn into it carries.
#[derive(Clone, Copy)]
struct Into {
    size: (u32, u32),
    /// The plane of the mirror whose view it holds, in that view's parent (eye-relative): what
    /// its blur factors are measured from.
    plane: [f32; 4],
    /// The level of the view it holds.
    level: u32,
    /// The mirror is rough: its view is drawn beyond the mirror's pixels, which the blur reads.
    rough: bool,
}

/// The most reflection textures a frame draws; a mirror of the texture method seen past them
/// is drawn by the stencil method (sharp: [`crate::plan::PlanStats::sharpened`] counts them).
pub const MAX_REFLECTION_TARGETS: usize = 16;

/// The stencil reference that tags a region with level `level` in the high four bits (and tests
/// it in the low four).
pub fn tag_reference(level: u32) -> u32 {
    (level << 4) | level
}

/// One view of the recursion: the camera's (level 0) or one behind `level` mirrors.
struct View {
    level: u32,
    /// The product of the reflections along the path: real (eye-relative) world → rendered.
    transform: DMat4,
    /// Its pixels: `None` for the camera's (the whole target).
    rect: Option<PixelRect>,
    /// The mirror it is seen through.
    through: Option<usize>,
    /// The weight its image reaches the screen at (`lod::view_weight` of its path).
    weight: f64,
    /// The mirrors it sees from the front, in the order they are drawn.
    regions: Vec<Region>,
}

/// A mirror seen from a view, and the view through it where one is drawn.
struct Region {
    mirror: usize,
    rect: PixelRect,
    /// The view through it (an index into the views): `None` at the last level and past the
    /// budget, where the region shows its texture over the clear colour.
    view: Option<usize>,
}

impl Builder<'_> {
    pub(super) fn recursive_frame(&mut self) -> Recursion {
        let mut recursion = Recursion {
            draws: Vec::new(),
            passes: Vec::new(),
            worlds: Vec::new(),
            first_method: None,
            into: None,
            slots: 0,
        };
        let views = self.view_tree();
        self.visit(
            &views,
            0,
            WorldBlock::REAL,
            ClipMethod::None,
            &mut recursion,
        );
        recursion
    }

    /// The views to draw, level by level from the camera's. Each level is kept whole while
    /// [`MAX_VIEWS`] allows, so the deepest views are dropped first and no mirror's subtree
    /// starves its siblings; at the level where the budget runs out, the regions that cover the
    /// most pixels get its last views (ties in breadth-first order).
    fn view_tree(&mut self) -> Vec<View> {
        let camera = View {
            level: 0,
            transform: DMat4::IDENTITY,
            rect: None,
            through: None,
            weight: 1.0,
            regions: Vec::new(),
        };
        let mut views = vec![camera];
        let mut level = 0..1;
        while !level.is_empty() {
            // (view, region) of each region that may be looked through, in breadth-first order.
            let mut candidates = Vec::new();
            for index in level.clone() {
                let deeper = views[index].level < self.frame.depth;
                for (mirror, rect) in self.mirrors_seen(&views[index], true) {
                    let regions = &mut views[index].regions;
                    if deeper {
                        candidates.push((index, regions.len()));
                    }
                    regions.push(Region {
                        mirror,
                        rect,
                        view: None,
                    });
                }
            }
            let room = MAX_VIEWS + 1 - views.len();
            if candidates.len() > room {
                self.stats.over_budget += (candidates.len() - room) as u32;
                let area = |&(view, region): &(usize, usize)| {
                    let region: &Region = &views[view].regions[region];
                    region.rect.area()
                };
                // A stable sort: equal areas stay in breadth-first order.
                candidates.sort_by_key(|c| std::cmp::Reverse(area(c)));
                candidates.truncate(room);
                candidates.sort_unstable();
            }
            let next = views.len();
            for (index, region) in candidates {
                let parent = &views[index];
                let mirror = parent.regions[region].mirror;
                let m = &self.frame.mirrors[mirror];
                let child = View {
                    level: parent.level + 1,
                    transform: parent.transform * m.reflection,
                    rect: Some(parent.regions[region].rect),
                    through: Some(mirror),
                    weight: parent.weight * crate::lod::view_weight([(m.alpha, m.fresnel)]),
                    regions: Vec::new(),
                };
                views[index].regions[region].view = Some(views.len());
                views.push(child);
            }
            level = next..views.len();
        }
        views
    }

    /// The mirrors `view` sees from the front (`front`) or from behind, each with its pixels
    /// inside the view's; one seen edge on is neither.
    fn mirrors_seen(&self, view: &View, front: bool) -> Vec<(usize, PixelRect)> {
        let frame = self.frame;
        let virtual_eye = view.transform.inverse().transform_point3(DVec3::ZERO);
        let through = view.through.map(|t| &frame.mirrors[t]);
        let mut seen = Vec::new();
        for (index, mirror) in frame.mirrors.iter().enumerate() {
            let side = mirror.plane.dot(virtual_eye.extend(1.0));
            let facing = if front { side > 0.0 } else { side < 0.0 };
            if Some(index) == view.through || !facing || !in_front_of(mirror, through) {
                continue;
            }
            let image = mirror.corners.map(|c| view.transform.transform_point3(c));
            let on_screen = culling::screen_rect(
                frame.clip_from_world,
                &image,
                self.options.width,
                self.options.height,
            );
            let rect = match (on_screen, view.rect) {
                (Some(rect), Some(parent)) => rect.intersect(&parent),
                (rect, None) => rect,
                (None, _) => None,
            };
            if let Some(rect) = rect {
                seen.push((index, rect));
            }
        }
        seen
    }

    /// The world block at `index` of the plan: the three fixed ones, then the recursion's.
    fn world_block(&self, recursion: &Recursion, world: WorldBlock) -> WorldUniforms {
        match world.index() {
            0 => self.frame.real,
            i => recursion.worlds[i - 3],
        }
    }

    /// Appends `world` to the recursion's blocks, as the pass being drafted draws it: into a
    /// reflection texture, with that texture's size, writing blur factors measured from its
    /// mirror's plane.
    fn push_world(recursion: &mut Recursion, mut world: WorldUniforms) -> WorldBlock {
        if let Some(into) = recursion.into {
            world.target_size = crate::gpu_data::target_size(into.size.0, into.size.1);
            world.writes_blur = 1;
            world.blur_plane = into.plane;
        }
        recursion.worlds.push(world);
        WorldBlock(2 + recursion.worlds.len() as u32)
    }

    /// View `index` of `views`, drawn in `world` and clipped by `method`: its objects, then its
    /// mirrors' regions.
    fn visit(
        &mut self,
        views: &[View],
        index: usize,
        world: WorldBlock,
        method: ClipMethod,
        recursion: &mut Recursion,
    ) {
        let frame = self.frame;
        let view = &views[index];
        if view.level == 0 {
            self.mirror_backs(recursion);
            let draws = self.real_draws();
            recursion.draws.extend(draws);
        } else {
            self.view_backs(view, world, recursion);
            if frame.reflection {
                self.view_objects(view, world, method, recursion);
            }
        }
        for region in &view.regions {
            self.mirror_region(views, view, world, region, recursion);
        }
    }

    /// The objects of `view` (at a level above 0), drawn in `world` and clipped by `method`,
    /// masked to its level; those it cannot show culled, at the meshes `--lod auto` picks.
    fn view_objects(
        &mut self,
        view: &View,
        world: WorldBlock,
        method: ClipMethod,
        recursion: &mut Recursion,
    ) {
        let frame = self.frame;
        let mirror = view
            .through
            .expect("a reflected view is seen through a mirror");
        let pipeline = level_pipeline(view.level, method);
        let transform = view.transform;
        let plane = frame.mirrors[mirror].plane;
        let image = frame.mirrors[mirror]
            .corners
            .map(|c| transform.transform_point3(c));
        let portal = culling::portal_planes(&image);
        // What the view's projection (oblique or not) holds is drawn, and so kept.
        let drawn = culling::frustum_planes(super::world_clip(&self.world_block(recursion, world)));
        let clip = (method != ClipMethod::None).then_some(plane);
        let test = ViewTest::through(transform, &drawn, Some(&portal), clip);
        // `--lod auto` picks each view's meshes for its own transform and weight.
        let meshes = self.view_meshes(transform, view.weight, false);
        // A rough mirror's blur reads its texture beyond the mirror's own pixels.
        let rough_root = recursion
            .into
            .is_some_and(|into| into.rough && into.level == view.level);
        let scissor = if rough_root { None } else { view.rect };
        let mut draws = self.object_draws(pipeline, world, scissor, meshes, test);
        for draw in &mut draws {
            draw.stencil_reference = view.level;
        }
        recursion.draws.extend(draws);
    }

    /// The mirrors `view` (above level 0) sees from behind, drawn first in it as the camera's
    /// view draws its own: the texture over the view's clear colour, masked to its level, its
    /// depth hiding what lies beyond.
    fn view_backs(&mut self, view: &View, world: WorldBlock, recursion: &mut Recursion) {
        for (index, rect) in self.mirrors_seen(view, false) {
            let mirror = &self.frame.mirrors[index];
            let surface = surface_block(self.world_block(recursion, world), mirror);
            let surface = Self::push_world(recursion, surface);
            let back = QuadDraw::new(PipelineId::MirrorBack, surface, Some(rect), view.level);
            recursion.draws.push(back.of(index, mirror));
            self.count_quads(1);
        }
    }

    /// The camera's mirrors seen from behind, as the seed's frame draws its ground from below:
    /// textured over the clear colour, first, so that their depth hides what lies beyond them.
    /// (A view through mirrors draws its own: [`Builder::view_backs`].)
    fn mirror_backs(&mut self, recursion: &mut Recursion) {
        let frame = self.frame;
        for (index, mirror) in frame.mirrors.iter().enumerate() {
            if mirror.plane.w > 0.0 {
                continue;
            }
            let on_screen = culling::screen_rect(
                frame.clip_from_world,
                &mirror.corners,
                self.options.width,
                self.options.height,
            );
            if on_screen.is_none() && self.options.cull {
                continue;
            }
            let world = Self::push_world(recursion, surface_block(frame.real, mirror));
            let back = QuadDraw::new(PipelineId::MirrorBlended, world, None, 0);
            recursion.draws.push(back.of(index, mirror));
            let counts = &mut self.stats.main;
            counts.draws += 1;
            counts.instances += 1;
            counts.triangles += 2;
        }
    }

    /// A mirror seen from `view` (drawn in `world`): enter, clear, the view through it, leave.
    fn mirror_region(
        &mut self,
        views: &[View],
        view: &View,
        world: WorldBlock,
        region: &Region,
        recursion: &mut Recursion,
    ) {
        let frame = self.frame;
        let index = region.mirror;
        let mirror = &frame.mirrors[index];
        if let Some(through) = region.view.filter(|_| self.textured(mirror)) {
            if (recursion.slots as usize) < MAX_REFLECTION_TARGETS {
                return self.textured_region(views, view, world, region, through, recursion);
            }
            self.stats.sharpened += 1;
        }
        let level = view.level + 1;
        let quad = |pipeline, world, stencil_reference| {
            QuadDraw::new(pipeline, world, Some(region.rect), stencil_reference).of(index, mirror)
        };
        recursion
            .draws
            .push(quad(PipelineId::MirrorEnter, world, view.level));
        recursion.draws.push(Draw {
            geometry: Geometry::Screen,
            instances: 0..1,
            texture: None,
            ..quad(PipelineId::MirrorClear, world, tag_reference(level))
        });
        self.count_quads(2);
        if let Some(through) = region.view {
            self.stats.reflections[level as usize - 1] += 1;
            let (through_world, method) = self.view_world(view, mirror, recursion);
            recursion.first_method.get_or_insert(method);
            self.visit(views, through, through_world, method, recursion);
        }
        let surface = surface_block(self.world_block(recursion, world), mirror);
        let surface = Self::push_world(recursion, surface);
        recursion
            .draws
            .push(quad(PipelineId::MirrorLeave, surface, level));
        self.count_quads(1);
    }

    /// Whether `mirror` is drawn by the texture method (its own choice, else the frame's).
    pub(super) fn textured(&self, mirror: &MirrorView) -> bool {
        mirror.method.unwrap_or(self.options.method) == ReflectionMethod::Texture
    }

    /// A mirror of the texture method seen from `view` (drawn in `world`): the view through it,
    /// `through`, into a reflection texture of its own (its own pass, before the pass being
    /// drafted, which then samples it), then its quad sampling that texture where its level is
    /// `view`'s, blurred by its own lobe.
    fn textured_region(
        &mut self,
        views: &[View],
        view: &View,
        world: WorldBlock,
        region: &Region,
        through: usize,
        recursion: &mut Recursion,
    ) {
        let frame = self.frame;
        let index = region.mirror;
        let mirror = &frame.mirrors[index];
        let level = view.level + 1;
        let slot = recursion.slots;
        recursion.slots += 1;
        let scale = mirror
            .reflection_scale
            .unwrap_or(self.options.reflection_scale);
        let (width, height) = (self.options.width, self.options.height);
        let keep = -mirror::f64::transform_plane(view.transform, mirror.plane);
        let into = Into {
            size: super::reflection_size(width, height, scale),
            plane: keep.as_vec4().to_array(),
            level,
            rough: mirror.lobe_angle > 0.0,
        };
        let outer = (std::mem::take(&mut recursion.draws), recursion.into);
        recursion.into = Some(into);
        self.stats.reflections[level as usize - 1] += 1;
        let (through_world, method) = self.view_world(view, mirror, recursion);
        recursion.first_method.get_or_insert(method);
        self.visit(views, through, through_world, method, recursion);
        let draws = std::mem::replace(&mut recursion.draws, outer.0);
        recursion.into = outer.1;
        let reflection_draws = draws.len();
        let target = TextureTarget {
            slot,
            scale,
            blur: into.rough,
            stencil: level,
        };
        recursion
            .passes
            .push(Drafted::texture(draws, reflection_draws, target));
        let mut surface = surface_block(self.world_block(recursion, world), mirror);
        surface.lobe_angle = mirror.lobe_angle;
        let surface = Self::push_world(recursion, surface);
        // Tests the view's level (low bits), tags the level it shows (high bits).
        let reference = (level << 4) | view.level;
        let sampled = QuadDraw::new(
            PipelineId::MirrorSampledLevel,
            surface,
            Some(region.rect),
            reference,
        );
        recursion.draws.push(Draw {
            reflection: Some(slot),
            culled: None,
            ..sampled.of(index, mirror)
        });
        self.count_quads(1);
    }

    fn count_quads(&mut self, n: u32) {
        let counts = &mut self.stats.reflection;
        counts.draws += n;
        counts.instances += n;
        counts.triangles += 2 * n as u64;
    }

    /// The world block of the view through `mirror` from `view`, and its clip method.
    fn view_world(
        &self,
        view: &View,
        mirror: &MirrorView,
        recursion: &mut Recursion,
    ) -> (WorldBlock, ClipMethod) {
        let frame = self.frame;
        let transform = view.transform * mirror.reflection;
        // The image of the mirror's plane in the parent view, its far side kept.
        let keep = -mirror::f64::transform_plane(view.transform, mirror.plane);
        let (oblique, conditioning) = oblique_clip(frame.projection, frame.view, keep);
        let method = resolve_clip(
            frame.clip,
            oblique.is_some(),
            conditioning,
            self.options.clip_distance,
        );
        let clip_from_world = match (method, oblique) {
            (ClipMethod::Oblique, Some(o)) => o * frame.view,
            _ => frame.clip_from_world,
        };
        let mut world = world_through(&frame.real, frame.light, transform, clip_from_world, keep);
        // The recursion's mirrors are sharp.
        world.lobe_angle = 0.0;
        let world = Self::push_world(recursion, world);
        (world, method)
    }
}

/// A view's world block as a mirror's surface takes it: with the mirror's alpha and Fresnel
/// switch.
pub(super) fn surface_block(view: WorldUniforms, mirror: &MirrorView) -> WorldUniforms {
    let mut surface = view;
    surface.mirror_alpha = mirror.alpha;
    surface.fresnel = u32::from(mirror.fresnel);
    surface
}

/// Whether any of `mirror` lies in front of `through` (always, for the camera's view).
fn in_front_of(mirror: &MirrorView, through: Option<&MirrorView>) -> bool {
    through.is_none_or(|t| {
        mirror
            .corners
            .iter()
            .any(|c| t.plane.dot(c.extend(1.0)) > 0.0)
    })
}

/// The objects' pipeline of a level: a view behind an odd number of mirrors is mirrored (its
/// triangles turn clockwise) and draws as the seed's reflection does; one behind an even number
/// is not mirrored.
fn level_pipeline(level: u32, method: ClipMethod) -> PipelineId {
    let (mirrored, _) = Builder::reflected_pipeline(method);
    if level % 2 == 1 {
        return mirrored;
    }
    match mirrored {
        PipelineId::ReflectedClipDistance => PipelineId::LevelClipDistance,
        PipelineId::ReflectedDiscard => PipelineId::LevelDiscard,
        _ => PipelineId::LevelMasked,
    }
}
