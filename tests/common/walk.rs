//! A CPU walk of a pixel's ray through the mirrors' rectangles: the ground truth the stencil
//! tests of the recursion hold each pixel's recorded level to.

use glam::{DVec2, DVec3, DVec4, Vec4Swizzles};
use planar_reflector::frame::FrameState;

/// The pixel centre's primary ray, eye-relative: a unit direction from the eye.
pub fn primary(frame: &FrameState, (w, h): (u32, u32), x: u32, y: u32) -> DVec3 {
    let ndc = DVec2::new(
        2.0 * (x as f64 + 0.5) / w as f64 - 1.0,
        2.0 * (y as f64 + 0.5) / h as f64 - 1.0,
    );
    let p = frame.clip_from_world.inverse() * DVec4::new(ndc.x, ndc.y, 0.5, 1.0);
    (p.xyz() / p.w).normalize()
}

/// The mirrors the pixel centre's ray meets from the front, in order, bouncing off each, at most
/// `bounces` of them (the mirror a ray leaves is not met again at once), and only within `far`
/// of the camera along its view direction: reflections keep lengths, so a hit's depth in its
/// virtual camera is the unfolded ray's, and the far plane cuts the deep levels of a hall of
/// mirrors. The mirrors' geometry alone: the frames checked against it have no objects over
/// their mirrors.
pub fn ray_walk(
    frame: &FrameState,
    size: (u32, u32),
    far: f64,
    (x, y): (u32, u32),
    bounces: usize,
) -> Vec<usize> {
    let (mut origin, mut direction) = (DVec3::ZERO, primary(frame, size, x, y));
    // The view depth of a unit of the primary ray.
    let depth_per_length = -(frame.view * direction.extend(0.0)).z;
    let mut length = 0.0;
    let mut path: Vec<usize> = Vec::new();
    while path.len() < bounces {
        let mut nearest: Option<(f64, usize)> = None;
        for (i, m) in frame.mirrors.iter().enumerate() {
            let facing = m.plane.xyz().dot(direction);
            if path.last() == Some(&i) || facing >= 0.0 {
                continue;
            }
            let t = -(m.plane.xyz().dot(origin) + m.plane.w) / facing;
            if t <= 1e-9 || nearest.is_some_and(|(best, _)| t >= best) {
                continue;
            }
            let q = m
                .ground
                .model()
                .as_dmat4()
                .inverse()
                .transform_point3(origin + t * direction);
            if (0.0..=1.0).contains(&q.x) && (0.0..=1.0).contains(&q.z) {
                nearest = Some((t, i));
            }
        }
        let Some((t, i)) = nearest else { break };
        length += t;
        if length * depth_per_length > far {
            break;
        }
        path.push(i);
        let n = frame.mirrors[i].plane.xyz();
        origin += t * direction;
        direction -= 2.0 * n.dot(direction) * n;
    }
    path
}
