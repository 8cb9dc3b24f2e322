//! The math of a planar mirror: the reflection matrix, planes in eye space, and Lengyel's oblique
//! near-plane clipping in the form for Vulkan's clip space.
//!
//! Planes are 4-vectors `C = (n, d)`: a point `x` is on the plane when `C · (x, 1) = 0`, on its
//! positive side when `C · (x, 1) > 0`. A plane is a covector, so it maps from world to eye space
//! with the inverse transpose of the view matrix: `C_eye = V⁻ᵀ · C_world`
//! (because `C_eye · (V·x) = C_world · x` for every point `x`).
//!
//! # Oblique near plane (Lengyel 2005, rewritten for depth in 0..1)
//!
//! Vulkan's clip volume is `−w ≤ x ≤ w`, `−w ≤ y ≤ w`, `0 ≤ z ≤ w` (y down in framebuffer space,
//! which only the projection's second row sees). With `Mᵢ` the rows of the projection `P`, the near
//! plane is `M₃ · v ≥ 0` and the far plane `(M₄ − M₃) · v ≥ 0`. Replacing the third row by `a·C`
//! (`a > 0`) makes the near plane `C · v ≥ 0`: everything on the negative side of `C` is clipped.
//! The far plane becomes `(M₄ − a·C) · v ≥ 0`; Lengyel chooses `a` so that it passes through the
//! corner `Q` of the original view frustum that lies farthest on the positive side of `C`, which keeps
//! the new frustum as tight as possible around the old one (best depth precision). In clip space that
//! corner is `Q_clip = (sgn C′x, sgn C′y, 1, 1)` with `C′ = P⁻ᵀ · C`; in eye space `Q = P⁻¹ · Q_clip`,
//! where `M₄ · Q = 1` (`Q_clip.w`). The far plane through `Q` means `a = M₄·Q / (C·Q) = 1 / (C·Q)`:
//!
//! ```text
//! M₃′ = C / (C · Q)
//! ```
//!
//! OpenGL's clip volume `−w ≤ z ≤ w` gives instead `M₃′ = 2·C·(M₄·Q)/(C·Q) − M₄`, Lengyel's published
//! form; applying that one to a projection already remapped to 0..1 depth is the seed's mistake (see
//! the tests).
//!
//! Preconditions: the camera (the eye-space origin) is on the *negative* side of `C`,
//! `C · (0, 0, 0, 1) = d_eye < 0`, and `C · Q > 0`. For a mirror the kept side is the one *behind*
//! the mirror as seen from the camera: with the mirror's front normal `n` facing the camera, the clip
//! plane is `−(n, d)`, so reflected geometry beyond the mirror stays and the mirrored images of
//! objects below the mirror (which land in front of it) are clipped.

use glam::{DMat4, DVec3, DVec4, Mat4, Vec3, Vec4};

