//! The options of the speed-against-error sweep (`reflector bench`): frames, the reference's
//! sampling, sizes and device. The sweep and each of its rows read them.

use crate::reference::ReferenceOptions;

#[derive(Clone, Debug)]
pub struct SweepOptions {
    pub quick: bool,
    /// Timed frames per setting, after `warmup` untimed ones.
    pub frames: usize,
    pub warmup: usize,
    /// The frame whose error is measured (and where the timed animation starts).
    pub time: f32,
    pub reference: ReferenceOptions,
    pub reference_level: u32,
    /// One frame size for every setting in place of the sweep's sizes.
    pub size: Option<(u32, u32)>,
    pub gpu: Option<String>,
    pub validation: bool,
}

impl SweepOptions {
    pub fn full() -> SweepOptions {
        SweepOptions {
            quick: false,
            frames: 100,
            warmup: 10,
            time: 0.5,
            reference: ReferenceOptions::default(),
            reference_level: crate::reference::DEFAULT_LEVEL,
            size: None,
            gpu: None,
            validation: false,
        }
    }

    /// A few settings at a small size: a check that the sweep works, in well under a minute.
    pub fn quick() -> SweepOptions {
        SweepOptions {
            quick: true,
            frames: 20,
            warmup: 3,
            reference: ReferenceOptions {
                spp: 16,
                ..ReferenceOptions::default()
            },
            ..SweepOptions::full()
        }
    }
}
