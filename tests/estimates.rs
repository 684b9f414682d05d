//! Error bars: blocking and the Γ-method on correlated AR(1) series, whose variance of the
//! mean is known in closed form, replica averaging, and the jackknife for ratios.

use granular_rheology::observe::{BlockAverager, Estimate, jackknife};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// x_t = φ x_{t−1} + e_t with unit-variance e_t, started in the stationary distribution.
fn ar1(phi: f64, len: usize, seed: u64) -> Vec<f64> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut x: f64 = StandardNormal.sample(&mut rng);
    x /= (1.0 - phi * phi).sqrt();
    (0..len)
        .map(|_| {
            let e: f64 = StandardNormal.sample(&mut rng);
            x = phi * x + e;
            x
        })
        .collect()
}

/// Exact variance of the mean of N stationary AR(1) values.
fn ar1_variance_of_mean(phi: f64, n: usize) -> f64 {
    let n = n as f64;
    let var_x = 1.0 / (1.0 - phi * phi);
    var_x / n
        * ((1.0 + phi) / (1.0 - phi) - 2.0 * phi * (1.0 - phi.powf(n)) / (n * (1.0 - phi).powi(2)))
}

#[test]
fn blocking_recovers_the_ar1_variance_of_the_mean() {
    let phi = 0.9;
    let len = 1 << 17;
    let runs = 48;
    let exact = ar1_variance_of_mean(phi, len);
    let mut mean_sq_error = 0.0;
    let mut naive = 0.0;
    for seed in 0..runs {
        let mut b = BlockAverager::new();
        for x in ar1(phi, len, seed) {
            b.push(x);
        }
        let e = b.estimate();
        mean_sq_error += e.std_error.powi(2) / runs as f64;
        naive += b.levels()[0].std_error.powi(2) / runs as f64;
    }
    // Each blocking estimate of the variance has a relative error of about √(2/B) with
    // B ≥ 64 blocks, so the average of 48 has ≈ 2.5 %; allow 4 standard errors plus the
    // O(τ/B) bias of finite blocks (≈ 2 %).
    let ratio = mean_sq_error / exact;
    assert!(
        (ratio - 1.0).abs() < 0.12,
        "blocking/exact variance = {ratio}"
    );
    // Ignoring the correlation underestimates the variance by (1 − φ)/(1 + φ) ≈ 1/19.
    assert!(naive / exact < 0.1, "naive/exact = {}", naive / exact);
}

#[test]
fn blocking_error_bars_cover_the_truth() {
    // Coverage: the true mean 0 lies within 2 standard errors in about 95 % of runs.
    let phi = 0.8;
    let runs = 200;
    let mut covered = 0;
    for seed in 0..runs {
        let mut b = BlockAverager::new();
        for x in ar1(phi, 1 << 14, 1000 + seed) {
            b.push(x);
        }
        let e = b.estimate();
        if e.mean.abs() < 2.0 * e.std_error {
            covered += 1;
        }
    }
    // Binomial(200, 0.95): mean 190, sd 3.1; accept 176 and more (4.5 sd).
    assert!(covered >= 176, "covered {covered} of {runs}");
}

#[test]
fn replica_average_matches_known_scatter() {
    // Means of independent unit normals: the standard error is 1/√R.
    let mut rng = Pcg64::seed_from_u64(5);
    let values: Vec<f64> = (0..10_000)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let e = Estimate::from_independent(&values);
    assert!((e.std_error - 0.01).abs() < 0.0005, "{e:?}");
    assert!(e.mean.abs() < 5.0 * 0.01);
    let replicas: Vec<Estimate> = values.chunks(100).map(Estimate::from_independent).collect();
    let combined = Estimate::from_replicas(&replicas);
    assert_eq!(combined.samples, 100);
    assert!((combined.std_error - 0.01).abs() < 0.0025, "{combined:?}");
}

#[test]
fn jackknife_ratio_error_matches_the_delta_method() {
    // Samples (x, y) with x ~ N(2, 1), y ~ N(4, 1) independent: the ratio of means x̄/ȳ has
    // variance ≈ (1/M)(σx²/μy² + μx² σy²/μy⁴) = (1/M)(1/16 + 4/256).
    let mut rng = Pcg64::seed_from_u64(9);
    let m = 4000;
    let samples: Vec<(f64, [f64; 2])> = (0..m)
        .map(|_| {
            let x: f64 = StandardNormal.sample(&mut rng);
            let y: f64 = StandardNormal.sample(&mut rng);
            (1.0, [2.0 + x, 4.0 + y])
        })
        .collect();
    let combine = |s: &[(f64, &[f64; 2])]| {
        let w: f64 = s.iter().map(|p| p.0).sum();
        [
            s.iter().map(|p| p.0 * p.1[0]).sum::<f64>() / w,
            s.iter().map(|p| p.0 * p.1[1]).sum::<f64>() / w,
        ]
    };
    let e = jackknife(&samples, combine, |a| a[0] / a[1]);
    let expected = ((1.0 / 16.0 + 4.0 / 256.0) / m as f64).sqrt();
    assert!(
        (e.std_error / expected - 1.0).abs() < 0.1,
        "{} vs {expected}",
        e.std_error
    );
    assert!((e.mean - 0.5).abs() < 5.0 * expected);
}

