//! The same scene on wgpu, the seed's own API (WebGPU) run natively: WGSL shaders
//! (`shaders/scene.wgsl`) and `Depth24PlusStencil8`. It executes the same backend-neutral
//! [`FramePlan`] as the Vulkan renderer, with pipelines translated from the same table of
//! [`PipelineState`]s, and shares the scene, its math and the asset loading, not its Vulkan code,
//! so a difference between the two images is a bug in one of them or a precision effect.
//!
//! As in the Vulkan renderer, every mesh lives in one vertex and one index buffer (a mesh is an
//! index range and a base vertex), the frame's three world blocks and its instances in one buffer
//! written each frame, each draw picks its world block by dynamic offset and draws an instance
//! range. WebGPU has no clip distances, so plans are built with `clip_distance: false` and stage 4
//! falls back on the discard method. WebGPU's clip space points y up: the world blocks are
//! uploaded with clip-space y negated (see `frame_data::webgpu_clip`), which puts every pixel
//! where Vulkan puts it, so the plan's scissor rectangles apply unchanged.

#[cfg(target_arch = "wasm32")]
mod browser;
mod compute_passes;
mod device;
mod frame_data;
mod indirect;
#[cfg(not(target_arch = "wasm32"))]
mod misuse;
mod pipelines;
mod pyramid;
mod readback;
mod record;
mod reflection_pool;
mod submit;
mod targets;
mod timestamps;
mod upload;
mod validation;

#[cfg(not(target_arch = "wasm32"))]
pub use device::vulkan_adapters;
#[cfg(not(target_arch = "wasm32"))]
pub use misuse::Misuse;
pub use readback::ImageReadback;
pub use validation::{install_logger, Scope};

use crate::capture::PassTimes;
use crate::render_options::RenderOptions;
use crate::texture_filter::TextureFilter;
use std::sync::{Arc, Mutex};

use crate::assets::SceneAssets;
use crate::capture::Capture;
use crate::frame::FrameState;
use crate::plan::{self, Cull, FramePlan, MeshInfo, PipelineId, PipelineState, PlanOptions};
use crate::scene::ClipMethod;
use crate::{Error, Result};

use frame_data::FrameData;
use indirect::IndirectBase;
use pipelines::Pipelines;
use targets::Targets;
use timestamps::Timestamps;
use validation::Validation;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WgpuSettings {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// Read the stencil back (single-sample only: WebGPU cannot copy a multisampled texture).
    pub stencil_readback: bool,
    /// Texture filtering and the reflection method.
    pub render: RenderOptions,
    /// Draw the GPU's culled draws from their commands' first instance where the adapter has
    /// indirect-first-instance; `false` takes the fallback that adapters without it take
    /// (`indirect`), to test and measure it where the adapter has the feature.
    pub indirect_first_instance: bool,
}

/// Where a renderer's frames end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    /// Its own texture of [`OUTPUT_FORMAT`], read back after each frame
    /// ([`WgpuRenderer::render_frame`]).
    Readback,
    /// A view of this format that the caller passes to [`WgpuRenderer::record`]: a window's
    /// surface texture.
    View(wgpu::TextureFormat),
}

impl Output {
    pub fn format(self) -> wgpu::TextureFormat {
        match self {
            Output::Readback => OUTPUT_FORMAT,
            Output::View(format) => format,
        }
    }
}

/// A window's surface, made on the renderer's instance, and what it offers.
pub struct WindowSurface {
    pub surface: wgpu::Surface<'static>,
    pub capabilities: wgpu::SurfaceCapabilities,
    /// The 4-byte UNORM format frames are drawn in: colours as computed, like the Vulkan
    /// window's swapchain and the seed's `bgra8unorm` canvas.
    pub format: wgpu::TextureFormat,
}

