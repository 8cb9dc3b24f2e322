//! What validation reports for one wgpu renderer. wgpu-core's errors come through the device's
//! uncaptured-error handler. The Khronos layer's come through the `log` crate: wgpu-hal's debug
//! messenger logs each one on the thread whose Vulkan call raised it, so a process-wide
//! [`CaptureLogger`] hands it to the renderer whose call runs on that thread (its [`Scope`]).

use std::cell::RefCell;
use std::sync::{Arc, Mutex, OnceLock};

/// The module whose records are the Khronos layer's messages (wgpu-hal's debug messenger).
const MESSENGER_TARGET: &str = "wgpu_hal::vulkan::instance";

/// Validation errors of one renderer, in the order they came.
#[derive(Debug, Default)]
pub(super) struct Messages(Mutex<Vec<String>>);

impl Messages {
    pub(super) fn push(&self, line: String) {
        if let Ok(mut lines) = self.0.lock() {
            lines.push(line);
        }
    }

    pub(super) fn all(&self) -> Vec<String> {
        match self.0.lock() {
            Ok(lines) => lines.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    pub(super) fn first(&self) -> Option<String> {
        self.all().into_iter().next()
    }
}

thread_local! {
    /// The messages of the renderer whose call runs on this thread, if any.
    static CURRENT: RefCell<Option<Arc<Messages>>> = const { RefCell::new(None) };
}

/// While alive, layer messages logged on this thread go to one renderer's messages; on drop
/// the previous scope (if any) is current again.
pub struct Scope {
    previous: Option<Arc<Messages>>,
}

impl Scope {
    pub(super) fn enter(messages: &Arc<Messages>) -> Scope {
        let previous = CURRENT
            .try_with(|c| c.replace(Some(messages.clone())))
            .ok()
            .flatten();
        Scope { previous }
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        let previous = self.previous.take();
        let _ = CURRENT.try_with(|c| c.replace(previous));
    }
}

/// A renderer's messages, and the scope its teardown runs in: the renderer's `Drop` opens it
/// and it closes when this (the renderer's last field) is dropped, after the device is gone.
pub(super) struct Validation {
    pub(super) messages: Arc<Messages>,
    teardown: Option<Scope>,
}

impl Validation {
    pub(super) fn new() -> Validation {
        Validation {
            messages: Arc::default(),
            teardown: None,
        }
    }

    pub(super) fn enter(&self) -> Scope {
        Scope::enter(&self.messages)
    }

    pub(super) fn enter_teardown(&mut self) {
        self.teardown = Some(self.enter());
    }
}

/// Routes the layer's errors to the current renderer, forwards every record to `inner`.
struct CaptureLogger {
    inner: Option<Box<dyn log::Log>>,
}

impl log::Log for CaptureLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        is_layer_error(metadata) || self.inner.as_ref().is_some_and(|l| l.enabled(metadata))
    }

    fn log(&self, record: &log::Record) {
        if is_layer_error(record.metadata()) {
            let line = format!("Khronos validation: {}", record.args());
            let _ = CURRENT.try_with(|c| {
                if let Some(messages) = c.borrow().as_ref() {
                    messages.push(line);
                }
            });
        }
        if let Some(inner) = &self.inner {
            if inner.enabled(record.metadata()) {
                inner.log(record);
            }
        }
    }

    fn flush(&self) {
        if let Some(inner) = &self.inner {
            inner.flush();
        }
    }
}

fn is_layer_error(metadata: &log::Metadata) -> bool {
    metadata.level() == log::Level::Error && metadata.target() == MESSENGER_TARGET
}

/// Makes the process's logger the one that catches the Khronos layer's messages for wgpu
/// renderers, forwarding every record to `inner` (at most `inner_level`). The first call
/// decides; it fails (false) where another logger was set before, and wgpu renderers then see
/// wgpu-core's errors only. A binary calls this with its own logger before anything logs.
pub fn install_logger(inner: Option<Box<dyn log::Log>>, inner_level: log::LevelFilter) -> bool {
    static INSTALLED: OnceLock<bool> = OnceLock::new();
    *INSTALLED.get_or_init(|| {
        let logger: &'static CaptureLogger = Box::leak(Box::new(CaptureLogger { inner }));
        let installed = log::set_logger(logger).is_ok();
        if installed {
            log::set_max_level(inner_level.max(log::LevelFilter::Error));
        }
        installed
    })
}
