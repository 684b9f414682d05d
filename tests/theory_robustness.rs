//! Robustness sweeps of the theory routes: α from 0.05 to 0.99, mass ratios 1e-2 to 1e2,
//! size ratios 1/4 to 4, x1 ∈ {1e-4, 1/2, 1 − 1e-4} and unequal α_ij, in 2D and 3D. Every call
//! must give a finite, physical result that satisfies the equations it solves, re-evaluated
//! here from the returned fields. The dilute Grad solution must always exist with exactly one
//! root (as in the theory notes' scan of 1470 parameter sets), the HCS likewise, and at
//! φ = 0.2 the Navier–Stokes route solves every case.

use granular_rheology::prelude::*;
use granular_rheology::theory;

const ALPHAS: [f64; 6] = [0.05, 0.2, 0.5, 0.8, 0.95, 0.99];
const MASS_RATIOS: [f64; 5] = [1e-2, 0.1, 1.0, 10.0, 1e2];
const SIZE_RATIOS: [f64; 3] = [0.25, 1.0, 4.0];
const MOLE_FRACTIONS: [f64; 3] = [1e-4, 0.5, 1.0 - 1e-4];
/// (α11, α22, α12).
const UNEQUAL: [(f64, f64, f64); 4] = [
    (0.5, 0.9, 0.7),
    (0.99, 0.05, 0.5),
    (1.0, 0.6, 0.8),
    (0.9, 1.0, 1.0),
];

fn assert_physical(r: &Rheology, sheared: bool, what: &str) {
    let finite = |e: &Estimate| e.mean.is_finite() && e.std_error == 0.0;
    assert!(finite(&r.reduced_shear_rate), "{what}");
    assert!(
        finite(&r.temperature_ratio) && r.temperature_ratio.mean > 0.0,
        "{what}"
    );
    assert!(
        r.temperature_fractions
            .iter()
            .all(|g| finite(g) && g.mean > 0.0),
        "{what}"
    );
    assert!(
        finite(&r.compressibility) && r.compressibility.mean > 1.0 - 1e-12,
        "{what}"
    );
    assert!(finite(&r.reduced_cooling_rate), "{what}");
    assert!(finite(&r.first_normal_stress_difference), "{what}");
    if sheared {
        for e in [
            r.reduced_viscosity,
            r.reduced_temperature,
            r.reduced_pressure,
        ] {
            let e = e.expect("sheared fields");
            assert!(finite(&e) && e.mean > 0.0, "{what}: {e:?}");
        }
        assert!(
            r.shear_rate > 0.0 && r.reduced_shear_rate.mean > 0.0,
            "{what}"
        );
        assert!(r.reduced_cooling_rate.mean > 0.0, "{what}");
        assert!(r.energy_balance.is_some(), "{what}");
    }
}

/// The scale of the pair terms in ζ_i, free of their cancellation near the elastic limit:
/// Σ_j n_j χ_ij σ_ij^(d−1) (T_i/m_i + T_j/m_j)^(1/2).
fn gross_rate<const D: usize>(mix: &DiscreteMixture<D>, gamma: &[f64], i: usize) -> f64
where
    Dim<D>: Dimension,
{
    (0..2)
        .map(|j| {
            let chi = if mix.is_dilute() {
                1.0
            } else {
                mix.contact_value(i, j)
            };
            mix.number_density()
                * mix.mole_fraction(j)
                * chi
                * mix.contact_distance(i, j).powi(D as i32 - 1)
                * (gamma[i] / mix.mass(i) + gamma[j] / mix.mass(j)).sqrt()
        })
        .sum()
}

/// |got − want| ≤ `rel` max(|got|, |want|).
fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * got.abs().max(want.abs())
}

