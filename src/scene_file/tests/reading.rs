//! What a scene file reads as: defaults, shared meshes and resolved paths.

use std::path::Path;

use glam::Vec3;

use super::{asset, temp_folder, write};
use crate::scene::{Jump, MeshSource, Object, Scene};
use crate::scene_file::write::string;
use crate::scene_file::{load, parse};

#[test]
fn relative_paths_resolve_against_the_scene_folder() {
    let dir = temp_folder("relative");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let cube = write(&dir, "scene/meshes/cube.obj", obj);
    let texture = write(
        &dir,
        "scene/floor.png",
        "only its existence is checked here",
    );
    let absolute = asset("scenes/cube.obj");
    let text = format!(
        "[reflector]\ntexture = \"floor.png\"\n\n[meshes]\nnear = \"meshes/cube.obj\"\n\
         far = {{ path = {}, fit = true }}\n\n[[object]]\nmesh = \"near\"\n\n\
         [[object]]\nmesh = \"far\"\n",
        string(&absolute.to_string_lossy())
    );
    let path = write(&dir, "scene/scene.toml", &text);
    let scene = load(&path).unwrap();
    assert_eq!(scene.ground_texture, Some(texture));
    assert_eq!(
        scene.meshes,
        [
            MeshSource::File {
                path: cube,
                fit: false
            },
            MeshSource::File {
                path: absolute,
                fit: true
            },
        ]
    );
}

#[test]
fn left_out_fields_take_the_seeds_values() {
    let empty = parse("", Path::new("x.toml")).unwrap();
    let mirror_alone = Scene {
        meshes: Vec::new(),
        objects: Vec::new().into(),
        ..Scene::default()
    };
    assert_eq!(empty, mirror_alone);

    let scene = parse(
        "[[object]]\n[[object]]\njump = {}\n[[object]]\njump = { enabled = false }\n",
        Path::new("x.toml"),
    )
    .unwrap();
    let at_rest = Object {
        position: glam::DVec3::ZERO,
        jump: None,
        ..Object::seed_teapot()
    };
    let jumping = Object {
        jump: Some(Jump::SEED),
        ..at_rest
    };
    let frozen = Object {
        jump: Some(Jump {
            enabled: false,
            ..Jump::SEED
        }),
        ..at_rest
    };
    assert_eq!(scene.meshes, [MeshSource::Teapot]);
    assert_eq!(*scene.objects, [at_rest, jumping, frozen]);

    let uniform = parse("[[object]]\nscale = 2\n", Path::new("x.toml")).unwrap();
    assert_eq!(uniform.objects[0].scale, Vec3::splat(2.0));
}

#[test]
fn objects_share_meshes_in_the_order_they_first_name_them() {
    let cube = string(&asset("scenes/cube.obj").to_string_lossy());
    let text = format!(
        "[meshes]\nbox = {cube}\nunused = {cube}\n\n[[object]]\nmesh = \"box\"\n\
         [[object]]\n[[object]]\nmesh = \"box\"\n[[object]]\nmesh = \"teapot\"\n"
    );
    let scene = parse(&text, Path::new("x.toml")).unwrap();
    assert_eq!(
        scene.meshes,
        [
            MeshSource::File {
                path: asset("scenes/cube.obj"),
                fit: false
            },
            MeshSource::Teapot,
        ]
    );
    let meshes: Vec<usize> = scene.objects.iter().map(|o| o.mesh).collect();
    assert_eq!(meshes, [0, 1, 0, 1]);

    // A file may take the built-in mesh's name, and then objects draw its mesh instead.
    let text = format!("[meshes]\nteapot = {cube}\n\n[[object]]\n");
    let scene = parse(&text, Path::new("x.toml")).unwrap();
    assert!(matches!(scene.meshes[..], [MeshSource::File { .. }]));
}

#[test]
fn mirrors_are_placed_by_centre_rotation_and_size() {
    let scene = load(&asset("scenes/floor-and-wall.toml")).unwrap();
    assert_eq!(scene.mirror_count(), 2);
    // The [reflector] first, then the [[mirror]]: upright, facing +z, its bottom on the floor.
    assert_eq!(scene.reflector, Scene::default().reflector);
    let wall = scene.mirror(1);
    assert!(
        wall.plane()
            .abs_diff_eq(glam::DVec4::new(0.0, 0.0, 1.0, 5.0), 1e-6),
        "{}",
        wall.plane()
    );
    assert!(wall.corners()[0].abs_diff_eq(glam::DVec3::new(-2.0, -1.0, -5.0), 1e-6));
    assert_eq!(wall.alpha, 0.3);
    // [[mirror]]s alone: no floor.
    let facing = load(&asset("scenes/facing-mirrors.toml")).unwrap();
    assert_eq!(facing.mirror_count(), 2);
    assert!(facing
        .reflector
        .plane()
        .truncate()
        .abs_diff_eq(glam::DVec3::Z, 1e-6));
    assert!(facing
        .mirror(1)
        .plane()
        .truncate()
        .abs_diff_eq(-glam::DVec3::Z, 1e-6));
    // The seed's floor is the unturned mirror tipped back by 90°.
    let floor = crate::scene::Reflector::placed(
        glam::DVec3::new(0.0, -1.0, -3.0),
        glam::Vec3::new(-90.0, 0.0, 0.0),
        [4.0, 4.0],
    );
    let seed = Scene::default().reflector;
    for (a, b) in floor.corners().iter().zip(seed.corners()) {
        assert!(a.abs_diff_eq(b, 1e-5), "{a} against {b}");
    }
    // Two mirrors share one texture: loaded once.
    let (textures, of) = facing.mirror_textures();
    assert_eq!((textures.len(), of), (1, vec![0, 0]));
}
