//! Long ESMC validation runs, `#[ignore]`d; their output is reported in docs/validation.md.
//!
//! ```text
//! cargo test --release --test esmc_validation -- --ignored --nocapture --test-threads 1
//! ```

use granular_rheology::prelude::*;
use granular_rheology::theory;

fn elastic_report<const D: usize>(mix: &DiscreteMixture<D>) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    let config = EsmcConfig {
        particles: 20_000,
        replicas: 8,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(200.0)
        .windows(20);
    Esmc::<D, SmoothInelastic, HomogeneousCooling>::run_replicas(
        mix,
        HomogeneousCooling,
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap()
}

/// α = 1, a = 0: p/(nT) against the Enskog equation of state of binary mixtures, within
/// 3 standard errors and 0.5 %.
#[test]
#[ignore = "long"]
fn equation_of_state_of_binary_mixtures() {
    let cases: Vec<(usize, f64, f64, f64, f64)> = vec![
        (2, 0.2, 4.0, 1.5, 0.5),
        (2, 0.4, 4.0, 2.0, 0.5),
        (3, 0.2, 4.0, 2.0, 0.5),
        (3, 0.3, 1.0, 2.0, 0.25),
    ];
    for (d, phi, mass_ratio, size_ratio, x1) in cases {
        let (measured, expected) = if d == 2 {
            let mix = DiscreteMixture::<2>::binary()
                .mass_ratio(mass_ratio)
                .size_ratio(size_ratio)
                .mole_fraction(x1)
                .packing_fraction(phi)
                .build()
                .unwrap();
            (
                elastic_report(&mix).rheology.compressibility,
                theory::elastic_compressibility::<2>(&mix).unwrap(),
            )
        } else {
            let mix = DiscreteMixture::<3>::binary()
                .mass_ratio(mass_ratio)
                .size_ratio(size_ratio)
                .mole_fraction(x1)
                .packing_fraction(phi)
                .build()
                .unwrap();
            (
                elastic_report(&mix).rheology.compressibility,
                theory::elastic_compressibility::<3>(&mix).unwrap(),
            )
        };
        let deviation = measured.mean / expected - 1.0;
        println!(
            "| {d} | {phi} | {mass_ratio} | {size_ratio} | {x1} | {measured} | {expected:.6} | {:+.3} % |",
            100.0 * deviation
        );
        assert!((measured.mean - expected).abs() < 3.0 * measured.std_error + 1e-12);
        assert!(deviation.abs() < 0.005);
    }
}

/// Scaled homogeneous cooling state: T1/T2, ζ* and the cumulants against the theory
/// module's Maxwellian and first-Sonine predictions.
#[test]
#[ignore = "long"]
fn cooling_state_against_theory() {
    fn case<const D: usize>(mass_ratio: f64, size_ratio: f64, alpha: f64, phi: f64)
    where
        Dim<D>: Dimension,
    {
        let mix = DiscreteMixture::<D>::binary()
            .mass_ratio(mass_ratio)
            .size_ratio(size_ratio)
            .restitution(alpha)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let config = EsmcConfig {
            particles: 20_000,
            replicas: 8,
            ..EsmcConfig::default()
        };
        let plan = RunPlan::steady_state()
            .warm_up(100.0)
            .measure(200.0)
            .windows(20);
        let r = Esmc::<D, SmoothInelastic, HomogeneousCooling>::run_replicas(
            &mix,
            HomogeneousCooling,
            SmoothInelastic,
            config,
            &plan,
        )
        .unwrap()
        .rheology;
        let state = theory::cooling_state::<D>(&mix).unwrap();
        let maxwell = state.rheology();
        let sonine = state.sonine_rheology().unwrap();
        println!(
            "| {D} | {mass_ratio} | {size_ratio} | {alpha} | {phi} | {} | {:.5} | {:.5} | {} | {:.5} | {:.5} | {} / {} | {:.4} / {:.4} |",
            r.temperature_ratio,
            maxwell.temperature_ratio.mean,
            sonine.temperature_ratio.mean,
            r.reduced_cooling_rate,
            maxwell.reduced_cooling_rate.mean,
            sonine.reduced_cooling_rate.mean,
            r.kurtosis[0].unwrap(),
            r.kurtosis[1].unwrap(),
            sonine.kurtosis[0].unwrap().mean,
            sonine.kurtosis[1].unwrap().mean,
        );
        // The Maxwellian approximation is good to about 1 % in T1/T2 and 3 % in ζ here.
        assert!((r.temperature_ratio.mean / maxwell.temperature_ratio.mean - 1.0).abs() < 0.02);
        assert!(
            (r.reduced_cooling_rate.mean / maxwell.reduced_cooling_rate.mean - 1.0).abs() < 0.05
        );
    }
    case::<2>(4.0, 1.0, 0.9, 0.2);
    case::<2>(4.0, 1.0, 0.75, 0.2);
    case::<2>(10.0, 1.0, 0.75, 0.1);
    case::<3>(4.0, 1.0, 0.7, 0.1);
    case::<3>(4.0, 2.0, 0.9, 0.2);
    case::<3>(4.0, 1.0, 0.5, 0.1);
}

/// Steady USF at the paper's states: energy balance, signs of P^k_xy and P^c_xy, and the
/// reduced rheology at two shear rates and initial temperatures.
#[test]
#[ignore = "long"]
fn steady_shear_balance_and_invariance() {
    fn case<const D: usize>(phi: f64, alpha: f64) -> Rheology
    where
        Dim<D>: Dimension,
    {
        let mix = DiscreteMixture::<D>::binary()
            .mass_ratio(4.0)
            .restitution(alpha)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let mut out = Vec::new();
        for (rate, t0, seed) in [(1.0, None, 1), (50.0, Some(1e-3), 2)] {
            let config = EsmcConfig {
                particles: 20_000,
                replicas: 8,
                initial_temperature: t0,
                seed,
                ..EsmcConfig::default()
            };
            let plan = RunPlan::steady_state()
                .warm_up(200.0)
                .measure(200.0)
                .windows(20);
            let report = Esmc::<D>::run_replicas(
                &mix,
                UniformShear::new(rate).unwrap(),
                SmoothInelastic,
                config,
                &plan,
            )
            .unwrap();
            let p = report.reduced_pressure_tensor;
            let r = report.rheology;
            println!(
                "| {D} | {phi} | {alpha} | {rate} | {} | {} | {} | {} | {} | {:.4} | {:.4} |",
                r.reduced_viscosity.unwrap(),
                r.reduced_temperature.unwrap(),
                r.reduced_pressure.unwrap(),
                r.temperature_ratio,
                r.energy_balance.unwrap(),
                p.kinetic.get(0, 1),
                p.collisional.get(0, 1),
            );
            let balance = r.energy_balance.unwrap();
            assert!((balance.mean - 1.0).abs() < 3.0 * balance.std_error + 2e-3);
            assert!(p.kinetic.get(0, 1) < 0.0 && p.collisional.get(0, 1) < 0.0);
            out.push(r);
        }
        for (a, b) in [
            (out[0].reduced_viscosity, out[1].reduced_viscosity),
            (out[0].reduced_temperature, out[1].reduced_temperature),
            (out[0].reduced_pressure, out[1].reduced_pressure),
            (
                Some(out[0].temperature_ratio),
                Some(out[1].temperature_ratio),
            ),
        ] {
            assert!(a.unwrap().agrees_with(&b.unwrap(), 4.0), "{a:?} vs {b:?}");
        }
        out.remove(0)
    }
    case::<2>(0.05, 0.9);
    case::<2>(0.2, 0.9);
    case::<2>(0.2, 0.75);
    case::<3>(0.1, 0.7);
    case::<3>(0.1, 0.9);
}

/// Stepped scheme against the exact scheme as dt shrinks; the bias is reported against dt.
#[test]
#[ignore = "long"]
fn stepped_scheme_bias_against_time_step() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let run = |scheme: Scheme, seed: u64| {
        let config = EsmcConfig {
            particles: 20_000,
            replicas: 8,
            scheme,
            seed,
            ..EsmcConfig::default()
        };
        let plan = RunPlan::steady_state()
            .warm_up(150.0)
            .measure(200.0)
            .windows(20);
        let started = std::time::Instant::now();
        let report = Esmc::<2>::run_replicas(
            &mix,
            UniformShear::new(1.0).unwrap(),
            SmoothInelastic,
            config,
            &plan,
        )
        .unwrap();
        (report.rheology, started.elapsed().as_secs_f64())
    };
    let (exact, exact_seconds) = run(Scheme::Exact, 10);
    println!(
        "| exact | {} | {} | {} | {} | {exact_seconds:.1} |",
        exact.reduced_viscosity.unwrap(),
        exact.reduced_temperature.unwrap(),
        exact.reduced_pressure.unwrap(),
        exact.temperature_ratio
    );
    for (k, dt) in [0.5, 0.2, 0.1, 0.05, 0.02].into_iter().enumerate() {
        let (r, seconds) = run(Scheme::Stepped { dt }, 20 + k as u64);
        let rel = |a: Option<Estimate>, b: Option<Estimate>| {
            100.0 * (a.unwrap().mean / b.unwrap().mean - 1.0)
        };
        println!(
            "| {dt} | {} ({:+.2} %) | {} ({:+.2} %) | {} ({:+.2} %) | {} ({:+.2} %) | {seconds:.1} |",
            r.reduced_viscosity.unwrap(),
            rel(r.reduced_viscosity, exact.reduced_viscosity),
            r.reduced_temperature.unwrap(),
            rel(r.reduced_temperature, exact.reduced_temperature),
            r.reduced_pressure.unwrap(),
            rel(r.reduced_pressure, exact.reduced_pressure),
            r.temperature_ratio,
            rel(Some(r.temperature_ratio), Some(exact.temperature_ratio)),
        );
        if dt <= 0.05 {
            let (a, b) = (
                r.reduced_viscosity.unwrap(),
                exact.reduced_viscosity.unwrap(),
            );
            assert!(a.agrees_with(&b, 4.0), "dt = {dt}: {a} vs {b}");
        }
    }
}

