//! Homogeneous cooling state: partial cooling rates, the temperature ratio, the first-Sonine
//! cumulants and Haff's law, against the tables of the theory notes (theory-enskog-ns.md §4,
//! §7) and closed forms written out here.
//!
//! Tolerances: tabulated values are checked to half a unit of their last printed digit.

use granular_rheology::prelude::*;
use granular_rheology::theory;

const PI: f64 = core::f64::consts::PI;

fn within_printed(got: f64, printed: &str, what: &str) {
    within_units(got, printed, 0.5, what)
}

/// |got − printed| ≤ `units` units of the last printed digit.
fn within_units(got: f64, printed: &str, units: f64, what: &str) {
    let want: f64 = printed.parse().unwrap();
    let decimals = printed.split('.').nth(1).map_or(0, |f| f.len() as i32);
    let tol = units * 10f64.powi(-decimals) * (1.0 + 1e-9);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, notes print {printed}"
    );
}

fn mixture<const D: usize>(
    mass_ratio: f64,
    size_ratio: f64,
    alpha: f64,
    phi: Option<f64>,
) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    let b = DiscreteMixture::<D>::binary()
        .mass_ratio(mass_ratio)
        .size_ratio(size_ratio)
        .mole_fraction(0.5)
        .restitution(alpha);
    match phi {
        Some(phi) => b.packing_fraction(phi).build().unwrap(),
        None => b.packing_fraction(0.1).boltzmann().build().unwrap(),
    }
}

/// Notes §4.2: Maxwellian HCS T1/T2 at x1 = 1/2, σ1 = σ2; the same for d = 2, 3 and any φ.
#[test]
fn temperature_ratio_table() {
    let table = [
        (0.75, ["1.161375", "1.444158", "2.393019"]),
        (0.90, ["1.059572", "1.156641", "1.463850"]),
    ];
    for (alpha, cols) in table {
        for (mass_ratio, printed) in [2.0, 4.0, 10.0].into_iter().zip(cols) {
            for phi in [None, Some(0.1), Some(0.2)] {
                let r2 = theory::cooling_state::<2>(&mixture::<2>(mass_ratio, 1.0, alpha, phi))
                    .unwrap()
                    .temperature_ratio;
                let r3 = theory::cooling_state::<3>(&mixture::<3>(mass_ratio, 1.0, alpha, phi))
                    .unwrap()
                    .temperature_ratio;
                within_printed(
                    r2,
                    printed,
                    &format!("2D, alpha {alpha}, m1/m2 {mass_ratio}"),
                );
                within_printed(
                    r3,
                    printed,
                    &format!("3D, alpha {alpha}, m1/m2 {mass_ratio}"),
                );
                // For equal sizes the ratio depends on neither φ nor d.
                assert!((r2 - r3).abs() < 1e-12);
            }
        }
    }
}

