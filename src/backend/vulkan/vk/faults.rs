//! Fault injection for tests: a context can be told to fail its n-th memory allocation (as
//! out-of-memory) or every queue submission from the n-th on (as a lost device), so that tests
//! can prove each such failure ends in a named error, leaks nothing and never hangs. A context
//! made without faults (every one outside these tests) only checks an `Option`.

use std::sync::atomic::{AtomicU64, Ordering};

use ash::vk;

use crate::{Error, Result};

#[derive(Debug, Default)]
pub struct Faults {
    /// Fail the allocation with this 1-based number (0: never).
    fail_allocation: u64,
    /// Fail this submission and every later one (0: never).
    fail_submit: u64,
    allocations: AtomicU64,
    submits: AtomicU64,
}

impl Faults {
    pub fn new(fail_allocation: Option<u64>, fail_submit: Option<u64>) -> Faults {
        Faults {
            fail_allocation: fail_allocation.unwrap_or(0),
            fail_submit: fail_submit.unwrap_or(0),
            ..Faults::default()
        }
    }

    /// Allocations asked for so far (a run without failures counts what a renderer needs).
    pub fn allocations(&self) -> u64 {
        self.allocations.load(Ordering::Relaxed)
    }

    pub fn submits(&self) -> u64 {
        self.submits.load(Ordering::Relaxed)
    }

    pub(crate) fn allocation(&self, name: &str) -> Result<()> {
        let n = self.allocations.fetch_add(1, Ordering::Relaxed) + 1;
        if n == self.fail_allocation {
            return Err(Error::VulkanCall {
                call: "allocating device memory",
                what: name.to_string(),
                result: vk::Result::ERROR_OUT_OF_DEVICE_MEMORY,
            });
        }
        Ok(())
    }

    pub(crate) fn submit(&self, what: &str) -> Result<()> {
        let n = self.submits.fetch_add(1, Ordering::Relaxed) + 1;
        if self.fail_submit != 0 && n >= self.fail_submit {
            return Err(Error::VulkanCall {
                call: "vkQueueSubmit",
                what: what.to_string(),
                result: vk::Result::ERROR_DEVICE_LOST,
            });
        }
        Ok(())
    }
}
