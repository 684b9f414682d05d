//! The unit-vector samplers are exactly uniform: zero mean, second moments I/d, and no bias
//! toward poles (the z component of a uniform point on the sphere is uniform on [-1, 1], the
//! angle on the circle is uniform on [0, 2π)). Tolerances are 5 standard errors of the sample
//! estimates, so a correct sampler fails with probability below 1e-5 per check.

use granular_rheology::esmc::sampling::Samplers;
use granular_rheology::prelude::*;
use rand::SeedableRng;
use rand_pcg::Pcg64;

const SAMPLES: usize = 400_000;

fn moments<const D: usize>(seed: u64) -> ([f64; 3], [[f64; 3]; 3])
where
    Dim<D>: Dimension,
{
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut mean = [0.0; 3];
    let mut second = [[0.0; 3]; 3];
    for _ in 0..SAMPLES {
        let n = Dim::<D>::random_unit(&mut rng);
        assert!((n.length_squared() - 1.0).abs() < 1e-14);
        for k in 0..D {
            mean[k] += n[k] / SAMPLES as f64;
            for l in 0..D {
                second[k][l] += n[k] * n[l] / SAMPLES as f64;
            }
        }
    }
    (mean, second)
}

#[allow(clippy::needless_range_loop)]
fn check_moments<const D: usize>()
where
    Dim<D>: Dimension,
{
    let (mean, second) = moments::<D>(7);
    let d = D as f64;
    // Var(n_k) = 1/d; Var(n_k²) = E n⁴ − 1/d² ≤ 1; Var(n_k n_l) = E n_k² n_l² ≤ 1/d.
    let se_mean = (1.0 / d / SAMPLES as f64).sqrt();
    let se_second = (1.0 / SAMPLES as f64).sqrt();
    for k in 0..D {
        assert!(mean[k].abs() < 5.0 * se_mean, "mean[{k}] = {}", mean[k]);
        for l in 0..D {
            let expected = if k == l { 1.0 / d } else { 0.0 };
            assert!(
                (second[k][l] - expected).abs() < 5.0 * se_second,
                "second[{k}][{l}] = {}",
                second[k][l]
            );
        }
    }
}

#[test]
fn circle_sampler_has_isotropic_moments() {
    check_moments::<2>();
}

#[test]
fn sphere_sampler_has_isotropic_moments() {
    check_moments::<3>();
}

/// Chi-square test of a histogram against a uniform distribution; with 20 bins (19 degrees of
/// freedom) the 1e-5 upper quantile is about 53.
fn chi_square_uniform(values: impl Iterator<Item = f64>, lo: f64, hi: f64) -> f64 {
    const BINS: usize = 20;
    let mut counts = [0usize; BINS];
    let mut total = 0;
    for v in values {
        let b = (((v - lo) / (hi - lo)) * BINS as f64).floor() as usize;
        counts[b.min(BINS - 1)] += 1;
        total += 1;
    }
    let expected = total as f64 / BINS as f64;
    counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum()
}

#[test]
fn sphere_sampler_has_no_pole_bias() {
    let mut rng = Pcg64::seed_from_u64(11);
    let z: Vec<f64> = (0..SAMPLES)
        .map(|_| Dim::<3>::random_unit(&mut rng).z)
        .collect();
    let chi2 = chi_square_uniform(z.iter().copied(), -1.0, 1.0);
    assert!(chi2 < 53.0, "chi2 = {chi2}");
    let azimuth = z.len(); // also test the azimuth of the same sampler
    let mut rng = Pcg64::seed_from_u64(12);
    let phi = (0..azimuth).map(|_| {
        let n = Dim::<3>::random_unit(&mut rng);
        n.y.atan2(n.x)
    });
    let chi2 = chi_square_uniform(phi, -core::f64::consts::PI, core::f64::consts::PI);
    assert!(chi2 < 53.0, "azimuth chi2 = {chi2}");
}

#[test]
fn circle_sampler_has_uniform_angle() {
    let mut rng = Pcg64::seed_from_u64(13);
    let angles = (0..SAMPLES).map(|_| {
        let n = Dim::<2>::random_unit(&mut rng);
        n.y.atan2(n.x)
    });
    let chi2 = chi_square_uniform(angles, -core::f64::consts::PI, core::f64::consts::PI);
    assert!(chi2 < 53.0, "chi2 = {chi2}");
}

/// A biased sampler (normalised uniform cube) must fail the same test, or the test is blind.
#[test]
fn pole_bias_would_be_detected() {
    use rand::RngExt;
    let mut rng = Pcg64::seed_from_u64(14);
    let biased = (0..SAMPLES).map(|_| {
        let v = glam::DVec3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
        );
        let v = v / v.length();
        v.y.atan2(v.x)
    });
    let chi2 = chi_square_uniform(biased, -core::f64::consts::PI, core::f64::consts::PI);
    assert!(chi2 > 53.0, "chi2 = {chi2}");
}