/// The equations the Grad root solves, re-evaluated from the returned fields: the partial
/// cooling rates at the returned T_i (recomputed from the mixture), and the energy balance of
/// each species, a P_i,xy = −(d/2) p_i ζ_i (per nT: a P*_i,xy = −(d/2) x_i γ_i ζ_i).
///
/// The rates agree to rounding. The balance holds to the resolution of the root, relative
/// 1e−8 (the scaled residual can be as steep as |dF/ds| ~ 3e5, leaving ~5e−10), or to the
/// rounding of the loss itself, which near the elastic limit is a small difference of the
/// pair terms: 1e−11 of the gross scale x_i T_i [`gross_rate`] (the largest mismatch in the
/// sweep is 2e−13 of it, at α = (0.9, 1, 1) with a light tracer). A jump across a singular
/// point taken for a root would miss by order one.
fn check_grad_balance<const D: usize>(
    grad: &theory::GradSolution<D>,
    mix: &DiscreteMixture<D>,
    what: &str,
) where
    Dim<D>: Dimension,
{
    let gamma = &grad.temperature_fractions;
    let zeta = theory::partial_cooling_rates::<D>(mix, gamma).unwrap();
    for i in 0..2 {
        assert!(
            close(grad.partial_cooling_rates[i], zeta[i], 1e-12),
            "{what}: zeta_{i} {} vs {}",
            grad.partial_cooling_rates[i],
            zeta[i]
        );
        let x = mix.mole_fraction(i);
        let work = grad.shear_rate * grad.partial_pressure[i].get(0, 1);
        let loss = -0.5 * D as f64 * x * gamma[i] * zeta[i];
        let gross = x * gamma[i] * gross_rate(mix, gamma, i);
        assert!(
            (work - loss).abs() <= 1e-8 * work.abs().max(loss.abs()) + 1e-11 * gross,
            "{what}: species {i}: a P_xy = {work:e}, -(d/2) p zeta = {loss:e}"
        );
    }
    assert_eq!(grad.roots, 1, "{what}: {} roots", grad.roots);
}

/// The equation the HCS root solves, ζ_1 = ζ_2, re-evaluated at the returned temperatures, and
/// the total rate Σ x_i γ_i ζ_i. ζ_1 = ζ_2 holds to the resolution of the root or to the
/// rounding of the pair terms, as for the Grad balance ([`check_grad_balance`]).
fn check_hcs_rates<const D: usize>(
    gamma: &[f64],
    cooling_rate: f64,
    mix: &DiscreteMixture<D>,
    what: &str,
) where
    Dim<D>: Dimension,
{
    let zeta = theory::partial_cooling_rates::<D>(mix, gamma).unwrap();
    let gross = gross_rate(mix, gamma, 0).max(gross_rate(mix, gamma, 1));
    let miss = (zeta[0] - zeta[1]).abs();
    assert!(
        miss <= 1e-8 * zeta[0].abs().max(zeta[1].abs()) + 1e-11 * gross,
        "{what}: zeta_i {zeta:?}"
    );
    let total: f64 = (0..2)
        .map(|i| mix.mole_fraction(i) * gamma[i] * zeta[i])
        .sum();
    assert!(
        close(cooling_rate, total, 1e-12),
        "{what}: {cooling_rate} vs {total}"
    );
}

