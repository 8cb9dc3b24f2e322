//! Conservative visibility for a planar reflector, in f64 and eye-relative world coordinates:
//! bounding spheres against the view frustum, against the mirror's portal (the pyramid from the
//! eye through the mirror's edges) and against the mirror plane, and the mirror's screen
//! rectangle. Every test may keep what is invisible, never drop what is visible, so a culled frame
//! draws the same pixels as an unculled one.

use glam::{DMat4, DVec3, DVec4};

use crate::teapot::Mesh;

/// A bounding sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: DVec3,
    pub radius: f64,
}

/// Relative slack added to every sphere: covers f32 rounding of vertices and matrices.
pub const SLACK: f64 = 1e-4;

impl Sphere {
    /// Around a mesh's vertices: the centre of their box, the largest distance from it.
    pub fn of_mesh(mesh: &Mesh) -> Sphere {
        let points = mesh
            .vertices
            .iter()
            .map(|v| glam::Vec3::from_array(v.position).as_dvec3());
        let (lo, hi) = points.clone().fold(
            (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        );
        if lo.x > hi.x {
            return Sphere {
                center: DVec3::ZERO,
                radius: 0.0,
            };
        }
        let center = (lo + hi) * 0.5;
        let radius = points.map(|p| p.distance(center)).fold(0.0, f64::max);
        Sphere {
            center,
            radius: radius * (1.0 + SLACK) + SLACK,
        }
    }

    /// The sphere under an affine transform: the centre mapped, the radius scaled by the largest
    /// axis stretch (the largest column length bounds the largest singular value only for
    /// orthogonal columns, so the Frobenius norm of the 3×3 part, which bounds it always, is used
    /// where the columns are not orthogonal).
    pub fn transformed(&self, m: DMat4) -> Sphere {
        let (x, y, z) = (
            m.x_axis.truncate(),
            m.y_axis.truncate(),
            m.z_axis.truncate(),
        );
        let orthogonal = |a: DVec3, b: DVec3| a.dot(b).abs() <= 1e-9 * a.length() * b.length();
        let stretch = if orthogonal(x, y) && orthogonal(y, z) && orthogonal(x, z) {
            x.length().max(y.length()).max(z.length())
        } else {
            (x.length_squared() + y.length_squared() + z.length_squared()).sqrt()
        };
        let center = m.transform_point3(self.center);
        Sphere {
            center,
            radius: self.radius * stretch * (1.0 + SLACK) + SLACK * center.length() * 1e-3,
        }
    }
}

/// An axis-aligned box in model space, (min, max).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Bounds {
    pub fn of_mesh(mesh: &Mesh) -> Bounds {
        let (lo, hi) = mesh.vertices.iter().fold(
            (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
            |(lo, hi), v| {
                let p = glam::Vec3::from_array(v.position).as_dvec3();
                (lo.min(p), hi.max(p))
            },
        );
        if lo.x > hi.x {
            return Bounds {
                lo: DVec3::ZERO,
                hi: DVec3::ZERO,
            };
        }
        Bounds { lo, hi }
    }

    /// The largest signed distance from `plane` (unit normal) of the box under `model`: the
    /// distance of the centre plus the half-axes' projections on the normal, exact for the
    /// transformed box (a parallelepiped).
    pub fn max_distance(&self, model: DMat4, plane: Plane) -> f64 {
        let n = plane.truncate();
        let centre = model.transform_point3((self.lo + self.hi) * 0.5);
        let half = (self.hi - self.lo) * 0.5;
        let reach = n.dot(model.x_axis.truncate()).abs() * half.x
            + n.dot(model.y_axis.truncate()).abs() * half.y
            + n.dot(model.z_axis.truncate()).abs() * half.z;
        n.dot(centre) + plane.w + reach * (1.0 + SLACK) + SLACK
    }
}

/// A plane `(n, d)` whose inside is `n·p + d ≥ 0`.
pub type Plane = DVec4;

/// Whether the sphere lies wholly outside any of the planes.
pub fn outside_any(planes: &[Plane], sphere: &Sphere) -> bool {
    planes.iter().any(|p| {
        let n = p.truncate();
        n.dot(sphere.center) + p.w < -sphere.radius * n.length()
    })
}

/// The six planes of Vulkan's clip volume (`−w ≤ x, y ≤ w`, `0 ≤ z ≤ w`) in the space that
/// `clip_from_world` maps from.
pub fn frustum_planes(clip_from_world: DMat4) -> [Plane; 6] {
    let m = clip_from_world.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2]
}

