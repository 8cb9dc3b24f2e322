//! The renderer in a browser (the web build, `wasm32`): opening it on the browser's WebGPU,
//! for a page's canvas or for frames of its own, and a frame read back without waiting, since
//! nothing on a page may block for the GPU: the image comes to a callback from the browser's
//! event loop.

use super::validation::Validation;
use super::{check_stencil_readback, device, WgpuRenderer, WgpuSettings, WindowSurface};
use crate::assets::SceneAssets;
use crate::capture::{Capture, PassTimes};
use crate::frame::FrameState;
use crate::Result;

impl WgpuRenderer {
    /// A renderer that draws into a surface of `canvas`, with timestamps for
    /// `frames_in_flight` frame slots where the adapter has them.
    pub async fn for_canvas(
        settings: WgpuSettings,
        assets: &SceneAssets,
        (canvas, frames_in_flight): (wgpu::SurfaceTarget<'static>, usize),
    ) -> Result<(WgpuRenderer, WindowSurface)> {
        let (renderer, surface) =
            Self::in_page(settings, assets, Some(canvas), frames_in_flight).await?;
        Ok((renderer, surface.expect("asked for")))
    }

    /// A renderer whose frames end in its own texture, read back by
    /// [`WgpuRenderer::render_frame_then`].
    pub async fn offscreen_in_browser(
        settings: WgpuSettings,
        assets: &SceneAssets,
    ) -> Result<WgpuRenderer> {
        let (renderer, _) = Self::in_page(settings, assets, None, 1).await?;
        Ok(renderer)
    }

    async fn in_page(
        settings: WgpuSettings,
        assets: &SceneAssets,
        canvas: Option<wgpu::SurfaceTarget<'static>>,
        slots: usize,
    ) -> Result<(WgpuRenderer, Option<WindowSurface>)> {
        check_stencil_readback(&settings)?;
        let validation = Validation::new();
        let opened = device::open_in_browser(&validation.messages, canvas).await?;
        let _scope = validation.enter();
        Self::on_device(opened, validation, (settings, slots), assets, &[])
    }

    /// Plans and renders `frame` into the renderer's own texture and calls `done` with what a
    /// native [`WgpuRenderer::render_frame`] returns (the image, the CPU times, the GPU time
    /// where the adapter has timestamps) once the frame has finished and been read back. A
    /// frame the plan refuses is refused here.
    pub fn render_frame_then(
        &mut self,
        frame: &FrameState,
        done: impl FnOnce(Result<Capture>) + 'static,
    ) -> Result<()> {
        let _scope = self.validation.enter();
        self.check_lost()?;
        let submitted = self.submit_frame(frame)?;
        let reader = self.timestamps.first().map(|t| t.reader());
        self.targets.read_color_then(move |image| {
            let timed = move |times: Result<Option<(f64, Option<PassTimes>)>>| {
                done(image.and_then(|color| Ok(submitted.capture(color, None, times?))));
            };
            match reader {
                Some(reader) => reader.read_then(move |times| timed(times.map(Some))),
                None => timed(Ok(None)),
            }
        })
    }
}
