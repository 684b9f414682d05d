//! Physics of the event-driven solver against closed forms: equation of state, Haff's law,
//! the exact energy ledger under shear, the steady energy balance and the velocity profile.

use granular_rheology::edmd::{Edmd, EdmdConfig};
use granular_rheology::prelude::*;
use granular_rheology::{RunLength, Stage};

fn mono<const D: usize>(phi: f64, alpha: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

fn config(particles: usize, seed: u64) -> EdmdConfig {
    EdmdConfig {
        particles,
        seed,
        ..EdmdConfig::default()
    }
}

/// Z = p/(nT) of an elastic unsheared fluid against 1 + 2^(d−1) φ χ, within `k` standard
/// errors plus a finite-size allowance `slack` (relative).
fn equation_of_state<const D: usize>(
    phi: f64,
    particles: usize,
    measure: f64,
    k: f64,
    slack: f64,
) -> (f64, f64, f64)
where
    Dim<D>: Dimension,
{
    let mix = mono::<D>(phi, 1.0);
    let chi = mix.contact_value(0, 0);
    let expected = 1.0 + (1u32 << (D - 1)) as f64 * phi * chi;
    let mut md = Edmd::<D, _, _>::new(&mix, HomogeneousCooling, config(particles, 5)).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(50.0)
        .measure(measure)
        .windows(20);
    let report = md.run(&plan, &mut ()).unwrap();
    let z = report.rheology.compressibility;
    let tol = k * z.std_error + slack * expected;
    eprintln!("d = {D}, phi = {phi}, N = {particles}: Z = {z}, expected {expected}");
    assert!(
        (z.mean - expected).abs() < tol,
        "d = {D}, phi = {phi}: Z = {z} vs {expected}"
    );
    // Temperature is conserved: the windows all see T = 1.
    let t = report.windows[0].temperature();
    assert!((t - 1.0).abs() < 1e-9, "T = {t}");
    md.check_state().unwrap();
    (z.mean, z.std_error, expected)
}

#[test]
fn elastic_equation_of_state_2d_henderson() {
    // 500 disks at φ = 0.3: the window error bar is about 0.3 %; allow 4σ plus 1 % for N.
    equation_of_state::<2>(0.3, 500, 400.0, 4.0, 0.01);
}

#[test]
fn elastic_equation_of_state_3d_carnahan_starling() {
    equation_of_state::<3>(0.3, 500, 300.0, 4.0, 0.01);
}

#[test]
#[ignore = "long: 1 % validation of the equation of state"]
fn elastic_equation_of_state_to_one_percent() {
    for phi in [0.1, 0.3, 0.5] {
        let (z, se, e) = equation_of_state::<2>(phi, 4000, 2000.0, 3.0, 0.005);
        println!("2D phi = {phi}: Z = {z} ± {se}, Henderson {e}");
    }
    // Henderson's form is a fit that loses accuracy towards freezing (φ ≈ 0.7): at φ = 0.6 it
    // lies 1.2 % above MD (6.531 against 6.456 ± 0.003, the same with cells and with
    // neighbour lists). So the 1 % requirement is checked up to φ = 0.5, and φ = 0.6 within
    // 2 %.
    let (z, se, e) = equation_of_state::<2>(0.6, 4000, 2000.0, 3.0, 0.015);
    println!("2D phi = 0.6: Z = {z} ± {se}, Henderson {e}");
    for phi in [0.1, 0.3, 0.4, 0.45] {
        let (z, se, e) = equation_of_state::<3>(phi, 4000, 2000.0, 3.0, 0.005);
        println!("3D phi = {phi}: Z = {z} ± {se}, Carnahan-Starling {e}");
    }
}

/// Haff's law T(t) = T0/(1 + ζ0 t/2)² with the Enskog cooling rate
/// ζ0 = (1 − α²) ν_E/d, ν_E = χ n σ^(d−1) B_d ⟨g⟩.
fn haff<const D: usize>(phi: f64, alpha: f64, particles: usize)
where
    Dim<D>: Dimension,
{
    let mix = mono::<D>(phi, alpha);
    let chi = mix.contact_value(0, 0);
    let n = mix.number_density();
    // ν_E = χ n σ^(d−1) ∫dσ̂ Θ(σ̂·ĝ)(σ̂·ĝ) ⟨|g|⟩: 2√(π T/m) (d = 2), 4√(π T/m)... per unit.
    let mean_relative_speed = if D == 2 {
        core::f64::consts::PI.sqrt()
    } else {
        4.0 / core::f64::consts::PI.sqrt()
    };
    let nu = chi * n * Dim::<D>::hemisphere_moment(1) * mean_relative_speed;
    let zeta0 = (1.0 - alpha * alpha) * nu / D as f64;
    let mut md = Edmd::<D, _, _>::new(&mix, HomogeneousCooling, config(particles, 9)).unwrap();
    // Let the velocity distribution relax to the cooling state for a few collisions.
    let mut relaxed = md
        .measure_window(RunLength::CollisionsPerParticle(5.0), &mut ())
        .unwrap();
    let t0 = md.temperature();
    let start = md.time();
    let mut worst: f64 = 0.0;
    for _ in 0..6 {
        let w = md
            .measure_window(RunLength::CollisionsPerParticle(5.0), &mut ())
            .unwrap();
        let tau = md.time() - start;
        let haff = t0 / (1.0 + 0.5 * zeta0 * (t0).sqrt() * tau).powi(2);
        worst = worst.max((md.temperature() / haff - 1.0).abs());
        relaxed = w;
    }
    // The measured cooling rate over the collision frequency is (1 − α²)/d up to the small
    // non-Gaussian correction.
    let ratio = relaxed.cooling_rate() / relaxed.collision_frequency;
    let expected = (1.0 - alpha * alpha) / D as f64;
    assert!(
        (ratio / expected - 1.0).abs() < 0.05,
        "zeta/nu = {ratio} vs {expected}"
    );
    eprintln!("d = {D}: Haff worst {worst}, zeta/nu = {ratio} vs {expected}");
    assert!(worst < 0.06, "Haff's law off by {worst}");
    md.check_state().unwrap();
}

#[test]
fn haff_law_at_low_density_2d() {
    haff::<2>(0.05, 0.9, 1000);
}

#[test]
fn haff_law_at_low_density_3d() {
    haff::<3>(0.05, 0.9, 1000);
}

/// Over any window, ΔE_pec = −aVτ P_xy − Vτ (cooling power) holds to rounding.
fn energy_ledger<const D: usize>()
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.3)
        .restitution(0.8)
        .packing_fraction(0.25)
        .build()
        .unwrap();
    let rate = 1.0;
    let mut md = Edmd::<D>::new(&mix, UniformShear::new(rate).unwrap(), config(300, 3)).unwrap();
    for length in [
        RunLength::CollisionsPerParticle(3.0),
        RunLength::Time(0.5),
        RunLength::CollisionsPerParticle(10.0),
    ] {
        let e0 = md.kinetic_energy();
        let w = md.measure_window(length, &mut ()).unwrap();
        let e1 = md.kinetic_energy();
        let v_tau = md.volume() * w.duration;
        let predicted = -rate * v_tau * w.pressure.shear_stress() - v_tau * w.cooling_power;
        let scale = e0.abs() + v_tau * w.cooling_power;
        assert!(
            ((e1 - e0) - predicted).abs() < 1e-9 * scale,
            "d = {D}: dE = {} vs ledger {predicted}",
            e1 - e0
        );
    }
}

