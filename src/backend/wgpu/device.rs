//! Opening the wgpu device: the instance with or without validation, a window's surface, the
//! adapter (one that presents to the surface), the device with its error and loss handlers.
//! Natively the adapter is one of wgpu's Vulkan adapters and the calls wait; in a browser
//! (`wasm32`) it is the browser's WebGPU adapter and opening is asynchronous.

use std::sync::{Arc, Mutex};

use super::validation::Messages;
use super::{wgpu_error, WindowSurface, DEPTH_FORMAT, OUTPUT_FORMAT};
use crate::{Error, Result};

/// An open device and what the renderer needs to know of its adapter.
pub(super) struct OpenDevice {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    pub timestamps_available: bool,
    /// The adapter filters anisotropically.
    pub anisotropy: bool,
    /// The MSAA sample counts of the output's format and the depth format.
    pub sample_counts: Vec<u32>,
    /// Why the device was lost, once it has been (wgpu's device-lost callback).
    pub lost: Arc<Mutex<Option<String>>>,
    /// The window's surface, where one was asked for.
    pub surface: Option<WindowSurface>,
}

/// The Vulkan adapters wgpu sees, optionally filtered by a name substring.
#[cfg(not(target_arch = "wasm32"))]
pub fn vulkan_adapters(instance: &wgpu::Instance, gpu: Option<&str>) -> Vec<wgpu::Adapter> {
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
    adapters
        .into_iter()
        .filter(|a| {
            gpu.is_none_or(|s| a.get_info().name.to_lowercase().contains(&s.to_lowercase()))
        })
        .collect()
}

/// The adapter to draw with: the best kind among those `gpu` names (and that present to
/// `surface`, where there is one).
#[cfg(not(target_arch = "wasm32"))]
fn choose_adapter(
    instance: &wgpu::Instance,
    gpu: Option<&str>,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<wgpu::Adapter> {
    vulkan_adapters(instance, gpu)
        .into_iter()
        .filter(|a| surface.is_none_or(|s| a.is_surface_supported(s)))
        .max_by_key(|a| match a.get_info().device_type {
            wgpu::DeviceType::DiscreteGpu => 4,
            wgpu::DeviceType::IntegratedGpu => 3,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Cpu => 1,
            wgpu::DeviceType::Other => 0,
        })
        .ok_or_else(|| {
            let presenting = if surface.is_some() {
                " that presents to the window"
            } else {
                ""
            };
            Error::Unsupported(match gpu {
                Some(s) => format!("wgpu: no Vulkan adapter{presenting} matches --gpu {s:?}"),
                None => format!("wgpu: no Vulkan adapter{presenting}"),
            })
        })
}

/// Opens a device on the adapter `gpu` names, with a surface for `window` where given; with
/// `validation`, wgpu-core's errors and (where the process's logger is
/// [`validation::install_logger`]'s) the Khronos layer's go to `messages`.
#[cfg(not(target_arch = "wasm32"))]
pub(super) fn open(
    gpu: Option<&str>,
    validation: bool,
    messages: &Arc<Messages>,
    window: Option<wgpu::SurfaceTarget<'static>>,
) -> Result<OpenDevice> {
    crate::vulkan_loader::keep_drivers_loaded();
    let instance = if validation {
        let captured = super::validation::install_logger(None, log::LevelFilter::Error);
        if !captured {
            warn_layer_unchecked();
        }
        validated_instance(captured)?
    } else {
        wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            flags: wgpu::InstanceFlags::empty(),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        })
    };
    let surface = surface_of(&instance, window)?;
    let adapter = choose_adapter(&instance, gpu, surface.as_ref())?;
    pollster::block_on(open_on(adapter, surface, messages))
}

/// Opens a device on the browser's WebGPU adapter, with a surface for `canvas` where given;
/// the browser's validation errors, which wgpu hands on, go to `messages`.
#[cfg(target_arch = "wasm32")]
pub(super) async fn open_in_browser(
    messages: &Arc<Messages>,
    canvas: Option<wgpu::SurfaceTarget<'static>>,
) -> Result<OpenDevice> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::BROWSER_WEBGPU,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let surface = surface_of(&instance, canvas)?;
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: surface.as_ref(),
            ..Default::default()
        })
        .await
        .map_err(|e| Error::Unsupported(format!("this browser offers no WebGPU adapter ({e})")))?;
    open_on(adapter, surface, messages).await
}

/// `window`'s surface on `instance`, where there is a window.
fn surface_of(
    instance: &wgpu::Instance,
    window: Option<wgpu::SurfaceTarget<'static>>,
) -> Result<Option<wgpu::Surface<'static>>> {
    window
        .map(|window| {
            instance
                .create_surface(window)
                .map_err(|e| wgpu_error("cannot make the window's surface", e))
        })
        .transpose()
}