macro_rules! mirror_math {
    ($float:ty, $mat4:ty, $vec4:ty, $vec3:ty) => {
        /// The plane through `point` with unit normal `normal` (normalised here).
        pub fn plane_from_point_normal(point: $vec3, normal: $vec3) -> $vec4 {
            let n = normal.normalize();
            <$vec4>::new(n.x, n.y, n.z, -n.dot(point))
        }

        /// Scales a plane so that its normal has unit length; the plane is unchanged as a set.
        pub fn normalize_plane(plane: $vec4) -> $vec4 {
            plane / plane.truncate().length()
        }

        /// Signed distance of `point` to a plane with unit normal.
        pub fn signed_distance(plane: $vec4, point: $vec3) -> $float {
            plane.dot(point.extend(1.0))
        }

        /// Reflection through a plane: `R(x) = x − 2·(n·x + d)·n`, i.e. linear part `I − 2·n·nᵀ`
        /// and translation `−2·d·n`. `det R = −1`, `R·R = I`. For `y = −1` this equals the seed's
        /// `T(0, −1, 0)·S(1, −1, 1)·T(0, 1, 0)`.
        pub fn reflection_matrix(plane: $vec4) -> $mat4 {
            let p = normalize_plane(plane);
            let n = p.truncate();
            let d = p.w;
            <$mat4>::from_cols(
                <$vec4>::new(
                    1.0 - 2.0 * n.x * n.x,
                    -2.0 * n.x * n.y,
                    -2.0 * n.x * n.z,
                    0.0,
                ),
                <$vec4>::new(
                    -2.0 * n.y * n.x,
                    1.0 - 2.0 * n.y * n.y,
                    -2.0 * n.y * n.z,
                    0.0,
                ),
                <$vec4>::new(
                    -2.0 * n.z * n.x,
                    -2.0 * n.z * n.y,
                    1.0 - 2.0 * n.z * n.z,
                    0.0,
                ),
                <$vec4>::new(-2.0 * d * n.x, -2.0 * d * n.y, -2.0 * d * n.z, 1.0),
            )
        }

        /// Transforms a plane by the point transform `m` (world → eye with the view matrix):
        /// `m⁻ᵀ · plane`.
        pub fn transform_plane(m: $mat4, plane: $vec4) -> $vec4 {
            m.inverse().transpose() * plane
        }

        /// The far-frustum corner `Q` (eye space) that Lengyel's method puts on the new far plane:
        /// `P⁻¹ · (sgn C′x, sgn C′y, 1, 1)` with `C′ = P⁻ᵀ·C`.
        ///
        /// For a perspective projection (`x_c = P₀₀x + P₀₂z`, `y_c = P₁₁y + P₁₂z`,
        /// `z_c = P₂₂z + P₂₃`, `w_c = −z`) this is solved in closed form, as Lengyel's code does:
        /// `C′x = Cx/P₀₀`, `C′y = Cy/P₁₁` (so y-down flips the sign of y), and
        /// `Q = ((sx + P₀₂)/P₀₀, (sy + P₁₂)/P₁₁, −1, (1 + P₂₂)/P₂₃)`. A general 4×4 inverse
        /// in f32 loses digits when near and far are orders of magnitude apart; other matrices
        /// take that path all the same.
        pub fn oblique_far_corner(projection: $mat4, clip_plane_eye: $vec4) -> $vec4 {
            let p = projection;
            let perspective = p.x_axis.y == 0.0
                && p.y_axis.x == 0.0
                && p.x_axis.z == 0.0
                && p.y_axis.z == 0.0
                && p.x_axis.w == 0.0
                && p.y_axis.w == 0.0
                && p.z_axis.w == -1.0
                && p.w_axis.w == 0.0
                && p.w_axis.x == 0.0
                && p.w_axis.y == 0.0;
            if perspective {
                let sx = sign(clip_plane_eye.x) * sign(p.x_axis.x);
                let sy = sign(clip_plane_eye.y) * sign(p.y_axis.y);
                return <$vec4>::new(
                    (sx + p.z_axis.x) / p.x_axis.x,
                    (sy + p.z_axis.y) / p.y_axis.y,
                    -1.0,
                    (1.0 + p.z_axis.z) / p.w_axis.z,
                );
            }
            let inverse = projection.inverse();
            let plane_clip = inverse.transpose() * clip_plane_eye;
            inverse * <$vec4>::new(sign(plane_clip.x), sign(plane_clip.y), 1.0, 1.0)
        }

        /// Lengyel's oblique projection for Vulkan's 0..1 depth: `projection` with its third row
        /// replaced by `C / (C·Q)`, so that its near plane is `clip_plane_eye` (points with
        /// `C · v < 0` are clipped). Returns `None` when the preconditions fail: the camera is not
        /// strictly on the negative side of the plane, or `C·Q ≤ 0` (the plane does not cut the
        /// frustum's far end the way the method needs).
        pub fn oblique_projection(projection: $mat4, clip_plane_eye: $vec4) -> Option<$mat4> {
            if clip_plane_eye.w.is_nan() || clip_plane_eye.w >= 0.0 {
                return None;
            }
            let q = oblique_far_corner(projection, clip_plane_eye);
            let c_dot_q = clip_plane_eye.dot(q);
            if !c_dot_q.is_finite() || c_dot_q <= 0.0 {
                return None;
            }
            let row = clip_plane_eye / c_dot_q;
            let mut oblique = projection;
            oblique.x_axis.z = row.x;
            oblique.y_axis.z = row.y;
            oblique.z_axis.z = row.z;
            oblique.w_axis.z = row.w;
            Some(oblique)
        }

        /// Right-handed perspective projection for Vulkan: the camera looks down −z, depth maps
        /// near → 0 and far → 1, and clip-space y points down (framebuffer y), so the image is
        /// upright without a negative viewport height.
        pub fn vulkan_perspective(
            fov_y_radians: $float,
            aspect: $float,
            near: $float,
            far: $float,
        ) -> $mat4 {
            let f = 1.0 / (0.5 * fov_y_radians).tan();
            let range = far / (near - far);
            <$mat4>::from_cols(
                <$vec4>::new(f / aspect, 0.0, 0.0, 0.0),
                <$vec4>::new(0.0, -f, 0.0, 0.0),
                <$vec4>::new(0.0, 0.0, range, -1.0),
                <$vec4>::new(0.0, 0.0, near * range, 0.0),
            )
        }

        /// `‖m‖_F · ‖m⁻¹‖_F`, the Frobenius condition number (infinite for a singular matrix).
        pub fn frobenius_condition(m: $mat4) -> $float {
            let norm = |m: $mat4| {
                m.to_cols_array()
                    .iter()
                    .map(|v| v * v)
                    .sum::<$float>()
                    .sqrt()
            };
            let det = m.determinant();
            if det == 0.0 || !det.is_finite() {
                return <$float>::INFINITY;
            }
            norm(m) * norm(m.inverse())
        }

        /// Lengyel's sgn: ±1, and 0 for 0 (the corner between two sides is as good as either).
        fn sign(value: $float) -> $float {
            if value > 0.0 {
                1.0
            } else if value < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
    };
}

mirror_math!(f32, Mat4, Vec4, Vec3);

/// The same functions in f64, the reference the f32 ones are measured against.
pub mod f64 {
    use super::*;
    mirror_math!(f64, DMat4, DVec4, DVec3);
}

/// Whether clip-space position `clip` lies in Vulkan's clip volume (with a relative tolerance).
pub fn in_clip_volume(clip: Vec4, tolerance: f32) -> bool {
    let w = clip.w;
    let t = tolerance * w.abs();
    w > 0.0 && clip.x.abs() <= w + t && clip.y.abs() <= w + t && clip.z >= -t && clip.z <= w + t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_camera() -> (Mat4, Mat4) {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, -3.0), Vec3::Y);
        let projection = vulkan_perspective(65f32.to_radians(), 860.0 / 540.0, 0.1, 50.0);
        (view, projection)
    }

    #[test]
    fn reflection_matrix_matches_the_seed_composition() {
        let r = reflection_matrix(Vec4::new(0.0, 1.0, 0.0, 1.0));
        let seed = Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0))
            * Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0))
            * Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0));
        assert!(r.abs_diff_eq(seed, 1e-6), "{r:?} vs {seed:?}");
        assert!((r.determinant() + 1.0).abs() < 1e-6);
        assert!((r * r).abs_diff_eq(Mat4::IDENTITY, 1e-6));
    }

    #[test]
    fn reflection_of_a_tilted_plane_fixes_the_plane_and_flips_its_normal() {
        let plane = plane_from_point_normal(Vec3::new(0.3, -1.0, 2.0), Vec3::new(0.2, 1.0, -0.4));
        let r = reflection_matrix(plane);
        let on_plane = Vec3::new(0.3, -1.0, 2.0);
        assert!(r.transform_point3(on_plane).abs_diff_eq(on_plane, 1e-5));
        let above = Vec3::new(1.0, 2.0, -3.0);
        let mirrored = r.transform_point3(above);
        let d = signed_distance(plane, above);
        assert!((signed_distance(plane, mirrored) + d).abs() < 1e-5);
    }

    #[test]
    fn plane_transform_preserves_incidence() {
        let (view, _) = seed_camera();
        let plane = Vec4::new(0.0, -1.0, 0.0, -1.0);
        let plane_eye = transform_plane(view, plane);
        for p in [Vec3::new(1.0, -1.0, -3.0), Vec3::new(-2.0, 0.5, -7.0)] {
            let world = plane.dot(p.extend(1.0));
            let eye = plane_eye.dot(view * p.extend(1.0));
            assert!((world - eye).abs() < 1e-5);
        }
    }

    /// The oblique matrix keeps points on the positive side of the plane and clips the others;
    /// its x, y and w rows are those of the ordinary projection.
    #[test]
    fn oblique_projection_clips_below_the_plane_only() {
        let (view, projection) = seed_camera();
        // Keep y < −1: the reflected world behind the mirror.
        let plane_eye = transform_plane(view, Vec4::new(0.0, -1.0, 0.0, -1.0));
        let oblique = oblique_projection(projection, plane_eye).expect("camera above the mirror");
        for (x, y, z) in [(0.0, -1.2, -3.0), (0.5, -1.7, -3.5), (-0.4, -1.01, -2.5)] {
            let clip = oblique * view * Vec4::new(x, y, z, 1.0);
            assert!(
                in_clip_volume(clip, 1e-6),
                "({x}, {y}, {z}) must be kept: {clip:?}"
            );
        }
        for (x, y, z) in [(0.0, -0.99, -3.0), (0.5, -0.5, -3.5), (-0.4, 0.0, -2.5)] {
            let clip = oblique * view * Vec4::new(x, y, z, 1.0);
            assert!(clip.z < 0.0, "({x}, {y}, {z}) must be clipped: {clip:?}");
        }
        let p = projection.transpose();
        let o = oblique.transpose();
        assert_eq!(
            (p.x_axis, p.y_axis, p.w_axis),
            (o.x_axis, o.y_axis, o.w_axis)
        );
    }

    #[test]
    fn oblique_far_plane_passes_through_lengyels_corner() {
        let (view, projection) = seed_camera();
        let plane_eye = transform_plane(view, Vec4::new(0.0, -1.0, 0.0, -1.0));
        let oblique = oblique_projection(projection, plane_eye).unwrap();
        let q = oblique_far_corner(projection, plane_eye);
        let clip = oblique * q;
        assert!((clip.z - clip.w).abs() < 1e-4 * clip.w.abs(), "{clip:?}");
    }

    #[test]
    fn oblique_projection_refuses_a_camera_on_the_kept_side() {
        let (view, projection) = seed_camera();
        // Oriented towards the camera (the seed's C = (0, 1, 0, 1)): the camera is on the positive side.
        let plane_eye = transform_plane(view, Vec4::new(0.0, 1.0, 0.0, 1.0));
        assert!(oblique_projection(projection, plane_eye).is_none());
    }

    /// The seed's matrix: Lengyel's OpenGL code (third row = 2C/(C·Q) + (0, 0, 1, 0), Q from the
    /// OpenGL entries) applied to a projection with 0..1 depth, and the plane oriented towards the
    /// camera. It keeps nothing of the reflection: every reflected point (y ≤ −1) is clipped, while
    /// our matrix keeps all of them.
    #[test]
    fn the_seed_oblique_matrix_clips_the_whole_reflection_and_ours_does_not() {
        let (view, projection) = seed_camera();
        // The seed's projection is y-up (WebGPU); the flip does not change which points are kept.
        let mut p = projection;
        p.y_axis.y = -p.y_axis.y;
        let c = transform_plane(view, Vec4::new(0.0, 1.0, 0.0, 1.0));
        let m = p.to_cols_array(); // column-major, as in Lengyel's code
        let q = Vec4::new(
            (c.x.signum() + m[8]) / m[0],
            (c.y.signum() + m[9]) / m[5],
            -1.0,
            (1.0 + m[10]) / m[14],
        );
        let scaled = c * (2.0 / c.dot(q));
        let mut seed = p;
        seed.x_axis.z = scaled.x;
        seed.y_axis.z = scaled.y;
        seed.z_axis.z = scaled.z + 1.0;
        seed.w_axis.z = scaled.w;

        let ours_plane = transform_plane(view, Vec4::new(0.0, -1.0, 0.0, -1.0));
        let ours = oblique_projection(p, ours_plane).unwrap();
        let mut kept_by_seed = 0;
        let mut kept_by_ours = 0;
        let mut total = 0;
        for i in 0..=20 {
            for j in 0..=20 {
                // Reflected teapot points: x in ±0.4, y in −1.05 … −1.75, z around −3.
                let p_world = Vec4::new(
                    -0.4 + 0.04 * i as f32,
                    -1.05 - 0.035 * j as f32,
                    -3.0 + 0.02 * (i as f32 - 10.0),
                    1.0,
                );
                total += 1;
                kept_by_seed += in_clip_volume(seed * view * p_world, 0.0) as usize;
                kept_by_ours += in_clip_volume(ours * view * p_world, 0.0) as usize;
            }
        }
        assert_eq!(kept_by_seed, 0, "the seed's matrix keeps reflected points");
        assert_eq!(kept_by_ours, total, "our matrix clips reflected points");

        // Where the seed's near plane crosses the vertical line through the teapot (x = 0,
        // z = −3): well above the mirror, so the reflection pass keeps nothing of what it should.
        // (REFERENCE.md quotes y ≈ −0.6 for the seed's own evaluation; this reconstruction of
        // its code puts the line higher still, at y ≈ 0.31. Either way it is above y = −1.)
        let kept = |y: f32| in_clip_volume(seed * view * Vec4::new(0.0, y, -3.0, 1.0), 0.0);
        let (mut below, mut above) = (-1.0f32, 0.5f32);
        assert!(!kept(below) && kept(above));
        for _ in 0..40 {
            let mid = 0.5 * (below + above);
            if kept(mid) {
                above = mid;
            } else {
                below = mid;
            }
        }
        assert!(below > -0.7, "the seed's near plane crosses at y = {below}");
    }
}
