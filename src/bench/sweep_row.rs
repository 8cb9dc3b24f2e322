//! One row of the speed-against-error sweep: a setting's spec of the scene, measured against
//! the reference of its size and roughness, each reference traced once.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

use super::measure;
use super::setting::{Hundredths, Setting};
use super::sweep_options::SweepOptions;
use crate::backend::vulkan::vk::Context;
use crate::frame_spec::FrameSpec;
use crate::reference::{ReferenceImage, ReferenceOptions, ReferenceScene};
use crate::Result;

/// The reference images of a sweep, traced once per size and roughness (the reference traces
/// the rough mirror's lobe), with the seconds each sharp one took.
pub struct References {
    pub(super) scene: ReferenceScene,
    images: BTreeMap<((u32, u32), u32), ReferenceImage>,
    /// Per resolution, the seconds the sharp reference took to trace.
    pub seconds: Vec<((u32, u32), f64)>,
}

impl References {
    pub fn new(base: &FrameSpec, level: u32) -> Result<References> {
        Ok(References {
            scene: ReferenceScene::new(&base.scene, &base.assets, level)?,
            images: BTreeMap::new(),
            seconds: Vec::new(),
        })
    }

    /// The reference of `spec`'s frame at `time` for `setting`'s size and roughness.
    fn get(
        &mut self,
        setting: &Setting,
        spec: &FrameSpec,
        time: f32,
        options: &ReferenceOptions,
    ) -> Result<&ReferenceImage> {
        let size = (setting.width, setting.height);
        let key = (size, setting.roughness.0);
        if let std::collections::btree_map::Entry::Vacant(slot) = self.images.entry(key) {
            let started = Instant::now();
            let frame = spec.traced_frame(time, size);
            slot.insert(self.scene.render(&frame, size.0, size.1, options)?);
            if setting.roughness == Hundredths::ZERO {
                self.seconds.push((size, started.elapsed().as_secs_f64()));
            }
        }
        Ok(&self.images[&key])
    }
}

/// One row of the sweep: `setting`'s spec of `base` (`Setting::spec`, the frame `render` draws
/// with `Setting::render_flags`), timed and measured against its reference.
pub fn measure_row(
    ctx: &Arc<Context>,
    validation: bool,
    options: &SweepOptions,
    base: &FrameSpec,
    setting: &Setting,
    references: &mut References,
) -> Result<measure::Measured> {
    let spec = setting.spec(base);
    let reference = references.get(setting, &spec, options.time, &options.reference)?;
    let frames = measure::Frames {
        time: options.time,
        warmup: options.warmup,
        timed: options.frames,
    };
    measure::measure_setting(ctx, validation, setting, &spec, reference, frames)
}
