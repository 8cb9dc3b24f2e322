//! GPU timing with timestamp queries: a ring of four queries per frame in flight, marking the
//! start of the frame, the end of the reflection part (mask and reflected teapot, or the texture
//! method's reflection pass), the end of the rough mirror's pyramid (at the same point as the
//! second where there is none) and the end of the frame. Ticks are masked to the queue's `timestampValidBits` and scaled by
//! `timestampPeriod`.

use ash::vk;

use super::Context;
use crate::capture::PassTimes;
use crate::error::VkResultExt;
use crate::Result;

/// Timestamps a frame writes.
pub const MARKS: u32 = 4;

/// Where a frame writes its four timestamps.
#[derive(Clone, Copy, Debug)]
pub struct TimestampMarks {
    pub pool: vk::QueryPool,
    pub first: u32,
}

pub struct GpuTimer {
    pool: vk::QueryPool,
    slots: u32,
    valid_bits: u32,
    period_ns: f64,
}

impl GpuTimer {
    /// `None` where the graphics queue has no timestamps (GPU times are then shown as n/a).
    pub fn new(ctx: &Context, slots: usize) -> Result<Option<GpuTimer>> {
        // SAFETY: plain query.
        let families = unsafe {
            ctx.instance
                .get_physical_device_queue_family_properties(ctx.physical_device)
        };
        let valid_bits = families[ctx.queue_family as usize].timestamp_valid_bits;
        if valid_bits == 0 {
            log::info!("the graphics queue has no timestamps: GPU times are n/a");
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(MARKS * slots as u32);
        // SAFETY: valid create info; destroyed in `destroy`.
        let pool = unsafe {
            ctx.device
                .create_query_pool(&info, None)
                .named("vkCreateQueryPool")?
        };
        Ok(Some(GpuTimer {
            pool,
            slots: slots as u32,
            valid_bits,
            period_ns: ctx.properties.limits.timestamp_period as f64,
        }))
    }

    pub fn marks(&self, slot: usize) -> TimestampMarks {
        assert!((slot as u32) < self.slots);
        TimestampMarks {
            pool: self.pool,
            first: MARKS * slot as u32,
        }
    }

    /// The times of the frame last recorded in `slot`; call after its fence has signalled.
    pub fn read(&self, ctx: &Context, slot: usize) -> Result<PassTimes> {
        let mut ticks = [0u64; MARKS as usize];
        // SAFETY: the queries of `slot` were written by a submission that has completed.
        unsafe {
            ctx.device
                .get_query_pool_results(
                    self.pool,
                    self.marks(slot).first,
                    &mut ticks,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .named("vkGetQueryPoolResults")?
        };
        let mask = if self.valid_bits >= 64 {
            u64::MAX
        } else {
            (1u64 << self.valid_bits) - 1
        };
        let ms = |a: u64, b: u64| {
            ((b & mask).wrapping_sub(a & mask) & mask) as f64 * self.period_ns * 1e-6
        };
        Ok(PassTimes {
            reflection_ms: ms(ticks[0], ticks[1]),
            blur_ms: ms(ticks[1], ticks[2]),
            main_ms: ms(ticks[2], ticks[3]),
        })
    }

    pub fn destroy(&mut self, ctx: &Context) {
        // SAFETY: no pending submission uses the pool (the owner waited for its frames).
        unsafe { ctx.device.destroy_query_pool(self.pool, None) };
        self.pool = vk::QueryPool::null();
    }
}
