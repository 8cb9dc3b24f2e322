//! Which physical device the context takes, what it reports of each, and the logical device
//! made from it.

use std::ffi::{c_char, CStr};

use ash::vk;

use crate::error::VkResultExt;
use crate::{Error, Result};

/// A physical device as `reflector info` lists it.
#[derive(Clone, Debug)]
pub struct GpuInfo {
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver: String,
}

impl std::fmt::Display for GpuInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.api_version;
        write!(
            f,
            "{} ({:?}, Vulkan {}.{}.{}, {})",
            self.name,
            self.device_type,
            vk::api_version_major(v),
            vk::api_version_minor(v),
            vk::api_version_patch(v),
            self.driver
        )
    }
}

/// What `create_device` chose and made.
pub(super) struct ChosenDevice {
    pub(super) physical_device: vk::PhysicalDevice,
    pub(super) queue_family: u32,
    pub(super) device: ash::Device,
    pub(super) gpu: GpuInfo,
    pub(super) all_gpus: Vec<GpuInfo>,
    pub(super) properties: vk::PhysicalDeviceProperties,
    pub(super) features: vk::PhysicalDeviceFeatures,
}

/// Chooses the device (a Vulkan 1.2 device with a graphics queue, matching `--gpu`, discrete
/// before integrated before virtual before CPU) and creates it with one queue. Where the context
/// is for a window, `presents(device, family)` says whether a family can present to its
/// surface, and only a family that can draw and present is taken.
pub(super) fn create_device(
    instance: &ash::Instance,
    gpu_filter: Option<&str>,
    device_extensions: &[&CStr],
    presents: Option<&dyn Fn(vk::PhysicalDevice, u32) -> bool>,
) -> Result<ChosenDevice> {
    let (physical_device, queue_family, gpu, all_gpus) =
        choose_physical_device(instance, gpu_filter, presents)?;
    let priorities = [1.0];
    let queue_infos = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities)];
    let extensions: Vec<*const c_char> = device_extensions.iter().map(|e| e.as_ptr()).collect();
    // SAFETY: plain query.
    let supported = unsafe { instance.get_physical_device_features(physical_device) };
    let features = vk::PhysicalDeviceFeatures::default()
        .shader_clip_distance(supported.shader_clip_distance == vk::TRUE)
        .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE);
    let device_info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queue_infos)
        .enabled_extension_names(&extensions)
        .enabled_features(&features);
    // SAFETY: valid create info; the device is destroyed by `Context::drop`.
    let device = unsafe {
        instance
            .create_device(physical_device, &device_info, None)
            .named("vkCreateDevice")?
    };
    // SAFETY: plain query.
    let properties = unsafe { instance.get_physical_device_properties(physical_device) };
    Ok(ChosenDevice {
        physical_device,
        queue_family,
        device,
        gpu,
        all_gpus,
        properties,
        features,
    })
}

/// The best device `create_device` may take, with its graphics (and presenting) queue family,
/// and every device the instance reports; an error naming them all where none fits.
fn choose_physical_device(
    instance: &ash::Instance,
    gpu_filter: Option<&str>,
    presents: Option<&dyn Fn(vk::PhysicalDevice, u32) -> bool>,
) -> Result<(vk::PhysicalDevice, u32, GpuInfo, Vec<GpuInfo>)> {
    // SAFETY: plain queries on a live instance.
    let physical_devices = unsafe {
        instance
            .enumerate_physical_devices()
            .named("vkEnumeratePhysicalDevices")?
    };
    let mut all_gpus = Vec::new();
    let mut candidates = Vec::new();
    for &pd in &physical_devices {
        let info = gpu_info(instance, pd);
        // SAFETY: plain query.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let graphics = families.iter().enumerate().position(|(i, f)| {
            f.queue_flags.contains(vk::QueueFlags::GRAPHICS)
                && presents.is_none_or(|presents| presents(pd, i as u32))
        });
        let matches =
            gpu_filter.is_none_or(|s| info.name.to_lowercase().contains(&s.to_lowercase()));
        if matches && info.api_version >= vk::API_VERSION_1_2 {
            if let Some(family) = graphics {
                candidates.push((pd, family as u32, info.clone()));
            }
        }
        all_gpus.push(info);
    }
    let rank = |t: vk::PhysicalDeviceType| match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    };
    candidates.sort_by_key(|(_, _, info)| rank(info.device_type));
    let Some((physical_device, queue_family, gpu)) = candidates.into_iter().next() else {
        return Err(no_device_error(&all_gpus, gpu_filter, presents.is_some()));
    };
    Ok((physical_device, queue_family, gpu, all_gpus))
}

/// The error for no usable device: what was required (`--gpu`, presenting to the window) and
/// the devices there are, so the user sees what `--gpu` could name.
fn no_device_error(all_gpus: &[GpuInfo], gpu_filter: Option<&str>, for_window: bool) -> Error {
    let names: Vec<String> = all_gpus.iter().map(|g| g.name.clone()).collect();
    let present_note = if for_window {
        " that can present to this window"
    } else {
        ""
    };
    Error::Unsupported(match gpu_filter {
        Some(filter) => {
            format!(
            "no Vulkan 1.2 device with a graphics queue{} matches --gpu {filter:?}; devices: {}",
            present_note,
            if names.is_empty() { "none".into() } else { names.join(", ") }
        )
        }
        None => format!(
            "no Vulkan 1.2 device with a graphics queue{}; devices: {}",
            present_note,
            if names.is_empty() {
                "none".into()
            } else {
                names.join(", ")
            }
        ),
    })
}

pub(super) fn gpu_info(instance: &ash::Instance, pd: vk::PhysicalDevice) -> GpuInfo {
    // SAFETY: plain query.
    let props = unsafe { instance.get_physical_device_properties(pd) };
    let mut driver_props = vk::PhysicalDeviceDriverProperties::default();
    if props.api_version >= vk::API_VERSION_1_2 {
        // VkPhysicalDeviceDriverProperties is core from Vulkan 1.2 only: a 1.1 device may not be
        // handed it (it would need VK_KHR_driver_properties), so older ones show no driver.
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver_props);
        // SAFETY: plain query with a structure the device's version knows.
        unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
    }
    let text = |s: Result<&CStr, _>| {
        s.map(|c: &CStr| c.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    GpuInfo {
        name: text(props.device_name_as_c_str()),
        device_type: props.device_type,
        api_version: props.api_version,
        driver: format!(
            "{} {}",
            text(driver_props.driver_name_as_c_str()),
            text(driver_props.driver_info_as_c_str())
        )
        .trim()
        .to_string(),
    }
}
