//! ESMC at the edges of its range: strong and weak dissipation, extreme mass and size ratios,
//! trace species, dense packings and extreme shear rates. Each run must end with finite
//! results that pass the steady energy balance, or with a clear error; none may hang.

use granular_rheology::prelude::*;

fn run<const D: usize>(mix: &DiscreteMixture<D>, rate: f64, particles: usize) -> Result<Rheology>
where
    Dim<D>: Dimension,
{
    let plan = RunPlan::steady_state()
        .warm_up(60.0)
        .measure(20.0)
        .windows(8);
    run_with(mix, rate, particles, &plan)
}

fn run_with<const D: usize>(
    mix: &DiscreteMixture<D>,
    rate: f64,
    particles: usize,
    plan: &RunPlan,
) -> Result<Rheology>
where
    Dim<D>: Dimension,
{
    let config = EsmcConfig {
        particles,
        replicas: 2,
        ..EsmcConfig::default()
    };
    Ok(
        Esmc::<D>::run_replicas(mix, UniformShear::new(rate)?, SmoothInelastic, config, plan)?
            .rheology,
    )
}

fn assert_sane(label: &str, r: &Rheology) {
    for (name, e) in [
        ("mu", r.reduced_viscosity.unwrap()),
        ("theta", r.reduced_temperature.unwrap()),
        ("Pi", r.reduced_pressure.unwrap()),
        ("T1/T2", r.temperature_ratio),
        ("p/(nT)", r.compressibility),
    ] {
        assert!(e.mean.is_finite() && e.mean > 0.0, "{label}: {name} = {e}");
        assert!(e.std_error.is_finite(), "{label}: {name} = {e}");
    }
    let balance = r.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 4.0 * balance.std_error + 0.01,
        "{label}: energy balance {balance}"
    );
}

#[test]
fn strong_and_weak_dissipation() {
    for alpha in [0.2, 0.5, 0.99] {
        let mix = DiscreteMixture::<3>::binary()
            .mass_ratio(4.0)
            .restitution(alpha)
            .packing_fraction(0.1)
            .build()
            .unwrap();
        // Near α = 1 the temperature relaxes over ~1/(1 − α²) collision times: 60
        // collisions per particle of warm-up then leave a drift (NotSteady for some seeds),
        // and 20 of measurement are shorter than the temperature's correlation time, which
        // makes the windows' error bars too small for the energy balance.
        let plan = if alpha > 0.95 {
            RunPlan::steady_state()
                .warm_up(300.0)
                .measure(200.0)
                .windows(8)
        } else {
            RunPlan::steady_state()
                .warm_up(60.0)
                .measure(20.0)
                .windows(8)
        };
        let label = format!("alpha = {alpha}");
        assert_sane(&label, &run_with(&mix, 1.0, 2000, &plan).unwrap());
    }
}

#[test]
fn extreme_mass_and_size_ratios() {
    for (mass_ratio, size_ratio) in [(1e-2, 1.0), (1e2, 1.0), (1.0, 0.2), (1.0, 5.0), (1e2, 5.0)] {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(mass_ratio)
            .size_ratio(size_ratio)
            .restitution(0.8)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let label = format!("m1/m2 = {mass_ratio}, s1/s2 = {size_ratio}");
        assert_sane(&label, &run(&mix, 1.0, 2000).unwrap());
    }
}

#[test]
fn trace_species() {
    for x1 in [0.001, 0.999] {
        let mix = DiscreteMixture::<3>::binary()
            .mass_ratio(4.0)
            .mole_fraction(x1)
            .restitution(0.8)
            .packing_fraction(0.1)
            .build()
            .unwrap();
        // 4000 particles leave 4 of the trace species: enough for a valid, noisy run.
        assert_sane(&format!("x1 = {x1}"), &run(&mix, 1.0, 4000).unwrap());
    }
}

#[test]
fn dense_packings() {
    let mix3 = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.45)
        .build()
        .unwrap();
    assert_sane("3D phi = 0.45", &run(&mix3, 1.0, 2000).unwrap());
    let mix2 = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.6)
        .build()
        .unwrap();
    assert_sane("2D phi = 0.6", &run(&mix2, 1.0, 2000).unwrap());
}

