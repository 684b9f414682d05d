//! Direction laws of the collisions in ESMC, on the circle and on the sphere.
//!
//! A candidate's contact normal σ̂ follows the cosine law Θ(σ̂·ĝ)(σ̂·ĝ) of hard-sphere
//! collisions at fixed relative velocity g or, in the shift part of the Enskog kernel under
//! uniform shear, the density ∝ (−a σ̂_x σ̂_y)⁺ of the directions in which the contact shift
//! adds to the approach speed. Every sampler is exact. The uniform and Gaussian samplers,
//! which MD and the theory use as well, stay with [`Dimension`], as does the shear-plane
//! moment Q_d.

use glam::{DVec2, DVec3};
use rand::{Rng, RngExt};

use crate::dim::{Dim, Dimension, symmetric_unit};

/// The direction samplers of the ESMC collision kernel, for `Dim<2>` (disks) and `Dim<3>`
/// (spheres). It is a supertrait of [`Dimension`], so code generic over `Dim<D>: Dimension`
/// draws from it once it is in scope.
pub trait Samplers {
    /// A unit vector σ̂ with density ∝ Θ(σ̂·axis)(σ̂·axis) on the sphere (cosine-weighted
    /// about the unit vector `axis`): the direction law of hard-sphere collisions at fixed
    /// relative velocity. Exact.
    fn random_cosine_weighted<R: Rng + ?Sized>(
        axis: <Self as Dimension>::Vector,
        rng: &mut R,
    ) -> <Self as Dimension>::Vector
    where
        Self: Dimension;

    /// A vector w whose direction follows the law of [`Self::random_cosine_weighted`]
    /// about `g` (of length `g_length` > 0 and squared length `g_length_squared`), its
    /// length |w| > 0 and its squared length. The direction is left unnormalised, so that a
    /// caller can test on it before paying for the division, and can divide by |w|² in
    /// parallel with the square root.
    fn random_cosine_weighted_unnormalised<R: Rng + ?Sized>(
        g: <Self as Dimension>::Vector,
        g_length: f64,
        g_length_squared: f64,
        rng: &mut R,
    ) -> (<Self as Dimension>::Vector, f64, f64)
    where
        Self: Dimension;

    /// A unit vector σ̂ with density ∝ (sgn(`sign`) σ̂_x σ̂_y)⁺ on the circle or sphere: the
    /// directions in which the uniform-shear contact shift adds to the approach speed,
    /// weighted by how much. Exact; `sign` must not be zero.
    fn random_shear_weighted<R: Rng + ?Sized>(
        sign: f64,
        rng: &mut R,
    ) -> <Self as Dimension>::Vector
    where
        Self: Dimension;
}

/// (cos φ, sin φ) with density ∝ (sgn(`sign`) sin 2φ)⁺ in φ. With ψ = 2φ the density is
/// ∝ |sin ψ| on the half where sin ψ has the sign wanted, so cos ψ = cos 2φ is uniform on
/// (−1, 1); φ and φ + π share it, and one of them is taken at random.
#[inline]
fn shear_azimuth<R: Rng + ?Sized>(sign: f64, rng: &mut R) -> (f64, f64) {
    let cos_2phi = symmetric_unit(rng);
    let cos = (0.5 * (1.0 + cos_2phi)).sqrt();
    let sin = (0.5 * (1.0 - cos_2phi)).sqrt();
    let turn = if rng.random::<bool>() { 1.0 } else { -1.0 };
    (turn * cos, turn * sin.copysign(sign))
}

impl Samplers for Dim<2> {
    /// On the circle the angle θ to the axis has density cos θ/2 on (−π/2, π/2), so
    /// sin θ is uniform on (−1, 1).
    #[inline]
    fn random_cosine_weighted<R: Rng + ?Sized>(axis: DVec2, rng: &mut R) -> DVec2 {
        Self::random_cosine_weighted_unnormalised(axis, 1.0, 1.0, rng).0
    }

    /// The rotation by θ (sin θ uniform on (−1, 1)) applied to g itself, which keeps its
    /// length.
    #[inline]
    fn random_cosine_weighted_unnormalised<R: Rng + ?Sized>(
        g: DVec2,
        g_length: f64,
        g_length_squared: f64,
        rng: &mut R,
    ) -> (DVec2, f64, f64) {
        let sin = symmetric_unit(rng);
        let cos = (1.0 - sin * sin).sqrt();
        (g * cos + g.perp() * sin, g_length, g_length_squared)
    }

    /// σ̂_x σ̂_y = sin 2φ/2, so φ has density ∝ (sgn(`sign`) sin 2φ)⁺: cos 2φ is uniform on
    /// (−1, 1), and φ or φ + π is taken at random.
    #[inline]
    fn random_shear_weighted<R: Rng + ?Sized>(sign: f64, rng: &mut R) -> DVec2 {
        let (cos, sin) = shear_azimuth(sign, rng);
        DVec2::new(cos, sin)
    }
}

