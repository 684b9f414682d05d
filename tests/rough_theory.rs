//! The homogeneous cooling state of rough particles: ESMC against the Maxwellian theory
//! (`theory::rough_cooling_state`), whose closure is approximate. The long table is
//! ignored: `cargo test --release --test rough_theory -- --ignored --nocapture`; its numbers
//! are in docs/validation.md ("Rough particles").

use granular_rheology::collision::RoughInelastic;
use granular_rheology::prelude::*;
use granular_rheology::theory::{RoughCoolingState, rough_cooling_state};

/// ESMC's cooling state as the theory reports it: T_i/T, T_rot,i/T_i and the common decay
/// rate ζ* of every temperature. ESMC's ζ (Eq. (10)) divides the dissipation by the
/// translational energy alone; the common rate divides it by the translational and
/// rotational energy together.
fn esmc_state<const D: usize>(
    mix: &DiscreteMixture<D>,
    rule: &RoughInelastic,
    particles: usize,
    plan: &RunPlan,
) -> (Vec<f64>, Vec<f64>, f64)
where
    Dim<D>: Dimension,
{
    let report = Esmc::builder(mix)
        .rule(rule.clone())
        .shear(HomogeneousCooling)
        .config(EsmcConfig {
            particles,
            replicas: 2,
            ..EsmcConfig::default()
        })
        .run_replicas(plan)
        .unwrap();
    let r = &report.rheology;
    let fractions: Vec<f64> = r.temperature_fractions.iter().map(|e| e.mean).collect();
    let ratios: Vec<f64> = r
        .rotational_temperature_ratios
        .iter()
        .map(|e| e.mean)
        .collect();
    let x: Vec<f64> = (0..mix.species()).map(|i| mix.mole_fraction(i)).collect();
    let rotational: f64 = (0..x.len()).map(|i| x[i] * ratios[i] * fractions[i]).sum();
    let d_rot = if D == 2 { 1.0 } else { 3.0 };
    let zeta = r.reduced_cooling_rate.mean / (1.0 + d_rot / D as f64 * rotational);
    (fractions, ratios, zeta)
}

fn mixture<const D: usize>(
    binary: bool,
    alpha: f64,
    beta: f64,
) -> (DiscreteMixture<D>, RoughInelastic)
where
    Dim<D>: Dimension,
{
    let mix = if binary {
        DiscreteMixture::<D>::binary()
            .mass_ratio(4.0)
            .restitution(alpha)
            .packing_fraction(0.1)
            .build()
            .unwrap()
    } else {
        DiscreteMixture::<D>::builder()
            .species(1.0, 1.0, 1.0)
            .restitution(alpha)
            .packing_fraction(0.1)
            .build()
            .unwrap()
    };
    let rule = RoughInelastic::new(&mix).beta(beta).unwrap();
    (mix, rule)
}

/// Relative deviations of ESMC from the theory: T_i/T, T_rot,i/T_i and ζ*.
fn deviations(theory: &RoughCoolingState, esmc: &(Vec<f64>, Vec<f64>, f64)) -> Vec<f64> {
    let mut out = Vec::new();
    for (t, e) in theory.temperature_fractions.iter().zip(&esmc.0) {
        out.push(e / t - 1.0);
    }
    for (t, e) in theory.rotational_temperature_ratios.iter().zip(&esmc.1) {
        out.push(e / t - 1.0);
    }
    out.push(esmc.2 / theory.reduced_cooling_rate() - 1.0);
    out
}

/// Fast: ESMC and the Maxwellian theory of one species of rough spheres (φ = 0.1, α = 0.9,
/// β = 0.5) agree to 5 % in T_rot/T_tr and ζ*. The run's statistical error is below 0.5 %;
/// the bound allows for the closure's own error, which the ignored table measures (−1.6 %
/// in T_rot/T_tr and +0.4 % in ζ* at this state, growing to −18 % in T_rot/T_tr towards
/// the smooth limit), while a wrong sign or a missing factor in either route moves the
/// numbers by far more.
#[test]
fn rough_cooling_state_tracks_the_maxwellian_theory() {
    let (mix, rule) = mixture::<3>(false, 0.9, 0.5);
    let theory = rough_cooling_state::<3>(&mix, &rule).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(40.0)
        .windows(8);
    let esmc = esmc_state(&mix, &rule, 4000, &plan);
    for d in deviations(&theory, &esmc) {
        assert!(d.abs() < 0.05, "ESMC deviates from the theory by {d}");
    }
}

/// The table: one species and the paper's binary (m1/m2 = 4), disks and spheres, φ = 0.1,
/// α = 0.9, β from −0.5 to 1: ESMC against the Maxwellian theory.
#[test]
#[ignore = "long: the Maxwellian closure's error in the rough cooling state"]
fn maxwellian_closure_error_table() {
    fn row<const D: usize>(binary: bool, beta: f64)
    where
        Dim<D>: Dimension,
    {
        let (mix, rule) = mixture::<D>(binary, 0.9, beta);
        let theory = rough_cooling_state::<D>(&mix, &rule).unwrap();
        let plan = RunPlan::steady_state()
            .warm_up(50.0)
            .measure(150.0)
            .windows(15);
        let esmc = esmc_state(&mix, &rule, 20_000, &plan);
        let dev = deviations(&theory, &esmc);
        let s = mix.species();
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let pct = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:+.2} %", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "| {D}D | {} | {beta} | {} / {} | {} / {} | {:.4} / {:.4} | {} | {} | {:+.2} % |",
            if binary { "binary" } else { "one species" },
            fmt(&theory.rotational_temperature_ratios),
            fmt(&esmc.1),
            fmt(&theory.temperature_fractions),
            fmt(&esmc.0),
            theory.reduced_cooling_rate(),
            esmc.2,
            pct(&dev[s..2 * s]),
            pct(&dev[..s]),
            100.0 * dev[2 * s],
        );
    }
    println!(
        "| d | mixture | β | T_rot,i/T_i theory / ESMC | T_i/T theory / ESMC | ζ* theory / ESMC | error T_rot,i/T_i | error T_i/T | error ζ* |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for binary in [false, true] {
        for beta in [-0.5, 0.0, 0.5, 1.0] {
            row::<2>(binary, beta);
            row::<3>(binary, beta);
        }
    }
}
