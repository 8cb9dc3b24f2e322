//! The Vulkan backend: [`vk`] holds one module per Vulkan concept; [`renderer`] executes a plan
//! into framebuffers it is given (the window's swapchain images or the offscreen target), and
//! [`offscreen`] is the headless target with read-back that `reflector render` and the tests
//! use.

pub mod offscreen;
pub mod renderer;
pub mod vk;
