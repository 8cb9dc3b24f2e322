//! One setting of a rasterizer (backend, MSAA, the teapot's tessellation, depth format, clip
//! method, resolution) and a renderer of either backend made for it. The benchmarks and
//! `compare --against reference` measure settings through these.

use crate::plan::{Cull, ReflectionMethod};
use crate::render_options::RenderOptions;
use crate::texture_filter::TextureFilter;
use std::sync::Arc;

use crate::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use crate::backend::vulkan::vk::{Context, DepthFormat};
#[cfg(feature = "wgpu")]
use crate::backend::wgpu::{WgpuRenderer, WgpuSettings};
use crate::capture::Capture;
use crate::frame::FrameState;
use crate::frame_spec::{FrameChoices, FrameSpec};
use crate::lod::{self, Lod};
use crate::scene::{ClipChoice, ClipMethod};
use crate::teapot;
use crate::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Backend {
    Vulkan,
    Wgpu,
}

impl Backend {
    pub const ALL: [Backend; 2] = [Backend::Vulkan, Backend::Wgpu];

    pub fn name(self) -> &'static str {
        match self {
            Backend::Vulkan => "vulkan",
            Backend::Wgpu => "wgpu",
        }
    }
}

/// The teapot's tessellation: one level for every object, or `--lod auto`'s choice per object and
/// per pass (see `lod`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Fixed(u32),
    /// `--lod auto` with a budget in hundredths of a pixel (an integer, so settings compare
    /// exactly).
    Auto {
        budget_centipixels: u32,
    },
}

impl Level {
    /// `--lod-budget`'s default, in hundredths of a pixel.
    pub const AUTO_BUDGET: u32 = (lod::DEFAULT_BUDGET_PX * 100.0) as u32;
    /// `auto` at `--lod-budget`'s default.
    pub const AUTO: Level = Level::Auto {
        budget_centipixels: Level::AUTO_BUDGET,
    };

    pub fn name(&self) -> String {
        match self {
            Level::Fixed(level) => level.to_string(),
            Level::Auto { budget_centipixels } => {
                format!("auto {}px", *budget_centipixels as f64 / 100.0)
            }
        }
    }
}

/// What trades a rasterizer's speed for its accuracy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Setting {
    pub backend: Backend,
    pub samples: u32,
    /// The teapot's tessellation level (quads per patch side), or `auto`.
    pub level: Level,
    /// Vulkan's depth-stencil format; `None` for wgpu, whose `Depth24PlusStencil8` the
    /// implementation picks.
    pub depth_format: Option<DepthFormat>,
    pub clip: ClipMethod,
    pub texture_filter: TextureFilter,
    pub method: ReflectionMethod,
    /// The texture method's reflection scale (1 for the stencil method).
    pub reflection_scale: Hundredths,
    /// The mirror's roughness (the texture method's; 0 for the stencil method), in hundredths.
    pub roughness: Hundredths,
    /// Where the objects are culled (`--cull`).
    pub cull: Cull,
    /// wgpu: the GPU's culled draws start at their commands' first instance (where the adapter
    /// has indirect-first-instance), or at a slot each draw binds (`--wgpu-indirect uniform`).
    pub indirect_first_instance: bool,
    pub width: u32,
    pub height: u32,
}

/// A fraction in hundredths (a reflection scale, a roughness), so that settings compare exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hundredths(pub u32);

impl Hundredths {
    pub const FULL: Hundredths = Hundredths(100);
    pub const ZERO: Hundredths = Hundredths(0);

    pub fn of(value: f32) -> Hundredths {
        Hundredths((value * 100.0).round() as u32)
    }

    pub fn value(self) -> f32 {
        self.0 as f32 / 100.0
    }
}

impl Setting {
    /// The renderer's defaults: Vulkan, MSAA 4, level 10, D24S8, oblique clipping, anisotropic
    /// texture filtering, 860 × 540.
    pub const DEFAULT: Setting = Setting {
        backend: Backend::Vulkan,
        samples: 4,
        level: Level::Fixed(teapot::DEFAULT_LEVEL),
        depth_format: Some(DepthFormat::D24S8),
        clip: ClipMethod::Oblique,
        texture_filter: TextureFilter::Anisotropic,
        method: ReflectionMethod::Stencil,
        reflection_scale: Hundredths::FULL,
        roughness: Hundredths::ZERO,
        cull: Cull::Cpu,
        indirect_first_instance: true,
        width: 860,
        height: 540,
    };