/// Notes §4.3, the "theory" columns of the dilute DSMC comparison: Maxwellian ratio, ratio
/// with the cumulants, and (a1, a2), as printed (5 decimals for the ratios, 3 for a_i).
#[test]
fn sonine_cumulant_table() {
    type Case = (usize, f64, f64, [&'static str; 4]);
    let cases: [Case; 6] = [
        (3, 4.0, 1.0, ["1.44416", "1.43332", "0.013", "-0.012"]),
        (3, 4.0, 1.0, ["1.15664", "1.15063", "-0.007", "-0.015"]),
        (3, 10.0, 1.0, ["2.39302", "2.37983", "0.014", "-0.008"]),
        (3, 1.0, 2.0, ["0.83905", "0.84297", "-0.004", "0.011"]),
        (2, 4.0, 1.0, ["1.44416", "1.42916", "0.019", "-0.016"]),
        (2, 1.0, 2.0, ["0.91507", "0.91763", "-0.012", "-0.002"]),
    ];
    let alphas = [0.75, 0.9, 0.75, 0.75, 0.75, 0.75];
    for ((d, mr, sr, cols), alpha) in cases.into_iter().zip(alphas) {
        let hcs = if d == 2 {
            theory::cooling_state::<2>(&mixture::<2>(mr, sr, alpha, None)).unwrap()
        } else {
            theory::cooling_state::<3>(&mixture::<3>(mr, sr, alpha, None)).unwrap()
        };
        let what = format!("d {d}, m1/m2 {mr}, s1/s2 {sr}, alpha {alpha}");
        let sonine = hcs.sonine.as_ref().expect("first-Sonine branch");
        // The 2D σ1/σ2 = 2 Maxwellian entry, 0.91507, is one unit high in its last digit: the
        // root of ζ_1 = ζ_2 is 0.91506459 (also found by an independent bisection outside this
        // crate), which rounds to 0.91506. Allow one unit there.
        let units = if d == 2 && sr == 2.0 { 1.0 } else { 0.5 };
        within_units(hcs.temperature_ratio, cols[0], units, &what);
        within_printed(sonine.temperature_ratio, cols[1], &what);
        within_printed(sonine.cumulants[0], cols[2], &what);
        within_printed(sonine.cumulants[1], cols[3], &what);
        // ζ_1 = ζ_2 in both branches.
        let z = &sonine.partial_cooling_rates;
        assert!(((z[0] - z[1]) / z[0]).abs() < 1e-12);
        let z = &hcs.partial_cooling_rates;
        assert!(((z[0] - z[1]) / z[0]).abs() < 1e-12);
    }
}

/// Notes §7 and §4.3: one species, ζ* = (2K_d/d) χ (1−α²)(1 + 3a₂/16) in units of
/// n σ^(d−1) √(T/m), with van Noije & Ernst's a₂; the printed table values.
#[test]
fn one_component_cooling_rate_table() {
    let table: [(usize, f64, f64, &str, &str); 5] = [
        (2, 0.0, 0.5, "1.32934039", "1.35000371"),
        (2, 0.1, 0.9, "0.39757125", "0.39556886"),
        (3, 0.0, 0.5, "1.77245385", "1.78988782"),
        (3, 0.1, 0.9, "0.58514480", "0.58354731"),
        (3, 0.2, 0.99, "0.08266836", "0.08263141"),
    ];
    for (d, phi, alpha, maxwell, sonine) in table {
        let what = format!("d {d}, phi {phi}, alpha {alpha}");
        let (state, rheology, sonine_rheology) = if d == 2 {
            let b = DiscreteMixture::<2>::builder()
                .species(2.0, 0.7, 1.0)
                .restitution(alpha);
            let m = if phi == 0.0 {
                b.number_density(0.3).boltzmann().build().unwrap()
            } else {
                b.packing_fraction(phi).build().unwrap()
            };
            let s = theory::cooling_state::<2>(&m).unwrap();
            (s.clone(), s.rheology(), s.sonine_rheology().unwrap())
        } else {
            let b = DiscreteMixture::<3>::builder()
                .species(2.0, 0.7, 1.0)
                .restitution(alpha);
            let m = if phi == 0.0 {
                b.number_density(0.3).boltzmann().build().unwrap()
            } else {
                b.packing_fraction(phi).build().unwrap()
            };
            let s = theory::cooling_state::<3>(&m).unwrap();
            (s.clone(), s.rheology(), s.sonine_rheology().unwrap())
        };
        within_printed(rheology.reduced_cooling_rate.mean, maxwell, &what);
        within_printed(state.reduced_cooling_rate(), maxwell, &what);
        within_printed(sonine_rheology.reduced_cooling_rate.mean, sonine, &what);
        assert!(rheology.reduced_viscosity.is_none() && rheology.reduced_temperature.is_none());
        assert_eq!(rheology.shear_rate, 0.0);
        assert!(rheology.kurtosis[0].is_none());
        assert!(sonine_rheology.kurtosis[0].is_some());
    }
}

/// van Noije & Ernst's a₂ as printed in the notes (§7): d = 3, α = 0.5: 0.05246, α = 0.9:
/// −0.01456; d = 2, α = 0.5: 0.08290, α = 0.9: −0.02686. The one-species first-Sonine
/// solution of the general mixture equations reproduces the closed form, and ζ = ζ_M(1 + 3a₂/16).
#[test]
fn van_noije_ernst_cumulant() {
    within_printed(
        theory::van_noije_ernst_a2::<3>(0.5).unwrap(),
        "0.05246",
        "3D 0.5",
    );
    within_printed(
        theory::van_noije_ernst_a2::<3>(0.9).unwrap(),
        "-0.01456",
        "3D 0.9",
    );
    within_printed(
        theory::van_noije_ernst_a2::<2>(0.5).unwrap(),
        "0.08290",
        "2D 0.5",
    );
    within_printed(
        theory::van_noije_ernst_a2::<2>(0.9).unwrap(),
        "-0.02686",
        "2D 0.9",
    );
    assert_eq!(theory::van_noije_ernst_a2::<3>(1.0).unwrap(), 0.0);
    assert!(theory::van_noije_ernst_a2::<3>(0.0).is_err());
    for &alpha in &[0.1, 0.5, 0.8, 0.95] {
        for x1 in [0.3, 1e-4] {
            // Identical species in a binary mixture: every a_i is the one-component a₂.
            let mix = DiscreteMixture::<3>::binary()
                .mole_fraction(x1)
                .restitution(alpha)
                .packing_fraction(0.2)
                .build()
                .unwrap();
            let s = theory::cooling_state::<3>(&mix).unwrap();
            let b = s.sonine.unwrap();
            let a2 = theory::van_noije_ernst_a2::<3>(alpha).unwrap();
            for a in &b.cumulants {
                assert!((a - a2).abs() < 1e-12, "alpha {alpha}: {a} vs {a2}");
            }
            let expected = s.cooling_rate * (1.0 + 3.0 * a2 / 16.0);
            assert!(((b.cooling_rate - expected) / expected).abs() < 1e-12);
            // Identical species take T1 = T2 without solving; masses 1 ± δ apart, δ = 1e−6, go
            // through the root finders and must land within O(δ) of the same state (measured:
            // T1/T2 − 1 = ±0.87δ at most, a_i − a₂ below 0.09δ).
            for mr in [1.0 + 1e-6, 1.0 - 1e-6] {
                let near = DiscreteMixture::<3>::binary()
                    .mass_ratio(mr)
                    .mole_fraction(x1)
                    .restitution(alpha)
                    .packing_fraction(0.2)
                    .build()
                    .unwrap();
                let s = theory::cooling_state::<3>(&near).unwrap();
                let b = s.sonine.unwrap();
                assert!(
                    (s.temperature_ratio - 1.0).abs() < 2e-6,
                    "{}",
                    s.temperature_ratio
                );
                assert!(
                    (b.temperature_ratio - 1.0).abs() < 2e-6,
                    "{}",
                    b.temperature_ratio
                );
                for a in &b.cumulants {
                    assert!(
                        (a - a2).abs() < 1e-6,
                        "alpha {alpha}, m1/m2 {mr}: {a} vs {a2}"
                    );
                }
            }
        }
    }
}

/// Half-integer gamma ratio Γ((d+3)/2)/Γ(d/2): 3√π/4 for d = 2, 4/√π for d = 3.
fn gamma_ratio(d: usize) -> f64 {
    if d == 2 {
        0.75 * PI.sqrt()
    } else {
        4.0 / PI.sqrt()
    }
}

/// The total cooling rate Σ_i x_i T_i ζ_i / T equals the paper's Eq. (10) at zero shear
/// evaluated directly with Maxwellians: ζ = (1/(2d nT)) Σ_ij m_ij χ_ij σ_ij^(d−1) (1−α_ij²)
/// n_i n_j B_3 ⟨g³⟩, ⟨g³⟩ = Γ((d+3)/2)/Γ(d/2) (2(T_i/m_i + T_j/m_j))^(3/2), for unequal sizes,
/// restitution coefficients and temperatures.
fn total_cooling_rate_is_equation_10<const D: usize>()
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::binary()
        .mass_ratio(2.5)
        .size_ratio(1.6)
        .mole_fraction(0.4)
        .restitution_11(0.6)
        .restitution_22(0.95)
        .restitution_12(0.8)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let temps = [1.7, 0.4];
    let zeta = theory::partial_cooling_rates::<D>(&mix, &temps).unwrap();
    let n = mix.number_density();
    let t: f64 = (0..2).map(|i| mix.mole_fraction(i) * temps[i]).sum();
    let total: f64 = (0..2)
        .map(|i| mix.mole_fraction(i) * temps[i] * zeta[i])
        .sum::<f64>()
        / t;
    let d = D as f64;
    let mut eq10 = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            let alpha = mix.restitution(i, j);
            let s = temps[i] / mix.mass(i) + temps[j] / mix.mass(j);
            eq10 += mix.reduced_mass(i, j)
                * mix.contact_value(i, j)
                * mix.contact_distance(i, j).powi(D as i32 - 1)
                * (1.0 - alpha * alpha)
                * mix.partial_density(i)
                * mix.partial_density(j)
                * Dim::<D>::hemisphere_moment(3)
                * gamma_ratio(D)
                * (2.0 * s).powf(1.5);
        }
    }
    eq10 /= 2.0 * d * n * t;
    assert!(((total - eq10) / eq10).abs() < 1e-13, "{total} vs {eq10}");
}