#[test]
fn gaussian_sampler_has_unit_variance() {
    let mut rng = Pcg64::seed_from_u64(15);
    let mut sum = 0.0;
    let mut sum_sq = 0.0;
    for _ in 0..SAMPLES {
        let g = Dim::<3>::random_gaussian(&mut rng);
        sum += g.x + g.y + g.z;
        sum_sq += g.length_squared();
    }
    let n = 3.0 * SAMPLES as f64;
    assert!((sum / n).abs() < 5.0 / n.sqrt());
    // Var of g² is 2.
    assert!((sum_sq / n - 1.0).abs() < 5.0 * (2.0 / n).sqrt());
}

/// Mean of the values and its standard error.
fn mean_and_error(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut count, mut sum, mut sum2) = (0.0, 0.0, 0.0);
    for x in values {
        count += 1.0;
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / count;
    (mean, ((sum2 / count - mean * mean) / count).sqrt())
}

/// The shear-plane moment Q_d = ∫ dσ̂ (σ̂_x σ̂_y)⁺ against S_d E[(σ̂_x σ̂_y)⁺] over uniform
/// directions.
fn check_shear_moment<const D: usize>()
where
    Dim<D>: Dimension,
{
    let mut rng = Pcg64::seed_from_u64(11);
    let (mean, error) = mean_and_error((0..SAMPLES).map(|_| {
        let n = Dim::<D>::random_unit(&mut rng);
        (n[0] * n[1]).max(0.0)
    }));
    let (estimate, error) = (mean * Dim::<D>::SOLID_ANGLE, error * Dim::<D>::SOLID_ANGLE);
    assert!(
        (estimate - Dim::<D>::SHEAR_MOMENT).abs() < 5.0 * error,
        "{D}D: {estimate} ± {error} against {}",
        Dim::<D>::SHEAR_MOMENT
    );
}

#[test]
fn shear_moments_match_uniform_directions() {
    check_shear_moment::<2>();
    check_shear_moment::<3>();
}

/// A named moment of a direction law: its function and its expected mean.
type MomentCase<const D: usize> = (&'static str, f64, fn(&VecD<D>) -> f64);

/// Directions with density ∝ (sgn σ̂_x σ̂_y)⁺: unit length, on the right side, and with the
/// moments of that density computed by hand. With σ̂_x σ̂_y = sin 2φ/2 (circle) or
/// sin²θ sin 2φ/2 (sphere): E|σ̂_x σ̂_y| = ∫(σ̂_x σ̂_y)²⁺/Q_d = π/8 (circle), π/10 (sphere);
/// E[σ̂_x²] = E[σ̂_y²] = 1/2 (circle), 2/5 (sphere); E[σ̂_z²] = 1/5.
fn check_shear_weighted<const D: usize>(sign: f64)
where
    Dim<D>: Dimension,
{
    let mut rng = Pcg64::seed_from_u64(if sign > 0.0 { 5 } else { 6 });
    let draws: Vec<VecD<D>> = (0..SAMPLES)
        .map(|_| Dim::<D>::random_shear_weighted(sign, &mut rng))
        .collect();
    for n in &draws {
        assert!((n.length_squared() - 1.0).abs() < 1e-14);
        assert!(n[0] * n[1] * sign >= 0.0, "{D}D: {n:?} on the wrong side");
    }
    let product = if D == 2 {
        core::f64::consts::PI / 8.0
    } else {
        core::f64::consts::PI / 10.0
    };
    let in_plane = if D == 2 { 0.5 } else { 0.4 };
    let mut cases: Vec<MomentCase<D>> = vec![
        ("|x y|", product, |n| (n[0] * n[1]).abs()),
        ("x²", in_plane, |n| n[0] * n[0]),
        ("y²", in_plane, |n| n[1] * n[1]),
    ];
    if D == 3 {
        cases.push(("z²", 0.2, |n| n[D - 1] * n[D - 1]));
    }
    for (name, expected, f) in cases {
        let (mean, error) = mean_and_error(draws.iter().map(f));
        assert!(
            (mean - expected).abs() < 5.0 * error,
            "{D}D sign {sign}: E[{name}] = {mean} ± {error}, expected {expected}"
        );
    }
}

#[test]
fn shear_weighted_directions_follow_their_density() {
    for sign in [1.0, -1.0] {
        check_shear_weighted::<2>(sign);
        check_shear_weighted::<3>(sign);
    }
}
