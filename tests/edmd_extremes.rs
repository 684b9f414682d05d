//! Event-driven MD at the edges of its range: each run ends with finite results that pass the
//! steady energy balance, or with a clear error — never a hang or a NaN.

use granular_rheology::prelude::*;

fn sheared<const D: usize>(
    mix: &DiscreteMixture<D>,
    particles: usize,
    rate: f64,
) -> Result<Rheology>
where
    Dim<D>: Dimension,
{
    let config = EdmdConfig {
        particles,
        ..EdmdConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(60.0)
        .measure(60.0)
        .windows(6);
    Ok(Edmd::<D>::new(mix, UniformShear::new(rate)?, config)?
        .run(&plan, &mut ())?
        .rheology)
}

fn assert_sane(label: &str, r: &Rheology) {
    for (name, e) in [
        ("mu", r.reduced_viscosity.unwrap()),
        ("theta", r.reduced_temperature.unwrap()),
        ("T1/T2", r.temperature_ratio),
        ("p/(nT)", r.compressibility),
    ] {
        assert!(e.mean.is_finite() && e.mean > 0.0, "{label}: {name} = {e}");
    }
    let balance = r.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 4.0 * balance.std_error + 0.03,
        "{label}: energy balance {balance}"
    );
}

#[test]
fn extreme_mass_and_size_ratios_and_trace_species() {
    for (mass_ratio, size_ratio, x1) in [
        (1e2, 1.0, 0.5),
        (1e-2, 1.0, 0.5),
        (1.0, 5.0, 0.5),
        (4.0, 1.0, 0.01),
    ] {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(mass_ratio)
            .size_ratio(size_ratio)
            .mole_fraction(x1)
            .restitution(0.9)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let label = format!("m1/m2 = {mass_ratio}, s1/s2 = {size_ratio}, x1 = {x1}");
        assert_sane(&label, &sheared(&mix, 600, 1.0).unwrap());
    }
}

#[test]
fn dense_packings_run() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(2.0)
        .restitution(0.9)
        .packing_fraction(0.45)
        .build()
        .unwrap();
    assert_sane("3D phi = 0.45", &sheared(&mix, 500, 1.0).unwrap());
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(2.0)
        .restitution(0.9)
        .packing_fraction(0.6)
        .build()
        .unwrap();
    assert_sane("2D phi = 0.6", &sheared(&mix, 500, 1.0).unwrap());
}

/// α = 0.2 without the TC guard collapses within a few collisions per particle, sheared or
/// cooling, in 2D and 3D: the run must end with `InelasticCollapse` (and its hint), not stall
/// or report empty windows. With the guard the same runs finish and pass the energy balance.
#[test]
fn strong_dissipation_reports_collapse_and_the_guard_runs_it() {
    fn check<const D: usize>(phi: f64, mass_ratio: f64)
    where
        Dim<D>: Dimension,
    {
        let mix = DiscreteMixture::<D>::binary()
            .mass_ratio(mass_ratio)
            .restitution(0.2)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let label = format!("{D}D, phi = {phi}, m1/m2 = {mass_ratio}");
        let plan = RunPlan::steady_state()
            .warm_up(60.0)
            .measure(60.0)
            .windows(6);
        let config = EdmdConfig {
            particles: 500,
            ..EdmdConfig::default()
        };
        let sheared = Edmd::<D>::new(&mix, UniformShear::new(1.0).unwrap(), config.clone())
            .unwrap()
            .run(&plan, &mut ());
        let cooling = Edmd::<D, SmoothInelastic, HomogeneousCooling>::new(
            &mix,
            HomogeneousCooling,
            config.clone(),
        )
        .unwrap()
        .run(&plan, &mut ());
        for (what, result) in [("sheared", sheared.err()), ("cooling", cooling.err())] {
            let e = result.unwrap_or_else(|| panic!("{label} {what}: no collapse reported"));
            assert!(
                matches!(e, Error::InelasticCollapse { .. }),
                "{label} {what}: {e}"
            );
            assert!(e.to_string().contains("collapse guard"), "{e}");
        }
        // A contact duration far below the mean free time (here 1/3 to 1 in these units).
        let guarded = EdmdConfig {
            collapse_guard: Some(1e-4),
            ..config
        };
        let r = Edmd::<D>::new(&mix, UniformShear::new(1.0).unwrap(), guarded)
            .unwrap()
            .run(&plan, &mut ())
            .unwrap();
        assert_sane(&format!("{label} guarded"), &r.rheology);
    }
    check::<2>(0.05, 1.0);
    check::<2>(0.3, 4.0);
    check::<3>(0.2, 4.0);
}

