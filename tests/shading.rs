//! The objects' shading against what it must be: a sphere, whose normal at every pixel is known
//! in closed form, checked pixel by pixel in both backends (the highlight only where the light is
//! in front of the surface), and an open bowl whose inside faces the camera and its mirror image,
//! against the reference renderer (two-sided shading, in the reflection too); a mirrored pipeline
//! that keeps counter-clockwise front faces must fail that comparison.

use std::sync::Arc;

use crate::common::*;
use glam::{DVec2, DVec3, DVec4, Vec3};
use planar_reflector::accuracy::{ErrorFigures, PixelClass};
use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::offscreen::{OffscreenRenderer, OffscreenSettings};
use planar_reflector::backend::vulkan::vk::Context;
use planar_reflector::bench::measure;
use planar_reflector::bench::setting::{AnyRenderer, Backend, Setting};
use planar_reflector::frame::FrameState;
use planar_reflector::frame_spec::FrameSpec;
use planar_reflector::gpu_data::MeshVertex;
use planar_reflector::plan::{state_of, PipelineId, PipelineState};
use planar_reflector::reference::{ReferenceImage, ReferenceOptions, ReferenceScene};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{Material, MeshSource, Object, Scene, Stage};
use planar_reflector::teapot::Mesh;

const W: u32 = 430;
const H: u32 = 270;

/// A unit sphere of `stacks × slices` quads with exact normals, counter-clockwise seen from
/// outside, keeping the triangles whose centroid `keep` accepts (an open bowl keeps half).
fn sphere(stacks: u32, slices: u32, keep: impl Fn(Vec3) -> bool) -> Mesh {
    let mut mesh = Mesh::default();
    for i in 0..=stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..=slices {
            let phi = std::f32::consts::TAU * j as f32 / slices as f32;
            let p = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            mesh.vertices.push(MeshVertex {
                position: p.to_array(),
                normal: p.to_array(),
            });
        }
    }
    let at = |i: u32, j: u32| i * (slices + 1) + j;
    let position = |k: u32| Vec3::from(mesh.vertices[k as usize].position);
    let mut indices = Vec::new();
    for i in 0..stacks {
        for j in 0..slices {
            let quad = [at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)];
            for [a, b, c] in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                let (pa, pb, pc) = (position(a), position(b), position(c));
                let cross = (pb - pa).cross(pc - pa);
                let centroid = (pa + pb + pc) / 3.0;
                if cross.length() < 1e-9 || !keep(centroid) {
                    continue;
                }
                // Counter-clockwise seen from outside: the winding normal points out.
                if cross.dot(centroid) > 0.0 {
                    indices.extend([a, b, c]);
                } else {
                    indices.extend([a, c, b]);
                }
            }
        }
    }
    mesh.indices = indices;
    mesh
}

/// The seed's camera, ground and light terms with one object: `mesh` at `centre`, radius
/// `radius` (mirrored in x by a negative scale where `mirrored`), not jumping, lit from `light`.
fn scene_of(centre: Vec3, radius: f32, light: Vec3, shininess: f32, mirrored: bool) -> Scene {
    let mut scene = Scene::default();
    scene.light.position = light.as_dvec3();
    scene.meshes = vec![MeshSource::File {
        path: "generated sphere".into(),
        fit: false,
    }];
    scene.objects = vec![Object {
        mesh: 0,
        position: centre.as_dvec3(),
        rotation_degrees: Vec3::ZERO,
        scale: Vec3::new(if mirrored { -radius } else { radius }, radius, radius),
        material: Material {
            shininess,
            ..Material::SEED
        },
        jump: None,
    }]
    .into();
    scene
}

fn assets_with(mesh: Mesh) -> SceneAssets {
    SceneAssets {
        meshes: vec![mesh],
        textures: vec![flat_texture()],
    }
}

/// The shading the model prescribes at a point of a surface seen from the eye (the origin of
/// eye-relative space) along `-v`, in 8-bit levels.
fn expected(scene: &Scene, n: DVec3, p: DVec3, v: DVec3) -> [f64; 3] {
    let eye = scene.camera.eye;
    let light = scene.light.position - eye;
    let m = scene.objects[0].material;
    let l = (light - p).normalize();
    let h = (l + v).normalize();
    let n_dot_l = n.dot(l);
    let base = m.base_color.as_dvec3();
    let specular = if n_dot_l > 0.0 {
        m.ks as f64 * n.dot(h).max(0.0).powf(m.shininess as f64)
    } else {
        0.0
    };
    let colour = scene.light.ambient as f64 * base
        + scene.light.emitted as f64 * (m.kd as f64 * n_dot_l.max(0.0) * base + specular);
    colour.to_array().map(|c| c.clamp(0.0, 1.0) * 255.0)
}