/// The rheology of one run's report, as (name, estimate) pairs of the quantities whose
/// errors are checked.
fn checked(r: &Rheology) -> Vec<(&'static str, Estimate)> {
    vec![
        ("mu", r.reduced_viscosity.unwrap()),
        ("theta", r.reduced_temperature.unwrap()),
        ("pi", r.reduced_pressure.unwrap()),
        ("t1_t2", r.temperature_ratio),
        ("p_over_nt", r.compressibility),
        ("zeta", r.reduced_cooling_rate),
    ]
}

/// 100 single-replica runs of the paper's 2D state with `rheology`'s default lengths (100 +
/// 400 collisions per particle, 40 windows): the scatter of their means matches the errors
/// they report within three times the ratio's own uncertainty (1/√198 ≈ 0.071), and few of
/// them lie beyond two error bars (4.6 % for exact errors, about 6 % for errors of some
/// twenty degrees of freedom).
#[test]
#[ignore = "long: 100 runs"]
fn single_replica_error_bars_are_calibrated() {
    use granular_rheology::observe::calibration;
    use rayon::prelude::*;
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(400.0)
        .windows(40);
    let reports: Vec<Vec<(&str, Estimate)>> = (1..=100u64)
        .into_par_iter()
        .map(|seed| {
            let config = EsmcConfig {
                particles: 20_000,
                replicas: 1,
                seed,
                ..EsmcConfig::default()
            };
            let shear = UniformShear::new(1.0).unwrap();
            let r = Esmc::<2>::run_replicas(&mix, shear, SmoothInelastic, config, &plan).unwrap();
            checked(&r.rheology)
        })
        .collect();
    for (index, (name, _)) in reports[0].iter().enumerate() {
        let estimates: Vec<Estimate> = reports.iter().map(|r| r[index].1).collect();
        let c = calibration(&estimates).unwrap();
        println!("{name}: {c}");
        assert!(c.agrees(3.0), "{name}: {c:?}");
        assert!(c.beyond_two < 0.15, "{name}: {c:?}");
    }
}
