//! ESMC against independent numbers: the Enskog equation of state, the Maxwellian collision
//! frequency and cooling rate, the cooling-state temperature ratio, the steady energy balance
//! of uniform shear flow, and invariances. Small populations so the suite stays fast; the
//! tolerances are a few standard errors of the measured estimates. Long versions with tight
//! tolerances are `#[ignore]`d and reported in docs/validation.md.

use granular_rheology::prelude::*;

fn equilibrium_compressibility<const D: usize>(mix: &DiscreteMixture<D>) -> f64
where
    Dim<D>: Dimension,
{
    // p/(nT) = 1 + (S_d/(2d)) n Σ_ij x_i x_j σ_ij^d χ_ij, the elastic Enskog equation of state.
    let mut sum = 0.0;
    for i in 0..mix.species() {
        for j in 0..mix.species() {
            sum += mix.mole_fraction(i)
                * mix.mole_fraction(j)
                * mix.contact_distance(i, j).powi(D as i32)
                * mix.contact_value(i, j);
        }
    }
    1.0 + Dim::<D>::SOLID_ANGLE / (2.0 * D as f64) * mix.number_density() * sum
}

fn elastic_run<const D: usize>(
    mix: &DiscreteMixture<D>,
    particles: usize,
    measure: f64,
) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    let config = EsmcConfig {
        particles,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(5.0)
        .measure(measure)
        .windows(8);
    Esmc::<D, SmoothInelastic, HomogeneousCooling>::run_replicas(
        mix,
        HomogeneousCooling,
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap()
}

#[test]
fn elastic_pressure_follows_the_enskog_equation_of_state_2d() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.5)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let report = elastic_run(&mix, 4000, 40.0);
    let z = report.rheology.compressibility;
    let expected = equilibrium_compressibility(&mix);
    assert!(
        (z.mean - expected).abs() < 3.0 * z.std_error + 1e-3,
        "p/(nT) = {z} against {expected}"
    );
    assert!(z.std_error < 0.004, "{z}");
    // Equipartition and isotropy at equilibrium.
    let ratio = report.rheology.temperature_ratio;
    assert!(
        (ratio.mean - 1.0).abs() < 4.0 * ratio.std_error + 1e-3,
        "{ratio}"
    );
}

#[test]
fn elastic_pressure_follows_the_enskog_equation_of_state_3d() {
    let mix = DiscreteMixture::<3>::binary()
        .size_ratio(2.0)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let report = elastic_run(&mix, 4000, 40.0);
    let z = report.rheology.compressibility;
    // Reference table of the theory notes (theory-enskog-ns.md §3): 2.20003858.
    assert!(
        (z.mean - 2.20003858).abs() < 3.0 * z.std_error + 1e-3,
        "p/(nT) = {z}"
    );
    // No shear: the collisional tensor is isotropic within noise.
    let pc = report.reduced_pressure_tensor.collisional;
    assert!(pc.get(0, 1).abs() < 0.02 && (pc.get(0, 0) - pc.get(2, 2)).abs() < 0.03);
}

/// At equilibrium the measured collision frequency per particle equals the Maxwellian
/// Enskog value ν = Σ_ij x_i n_j χ_ij σ_ij^(d−1) B_1 ⟨|g|⟩_ij; for one species
/// 4nχσ²√(πT/m) in 3D and 2nχσ√(πT/m) in 2D (algorithms.md A.9 test 2).
#[test]
fn equilibrium_collision_frequency_matches_enskog() {
    use core::f64::consts::PI;
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 1.0)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let report = elastic_run(&mix, 4000, 30.0);
    let w: Vec<(f64, &WindowSample<3>)> = report.windows.iter().map(|w| (w.duration, w)).collect();
    let mean = WindowSample::weighted_average(&w);
    let t = mean.temperature();
    let expected = 4.0 * mix.number_density() * mix.contact_value(0, 0) * (PI * t).sqrt();
    let measured = mean.collision_frequency;
    // 4 × 4000 particles × 30 collisions: relative noise ≈ 1/√(2.4e5) ≈ 2e-3.
    assert!(
        (measured / expected - 1.0).abs() < 0.01,
        "nu = {measured}, Enskog {expected}"
    );
}

