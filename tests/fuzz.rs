//! Fuzzing the loaders, bounded for CI: proptest mutates valid files (byte flips, insertions,
//! deletions, truncation) and feeds them to the mesh, texture and scene-file loaders, which must
//! answer Ok or a named error and never panic; what loads goes on through the GPU upload and
//! frames with validation on, and each fuzzer asserts that a fair share of its cases got there.
//! (Random bytes alone would almost never get past the first line of a parser, so mutations of
//! real files reach much deeper.)
//!
//! The scene fuzzer starts from the seed's scene, the shipped scenes (mirrors among them) and the
//! test scenes of `tests/scenes/` (among them a rough, Fresnel-weighted, textured mirror, and three
//! textured mirrors that see one another), and draws every scene that loads at stage 4, at depth 1
//! and at a deeper level, and with the texture method where its one mirror is rough.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseResult, TestRunner};

use crate::common::*;
use planar_reflector::assets::{self, SceneAssets};
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::frame::FrameState;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::render_options::RenderOptions;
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

/// One to seven edits of any kind, digits the most often.
fn edits() -> impl Strategy<Value = Vec<Edit>> {
    edits_weighted(3, 1..8)
}

/// Fewer edits for scene files, digits more often still: most other edits of TOML break it, so
/// that with more of them few files would parse and be drawn.
fn scene_edits() -> impl Strategy<Value = Vec<Edit>> {
    edits_weighted(6, 1..4)
}

/// `count` edits, a digit replaced `digits` times as often as each other kind.
fn edits_weighted(digits: u32, count: std::ops::Range<usize>) -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        digits => (any::<usize>(), 0u8..10).prop_map(|(i, d)| Edit::Digit(i, d)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Truncate),
    ];
    prop::collection::vec(edit, count)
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

/// The fuzzers' runner: `FUZZ_CASES` cases (`default` unless set) from the seed
/// `PROPTEST_RNG_SEED` names, else from [`CI_SEED`]: CI runs the same cases each time, so that the
/// shares of cases that reach the GPU, asserted below, are reproducible, and
/// `PROPTEST_RNG_SEED=$RANDOM FUZZ_CASES=1000` explores further. The seed is printed, so that a
/// failure can be replayed.
fn runner(default: u32) -> TestRunner {
    let config = ProptestConfig {
        cases: std::env::var("FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default),
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let seed = match config.rng_seed {
        RngSeed::Fixed(seed) => seed,
        RngSeed::Random => CI_SEED,
    };
    println!("PROPTEST_RNG_SEED={seed}, {} cases", config.cases);
    TestRunner::new(ProptestConfig {
        rng_seed: RngSeed::Fixed(seed),
        ..config
    })
}

/// The seed of the cases CI runs.
const CI_SEED: u64 = 20;

/// Runs `test` on `cases` values of `strategy` and panics with the smallest failing one.
fn fuzz<S: Strategy>(
    runner: &mut TestRunner,
    strategy: S,
    test: impl Fn(S::Value) -> TestCaseResult,
) where
    S::Value: std::fmt::Debug,
{
    if let Err(failure) = runner.run(&strategy, test) {
        panic!("{failure}");
    }
}

/// The share of `cases` that reached the GPU is at least `1 / at_least_one_in`.
fn assert_reached(what: &str, drawn: usize, cases: u32, at_least_one_in: usize) {
    println!("{what}: {drawn} of {cases} cases reached the GPU");
    assert!(
        drawn * at_least_one_in >= cases as usize,
        "{what}: only {drawn} of {cases} cases reached the GPU"
    );
}

/// The least share of each fuzzer's cases that must reach the GPU, as one in N. Measured over 400
/// cases (lavapipe): 33 % of the meshes (most refusals are faces naming missing vertices), 13 %
/// of the textures (an edit of a PNG mostly fails its CRC; JPEG has no checksum) and 51 % of the
/// scene files. Of the scene files, 10 % were drawn with reflections at level 2 or deeper, 7 %
/// rough by the texture method, 15 % with a texture per mirror and 23 % with Fresnel weighting:
/// each [`MODE_SHARE`].
const MESH_SHARE: usize = 8;
const TEXTURE_SHARE: usize = 16;
const SCENE_SHARE: usize = 4;
const MODE_SHARE: usize = 48;

/// A tiny target: the fuzzers test that frames are drawn at all, not what they show.
fn tiny(method: ReflectionMethod) -> OffscreenSettings {
    OffscreenSettings {
        width: 48,
        height: 32,
        samples: 1,
        render: RenderOptions {
            method,
            ..RenderOptions::default()
        },
        ..OffscreenSettings::default()
    }
}

/// One frame of the seed's scene with `assets`, validation on; the assets passed the loaders.
fn draw(assets: &SceneAssets) {
    with_validated_context(|ctx| {
        let mut r = OffscreenRenderer::new(ctx.clone(), tiny(ReflectionMethod::Stencil), assets)
            .expect("upload");
        r.render(&Scene::default(), Stage::Oblique, 0.5)
            .expect("a frame");
    });
}

#[test]
fn mutated_meshes_load_or_are_refused() {
    let mut runner = runner(64);
    let drawn = Cell::new(0);
    fuzz(&mut runner, edits(), |edits| {
        let path = scratch("mesh.obj");
        std::fs::write(&path, mutate(&seed_obj(), &edits)).unwrap();
        match assets::load_mesh(&path) {
            Ok(mesh) => {
                prop_assert!(!mesh.indices.is_empty());
                prop_assert!(mesh
                    .indices
                    .iter()
                    .all(|&i| (i as usize) < mesh.vertices.len()));
                prop_assert!(mesh
                    .vertices
                    .iter()
                    .all(|v| v.position.iter().all(|c| c.is_finite())));
                draw(&SceneAssets {
                    meshes: vec![mesh],
                    textures: vec![seed_texture()],
                });
                drawn.set(drawn.get() + 1);
            }
            Err(err) => prop_assert!(err.to_string().contains("mesh.obj"), "{err}"),
        }
        Ok(())
    });
    assert_reached("meshes", drawn.get(), runner.config().cases, MESH_SHARE);
}

#[test]
fn mutated_textures_load_or_are_refused() {
    let mut runner = runner(64);
    let drawn = Cell::new(0);
    fuzz(&mut runner, (edits(), any::<bool>()), |(edits, jpeg)| {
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
                draw(&SceneAssets {
                    meshes: vec![seed_mesh()],
                    textures: vec![texture],
                });
                drawn.set(drawn.get() + 1);
            }
            Err(err) => prop_assert!(err.to_string().contains(name), "{err}"),
        }
        Ok(())
    });
    assert_reached(
        "textures",
        drawn.get(),
        runner.config().cases,
        TEXTURE_SHARE,
    );
}