    pub fn depth_format_name(&self) -> &'static str {
        self.depth_format
            .map_or("Depth24PlusStencil8", |f| match f {
                DepthFormat::D24S8 => "D24S8",
                DepthFormat::D32S8 => "D32S8",
            })
    }

    pub fn clip_name(&self) -> &'static str {
        match self.clip {
            ClipMethod::Oblique => "oblique",
            ClipMethod::ClipDistance => "clip-distance",
            ClipMethod::Discard => "discard",
            ClipMethod::None => "none",
        }
    }

    /// A short label for plots: what sets it apart from the default, at its resolution.
    pub fn label(&self) -> String {
        let mut parts = vec![
            if self.backend == Backend::Vulkan {
                "vk"
            } else {
                "wgpu"
            }
            .to_string(),
            format!("{}x", self.samples),
            match self.level {
                Level::Fixed(level) => format!("L{level}"),
                Level::Auto { .. } => format!("L{}", self.level.name()),
            },
        ];
        if self.backend == Backend::Vulkan && self.depth_format != Setting::DEFAULT.depth_format {
            parts.push(self.depth_format_name().into());
        }
        if self.clip != ClipMethod::Oblique {
            parts.push(self.clip_name().into());
        }
        if self.texture_filter != Setting::DEFAULT.texture_filter {
            parts.push(self.texture_filter.name().into());
        }
        if self.method == ReflectionMethod::Texture {
            parts.push(format!("texture {}", self.reflection_scale.value()));
        }
        if self.roughness != Hundredths::ZERO {
            parts.push(format!("R {}", self.roughness.value()));
        }
        parts.join(" ")
    }

    /// `base` as this setting draws it: the teapot (every mesh that is the teapot) at this
    /// setting's level (for `auto`, every level and the table that picks them), the clip method
    /// forced, this roughness, filter, method and scale. The sweep measures this spec's frames;
    /// `render` with [`Setting::render_flags`] draws the same.
    pub fn spec(&self, base: &FrameSpec) -> FrameSpec {
        let scene = &base.scene;
        let mut assets = base.assets.clone();
        let level = match self.level {
            Level::Fixed(level) => level,
            Level::Auto { .. } => teapot::DEFAULT_LEVEL,
        };
        assets.tessellate_teapot(scene, level);
        let (assets, lod) = match self.level {
            Level::Fixed(_) => (assets, None),
            Level::Auto { budget_centipixels } => {
                let budget = budget_centipixels as f64 / 100.0;
                let (extended, lod) = Lod::new(scene, &assets, budget);
                (extended, Some(lod))
            }
        };
        let mut scene = scene.clone();
        scene.reflector.roughness = self.roughness.value();
        FrameSpec {
            scene,
            choices: FrameChoices {
                clip: ClipChoice::Forced(self.clip),
                ..base.choices
            },
            render: self.render(),
            assets,
            lod,
        }
    }

    /// The renderer options of this setting.
    pub fn render(&self) -> RenderOptions {
        RenderOptions {
            texture_filter: Some(self.texture_filter),
            method: self.method,
            reflection_scale: self.reflection_scale.value(),
            cull: self.cull,
        }
    }

    /// The flags of `reflector render` that draw this setting's frame of a scene (`--scene`
    /// and `--time` aside): what a reader runs to see a row of the sweep.
    pub fn render_flags(&self) -> Vec<String> {
        let mut flags = vec![
            format!("--backend={}", self.backend.name()),
            format!("--msaa={}", self.samples),
            format!("--size={}x{}", self.width, self.height),
            format!(
                "--clip={}",
                match self.clip {
                    ClipMethod::Oblique => "oblique",
                    ClipMethod::ClipDistance => "clip-distance",
                    ClipMethod::Discard => "discard",
                    ClipMethod::None => "none",
                }
            ),
            format!("--texture-filter={}", self.texture_filter.name()),
            format!(
                "--method={}",
                match self.method {
                    ReflectionMethod::Stencil => "stencil",
                    ReflectionMethod::Texture => "texture",
                }
            ),
            format!("--reflection-scale={}", self.reflection_scale.value()),
            format!("--roughness={}", self.roughness.value()),
            format!("--cull={}", self.cull.name()),
        ];
        if let Some(format) = self.depth_format {
            flags.push(format!(
                "--depth-format={}",
                match format {
                    DepthFormat::D24S8 => "d24s8",
                    DepthFormat::D32S8 => "d32s8",
                }
            ));
        }
        // The sweep tessellates the teapot at every level, the default's included.
        match self.level {
            Level::Fixed(level) => flags.push(format!("--teapot-level={level}")),
            Level::Auto { budget_centipixels } => {
                flags.push(format!("--teapot-level={}", teapot::DEFAULT_LEVEL));
                flags.push("--lod=auto".into());
                flags.push(format!(
                    "--lod-budget={}",
                    budget_centipixels as f64 / 100.0
                ));
            }
        }
        flags
    }
}