/// Homogeneous cooling of one species: ζ = (2π^((d−1)/2)/(dΓ(d/2))) χ (1−α²) n σ^(d−1) √(T/m)
/// × (1 + 3a₂/16) (theory-enskog-ns.md §4.1, §4.3), in units of n σ^(d−1) √(T/m):
/// (4√π/3) χ (1−α²) in 3D. The a₂ correction is taken from the measured cumulant.
#[test]
fn cooling_rate_matches_the_maxwellian_value_with_the_sonine_correction() {
    use core::f64::consts::PI;
    let alpha = 0.8;
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(alpha)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 5000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(40.0)
        .windows(8);
    let report = Esmc::<3, SmoothInelastic, HomogeneousCooling>::run_replicas(
        &mix,
        HomogeneousCooling,
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
    let r = &report.rheology;
    let a2 = r.kurtosis[0].unwrap();
    let maxwellian = 4.0 * PI.sqrt() / 3.0 * mix.contact_value(0, 0) * (1.0 - alpha * alpha);
    let expected = maxwellian * (1.0 + 3.0 * a2.mean / 16.0);
    let zeta = r.reduced_cooling_rate;
    assert!(
        (zeta.mean - expected).abs() < 4.0 * zeta.std_error + 0.004 * expected,
        "zeta* = {zeta} against {expected} (a2 = {a2})"
    );
    // First-Sonine cumulant of van Noije and Ernst (Granul. Matter 1, 57, 1998),
    // a₂ = 16(1−α)(1−2α²)/(9 + 24d + (8d−41)α + 30α²(1−α)) = −0.0126 at α = 0.8, d = 3;
    // other Sonine variants give −0.009, so allow 0.005 beyond the statistical error.
    let sonine = 16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha)
        / (9.0 + 72.0 + (24.0 - 41.0) * alpha + 30.0 * alpha * alpha * (1.0 - alpha));
    assert!(
        (a2.mean - sonine).abs() < 3.0 * a2.std_error + 0.005,
        "a2 = {a2} vs {sonine}"
    );
}

/// The cooling-state temperature ratio of an equimolar, equal-size mixture, m1/m2 = 4,
/// α = 0.9: 1.156641 in the Maxwellian approximation (theory-enskog-ns.md §4.2, which notes
/// the ratio does not depend on φ or d for equal sizes). The exact Enskog value differs by the
/// cumulant corrections, well below 1 %.
#[test]
fn cooling_state_temperature_ratio_matches_theory() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 4000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(40.0)
        .measure(40.0)
        .windows(8);
    let report = Esmc::<2, SmoothInelastic, HomogeneousCooling>::run_replicas(
        &mix,
        HomogeneousCooling,
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
    let ratio = report.rheology.temperature_ratio;
    assert!(
        (ratio.mean - 1.156641).abs() < 4.0 * ratio.std_error + 0.01,
        "T1/T2 = {ratio}"
    );
}

fn sheared_run<const D: usize>(
    mix: &DiscreteMixture<D>,
    rate: f64,
    config: EsmcConfig,
    warm: f64,
    measure: f64,
) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    let plan = RunPlan::steady_state()
        .warm_up(warm)
        .measure(measure)
        .windows(8);
    sheared_run_with::<D>(mix, rate, config, &plan)
}

fn sheared_run_with<const D: usize>(
    mix: &DiscreteMixture<D>,
    rate: f64,
    config: EsmcConfig,
    plan: &RunPlan,
) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    Esmc::<D>::run_replicas(
        mix,
        UniformShear::new(rate).unwrap(),
        SmoothInelastic,
        config,
        plan,
    )
    .unwrap()
}

/// Steady USF: −a P_xy = (d/2) n T ζ (Eq. (2)), and both parts of P_xy are negative.
#[test]
fn energy_balance_closes_in_steady_shear() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.7)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 4000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let report = sheared_run(&mix, 1.0, config, 100.0, 40.0);
    let balance = report.rheology.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 4.0 * balance.std_error + 0.005,
        "energy balance {balance}"
    );
    let p = report.reduced_pressure_tensor;
    assert!(
        p.kinetic.get(0, 1) < 0.0 && p.collisional.get(0, 1) < 0.0,
        "{p:?}"
    );
    // The typical ordering P_xx > P_zz > P_yy of USF.
    let total = p.total();
    assert!(total.get(0, 0) > total.get(2, 2) && total.get(2, 2) > total.get(1, 1));
}