/// A scene file the scene fuzzer starts from, and how many of its cases start from it.
struct SceneSeed {
    name: String,
    bytes: Vec<u8>,
    weight: usize,
}

/// Every shipped scene (`assets/scenes/*.toml`), the seed's (`assets/seed.toml`) and the test
/// scenes (`tests/scenes/*.toml`, three times as often: they alone have roughness, and textures
/// per mirror). The files they name (meshes, textures) are copied next to where the
/// mutated scene is written, so that relative paths resolve as they do in place.
fn scene_seeds() -> (Vec<SceneSeed>, PathBuf) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut seeds = vec![SceneSeed {
        name: "assets/seed.toml".into(),
        bytes: std::fs::read(root.join("assets/seed.toml")).unwrap(),
        weight: 1,
    }];
    for (folder, weight) in [("assets/scenes", 1), ("tests/scenes", 3)] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(folder))
            .unwrap()
            .map(|entry| entry.unwrap().path())
            .collect();
        files.sort();
        for file in files {
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".toml") {
                seeds.push(SceneSeed {
                    name: format!("{folder}/{name}"),
                    bytes: std::fs::read(&file).unwrap(),
                    weight,
                });
            } else {
                std::fs::copy(&file, dir.join(&name)).unwrap();
            }
        }
    }
    let with_mirrors = seeds
        .iter()
        .filter(|s| String::from_utf8_lossy(&s.bytes).contains("[[mirror]]"))
        .count();
    assert!(
        with_mirrors >= 3,
        "{with_mirrors} seeds with [[mirror]] tables"
    );
    (seeds, dir)
}

/// What a drawn scene exercised.
#[derive(Clone, Copy, Debug, Default)]
struct Reached {
    /// The deepest level a frame drew a reflection at.
    levels: usize,
    /// Drawn by the texture method with its one mirror rough.
    rough: bool,
    /// Mirrors with a texture other than the first mirror's.
    textures: bool,
    fresnel: bool,
}

