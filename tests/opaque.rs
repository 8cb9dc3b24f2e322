//! Every frame the renderers write is opaque: alpha 255 at every pixel, in every stage, with
//! both reflection methods (the texture method's reflected objects write their blur factor into
//! alpha, which belongs in the reflection texture and never in the frame), sharp and rough, and
//! in the recursion by either method, in both backends, and in the PNG files `render` writes.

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
    // The recursion: the hall of mirrors at depth 3, its mirrors blended over their views, by
    // the stencil method, and by the texture method sharp and rough (reflection textures drawn
    // into each other, their blur factors in their own alpha).
    for (method, roughness) in [
        (ReflectionMethod::Stencil, 0.0),
        (ReflectionMethod::Texture, 0.0),
        (ReflectionMethod::Texture, 0.5),
    ] {
        let mut hall =
            planar_reflector::scene_file::load(&scene_path("facing-mirrors.toml")).unwrap();
        for m in 0..hall.mirror_count() {
            hall.mirror_mut(m).roughness = roughness;
        }
        let frame = FrameState::new(&hall, Stage::Oblique, 1.2, SIZE.0 as f32 / SIZE.1 as f32)
            .with_depth(3);
        let render = RenderOptions {
            method,
            ..RenderOptions::default()
        };
        let images = render_both(SIZE, render, &assets_of(&hall), &[frame]);
        for (backend, image) in ["Vulkan", "wgpu"].iter().zip(&images[0]) {
            let count = not_opaque(image);
            if count > 0 {
                failures.push(format!(
                    "{backend} hall of mirrors at depth 3, {method:?} R {roughness}: {count} \
                     pixels not opaque"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The PNG files `reflector render` writes are opaque too: stage 2 by the texture method (the
/// frame the issue found 9 227 pixels of not opaque in) and the rough hall of mirrors at depth 3
/// by the texture method. A file without an alpha channel reads as opaque.
#[test]
fn the_pngs_render_writes_are_opaque() {
    let hall = scene_path("facing-mirrors.toml");
    let cases: [(&str, &[&str]); 2] = [
        (
            "stage-2-texture.png",
            &["--stage", "2", "--method", "texture"],
        ),
        (
            "hall-texture.png",
            &[
                "--scene",
                hall.to_str().unwrap(),
                "--depth",
                "3",
                "--method",
                "texture",
                "--roughness",
                "0.5",
            ],
        ),
    ];
    for (name, flags) in cases {
        let out = scratch_path("opaque", name);
        let out_text = out.to_str().unwrap();
        let mut args = vec![
            "render",
            "--size",
            "160x100",
            "--validation",
            "--out",
            out_text,
        ];
        args.extend_from_slice(flags);
        let output = run_reflector(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.success(), "{flags:?}: {stderr}");
        let image = image::open(&out).unwrap().to_rgba8();
        assert_eq!(image.dimensions(), SIZE, "{name}");
        assert_eq!(not_opaque(&image), 0, "{name}: pixels not opaque");
    }
}