/// The reduced rheology depends on neither the shear rate nor the initial temperature.
#[test]
fn reduced_rheology_is_independent_of_shear_rate_and_initial_temperature() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let base = EsmcConfig {
        particles: 4000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let reference = sheared_run(&mix, 1.0, base, 150.0, 40.0).rheology;
    let other = sheared_run(
        &mix,
        7.0,
        EsmcConfig {
            initial_temperature: Some(0.05),
            seed: 99,
            ..base
        },
        150.0,
        40.0,
    )
    .rheology;
    for (name, a, b) in [
        ("mu", reference.reduced_viscosity, other.reduced_viscosity),
        (
            "theta",
            reference.reduced_temperature,
            other.reduced_temperature,
        ),
        ("Pi", reference.reduced_pressure, other.reduced_pressure),
        (
            "T1/T2",
            Some(reference.temperature_ratio),
            Some(other.temperature_ratio),
        ),
    ] {
        let (a, b) = (a.unwrap(), b.unwrap());
        assert!(a.agrees_with(&b, 4.0), "{name}: {a} vs {b}");
    }
}

/// The Strang-stepped scheme converges to the exact scheme as dt → 0.
#[test]
fn stepped_scheme_agrees_with_exact_scheme_at_small_dt() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.8)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let exact = EsmcConfig {
        particles: 4000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let stepped = EsmcConfig {
        scheme: Scheme::Stepped { dt: 0.02 },
        seed: 7,
        ..exact
    };
    let a = sheared_run(&mix, 1.0, exact, 100.0, 40.0).rheology;
    let b = sheared_run(&mix, 1.0, stepped, 100.0, 40.0).rheology;
    for (name, x, y) in [
        (
            "mu",
            a.reduced_viscosity.unwrap(),
            b.reduced_viscosity.unwrap(),
        ),
        (
            "theta",
            a.reduced_temperature.unwrap(),
            b.reduced_temperature.unwrap(),
        ),
        ("T1/T2", a.temperature_ratio, b.temperature_ratio),
    ] {
        assert!(x.agrees_with(&y, 4.0), "{name}: exact {x} vs stepped {y}");
    }
}

#[test]
fn boltzmann_limit_has_no_collisional_transfer() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(2.0)
        .restitution(0.9)
        .packing_fraction(0.05)
        .boltzmann()
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 2000,
        replicas: 2,
        ..EsmcConfig::default()
    };
    let report = sheared_run(&mix, 1.0, config, 30.0, 20.0);
    assert_eq!(report.reduced_pressure_tensor.collisional, Tensor::ZERO);
    let z = report.rheology.compressibility;
    assert!((z.mean - 1.0).abs() < 1e-12, "p/(nT) = {z}");
}

#[test]
fn elastic_shear_has_no_steady_state() {
    let mix = DiscreteMixture::<3>::binary()
        .restitution(1.0)
        .build()
        .unwrap();
    let mut esmc = Esmc::<3>::new(
        &mix,
        UniformShear::new(1.0).unwrap(),
        EsmcConfig {
            particles: 1000,
            ..EsmcConfig::default()
        },
    )
    .unwrap();
    let result = esmc.run(&RunPlan::steady_state(), &mut ());
    match result {
        Err(Error::NotSteady { rate, .. }) => assert!(rate > 0.0 && rate.is_finite()),
        other => panic!("expected NotSteady, got {other:?}"),
    }
}

/// A run with a far-too-short warm-up from a far-off temperature is caught drifting.
#[test]
fn drifting_temperature_is_reported() {
    let mix = DiscreteMixture::<3>::binary()
        .restitution(0.9)
        .build()
        .unwrap();
    let mut esmc = Esmc::<3>::new(
        &mix,
        UniformShear::new(1.0).unwrap(),
        EsmcConfig {
            particles: 2000,
            initial_temperature: Some(1e40),
            ..EsmcConfig::default()
        },
    )
    .unwrap();
    // Half the warm-up is spent jumping towards the balance, by at most a factor 100 in T
    // per chunk; from 1e40 times the steady temperature that is not enough.
    let plan = RunPlan::steady_state().warm_up(4.0).measure(4.0).windows(2);
    assert!(matches!(
        esmc.run(&plan, &mut ()),
        Err(Error::NotSteady { .. })
    ));
}

