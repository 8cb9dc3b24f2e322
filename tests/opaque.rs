//! Every frame the renderers write is opaque: alpha 255 at every pixel, in every stage, with
//! both reflection methods (the texture method's reflected objects write their blur factor into
//! alpha, which belongs in the reflection texture and never in the frame), sharp and rough, in
//! both backends.

mod common;

use common::*;
use planar_reflector::frame::FrameState;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Scene, Stage};

const SIZE: (u32, u32) = (160, 100);

fn not_opaque(image: &image::RgbaImage) -> usize {
    image.pixels().filter(|p| p[3] != 255).count()
}

#[test]
fn every_stage_and_method_writes_an_opaque_frame() {
    let mut failures = Vec::new();
    for (method, roughness) in [
        (ReflectionMethod::Stencil, 0.0),
        (ReflectionMethod::Texture, 0.0),
        (ReflectionMethod::Texture, 0.5),
    ] {
        let mut scene = Scene::default();
        scene.reflector.roughness = roughness;
        let render = RenderOptions {
            method,
            ..RenderOptions::default()
        };
        let frames: Vec<FrameState> = Stage::ALL
            .iter()
            .map(|&stage| FrameState::new(&scene, stage, 0.6, SIZE.0 as f32 / SIZE.1 as f32))
            .collect();
        let images = render_both(SIZE, render, &assets_of(&scene), &frames);
        for (stage, pair) in Stage::ALL.iter().zip(&images) {
            for (backend, image) in ["Vulkan", "wgpu"].iter().zip(pair) {
                let count = not_opaque(image);
                if count > 0 {
                    failures.push(format!(
                        "{backend} stage {} {method:?} R {roughness}: {count} pixels not opaque",
                        stage.number()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
