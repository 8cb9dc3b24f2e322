//! Property tests of the oblique projection over cameras, fields of view, depth ranges and mirror
//! planes, in f64 (the reference) and in f32 (what the GPU gets).
//!
//! Guarantees, and why:
//! - Exactness of the side test: `z′ = a·(C·v)` with `a = 1/(C·Q) > 0`, so the new near plane is
//!   the mirror plane itself. In f64 every point farther than a relative margin of 1e-9 from the
//!   plane (distance over the point's distance from the eye, plus the eye's from the plane) is on
//!   the right side of the near plane; in f32 the margin is 1e-3 for well-conditioned matrices
//!   (ρ ≤ 2⁸, the only ones `Auto` uses): f32 carries 24 bits and ρ amplifies its rounding by up
//!   to 8 of them.
//! - The f32 matrix, computed in f32 from eye-relative f32 inputs, is within 8ε·(1 + κ·) of the
//!   largest entry of the f64 one, κ· the condition number of the dot product C·Q; depths along a
//!   ray computed in f32 are ordered up to their own forward error bound.
//! - The far plane: `z′/w = (C′·v_ndc)/(C′·Q_clip)` is at most 1 over the clip cube when
//!   `C′_z ≥ 0`, since `Q_clip` maximises `C′` there. `C′_z ≥ 0` holds whenever kept points lie
//!   farther along the view than the mirror, the mirror's case; otherwise a kept point near the
//!   original near plane can fall beyond the new far plane, and the test says where.
//! - Depth along a view ray is `a·(C·d)/(−d_z) + a·C_w/(−d_z·s)`: with `C_w < 0` it increases
//!   with the distance `s`, so it is monotonic on every ray.

use glam::{DMat4, DVec3, DVec4, Mat4, Vec4};
use planar_reflector::mirror;
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Case {
    eye: DVec3,
    forward: DVec3,
    fov_degrees: f64,
    aspect: f64,
    near: f64,
    far: f64,
    /// The mirror's front plane (n, d), the eye on its positive side.
    plane: DVec4,
}

fn unit(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin())
}

fn cases() -> impl Strategy<Value = Case> {
    (
        (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64),
        (0.0..std::f64::consts::TAU, 0.05..3.09f64),
        (10.0..150.0f64, 0.5..2.5f64),
        (-4.0..4.0f64, 1.0..7.0f64),
        (0.0..std::f64::consts::TAU, 0.0..std::f64::consts::PI),
        -2.0..1.0f64,
    )
        .prop_map(
            |(eye, (yaw, pitch), (fov, aspect), (log_near, log_ratio), (nt, np), log_height)| {
                let eye = DVec3::new(eye.0, eye.1, eye.2);
                let normal = unit(nt, np);
                // The plane a height 10^log_height behind the eye along its normal.
                let height = 10f64.powf(log_height);
                let point = eye - normal * height;
                let near = 10f64.powf(log_near);
                Case {
                    eye,
                    forward: unit(yaw, pitch),
                    fov_degrees: fov,
                    aspect,
                    near,
                    far: near * 10f64.powf(log_ratio),
                    plane: DVec4::new(normal.x, normal.y, normal.z, -normal.dot(point)),
                }
            },
        )
}

struct Setup {
    projection: DMat4,
    oblique: DMat4,
    keep_eye: DVec4,
    rho: f64,
}

fn setup(c: &Case) -> Option<Setup> {
    let up = if c.forward.y.abs() < 0.99 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let view = DMat4::look_at_rh(c.eye, c.eye + c.forward, up);
    let projection =
        mirror::f64::vulkan_perspective(c.fov_degrees.to_radians(), c.aspect, c.near, c.far);
    let keep_eye = mirror::f64::transform_plane(view, -c.plane);
    let oblique = mirror::f64::oblique_projection(projection, keep_eye)?;
    let rho =
        mirror::f64::frobenius_condition(oblique) / mirror::f64::frobenius_condition(projection);
    Some(Setup {
        projection,
        oblique,
        keep_eye,
        rho,
    })
}

/// A point inside the original frustum from normalised device coordinates.
fn frustum_point(s: &Setup, ndc: (f64, f64, f64)) -> DVec4 {
    let v = s.projection.inverse() * DVec4::new(ndc.0, ndc.1, ndc.2, 1.0);
    v / v.w
}

fn relative_distance(s: &Setup, v: DVec4) -> f64 {
    let n = s.keep_eye.truncate().length();
    s.keep_eye.dot(v) / n / (v.truncate().length() + (s.keep_eye.w / n).abs())
}

/// The view ray through `xy` (NDC), or through a point halfway to the frustum's far corner on
/// the kept side (Lengyel's `Q`, kept wherever an oblique matrix exists), then halfway again, up
/// to 24 times, until some of the ray lies inside the frustum farther than `margin` (relative
/// distance) on the kept side: its direction (eye space, `z = −1`) and that part's distances.
fn kept_ray(s: &Setup, xy: (f64, f64), margin: f64) -> Option<(DVec3, (f64, f64))> {
    let q = s.projection * mirror::f64::oblique_far_corner(s.projection, s.keep_eye);
    let corner = (q.x / q.w, q.y / q.w);
    (0..24).find_map(|k| {
        let t = 0.5f64.powi(k);
        let xy = (
            corner.0 + t * (xy.0 - corner.0),
            corner.1 + t * (xy.1 - corner.1),
        );
        kept_segment(s, xy, margin)
    })
}