#[test]
fn same_seed_reproduces_bit_for_bit() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 1000,
        replicas: 3,
        ..EsmcConfig::default()
    };
    // Reproducibility is the point here, not steadiness: a warm-up this short at N = 1000
    // can fail the steady-state check by chance, so the check is off.
    let plan = RunPlan::steady_state()
        .warm_up(40.0)
        .measure(10.0)
        .windows(8)
        .require_steady(false);
    let run = |config| sheared_run_with(&mix, 1.0, config, &plan);
    let a = run(config);
    let b = run(config);
    assert_eq!(a.windows, b.windows);
    assert_eq!(a.rheology, b.rheology);
    let c = run(EsmcConfig { seed: 1, ..config });
    assert_ne!(a.windows, c.windows);
}

#[test]
fn stop_flag_keeps_finished_windows_and_progress_is_reported() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mix = DiscreteMixture::<3>::binary()
        .restitution(0.8)
        .build()
        .unwrap();
    let mut esmc = Esmc::<3>::new(
        &mix,
        UniformShear::new(1.0).unwrap(),
        EsmcConfig {
            particles: 1000,
            ..EsmcConfig::default()
        },
    )
    .unwrap();
    let stop = StopFlag::new();
    let calls = Arc::new(AtomicUsize::new(0));
    let (stop_in, calls_in) = (stop.clone(), calls.clone());
    let plan = RunPlan::steady_state()
        .warm_up(10.0)
        .measure(1000.0)
        .windows(100)
        .require_steady(false)
        .stop_flag(stop.clone())
        .progress(move |p| {
            calls_in.fetch_add(1, Ordering::Relaxed);
            if p.stage == granular_rheology::Stage::Measure && p.fraction >= 0.03 {
                stop_in.stop();
            }
        });
    let report = esmc.run(&plan, &mut ()).unwrap();
    assert!(report.stopped);
    assert_eq!(report.windows.len(), 3);
    assert!(report.rheology.reduced_viscosity.is_some());
    assert!(calls.load(Ordering::Relaxed) >= 23);
}

#[test]
fn invalid_configurations_are_rejected() {
    let mix = DiscreteMixture::<2>::binary()
        .mole_fraction(0.001)
        .build()
        .unwrap();
    let shear = UniformShear::new(1.0).unwrap();
    let err = Esmc::<2>::new(
        &mix,
        shear,
        EsmcConfig {
            particles: 1000,
            ..EsmcConfig::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::OutOfRange {
                name: "particles",
                ..
            }
        ),
        "{err}"
    );
    // With 2000 particles the trace species has 2 and the run is allowed.
    assert!(
        Esmc::<2>::new(
            &mix,
            shear,
            EsmcConfig {
                particles: 2000,
                ..EsmcConfig::default()
            }
        )
        .is_ok()
    );
    for bad in [0.0, -1.0, 2.0, f64::NAN] {
        let config = EsmcConfig {
            scheme: Scheme::Stepped { dt: bad },
            ..EsmcConfig::default()
        };
        assert!(matches!(
            Esmc::<2>::new(&mix, shear, config),
            Err(Error::OutOfRange { name: "dt", .. })
        ));
    }
    let plan = RunPlan::steady_state().windows(1);
    let mut ok = Esmc::<2>::new(
        &DiscreteMixture::<2>::binary()
            .restitution(0.9)
            .build()
            .unwrap(),
        shear,
        EsmcConfig {
            particles: 100,
            ..EsmcConfig::default()
        },
    )
    .unwrap();
    assert!(matches!(
        ok.run(&plan, &mut ()),
        Err(Error::OutOfRange {
            name: "windows",
            ..
        })
    ));
}

/// The two majorant policies sample the same process: their rheology agrees (a majorant
/// that misses part of the kernel, such as the contact shift, shows up here).
#[test]
fn particle_bound_and_species_maximum_majorants_agree() {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.8)
        .packing_fraction(0.3)
        .build()
        .unwrap();
    let bounds = EsmcConfig {
        particles: 4000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let maximum = EsmcConfig {
        majorant: Majorant::SpeciesMaximum,
        seed: 3,
        ..bounds
    };
    let a = sheared_run(&mix, 1.0, bounds, 100.0, 40.0).rheology;
    let b = sheared_run(&mix, 1.0, maximum, 100.0, 40.0).rheology;
    for (name, x, y) in [
        (
            "mu",
            a.reduced_viscosity.unwrap(),
            b.reduced_viscosity.unwrap(),
        ),
        (
            "theta",
            a.reduced_temperature.unwrap(),
            b.reduced_temperature.unwrap(),
        ),
        (
            "Pi",
            a.reduced_pressure.unwrap(),
            b.reduced_pressure.unwrap(),
        ),
        ("T1/T2", a.temperature_ratio, b.temperature_ratio),
    ] {
        assert!(x.agrees_with(&y, 4.0), "{name}: bounds {x} vs maximum {y}");
    }
}