/// The reduced rheology does not depend on the shear rate, over nine decades.
#[test]
fn reduced_results_do_not_depend_on_the_shear_rate() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let reference = run(&mix, 1.0, 2000).unwrap();
    for rate in [1e-6, 1e3] {
        let r = run(&mix, rate, 2000).unwrap();
        assert_sane(&format!("a = {rate}"), &r);
        let (a, b) = (
            r.reduced_temperature.unwrap(),
            reference.reduced_temperature.unwrap(),
        );
        assert!(a.agrees_with(&b, 5.0), "a = {rate}: theta {a} vs {b}");
    }
}

#[test]
fn elastic_shear_reports_not_steady_and_bad_rates_are_rejected() {
    let mix = DiscreteMixture::<2>::binary()
        .restitution(1.0)
        .build()
        .unwrap();
    assert!(matches!(run(&mix, 1.0, 500), Err(Error::NotSteady { .. })));
    assert!(matches!(
        UniformShear::new(f64::NAN),
        Err(Error::OutOfRange {
            name: "shear_rate",
            ..
        })
    ));
}

#[test]
fn zero_replicas_are_rejected_by_name() {
    let mix = DiscreteMixture::<2>::binary().build().unwrap();
    let config = EsmcConfig {
        particles: 200,
        replicas: 0,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state().warm_up(1.0).measure(1.0).windows(1);
    let result = Esmc::<2>::run_replicas(
        &mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        config,
        &plan,
    );
    assert!(
        matches!(
            result,
            Err(Error::OutOfRange {
                name: "replicas",
                ..
            })
        ),
        "{:?}",
        result.err()
    );
}

#[test]
fn epochs_longer_than_windows_leave_no_empty_window() {
    // Epochs of 50 mean free times against windows of a tenth of a collision per particle:
    // one epoch passes many window targets, and the windows it leaves empty are dropped.
    let mix = DiscreteMixture::<2>::binary()
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    for (epoch, windows) in [(50.0, 40), (1.0, 4000)] {
        let config = EsmcConfig {
            particles: 500,
            epoch,
            ..EsmcConfig::default()
        };
        // Four collisions per particle after a warm-up of one or a few long epochs are not
        // steady (the measured heating is some 10 % off the cooling), which the driver's
        // balance check reports; this test is about the windows, not the state.
        let plan = RunPlan::steady_state()
            .warm_up(20.0)
            .measure(4.0)
            .windows(windows)
            .require_steady(false);
        let report = Esmc::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config)
            .unwrap()
            .run(&plan, &mut ())
            .unwrap();
        assert!(report.windows.iter().all(|w| w.duration > 0.0));
        let mu = report.rheology.reduced_viscosity.unwrap();
        assert!(
            mu.mean.is_finite() && mu.std_error.is_finite() && mu.mean > 0.0,
            "epoch {epoch}, {windows} windows: mu = {mu}"
        );
        let p = report.reduced_pressure_tensor;
        assert!(p.kinetic.0[0][1].is_finite() && p.kinetic.0[0][1] < 0.0);
    }
}

#[test]
fn a_zero_measurement_is_rejected_and_a_zero_warm_up_runs() {
    let mix = DiscreteMixture::<2>::binary()
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 500,
        ..EsmcConfig::default()
    };
    let mut esmc = Esmc::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config).unwrap();
    let empty = RunPlan::steady_state().warm_up(5.0).measure(0.0).windows(4);
    assert!(matches!(
        esmc.run(&empty, &mut ()),
        Err(Error::OutOfRange {
            name: "measure",
            ..
        })
    ));
    // No warm-up: the transient is measured, with nothing to test for steadiness.
    let transient = RunPlan::steady_state().warm_up(0.0).measure(5.0).windows(4);
    let r = esmc.run(&transient, &mut ()).unwrap().rheology;
    assert!(r.reduced_viscosity.unwrap().mean.is_finite());
}

#[test]
fn an_absent_species_is_rejected_by_name() {
    let mix = DiscreteMixture::<2>::binary()
        .mole_fraction(1.0)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 200,
        ..EsmcConfig::default()
    };
    let result = Esmc::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config);
    assert!(matches!(
        result.err(),
        Some(Error::OutOfRange {
            name: "mole_fraction",
            ..
        })
    ));
}
