//! A frame's timestamps on wgpu ([`plan::TIMESTAMPS`] queries written where the plan's passes
//! begin and end), resolved into a buffer of their own per frame slot, so that a window reads a
//! frame's times once that frame alone has finished.

use super::readback::{read_rows, readback_buffer};
use crate::capture::PassTimes;
use crate::plan::{self, Timestamp};
use crate::Result;

pub(super) struct Timestamps {
    pub(super) queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// The timestamps the last frame recorded here wrote.
    written: Vec<Timestamp>,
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
            written: Vec::new(),
            period_ns: queue.get_timestamp_period(),
        }
    }

    /// Resolves the queries the frame wrote (the others hold nothing to resolve), each run of
    /// consecutive ones at once.
    pub(super) fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder, written: &[Timestamp]) {
        self.written = written.to_vec();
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

    /// The last resolved frame's GPU milliseconds, and their split where every timestamp was
    /// written; waits for `submission` (the last one, where `None`).
    pub(super) fn read(
        &self,
        device: &wgpu::Device,
        submission: Option<wgpu::SubmissionIndex>,
    ) -> Result<(f64, Option<PassTimes>)> {
        let bytes = read_rows(device, &self.readback, ROW, submission)?;
        Ok(self.times(&bytes))
    }

    /// What reads the last resolved frame's times without waiting (a page may not block for
    /// the GPU): [`TimesReader::read_then`].
    #[cfg(target_arch = "wasm32")]
    pub(super) fn reader(&self) -> TimesReader {
        TimesReader {
            buffer: self.readback.clone(),
            period_ns: self.period_ns,
            complete: self.complete(),
        }
    }

    /// Whether the last frame wrote every timestamp (then its times split by pass).
    fn complete(&self) -> bool {
        self.written.len() == plan::TIMESTAMPS as usize
    }

    fn times(&self, bytes: &[u8]) -> (f64, Option<PassTimes>) {
        times_of(bytes, self.period_ns, self.complete())
    }
}

/// A frame's resolved timestamps, to be read once the frame has finished.
#[cfg(target_arch = "wasm32")]
pub(super) struct TimesReader {
    buffer: wgpu::Buffer,
    period_ns: f32,
    complete: bool,
}

#[cfg(target_arch = "wasm32")]
impl TimesReader {
    /// Maps the buffer and gives `done` the frame's times once the frame has finished.
    pub(super) fn read_then(self, done: impl FnOnce(Result<(f64, Option<PassTimes>)>) + 'static) {
        let TimesReader {
            buffer,
            period_ns,
            complete,
        } = self;
        let mapped = buffer.clone();
        buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                let times = result
                    .map_err(|e| super::wgpu_error("mapping the timestamps", e))
                    .and_then(|()| super::readback::unpadded_rows(&mapped, ROW))
                    .map(|bytes| times_of(&bytes, period_ns, complete));
                done(times);
            });
    }
}

/// The resolved timestamps as one row.
const ROW: (u32, u32) = (TIMESTAMP_BYTES as u32, 1);

/// The frame's GPU milliseconds from its resolved ticks, split by pass where `complete`.
fn times_of(bytes: &[u8], period_ns: f32, complete: bool) -> (f64, Option<PassTimes>) {
    let ticks: [u64; plan::TIMESTAMPS as usize] = bytemuck::pod_read_unaligned(bytes);
    let ms = |a: usize, b: usize| ticks[b].wrapping_sub(ticks[a]) as f64 * period_ns as f64 * 1e-6;
    let split = complete.then(|| PassTimes {
        reflection_ms: ms(0, 1),
        blur_ms: ms(1, 2),
        main_ms: ms(2, 3),
    });
    (ms(0, 3), split)
}
