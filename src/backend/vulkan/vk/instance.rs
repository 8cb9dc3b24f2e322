//! The instance-level objects the context makes before the device: the instance with the
//! validation layer and its debug-utils messenger, and the window's surface. Each maker destroys
//! what came before it when it fails, since nothing else owns those objects yet.

use std::ffi::{c_char, c_void, CStr};
use std::sync::Arc;

use ash::vk;

use super::validation::{debug_callback, ValidationLog};
use crate::error::VkResultExt;
use crate::{Error, Result};

/// How to handle the validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    Off,
    /// On where the layer is installed, with a log line where it is not.
    IfAvailable,
    /// On, or an error naming the package to install.
    Required,
}

/// The raw handles of a window (they must outlive the context).
#[derive(Clone, Copy, Debug)]
pub struct WindowHandles {
    pub display: raw_window_handle::RawDisplayHandle,
    pub window: raw_window_handle::RawWindowHandle,
}

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// The validation messenger and the loader that destroys it.
pub(super) struct DebugMessenger {
    pub(super) loader: ash::ext::debug_utils::Instance,
    pub(super) messenger: vk::DebugUtilsMessengerEXT,
}

/// What `Context::new` makes before the device, kept together so that a failure to make the
/// device can destroy it all, and handed to the context once the device exists.
pub(super) struct InstanceObjects {
    pub(super) entry: ash::Entry,
    pub(super) instance: ash::Instance,
    pub(super) debug: Option<DebugMessenger>,
    pub(super) surface_loader: ash::khr::surface::Instance,
    /// Null without a window.
    pub(super) surface: vk::SurfaceKHR,
}

impl InstanceObjects {
    /// Destroys the surface, the messenger and the instance, in that order.
    ///
    /// # Safety
    /// Nothing else may use them: no device has been made from the instance.
    pub(super) unsafe fn destroy(&self) {
        if self.surface != vk::SurfaceKHR::null() {
            self.surface_loader.destroy_surface(self.surface, None);
        }
        if let Some(debug) = &self.debug {
            debug
                .loader
                .destroy_debug_utils_messenger(debug.messenger, None);
        }
        self.instance.destroy_instance(None);
    }
}

/// Whether to enable the validation layer: `validation` as asked, weighed against whether the
/// layer is installed (an error where it is required but missing).
pub(super) fn validation_wanted(entry: &ash::Entry, validation: Validation) -> Result<bool> {
    let layer_available = {
        // SAFETY: plain query.
        let layers = unsafe {
            entry
                .enumerate_instance_layer_properties()
                .named("vkEnumerateInstanceLayerProperties")?
        };
        layers
            .iter()
            .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER))
    };
    Ok(match validation {
        Validation::Off => false,
        Validation::IfAvailable => {
            if !layer_available {
                log::info!(
                    "VK_LAYER_KHRONOS_validation is not installed: running without validation"
                );
            }
            layer_available
        }
        Validation::Required => {
            if !layer_available {
                return Err(Error::Unsupported(
                    "VK_LAYER_KHRONOS_validation is not installed (Debian: apt-get install vulkan-validationlayers)".into(),
                ));
            }
            true
        }
    })
}

/// The messenger's create info: warnings and errors of every type, recorded into `validation`.
/// Used twice, chained into instance creation and for the messenger itself.
pub(super) fn messenger_create_info(
    validation: &Arc<ValidationLog>,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(Arc::as_ptr(validation) as *mut c_void)
}

/// Whether the validation layer offers VK_EXT_validation_features (synchronization validation).
fn layer_has_validation_features(entry: &ash::Entry) -> bool {
    // SAFETY: plain query of the layer's own instance extensions.
    let layer_extensions =
        unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
            .unwrap_or_default();
    layer_extensions
        .iter()
        .any(|e| e.extension_name_as_c_str().ok() == Some(ash::ext::validation_features::NAME))
}

/// Creates the instance with `extensions`; with validation, also the layer, debug utils with
/// `messenger_info` chained (so instance creation is validated too) and, where the layer has
/// it, synchronization validation.
pub(super) fn create_instance(
    entry: &ash::Entry,
    extensions: &[&'static CStr],
    validation_enabled: bool,
    messenger_info: &mut vk::DebugUtilsMessengerCreateInfoEXT<'_>,
) -> Result<ash::Instance> {
    let app_info = vk::ApplicationInfo::default()
        .application_name(c"planar-reflector")
        .engine_name(c"planar-reflector")
        .api_version(vk::API_VERSION_1_2);
    let mut extensions: Vec<*const c_char> = extensions.iter().map(|e| e.as_ptr()).collect();
    let mut layers: Vec<*const c_char> = Vec::new();
    // VkValidationFeaturesEXT may only be chained with VK_EXT_validation_features enabled;
    // the Khronos layer provides that extension itself.
    let sync_validation = validation_enabled && layer_has_validation_features(entry);
    if validation_enabled {
        extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        layers.push(VALIDATION_LAYER.as_ptr());
        if sync_validation {
            extensions.push(ash::ext::validation_features::NAME.as_ptr());
        } else {
            log::warn!(
                "the validation layer lacks VK_EXT_validation_features: running without synchronization validation"
            );
        }
    }
    let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut validation_features =
        vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);
    let mut instance_info = vk::InstanceCreateInfo::default()
        .application_info(&app_info)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    if validation_enabled {
        instance_info = instance_info.push_next(messenger_info);
    }
    if sync_validation {
        instance_info = instance_info.push_next(&mut validation_features);
    }
    // SAFETY: every pointer in `instance_info` outlives the call.
    let instance = unsafe {
        entry
            .create_instance(&instance_info, None)
            .named("vkCreateInstance")?
    };
    Ok(instance)
}

/// Creates the debug-utils messenger; on failure destroys the instance, which nothing uses yet.
pub(super) fn create_messenger(
    entry: &ash::Entry,
    instance: &ash::Instance,
    messenger_info: &vk::DebugUtilsMessengerCreateInfoEXT<'_>,
) -> Result<DebugMessenger> {
    let loader = ash::ext::debug_utils::Instance::new(entry, instance);
    // SAFETY: valid create info; destroyed in `Drop` before the instance.
    match unsafe { loader.create_debug_utils_messenger(messenger_info, None) } {
        Ok(messenger) => Ok(DebugMessenger { loader, messenger }),
        Err(err) => {
            // SAFETY: nothing was created from the instance yet.
            unsafe { instance.destroy_instance(None) };
            Err(Error::Vulkan {
                call: "vkCreateDebugUtilsMessengerEXT",
                result: err,
            })
        }
    }
}

/// Creates the window's surface; on failure destroys the messenger and the instance.
pub(super) fn create_surface(
    entry: &ash::Entry,
    instance: &ash::Instance,
    debug: Option<&DebugMessenger>,
    window: WindowHandles,
) -> Result<vk::SurfaceKHR> {
    // SAFETY: the caller keeps the window alive longer than the context.
    match unsafe {
        ash_window::create_surface(entry, instance, window.display, window.window, None)
    } {
        Ok(surface) => Ok(surface),
        Err(err) => {
            // SAFETY: the messenger and instance have no other users.
            unsafe {
                if let Some(debug) = debug {
                    debug
                        .loader
                        .destroy_debug_utils_messenger(debug.messenger, None);
                }
                instance.destroy_instance(None);
            }
            Err(Error::Vulkan {
                call: "ash_window::create_surface (vkCreate*SurfaceKHR)",
                result: err,
            })
        }
    }
}