pub struct WgpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    settings: WgpuSettings,
    output: Output,
    /// The MSAA sample counts the adapter supports for the output and depth formats.
    sample_counts: Vec<u32>,
    /// The adapter filters anisotropically.
    anisotropy: bool,
    /// Where plans cull the objects (the settings' choice; the tests switch it).
    cull: Cull,
    pipelines: Pipelines,
    /// The animation and the GPU's culling pass (`--cull gpu`).
    passes: compute_passes::ComputePasses,
    frame_data: FrameData,
    /// The scene's meshes and the mirrors' quad.
    geometry: upload::Geometry,
    targets: Targets,
    /// The texture method's reflection targets, by slot, made as plans ask
    /// (`reflection_pool`).
    reflection_targets: Vec<targets::ReflectionTargets>,
    /// The rough reflection's pyramid pipeline, for every target.
    pyramid: pyramid::Pyramid,
    /// One set per frame slot, where the adapter has timestamp queries.
    timestamps: Vec<Timestamps>,
    texture_filter: TextureFilter,
    /// Pipeline states replacing the table's (tests only), kept for [`WgpuRenderer::reconfigure`].
    overrides: Vec<(PipelineId, PipelineState)>,
    /// Why the device was lost, once it has been (wgpu's device-lost callback).
    lost: Arc<Mutex<Option<String>>>,
    /// wgpu's and the layer's errors. Declared last, as fields drop in order: its teardown
    /// scope then covers the device's destruction and the layer's leak reports.
    validation: Validation,
}

/// What depends on the settings, made anew by [`WgpuRenderer::reconfigure`].
struct Configured {
    pipelines: Pipelines,
    passes: compute_passes::ComputePasses,
    texture_filter: TextureFilter,
    frame_data: FrameData,
    targets: Targets,
    pyramid: pyramid::Pyramid,
}

fn wgpu_error(what: &str, err: impl std::fmt::Display) -> Error {
    Error::Unsupported(format!("wgpu: {what}: {err}"))
}

/// The renderer's parts for `settings`: pipelines, textures, targets and the frame's data.
fn configure(
    (device, queue): (&wgpu::Device, &wgpu::Queue),
    anisotropy: bool,
    (settings, output): (&WgpuSettings, Output),
    assets: &SceneAssets,
    overrides: &[(PipelineId, PipelineState)],
) -> Result<Configured> {
    settings.render.check()?;
    let base = IndirectBase::of(device, settings.indirect_first_instance);
    let shader = device.create_shader_module(wgpu::include_wgsl!("../../../shaders/scene.wgsl"));
    let bind_group_layout = pipelines::bind_group_layout(device);
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("scene"),
        bind_group_layouts: &[Some(&bind_group_layout)],
        immediate_size: 0,
    });
    let target = (output.format(), settings.samples);
    let pipelines =
        pipelines::create_pipelines(device, &layout, &shader, (target, base), overrides);
    // The best filter the adapter has, unless the settings name one.
    let texture_filter = TextureFilter::resolve(settings.render.texture_filter, anisotropy)?;
    let ground_textures = upload::ground_textures(device, queue, assets, texture_filter);
    let sampler = upload::ground_sampler(device, texture_filter);
    let targets = Targets::new(device, settings, output);
    let passes = compute_passes::ComputePasses::new(device, base);
    let frame_data = FrameData::new(
        device,
        [
            bind_group_layout,
            passes.cull.layout.clone(),
            passes.animate.layout.clone(),
        ],
        ground_textures
            .iter()
            .map(|t| t.create_view(&Default::default()))
            .collect(),
        (sampler, upload::reflection_sampler(device)),
        base,
    );
    Ok(Configured {
        pipelines,
        passes,
        texture_filter,
        frame_data,
        targets,
        pyramid: pyramid::Pyramid::new(device, output.format()),
    })
}

impl WgpuRenderer {
    /// Opens a device on the adapter `gpu` names (the best one if `None`) and uploads `assets`,
    /// for frames read back by [`WgpuRenderer::render_frame`]. `overrides` replaces pipeline
    /// states of the table (tests only: a deliberately broken state must be caught).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(
        gpu: Option<&str>,
        validation: bool,
        settings: WgpuSettings,
        assets: &SceneAssets,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<WgpuRenderer> {
        let (renderer, _) = Self::open(gpu, validation, (settings, None), assets, overrides)?;
        Ok(renderer)
    }