fn sweep<const D: usize>()
where
    Dim<D>: Dimension,
{
    let mut cases = Vec::new();
    for &alpha in &ALPHAS {
        cases.push((alpha, alpha, alpha));
    }
    cases.extend_from_slice(&UNEQUAL);
    let mut solved = 0usize;
    for &(a11, a22, a12) in &cases {
        for &mr in &MASS_RATIOS {
            for &sr in &SIZE_RATIOS {
                for &x1 in &MOLE_FRACTIONS {
                    let what = format!(
                        "d {D}, alpha ({a11}, {a22}, {a12}), m1/m2 {mr}, s1/s2 {sr}, x1 {x1}"
                    );
                    let builder = DiscreteMixture::<D>::binary()
                        .mass_ratio(mr)
                        .size_ratio(sr)
                        .mole_fraction(x1)
                        .restitution_11(a11)
                        .restitution_22(a22)
                        .restitution_12(a12)
                        .packing_fraction(0.2);
                    let dilute = builder.clone().boltzmann().build().unwrap();
                    let dense = builder.build().unwrap();

                    let grad = theory::dilute_grad::<D>(&dilute)
                        .unwrap_or_else(|e| panic!("{what}: Grad failed: {e}"));
                    assert_physical(&grad.rheology(), true, &format!("Grad {what}"));
                    check_grad_balance(&grad, &dilute, &what);
                    let p = grad.pressure();
                    assert!(
                        p.is_finite() && p.get(1, 1) > 0.0 && p.get(0, 1) < 0.0,
                        "{what}"
                    );

                    let hcs = theory::cooling_state::<D>(&dense)
                        .unwrap_or_else(|e| panic!("{what}: HCS failed: {e}"));
                    assert_physical(&hcs.rheology(), false, &format!("HCS {what}"));
                    check_hcs_rates(&hcs.temperature_fractions, hcs.cooling_rate, &dense, &what);
                    assert_eq!(hcs.roots, 1, "{what}");
                    if let Some(r) = hcs.sonine_rheology() {
                        assert_physical(&r, false, &format!("HCS Sonine {what}"));
                    }

                    // At φ = 0.2 the first-Sonine viscosity stays positive over the whole
                    // sweep, so no case may be refused.
                    let ns = theory::navier_stokes_usf::<D>(&dense)
                        .unwrap_or_else(|e| panic!("{what}: NS failed: {e}"));
                    assert_physical(&ns.rheology(), true, &format!("NS {what}"));
                    check_hcs_rates(&ns.temperature_fractions, ns.cooling_rate, &dense, &what);
                    // The NS balance η a² = (d/2) n T ζ from the returned fields.
                    let d = D as f64;
                    assert!(
                        close(
                            ns.viscosity * ns.shear_rate * ns.shear_rate,
                            0.5 * d * ns.number_density * ns.cooling_rate,
                            1e-12
                        ),
                        "NS {what}"
                    );
                    solved += 1;
                }
            }
        }
    }
    assert_eq!(solved, cases.len() * 45);
}

#[test]
fn sweep_disks() {
    sweep::<2>();
}

#[test]
fn sweep_spheres() {
    sweep::<3>();
}

/// Invalid inputs give errors, not garbage: a user mixture with a NaN mass, mole fractions not
/// summing to 1 or a zero restitution coefficient.
#[test]
fn invalid_user_mixtures_are_errors() {
    struct Bad {
        mass: f64,
        x: [f64; 2],
        alpha: f64,
    }
    impl Mixture<2> for Bad {
        fn species(&self) -> usize {
            2
        }
        fn mass(&self, _: usize) -> f64 {
            self.mass
        }
        fn diameter(&self, _: usize) -> f64 {
            1.0
        }
        fn mole_fraction(&self, i: usize) -> f64 {
            self.x[i]
        }
        fn restitution(&self, _: usize, _: usize) -> f64 {
            self.alpha
        }
        fn number_density(&self) -> f64 {
            0.1
        }
        fn contact_value(&self, _: usize, _: usize) -> f64 {
            1.0
        }
        fn is_dilute(&self) -> bool {
            true
        }
    }
    let cases = [
        Bad {
            mass: f64::NAN,
            x: [0.5, 0.5],
            alpha: 0.9,
        },
        Bad {
            mass: 1.0,
            x: [0.5, 0.6],
            alpha: 0.9,
        },
        Bad {
            mass: 1.0,
            x: [0.5, 0.5],
            alpha: 0.0,
        },
    ];
    for bad in &cases {
        assert!(theory::dilute_grad::<2>(bad).is_err());
        assert!(theory::cooling_state::<2>(bad).is_err());
        assert!(theory::navier_stokes_usf::<2>(bad).is_err());
        assert!(theory::enskog_compressibility::<2>(bad, &[1.0, 1.0]).is_err());
    }
}
