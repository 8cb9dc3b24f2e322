//! What a frame draws into and reads back: the multisampled colour the output is resolved
//! from, the depth-stencil texture, the texture method's reflection target, and for an
//! offscreen renderer its own output texture with the read-back buffers.

use image::{GrayImage, RgbaImage};

#[cfg(target_arch = "wasm32")]
use super::readback::unpadded_rows;
use super::readback::{copy_to_buffer, padded_row, read_rows, readback_buffer};
use super::{wgpu_error, Output, WgpuSettings, DEPTH_FORMAT};
use crate::Result;

pub(super) struct Targets {
    /// The multisampled colour, where MSAA is on; the final pass resolves it into the output.
    pub(super) multisampled: Option<wgpu::TextureView>,
    depth: wgpu::Texture,
    pub(super) depth_view: wgpu::TextureView,
    /// The output texture and its read-back, for [`Output::Readback`].
    pub(super) readback: Option<Readback>,
    width: u32,
    height: u32,
}

/// An offscreen renderer's output texture and the buffers its frame is copied into.
pub(super) struct Readback {
    output: wgpu::Texture,
    pub(super) output_view: wgpu::TextureView,
    color: wgpu::Buffer,
    /// Single-sample only: WebGPU cannot copy a multisampled texture.
    stencil: Option<wgpu::Buffer>,
}

/// A texture method's reflection target: colour (multisampled where MSAA is on, resolved into
/// the texture's first level, its samples read by a rough reflection's blur resolve),
/// depth-stencil, and the single-sample texture the ground samples,
/// with the full mip chain of a rough mirror's pyramid (`super::pyramid`) and its passes.
pub(super) struct ReflectionTargets {
    pub(super) size: (u32, u32),
    /// The pyramid's bind groups for these levels (`super::pyramid::Pyramid::groups`).
    pub(super) pyramid_groups: Vec<wgpu::BindGroup>,
    /// The blur resolve's, naming `multisampled`, where there is one.
    pub(super) blur_resolve_group: Option<wgpu::BindGroup>,
    pub(super) multisampled: Option<wgpu::TextureView>,
    /// Every level, for the ground.
    pub(super) texture_view: wgpu::TextureView,
    /// One view per level: the first is drawn by the reflection pass, the rest by the pyramid.
    pub(super) levels: Vec<wgpu::TextureView>,
    pub(super) depth_view: wgpu::TextureView,
}

/// A single-level 2D texture of `size` to draw into (or sample, as `usage` says).
fn attachment(
    device: &wgpu::Device,
    size: (u32, u32),
    target: (&str, wgpu::TextureFormat, u32, wgpu::TextureUsages),
) -> wgpu::Texture {
    texture(device, size, target, 1)
}