/// A renderer of either backend at a setting's samples, depth format and size.
pub struct AnyRenderer {
    inner: Inner,
    size: (u32, u32),
}

pub enum Inner {
    Vulkan(Box<OffscreenRenderer>),
    #[cfg(feature = "wgpu")]
    Wgpu(Box<WgpuRenderer>),
}

impl AnyRenderer {
    /// A renderer of `setting`'s backend, samples, depth format and size that draws `spec`'s
    /// frames: its assets, with its render options; wgpu runs on the device `ctx` chose.
    pub fn new(
        ctx: &Arc<Context>,
        validation: bool,
        setting: &Setting,
        spec: &FrameSpec,
    ) -> Result<AnyRenderer> {
        let inner = Inner::new(ctx, validation, setting, spec)?;
        Ok(AnyRenderer {
            inner,
            size: (setting.width, setting.height),
        })
    }

    /// A renderer that is already made (one with a deliberately broken state, in tests).
    pub fn from_vulkan(renderer: OffscreenRenderer, size: (u32, u32)) -> AnyRenderer {
        AnyRenderer {
            inner: Inner::Vulkan(Box::new(renderer)),
            size,
        }
    }

    /// The target's size.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    pub fn render(&mut self, frame: &FrameState) -> Result<Capture> {
        self.inner.render(frame)
    }

    /// Ends the renderer, failing on what its validation reported at teardown (wgpu's; the
    /// Vulkan renderer's reports reach the context's log, which `measure::finish_device` reads).
    pub fn finish(self) -> Result<()> {
        match self.inner {
            Inner::Vulkan(_) => Ok(()),
            #[cfg(feature = "wgpu")]
            Inner::Wgpu(r) => r.finish(),
        }
    }

    /// Device memory held: the Vulkan allocator's total (shared by the context), or what wgpu
    /// reports.
    pub fn memory_bytes(&self, ctx: &Context) -> Option<u64> {
        match &self.inner {
            Inner::Vulkan(_) => Some(ctx.allocated_bytes()),
            #[cfg(feature = "wgpu")]
            Inner::Wgpu(r) => r.allocated_bytes(),
        }
    }
}

impl Inner {
    fn new(
        ctx: &Arc<Context>,
        validation: bool,
        setting: &Setting,
        spec: &FrameSpec,
    ) -> Result<Inner> {
        Ok(match setting.backend {
            Backend::Vulkan => Inner::Vulkan(Box::new(OffscreenRenderer::new(
                ctx.clone(),
                OffscreenSettings {
                    width: setting.width,
                    height: setting.height,
                    samples: setting.samples,
                    depth_format: setting.depth_format,
                    stencil_readback: false,
                    render: spec.render,
                },
                &spec.assets,
            )?)),
            #[cfg(not(feature = "wgpu"))]
            Backend::Wgpu => {
                let _ = validation; // wgpu's own validation switch
                return Err(crate::Error::WithoutWgpu);
            }
            #[cfg(feature = "wgpu")]
            Backend::Wgpu => Inner::Wgpu(Box::new(WgpuRenderer::new(
                Some(ctx.gpu.name.as_str()),
                validation,
                WgpuSettings {
                    width: setting.width,
                    height: setting.height,
                    samples: setting.samples,
                    stencil_readback: false,
                    indirect_first_instance: setting.indirect_first_instance,
                    render: spec.render,
                },
                &spec.assets,
                &[],
            )?)),
        })
    }

    fn render(&mut self, frame: &FrameState) -> Result<Capture> {
        match self {
            Inner::Vulkan(r) => r.render_frame(frame),
            #[cfg(feature = "wgpu")]
            Inner::Wgpu(r) => r.render_frame(frame),
        }
    }
}
