//! Fresnel-weighted blending of the ground (`--fresnel`): the reflection's weight follows
//! Schlick's approximation (1994) of the Fresnel reflectance,
//! `F(θ) = F0 + (1 − F0)(1 − cos θ)⁵`, θ the angle between the view ray and the mirror's normal,
//! so that the reflection strengthens toward glancing angles as a real glossy floor's does.
//! `F0`, the reflectance at normal incidence, is `1 − alpha`: the ground alpha becomes the
//! texture's weight seen straight on, and its weight at θ is `1 − F(θ)`.
//!
//! The shaders (`shaders/ground.frag`, `shaders/scene.wgsl`) compute the same per fragment, in
//! f32; the reference computes it per ray, in f64.

/// The texture's weight over the reflection at a view ray making `cos_theta` with the mirror's
/// normal (either side), for ground alpha `alpha`: `alpha` itself without Fresnel weighting.
pub fn ground_alpha(alpha: f64, fresnel: bool, cos_theta: f64) -> f64 {
    if !fresnel {
        return alpha;
    }
    let f0 = 1.0 - alpha;
    let reflectance = f0 + (1.0 - f0) * (1.0 - cos_theta.abs().min(1.0)).powi(5);
    1.0 - reflectance
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_on_it_is_alpha_and_at_grazing_the_mirror_alone() {
        assert_eq!(ground_alpha(0.5, false, 0.1), 0.5);
        assert!((ground_alpha(0.5, true, 1.0) - 0.5).abs() < 1e-12);
        assert!(ground_alpha(0.5, true, 0.0).abs() < 1e-12);
        assert!((ground_alpha(0.5, true, -1.0) - 0.5).abs() < 1e-12);
        // 60° from the normal: F = 0.5 + 0.5 · 0.5⁵.
        let expected = 1.0 - (0.5 + 0.5 * 0.5f64.powi(5));
        assert!((ground_alpha(0.5, true, 0.5) - expected).abs() < 1e-12);
        // Monotone: the texture fades toward grazing.
        let a: Vec<f64> = (0..=10)
            .map(|i| ground_alpha(0.7, true, i as f64 / 10.0))
            .collect();
        assert!(a.windows(2).all(|w| w[0] <= w[1]), "{a:?}");
    }
}
