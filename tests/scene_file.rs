//! The shipped scene files: `assets/seed.toml` is the seed's scene, and the examples of
//! `assets/scenes/` load, with their objects sharing one mesh per distinct name.

use std::path::{Path, PathBuf};

use planar_reflector::assets::{asset_dir, bounds, default_mesh_path, load_mesh, SceneAssets};
use planar_reflector::scene::{MeshSource, Scene};
use planar_reflector::scene_file::load;

fn example(name: &str) -> PathBuf {
    asset_dir().join("scenes").join(name)
}

#[test]
fn seed_toml_is_the_seeds_scene() {
    let scene = load(&asset_dir().join("seed.toml")).unwrap();
    assert_eq!(scene, Scene::default());
}

#[test]
fn grid_toml_shares_the_teapot_among_different_objects() {
    let scene = load(&example("grid.toml")).unwrap();
    assert_eq!(scene.meshes, [MeshSource::Teapot]);
    assert_eq!(scene.objects.len(), 6);
    assert!(scene.objects.iter().all(|object| object.mesh == 0));
    let objects = &scene.objects;
    for (i, a) in objects.iter().enumerate() {
        for b in &objects[i + 1..] {
            assert_ne!(a.material, b.material);
            assert_ne!(a.rotation_degrees, b.rotation_degrees);
        }
    }
    let mut phases: Vec<f32> = objects
        .iter()
        .filter_map(|o| o.jump)
        .map(|j| j.phase)
        .collect();
    let jumping = phases.len();
    phases.sort_by(f32::total_cmp);
    phases.dedup();
    assert_eq!(phases.len(), jumping, "every jump has its own phase");
    assert!(jumping < objects.len(), "one teapot stands still");
    // The seed's mirror.
    assert_eq!(scene.reflector, Scene::default().reflector);
}

#[test]
fn mixed_toml_loads_each_of_its_two_meshes_once() {
    let scene = load(&example("mixed.toml")).unwrap();
    let cube = MeshSource::File {
        path: example("cube.obj"),
        fit: true,
    };
    assert_eq!(scene.meshes, [MeshSource::Teapot, cube]);
    let meshes: Vec<usize> = scene.objects.iter().map(|o| o.mesh).collect();
    assert_eq!(meshes, [0, 1, 0, 1]);

    let assets = SceneAssets::load(&scene).unwrap();
    assert_eq!(assets.meshes.len(), 2);
    assert_eq!(assets.meshes[1].indices.len(), 36, "12 triangles");
    // Fitted: as large as the teapot, standing where it stands.
    let teapot = bounds(&load_mesh(&default_mesh_path()).unwrap());
    let (lo, hi) = bounds(&assets.meshes[1]);
    let size = (teapot.1 - teapot.0).max_element();
    assert!(((hi - lo).max_element() - size).abs() < 1e-4);
    assert!((lo.y - teapot.0.y).abs() < 1e-5);
}

#[test]
fn every_example_scene_loads() {
    let dir = asset_dir().join("scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension() == Some("toml".as_ref()) {
            let scene = load(&path).unwrap_or_else(|err| panic!("{err}"));
            assert!(!scene.objects.is_empty(), "{}", path.display());
            let used = |i: usize| scene.objects.iter().any(|o| o.mesh == i);
            assert!((0..scene.meshes.len()).all(used), "{}", path.display());
            count += 1;
        }
    }
    assert!(
        count >= 2,
        "no example scenes in {}",
        Path::new(&dir).display()
    );
}
