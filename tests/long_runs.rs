//! A million collisions per particle without drift, for both simulation routes. Slow (a few
//! minutes in all), so ignored by default:
//!
//! ```text
//! cargo test --release --test long_runs -- --ignored --nocapture --test-threads 1
//! ```
//!
//! Each run is cut into windows; the rheology of the first fifth of them must agree with that
//! of the last fifth (no drift of the steady state), the energy balance must close, and MD
//! must keep its Lees–Edwards offset on the exact a L_y t (mod L_x), its peculiar momentum
//! at rounding level and its particles apart.

use granular_rheology::prelude::*;
use granular_rheology::{ReducedUnits, Rheology};

const COLLISIONS_PER_PARTICLE: f64 = 1e6;
const WINDOWS: usize = 50;

fn paper_state() -> DiscreteMixture<2> {
    DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap()
}

/// Compares the first and last fifths of the windows, quantity by quantity.
fn assert_no_drift(label: &str, mix: &DiscreteMixture<2>, windows: &[WindowSample<2>]) {
    assert_eq!(windows.len(), WINDOWS, "{label}: windows");
    let units = ReducedUnits::of(mix);
    let fifth = WINDOWS / 5;
    let first = Rheology::from_samples(&units, &windows[..fifth]).unwrap();
    let last = Rheology::from_samples(&units, &windows[WINDOWS - fifth..]).unwrap();
    for (name, a, b) in [
        (
            "theta",
            first.reduced_temperature.unwrap(),
            last.reduced_temperature.unwrap(),
        ),
        (
            "mu",
            first.reduced_viscosity.unwrap(),
            last.reduced_viscosity.unwrap(),
        ),
        ("T1/T2", first.temperature_ratio, last.temperature_ratio),
        ("p/(nT)", first.compressibility, last.compressibility),
    ] {
        println!("{label}: {name} first {a}, last {b}");
        assert!(
            a.mean.is_finite() && b.mean.is_finite(),
            "{label}: {name} {a} {b}"
        );
        // Four standard errors: 16 comparisons in this file stay clear of chance failures.
        assert!(a.agrees_with(&b, 4.0), "{label}: {name} drifts: {a} -> {b}");
    }
    for r in [&first, &last] {
        let balance = r.energy_balance.unwrap();
        assert!(
            (balance.mean - 1.0).abs() < 4.0 * balance.std_error + 0.01,
            "{label}: energy balance {balance}"
        );
    }
}

#[test]
#[ignore = "a million collisions per particle: about a minute"]
fn esmc_a_million_collisions_per_particle() {
    let mix = paper_state();
    let config = EsmcConfig {
        particles: 200,
        replicas: 1,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(COLLISIONS_PER_PARTICLE)
        .windows(WINDOWS);
    let report = Esmc::<2>::run_replicas(
        &mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
    let c = report.counters;
    println!(
        "ESMC: {} collisions, {} majorant raises, {:.1} s",
        c.collisions,
        c.majorant_raises,
        c.warm_up_seconds + c.measure_seconds
    );
    assert!(c.collisions as f64 >= 0.5 * 200.0 * COLLISIONS_PER_PARTICLE);
    assert_no_drift("ESMC", &mix, &report.windows);
}

#[test]
#[ignore = "a million collisions per particle: a few minutes"]
fn md_a_million_collisions_per_particle() {
    let mix = paper_state();
    let rate = 1.0;
    let config = EdmdConfig {
        particles: 200,
        ..EdmdConfig::default()
    };
    let mut md = Edmd::<2>::new(&mix, UniformShear::new(rate).unwrap(), config).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(COLLISIONS_PER_PARTICLE)
        .windows(WINDOWS);
    let report = md.run(&plan, &mut ()).unwrap();
    println!(
        "MD: {} collisions, {:.1} s, t = {:.6e}",
        report.counters.collisions,
        report.counters.warm_up_seconds + report.counters.measure_seconds,
        md.time()
    );
    assert_no_drift("MD", &mix, &report.windows);

    // The offset is kept modulo L_x from the exact strain, never accumulated.
    let l = md.box_lengths();
    let exact = (rate * l.y * md.time()).rem_euclid(l.x);
    let got = md.lees_edwards_offset();
    let diff = (got - exact).abs().min(l.x - (got - exact).abs());
    println!("MD: offset {got} against {exact}");
    assert!(
        diff < 1e-12 * rate * l.y * md.time(),
        "offset {got} vs {exact}"
    );
    // Collisions conserve momentum and the boundary only shifts by the flow: after 1e8
    // collisions the peculiar momentum is still rounding, relative to one particle's
    // thermal momentum times √(collisions).
    let p = md.peculiar_momentum().length();
    let thermal = (md.temperature() * 1.0).sqrt();
    let bound = 1e-12 * thermal * (report.counters.collisions as f64).sqrt() * 200.0;
    println!("MD: peculiar momentum {p:e} (bound {bound:e})");
    assert!(p < bound, "momentum drift {p:e}");
    md.check_state().unwrap();
}