#[test]
fn total_cooling_rate_matches_equation_10() {
    total_cooling_rate_is_equation_10::<2>();
    total_cooling_rate_is_equation_10::<3>();
}

/// Elastic mixtures: equipartition and no cooling; elastic collisions conserve energy, so
/// n_1 T ζ_1 + n_2 T ζ_2 = 0 at any temperatures.
#[test]
fn elastic_mixture_does_not_cool() {
    let mix = mixture::<3>(4.0, 2.0, 1.0, Some(0.1));
    let hcs = theory::cooling_state::<3>(&mix).unwrap();
    assert_eq!(hcs.temperature_ratio, 1.0);
    assert!(hcs.cooling_rate.abs() < 1e-15);
    let temps = [1.3, 0.8];
    let z = theory::partial_cooling_rates::<3>(&mix, &temps).unwrap();
    let balance = 0.5 * temps[0] * z[0] + 0.5 * temps[1] * z[1];
    assert!(balance.abs() < 1e-14 * (temps[0] * z[0]).abs());
    // `cooling_state` takes equipartition for elastic mixtures without solving; check that it
    // is the root: both rates vanish there (to rounding; the pair terms are of order one).
    let z = theory::partial_cooling_rates::<3>(&mix, &[1.0, 1.0]).unwrap();
    assert!(z.iter().all(|z| z.abs() < 1e-14), "{z:?}");
    // And the solved ratio tends to it continuously: T1/T2 − 1 = C ε + O(ε²) at α = 1 − ε.
    let ratio = |eps: f64| {
        theory::cooling_state::<3>(&mixture::<3>(4.0, 2.0, 1.0 - eps, Some(0.1)))
            .unwrap()
            .temperature_ratio
    };
    let (c6, c7) = ((ratio(1e-6) - 1.0) / 1e-6, (ratio(1e-7) - 1.0) / 1e-7);
    assert!(c6.is_finite() && c6.abs() < 10.0, "C = {c6}");
    assert!((c6 - c7).abs() < 1e-4 * c6.abs().max(1.0), "{c6} vs {c7}");
}