/// The four planes through the eye (the origin, eye-relative) and the mirror's edges, facing the
/// mirror's inside: what is seen through the mirror lies within all of them. Needs the eye off
/// the mirror's plane; `corners` in order around the quad.
pub fn portal_planes(corners: &[DVec3; 4]) -> [Plane; 4] {
    let centre = corners.iter().sum::<DVec3>() / 4.0;
    std::array::from_fn(|i| {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        let mut n = a.cross(b);
        if n.dot(centre) < 0.0 {
            n = -n;
        }
        n.extend(0.0)
    })
}

/// A rectangle of pixels, `x..x + width`, `y..y + height`, y down.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl PixelRect {
    /// This rectangle of a `from`-sized target on a `to`-sized one covering the same view (the
    /// texture method's reflection texture), rounded outward so that it keeps every pixel it
    /// covered.
    pub fn scaled(&self, from: (u32, u32), to: (u32, u32)) -> PixelRect {
        let axis = |start: u32, len: u32, from: u32, to: u32| {
            let s = to as f64 / from as f64;
            let lo = ((start as f64 * s).floor() as u32).min(to);
            let hi = (((start + len) as f64 * s).ceil() as u32).clamp(lo, to);
            (lo, hi - lo)
        };
        let (x, width) = axis(self.x, self.width, from.0, to.0);
        let (y, height) = axis(self.y, self.height, from.1, to.1);
        PixelRect {
            x,
            y,
            width,
            height,
        }
    }

    pub fn full(width: u32, height: u32) -> PixelRect {
        PixelRect {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    /// The pixels both rectangles cover; `None` where they share none.
    pub fn intersect(&self, other: &PixelRect) -> Option<PixelRect> {
        let x = self.x.max(other.x);
        let y = self.y.max(other.y);
        let right = (self.x + self.width).min(other.x + other.width);
        let bottom = (self.y + self.height).min(other.y + other.height);
        (right > x && bottom > y).then(|| PixelRect {
            x,
            y,
            width: right - x,
            height: bottom - y,
        })
    }

    pub fn area(&self) -> u64 {
        self.width as u64 * self.height as u64
    }
}

/// The pixels the polygon `corners` may cover on a `width × height` target: the polygon clipped to
/// the clip volume (Sutherland–Hodgman), projected, its bounding box widened by a pixel on every
/// side. `None` when nothing of it is in view.
pub fn screen_rect(
    clip_from_world: DMat4,
    corners: &[DVec3],
    width: u32,
    height: u32,
) -> Option<PixelRect> {
    let mut polygon: Vec<DVec4> = corners
        .iter()
        .map(|c| clip_from_world * c.extend(1.0))
        .collect();
    // The clip volume's planes as functions of a clip-space point.
    let planes: [fn(DVec4) -> f64; 6] = [
        |c| c.w + c.x,
        |c| c.w - c.x,
        |c| c.w + c.y,
        |c| c.w - c.y,
        |c| c.z,
        |c| c.w - c.z,
    ];
    for plane in planes {
        let mut kept = Vec::with_capacity(polygon.len() + 2);
        for i in 0..polygon.len() {
            let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
            let (da, db) = (plane(a), plane(b));
            if da >= 0.0 {
                kept.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                kept.push(a + (b - a) * (da / (da - db)));
            }
        }
        polygon = kept;
        if polygon.is_empty() {
            return None;
        }
    }
    let (mut lo, mut hi) = (glam::DVec2::splat(f64::MAX), glam::DVec2::splat(f64::MIN));
    for c in &polygon {
        let w = c.w.max(1e-300);
        let p = glam::DVec2::new(
            (c.x / w * 0.5 + 0.5) * width as f64,
            (c.y / w * 0.5 + 0.5) * height as f64,
        );
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let x0 = (lo.x.floor() - 1.0).clamp(0.0, width as f64) as u32;
    let y0 = (lo.y.floor() - 1.0).clamp(0.0, height as f64) as u32;
    let x1 = (hi.x.ceil() + 1.0).clamp(0.0, width as f64) as u32;
    let y1 = (hi.y.ceil() + 1.0).clamp(0.0, height as f64) as u32;
    (x1 > x0 && y1 > y0).then_some(PixelRect {
        x: x0,
        y: y0,
        width: x1 - x0,
        height: y1 - y0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(x: f64, y: f64, z: f64, r: f64) -> Sphere {
        Sphere {
            center: DVec3::new(x, y, z),
            radius: r,
        }
    }

    fn camera() -> DMat4 {
        crate::mirror::f64::vulkan_perspective(1.0, 1.5, 0.1, 50.0)
    }

    #[test]
    fn the_frustum_keeps_what_is_ahead_and_drops_what_is_behind() {
        let planes = frustum_planes(camera());
        assert!(!outside_any(&planes, &sphere(0.0, 0.0, -5.0, 0.5)));
        assert!(outside_any(&planes, &sphere(0.0, 0.0, 5.0, 0.5)));
        assert!(outside_any(&planes, &sphere(0.0, 0.0, -60.0, 0.5)));
        // Far to the side, but touching the left edge.
        let half_width = 5.0 * (0.5f64).tan() * 1.5;
        assert!(!outside_any(
            &planes,
            &sphere(-half_width - 0.4, 0.0, -5.0, 0.5)
        ));
        assert!(outside_any(
            &planes,
            &sphere(-half_width - 1.0, 0.0, -5.0, 0.5)
        ));
    }

    #[test]
    fn the_portal_keeps_what_is_seen_through_the_mirror() {
        // A 2×2 mirror one unit below the eye, seen from above.
        let corners = [
            DVec3::new(-1.0, -1.0, -1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(1.0, -1.0, -3.0),
            DVec3::new(-1.0, -1.0, -3.0),
        ];
        let planes = portal_planes(&corners);
        assert!(!outside_any(&planes, &sphere(0.0, -2.0, -4.0, 0.1)));
        assert!(outside_any(&planes, &sphere(0.0, -2.0, 4.0, 0.1)));
        assert!(outside_any(&planes, &sphere(5.0, -2.0, -4.0, 0.1)));
    }

    #[test]
    fn transformed_spheres_hold_every_transformed_point() {
        let mesh = crate::teapot::tessellate(4);
        let s = Sphere::of_mesh(&mesh);
        let m = DMat4::from_scale_rotation_translation(
            DVec3::new(0.5, 2.0, 1.0),
            glam::DQuat::from_rotation_y(0.7),
            DVec3::new(3.0, -1.0, 2.0),
        ) * DMat4::from_rotation_x(0.3);
        let t = s.transformed(m);
        for v in &mesh.vertices {
            let p = m.transform_point3(glam::Vec3::from_array(v.position).as_dvec3());
            assert!(p.distance(t.center) <= t.radius, "{p} outside {t:?}");
        }
    }

    #[test]
    fn the_box_distance_is_the_farthest_corner() {
        let mesh = crate::teapot::tessellate(3);
        let b = Bounds::of_mesh(&mesh);
        let m = DMat4::from_rotation_z(0.4) * DMat4::from_scale(DVec3::new(0.3, 0.5, 0.2));
        let plane = DVec4::new(0.0, 1.0, 0.0, 1.0);
        let farthest = mesh
            .vertices
            .iter()
            .map(|v| {
                m.transform_point3(glam::Vec3::from_array(v.position).as_dvec3())
                    .y
                    + 1.0
            })
            .fold(f64::MIN, f64::max);
        let d = b.max_distance(m, plane);
        assert!(
            d >= farthest && d < farthest + 0.5,
            "{d} against {farthest}"
        );
    }

    #[test]
    fn the_screen_rect_covers_the_projected_quad_and_vanishes_off_screen() {
        let corners = [
            DVec3::new(-1.0, -1.0, -2.0),
            DVec3::new(1.0, -1.0, -2.0),
            DVec3::new(1.0, -1.0, -4.0),
            DVec3::new(-1.0, -1.0, -4.0),
        ];
        let rect = screen_rect(camera(), &corners, 300, 200).expect("in view");
        for c in corners {
            let p = camera() * c.extend(1.0);
            let (x, y) = (
                (p.x / p.w * 0.5 + 0.5) * 300.0,
                (p.y / p.w * 0.5 + 0.5) * 200.0,
            );
            assert!(x >= rect.x as f64 && x <= (rect.x + rect.width) as f64);
            assert!(y >= rect.y as f64 && y <= (rect.y + rect.height) as f64);
        }
        let behind = corners.map(|c| DVec3::new(c.x, c.y, -c.z));
        assert_eq!(screen_rect(camera(), &behind, 300, 200), None);
    }
}