/// `scene` at stage 4, validation on: at depth 1 and at `depth`, and where its one mirror is
/// rough, with the texture method (which reflects one mirror at depth 1, as `render` allows).
fn draw_scene(scene: &Scene, assets: &SceneAssets, depth: u32) -> Reached {
    let aspect = 48.0 / 32.0;
    with_validated_context(|ctx| {
        let mut reached = Reached {
            textures: assets.textures.len() > 1,
            fresnel: scene.mirrors().any(|(m, _)| m.fresnel),
            ..Reached::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), tiny(ReflectionMethod::Stencil), assets)
            .expect("upload");
        for depth in [1, depth] {
            // The stencil method draws every mirror sharp, and the plan refuses a rough one
            // there as `render` does: its roughness is the texture method's, below.
            let frame = FrameState::new(scene, Stage::Oblique, 0.5, aspect)
                .with_depth(depth)
                .with_roughness(0.0);
            let capture = r.render_frame(&frame).expect("a frame");
            reached.levels = reached
                .levels
                .max(capture.stats.reflections_per_level().len());
        }
        if scene.mirror_count() == 1 && scene.reflector.roughness > 0.0 {
            let mut r =
                OffscreenRenderer::new(ctx.clone(), tiny(ReflectionMethod::Texture), assets)
                    .expect("upload");
            r.render_frame(&FrameState::new(scene, Stage::Oblique, 0.5, aspect))
                .expect("a frame");
            reached.rough = true;
        }
        reached
    })
}

#[test]
fn mutated_scene_files_load_and_draw_or_name_a_line() {
    let (seeds, dir) = scene_seeds();
    let weighted: Vec<usize> = (0..seeds.len())
        .flat_map(|i| std::iter::repeat_n(i, seeds[i].weight))
        .collect();
    for (i, seed) in seeds.iter().enumerate() {
        println!("seed {i}: {} (weight {})", seed.name, seed.weight);
    }
    let mut runner = runner(96);
    let reached = RefCell::new(Vec::new());
    let strategy = (
        prop::sample::select(weighted),
        scene_edits(),
        2..=planar_reflector::frame::MAX_DEPTH,
    );
    fuzz(&mut runner, strategy, |(seed, edits, depth)| {
        let path = dir.join("scene.toml");
        std::fs::write(&path, mutate(&seeds[seed].bytes, &edits)).unwrap();
        match scene_file::load(&path) {
            // A refusal names the file; the share of cases drawn is asserted below.
            Err(err) => {
                prop_assert!(err.to_string().contains("scene.toml"), "{err}");
            }
            Ok(scene) => {
                // What parses is checked: the frame's matrices are finite.
                let frame = FrameState::new(&scene, Stage::Oblique, 0.5, 1.6);
                prop_assert!(frame
                    .objects()
                    .iter()
                    .all(|o| o.world_from_model.iter().all(|v| v.is_finite())));
                prop_assert!(frame.real.clip_from_world.iter().all(|v| v.is_finite()));
                // Its meshes and textures were found by the parser; their loaders name any
                // other fault.
                match SceneAssets::load(&scene) {
                    Err(err) => {
                        prop_assert!(err.to_string().contains("fuzz-scenes"), "{err}");
                    }
                    Ok(assets) => reached
                        .borrow_mut()
                        .push(draw_scene(&scene, &assets, depth)),
                }
            }
        }
        Ok(())
    });
    let reached = reached.into_inner();
    let cases = runner.config().cases;
    assert_reached("scene files", reached.len(), cases, SCENE_SHARE);
    let deep = reached.iter().filter(|r| r.levels >= 2).count();
    let rough = reached.iter().filter(|r| r.rough).count();
    let textures = reached.iter().filter(|r| r.textures).count();
    let fresnel = reached.iter().filter(|r| r.fresnel).count();
    println!(
        "drawn: {deep} with reflections at level 2 or deeper, {rough} rough by the texture \
         method, {textures} with textures per mirror, {fresnel} with Fresnel weighting"
    );
    for (what, n) in [
        ("with reflections at level 2 or deeper", deep),
        ("rough by the texture method", rough),
        ("with textures per mirror", textures),
        ("with Fresnel weighting", fresnel),
    ] {
        assert!(
            n * MODE_SHARE >= cases as usize,
            "only {n} of {cases} drawn scenes {what}"
        );
    }
}

/// The fuzzer is not vacuous: small edits of a valid mesh and texture mostly still load, and
/// those go through the upload and a frame.
#[test]
fn most_small_mutations_reach_the_gpu() {
    use proptest::strategy::ValueTree;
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