/// Relabelling the species leaves the HCS unchanged with T1/T2 → T2/T1.
#[test]
fn cooling_state_relabelling() {
    let build = |first: (f64, f64, f64), second: (f64, f64, f64), a11: f64, a22: f64| {
        DiscreteMixture::<3>::builder()
            .species(first.0, first.1, first.2)
            .species(second.0, second.1, second.2)
            .restitution_matrix(vec![vec![a11, 0.7], vec![0.7, a22]])
            .packing_fraction(0.15)
            .build()
            .unwrap()
    };
    let (one, two) = ((1.0, 1.0, 0.2), (7.0, 1.8, 0.8));
    let a = theory::cooling_state::<3>(&build(one, two, 0.5, 0.9)).unwrap();
    let b = theory::cooling_state::<3>(&build(two, one, 0.9, 0.5)).unwrap();
    let rel = |x: f64, y: f64| ((x - y) / y).abs() < 1e-10;
    assert!(rel(a.temperature_ratio, 1.0 / b.temperature_ratio));
    assert!(rel(a.cooling_rate, b.cooling_rate));
    assert!(rel(a.compressibility, b.compressibility));
    let (sa, sb) = (a.sonine.unwrap(), b.sonine.unwrap());
    assert!(rel(sa.temperature_ratio, 1.0 / sb.temperature_ratio));
    assert!(rel(sa.cumulants[0], sb.cumulants[1]));
    assert!(rel(sa.cumulants[1], sb.cumulants[0]));
}

