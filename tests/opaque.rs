//! Every frame the renderers write is opaque: alpha 255 at every pixel, in every stage, with
//! both reflection methods (the texture method's reflected objects write their blur factor into
//! alpha, which belongs in the reflection texture and never in the frame), sharp and rough, and
//! in the recursion, in both backends.

use crate::common::*;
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
    // The recursion: the hall of mirrors at depth 3, its mirrors blended over their views.
    let hall = planar_reflector::scene_file::load(&scene_path("facing-mirrors.toml")).unwrap();
    let frame =
        FrameState::new(&hall, Stage::Oblique, 1.2, SIZE.0 as f32 / SIZE.1 as f32).with_depth(3);
    let images = render_both(SIZE, RenderOptions::default(), &assets_of(&hall), &[frame]);
    for (backend, image) in ["Vulkan", "wgpu"].iter().zip(&images[0]) {
        let count = not_opaque(image);
        if count > 0 {
            failures.push(format!(
                "{backend} hall of mirrors at depth 3: {count} pixels not opaque"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
