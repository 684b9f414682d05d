//! Dilute mixtures under uniform shear flow in Grad's approximation: the reference values and
//! closed forms of the theory notes (theory-boltzmann-grad.md), limits and symmetries.
//!
//! Tolerances follow the printed digits: an entry printed with k decimals is checked to half a
//! unit of its last decimal, |got − printed| ≤ 0.5·10^(−k) (widened by a factor 1 + 1e−9
//! against the rounding of the decimal representation), whatever its magnitude.

use granular_rheology::prelude::*;
use granular_rheology::theory::{self, GradSolution};

fn binary<const D: usize>(mass_ratio: f64, alpha: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(mass_ratio)
        .size_ratio(1.0)
        .mole_fraction(0.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .boltzmann()
        .build()
        .unwrap()
}

/// |got − want| ≤ half a unit of the last printed digit of `want`.
fn digits(got: f64, want: f64, printed_decimals: i32) {
    let tol = 0.5 * 10f64.powi(-printed_decimals) * (1.0 + 1e-9);
    assert!(
        (got - want).abs() <= tol,
        "got {got}, notes print {want} (tolerance {tol:e})"
    );
}

fn decimals(s: &str) -> i32 {
    s.split('.').nth(1).map_or(0, |f| f.len() as i32)
}

struct Row {
    mass_ratio: f64,
    alpha: f64,
    cols: [&'static str; 8],
}

fn check_row<const D: usize>(row: &Row, phi: f64)
where
    Dim<D>: Dimension,
{
    let mix = binary::<D>(row.mass_ratio, row.alpha, phi);
    let g = theory::dilute_grad::<D>(&mix).unwrap();
    let r = g.rheology();
    let p = g.pressure();
    let got = [
        g.reduced_shear_rate,
        g.temperature_ratio,
        r.reduced_viscosity.unwrap().mean,
        r.reduced_temperature.unwrap().mean,
        r.reduced_pressure.unwrap().mean,
        p.get(0, 0),
        p.get(1, 1),
        p.get(0, 1),
    ];
    for (k, (value, text)) in got.iter().zip(row.cols.iter()).enumerate() {
        let want: f64 = text.parse().unwrap();
        let dec = decimals(text);
        let tol = 0.5 * 10f64.powi(-dec) * (1.0 + 1e-9);
        assert!(
            (value - want).abs() <= tol,
            "d = {D}, m1/m2 = {}, alpha = {}, column {k}: got {value}, notes {want}",
            row.mass_ratio,
            row.alpha
        );
    }
    // Structural facts of the linear closure: P_zz = P_yy, tr P/d = nT.
    if D == 3 {
        assert_eq!(p.get(2, 2), p.get(1, 1));
    }
    assert!((p.trace() / D as f64 - 1.0).abs() < 1e-13);
}

/// Notes §10, d = 2, x1 = 1/2, σ1 = σ2, φ = 0.05: columns a*, T1/T2, μ, θ, Π, P*xx, P*yy, P*xy.
#[test]
fn reference_table_disks() {
    let table: &[(f64, f64, [&str; 8])] = &[
        (
            1.0,
            0.9,
            [
                "0.5797019",
                "1.0000000",
                "2.665841",
                "183.55675",
                "9.177838",
                "1.0930233",
                "0.9069767",
                "-0.2904650",
            ],
        ),
        (
            1.5,
            0.9,
            [
                "0.5723723",
                "1.0503550",
                "2.198042",
                "150.63036",
                "7.531518",
                "1.0950387",
                "0.9049613",
                "-0.2918458",
            ],
        ),
        (
            2.0,
            0.9,
            [
                "0.5583975",
                "1.0927720",
                "1.941774",
                "131.88687",
                "6.594343",
                "1.0989761",
                "0.9010239",
                "-0.2944605",
            ],
        ),
        (
            3.0,
            0.9,
            [
                "0.5268413",
                "1.1714752",
                "1.668216",
                "111.11946",
                "5.555973",
                "1.1082390",
                "0.8917610",
                "-0.3002564",
            ],
        ),
        (
            4.0,
            0.9,
            [
                "0.4965577",
                "1.2487830",
                "1.529295",
                "100.06915",
                "5.003458",
                "1.1174413",
                "0.8825587",
                "-0.3056476",
            ],
        ),
        (
            5.0,
            0.9,
            [
                "0.4689455",
                "1.3267022",
                "1.451126",
                "93.50047",
                "4.675024",
                "1.1259133",
                "0.8740867",
                "-0.3103996",
            ],
        ),
        (
            6.0,
            0.9,
            [
                "0.4439762",
                "1.4056357",
                "1.406248",
                "89.41128",
                "4.470564",
                "1.1334943",
                "0.8665057",
                "-0.3145572",
            ],
        ),
        (
            8.0,
            0.9,
            [
                "0.4008508",
                "1.5665175",
                "1.371057",
                "85.31034",
                "4.265517",
                "1.1460255",
                "0.8539745",
                "-0.3214281",
            ],
        ),
        (
            10.0,
            0.9,
            [
                "0.3650423",
                "1.7307363",
                "1.375425",
                "84.16484",
                "4.208242",
                "1.1554924",
                "0.8445076",
                "-0.3268408",
            ],
        ),
        (
            1.0,
            0.75,
            [
                "0.9510448",
                "1.0000000",
                "1.390176",
                "68.19897",
                "3.409948",
                "1.2105263",
                "0.7894737",
                "-0.4076825",
            ],
        ),
        (
            1.5,
            0.75,
            [
                "0.9355901",
                "1.1203255",
                "1.151002",
                "56.37655",
                "2.818827",
                "1.2140547",
                "0.7859453",
                "-0.4083264",
            ],
        ),
        (
            2.0,
            0.75,
            [
                "0.9059539",
                "1.2251498",
                "1.025834",
                "50.10446",
                "2.505223",
                "1.2207345",
                "0.7792655",
                "-0.4094781",
            ],
        ),
        (
            3.0,
            0.75,
            [
                "0.8384461",
                "1.4240591",
                "0.903296",
                "43.87322",
                "2.193661",
                "1.2353402",
                "0.7646598",
                "-0.4117755",
            ],
        ),
        (
            4.0,
            0.75,
            [
                "0.7734423",
                "1.6227710",
                "0.853193",
                "41.24620",
                "2.062310",
                "1.2482985",
                "0.7517015",
                "-0.4137076",
            ],
        ),
        (
            5.0,
            0.75,
            [
                "0.7146425",
                "1.8250930",
                "0.836111",
                "40.26066",
                "2.013033",
                "1.2588303",
                "0.7411697",
                "-0.4153489",
            ],
        ),
        (
            6.0,
            0.75,
            [
                "0.6623959",
                "2.0312764",
                "0.837091",
                "40.16766",
                "2.008383",
                "1.2670781",
                "0.7329219",
                "-0.4167985",
            ],
        ),
        (
            8.0,
            0.75,
            [
                "0.5755240",
                "2.4529605",
                "0.867647",
                "41.38475",
                "2.069237",
                "1.2781164",
                "0.7218836",
                "-0.4193075",
            ],
        ),
        (
            10.0,
            0.75,
            [
                "0.5076807",
                "2.8830385",
                "0.916832",
                "43.51467",
                "2.175734",
                "1.2840510",
                "0.7159490",
                "-0.4213900",
            ],
        ),
    ];
    for (m, a, c) in table {
        check_row::<2>(
            &Row {
                mass_ratio: *m,
                alpha: *a,
                cols: *c,
            },
            0.05,
        );
    }
}

/// Notes §10, d = 3, x1 = 1/2, σ1 = σ2, m1/m2 = 4, φ = 0.1.
#[test]
fn reference_table_spheres() {
    let table: &[(f64, [&str; 8])] = &[
        (
            0.5,
            [
                "1.7211019",
                "2.3379268",
                "0.052882",
                "0.92552",
                "0.092552",
                "1.7455167",
                "0.6272417",
                "-0.5713789",
            ],
        ),
        (
            0.6,
            [
                "1.5875875",
                "2.0563790",
                "0.059615",
                "1.08773",
                "0.108773",
                "1.6371964",
                "0.6814018",
                "-0.5480635",
            ],
        ),
        (
            0.7,
            [
                "1.4147829",
                "1.7847407",
                "0.070067",
                "1.36968",
                "0.136968",
                "1.5148877",
                "0.7425562",
                "-0.5115556",
            ],
        ),
        (
            0.75,
            [
                "1.3093167",
                "1.6517279",
                "0.077720",
                "1.59922",
                "0.159922",
                "1.4471287",
                "0.7764357",
                "-0.4859864",
            ],
        ),
        (
            0.8,
            [
                "1.1868790",
                "1.5201167",
                "0.088218",
                "1.94619",
                "0.194619",
                "1.3739494",
                "0.8130253",
                "-0.4532851",
            ],
        ),
        (
            0.85,
            [
                "1.0414957",
                "1.3895476",
                "0.103715",
                "2.52745",
                "0.252745",
                "1.2943059",
                "0.8528470",
                "-0.4103557",
            ],
        ),
        (
            0.9,
            [
                "0.8615152",
                "1.2596381",
                "0.129756",
                "3.69378",
                "0.369378",
                "1.2068153",
                "0.8965924",
                "-0.3512827",
            ],
        ),
        (
            0.95,
            [
                "0.6170878",
                "1.1299596",
                "0.188179",
                "7.19952",
                "0.719952",
                "1.1095955",
                "0.9452023",
                "-0.2613777",
            ],
        ),
        (
            0.99,
            [
                "0.2788072",
                "1.0260432",
                "0.430812",
                "35.26867",
                "3.526867",
                "1.0230723",
                "0.9884639",
                "-0.1221514",
            ],
        ),
    ];
    for (a, c) in table {
        check_row::<3>(
            &Row {
                mass_ratio: 4.0,
                alpha: *a,
                cols: *c,
            },
            0.1,
        );
    }
}

/// Notes §7.1, closed form for one component, with the worked example d = 2, α = 0.9,
/// φ = 0.05: a/ν_0 = 0.3270618, θ = 183.557, Π = 9.17784, μ = 2.66584.
#[test]
fn one_species_worked_example() {
    let mix = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(0.9)
        .packing_fraction(0.05)
        .boltzmann()
        .build()
        .unwrap();
    let g = theory::dilute_grad::<2>(&mix).unwrap();
    let r = g.rheology();
    digits(g.shear_rate_over_nu0(), 0.3270618, 7);
    digits(r.reduced_temperature.unwrap().mean, 183.557, 3);
    digits(r.reduced_pressure.unwrap().mean, 9.17784, 5);
    digits(r.reduced_viscosity.unwrap().mean, 2.66584, 5);
}

/// The one-component closed form of notes §7.1 written out here, for d = 2, 3 and a range
/// of α: (a/ν_η)² = d z/(2(1−z)), P_yy/p = 1 − z, P_xx/p = 1 + (d−1) z, P_xy/p = −(a/ν_η)(1−z),
/// θ = (d+2)² v_d²/(64 K_d² φ² (a/ν_0)²), with z = (d+2)(1−α)/(2d+3−3α).
fn one_species_closed_form<const D: usize>()
where
    Dim<D>: Dimension,
{
    let d = D as f64;
    let kd = Dim::<D>::SOLID_ANGLE / (2.0 * core::f64::consts::PI.sqrt());
    let vd = Dim::<D>::VOLUME_FACTOR;
    for &alpha in &[0.05, 0.3, 0.5, 0.7, 0.9, 0.99] {
        for &phi in &[0.01, 0.05, 0.2] {
            let mix = DiscreteMixture::<D>::builder()
                .species(2.0, 1.5, 1.0)
                .restitution(alpha)
                .packing_fraction(phi)
                .boltzmann()
                .build()
                .unwrap();
            let g = theory::dilute_grad::<D>(&mix).unwrap();
            let z = (d + 2.0) * (1.0 - alpha) / (2.0 * d + 3.0 - 3.0 * alpha);
            let a_eta = (d * z / (2.0 * (1.0 - z))).sqrt();
            let nu_eta_over_nu0 = (1.0 + alpha) * (2.0 * d + 3.0 - 3.0 * alpha) / (4.0 * d);
            let a_nu0 = a_eta * nu_eta_over_nu0;
            let p = g.pressure();
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
            assert!(close(g.shear_rate_over_nu0(), a_nu0), "alpha {alpha}");
            assert!(close(p.get(1, 1), 1.0 - z));
            assert!(close(p.get(0, 0), 1.0 + (d - 1.0) * z));
            assert!(close(p.get(0, 1), -a_eta * (1.0 - z)));
            // Mixture unit: a* = (a/ν_0) 4K_d/(d+2).
            assert!(close(g.reduced_shear_rate, a_nu0 * 4.0 * kd / (d + 2.0)));
            let theta = (d + 2.0).powi(2) * vd * vd / (64.0 * kd * kd * phi * phi * a_nu0 * a_nu0);
            let r = g.rheology();
            let rel = |x: f64, y: f64| ((x - y) / y).abs() < 1e-12;
            assert!(rel(r.reduced_temperature.unwrap().mean, theta));
            assert!(rel(r.reduced_pressure.unwrap().mean, phi * theta));
            assert!(rel(
                r.reduced_viscosity.unwrap().mean,
                phi * theta * (a_eta * (1.0 - z))
            ));
            assert_eq!(r.temperature_ratio.mean, 1.0);
            assert!((r.energy_balance.unwrap().mean - 1.0).abs() < 1e-12);
            // The Rheology's units n σ^(d−1) √(T/m): a/(nσ^(d−1)√(T/m)) = 2a* since
            // ν = n σ^(d−1) · 2√(T/m), and ζ/(nσ^(d−1)√(T/m)) = (2K_d/d)(1 − α²).
            assert!(close(r.reduced_shear_rate.mean, 2.0 * g.reduced_shear_rate));
            assert!(close(
                r.reduced_cooling_rate.mean,
                2.0 * kd / d * (1.0 - alpha * alpha)
            ));
            assert!(close(r.compressibility.mean, 1.0));
            assert!(close(r.first_normal_stress_difference.mean, d * z));
        }
    }
}

#[test]
fn one_species_matches_closed_form() {
    one_species_closed_form::<2>();
    one_species_closed_form::<3>();
}

/// Notes §7.2: identical species give γ = 1 and the one-component results, for any x1.
fn identical_species<const D: usize>()
where
    Dim<D>: Dimension,
{
    for &alpha in &[0.5, 0.8, 0.99] {
        let one = DiscreteMixture::<D>::builder()
            .species(1.0, 1.0, 1.0)
            .restitution(alpha)
            .packing_fraction(0.1)
            .boltzmann()
            .build()
            .unwrap();
        let g1 = theory::dilute_grad::<D>(&one).unwrap();
        for &x1 in &[0.2, 0.5, 1e-4] {
            let mix = DiscreteMixture::<D>::binary()
                .mole_fraction(x1)
                .restitution(alpha)
                .packing_fraction(0.1)
                .boltzmann()
                .build()
                .unwrap();
            let g = theory::dilute_grad::<D>(&mix).unwrap();
            assert!((g.temperature_ratio - 1.0).abs() < 1e-10);
            let (r, r1) = (g.rheology(), g1.rheology());
            let rel = |x: f64, y: f64| ((x - y) / y).abs() < 1e-10;
            assert!(rel(
                r.reduced_temperature.unwrap().mean,
                r1.reduced_temperature.unwrap().mean
            ));
            assert!(rel(
                r.reduced_viscosity.unwrap().mean,
                r1.reduced_viscosity.unwrap().mean
            ));
            assert!(rel(
                r.reduced_pressure.unwrap().mean,
                r1.reduced_pressure.unwrap().mean
            ));
            assert!(rel(g.reduced_shear_rate, g1.reduced_shear_rate));
        }
    }
}

#[test]
fn identical_species_reduce_to_one_component() {
    identical_species::<2>();
    identical_species::<3>();
}

fn ratio_matches(a: &GradSolution<2>, b: &GradSolution<2>) -> bool {
    (a.reduced_shear_rate - b.reduced_shear_rate).abs() < 1e-10 * a.reduced_shear_rate
}

/// Relabelling: (m1/m2, σ1/σ2, x1, α11, α22) and (m2/m1, σ2/σ1, x2, α22, α11) describe the
/// same mixture, with γ → 1/γ and the partial tensors swapped (notes §7.2).
fn swap_labels<const D: usize>()
where
    Dim<D>: Dimension,
{
    for &(mr, sr, x1, a11, a22, a12) in &[
        (4.0, 1.0, 0.5, 0.9, 0.9, 0.9),
        (0.1, 2.0, 0.3, 0.7, 0.95, 0.8),
        (30.0, 0.5, 0.01, 0.5, 0.9, 0.6),
    ] {
        // Species (m, σ, x): (1, 1, x1) and (1/mr, 1/sr, 1 − x1), in either order.
        let build = |first: (f64, f64, f64), second: (f64, f64, f64), a11: f64, a22: f64| {
            DiscreteMixture::<D>::builder()
                .species(first.0, first.1, first.2)
                .species(second.0, second.1, second.2)
                .restitution_matrix(vec![vec![a11, a12], vec![a12, a22]])
                .number_density(0.05)
                .boltzmann()
                .build()
                .unwrap()
        };
        let one = (1.0, 1.0, x1);
        let two = (1.0 / mr, 1.0 / sr, 1.0 - x1);
        let a = theory::dilute_grad::<D>(&build(one, two, a11, a22)).unwrap();
        let b = theory::dilute_grad::<D>(&build(two, one, a22, a11)).unwrap();
        let rel = |x: f64, y: f64| (x - y).abs() <= 1e-10 * y.abs().max(1e-300);
        assert!(rel(a.temperature_ratio, 1.0 / b.temperature_ratio));
        assert!(rel(a.reduced_shear_rate, b.reduced_shear_rate));
        // T = 1 in both, so the physical shear rate agrees too.
        assert!(rel(a.shear_rate, b.shear_rate));
        for (pa, pb) in [(0usize, 1usize), (1, 0)] {
            for k in 0..D {
                for l in 0..D {
                    let (x, y) = (
                        a.partial_pressure[pa].get(k, l),
                        b.partial_pressure[pb].get(k, l),
                    );
                    assert!((x - y).abs() < 1e-10, "P_{pa}[{k}{l}]: {x} vs {y}");
                }
            }
        }
        assert!(rel(a.cooling_rate, b.cooling_rate));
    }
}

#[test]
fn relabelling_species_changes_nothing() {
    swap_labels::<2>();
    swap_labels::<3>();
}

/// Notes §6: in the Boltzmann limit θ ∝ φ⁻², μ and Π ∝ φ⁻¹, and a*, T1/T2, P* do not
/// depend on φ; halving φ multiplies θ by 4 and μ, Π by 2.
#[test]
fn packing_fraction_scaling() {
    for &(phi, half) in &[(0.05, 0.025), (0.2, 0.1)] {
        let a = theory::dilute_grad::<2>(&binary::<2>(4.0, 0.8, phi)).unwrap();
        let b = theory::dilute_grad::<2>(&binary::<2>(4.0, 0.8, half)).unwrap();
        assert!(ratio_matches(&a, &b));
        let (ra, rb) = (a.rheology(), b.rheology());
        let q = |f: fn(&Rheology) -> f64| f(&rb) / f(&ra);
        assert!((q(|r| r.reduced_temperature.unwrap().mean) - 4.0).abs() < 1e-12);
        assert!((q(|r| r.reduced_viscosity.unwrap().mean) - 2.0).abs() < 1e-12);
        assert!((q(|r| r.reduced_pressure.unwrap().mean) - 2.0).abs() < 1e-12);
        assert!((a.temperature_ratio - b.temperature_ratio).abs() < 1e-13);
    }
}

/// Notes §7.3, elastic limit at ε = 1 − α = 1e−7 (x1 = 1/2, σ1 = σ2, m1/m2 = 4): a*²/ε,
/// (T1/T2 − 1)/ε and η* = −P*_xy/a* as printed (six digits, "to six digits" in the notes);
/// one component in 2D: a*²/ε = π, η* = 1/√π.
#[test]
fn elastic_limit() {
    let eps = 1e-7;
    let cases: [(usize, f64, f64, f64); 2] = [
        (2, 2.486128, 2.509276, 0.694645),
        (3, 7.812969, 2.606063, 0.442079),
    ];
    for (d, a2, gamma, eta) in cases {
        let g = if d == 2 {
            let s = theory::dilute_grad::<2>(&binary::<2>(4.0, 1.0 - eps, 0.1)).unwrap();
            (
                s.reduced_shear_rate,
                s.temperature_ratio,
                s.reduced_viscosity(),
            )
        } else {
            let s = theory::dilute_grad::<3>(&binary::<3>(4.0, 1.0 - eps, 0.1)).unwrap();
            (
                s.reduced_shear_rate,
                s.temperature_ratio,
                s.reduced_viscosity(),
            )
        };
        // Printed to six decimals: half a unit, 5e−7, plus 1e−7 for evaluating the ε → 0
        // limits at finite ε (their O(ε) drift is ~1e−7 here: a*²/ε moves by 2e−7 between
        // ε = 1e−7 and the one-component closed form below).
        let tol = 5e-7 + 1e-7;
        assert!(
            (g.0 * g.0 / eps - a2).abs() < tol,
            "d = {d}: a*^2/eps = {}",
            g.0 * g.0 / eps
        );
        assert!(
            (((g.1 - 1.0) / eps) - gamma).abs() < tol,
            "d = {d}: {}",
            (g.1 - 1.0) / eps
        );
        assert!((g.2 - eta).abs() < 5e-7, "d = {d}: eta* = {}", g.2);
    }
    let one = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(1.0 - eps)
        .packing_fraction(0.1)
        .boltzmann()
        .build()
        .unwrap();
    let s = theory::dilute_grad::<2>(&one).unwrap();
    let pi = core::f64::consts::PI;
    // Exact limits, so only the O(ε) drift remains: 2.3e−7 and 7e−8 at ε = 1e−7.
    assert!((s.reduced_shear_rate.powi(2) / eps - pi).abs() < 5e-7);
    assert!((s.reduced_viscosity() - 1.0 / pi.sqrt()).abs() < 2e-7);
}

#[test]
fn elastic_particles_are_rejected() {
    let err = theory::dilute_grad::<2>(&binary::<2>(4.0, 1.0, 0.1)).unwrap_err();
    assert!(matches!(err, Error::OutOfRange { .. }), "{err}");
}

/// Three species: every species balances its own viscous heating, a P_i,xy = −(d/2) p_i ζ_i
/// (per nT: a P*_i,xy = −(d/2) x_i γ_i ζ_i), and the heavier species run hotter.
#[test]
fn three_species_balance_energy_species_by_species() {
    let x = [0.3, 0.3, 0.4];
    let mix = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, x[0])
        .species(2.0, 1.0, x[1])
        .species(3.0, 1.0, x[2])
        .restitution(0.8)
        .boltzmann()
        .build()
        .unwrap();
    let grad = theory::dilute_grad::<2>(&mix).unwrap();
    let gamma = &grad.temperature_fractions;
    assert!(gamma[0] < gamma[1] && gamma[1] < gamma[2], "{gamma:?}");
    let sum: f64 = x.iter().zip(gamma).map(|(x, g)| x * g).sum();
    assert!((sum - 1.0).abs() < 1e-14, "{sum}");
    for i in 0..3 {
        let work = grad.shear_rate * grad.partial_pressure[i].get(0, 1);
        let loss = -x[i] * gamma[i] * grad.partial_cooling_rates[i];
        assert!(
            (work - loss).abs() < 1e-12 * loss.abs(),
            "species {i}: a P_xy = {work:e}, -(d/2) p zeta = {loss:e}"
        );
    }
    assert_eq!(grad.temperature_ratio, gamma[0] / gamma[1]);
}

/// Notes §7.4: with a tracer species 1 (x1 → 0) the host obeys the one-component solution.
#[test]
fn tracer_host_is_one_component() {
    for &x1 in &[0.0, 1e-8] {
        let mix = DiscreteMixture::<3>::binary()
            .mass_ratio(50.0)
            .size_ratio(0.5)
            .mole_fraction(x1)
            .restitution(0.8)
            .number_density(0.05)
            .boltzmann()
            .build()
            .unwrap();
        let host = DiscreteMixture::<3>::builder()
            .species(mix.mass(1), mix.diameter(1), 1.0)
            .restitution(0.8)
            .number_density(0.05)
            .boltzmann()
            .build()
            .unwrap();
        let g = theory::dilute_grad::<3>(&mix).unwrap();
        let h = theory::dilute_grad::<3>(&host).unwrap();
        assert!(g.temperature_ratio.is_finite() && g.temperature_ratio > 0.0);
        // Species 2's tensor in units of its own n_2 T_2 is the host's P/(nT), and the shear
        // rate scales as √T_2; the tracer perturbs the host at O(x1 T1/T2) (it carries
        // energy x1 T1 per particle of the mixture).
        let gamma2 = g.temperature_fractions[1];
        let tol = 1e-12 + 10.0 * x1 * g.temperature_ratio;
        let own = g.partial_pressure[1].scaled(1.0 / ((1.0 - x1) * gamma2));
        for k in 0..3 {
            for l in 0..3 {
                let diff = own.get(k, l) - h.partial_pressure[0].get(k, l);
                assert!(diff.abs() < tol, "x1 = {x1}: P2[{k}{l}] off by {diff}");
            }
        }
        let a_host = g.shear_rate / gamma2.sqrt();
        assert!(((a_host - h.shear_rate) / h.shear_rate).abs() < tol);
    }
}

/// Notes §6, the φ dependence in closed form for unequal sizes and masses:
/// θ = μ_21 v_d² M_d² / [2 a*² φ² (σ_12/σ_1)^(2(d−1))], Π = (φ/M_d) θ, μ = (φ/M_d) θ |P*_xy|,
/// with M_d = x_1 + x_2 (σ_2/σ_1)^d.
fn reduced_quantities_closed_form<const D: usize>()
where
    Dim<D>: Dimension,
{
    let d = D as i32;
    for &(mr, sr, x1, phi) in &[
        (4.0, 2.0, 0.3, 0.05),
        (0.2, 0.5, 0.8, 0.01),
        (30.0, 3.0, 0.5, 0.2),
    ] {
        let mix = DiscreteMixture::<D>::binary()
            .mass_ratio(mr)
            .size_ratio(sr)
            .mole_fraction(x1)
            .restitution_11(0.8)
            .restitution_22(0.7)
            .restitution_12(0.9)
            .packing_fraction(phi)
            .boltzmann()
            .build()
            .unwrap();
        let g = theory::dilute_grad::<D>(&mix).unwrap();
        let r = g.rheology();
        let mu21 = mix.mass_fraction(1, 0);
        let sigma_ratio = 1.0 / sr; // σ_2/σ_1
        let m_d = x1 + (1.0 - x1) * sigma_ratio.powi(d);
        let s12 = 0.5 * (1.0 + sigma_ratio); // σ_12/σ_1
        let vd = Dim::<D>::VOLUME_FACTOR;
        let a = g.reduced_shear_rate;
        let theta = mu21 * vd * vd * m_d * m_d / (2.0 * a * a * phi * phi * s12.powi(2 * (d - 1)));
        let rel = |x: f64, y: f64| ((x - y) / y).abs() < 1e-12;
        assert!(rel(r.reduced_temperature.unwrap().mean, theta));
        assert!(rel(r.reduced_pressure.unwrap().mean, phi / m_d * theta));
        assert!(rel(
            r.reduced_viscosity.unwrap().mean,
            phi / m_d * theta * g.pressure().get(0, 1).abs()
        ));
    }
}

#[test]
fn reduced_quantities_match_closed_form() {
    reduced_quantities_closed_form::<2>();
    reduced_quantities_closed_form::<3>();
}