/// Moderate dissipation runs to a steady state without the guard. Weak dissipation heats
/// for hundreds of collisions per particle from T = 1: a short warm-up must report
/// `NotSteady` rather than a transient, and a start at the Navier–Stokes temperature passes.
#[test]
fn moderate_and_weak_dissipation() {
    let mix = |alpha: f64| {
        DiscreteMixture::<2>::binary()
            .mass_ratio(4.0)
            .restitution(alpha)
            .packing_fraction(0.2)
            .build()
            .unwrap()
    };
    assert_sane("alpha = 0.5", &sheared(&mix(0.5), 500, 1.0).unwrap());
    let weak = mix(0.99);
    let e = sheared(&weak, 500, 1.0).expect_err("a transient from T = 1");
    assert!(matches!(e, Error::NotSteady { .. }), "{e}");
    let start = granular_rheology::start::steady_temperature(&weak, 1.0).unwrap();
    let config = EdmdConfig {
        particles: 500,
        temperature: start.or(1.0),
        ..EdmdConfig::default()
    };
    // T = θ m1 σ1² a² with m1 = σ1 = a = 1.
    let theta = granular_rheology::theory::navier_stokes_usf::<2>(&weak)
        .unwrap()
        .rheology()
        .reduced_temperature
        .unwrap()
        .mean;
    assert!((config.temperature - theta).abs() < 1e-12 * theta);
    let plan = RunPlan::steady_state()
        .warm_up(60.0)
        .measure(200.0)
        .windows(10);
    let r = Edmd::<2>::new(&weak, UniformShear::new(1.0).unwrap(), config)
        .unwrap()
        .run(&plan, &mut ())
        .unwrap();
    assert_sane("alpha = 0.99 from the NS temperature", &r.rheology);
}

/// Small spheres among large ones, and species of one or two particles in 2000.
#[test]
fn small_size_ratio_and_single_particle_species() {
    let mix = DiscreteMixture::<2>::binary()
        .size_ratio(0.2)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    assert_sane("s1/s2 = 1/5", &sheared(&mix, 600, 1.0).unwrap());
    for x1 in [0.001, 0.999] {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(4.0)
            .mole_fraction(x1)
            .restitution(0.9)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let r = sheared(&mix, 2000, 1.0).unwrap();
        assert_sane(&format!("x1 = {x1}"), &r);
        // One or two tracer particles: T1/T2 is finite, with a wide error bar.
        assert!(r.temperature_ratio.std_error.is_finite());
    }
}

/// The reduced rheology of MD does not depend on the shear rate over nine decades, when the
/// start temperature scales with a² (the dynamics is then the same up to units).
#[test]
fn reduced_md_results_do_not_depend_on_the_shear_rate() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let run = |rate: f64| {
        let config = EdmdConfig {
            particles: 1000,
            temperature: 5.0 * rate * rate,
            ..EdmdConfig::default()
        };
        let plan = RunPlan::steady_state()
            .warm_up(60.0)
            .measure(200.0)
            .windows(10);
        Edmd::<2>::new(&mix, UniformShear::new(rate).unwrap(), config)
            .unwrap()
            .run(&plan, &mut ())
            .unwrap()
            .rheology
    };
    let reference = run(1.0);
    for rate in [1e-6, 1e3] {
        let r = run(rate);
        assert_sane(&format!("a = {rate}"), &r);
        for (name, a, b) in [
            (
                "theta",
                r.reduced_temperature.unwrap(),
                reference.reduced_temperature.unwrap(),
            ),
            (
                "mu",
                r.reduced_viscosity.unwrap(),
                reference.reduced_viscosity.unwrap(),
            ),
        ] {
            assert!(a.agrees_with(&b, 5.0), "a = {rate}: {name} {a} vs {b}");
        }
    }
}

#[test]
fn elastic_shear_is_not_steady() {
    let mix = DiscreteMixture::<2>::binary()
        .restitution(1.0)
        .build()
        .unwrap();
    assert!(matches!(
        sheared(&mix, 300, 1.0),
        Err(Error::NotSteady { .. })
    ));
}

#[test]
fn more_windows_than_collisions_leave_no_false_collapse() {
    // 300 particles, 2 measured collisions per particle in 2000 windows: most window
    // targets fall between two collisions and are met before the window starts.
    let mix = DiscreteMixture::<2>::binary()
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let config = EdmdConfig {
        particles: 300,
        ..EdmdConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(30.0)
        .measure(2.0)
        .windows(2000)
        .require_steady(false);
    let report = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config)
        .unwrap()
        .run(&plan, &mut ())
        .unwrap();
    assert!(report.windows.len() < 2000);
    assert!(report.windows.iter().all(|w| w.duration > 0.0));
    let mu = report.rheology.reduced_viscosity.unwrap();
    assert!(mu.mean.is_finite() && mu.mean > 0.0, "mu = {mu}");
}

/// The error of building a sheared box of 200 disks of `mix`, which must be refused.
fn refusal(mix: &DiscreteMixture<2>) -> Error {
    let config = EdmdConfig {
        particles: 200,
        ..EdmdConfig::default()
    };
    Edmd::<2>::new(mix, UniformShear::new(1.0).unwrap(), config)
        .expect_err("the mixture must be refused")
}

#[test]
fn an_absent_species_is_rejected_by_name() {
    let mix = DiscreteMixture::<2>::binary()
        .mole_fraction(0.0)
        .build()
        .unwrap();
    assert!(matches!(
        refusal(&mix),
        Error::OutOfRange {
            name: "mole_fraction",
            ..
        }
    ));
}

/// MD moves real hard particles: a mixture in the Boltzmann limit, which it cannot impose,
/// is refused by name instead of simulated as if it were dense.
#[test]
fn a_boltzmann_mixture_is_refused_by_name() {
    let mix = DiscreteMixture::<2>::binary()
        .packing_fraction(0.2)
        .boltzmann()
        .build()
        .unwrap();
    let error = refusal(&mix);
    assert!(matches!(error, Error::NotModelled { .. }), "{error}");
    assert!(error.to_string().contains("Boltzmann limit"), "{error}");
}