#[test]
fn energy_ledger_closes_under_shear() {
    energy_ledger::<2>();
    energy_ledger::<3>();
}

fn sheared_steady_state<const D: usize>(phi: f64, alpha: f64, particles: usize)
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .mole_fraction(0.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap();
    let rate = 1.0;
    let mut md = Edmd::<D>::new(
        &mix,
        UniformShear::new(rate).unwrap(),
        config(particles, 21),
    )
    .unwrap();
    let stages = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = stages.clone();
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(200.0)
        .windows(10)
        .progress(move |p| seen.lock().unwrap().push(p.stage));
    let report = md.run(&plan, &mut ()).unwrap();
    assert_eq!(
        stages
            .lock()
            .unwrap()
            .iter()
            .filter(|s| **s == Stage::Measure)
            .count(),
        10
    );
    let r = &report.rheology;
    let balance = r.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 4.0 * balance.std_error + 0.02,
        "d = {D}: energy balance {balance}"
    );
    for w in &report.windows {
        assert!(w.pressure.shear_stress() < 0.0);
    }
    let h = md.homogeneity();
    eprintln!(
        "d = {D}: balance {balance}, fitted a = {}, clustering {}, density deviation {}, P_xy* = {}",
        h.fitted_shear_rate,
        h.clustering_index,
        h.density_deviation,
        report.reduced_pressure_tensor.shear_stress()
    );
    assert!(
        (h.fitted_shear_rate / rate - 1.0).abs() < 0.1,
        "fitted shear rate {}",
        h.fitted_shear_rate
    );
    assert!(
        h.clustering_index < 2.0,
        "clustering {}",
        h.clustering_index
    );
    assert!(r.reduced_viscosity.unwrap().mean > 0.0);
    assert!(r.temperature_ratio.mean > 0.5 && r.temperature_ratio.mean < 2.0);
    md.check_state().unwrap();
}

