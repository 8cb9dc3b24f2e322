//! Where a convex polygon lands on screen, computed from the scene's matrices alone: the tests'
//! independent account of the stencil mask (the ground quad's screen footprint).

use glam::{Mat4, Vec2, Vec3, Vec4};

/// A pixel's relation to the footprint, judged at its centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coverage {
    /// The centre is inside by more than the margin.
    Inside,
    /// Within the margin of an edge: coverage there depends on sample positions and rules.
    Edge,
    Outside,
}

/// The screen polygon (pixels, y down) of `corners` transformed by `clip_from_model`, clipped to
/// the near plane (z ≥ 0 in Vulkan's clip space).
pub fn screen_polygon(
    clip_from_model: Mat4,
    corners: &[Vec3],
    width: u32,
    height: u32,
) -> Vec<Vec2> {
    let clip: Vec<Vec4> = corners
        .iter()
        .map(|c| clip_from_model * c.extend(1.0))
        .collect();
    // Sutherland–Hodgman against z ≥ 0.
    let mut kept = Vec::new();
    for i in 0..clip.len() {
        let (a, b) = (clip[i], clip[(i + 1) % clip.len()]);
        if a.z >= 0.0 {
            kept.push(a);
        }
        if (a.z >= 0.0) != (b.z >= 0.0) {
            let t = a.z / (a.z - b.z);
            kept.push(a + (b - a) * t);
        }
    }
    kept.iter()
        .map(|c| {
            let ndc = c.truncate().truncate() / c.w.max(1e-12);
            Vec2::new(
                (ndc.x * 0.5 + 0.5) * width as f32,
                (ndc.y * 0.5 + 0.5) * height as f32,
            )
        })
        .collect()
}

/// Classifies every pixel of a `width × height` image against a convex screen polygon.
pub fn classify(polygon: &[Vec2], width: u32, height: u32, margin: f32) -> Vec<Coverage> {
    let mut out = vec![Coverage::Outside; (width * height) as usize];
    if polygon.len() < 3 {
        return out;
    }
    // Orientation of the polygon, so that "inside" is the positive side of every edge.
    let area: f32 = (0..polygon.len())
        .map(|i| polygon[i].perp_dot(polygon[(i + 1) % polygon.len()]))
        .sum();
    let sign = area.signum();
    let edges: Vec<(Vec2, Vec2)> = (0..polygon.len())
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
            (a, (b - a).normalize_or_zero() * sign)
        })
        .collect();
    for y in 0..height {
        for x in 0..width {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let distance = edges
                .iter()
                .map(|(a, d)| d.perp_dot(p - *a))
                .fold(f32::INFINITY, f32::min);
            out[(y * width + x) as usize] = if distance > margin {
                Coverage::Inside
            } else if distance < -margin {
                Coverage::Outside
            } else {
                Coverage::Edge
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_a_square() {
        let square = [
            Vec2::new(2.0, 2.0),
            Vec2::new(8.0, 2.0),
            Vec2::new(8.0, 8.0),
            Vec2::new(2.0, 8.0),
        ];
        let c = classify(&square, 10, 10, 0.25);
        assert_eq!(c[5 * 10 + 5], Coverage::Inside);
        assert_eq!(c[0], Coverage::Outside);
        assert_eq!(
            c.iter().filter(|&&k| k == Coverage::Inside).count(),
            36,
            "centres 2.5 … 7.5 in both axes"
        );
        // Reversed winding classifies the same.
        let mut reversed = square;
        reversed.reverse();
        assert_eq!(classify(&reversed, 10, 10, 0.25), c);
    }
}