/// Free cooling of one species follows Haff's law T(t) = T0/(1 + ζ0 t/2)², with ζ0 the
/// cooling rate at T0 (∝ √T), here taken from the theory module's first-Sonine value.
#[test]
fn free_cooling_follows_haffs_law() {
    use granular_rheology::theory;
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 20_000,
        temperature_control: TemperatureControl::Free,
        initial_temperature: Some(1.0),
        ..EsmcConfig::default()
    };
    let mut esmc =
        Esmc::<3, SmoothInelastic, HomogeneousCooling>::new(&mix, HomogeneousCooling, config)
            .unwrap();
    let state = theory::cooling_state::<3>(&mix).unwrap();
    let zeta0 = state.sonine.as_ref().unwrap().cooling_rate;
    let t0 = esmc.temperature();
    let mut worst: f64 = 0.0;
    while esmc.time() < 20.0 / zeta0 {
        esmc.advance().unwrap();
        let haff = theory::haff_temperature(t0, zeta0, esmc.time()).unwrap();
        worst = worst.max((esmc.temperature() / haff - 1.0).abs());
    }
    // T falls by a factor ~ 100; the Maxwellian start relaxes to the cooling state's a₂ ≈ 0
    // within a few collisions, and the fluctuations of T with N = 2e4 are ≈ 1 %.
    let final_ratio = esmc.temperature() / t0;
    assert!(final_ratio < 0.02, "T/T0 = {final_ratio}");
    assert!(worst < 0.02, "largest deviation from Haff's law {worst}");
}

#[test]
fn memory_per_particle_stays_under_64_bytes_in_3d() {
    let mix = DiscreteMixture::<3>::binary()
        .restitution(0.7)
        .build()
        .unwrap();
    let mut esmc = Esmc::<3>::new(
        &mix,
        UniformShear::new(1.0).unwrap(),
        EsmcConfig {
            particles: 100_000,
            ..EsmcConfig::default()
        },
    )
    .unwrap();
    // One epoch sets the per-particle bounds.
    esmc.advance().unwrap();
    let bytes = esmc.memory_per_particle();
    println!("ESMC memory: {bytes:.1} bytes per particle (3D, N = 1e5)");
    assert!(bytes <= 64.0, "{bytes} bytes per particle");
}

/// Replicas are independent streams combined in a fixed order: the thread count does not
/// change a single bit of the result.
#[cfg(feature = "rayon")]
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(2.0)
        .restitution(0.8)
        .packing_fraction(0.15)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 1000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sheared_run(&mix, 1.0, config, 40.0, 10.0))
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.windows, two.windows);
    assert_eq!(one.rheology, two.rheology);
}

/// Observers see every measured collision and one snapshot per window.
#[test]
fn observers_see_every_measured_collision() {
    use granular_rheology::observe::{CollisionRecord, Snapshot};
    #[derive(Default)]
    struct Counter {
        collisions: u64,
        dissipated: f64,
        samples: usize,
        particles: usize,
    }
    impl Observer<2> for Counter {
        fn collision(&mut self, record: &CollisionRecord<2>) {
            assert!(record.normal_speed > 0.0 && record.impulse > 0.0);
            self.collisions += 1;
            self.dissipated += record.energy_loss;
        }
        fn sample(&mut self, snapshot: &Snapshot<'_, 2>) {
            self.samples += 1;
            self.particles = snapshot.velocities.len();
        }
        fn wants_collisions(&self) -> bool {
            true
        }
    }
    let mix = DiscreteMixture::<2>::binary()
        .restitution(0.8)
        .build()
        .unwrap();
    let mut esmc = Esmc::<2>::new(
        &mix,
        UniformShear::new(1.0).unwrap(),
        EsmcConfig {
            particles: 1000,
            ..EsmcConfig::default()
        },
    )
    .unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(30.0)
        .measure(20.0)
        .windows(5);
    let mut counter = Counter::default();
    let report = esmc.run(&plan, &mut counter).unwrap();
    assert_eq!(counter.samples, 5);
    assert_eq!(counter.particles, 1000);
    // Collisions per particle in the windows: each collision counts for two particles.
    let measured: f64 = report
        .windows
        .iter()
        .map(|w| w.collision_frequency * w.duration * 1000.0 / 2.0)
        .sum();
    assert!(
        (measured - counter.collisions as f64).abs() < 0.5,
        "{measured} vs {}",
        counter.collisions
    );
    // The dissipated energy over the volume N/n and the time is the cooling power.
    let volume = 1000.0 / mix.number_density();
    let power: f64 = report
        .windows
        .iter()
        .map(|w| w.cooling_power * w.duration * volume)
        .sum();
    assert!((power / counter.dissipated - 1.0).abs() < 1e-9);
}