/// A 2D texture of `size` and `mip_level_count` levels.
fn texture(
    device: &wgpu::Device,
    (width, height): (u32, u32),
    (label, format, samples, usage): (&str, wgpu::TextureFormat, u32, wgpu::TextureUsages),
    mip_level_count: u32,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl Targets {
    /// The targets of frames of `settings` whose output is `output`.
    pub(super) fn new(device: &wgpu::Device, settings: &WgpuSettings, output: Output) -> Targets {
        let frame_size = (settings.width, settings.height);
        let format = output.format();
        let target = |label, format, samples, usage| {
            attachment(device, frame_size, (label, format, samples, usage))
        };
        let multisampled = (settings.samples > 1).then(|| {
            target(
                "multisampled colour",
                format,
                settings.samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let mut depth_usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if settings.stencil_readback {
            depth_usage |= wgpu::TextureUsages::COPY_SRC;
        }
        let depth = target("depth-stencil", DEPTH_FORMAT, settings.samples, depth_usage);
        let depth_view = depth.create_view(&Default::default());
        let readback = (output == Output::Readback).then(|| Readback::new(device, settings));
        Targets {
            multisampled,
            depth,
            depth_view,
            readback,
            width: settings.width,
            height: settings.height,
        }
    }

    /// The view the final pass writes: the output texture's (offscreen), or `external` (a
    /// window's surface texture).
    pub(super) fn output_view<'a>(
        &'a self,
        external: Option<&'a wgpu::TextureView>,
    ) -> Result<&'a wgpu::TextureView> {
        match (&self.readback, external) {
            (_, Some(view)) => Ok(view),
            (Some(readback), None) => Ok(&readback.output_view),
            (None, None) => Err(wgpu_error(
                "recording a frame",
                "a renderer for a window's surface needs the surface texture's view",
            )),
        }
    }

    /// Copies the output (and the stencil, where it is read back) into the read-back buffers.
    pub(super) fn copy_out(&self, encoder: &mut wgpu::CommandEncoder) -> Result<()> {
        let readback = self.readback()?;
        let size = (self.width, self.height);
        let color = (&readback.output, wgpu::TextureAspect::All);
        copy_to_buffer(encoder, color, &readback.color, size, 4);
        if let Some(stencil) = &readback.stencil {
            let aspect = (&self.depth, wgpu::TextureAspect::StencilOnly);
            copy_to_buffer(encoder, aspect, stencil, size, 1);
        }
        Ok(())
    }

    /// Calls `done` with the colour [`Targets::copy_out`] copied, once the frame has finished,
    /// without waiting for it (a page's frames: from the browser's event loop).
    #[cfg(target_arch = "wasm32")]
    pub(super) fn read_color_then(
        &self,
        done: impl FnOnce(Result<RgbaImage>) + 'static,
    ) -> Result<()> {
        let buffer = self.readback()?.color.clone();
        let (w, h) = (self.width, self.height);
        let mapped = buffer.clone();
        buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                let image = result
                    .map_err(|e| wgpu_error("mapping the read-back buffer", e))
                    .and_then(|()| unpadded_rows(&mapped, (w * 4, h)))
                    .map(|bytes| RgbaImage::from_raw(w, h, bytes).expect("colour read-back size"));
                done(image);
            });
        Ok(())
    }

    fn readback(&self) -> Result<&Readback> {
        self.readback.as_ref().ok_or_else(|| {
            wgpu_error(
                "reading a frame back",
                "a window's renderer has no output texture",
            )
        })
    }

    /// The colour and stencil copied by [`Targets::copy_out`]; waits for the frame.
    pub(super) fn read(&self, device: &wgpu::Device) -> Result<(RgbaImage, Option<GrayImage>)> {
        let readback = self.readback()?;
        let (w, h) = (self.width, self.height);
        let color = read_rows(device, &readback.color, (w * 4, h), None)?;
        let color = RgbaImage::from_raw(w, h, color).expect("colour read-back size");
        let stencil = match &readback.stencil {
            Some(buffer) => Some(
                GrayImage::from_raw(w, h, read_rows(device, buffer, (w, h), None)?)
                    .expect("stencil read-back size"),
            ),
            None => None,
        };
        Ok((color, stencil))
    }
}

impl Readback {
    fn new(device: &wgpu::Device, settings: &WgpuSettings) -> Readback {
        let (width, height) = (settings.width, settings.height);
        let output = attachment(
            device,
            (width, height),
            (
                "output",
                Output::Readback.format(),
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            ),
        );
        let rows = height as u64;
        Readback {
            output_view: output.create_view(&Default::default()),
            output,
            color: readback_buffer(
                device,
                "colour read-back",
                padded_row(width * 4) as u64 * rows,
            ),
            stencil: settings.stencil_readback.then(|| {
                readback_buffer(device, "stencil read-back", padded_row(width) as u64 * rows)
            }),
        }
    }
}

impl ReflectionTargets {
    /// A reflection target of `size` for frames of `format` at `samples`, its levels bound for
    /// `pyramid`.
    pub(super) fn new(
        device: &wgpu::Device,
        (width, height): (u32, u32),
        (format, samples): (wgpu::TextureFormat, u32),
        pyramid: &super::pyramid::Pyramid,
    ) -> ReflectionTargets {
        let target = |label, format, samples, usage| {
            attachment(device, (width, height), (label, format, samples, usage))
                .create_view(&Default::default())
        };
        let mip_levels = crate::gloss::pyramid_levels(width, height);
        let texture = texture(
            device,
            (width, height),
            (
                "reflection texture",
                format,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            ),
            mip_levels,
        );
        let levels: Vec<wgpu::TextureView> = (0..mip_levels)
            .map(|level| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    base_mip_level: level,
                    mip_level_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        // Sampled by the blur resolve.
        let multisampled = (samples > 1).then(|| {
            target(
                "reflection multisampled colour",
                format,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            )
        });
        ReflectionTargets {
            size: (width, height),
            pyramid_groups: pyramid.groups(device, &levels),
            blur_resolve_group: multisampled
                .as_ref()
                .map(|samples| pyramid.blur_resolve_group(device, samples)),
            multisampled,
            texture_view: texture.create_view(&Default::default()),
            levels,
            depth_view: target(
                "reflection depth-stencil",
                DEPTH_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            ),
        }
    }
}