    /// A renderer that draws into a surface of `window`, made with it on one adapter that
    /// presents there, with timestamps for `frames_in_flight` frame slots; frames go through
    /// [`WgpuRenderer::record`] into the surface's textures.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn for_window(
        gpu: Option<&str>,
        validation: bool,
        settings: WgpuSettings,
        assets: &SceneAssets,
        (window, frames_in_flight): (wgpu::SurfaceTarget<'static>, usize),
    ) -> Result<(WgpuRenderer, WindowSurface)> {
        let window = Some((window, frames_in_flight));
        let (renderer, surface) = Self::open(gpu, validation, (settings, window), assets, &[])?;
        Ok((renderer, surface.expect("asked for")))
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn open(
        gpu: Option<&str>,
        validation: bool,
        (settings, window): (WgpuSettings, Option<(wgpu::SurfaceTarget<'static>, usize)>),
        assets: &SceneAssets,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<(WgpuRenderer, Option<WindowSurface>)> {
        check_stencil_readback(&settings)?;
        let validation_state = Validation::new();
        let _scope = validation_state.enter();
        let (target, slots) = match window {
            Some((target, slots)) => (Some(target), slots),
            None => (None, 1),
        };
        let opened = device::open(gpu, validation, &validation_state.messages, target)?;
        Self::on_device(
            opened,
            validation_state,
            (settings, slots),
            assets,
            overrides,
        )
    }

    /// The renderer on an open device, its frames of `settings` with `slots` frame slots.
    fn on_device(
        opened: device::OpenDevice,
        validation_state: Validation,
        (settings, slots): (WgpuSettings, usize),
        assets: &SceneAssets,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<(WgpuRenderer, Option<WindowSurface>)> {
        let output = (opened.surface.as_ref()).map_or(Output::Readback, |s| Output::View(s.format));
        check_samples(
            &opened.sample_counts,
            settings.samples,
            &opened.adapter_info,
        )?;
        let (device, queue, anisotropy) = (opened.device, opened.queue, opened.anisotropy);
        let configured = configure(
            (&device, &queue),
            anisotropy,
            (&settings, output),
            assets,
            overrides,
        )?;
        let geometry = upload::geometry(&device, assets);
        let timestamps = match opened.timestamps_available {
            true => (0..slots)
                .map(|_| Timestamps::new(&device, &queue))
                .collect(),
            false => Vec::new(),
        };
        let renderer = WgpuRenderer {
            device,
            queue,
            adapter_info: opened.adapter_info,
            settings,
            output,
            sample_counts: opened.sample_counts,
            anisotropy,
            cull: settings.render.cull,
            pipelines: configured.pipelines,
            passes: configured.passes,
            frame_data: configured.frame_data,
            geometry,
            targets: configured.targets,
            reflection_targets: Vec::new(),
            pyramid: configured.pyramid,
            timestamps,
            texture_filter: configured.texture_filter,
            overrides: overrides.to_vec(),
            lost: opened.lost,
            validation: validation_state,
        };
        renderer.check_validation()?;
        Ok((renderer, opened.surface))
    }

    /// Makes everything `settings` decides anew on the same device (a window's new sample
    /// count, texture filter or method): the caller has waited for the frames in flight.
    pub fn reconfigure(&mut self, settings: WgpuSettings, assets: &SceneAssets) -> Result<()> {
        let _scope = self.validation.enter();
        check_samples(&self.sample_counts, settings.samples, &self.adapter_info)?;
        let configured = configure(
            (&self.device, &self.queue),
            self.anisotropy,
            (&settings, self.output),
            assets,
            &self.overrides,
        )?;
        self.pipelines = configured.pipelines;
        self.passes = configured.passes;
        self.cull = settings.render.cull;
        self.frame_data = configured.frame_data;
        self.targets = configured.targets;
        self.reflection_targets.clear();
        self.pyramid = configured.pyramid;
        self.texture_filter = configured.texture_filter;
        self.settings = settings;
        self.check_validation()
    }

    /// Makes the size-dependent targets for frames of `width`×`height` (a resized window).
    pub fn resize(&mut self, (width, height): (u32, u32)) -> Result<()> {
        let _scope = self.validation.enter();
        self.settings.width = width;
        self.settings.height = height;
        self.targets = Targets::new(&self.device, &self.settings, self.output);
        // The next plan's targets are made at its sizes.
        self.reflection_targets.clear();
        self.frame_data.set_reflections(&self.device, Vec::new());
        self.check_validation()
    }

    /// The device frames are recorded on, for a window's own commands (its panel).
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Routes the Khronos layer's messages of wgpu calls made on this thread to this renderer
    /// while the scope lives (a window's own calls on its device).
    pub fn enter_validation(&self) -> Scope {
        self.validation.enter()
    }

    /// The MSAA sample counts this adapter supports for the renderer's formats.
    pub fn sample_counts(&self) -> &[u32] {
        &self.sample_counts
    }

    /// The adapter filters anisotropically.
    pub fn anisotropy(&self) -> bool {
        self.anisotropy
    }

    /// The adapter has timestamp queries: frames report their GPU times.
    pub fn timed(&self) -> bool {
        !self.timestamps.is_empty()
    }

    /// How the ground's texture is filtered (the requested filter, resolved for the adapter).
    pub fn texture_filter(&self) -> TextureFilter {
        self.texture_filter
    }

    /// Destroys the device, as a driver reset or a removed GPU would lose it (fault tests: every
    /// later frame must end in an error naming the loss, without a hang or a panic).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn lose_device(&self) {
        let _scope = self.validation.enter();
        self.device.destroy();
    }

    /// An error naming the device's loss, once wgpu has reported it.
    fn check_lost(&self) -> Result<()> {
        match self.lost.lock().ok().and_then(|l| l.clone()) {
            Some(reason) => Err(wgpu_error("the device was lost", reason)),
            None => Ok(()),
        }
    }

    /// Validation errors reported so far: wgpu's, and the Khronos layer's where the process's
    /// logger is [`install_logger`]'s (it is unless another logger was set first).
    pub fn errors(&self) -> Vec<String> {
        self.validation.messages.all()
    }

    /// An error naming the first validation error reported so far.
    fn check_validation(&self) -> Result<()> {
        match self.validation.messages.first() {
            Some(first) => Err(wgpu_error("validation error", first)),
            None => Ok(()),
        }
    }

    /// Destroys the renderer, its device included, and fails on the first validation error it
    /// reported, the layer's reports of objects left at device destruction included.
    pub fn finish(self) -> Result<()> {
        match self.finish_errors().into_iter().next() {
            Some(first) => Err(wgpu_error("validation error", first)),
            None => Ok(()),
        }
    }

    /// Destroys the renderer, its device included, and returns every validation error it
    /// reported, the layer's reports of objects left at device destruction included.
    pub fn finish_errors(self) -> Vec<String> {
        let messages = self.validation.messages.clone();
        drop(self);
        messages.all()
    }

    pub fn settings(&self) -> &WgpuSettings {
        &self.settings
    }

    /// GPU memory wgpu's allocator holds for this device, where the backend reports it.
    pub fn allocated_bytes(&self) -> Option<u64> {
        let _scope = self.validation.enter();
        self.device
            .generate_allocator_report()
            .map(|report| report.total_allocated_bytes)
    }

    /// Turns the plan's culling on (on the CPU) or off for the frames that follow.
    pub fn set_culling(&mut self, cull: bool) {
        self.cull = if cull { Cull::Cpu } else { Cull::Off };
    }

    /// The instances the last frame drew from, `count` of them (its quads, then its objects),
    /// as its animation pass left them on the GPU.
    pub fn gpu_instances(&self, count: usize) -> Result<Vec<crate::gpu_data::InstanceData>> {
        self.frame_data
            .read_instances((&self.device, &self.queue), count)
    }

    /// Where the frames that follow cull their objects.
    pub fn set_cull(&mut self, cull: Cull) {
        self.cull = cull;
    }

    /// The scene's meshes as the plan sees them.
    pub fn mesh_info(&self) -> &[MeshInfo] {
        &self.geometry.mesh_info
    }

    /// The clip method stage 4 uses for `frame` here: never clip distances, which WebGPU lacks.
    pub fn clip_method(&self, frame: &FrameState) -> Option<ClipMethod> {
        frame.clip_method(false)
    }

    /// The plan [`WgpuRenderer::render_frame`] executes for `frame`, checked: a frame this
    /// renderer cannot draw is refused before anything is written for it.
    pub fn plan(&self, frame: &FrameState) -> Result<FramePlan> {
        plan::checked(frame, &self.geometry.mesh_info, &self.plan_options())
    }

    /// A plan that only clears the target (a window's frame the plan refused).
    pub fn cleared_plan(&self, frame: &FrameState) -> FramePlan {
        plan::cleared(frame, &self.plan_options())
    }

    fn plan_options(&self) -> PlanOptions {
        PlanOptions {
            width: self.settings.width,
            height: self.settings.height,
            clip_distance: false,
            cull: self.cull != Cull::Off,
            gpu_cull: self.cull == Cull::Gpu,
            method: self.settings.render.method,
            reflection_scale: self.settings.render.reflection_scale,
            stencil_readback: self.settings.stencil_readback,
            multisampled: self.settings.samples > 1,
            // WebGPU writes timestamps where passes begin and end only.
            timestamps_in_passes: false,
            max_instances: FramePlan::instances_within(
                self.device.limits().max_storage_buffer_binding_size,
            ),
            textures: self.frame_data.textures() as u32,
        }
    }

    /// Writes `plan`'s data and records its passes into `encoder`, the final one into
    /// `output` (the renderer's own texture where `None`), and resolves its timestamps into
    /// frame slot `slot`'s set. The queue orders the data's write before the submission.
    pub fn record(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &FramePlan,
        output: Option<&wgpu::TextureView>,
        slot: usize,
    ) -> Result<()> {
        let _scope = self.validation.enter();
        self.check_lost()?;
        self.ensure_reflection_targets(&plan.reflection_targets)?;
        let meshes = (&self.geometry.meshes[..], &self.geometry.mesh_info[..]);
        self.frame_data
            .write(&self.device, &self.queue, plan, meshes)?;
        let view = self.targets.output_view(output)?;
        self.record_passes(encoder, plan, view, slot)?;
        if let Some(t) = self.timestamps.get_mut(slot) {
            t.resolve(encoder, &plan.timestamps);
        }
        Ok(())
    }

    /// The GPU times of the frame last recorded for `slot`, once `submission` (which carried
    /// it) has finished: the total and, where every timestamp was written, the split.
    pub fn read_times(
        &self,
        slot: usize,
        submission: Option<wgpu::SubmissionIndex>,
    ) -> Result<Option<(f64, Option<PassTimes>)>> {
        let _scope = self.validation.enter();
        let times = match self.timestamps.get(slot) {
            Some(t) => Some(t.read(&self.device, submission)?),
            None => None,
        };
        self.check_lost()?;
        Ok(times)
    }

    /// Plans and renders a prepared frame and reads it back.
    pub fn render_frame(&mut self, frame: &FrameState) -> Result<Capture> {
        let _scope = self.validation.enter();
        self.check_lost()?;
        let mut submitted = self.submit_frame(frame)?;
        // A lost device fails the read back; its loss is the cause to report.
        let read = self.targets.read(&self.device);
        self.check_lost()?;
        let (color, stencil) = read?;
        submitted.count_drawn(self)?;
        let times = self.read_times(0, None)?;
        self.check_validation()?;
        Ok(submitted.capture(color, stencil, times))
    }
}

/// WebGPU copies no multisampled texture: the stencil is read back at one sample only.
fn check_stencil_readback(settings: &WgpuSettings) -> Result<()> {
    if settings.stencil_readback && settings.samples != 1 {
        return Err(Error::InvalidArgument(
            "wgpu reads the stencil back only at MSAA 1 (WebGPU cannot copy a multisampled texture)".into(),
        ));
    }
    Ok(())
}

/// Refuses a sample count the adapter lacks for the output and depth formats.
fn check_samples(counts: &[u32], samples: u32, adapter: &wgpu::AdapterInfo) -> Result<()> {
    match counts.contains(&samples) {
        true => Ok(()),
        false => Err(Error::Unsupported(format!(
            "wgpu on {} does not support --msaa {samples}",
            adapter.name
        ))),
    }
}

impl Drop for WgpuRenderer {
    /// The layer's messages while the fields drop (the device's destruction) are this
    /// renderer's; [`WgpuRenderer::finish`] reports them.
    fn drop(&mut self) {
        self.validation.enter_teardown();
    }
}
