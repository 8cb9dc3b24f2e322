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

mod device;
mod frame_data;
mod misuse;
mod pipelines;
mod pyramid;
mod record;
mod targets;
mod upload;
mod validation;

pub use device::vulkan_adapters;
pub use misuse::Misuse;
pub use validation::install_logger;

use crate::render_options::RenderOptions;
use crate::texture_filter::TextureFilter;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::assets::SceneAssets;
use crate::capture::{Capture, FrameTiming};
use crate::frame::FrameState;
use crate::plan::{self, FramePlan, MeshInfo, PipelineId, PipelineState, PlanOptions};
use crate::scene::ClipMethod;
use crate::{Error, Result};

use frame_data::FrameData;
use pipelines::Pipelines;
use targets::{Targets, Timestamps};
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
}

pub struct WgpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    settings: WgpuSettings,
    /// Build plans with culling (the default); off, every object is drawn in every pass.
    cull: bool,
    pipelines: Pipelines,
    frame_data: FrameData,
    /// The scene's meshes and the mirrors' quad.
    geometry: upload::Geometry,
    targets: Targets,
    /// The texture method's pyramid, for a rough mirror.
    pyramid: Option<pyramid::Pyramid>,
    timestamps: Option<Timestamps>,
    texture_filter: TextureFilter,
    /// Why the device was lost, once it has been (wgpu's device-lost callback).
    lost: Arc<Mutex<Option<String>>>,
    /// wgpu's and the layer's errors. Declared last, as fields drop in order: its teardown
    /// scope then covers the device's destruction and the layer's leak reports.
    validation: Validation,
}

fn wgpu_error(what: &str, err: impl std::fmt::Display) -> Error {
    Error::Unsupported(format!("wgpu: {what}: {err}"))
}

impl WgpuRenderer {
    /// Opens a device on the adapter `gpu` names (the best one if `None`) and uploads `assets`.
    /// `overrides` replaces pipeline states of the table (tests only: a deliberately broken state
    /// must be caught).
    pub fn new(
        gpu: Option<&str>,
        validation: bool,
        settings: WgpuSettings,
        assets: &SceneAssets,
        overrides: &[(PipelineId, PipelineState)],
    ) -> Result<WgpuRenderer> {
        if settings.stencil_readback && settings.samples != 1 {
            return Err(Error::InvalidArgument(
                "wgpu reads the stencil back only at MSAA 1 (WebGPU cannot copy a multisampled texture)".into(),
            ));
        }
        let validation_state = Validation::new();
        let _scope = validation_state.enter();
        let device::OpenDevice {
            adapter,
            device,
            queue,
            timestamps_available,
            lost,
        } = device::open(gpu, validation, &settings, &validation_state.messages)?;
        let adapter_info = adapter.get_info();

        let shader =
            device.create_shader_module(wgpu::include_wgsl!("../../../shaders/scene.wgsl"));
        let bind_group_layout = pipelines::bind_group_layout(&device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let pipelines =
            pipelines::create_pipelines(&device, &layout, &shader, settings.samples, overrides);

        // The best filter the adapter has, unless the settings name one.
        let anisotropy = adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING);
        settings.render.check()?;
        let texture_filter = TextureFilter::resolve(settings.render.texture_filter, anisotropy)?;
        let ground_textures = upload::ground_textures(&device, &queue, assets, texture_filter);
        let ground_texture = &ground_textures[0];
        let sampler = upload::ground_sampler(&device, texture_filter);
        let targets = Targets::new(&device, &settings);
        let reflection_sampler = upload::reflection_sampler(&device);
        let pyramid = targets
            .reflection
            .as_ref()
            .map(|r| pyramid::Pyramid::new(&device, &r.levels));
        let reflection_view = match &targets.reflection {
            Some(reflection) => reflection.texture_view.clone(),
            None => ground_texture.create_view(&Default::default()),
        };
        let frame_data = FrameData::new(
            &device,
            bind_group_layout,
            ground_textures
                .iter()
                .map(|t| t.create_view(&Default::default()))
                .collect(),
            sampler,
            (reflection_view, reflection_sampler),
        );

        let geometry = upload::geometry(&device, assets);

        let timestamps = timestamps_available.then(|| Timestamps::new(&device, &queue));
        let renderer = WgpuRenderer {
            device,
            queue,
            adapter_info,
            settings,
            cull: true,
            pipelines,
            frame_data,
            geometry,
            targets,
            pyramid,
            timestamps,
            texture_filter,
            lost,
            validation: validation_state,
        };
        renderer.check_validation()?;
        Ok(renderer)
    }

    /// How the ground's texture is filtered (the requested filter, resolved for the adapter).
    pub fn texture_filter(&self) -> TextureFilter {
        self.texture_filter
    }

    /// Destroys the device, as a driver reset or a removed GPU would lose it (fault tests: every
    /// later frame must end in an error naming the loss, without a hang or a panic).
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
        let messages = self.validation.messages.clone();
        drop(self);
        match messages.first() {
            Some(first) => Err(wgpu_error("validation error", first)),
            None => Ok(()),
        }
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

    /// Turns the plan's culling on or off for the frames that follow.
    pub fn set_culling(&mut self, cull: bool) {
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
        plan::checked(
            frame,
            &self.geometry.mesh_info,
            &PlanOptions {
                width: self.settings.width,
                height: self.settings.height,
                clip_distance: false,
                cull: self.cull,
                method: self.settings.render.method,
                reflection_scale: self.settings.render.reflection_scale,
                stencil_readback: self.settings.stencil_readback,
                // WebGPU writes timestamps where passes begin and end only.
                timestamps_in_passes: false,
                max_instances: FramePlan::instances_within(
                    self.device.limits().max_storage_buffer_binding_size,
                ),
                textures: self.frame_data.textures() as u32,
            },
        )
    }

    /// Plans and renders a prepared frame and reads it back.
    pub fn render_frame(&mut self, frame: &FrameState) -> Result<Capture> {
        let _scope = self.validation.enter();
        self.check_lost()?;
        let planning = Instant::now();
        let plan = self.plan(frame)?;
        let plan_ms = planning.elapsed().as_secs_f64() * 1e3;
        let started = Instant::now();
        self.frame_data.write(&self.device, &self.queue, &plan)?;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        self.record_passes(&mut encoder, &plan)?;
        self.targets.copy_out(&mut encoder);
        if let Some(t) = &self.timestamps {
            t.resolve(&mut encoder, &plan.timestamps);
        }
        self.queue.submit([encoder.finish()]);
        let cpu_ms = started.elapsed().as_secs_f64() * 1e3;

        // A lost device fails the read back; its loss is the cause to report.
        let read = self.targets.read(&self.device);
        self.check_lost()?;
        let (color, stencil) = read?;
        let times = match &self.timestamps {
            Some(t) => Some(t.read(&self.device, &plan.timestamps)?),
            None => None,
        };
        self.check_validation()?;
        Ok(Capture {
            color,
            stencil,
            timing: FrameTiming {
                plan_ms,
                cpu_ms,
                frame_ms: started.elapsed().as_secs_f64() * 1e3,
                gpu_ms: times.map(|(total, _)| total),
                passes: times.and_then(|(_, passes)| passes),
            },
            stats: plan.stats,
        })
    }
}

impl Drop for WgpuRenderer {
    /// The layer's messages while the fields drop (the device's destruction) are this
    /// renderer's; [`WgpuRenderer::finish`] reports them.
    fn drop(&mut self) {
        self.validation.enter_teardown();
    }
}