impl Samplers for Dim<3> {
    /// The normalised sum of the axis and a uniform unit vector is cosine-distributed
    /// about the axis (Lambert's law by Archimedes' theorem: the sum's polar cosine c has
    /// density 2c on [0, 1]). The unit vector is Marsaglia's, with both coordinates of a
    /// try from one random word (32 bits each: a grid of 2^-31, far below any statistical
    /// resolution), since this sampler sits in the collision loop of ESMC.
    #[inline]
    fn random_cosine_weighted<R: Rng + ?Sized>(axis: DVec3, rng: &mut R) -> DVec3 {
        let (w, length, _) = Self::random_cosine_weighted_unnormalised(axis, 1.0, 1.0, rng);
        // One division instead of three.
        w * (1.0 / length)
    }

    /// |g| times the sum of the axis and Marsaglia's unit vector, as in
    /// [`Self::random_cosine_weighted`]: g + |g| û.
    #[inline]
    fn random_cosine_weighted_unnormalised<R: Rng + ?Sized>(
        g: DVec3,
        g_length: f64,
        _g_length_squared: f64,
        rng: &mut R,
    ) -> (DVec3, f64, f64) {
        const SCALE: f64 = 1.0 / (1u64 << 31) as f64;
        loop {
            let x = rng.next_u64();
            let u = f64::from((x >> 32) as u32) * SCALE - 1.0;
            let v = f64::from(x as u32) * SCALE - 1.0;
            let s = u * u + v * v;
            if s < 1.0 {
                let root = 2.0 * (1.0 - s).sqrt() * g_length;
                let w = g + DVec3::new(u * root, v * root, (1.0 - 2.0 * s) * g_length);
                let len2 = w.length_squared();
                if len2 > 1e-20 * g_length * g_length {
                    return (w, len2.sqrt(), len2);
                }
            }
        }
    }

    /// σ̂_x σ̂_y = sin²θ sin 2φ/2 separates: φ follows the law of the circle, and μ = cos θ
    /// has density ∝ sin²θ = 1 − μ² (the measure sin θ dθ = dμ takes one sine), which is the
    /// law of the median of three uniforms on (−1, 1).
    #[inline]
    fn random_shear_weighted<R: Rng + ?Sized>(sign: f64, rng: &mut R) -> DVec3 {
        let (a, b, c) = (
            symmetric_unit(rng),
            symmetric_unit(rng),
            symmetric_unit(rng),
        );
        let mu = a.min(b).max(a.max(b).min(c));
        let sin_theta = (1.0 - mu * mu).sqrt();
        let (cos, sin) = shear_azimuth(sign, rng);
        DVec3::new(cos * sin_theta, sin * sin_theta, mu)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Mean and standard error of `f` over `n` draws.
    fn moment(n: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let x = f();
            sum += x;
            sum2 += x * x;
        }
        let mean = sum / n as f64;
        (mean, ((sum2 / n as f64 - mean * mean) / n as f64).sqrt())
    }

    #[test]
    fn cosine_law_samplers_follow_lambert() {
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let n = 200_000;
        // 3D: the polar cosine c has density 2c on [0, 1], so E c = 2/3 and E c² = 1/2.
        let g = DVec3::new(0.3, -1.2, 0.7);
        let axis = g.normalize();
        for (k, expected) in [(1, 2.0 / 3.0), (2, 0.5)] {
            let (plain, e1) = moment(n, || {
                Dim::<3>::random_cosine_weighted(axis, &mut rng)
                    .dot(axis)
                    .powi(k)
            });
            let (scaled, e2) = moment(n, || {
                let (w, length, length2) = Dim::<3>::random_cosine_weighted_unnormalised(
                    g,
                    g.length(),
                    g.length_squared(),
                    &mut rng,
                );
                assert_relative_eq!(w.length(), length, max_relative = 1e-12);
                assert_relative_eq!(w.length_squared(), length2, max_relative = 1e-12);
                (w.dot(axis) / length).powi(k)
            });
            assert!((plain - expected).abs() < 5.0 * e1, "{k}: {plain}");
            assert!((scaled - expected).abs() < 5.0 * e2, "{k}: {scaled}");
        }
        // 2D: the angle θ to the axis has density cos θ/2, so E cos θ = π/4 and
        // E sin²θ = 1/3.
        let g = DVec2::new(-0.4, 0.9);
        let axis = g.normalize();
        let (cos, e_cos) = moment(n, || {
            let (w, length, length2) = Dim::<2>::random_cosine_weighted_unnormalised(
                g,
                g.length(),
                g.length_squared(),
                &mut rng,
            );
            assert_relative_eq!(w.length(), length, max_relative = 1e-12);
            assert_relative_eq!(w.length_squared(), length2, max_relative = 1e-12);
            w.dot(axis) / length
        });
        let (sin2, e_sin2) = moment(n, || {
            let n = Dim::<2>::random_cosine_weighted(axis, &mut rng);
            n.perp_dot(axis).powi(2)
        });
        assert!(
            (cos - core::f64::consts::FRAC_PI_4).abs() < 5.0 * e_cos,
            "{cos}"
        );
        assert!((sin2 - 1.0 / 3.0).abs() < 5.0 * e_sin2, "{sin2}");
    }
}