/// A window of a sheared 2D binary state whose shear stress and temperatures carry the
/// fluctuations `(s, t)`.
fn window(s: f64, t: f64) -> granular_rheology::WindowSample<2> {
    use granular_rheology::{PressureTensor, Tensor};
    let p = Tensor([[1.0 + 0.02 * t, -0.4 - 0.01 * s], [-0.4 - 0.01 * s, 0.9]]);
    granular_rheology::WindowSample {
        duration: 1.0,
        shear_rate: 1.0,
        number_density: 0.25,
        mole_fractions: vec![0.5, 0.5],
        pressure: PressureTensor {
            kinetic: p,
            collisional: p.scaled(0.5),
        },
        partial_temperatures: vec![1.1 + 0.01 * t, 0.9 + 0.01 * t],
        cooling_power: 0.3 + 0.01 * s,
        speed_moments: vec![[2.2, 9.7], [1.8, 6.5]],
        collision_frequency: 1.0,
        spin: None,
    }
}

#[test]
fn rheology_from_correlated_window_series_is_calibrated() {
    use granular_rheology::{ReducedUnits, Rheology};
    let units = ReducedUnits {
        mass: 1.0,
        diameter: 1.0,
        material_density: 1.0,
        dimension: 2,
    };
    // 300 runs of 40 windows whose fluctuations are AR(1) with φ = 0.6, τ_int = 2: a run's
    // windows are correlated over about four of them, as those of a default ESMC run.
    let runs = 300;
    let (mut mu, mut series_err2, mut independent_err2) = (Vec::new(), 0.0, 0.0);
    for run in 0..runs {
        let s = ar1(0.6, 40, 1000 + run);
        let t = ar1(0.6, 40, 5000 + run);
        let windows: Vec<_> = s.iter().zip(&t).map(|(&s, &t)| window(s, t)).collect();
        let series = Rheology::from_series(&units, &[&windows]).unwrap();
        let independent = Rheology::from_samples(&units, &windows).unwrap();
        let (a, b) = (
            series.reduced_viscosity.unwrap(),
            independent.reduced_viscosity.unwrap(),
        );
        assert_eq!(a.mean, b.mean);
        mu.push(a.mean);
        series_err2 += a.std_error.powi(2);
        independent_err2 += b.std_error.powi(2);
    }
    let scatter = Estimate::from_independent(&mu).std_error * (runs as f64).sqrt();
    let n = runs as f64;
    // The ratio's statistical error is 1/√(2 × 299) ≈ 4 %; ±13 % is over three of it.
    let calibrated = scatter / (series_err2 / n).sqrt();
    assert!(
        (calibrated - 1.0).abs() < 0.13,
        "Γ-method: scatter/error = {calibrated}"
    );
    // Taken as independent, the windows' error is about √(2τ_int) = 2 times too small.
    let naive = scatter / (independent_err2 / n).sqrt();
    println!("scatter/error: Γ-method {calibrated:.3}, independent windows {naive:.3}");
    assert!(naive > 1.6, "independent windows: scatter/error = {naive}");
}

#[test]
fn windows_of_zero_duration_are_left_out() {
    use granular_rheology::{ReducedUnits, Rheology};
    let units = ReducedUnits {
        mass: 1.0,
        diameter: 1.0,
        material_density: 1.0,
        dimension: 2,
    };
    let s = ar1(0.6, 20, 77);
    let t = ar1(0.6, 20, 78);
    let windows: Vec<_> = s.iter().zip(&t).map(|(&s, &t)| window(s, t)).collect();
    // An empty window, as a solver would close between two targets that one step passed:
    // its rates are 0/0.
    let mut empty = window(0.0, 0.0);
    empty.duration = 0.0;
    empty.pressure = empty.pressure.scaled(f64::NAN);
    empty.cooling_power = f64::NAN;
    let mut with_empty = windows.clone();
    with_empty.insert(7, empty.clone());
    with_empty.push(empty);
    let (a, b) = (
        Rheology::from_series(&units, &[&windows]).unwrap(),
        Rheology::from_series(&units, &[&with_empty]).unwrap(),
    );
    assert_eq!(a.reduced_viscosity, b.reduced_viscosity);
    assert_eq!(a.energy_balance, b.energy_balance);
    let (c, d) = (
        Rheology::from_samples(&units, &windows).unwrap(),
        Rheology::from_samples(&units, &with_empty).unwrap(),
    );
    assert_eq!(c.reduced_viscosity, d.reduced_viscosity);
}
