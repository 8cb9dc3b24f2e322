//! The window's swapchain: surface format, present mode, extent and images, and one
//! render-finished semaphore per image.
//!
//! Why per image: the presentation engine waits on the semaphore a submission signals, and no
//! fence says when it is done with it. A semaphore per frame in flight could be signalled again
//! while a present still waits on it; one per swapchain image is reused only when that image is
//! acquired again, which implies its previous present has consumed the wait.

use ash::vk;

use super::Context;
use crate::error::VkResultExt;
use crate::{Error, Result};

pub struct Swapchain {
    pub raw: vk::SwapchainKHR,
    pub format: vk::SurfaceFormatKHR,
    pub present_mode: vk::PresentModeKHR,
    pub extent: vk::Extent2D,
    pub images: Vec<vk::Image>,
    pub views: Vec<vk::ImageView>,
    /// Signalled by the submission that renders image i, waited on by its present.
    pub render_finished: Vec<vk::Semaphore>,
    /// Whether the images can be copied from (screenshots).
    pub transfer_src: bool,
}

/// Creates a swapchain for `surface`, replacing `old` (which the caller destroys afterwards).
/// Capabilities are queried right before creation; the extent is clamped to them.
#[allow(clippy::too_many_arguments)]
pub fn create_swapchain(
    ctx: &Context,
    surface_loader: &ash::khr::surface::Instance,
    swapchain_loader: &ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    wanted: vk::Extent2D,
    present_mode: vk::PresentModeKHR,
    old: vk::SwapchainKHR,
) -> Result<Swapchain> {
    let (capabilities, formats, modes) =
        query_surface(surface_loader, ctx.physical_device, surface)?;
    let format = choose_format(&formats)?;
    let composite_alpha = choose_composite_alpha(&capabilities)?;
    let mode = choose_present_mode(&modes, present_mode);
    let extent = choose_extent(&capabilities, wanted);
    let mut image_count = capabilities.min_image_count + 1;
    if capabilities.max_image_count > 0 {
        image_count = image_count.min(capabilities.max_image_count);
    }
    let usage = image_usage(&capabilities);
    let info = vk::SwapchainCreateInfoKHR::default()
        .surface(surface)
        .min_image_count(image_count)
        .image_format(format.format)
        .image_color_space(format.color_space)
        .image_extent(extent)
        .image_array_layers(1)
        .image_usage(usage)
        .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
        .pre_transform(capabilities.current_transform)
        .composite_alpha(composite_alpha)
        .present_mode(mode)
        .clipped(true)
        .old_swapchain(old);
    // SAFETY: valid create info; the old swapchain is retired, not destroyed, by this call.
    let raw = unsafe {
        swapchain_loader
            .create_swapchain(&info, None)
            .named("vkCreateSwapchainKHR")?
    };
    let mut swapchain = Swapchain {
        raw,
        format,
        present_mode: mode,
        extent,
        images: Vec::new(),
        views: Vec::new(),
        render_finished: Vec::new(),
        transfer_src: usage.contains(vk::ImageUsageFlags::TRANSFER_SRC),
    };
    if let Err(err) = swapchain.make_views_and_semaphores(ctx, swapchain_loader) {
        swapchain.destroy(ctx, swapchain_loader);
        return Err(err);
    }
    log::info!(
        "swapchain {}x{}, {:?}, {:?}, {} images",
        extent.width,
        extent.height,
        format.format,
        mode,
        swapchain.images.len()
    );
    Ok(swapchain)
}

