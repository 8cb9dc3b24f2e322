//! Sizes at the edge of what a user may load: a mesh of 5 million triangles uploads and draws
//! with validation on (no index or buffer limit of ours stands in the way; its buffers are
//! ordinary device-local allocations).

use crate::common::*;
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::gpu_data::MeshVertex;
use planar_reflector::scene::{Scene, Stage};
use planar_reflector::teapot::Mesh;

/// A sphere of n × n quads where the teapot stands (radius 1.5 around its middle): 2·n²
/// triangles, seen from anywhere.
fn sphere(n: u32) -> Mesh {
    let mut mesh = Mesh::default();
    for i in 0..=n {
        let theta = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..=n {
            let phi = std::f32::consts::TAU * j as f32 / n as f32;
            let normal = [
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ];
            mesh.vertices.push(MeshVertex {
                position: [1.5 * normal[0], 1.5 + 1.5 * normal[1], 1.5 * normal[2]],
                normal,
            });
        }
    }
    let at = |i: u32, j: u32| i * (n + 1) + j;
    for i in 0..n {
        for j in 0..n {
            mesh.indices
                .extend_from_slice(&[at(i, j), at(i, j + 1), at(i + 1, j)]);
            mesh.indices
                .extend_from_slice(&[at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)]);
        }
    }
    mesh
}

#[test]
fn five_million_triangles_upload_and_draw() {
    let n = 1582;
    let mesh = sphere(n);
    let triangles = mesh.indices.len() / 3;
    assert!(triangles >= 5_000_000, "{triangles}");
    let assets = SceneAssets {
        meshes: vec![mesh],
        textures: vec![seed_texture()],
    };
    let (with, without) = with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: 160,
            height: 100,
            samples: 1,
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        let frame = r.render(&Scene::default(), Stage::Oblique, 0.5).unwrap();
        let empty = OffscreenRenderer::new(ctx.clone(), settings, &seed_assets(&seed_texture()))
            .unwrap()
            .render(&Scene::default(), Stage::Oblique, 0.5)
            .unwrap();
        (frame, empty)
    });
    // The sphere was drawn: the frame differs from the seed's teapot where it stands.
    assert!(
        with.stats.main.triangles >= 5_000_000,
        "{:?}",
        with.stats.main
    );
    let differing = with
        .color
        .pixels()
        .zip(without.color.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differing > 200, "only {differing} pixels show the sphere");
}
