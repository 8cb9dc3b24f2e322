//! Depth precision at the reflected teapot: how far apart (in world units along the view ray) two
//! surfaces must be to land on different depth values, with the ordinary and with the oblique
//! projection, for D24 (unorm, steps of 2⁻²⁴) and D32F (float, one ulp of the depth value).

use glam::{DMat4, DVec3};

use crate::mirror;
use crate::scene::Scene;

/// World distance per depth step at the reflected teapot (the mirror image of its lid's apex), as (ordinary D24, oblique D24,
/// ordinary D32F, oblique D32F); the oblique ones are `None` where Lengyel's matrix does not exist.
#[derive(Clone, Copy, Debug)]
pub struct DepthSteps {
    pub ordinary_d24: f64,
    pub oblique_d24: Option<f64>,
    pub ordinary_d32f: f64,
    pub oblique_d32f: Option<f64>,
}

/// The lid's apex in model space (the teapot's bounds are y 0 … 3.15). Its mirror image is the
/// deepest point of the reflection, kept whenever any of the teapot is above the mirror. The
/// scene's first object is taken to be the teapot (the default and the hard cases).
const TEAPOT_TOP: DVec3 = DVec3::new(0.0, 3.15, 0.0);

pub fn depth_steps(scene: &Scene, time: f32, aspect: f32) -> DepthSteps {
    let eye = scene.camera.eye;
    let view = scene.camera.rotation_f64();
    let projection = scene.camera.projection_f64(aspect);
    // Eye-relative, as frames are composed (`crate::frame`).
    let plane = scene.reflector.plane_around(eye);
    let reflection = mirror::f64::reflection_matrix(plane);
    let top = scene.objects[0]
        .model_f64(time)
        .transform_point3(TEAPOT_TOP)
        - eye;
    let centre = reflection.transform_point3(top);
    let keep_relative = -plane;
    let oblique = mirror::f64::oblique_projection(
        projection,
        mirror::f64::transform_plane(view, keep_relative),
    );
    let direction = centre.normalize();
    let distance = centre.length();
    let steps = |m: DMat4| {
        let depth = |s: f64| {
            let c = m * view * (direction * s).extend(1.0);
            c.z / c.w
        };
        let h = distance * 1e-6;
        let slope = ((depth(distance + h) - depth(distance - h)) / (2.0 * h)).abs();
        let d = depth(distance);
        let d24 = 2f64.powi(-24) / slope;
        // One ulp of an f32 depth value near d (kept points have d in (0, 1]).
        let ulp = 2f64.powi(d.max(f64::from(f32::MIN_POSITIVE)).log2().floor() as i32 - 23);
        (d24, ulp / slope)
    };
    let (ordinary_d24, ordinary_d32f) = steps(projection);
    let oblique_steps = oblique.map(steps);
    DepthSteps {
        ordinary_d24,
        oblique_d24: oblique_steps.map(|s| s.0),
        ordinary_d32f,
        oblique_d32f: oblique_steps.map(|s| s.1),
    }
}