/// The distances (along the view axis) at which the ray through `xy` is inside the frustum and
/// farther than `margin` on the kept side, with the ray's direction; `None` where there are none.
fn kept_segment(s: &Setup, xy: (f64, f64), margin: f64) -> Option<(DVec3, (f64, f64))> {
    let (near, far) = (
        frustum_point(s, (xy.0, xy.1, 0.0)),
        frustum_point(s, (xy.0, xy.1, 1.0)),
    );
    let direction = far.truncate() / -far.z;
    // `relative_distance(s·direction) > margin` is `a·s > b`, from its definition.
    let n = s.keep_eye.truncate().length();
    let a = s.keep_eye.truncate().dot(direction) / n - margin * direction.length();
    let b = (margin * s.keep_eye.w.abs() - s.keep_eye.w) / n;
    let (mut low, mut high) = (-near.z, -far.z);
    if a > 0.0 {
        low = low.max(b / a);
    } else if a < 0.0 {
        high = high.min(b / a);
    } else if b >= 0.0 {
        return None;
    }
    (low < high).then_some((direction, (low, high)))
}

fn clip_z_over_w(m: DMat4, v: DVec4) -> (f64, f64) {
    let c = m * v;
    (c.z, c.w)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, max_global_rejects: 1_000_000, ..ProptestConfig::default() })]

    #[test]
    fn near_plane_is_the_mirror_in_f64(c in cases(), ndc in (-1.0..1.0f64, -1.0..1.0f64, 0.0..1.0f64)) {
        let s = setup(&c);
        // About a quarter of the generated cameras admit no oblique matrix (22.7 % in a re-run of
        // the generator): they are rejected, not counted, so every property checks 512 cases that
        // have one.
        prop_assume!(s.is_some());
        let s = s.expect("assumed above");
        let v = frustum_point(&s, ndc);
        let side = relative_distance(&s, v);
        prop_assume!(side.abs() > 1e-9);
        let (z, w) = clip_z_over_w(s.oblique, v);
        prop_assert!(w > 0.0);
        prop_assert_eq!(z >= 0.0, side > 0.0, "side {} z {} w {}", side, z, w);
        // Rows 1, 2 and 4 are the original's: x and y clipping is unchanged.
        let (p, o) = (s.projection.transpose(), s.oblique.transpose());
        prop_assert_eq!((p.x_axis, p.y_axis, p.w_axis), (o.x_axis, o.y_axis, o.w_axis));
    }

    #[test]
    fn kept_points_are_inside_the_far_plane_when_the_mirror_lies_ahead(
        c in cases(),
        ndc in (-1.0..1.0f64, -1.0..1.0f64, 0.0..1.0f64),
    ) {
        let s = setup(&c);
        // About a quarter of the generated cameras admit no oblique matrix (22.7 % in a re-run of
        // the generator): they are rejected, not counted, so every property checks 512 cases that
        // have one.
        prop_assume!(s.is_some());
        let s = s.expect("assumed above");
        let plane_clip = s.projection.inverse().transpose() * s.keep_eye;
        prop_assume!(plane_clip.z >= 0.0);
        let v = frustum_point(&s, ndc);
        prop_assume!(relative_distance(&s, v) > 1e-9);
        let (z, w) = clip_z_over_w(s.oblique, v);
        prop_assert!(z / w <= 1.0 + 1e-9, "depth {}", z / w);
        prop_assert!(z / w >= 0.0);
    }

    /// Monotonic exactly in f64; in f32 up to the forward error bound of the product and the
    /// division, `8ε·(Σ|M₃ᵢvᵢ| + |depth|·Σ|M₄ᵢvᵢ|)/|w|`: where the terms of `M₃·v` cancel, f32
    /// cannot order depths closer than that, and neither can the GPU. The points lie on the kept
    /// side by construction ([`kept_ray`]): every case must check a pair of them (all 33 did in
    /// 20 000 cases).
    #[test]
    fn depth_is_monotonic_along_view_rays(
        c in cases(),
        xy in (-1.0..1.0f64, -1.0..1.0f64),
    ) {
        let s = setup(&c);
        // About a quarter of the generated cameras admit no oblique matrix (22.7 % in a re-run of
        // the generator): they are rejected, not counted, so every property checks 512 cases that
        // have one.
        prop_assume!(s.is_some());
        let s = s.expect("assumed above");
        prop_assume!(s.rho <= 256.0);
        let ray = kept_ray(&s, xy, 2e-3);
        // No ray keeps more than the margin only where the kept side barely reaches the far
        // corner (18 of 20 000 cases).
        prop_assume!(ray.is_some());
        let (direction, (near, far)) = ray.expect("assumed above");
        let oblique32 = s.oblique.as_mat4();
        let rows = oblique32.transpose();
        let (mut last64, mut last32, mut last_bound) = (f64::NEG_INFINITY, f32::NEG_INFINITY, 0.0f64);
        let mut checked = 0;
        for i in 0..=32 {
            // Geometric steps: the segment can span seven decades, and depth changes most near.
            let distance = near * (far / near).powf(i as f64 / 32.0);
            let v = (direction * distance).extend(1.0);
            if relative_distance(&s, v) <= 1e-3 {
                continue;
            }
            checked += 1;
            let (z, w) = clip_z_over_w(s.oblique, v);
            prop_assert!(z / w >= last64, "f64 depth {} after {}", z / w, last64);
            last64 = z / w;
            let v32 = v.as_vec4();
            let clip = oblique32 * v32;
            let depth = clip.z / clip.w;
            let magnitude = |row: Vec4| (row * v32).abs().to_array().iter().map(|&x| x as f64).sum::<f64>();
            let bound = 8.0 * f32::EPSILON as f64
                * (magnitude(rows.z_axis) + (depth as f64).abs() * magnitude(rows.w_axis))
                / (clip.w as f64).abs();
            prop_assert!(
                depth as f64 >= last32 as f64 - bound - last_bound,
                "f32 depth {} after {} (bound {})", depth, last32, bound + last_bound
            );
            if depth > last32 {
                last32 = depth;
                last_bound = bound;
            }
        }
        prop_assert!(checked >= 2, "{} points on the kept side, no pair to order", checked);
    }

    #[test]
    fn f32_matrix_agrees_with_f64_and_classifies_beyond_the_margin(
        c in cases(),
        ndc in (-1.0..1.0f64, -1.0..1.0f64, 0.0..1.0f64),
    ) {
        let s = setup(&c);
        // About a quarter of the generated cameras admit no oblique matrix (22.7 % in a re-run of
        // the generator): they are rejected, not counted, so every property checks 512 cases that
        // have one.
        prop_assume!(s.is_some());
        let s = s.expect("assumed above");
        prop_assume!(s.rho <= 256.0);
        // The f32 pipeline on f32 inputs made as `FrameState` makes them: the world re-centred
        // on the eye, so the plane's offset is the eye's height above it, not a difference of
        // two large numbers (without that, f32 loses log₂(|eye|/height) bits of it).
        let (view32, keep32) = eye_relative_f32(&c);
        let projection = s.projection.as_mat4();
        let keep64 = mirror::f64::transform_plane(view32.as_dmat4(), keep32.as_dvec4());
        let reference = mirror::f64::oblique_projection(projection.as_dmat4(), keep64);
        // The rounded inputs can move a case across Lengyel's precondition C·Q > 0.
        prop_assume!(reference.is_some());
        let reference = reference.unwrap();
        let q = mirror::f64::oblique_far_corner(projection.as_dmat4(), keep64);
        let kappa_dot = (keep64 * q).abs().element_sum() / keep64.dot(q).abs();
        // Where C·Q is within f32's rounding of zero (the kept side barely reaches the far
        // corner), f32 cannot tell whether Lengyel's preconditions hold.
        prop_assume!(kappa_dot < 1e5);
        let keep_eye: Vec4 = mirror::transform_plane(view32, keep32);
        let oblique = mirror::oblique_projection(projection, keep_eye);
        prop_assert!(oblique.is_some(), "f32 lost the oblique matrix (κ· {})", kappa_dot);
        let oblique: Mat4 = oblique.unwrap();
        prop_assert!(oblique.is_finite());
        let scale = reference.to_cols_array().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let error = (oblique.as_dmat4() - reference)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        // Entry-wise, relative to the largest entry. The third row is C/(C·Q), and C·Q cancels:
        // its condition number κ· = Σ|CᵢQᵢ| / |C·Q| multiplies the rounding. Bound:
        // 8ε·(1 + κ·) of the largest entry (the worst of 50 000 random cases was 1.9ε·(1 + κ·)).
        let bound = 8.0 * f32::EPSILON as f64 * (1.0 + kappa_dot) * scale;
        prop_assert!(error <= bound, "error {} > {} (κ· {}, ρ {})", error, bound, kappa_dot, s.rho);
        let v = frustum_point(&s, ndc);
        let side = relative_distance(&s, v);
        prop_assume!(side.abs() > 1e-3);
        let clip = oblique * v.as_vec4();
        prop_assert_eq!(clip.z >= 0.0, side > 0.0, "side {} clip {:?}", side, clip);
    }
}

/// The f32 inputs as `FrameState` makes them: the view's rotation alone (the world re-centred on
/// the eye) and the clip plane's offset taken relative to the eye in f64.
fn eye_relative_f32(c: &Case) -> (Mat4, Vec4) {
    let up = if c.forward.y.abs() < 0.99 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let rotation = DMat4::look_at_rh(DVec3::ZERO, c.forward, up);
    let keep = -c.plane;
    let relative = DVec4::new(keep.x, keep.y, keep.z, keep.w + keep.truncate().dot(c.eye));
    (rotation.as_mat4(), relative.as_vec4())
}