/// The device on `adapter`, its errors going to `messages`, and `surface`'s format.
async fn open_on(
    adapter: wgpu::Adapter,
    surface: Option<wgpu::Surface<'static>>,
    messages: &Arc<Messages>,
) -> Result<OpenDevice> {
    // Timestamps where the adapter has them; an indirect draw's first instance for the GPU's
    // culling (`--cull gpu`), whose draws start at their group's range.
    let wanted = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::INDIRECT_FIRST_INSTANCE;
    let required_features = adapter.features() & wanted;
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("planar-reflector"),
            required_features,
            // The adapter's own storage-buffer range, as the Vulkan backend takes the device's,
            // so that both refuse the same frames (`FramePlan::check_instances`).
            required_limits: wgpu::Limits {
                max_storage_buffer_binding_size: adapter.limits().max_storage_buffer_binding_size,
                max_buffer_size: adapter.limits().max_buffer_size,
                ..wgpu::Limits::default().using_resolution(adapter.limits())
            },
            ..Default::default()
        })
        .await
        .map_err(|e| wgpu_error("cannot open the device", e))?;
    let sink = messages.clone();
    device.on_uncaptured_error(Arc::new(move |err: wgpu::Error| {
        sink.push(match &err {
            wgpu::Error::OutOfMemory { .. } => format!("out of GPU memory: {err}"),
            _ => err.to_string(),
        });
    }));
    let lost = Arc::new(Mutex::new(None));
    let lost_sink = lost.clone();
    device.set_device_lost_callback(move |reason, message| {
        if let Ok(mut lost) = lost_sink.lock() {
            *lost = Some(format!("{reason:?}: {message}"));
        }
    });
    let surface = match surface {
        Some(surface) => Some(window_surface(surface, &adapter)?),
        None => None,
    };
    let output = surface.as_ref().map_or(OUTPUT_FORMAT, |s| s.format);
    Ok(OpenDevice {
        device,
        queue,
        adapter_info: adapter.get_info(),
        timestamps_available: required_features.contains(wgpu::Features::TIMESTAMP_QUERY),
        anisotropy: adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING),
        sample_counts: sample_counts(&adapter, output),
        lost,
        surface,
    })
}

/// The surface's capabilities on `adapter` and the format to draw in.
fn window_surface(
    surface: wgpu::Surface<'static>,
    adapter: &wgpu::Adapter,
) -> Result<WindowSurface> {
    let capabilities = surface.get_capabilities(adapter);
    // A browser's canvas prefers RGBA (another format costs it a copy per frame).
    #[cfg(target_arch = "wasm32")]
    let preferred = [
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureFormat::Bgra8Unorm,
    ];
    #[cfg(not(target_arch = "wasm32"))]
    let preferred = [
        wgpu::TextureFormat::Bgra8Unorm,
        wgpu::TextureFormat::Rgba8Unorm,
    ];
    let format = preferred
        .into_iter()
        .find(|f| capabilities.formats.contains(f))
        .ok_or_else(|| {
            Error::Unsupported(format!(
            "wgpu: the window's surface offers no Bgra8Unorm or Rgba8Unorm format (it offers {:?})",
            capabilities.formats
        ))
        })?;
    Ok(WindowSurface {
        surface,
        capabilities,
        format,
    })
}

/// The sample counts both `format` and the depth-stencil format support on `adapter`.
fn sample_counts(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> Vec<u32> {
    let color = adapter.get_texture_format_features(format).flags;
    let depth = adapter.get_texture_format_features(DEPTH_FORMAT).flags;
    [1, 2, 4, 8, 16]
        .into_iter()
        .filter(|&n| n == 1 || (color.sample_count_supported(n) && depth.sample_count_supported(n)))
        .collect()
}

/// An instance with wgpu's checks and the Khronos layer (`InstanceFlags::VALIDATION`), and where
/// `debug_utils` says so, `VK_EXT_debug_utils`: without it wgpu-hal registers no messenger and the layer
/// prints its messages to stdout itself, which is where they stay unless the process's logger
/// captures them. Not `InstanceFlags::DEBUG`, which would add the extension: its shader debug
/// info names WGSL as the OpSource language, which the 1.3.239 layer of Debian 12 predates and
/// rejects as invalid SPIR-V.
#[cfg(not(target_arch = "wasm32"))]
fn validated_instance(debug_utils: bool) -> Result<wgpu::Instance> {
    use wgpu::hal::vulkan;
    let desc = wgpu::hal::InstanceDescriptor {
        name: "planar-reflector",
        flags: wgpu::InstanceFlags::VALIDATION,
        memory_budget_thresholds: Default::default(),
        backend_options: Default::default(),
        telemetry: None,
        display: None,
    };
    let add_debug_utils = Box::new(move |args: vulkan::CreateInstanceCallbackArgs| {
        if !debug_utils {
            return;
        }
        let name = ash::ext::debug_utils::NAME;
        // SAFETY: the entry is the loaded Vulkan library.
        let available = unsafe { args.entry.enumerate_instance_extension_properties(None) }
            .unwrap_or_default()
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(name));
        if available && !args.extensions.contains(&name) {
            args.extensions.push(name);
        }
    });
    // SAFETY: the callback only adds an extension the loader lists.
    let hal = unsafe { vulkan::Instance::init_with_callback(&desc, Some(add_debug_utils)) }
        .map_err(|e| wgpu_error("cannot open the Vulkan instance", e))?;
    // SAFETY: `hal` is a fresh, valid Vulkan instance that wgpu takes over.
    Ok(unsafe { wgpu::Instance::from_hal::<wgpu::hal::api::Vulkan>(hal) })
}

/// Says once per process that the layer's messages are not checked.
#[cfg(not(target_arch = "wasm32"))]
fn warn_layer_unchecked() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        log::warn!(
            "wgpu validation: the process's logger is not backend::wgpu::install_logger's, so \
             the Khronos layer prints its messages to stdout and they fail nothing"
        );
    });
}
