//! Fuzzing the loaders, bounded for CI: proptest mutates valid files (byte flips, insertions,
//! deletions, truncation) and feeds them to the mesh, texture and scene-file loaders, which must
//! answer Ok or a named error and never panic; what loads goes on through the GPU upload and one
//! frame with validation on. (Random bytes alone would almost never get past the first line of
//! a parser, so mutations of real files reach much deeper.)

mod common;

use std::path::{Path, PathBuf};

use proptest::prelude::*;

use common::*;
use planar_reflector::assets::{self, SceneAssets};
use planar_reflector::frame::FrameState;
use planar_reflector::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::scene::{Scene, Stage};
use planar_reflector::scene_file;

/// One edit of a byte string.
#[derive(Clone, Debug)]
enum Edit {
    /// A digit replaced by another digit: numbers that still parse, to other values.
    Digit(usize, u8),
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        3 => (any::<usize>(), 0u8..10).prop_map(|(i, d)| Edit::Digit(i, d)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Truncate),
    ];
    prop::collection::vec(edit, 1..8)
}

fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for edit in edits {
        let n = bytes.len().max(1);
        match *edit {
            Edit::Digit(i, d) => {
                // The first digit at or after i.
                let start = i % n;
                if let Some(k) = (start..bytes.len()).find(|&k| bytes[k].is_ascii_digit()) {
                    bytes[k] = b'0' + d;
                }
            }
            Edit::Flip(i, b) if !bytes.is_empty() => bytes[i % n] ^= b | 1,
            Edit::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), b),
            Edit::Delete(i) if !bytes.is_empty() => {
                bytes.remove(i % n);
            }
            // Keep most of the file: a truncation to nothing tests little.
            Edit::Truncate(i) => bytes.truncate(n - (i % n) / 4),
            _ => {}
        }
    }
    bytes
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A small valid OBJ: the seed's teapot at level 1 (one quad a patch), with its normals.
fn seed_obj() -> Vec<u8> {
    let mesh = planar_reflector::teapot::tessellate(1);
    planar_reflector::teapot::to_obj(&mesh, 1).into_bytes()
}

/// A small texture as PNG (CRC-checked: an edit mostly meets the decoder's checks) and as JPEG
/// (no checksums: edits reach the decoder's arithmetic).
fn seed_image(format: image::ImageFormat) -> Vec<u8> {
    let mut bytes = Vec::new();
    let texture =
        image::DynamicImage::ImageRgba8(image::imageops::thumbnail(&seed_texture(), 16, 16))
            .to_rgb8();
    texture
        .write_to(&mut std::io::Cursor::new(&mut bytes), format)
        .unwrap();
    bytes
}

/// How many fuzzed inputs reached the GPU.
static DRAWN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// One frame with `assets`, validation on; the assets passed the loaders.
fn draw(assets: &SceneAssets) {
    DRAWN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: 48,
            height: 32,
            samples: 1,
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, assets).expect("upload");
        r.render(&Scene::default(), Stage::Oblique, 0.5)
            .expect("a frame");
    });
}

proptest! {
    // 64 cases each in CI; FUZZ_CASES=N runs longer.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_meshes_load_or_are_refused(edits in edits()) {
        let path = scratch("mesh.obj");
        std::fs::write(&path, mutate(&seed_obj(), &edits)).unwrap();
        match assets::load_mesh(&path) {
            Ok(mesh) => {
                prop_assert!(!mesh.indices.is_empty());
                prop_assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.vertices.len()));
                prop_assert!(mesh.vertices.iter().all(|v| v.position.iter().all(|c| c.is_finite())));
                draw(&SceneAssets { meshes: vec![mesh], textures: vec![seed_texture()] });
            }
            Err(err) => prop_assert!(err.to_string().contains("mesh.obj"), "{err}"),
        }
    }

    #[test]
    fn mutated_textures_load_or_are_refused(edits in edits(), jpeg in any::<bool>()) {
        let (format, name) = if jpeg {
            (image::ImageFormat::Jpeg, "texture.jpg")
        } else {
            (image::ImageFormat::Png, "texture.png")
        };
        let path = scratch(name);
        std::fs::write(&path, mutate(&seed_image(format), &edits)).unwrap();
        match assets::load_texture(&path) {
            Ok(texture) => {
                prop_assert!(texture.width() > 0 && texture.height() > 0);
                draw(&SceneAssets { meshes: vec![seed_mesh()], textures: vec![texture] });
            }
            Err(err) => prop_assert!(err.to_string().contains(name), "{err}"),
        }
    }

    #[test]
    fn mutated_scene_files_parse_or_name_a_line(edits in edits()) {
        let seed = std::fs::read(assets::asset_dir().join("seed.toml")).unwrap();
        let bytes = mutate(&seed, &edits);
        let path = scratch("scene.toml");
        std::fs::write(&path, &bytes).unwrap();
        match scene_file::load(&path) {
            Ok(scene) => {
                // What parses is checked: the frame's matrices are finite (its meshes may still
                // be missing files, which their loader names).
                let frame = FrameState::new(&scene, Stage::Oblique, 0.5, 1.6);
                prop_assert!(frame.objects.iter().all(|o| o.world_from_model.iter().all(|v| v.is_finite())));
                prop_assert!(frame.real.clip_from_world.iter().all(|v| v.is_finite()));
            }
            Err(err) => prop_assert!(err.to_string().contains("scene.toml"), "{err}"),
        }
    }
}

/// The fuzzer is not vacuous: small edits of a valid mesh and texture mostly still load, and
/// those go through the upload and a frame. (Run on its own seed so its count is its own.)
#[test]
fn most_small_mutations_reach_the_gpu() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (obj, jpeg) = (seed_obj(), seed_image(image::ImageFormat::Jpeg));
    let (mut loaded, mut tried) = (0, 0);
    for _ in 0..16 {
        let edits = edits().new_tree(&mut runner).unwrap().current();
        let path = scratch("reach.obj");
        std::fs::write(&path, mutate(&obj, &edits[..1])).unwrap();
        if let Ok(mesh) = assets::load_mesh(&path) {
            draw(&SceneAssets {
                meshes: vec![mesh],
                textures: vec![seed_texture()],
            });
            loaded += 1;
        }
        let path = scratch("reach.jpg");
        std::fs::write(&path, mutate(&jpeg, &edits[..1])).unwrap();
        if let Ok(texture) = assets::load_texture(&path) {
            draw(&SceneAssets {
                meshes: vec![seed_mesh()],
                textures: vec![texture],
            });
            loaded += 1;
        }
        tried += 2;
    }
    println!("{loaded} of {tried} one-edit mutations loaded and were drawn");
    assert!(loaded * 4 >= tried, "only {loaded} of {tried} loaded");
}