#[test]
fn sheared_steady_state_2d() {
    sheared_steady_state::<2>(0.2, 0.9, 500);
}

#[test]
fn sheared_steady_state_3d() {
    sheared_steady_state::<3>(0.2, 0.9, 500);
}

#[test]
fn elastic_shear_is_not_steady() {
    let mix = mono::<2>(0.2, 1.0);
    let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config(200, 1)).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(20.0)
        .windows(4);
    match md.run(&plan, &mut ()) {
        Err(Error::NotSteady { rate, .. }) => assert!(rate > 0.0),
        other => panic!("expected NotSteady, got {other:?}"),
    }
    // Without the check the transient is measured.
    let report = md.run(&plan.require_steady(false), &mut ()).unwrap();
    assert_eq!(report.windows.len(), 4);
}

#[test]
fn stop_flag_keeps_what_was_measured() {
    let mix = mono::<2>(0.2, 0.9);
    let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config(200, 1)).unwrap();
    let stop = StopFlag::new();
    let flag = stop.clone();
    let plan = RunPlan::steady_state()
        .warm_up(10.0)
        .measure(100.0)
        .windows(10)
        .stop_flag(stop)
        .progress(move |p| {
            if p.stage == Stage::Measure && p.fraction > 0.25 {
                flag.stop();
            }
        });
    let report = md.run(&plan, &mut ()).unwrap();
    assert!(report.stopped);
    assert_eq!(report.windows.len(), 3);
}

