//! Scene files picked on the page (`#scene-file`, set through the DevTools protocol as a user's
//! pick is): a shipped scene picked alone draws what its URL parameter draws, to the bit; a scene
//! of one's own brings its mesh and texture and draws what the native backends draw from the
//! same file; a scene naming a file that was not picked is refused in one line, in the console.

use std::path::{Path, PathBuf};
use std::time::Duration;

use planar_reflector::frame::FrameState;
use planar_reflector::scene::Stage;

use super::{assert_agrees, capture_url, captured, native_frames, Browser, H, W};

const TIME: f32 = 0.5;

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/scenes/{name}"))
}

/// The seed's page, then `files` picked on it: the picked scene's capture.
fn picked(browser: &mut Browser, files: &[&Path]) -> image::RgbaImage {
    let session = browser.open(&capture_url(&format!("t={TIME}")));
    captured(browser, &session);
    browser.pick_files(&session, "scene-file", files);
    captured(browser, &session)
}

#[test]
fn a_picked_scene_file_draws_what_its_url_parameter_draws() {
    let mut browser = Browser::launch();
    let session = browser.open(&capture_url(&format!("scene=mixed&t={TIME}")));
    let by_name = captured(&mut browser, &session);
    // mixed.toml names cube.obj, which the page carries.
    let by_pick = picked(&mut browser, &[&shipped("mixed.toml")]);
    let differing = by_name
        .pixels()
        .zip(by_pick.pixels())
        .filter(|(a, b)| a != b);
    assert_eq!(
        differing.count(),
        0,
        "the picked mixed.toml against ?scene=mixed"
    );
    let errors = browser.errors();
    assert!(errors.is_empty(), "the browser's console: {errors:#?}");
}

/// A scene of one's own: a mesh and a ground texture the page does not carry, beside it.
fn own_scene(folder: &Path) -> PathBuf {
    std::fs::create_dir_all(folder).unwrap();
    std::fs::copy(shipped("cube.obj"), folder.join("own-box.obj")).unwrap();
    let checks = image::RgbImage::from_fn(64, 64, |x, y| match (x / 8 + y / 8) % 2 {
        0 => image::Rgb([200, 60, 40]),
        _ => image::Rgb([240, 230, 200]),
    });
    checks.save(folder.join("own-ground.png")).unwrap();
    let scene = folder.join("own.toml");
    let text = r#"
[meshes]
box = { path = "own-box.obj", fit = true }

[reflector]
texture = "own-ground.png"

[[object]]
mesh = "box"
position = [0.0, 0.0, -3.0]
scale = 0.08
rotation_degrees = [20.0, 45.0, 10.0]
jump = { base_y = -1.6, amplitude = 1.2 }
"#;
    std::fs::write(&scene, text).unwrap();
    scene
}

#[test]
fn a_scene_of_ones_own_brings_its_files_and_draws_as_natively() {
    let folder = std::env::temp_dir().join(format!("web-own-scene-{}", std::process::id()));
    let scene_path = own_scene(&folder);
    let mut browser = Browser::launch();
    let files = [
        scene_path.as_path(),
        &folder.join("own-box.obj"),
        &folder.join("own-ground.png"),
    ];
    let page = picked(&mut browser, &files);
    let scene = planar_reflector::scene_file::load(&scene_path).unwrap();
    let frame = FrameState::new(&scene, Stage::Oblique, TIME, W as f32 / H as f32);
    let [wgpu, vulkan] = native_frames(&scene, &[frame]).remove(0);
    assert_agrees(&wgpu, &page, "the picked own.toml against wgpu");
    assert_agrees(&vulkan, &page, "the picked own.toml against Vulkan");
    // Picked with its texture but without its mesh, the scene is refused by the file it lacks.
    let session = browser.open(&capture_url(&format!("t={TIME}")));
    captured(&mut browser, &session);
    browser.pick_files(&session, "scene-file", &[&scene_path, &files[2]]);
    let status = "document.getElementById('status').textContent.includes('own-box') ? \
                  document.getElementById('status').textContent : ''";
    let line = browser.wait_for(&session, status, Duration::from_secs(30));
    let line = line.unwrap_or_else(|| {
        let status = browser.evaluate(&session, "document.getElementById('status').textContent");
        panic!("no line naming the missing mesh; the page's status: {status}")
    });
    println!("picked without its mesh: {line}");
    assert!(line.contains("own-box.obj"), "{line}");
    browser.evaluate(&session, "1");
    let errors = browser.errors();
    std::fs::remove_dir_all(&folder).unwrap();
    assert!(
        errors.len() == 1 && errors[0].contains("own-box.obj"),
        "the console holds the refusal alone: {errors:#?}"
    );
}
