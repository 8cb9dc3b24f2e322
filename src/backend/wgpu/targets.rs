//! What a frame draws into and reads back: the output texture (and the multisampled colour it is
//! resolved from), the depth-stencil texture, their read-back buffers, and the frame's timestamps.

use image::{GrayImage, RgbaImage};

use super::{wgpu_error, WgpuSettings, DEPTH_FORMAT, OUTPUT_FORMAT};
use crate::capture::PassTimes;
use crate::plan::{self, ReflectionMethod, Timestamp};
use crate::Result;

pub(super) struct Targets {
    /// The multisampled colour, where MSAA is on; the final pass resolves it into `output`.
    pub(super) multisampled: Option<wgpu::TextureView>,
    output: wgpu::Texture,
    pub(super) output_view: wgpu::TextureView,
    depth: wgpu::Texture,
    pub(super) depth_view: wgpu::TextureView,
    color_readback: wgpu::Buffer,
    /// Single-sample only: WebGPU cannot copy a multisampled texture.
    stencil_readback: Option<wgpu::Buffer>,
    width: u32,
    height: u32,
    /// The texture method's reflection target.
    pub(super) reflection: Option<ReflectionTargets>,
}

/// The texture method's reflection target: colour (multisampled where MSAA is on, resolved into
/// the texture's first level), depth-stencil, and the single-sample texture the ground samples,
/// with the full mip chain of a rough mirror's pyramid (`super::pyramid`).
pub(super) struct ReflectionTargets {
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

/// Bytes per row of a buffer copy, padded to WebGPU's 256-byte alignment.
fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

fn readback_buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

impl Targets {
    pub(super) fn new(device: &wgpu::Device, settings: &WgpuSettings) -> Targets {
        let frame_size = (settings.width, settings.height);
        let target = |label, format, samples, usage| {
            attachment(device, frame_size, (label, format, samples, usage))
        };
        let output = target(
            "output",
            OUTPUT_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let output_view = output.create_view(&Default::default());
        let multisampled = (settings.samples > 1).then(|| {
            target(
                "multisampled colour",
                OUTPUT_FORMAT,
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
        let rows = settings.height as u64;
        let color_readback = readback_buffer(
            device,
            "colour read-back",
            padded_row(settings.width * 4) as u64 * rows,
        );
        let stencil_readback = settings.stencil_readback.then(|| {
            readback_buffer(
                device,
                "stencil read-back",
                padded_row(settings.width) as u64 * rows,
            )
        });
        let reflection = (settings.render.method == ReflectionMethod::Texture).then(|| {
            let (width, height) = settings
                .render
                .reflection_extent(settings.width, settings.height);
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
                    OUTPUT_FORMAT,
                    1,
                    wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                ),
                mip_levels,
            );
            ReflectionTargets {
                multisampled: (settings.samples > 1).then(|| {
                    target(
                        "reflection multisampled colour",
                        OUTPUT_FORMAT,
                        settings.samples,
                        wgpu::TextureUsages::RENDER_ATTACHMENT,
                    )
                }),
                texture_view: texture.create_view(&Default::default()),
                levels: (0..mip_levels)
                    .map(|level| {
                        texture.create_view(&wgpu::TextureViewDescriptor {
                            base_mip_level: level,
                            mip_level_count: Some(1),
                            ..Default::default()
                        })
                    })
                    .collect(),
                depth_view: target(
                    "reflection depth-stencil",
                    DEPTH_FORMAT,
                    settings.samples,
                    wgpu::TextureUsages::RENDER_ATTACHMENT,
                ),
            }
        });
        Targets {
            multisampled,
            output,
            output_view,
            depth,
            depth_view,
            color_readback,
            stencil_readback,
            width: settings.width,
            height: settings.height,
            reflection,
        }
    }

    /// Copies the output (and the stencil, where it is read back) into the read-back buffers.
    pub(super) fn copy_out(&self, encoder: &mut wgpu::CommandEncoder) {
        let (w, h) = (self.width, self.height);
        let copy = |encoder: &mut wgpu::CommandEncoder, texture, aspect, buffer, row| {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(h),
                    },
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
        };
        copy(
            encoder,
            &self.output,
            wgpu::TextureAspect::All,
            &self.color_readback,
            padded_row(w * 4),
        );
        if let Some(stencil) = &self.stencil_readback {
            copy(
                encoder,
                &self.depth,
                wgpu::TextureAspect::StencilOnly,
                stencil,
                padded_row(w),
            );
        }
    }

    /// The colour and stencil copied by [`Targets::copy_out`]; waits for the frame.
    pub(super) fn read(&self, device: &wgpu::Device) -> Result<(RgbaImage, Option<GrayImage>)> {
        let (w, h) = (self.width, self.height);
        let color = read_rows(device, &self.color_readback, w * 4, h)?;
        let color = RgbaImage::from_raw(w, h, color).expect("colour read-back size");
        let stencil = match &self.stencil_readback {
            Some(buffer) => Some(
                GrayImage::from_raw(w, h, read_rows(device, buffer, w, h)?)
                    .expect("stencil read-back size"),
            ),
            None => None,
        };
        Ok((color, stencil))
    }
}

/// The frame's timestamps ([`plan::TIMESTAMPS`]), written where the plan places them.
pub(super) struct Timestamps {
    pub(super) queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
}

const TIMESTAMP_BYTES: u64 = 8 * plan::TIMESTAMPS as u64;
/// WebGPU resolves queries to offsets of this alignment.
const RESOLVE_ALIGNMENT: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

impl Timestamps {
    pub(super) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Timestamps {
        Timestamps {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("frame timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: plan::TIMESTAMPS,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: RESOLVE_ALIGNMENT * plan::TIMESTAMPS as u64,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: readback_buffer(device, "timestamp read-back", TIMESTAMP_BYTES),
            period_ns: queue.get_timestamp_period(),
        }
    }

    /// Resolves the queries the frame wrote (the others hold nothing to resolve), each run of
    /// consecutive ones at once.
    pub(super) fn resolve(&self, encoder: &mut wgpu::CommandEncoder, written: &[Timestamp]) {
        let mut indices: Vec<u32> = written.iter().map(|t| t.index).collect();
        indices.sort_unstable();
        for (run, chunk) in indices.chunk_by(|a, b| b == &(a + 1)).enumerate() {
            let (first, count) = (chunk[0], chunk.len() as u32);
            let at = RESOLVE_ALIGNMENT * run as u64;
            encoder.resolve_query_set(&self.queries, first..first + count, &self.resolve, at);
            let bytes = 8 * count as u64;
            encoder.copy_buffer_to_buffer(
                &self.resolve,
                at,
                &self.readback,
                8 * first as u64,
                bytes,
            );
        }
    }

    /// The frame's GPU milliseconds, and their split where every timestamp was written; waits
    /// for the frame.
    pub(super) fn read(
        &self,
        device: &wgpu::Device,
        written: &[Timestamp],
    ) -> Result<(f64, Option<PassTimes>)> {
        let bytes = read_rows(device, &self.readback, TIMESTAMP_BYTES as u32, 1)?;
        let ticks: [u64; plan::TIMESTAMPS as usize] = bytemuck::pod_read_unaligned(&bytes);
        let ms = |a: usize, b: usize| {
            ticks[b].wrapping_sub(ticks[a]) as f64 * self.period_ns as f64 * 1e-6
        };
        let split = (written.len() == plan::TIMESTAMPS as usize).then(|| PassTimes {
            reflection_ms: ms(0, 1),
            blur_ms: ms(1, 2),
            main_ms: ms(2, 3),
        });
        Ok((ms(0, 3), split))
    }
}

/// Maps `buffer`, copies out `height` rows of `row_bytes` (dropping the row padding), unmaps.
fn read_rows(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    row_bytes: u32,
    height: u32,
) -> Result<Vec<u8>> {
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        let _ = sender.send(result);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| wgpu_error("waiting for the frame", e))?;
    receiver
        .recv()
        .map_err(|e| wgpu_error("mapping the read-back buffer", e))?
        .map_err(|e| wgpu_error("mapping the read-back buffer", e))?;
    let padded = if height == 1 {
        row_bytes as usize
    } else {
        padded_row(row_bytes) as usize
    };
    let mut out = Vec::with_capacity(row_bytes as usize * height as usize);
    {
        let mapped = slice
            .get_mapped_range()
            .map_err(|e| wgpu_error("reading the read-back buffer", e))?;
        for row in 0..height as usize {
            out.extend_from_slice(&mapped[row * padded..row * padded + row_bytes as usize]);
        }
    }
    buffer.unmap();
    Ok(out)
}
