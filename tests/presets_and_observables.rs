//! Presets and the ESMC measurement selection: what a scene does not observe must not change
//! what it does.

use granular_rheology::prelude::*;

fn paper_state() -> DiscreteMixture<2> {
    DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap()
}

#[test]
fn presets_are_valid_named_and_ordered_by_effort() {
    let mut last_esmc = 0.0;
    let mut last_md = 0.0;
    for p in Preset::ALL {
        assert_eq!(Preset::from_name(p.name()), Some(p));
        assert_eq!(p.to_string(), p.name());
        let (config, plan) = p.esmc();
        config.validate().unwrap();
        plan.validate().unwrap();
        let RunLength::CollisionsPerParticle(measured) = plan.measure else {
            panic!("{p}: presets count collisions");
        };
        let effort = (config.particles * config.replicas) as f64 * measured;
        assert!(effort > last_esmc, "{p}: ESMC effort does not grow");
        last_esmc = effort;
        let (md, plan) = p.md();
        plan.validate().unwrap();
        let RunLength::CollisionsPerParticle(measured) = plan.measure else {
            panic!("{p}: presets count collisions");
        };
        let effort = md.particles as f64 * measured;
        assert!(effort > last_md, "{p}: MD effort does not grow");
        last_md = effort;
    }
    assert_eq!(Preset::from_name("fast"), None);
}

#[test]
fn quick_presets_run_both_solvers() {
    let mix = paper_state();
    let (config, plan) = Preset::Quick.esmc();
    let esmc = Esmc::<2>::run_replicas(
        &mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
    let (config, plan) = Preset::Quick.md();
    let md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config)
        .unwrap()
        .run(&plan, &mut ())
        .unwrap();
    // The paper finds MD above Enskog by 5-7 % here (Fig. 4); the quick presets carry a few
    // per cent of error each, so they must agree within 20 %.
    let (a, b) = (
        esmc.rheology.reduced_viscosity.unwrap(),
        md.rheology.reduced_viscosity.unwrap(),
    );
    assert!((b.mean / a.mean - 1.0).abs() < 0.2, "mu: ESMC {a}, MD {b}");
}

/// The sampled kinetic tensor must agree with the exact time integrals within the error bars,
/// and skipped moments leave a2 missing. (The runs share a seed, but the warm-up's jump to the
/// energy balance reads the measured temperature, so their trajectories part there.)
#[test]
fn sampled_kinetic_tensor_agrees_with_exact_integrals() {
    let mix = paper_state();
    let run = |observables: Observables| {
        let config = EsmcConfig {
            particles: 4000,
            replicas: 4,
            observables,
            ..EsmcConfig::default()
        };
        let plan = RunPlan::steady_state()
            .warm_up(50.0)
            .measure(300.0)
            .windows(20);
        Esmc::<2>::run_replicas(
            &mix,
            UniformShear::new(1.0).unwrap(),
            SmoothInelastic,
            config,
            &plan,
        )
        .unwrap()
    };
    let exact = run(Observables::ALL);
    let sampled = run(Observables::RHEOLOGY_ONLY);
    let (e, s) = (&exact.rheology, &sampled.rheology);
    for (name, a, b) in [
        (
            "theta",
            e.reduced_temperature.unwrap(),
            s.reduced_temperature.unwrap(),
        ),
        (
            "mu",
            e.reduced_viscosity.unwrap(),
            s.reduced_viscosity.unwrap(),
        ),
        ("T1/T2", e.temperature_ratio, s.temperature_ratio),
        ("p/(nT)", e.compressibility, s.compressibility),
    ] {
        assert!(a.agrees_with(&b, 4.0), "{name}: exact {a}, sampled {b}");
    }
    assert!(e.kurtosis.iter().all(|k| k.is_some()));
    assert!(s.kurtosis.iter().all(|k| k.is_none()));
    let balance = s.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 3.0 * balance.std_error + 0.01,
        "sampled energy balance {balance}"
    );
}