/// Pixels whose centre's ray meets the sphere of `scene` well inside its outline (the normal
/// within 70° of the view), with the normal, point and view direction there.
fn sphere_pixels(scene: &Scene, frame: &FrameState) -> Vec<(u32, u32, DVec3, DVec3, DVec3)> {
    let world_from_clip = frame.clip_from_world.inverse();
    let centre = scene.objects[0].position - scene.camera.eye;
    let radius = scene.objects[0].scale.y as f64;
    let mut pixels = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let ndc = DVec2::new(
                2.0 * (x as f64 + 0.5) / W as f64 - 1.0,
                2.0 * (y as f64 + 0.5) / H as f64 - 1.0,
            );
            let p = world_from_clip * DVec4::new(ndc.x, ndc.y, 0.0, 1.0);
            let d = (p.truncate() / p.w).normalize();
            // |t d - c|² = r²
            let b = d.dot(centre);
            let disc = b * b - (centre.length_squared() - radius * radius);
            if disc <= 0.0 {
                continue;
            }
            let t = b - disc.sqrt();
            let point = t * d;
            let n = (point - centre) / radius;
            if n.dot(-d) > 0.35 {
                pixels.push((x, y, n, point, -d));
            }
        }
    }
    pixels
}

/// Side-lit with shininess 1, so that a highlight without the N·L gate would cover much of the
/// side turned from the light: every pixel within 3 levels at the 99th percentile, and on that
/// side (N·L < −0.05 where N·H > 0.3, where the ungated term would add at least 76 levels) the
/// ambient term alone.
#[test]
fn the_sphere_is_shaded_as_the_model_says_and_no_highlight_faces_away_from_the_light() {
    // Also placed with a negative scale, which turns its triangles' winding on screen but not
    // which side is outside: the same shading.
    for mirrored in [false, true] {
        shade_sphere(mirrored);
    }
}

fn shade_sphere(mirrored: bool) {
    let scene = scene_of(
        Vec3::new(0.0, 0.0, -3.0),
        0.8,
        Vec3::new(3.0, 0.0, -3.0),
        1.0,
        mirrored,
    );
    let assets = assets_with(sphere(192, 384, |_| true));
    let frame = FrameState::new(&scene, Stage::Oblique, 0.5, W as f32 / H as f32);
    let pixels = sphere_pixels(&scene, &frame);
    assert!(pixels.len() > 4_000, "{} sphere pixels", pixels.len());
    let check = |name: &str, image: &image::RgbaImage| {
        let mut errors = Vec::new();
        let mut away = 0;
        for &(x, y, n, p, v) in &pixels {
            let want = expected(&scene, n, p, v);
            let got = image.get_pixel(x, y).0;
            let error = (0..3)
                .map(|c| (got[c] as f64 - want[c]).abs())
                .fold(0.0, f64::max);
            errors.push(error);
            let eye = scene.camera.eye;
            let l = (scene.light.position - eye - p).normalize();
            if n.dot(l) < -0.05 && n.dot((l + v).normalize()) > 0.3 {
                away += 1;
                assert!(
                    error <= 2.0,
                    "{name}: ({x}, {y}) {got:?}, the ambient term is {want:?}"
                );
            }
        }
        assert!(away > 500, "{name}: {away} pixels face away from the light");
        errors.sort_by(f64::total_cmp);
        let p99 = errors[errors.len() * 99 / 100];
        assert!(p99 <= 3.0, "{name}: 99th percentile error {p99} levels");
    };
    with_validated_context(|ctx| {
        let settings = OffscreenSettings {
            width: W,
            height: H,
            ..OffscreenSettings::default()
        };
        let mut r = OffscreenRenderer::new(ctx.clone(), settings, &assets).unwrap();
        check("vulkan", &r.render_frame(&frame).unwrap().color);
    });
    let mut w = wgpu_msaa4(W, H, RenderOptions::default(), &assets);
    check("wgpu", &w.render_frame(&frame).unwrap().color);
    w.finish().unwrap();
}