#[test]
fn observer_sees_collisions_and_samples() {
    #[derive(Default)]
    struct Count {
        collisions: u64,
        samples: usize,
        species: usize,
    }
    impl Observer<3> for Count {
        fn collision(&mut self, _r: &granular_rheology::CollisionRecord<3>) {
            self.collisions += 1;
        }
        fn sample(&mut self, s: &granular_rheology::Snapshot<'_, 3>) {
            self.samples += 1;
            self.species = s.species();
        }
        fn wants_collisions(&self) -> bool {
            true
        }
    }
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(2.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let mut md = Edmd::<3, _, _>::new(&mix, HomogeneousCooling, config(300, 2)).unwrap();
    let mut obs = Count::default();
    let plan = RunPlan::steady_state()
        .warm_up(2.0)
        .measure(10.0)
        .windows(5);
    let report = md.run(&plan, &mut obs).unwrap();
    assert_eq!(obs.samples, 5);
    assert_eq!(obs.species, 2);
    assert_eq!(
        obs.collisions,
        report
            .windows
            .iter()
            .map(|w| (w.collision_frequency * w.duration * 300.0 / 2.0).round() as u64)
            .sum::<u64>()
    );
    let counts = md.collision_counts();
    assert_eq!(counts[1], counts[2]);
    assert_eq!(
        counts[0] + counts[1] + counts[3],
        md.event_counts().collisions
    );
}

/// Freely cooling MD: the temperature falls by orders of magnitude over the measurement, and
/// the reduced cooling rate comes from the windows scaled to one temperature. Taken as they
/// were measured, the ratio of window averages gave ζ* of 1.1 here and 180 over 400
/// collisions per particle, where the Enskog value is 0.86.
#[test]
fn free_cooling_reduced_rate_is_that_of_the_scaled_state() {
    use granular_rheology::theory;
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let config = EdmdConfig {
        particles: 500,
        ..EdmdConfig::default()
    };
    // 50 windows of 2 collisions per particle: T falls by 12 % across one, which biases ζ*
    // by under 0.1 %; over the whole measurement it falls by a factor of 500.
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(100.0)
        .windows(50);
    let mut md = Edmd::<3, _, _>::new(&mix, HomogeneousCooling, config).unwrap();
    let report = md.run(&plan, &mut ()).unwrap();
    let zeta = report.rheology.reduced_cooling_rate;
    let expected = theory::cooling_state::<3>(&mix)
        .unwrap()
        .reduced_cooling_rate();
    println!("MD zeta* = {zeta} against the Maxwellian Enskog {expected}");
    // MD differs from the Enskog kernel's molecular chaos by a few per cent at φ = 0.1.
    assert!(
        (zeta.mean / expected - 1.0).abs() < 0.04 + 4.0 * zeta.std_error / expected,
        "zeta* = {zeta} against {expected}"
    );
    let t = report.windows.iter().map(|w| w.temperature());
    let (lo, hi) = t.fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(t), b.max(t)));
    assert!(
        hi / lo < 1.0 + 1e-9,
        "windows not scaled to one temperature: {lo}–{hi}"
    );
}

/// The flow index is about 1 without collective motion (elastic disks at rest) and flags the
/// vortices that grow in a cooling box above the critical size, where the clustering index
/// lags.
#[test]
fn flow_index_is_one_at_rest_and_flags_the_vortices_of_a_cooling_box() {
    let run = |alpha: f64| {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(4.0)
            .restitution(alpha)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let config = EdmdConfig {
            particles: 2000,
            ..EdmdConfig::default()
        };
        let plan = RunPlan::steady_state()
            .warm_up(100.0)
            .measure(300.0)
            .windows(20);
        let mut md = Edmd::<2, _, _>::new(&mix, HomogeneousCooling, config).unwrap();
        md.run(&plan, &mut ()).unwrap();
        md.homogeneity()
    };
    let rest = run(1.0);
    let cooling = run(0.9);
    println!(
        "flow index: at rest {:.2}, cooling {:.2} (clustering {:.2}, {:.2})",
        rest.flow_index, cooling.flow_index, rest.clustering_index, cooling.clustering_index
    );
    // 20 snapshots of about 250 cells: the index of a state at rest scatters by a few per cent.
    assert!(
        (rest.flow_index - 1.0).abs() < 0.15,
        "at rest: {}",
        rest.flow_index
    );
    assert!(
        cooling.flow_index > 3.0,
        "cooling box: {}",
        cooling.flow_index
    );
    // Under shear the imposed profile is removed: the paper's 2D state keeps an index of
    // order 1 (its velocity correlations add a little), where the profile itself would add
    // a²L²/12 per particle, far more than T.
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let start = granular_rheology::start::steady_temperature(&mix, 1.0).unwrap();
    let config = EdmdConfig {
        particles: 2000,
        temperature: start.or(1.0),
        ..EdmdConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(200.0)
        .windows(20);
    let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config).unwrap();
    md.run(&plan, &mut ()).unwrap();
    let sheared = md.homogeneity().flow_index;
    println!("flow index under shear {sheared:.2}");
    assert!(sheared > 0.8 && sheared < 2.5, "sheared: {sheared}");
}