/// Haff's law solves dT/dt = −ζ(T) T with ζ = ζ_0 √(T/T_0): compare with a fourth-order
/// Runge–Kutta integration (step 1e-3, error ~1e-13).
#[test]
fn haff_law_solves_the_cooling_equation() {
    let (t0, zeta0) = (2.0, 0.8);
    let rhs = |t: f64| -zeta0 * (t / t0).sqrt() * t;
    let (mut temp, mut time, h) = (t0, 0.0, 1e-3);
    assert_eq!(theory::haff_temperature(t0, zeta0, 0.0).unwrap(), t0);
    for step in 1..=20_000 {
        let k1 = rhs(temp);
        let k2 = rhs(temp + 0.5 * h * k1);
        let k3 = rhs(temp + 0.5 * h * k2);
        let k4 = rhs(temp + h * k3);
        temp += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        time += h;
        if step % 5000 == 0 {
            let haff = theory::haff_temperature(t0, zeta0, time).unwrap();
            assert!(
                ((temp - haff) / haff).abs() < 1e-10,
                "t = {time}: {temp} vs {haff}"
            );
        }
    }
    // Invalid arguments are errors, not garbage.
    for (t0, zeta0, t, name) in [
        (0.0, 0.8, 1.0, "t0"),
        (f64::NAN, 0.8, 1.0, "t0"),
        (1.0, -0.1, 1.0, "zeta0"),
        (1.0, f64::INFINITY, 1.0, "zeta0"),
        (1.0, 0.8, -1.0, "t (time)"),
        (1.0, 0.8, f64::NAN, "t (time)"),
    ] {
        match theory::haff_temperature(t0, zeta0, t) {
            Err(Error::OutOfRange { name: got, .. }) => {
                assert!(got.starts_with(name), "{got} for ({t0}, {zeta0}, {t})")
            }
            other => panic!("({t0}, {zeta0}, {t}): {other:?}"),
        }
    }
    // No cooling: T stays T_0.
    assert_eq!(theory::haff_temperature(t0, 0.0, 1e9).unwrap(), t0);
    // The Maxwellian HCS cooling rate of one species feeds the law directly.
    let mix = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let hcs = theory::cooling_state::<2>(&mix).unwrap();
    let chi = mix.contact_value(0, 0);
    let zeta = PI.sqrt() * chi * (1.0 - 0.81) * mix.number_density();
    assert!((hcs.cooling_rate - zeta).abs() < 1e-14 * zeta);
}

/// x1 → 0 and x1 → 1: the HCS stays finite and the host keeps the one-component rate.
///
/// The host's partial rate ζ_h at its temperature T_h = γ_h T is compared with the cooling
/// state of the host species alone at the same packing fraction, scaled by √γ_h (ζ ∝ √T). A
/// vanishing tracer leaves the host exactly one-component (rounding, 1e−12). A tracer at mole
/// fraction x changes ζ_h at O(x), through its collisions with the host and the contact
/// values; here the coefficient is below 10 (measured: the big, heavy tracer at x1 = 1e−6 moves
/// ζ_2 by 7.6e−6, the small, light one at x2 = 1e−6 moves ζ_1 by 6.7e−7), so 1e−4 bounds the
/// relative change with margin, while a host rate that lost or doubled its self-collisions
/// would miss by order one.
#[test]
fn tracer_limits() {
    for x1 in [0.0, 1e-6, 1.0 - 1e-6, 1.0] {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(20.0)
            .size_ratio(2.0)
            .mole_fraction(x1)
            .restitution(0.8)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let hcs = theory::cooling_state::<2>(&mix).unwrap();
        assert!(hcs.temperature_ratio.is_finite() && hcs.temperature_ratio > 0.0);
        assert!(hcs.cooling_rate.is_finite() && hcs.cooling_rate > 0.0);
        let r = hcs.rheology();
        assert!(r.temperature_fractions.iter().all(|g| g.mean > 0.0));

        let host = if x1 < 0.5 { 1 } else { 0 };
        let tracer_fraction = mix.mole_fraction(1 - host);
        let alone = DiscreteMixture::<2>::builder()
            .species(mix.mass(host), mix.diameter(host), 1.0)
            .restitution(0.8)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let one = theory::cooling_state::<2>(&alone).unwrap();
        let gamma = hcs.temperature_fractions[host];
        let expected = one.cooling_rate * gamma.sqrt();
        let got = hcs.partial_cooling_rates[host];
        let change = (got / expected - 1.0).abs();
        let tol = if tracer_fraction == 0.0 { 1e-12 } else { 1e-4 };
        assert!(
            change <= tol,
            "x1 = {x1}: host zeta {got} vs one-component {expected} (relative {change:e})"
        );
        // The total rate is the host's up to the tracer's weight.
        assert!(((hcs.cooling_rate - gamma * got) / hcs.cooling_rate).abs() < 1e-4);
    }
}
