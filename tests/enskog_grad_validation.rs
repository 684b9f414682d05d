//! The Enskog–Grad theory against the Enskog equation solved by ESMC.
//!
//! At the paper's 2D state (φ = 0.2, α = 0.9, m1/m2 = 4) the theory must lie within 3 % of
//! ESMC in μ, Π and T1/T2 and within 5 % in θ: checked against a quick ESMC run here, with the
//! tolerance widened by three of its standard errors, and against the long runs of
//! `docs/theory-accuracy/esmc.jsonl` (written by the `theory_accuracy` tool). Over that whole
//! table (φ = 0.05–0.4, α = 0.5–0.95, both dimensions) the Enskog–Grad solution has the
//! smallest worst error of the three theories at every state.

use granular_rheology::point::{
    Method, MixtureSpec, PointControl, PointRequest, PointSpec, run_point,
};
use granular_rheology::prelude::*;
use granular_rheology::sweep::read_records;
use granular_rheology::theory;

/// μ, θ, Π, T1/T2 with their standard errors.
fn quantities(r: &Rheology) -> [(f64, f64); 4] {
    let pick = |e: Option<Estimate>| e.map_or((f64::NAN, f64::NAN), |e| (e.mean, e.std_error));
    [
        pick(r.reduced_viscosity),
        pick(r.reduced_temperature),
        pick(r.reduced_pressure),
        (r.temperature_ratio.mean, r.temperature_ratio.std_error),
    ]
}

/// The bounds for μ, θ, Π, T1/T2.
const BOUNDS: [f64; 4] = [0.03, 0.05, 0.03, 0.03];

#[test]
fn enskog_grad_meets_a_quick_esmc_run_at_the_paper_state() {
    let point = PointSpec {
        dimension: 2,
        mixture: MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2),
        shear_rate: 1.0,
        rough: None,
    };
    let esmc = run_point(
        &PointRequest::new(point.clone(), Method::Esmc, Preset::Quick, 7),
        &PointControl::default(),
    )
    .unwrap();
    let eg = run_point(
        &PointRequest::new(point, Method::EnskogGrad, Preset::Quick, 7),
        &PointControl::default(),
    )
    .unwrap();
    let (s, t) = (quantities(&esmc.rheology), quantities(&eg.rheology));
    for (q, name) in ["mu", "theta", "Pi", "T1/T2"].iter().enumerate() {
        let (mean, se) = s[q];
        let deviation = (t[q].0 - mean).abs();
        assert!(
            deviation <= BOUNDS[q] * mean + 3.0 * se,
            "{name}: Enskog-Grad {} against ESMC {mean} ± {se}",
            t[q].0
        );
    }
}

#[test]
fn enskog_grad_is_the_closest_theory_over_the_accuracy_table() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/theory-accuracy/esmc.jsonl"
    );
    let records = read_records(std::path::Path::new(path)).unwrap();
    assert_eq!(records.len(), 40, "the table holds 2 × 5 × 4 states");
    let mut paper_state = false;
    for r in &records {
        let esmc = quantities(r.rheology.as_ref().unwrap());
        let p = &r.point;
        let lines: [Rheology; 3] = if p.dimension == 2 {
            let mix = p.mixture::<2>().unwrap();
            [
                theory::enskog_grad_usf::<2>(&mix).unwrap().rheology(),
                theory::navier_stokes_usf::<2>(&mix).unwrap().rheology(),
                theory::dilute_grad::<2>(&mix.to_dilute())
                    .unwrap()
                    .rheology(),
            ]
        } else {
            let mix = p.mixture::<3>().unwrap();
            [
                theory::enskog_grad_usf::<3>(&mix).unwrap().rheology(),
                theory::navier_stokes_usf::<3>(&mix).unwrap().rheology(),
                theory::dilute_grad::<3>(&mix.to_dilute())
                    .unwrap()
                    .rheology(),
            ]
        };
        let worst = |r: &Rheology| {
            quantities(r)
                .iter()
                .zip(&esmc)
                .map(|(t, s)| (t.0 / s.0 - 1.0).abs())
                .fold(0.0f64, f64::max)
        };
        let [eg, ns, bg] = [worst(&lines[0]), worst(&lines[1]), worst(&lines[2])];
        let state = format!(
            "d = {}, phi = {}, alpha = {}",
            p.dimension, p.packing_fraction, p.restitution[0]
        );
        assert!(
            eg < ns && eg < bg,
            "{state}: worst errors EG {eg}, NS {ns}, BG {bg}"
        );
        if p.dimension == 2 && p.packing_fraction == 0.2 && p.restitution[0] == 0.9 {
            paper_state = true;
            let t = quantities(&lines[0]);
            for q in 0..4 {
                let (mean, se) = esmc[q];
                assert!(
                    (t[q].0 - mean).abs() <= BOUNDS[q] * mean + 3.0 * se,
                    "{state}, quantity {q}"
                );
            }
        }
    }
    assert!(paper_state, "the table holds the paper's 2D state");
}