#[test]
fn three_species_at_equilibrium_share_one_temperature_and_the_enskog_pressure() {
    // Unequal masses, sizes and mole fractions: every pair type has its own σ_ij, χ_ij and
    // reduced mass, and a species-handling error would break equipartition or the
    // equation of state.
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 0.5)
        .species(3.0, 1.5, 0.3)
        .species(10.0, 0.8, 0.2)
        .restitution(1.0)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let report = elastic_run(&mix, 6000, 40.0);
    let z = report.rheology.compressibility;
    let expected = equilibrium_compressibility(&mix);
    assert!(
        (z.mean - expected).abs() < 3.0 * z.std_error + 1e-3,
        "p/(nT) = {z} against {expected}"
    );
    println!("p/(nT) = {z} against {expected}");
    assert_eq!(report.rheology.temperature_fractions.len(), 3);
    for (i, f) in report.rheology.temperature_fractions.iter().enumerate() {
        assert!(
            (f.mean - 1.0).abs() < 4.0 * f.std_error + 2e-3,
            "T_{}/T = {f}",
            i + 1
        );
    }
}

/// Free cooling measured by `run`: the windows scaled to one temperature give the scaled
/// state's reduced cooling rate and temperature ratio, where the raw windows' ratio of
/// averages was dominated by the first ones.
#[test]
fn free_cooling_run_measures_the_scaled_state() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let run = |control| {
        let config = EsmcConfig {
            particles: 4000,
            temperature_control: control,
            ..EsmcConfig::default()
        };
        // T falls by 6 % per window and by a factor of 500 over the measurement.
        let plan = RunPlan::steady_state()
            .warm_up(20.0)
            .measure(100.0)
            .windows(100);
        Esmc::<3, SmoothInelastic, HomogeneousCooling>::new(&mix, HomogeneousCooling, config)
            .unwrap()
            .run(&plan, &mut ())
            .unwrap()
            .rheology
    };
    let free = run(TemperatureControl::Free);
    let scaled = run(TemperatureControl::Rescale);
    for (name, a, b) in [
        (
            "zeta*",
            free.reduced_cooling_rate,
            scaled.reduced_cooling_rate,
        ),
        ("T1/T2", free.temperature_ratio, scaled.temperature_ratio),
        ("p/(nT)", free.compressibility, scaled.compressibility),
    ] {
        println!("{name}: free {a}, rescaled {b}");
        assert!(
            a.agrees_with(&b, 4.0),
            "{name}: free {a} against rescaled {b}"
        );
    }
}

/// A free run long enough to cool the speeds out of floating point ends with a named error
/// (it ran forever before: no collision resolved, so no collision count was ever reached).
#[test]
fn free_cooling_to_underflow_ends_with_a_named_error() {
    let mix = DiscreteMixture::<3>::binary()
        .restitution(0.3)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles: 200,
        temperature_control: TemperatureControl::Free,
        ..EsmcConfig::default()
    };
    let mut esmc =
        Esmc::<3, SmoothInelastic, HomogeneousCooling>::new(&mix, HomogeneousCooling, config)
            .unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(0.0)
        .measure(3000.0)
        .windows(10);
    let result = esmc.run(&plan, &mut ());
    assert!(
        matches!(result, Err(Error::TemperatureUnderflow { .. })),
        "{:?}",
        result.err()
    );
}
