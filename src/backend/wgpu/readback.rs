//! Reading textures and query results back: buffer copies padded to WebGPU's row alignment,
//! mapped and unpadded once the frame that wrote them has finished.

use image::RgbaImage;

use super::wgpu_error;
use crate::Result;

/// Bytes per row of a buffer copy, padded to WebGPU's 256-byte alignment.
pub(super) fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

pub(super) fn readback_buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

/// Copies level 0 of `texture` (its `aspect`, `size` texels of `texel_bytes` each) into
/// `buffer`, rows padded.
pub(super) fn copy_to_buffer(
    encoder: &mut wgpu::CommandEncoder,
    (texture, aspect): (&wgpu::Texture, wgpu::TextureAspect),
    buffer: &wgpu::Buffer,
    (width, height): (u32, u32),
    texel_bytes: u32,
) {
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
                bytes_per_row: Some(padded_row(width * texel_bytes)),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
}

/// Maps `buffer` once `submission` (the last one, where `None`) has finished, copies out
/// `height` rows of `row_bytes` (dropping the row padding), unmaps.
pub(super) fn read_rows(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    (row_bytes, height): (u32, u32),
    submission: Option<wgpu::SubmissionIndex>,
) -> Result<Vec<u8>> {
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        let _ = sender.send(result);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: submission,
            timeout: None,
        })
        .map_err(|e| wgpu_error("waiting for the frame", e))?;
    receiver
        .recv()
        .map_err(|e| wgpu_error("mapping the read-back buffer", e))?
        .map_err(|e| wgpu_error("mapping the read-back buffer", e))?;
    unpadded_rows(buffer, (row_bytes, height))
}

/// `height` rows of `row_bytes` of the mapped `buffer`, its row padding dropped; unmaps it.
pub(super) fn unpadded_rows(
    buffer: &wgpu::Buffer,
    (row_bytes, height): (u32, u32),
) -> Result<Vec<u8>> {
    let slice = buffer.slice(..);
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

/// A colour texture's copy for the CPU (a window's screenshot): the buffer of one size and
/// format, recorded into a frame and read as RGBA once it has finished.
pub struct ImageReadback {
    buffer: wgpu::Buffer,
    size: (u32, u32),
    bgra: bool,
}

impl ImageReadback {
    /// For textures of `size` in `format`, one of the 4-byte UNORM formats a surface offers.
    pub fn new(
        device: &wgpu::Device,
        size: (u32, u32),
        format: wgpu::TextureFormat,
    ) -> Result<ImageReadback> {
        let bgra = match format {
            wgpu::TextureFormat::Bgra8Unorm => true,
            wgpu::TextureFormat::Rgba8Unorm => false,
            other => {
                return Err(wgpu_error(
                    "reading back",
                    format!("{other:?} is neither Bgra8Unorm nor Rgba8Unorm"),
                ))
            }
        };
        let bytes = padded_row(size.0 * 4) as u64 * size.1 as u64;
        Ok(ImageReadback {
            buffer: readback_buffer(device, "screenshot", bytes),
            size,
            bgra,
        })
    }

    /// Copies `texture` (of this size and format, with `COPY_SRC` usage) into the buffer.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        let whole = (texture, wgpu::TextureAspect::All);
        copy_to_buffer(encoder, whole, &self.buffer, self.size, 4);
    }

    /// The copied image, once `submission` (which recorded it) has finished.
    pub fn read(
        &self,
        device: &wgpu::Device,
        submission: wgpu::SubmissionIndex,
    ) -> Result<RgbaImage> {
        let (w, h) = self.size;
        let bytes = read_rows(device, &self.buffer, (w * 4, h), Some(submission))?;
        Ok(self.image(bytes))
    }

    /// The read-back `bytes` as RGBA.
    fn image(&self, mut bytes: Vec<u8>) -> RgbaImage {
        if self.bgra {
            for texel in bytes.chunks_exact_mut(4) {
                texel.swap(0, 2);
            }
        }
        let (w, h) = self.size;
        RgbaImage::from_raw(w, h, bytes).expect("screenshot read-back size")
    }
}
