//! Stands in for `wgpu.rs` in a build without the `wgpu` feature: the wgpu commands refuse in
//! one line that says how to build them.

use anyhow::Result;

use planar_reflector::capture::Capture;
use planar_reflector::frame::FrameState;
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::scene::ClipMethod;
use planar_reflector::Error;

use super::args::{CompareArgs, RenderArgs};

pub(crate) fn render(
    _: &RenderArgs,
    _: &FrameSpec,
    _: &FrameState,
    _: bool,
) -> Result<(Capture, Option<ClipMethod>)> {
    Err(Error::WithoutWgpu.into())
}

pub(crate) fn compare(_: &CompareArgs, _: FrameSpec) -> Result<()> {
    Err(Error::WithoutWgpu.into())
}
