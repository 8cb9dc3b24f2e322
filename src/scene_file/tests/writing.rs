//! `to_toml`: what it writes reads back to the same scene.

use glam::{DVec3, Vec3};
use serde::Deserialize;

use super::{asset, refusal, temp_folder, write};
use crate::scene::{Jump, MeshSource, Object, Scene};
use crate::scene_file::write::number;
use crate::scene_file::{load, to_toml};

fn round_trip(scene: &Scene) -> Scene {
    let text = to_toml(scene);
    let dir = temp_folder("round-trip");
    let path = write(&dir, "scene.toml", &text);
    load(&path).unwrap_or_else(|err| panic!("{err}\n{text}"))
}

#[test]
fn the_seed_round_trips() {
    assert_eq!(round_trip(&Scene::default()), Scene::default());
}

#[test]
fn a_scene_of_several_mirrors_round_trips() {
    let mut scene = Scene::default();
    scene.more_mirrors = vec![
        crate::scene::Mirror {
            reflector: crate::scene::Reflector {
                alpha: 0.25,
                fresnel: true,
                roughness: 0.5,
                method: Some(crate::scene::ReflectionMethod::Texture),
                reflection_scale: Some(0.5),
                ..crate::scene::Reflector::placed(
                    DVec3::new(0.0, 0.5, -5.0),
                    Vec3::new(10.0, -35.0, 5.0),
                    [4.0, 3.0],
                )
            },
            texture: Some(asset("ground.png")),
        },
        crate::scene::Mirror {
            reflector: crate::scene::Reflector {
                method: Some(crate::scene::ReflectionMethod::Stencil),
                ..crate::scene::Reflector::placed(
                    DVec3::new(2.0, 0.0, 1.0),
                    Vec3::new(0.0, 180.0, 0.0),
                    [1.0, 2.0],
                )
            },
            texture: None,
        },
    ];
    assert_eq!(round_trip(&scene), scene);
    // The shipped scenes of several mirrors round-trip too.
    for name in ["wall-mirror", "facing-mirrors", "floor-and-wall"] {
        let shipped = load(&asset(&format!("scenes/{name}.toml"))).unwrap();
        assert_eq!(round_trip(&shipped), shipped, "{name}");
    }
}

#[test]
fn a_scene_of_several_objects_round_trips() {
    let dir = temp_folder("several");
    let cube = write(&dir, "a cube.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let mut scene = Scene::default();
    scene.camera.eye = DVec3::new(0.1, 1.0 / 3.0, 2.5e-7);
    scene.camera.fov_y_degrees = 47.123_456;
    scene.light.emitted = 1.0e-3;
    scene.reflector.alpha = 0.0;
    scene.clear_color = [0.0, 0.1, 0.2, 0.7];
    scene.ground_texture = Some(asset("ground.png"));
    scene.meshes = vec![
        MeshSource::File {
            path: cube.clone(),
            fit: true,
        },
        MeshSource::Teapot,
        // A file named like the built-in mesh: written under another name.
        MeshSource::File {
            path: asset("teapot.obj"),
            fit: false,
        },
    ];
    let mut objects = Vec::new();
    for (i, mesh) in [0, 1, 0, 2].into_iter().enumerate() {
        let mut object = Object::seed_teapot();
        object.mesh = mesh;
        object.position = DVec3::new(i as f64 * 0.7 - 1.0, -0.25, -3.3);
        object.rotation_degrees = Vec3::new(10.0, 20.5 * i as f32, -30.0);
        object.scale = Vec3::new(0.1, 0.2 + i as f32, 0.3);
        object.material.base_color = Vec3::new(0.8, 0.1 * i as f32, 0.3);
        object.jump = None;
        objects.push(object);
    }
    objects[1].scale = Vec3::splat(0.125);
    objects[2].jump = Some(Jump {
        phase: 0.618_034,
        enabled: false,
        ..Jump::SEED
    });
    scene.objects = objects.into();
    let text = to_toml(&scene);
    assert!(text.contains("teapot_2 = "), "{text}");
    assert_eq!(round_trip(&scene), scene);
}

#[test]
fn numbers_are_written_to_read_back_exactly() {
    #[derive(Deserialize)]
    struct Probe {
        x: f32,
    }
    let mut bits = 0x9e37_79b9_u32;
    let mut values = vec![
        0.1,
        0.3921,
        -0.0,
        f32::MIN_POSITIVE,
        f32::MAX,
        f32::MIN,
        f32::from_bits(1),
        f32::EPSILON,
    ];
    for _ in 0..20_000 {
        // xorshift32: bit patterns across every exponent, subnormals included.
        bits ^= bits << 13;
        bits ^= bits >> 17;
        bits ^= bits << 5;
        values.push(f32::from_bits(bits));
    }
    for x in values.into_iter().filter(|x| x.is_finite()) {
        let text = format!("x = {}", number(x));
        let read: Probe = toml::from_str(&text).unwrap_or_else(|err| panic!("{text}: {err}"));
        assert_eq!(read.x.to_bits(), x.to_bits(), "{text}");
    }
}

#[test]
fn an_inconsistent_scene_is_written_without_panicking() {
    let mut scene = Scene::default();
    scene.objects[0].mesh = 5;
    let text = to_toml(&scene);
    let message = refusal(&text);
    assert!(
        message.contains("mesh `undefined_mesh_5` is not defined"),
        "{message}"
    );
}