/// The surface's capabilities, formats and present modes, as the swapchain is about to be made.
fn query_surface(
    surface_loader: &ash::khr::surface::Instance,
    pd: vk::PhysicalDevice,
    surface: vk::SurfaceKHR,
) -> Result<(
    vk::SurfaceCapabilitiesKHR,
    Vec<vk::SurfaceFormatKHR>,
    Vec<vk::PresentModeKHR>,
)> {
    // SAFETY: plain queries on a live surface.
    unsafe {
        Ok((
            surface_loader
                .get_physical_device_surface_capabilities(pd, surface)
                .named("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?,
            surface_loader
                .get_physical_device_surface_formats(pd, surface)
                .named("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
            surface_loader
                .get_physical_device_surface_present_modes(pd, surface)
                .named("vkGetPhysicalDeviceSurfacePresentModesKHR")?,
        ))
    }
}

/// The surface format to render into: a 4-byte UNORM one, or an error listing what is offered.
fn choose_format(formats: &[vk::SurfaceFormatKHR]) -> Result<vk::SurfaceFormatKHR> {
    // Colours are written as computed, like the seed's bgra8unorm canvas: a 4-byte UNORM format
    // (the screenshot path reads 4 bytes a pixel, in BGRA or RGBA order), in the usual colour
    // space where offered. Nothing else is taken silently: an sRGB or wider format would change
    // every colour the seed's scene defines.
    let unorm = |f: &vk::SurfaceFormatKHR| {
        matches!(
            f.format,
            vk::Format::B8G8R8A8_UNORM | vk::Format::R8G8B8A8_UNORM
        )
    };
    formats
        .iter()
        .copied()
        .find(|f| unorm(f) && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
        .or_else(|| formats.iter().copied().find(unorm))
        .ok_or_else(|| {
            Error::Unsupported(format!(
                "the window's surface offers no B8G8R8A8_UNORM or R8G8B8A8_UNORM format (it offers {:?})",
                formats.iter().map(|f| f.format).collect::<Vec<_>>()
            ))
        })
}

/// The first composite alpha mode the surface supports.
fn choose_composite_alpha(
    capabilities: &vk::SurfaceCapabilitiesKHR,
) -> Result<vk::CompositeAlphaFlagsKHR> {
    // The frame's alpha is 1 everywhere, so any way of compositing it shows the same; take the
    // first the surface supports.
    [
        vk::CompositeAlphaFlagsKHR::OPAQUE,
        vk::CompositeAlphaFlagsKHR::INHERIT,
        vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
        vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
    ]
    .into_iter()
    .find(|&mode| capabilities.supported_composite_alpha.contains(mode))
    .ok_or_else(|| Error::Unsupported("the surface supports no composite alpha mode".into()))
}

/// `wanted` where the surface offers it, else FIFO (which every surface has), with a log line.
fn choose_present_mode(
    modes: &[vk::PresentModeKHR],
    wanted: vk::PresentModeKHR,
) -> vk::PresentModeKHR {
    if modes.contains(&wanted) {
        wanted
    } else {
        log::info!("present mode {wanted:?} is not supported: falling back to FIFO");
        vk::PresentModeKHR::FIFO
    }
}

/// The surface's own extent where it has one, else `wanted` clamped to its limits.
fn choose_extent(capabilities: &vk::SurfaceCapabilitiesKHR, wanted: vk::Extent2D) -> vk::Extent2D {
    if capabilities.current_extent.width != u32::MAX {
        capabilities.current_extent
    } else {
        vk::Extent2D {
            width: wanted.width.clamp(
                capabilities.min_image_extent.width,
                capabilities.max_image_extent.width,
            ),
            height: wanted.height.clamp(
                capabilities.min_image_extent.height,
                capabilities.max_image_extent.height,
            ),
        }
    }
}

/// Colour attachment, plus transfer source where the surface allows it.
fn image_usage(capabilities: &vk::SurfaceCapabilitiesKHR) -> vk::ImageUsageFlags {
    let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
    if capabilities
        .supported_usage_flags
        .contains(vk::ImageUsageFlags::TRANSFER_SRC)
    {
        // Screenshots copy the frame out before the panel is drawn over it.
        usage |= vk::ImageUsageFlags::TRANSFER_SRC;
    }
    usage
}

impl Swapchain {
    /// Fetches the swapchain's images and makes a view and a render-finished semaphore for each;
    /// on failure the caller destroys what was made with `destroy`.
    fn make_views_and_semaphores(
        &mut self,
        ctx: &Context,
        swapchain_loader: &ash::khr::swapchain::Device,
    ) -> Result<()> {
        // SAFETY: a live swapchain.
        self.images = unsafe {
            swapchain_loader
                .get_swapchain_images(self.raw)
                .named("vkGetSwapchainImagesKHR")?
        };
        for &image in &self.images {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(self.format.format)
                .subresource_range(super::resources::subresource_range(
                    vk::ImageAspectFlags::COLOR,
                ));
            // SAFETY: a swapchain image of this format.
            self.views.push(unsafe {
                ctx.device
                    .create_image_view(&view_info, None)
                    .named("vkCreateImageView")?
            });
            // SAFETY: valid create info.
            self.render_finished.push(unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                    .named("vkCreateSemaphore")?
            });
        }
        Ok(())
    }

    /// Destroys views, semaphores and the swapchain; the caller has waited for the device.
    pub fn destroy(&mut self, ctx: &Context, loader: &ash::khr::swapchain::Device) {
        // SAFETY: the device is idle (the caller waited), so nothing uses these objects.
        unsafe {
            for view in self.views.drain(..) {
                ctx.device.destroy_image_view(view, None);
            }
            for semaphore in self.render_finished.drain(..) {
                ctx.device.destroy_semaphore(semaphore, None);
            }
            if self.raw != vk::SwapchainKHR::null() {
                loader.destroy_swapchain(self.raw, None);
                self.raw = vk::SwapchainKHR::null();
            }
        }
    }
}