/// A bowl (the far half of a sphere) opening toward the camera, above the mirror: the camera and
/// its mirror image both look into it, at back faces. Against the reference (which decides the
/// facing from each triangle's winding and the ray, not from a rasterizer's state), the object
/// and the reflection agree; with the mirrored pipelines' front faces left counter-clockwise,
/// the reflection's inside is shaded with the outward normal and the reflection fails.
#[test]
fn the_inside_of_an_open_surface_is_lit_facing_the_viewer_in_the_reflection_too() {
    let scene = scene_of(
        Vec3::new(0.0, -0.05, -3.2),
        0.7,
        Vec3::new(0.5, 2.0, -1.0),
        20.0,
        false,
    );
    let assets = assets_with(sphere(96, 192, |c| c.z < 0.0));
    let reference = bowl_reference(&scene, &assets);
    with_validated_context(|ctx| {
        let setting = Setting {
            width: W,
            height: H,
            ..Setting::DEFAULT
        };
        let base = FrameSpec::new(scene.clone(), assets.clone()).unwrap();
        let reflection = assert_two_sided_in_each_backend(ctx, &reference, &base, &setting);

        let mut broken = AnyRenderer::from_vulkan(
            OffscreenRenderer::with_overrides(
                Arc::clone(ctx),
                OffscreenSettings {
                    width: W,
                    height: H,
                    ..OffscreenSettings::default()
                },
                &assets,
                &mirrored_front_faces_counter_clockwise(),
            )
            .unwrap(),
            (W, H),
        );
        let bad = error_of(ctx, &reference, &base, &mut broken, &setting);
        println!("mirrored front faces counter-clockwise: {bad:?}");
        assert!(
            bad.flip_by_class[1] > 3.0 * reflection.max(0.01),
            "the broken reflection's mean FLIP {} against {reflection}",
            bad.flip_by_class[1]
        );
    });
}

/// The reference renderer's image of the bowl scene, checked to hold enough object and
/// reflection pixels for the per-class means compared against it to say something.
fn bowl_reference(scene: &Scene, assets: &SceneAssets) -> ReferenceImage {
    let frame = FrameState::new(scene, Stage::Oblique, 0.5, W as f32 / H as f32);
    let reference = ReferenceScene::new(scene, assets, 1)
        .unwrap()
        .render(&frame, W, H, &ReferenceOptions { spp: 64, seed: 0 })
        .unwrap();
    let class_pixels = |class: PixelClass| {
        reference
            .coverage
            .iter()
            .filter(|c| c.class() == class)
            .count()
    };
    let (objects, reflections) = (
        class_pixels(PixelClass::Object),
        class_pixels(PixelClass::Reflection),
    );
    assert!(
        objects > 3_000 && reflections > 1_500,
        "{objects} object and {reflections} reflection pixels"
    );
    reference
}

/// Renders the bowl in each backend and asserts that the object and its reflection match the
/// reference; returns the worst reflection mean FLIP, which the broken state must exceed.
fn assert_two_sided_in_each_backend(
    ctx: &Arc<Context>,
    reference: &ReferenceImage,
    base: &FrameSpec,
    setting: &Setting,
) -> f32 {
    let mut reflection = 0.0f32;
    for backend in Backend::ALL {
        let setting = Setting {
            backend,
            depth_format: setting.depth_format.filter(|_| backend == Backend::Vulkan),
            ..*setting
        };
        let mut renderer = AnyRenderer::new(ctx, true, &setting, &setting.spec(base)).unwrap();
        let good = error_of(ctx, reference, base, &mut renderer, &setting);
        drop(renderer);
        let name = backend.name();
        println!("two-sided, {name}: {good:?}");
        let [object, reflected, _, _] = good.flip_by_class;
        assert!(object < 0.02, "{name}: object mean FLIP {object}");
        // 0.0095 on lavapipe, 0.034 on NVIDIA's driver (an H100), whose blend keeps the
        // ground alpha's exact half where lavapipe's rounds it to 128/255, so half the
        // reflection's pixels land a level apart from lavapipe's; the broken state below is
        // at 0.81.
        assert!(reflected < 0.05, "{name}: reflection mean FLIP {reflected}");
        assert!(
            good.share_over_half < 0.003,
            "{name}: {}",
            good.share_over_half
        );
        reflection = reflection.max(reflected);
    }
    reflection
}

/// The error figures of `renderer`'s frame of `base` at t = 0.5 (with its coverage, so that
/// they come per pixel class) against `reference`.
fn error_of(
    ctx: &Arc<Context>,
    reference: &ReferenceImage,
    base: &FrameSpec,
    renderer: &mut AnyRenderer,
    setting: &Setting,
) -> ErrorFigures {
    let spec = setting.spec(base);
    let rendered = measure::render_with_coverage(ctx, true, renderer, setting, &spec, 0.5).unwrap();
    measure::error_against(reference, &rendered)
}

/// The mirrored pipelines with their front faces left counter-clockwise: the broken state,
/// which shades the reflection's inside with the outward normal.
fn mirrored_front_faces_counter_clockwise() -> Vec<(PipelineId, PipelineState)> {
    [
        PipelineId::Reflected,
        PipelineId::ReflectedMasked,
        PipelineId::ReflectedClipDistance,
        PipelineId::ReflectedDiscard,
    ]
    .into_iter()
    .map(|id| {
        let mut state = state_of(id);
        state.mirrored = false;
        (id, state)
    })
    .collect()
}
