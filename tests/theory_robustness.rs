//! Robustness sweeps of the theory routes: α from 0.05 to 0.99, mass ratios 1e-2 to 1e2,
//! size ratios 1/4 to 4, x1 ∈ {1e-4, 1/2, 1 − 1e-4} and unequal α_ij, in 2D and 3D. Every call
//! must give a finite, physical result or a clear error; the dilute Grad solution must always
//! exist (the theory notes' scan of 1470 parameter sets found exactly one root every time).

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
        let balance = r.energy_balance.expect("energy balance").mean;
        assert!(
            (balance - 1.0).abs() < 1e-9,
            "{what}: energy balance {balance}"
        );
    }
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
    let (mut solved, mut refused) = (0usize, 0usize);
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
                    let p = grad.pressure();
                    assert!(
                        p.is_finite() && p.get(1, 1) > 0.0 && p.get(0, 1) < 0.0,
                        "{what}"
                    );

                    let hcs = theory::cooling_state::<D>(&dense)
                        .unwrap_or_else(|e| panic!("{what}: HCS failed: {e}"));
                    assert_physical(&hcs.rheology(), false, &format!("HCS {what}"));
                    if let Some(r) = hcs.sonine_rheology() {
                        assert_physical(&r, false, &format!("HCS Sonine {what}"));
                    }

                    match theory::navier_stokes_usf::<D>(&dense) {
                        Ok(ns) => {
                            assert_physical(&ns.rheology(), true, &format!("NS {what}"));
                            solved += 1;
                        }
                        // A clear refusal: the first-Sonine viscosity is not positive.
                        Err(Error::NoConvergence { .. }) => refused += 1,
                        Err(e) => panic!("{what}: unexpected NS error {e}"),
                    }
                }
            }
        }
    }
    assert!(solved > 0);
    assert_eq!(solved + refused, cases.len() * 45);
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
