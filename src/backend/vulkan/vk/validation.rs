//! What the validation layer reported: the debug-utils callback records every warning and error
//! into a [`ValidationLog`] shared with the caller, which outlives the context so that leak
//! reports at `vkDestroyDevice` are seen.

use std::ffi::{c_void, CStr};
use std::sync::Mutex;

use ash::vk;

/// Messages the validation layer reported, warnings and errors.
#[derive(Debug, Default)]
pub struct ValidationLog {
    messages: Mutex<Vec<ValidationMessage>>,
}

#[derive(Clone, Debug)]
pub struct ValidationMessage {
    pub is_error: bool,
    pub text: String,
}

impl ValidationLog {
    pub fn errors(&self) -> Vec<String> {
        self.messages()
            .into_iter()
            .filter(|m| m.is_error)
            .map(|m| m.text)
            .collect()
    }

    pub fn messages(&self) -> Vec<ValidationMessage> {
        match self.messages.lock() {
            Ok(messages) => messages.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    fn push(&self, message: ValidationMessage) {
        if let Ok(mut messages) = self.messages.lock() {
            messages.push(message);
        }
    }
}

/// Records a message; never panics (unwinding into the driver is undefined behaviour).
pub(super) unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user_data.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `user_data` is the `ValidationLog` the context keeps alive (through an `Arc`)
    // until after the messenger is destroyed; `data` is valid for the call.
    let (log, data) = unsafe { (&*(user_data as *const ValidationLog), &*data) };
    let text = if data.p_message.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: the layer passes a NUL-terminated string.
        unsafe { CStr::from_ptr(data.p_message) }
            .to_string_lossy()
            .into_owned()
    };
    let is_error = severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR);
    if is_error {
        log::error!("validation: {text}");
    } else {
        log::warn!("validation: {text}");
    }
    log.push(ValidationMessage { is_error, text });
    vk::FALSE
}
