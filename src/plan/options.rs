//! What a plan is built for: the target, the device's abilities and limits, and the renderer's
//! choices of method.

pub use crate::scene::ReflectionMethod;

/// Where the objects a view cannot show are culled (`--cull`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Cull {
    /// Nothing is culled: every object in every view (the reference the culling tests compare
    /// against).
    Off,
    /// The plan tests each object against each view in f64.
    #[default]
    Cpu,
    /// The plan lists every object for every view; a compute pass before the frame tests them
    /// and compacts the survivors of each draw ([`super::Culling`]).
    Gpu,
}

impl Cull {
    pub fn name(self) -> &'static str {
        match self {
            Cull::Off => "off",
            Cull::Cpu => "cpu",
            Cull::Gpu => "gpu",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOptions {
    pub width: u32,
    pub height: u32,
    /// The device can clip with `gl_ClipDistance` (the fallback is then clip distances, else
    /// discard).
    pub clip_distance: bool,
    /// Skip the work a planar reflector can skip (off: every object in every pass, the
    /// reference the culling tests compare against).
    pub cull: bool,
    /// With `cull`, the objects are culled on the GPU (`--cull gpu`): the plan lists every
    /// object for every view and names the test of each draw ([`super::Culling`]).
    pub gpu_cull: bool,
    pub method: ReflectionMethod,
    /// The texture method's reflection texture is the frame's size times this
    /// ([`super::REFLECTION_SCALES`]).
    pub reflection_scale: f32,
    /// The frame's stencil is read back after it (the passes then keep it).
    pub stencil_readback: bool,
    /// The frame draws at more than one sample (a rough reflection texture's blur factors are
    /// then resolved by a pass of their own, [`super::PassKind::BlurResolve`]).
    pub multisampled: bool,
    /// The backend writes timestamps between two draws of a pass (Vulkan can, WebGPU cannot).
    pub timestamps_in_passes: bool,
    /// The most instances the device's storage buffer holds ([`super::FramePlan::instances_within`]).
    pub max_instances: usize,
    /// The mirror textures the renderer has: a frame naming another is refused.
    pub textures: u32,
}

impl PlanOptions {
    /// The options of a `width × height` target at one sample of a device without limits:
    /// culling on, the stencil method, clip distances, timestamps anywhere.
    pub fn new(width: u32, height: u32) -> PlanOptions {
        PlanOptions {
            width,
            height,
            clip_distance: true,
            cull: true,
            gpu_cull: false,
            method: ReflectionMethod::Stencil,
            reflection_scale: 1.0,
            stencil_readback: false,
            multisampled: false,
            timestamps_in_passes: true,
            max_instances: usize::MAX,
            textures: u32::MAX,
        }
    }
}

/// The reflection texture's size for a `width × height` frame at `scale` (at least a pixel a
/// side).
pub fn reflection_size(width: u32, height: u32, scale: f32) -> (u32, u32) {
    let side = |s: u32| ((s as f32 * scale).round() as u32).max(1);
    (side(width), side(height))
}
