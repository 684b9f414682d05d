//! Property checks for collision rules, public so users can run them on their own
//! [`EnskogCollision`] (feature `proptest`).
//!
//! [`collision_invariants`] checks one collision against the conservation laws of the smooth
//! inelastic model (momentum, normal restitution, tangential velocity, the energy loss
//! (1 − α²) m_ij g_n²/2, and exchange symmetry); [`check_rule`] runs it over random
//! approaching pairs with mass ratios from 1e-6 to 1e6, restitution in [0, 1] and one
//! infinite mass, and shrinks any failure to a minimal case.
//!
//! ```
//! use granular_rheology::prelude::*;
//! use granular_rheology::testing::check_rule;
//! check_rule::<_, 2>(&SmoothInelastic, 256).unwrap();
//! check_rule::<_, 3>(&SmoothInelastic, 256).unwrap();
//! ```

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::mixture::PairParams;

/// Relative rounding allowance of the checks, in units of machine epsilon times the
/// magnitude of the quantities involved.
const ROUNDING: f64 = 64.0 * f64::EPSILON;

/// Checks one collision of `rule` for the pair `pair` with velocities `v1`, `v2` and unit
/// vector `n` (from 1 to 2); the pair must approach, n·(v1 − v2) > 0. Returns a description of
/// the first invariant that fails.
pub fn collision_invariants<K: EnskogCollision, const D: usize>(
    rule: &K,
    pair: &PairParams,
    v1: VecD<D>,
    v2: VecD<D>,
    n: VecD<D>,
) -> Result<(), String>
where
    Dim<D>: Dimension,
{
    let gn = n.dot(v1 - v2);
    if gn <= 0.0 {
        return Err(format!("the pair does not approach: n.g = {gn}"));
    }
    let out = rule.collide::<D>(pair, v1, v2, n, gn);
    if !(out.v1.is_finite() && out.v2.is_finite()) {
        return Err(format!(
            "non-finite post-collision velocities {:?}, {:?}",
            out.v1, out.v2
        ));
    }
    if !(out.normal_impulse.is_finite() && out.energy_loss.is_finite()) {
        return Err(format!(
            "non-finite impulse {} or energy loss {}",
            out.normal_impulse, out.energy_loss
        ));
    }
    let speed_scale = v1.length() + v2.length() + gn;
    let tol_v = ROUNDING * speed_scale;

    let gn_after = n.dot(out.v1 - out.v2);
    if (gn_after + pair.alpha * gn).abs() > tol_v {
        return Err(format!(
            "normal relative velocity {gn_after} is not -alpha times {gn} (alpha = {})",
            pair.alpha
        ));
    }
    let tangential = |g: VecD<D>| g - n * n.dot(g);
    let dt = (tangential(out.v1 - out.v2) - tangential(v1 - v2)).length();
    if dt > tol_v {
        return Err(format!("tangential relative velocity changed by {dt}"));
    }
    for (name, mass, before, after) in [
        ("particle 1", pair.mass_i, v1, out.v1),
        ("particle 2", pair.mass_j, v2, out.v2),
    ] {
        if mass.is_infinite() && (after - before).length() > tol_v {
            return Err(format!("{name} has infinite mass but its velocity changed"));
        }
    }
    if pair.mass_i.is_finite() && pair.mass_j.is_finite() {
        let (m1, m2) = (pair.mass_i, pair.mass_j);
        let p_before = v1 * m1 + v2 * m2;
        let p_after = out.v1 * m1 + out.v2 * m2;
        let p_scale = m1 * v1.length() + m2 * v2.length() + out.normal_impulse;
        let dp = (p_after - p_before).length();
        if dp > ROUNDING * p_scale {
            return Err(format!("momentum changed by {dp} (scale {p_scale})"));
        }
        let kinetic =
            |a: VecD<D>, b: VecD<D>| 0.5 * (m1 * a.length_squared() + m2 * b.length_squared());
        let e_before = kinetic(v1, v2);
        let e_after = kinetic(out.v1, out.v2);
        let expected_loss = 0.5 * (1.0 - pair.alpha * pair.alpha) * pair.reduced_mass * gn * gn;
        let e_scale = e_before + e_after + expected_loss;
        if ((e_before - e_after) - expected_loss).abs() > ROUNDING * e_scale {
            return Err(format!(
                "energy lost {} differs from (1 - alpha^2) m_ij gn^2 / 2 = {expected_loss}",
                e_before - e_after
            ));
        }
        if (out.energy_loss - expected_loss).abs() > ROUNDING * e_scale {
            return Err(format!(
                "reported energy loss {} differs from {expected_loss}",
                out.energy_loss
            ));
        }
        let dv2 = (out.v2 - v2).dot(n) * m2;
        if (dv2 - out.normal_impulse).abs() > ROUNDING * p_scale {
            return Err(format!(
                "reported impulse {} differs from the momentum change {dv2} of particle 2",
                out.normal_impulse
            ));
        }
    }
    let swapped = rule.collide::<D>(&pair.swapped(), v2, v1, -n, gn);
    let asym = (swapped.v1 - out.v2).length() + (swapped.v2 - out.v1).length();
    if asym > 2.0 * tol_v {
        return Err(format!(
            "exchanging the particles changes the outcome by {asym}"
        ));
    }
    Ok(())
}

/// Masses with ratios from 1e-6 to 1e6 around 1, and occasionally one infinite mass.
pub fn arbitrary_pair() -> impl Strategy<Value = PairParams> {
    (
        -6.0f64..6.0,
        -6.0f64..6.0,
        0.0f64..=1.0,
        0.01f64..10.0,
        0u8..20,
    )
        .prop_map(|(log_m1, log_m2, alpha, sigma, wall)| {
            let m1 = 10f64.powf(log_m1 / 2.0);
            let mut m2 = 10f64.powf(log_m2 / 2.0);
            if wall == 0 {
                m2 = f64::INFINITY;
            }
            PairParams::new(m1, m2, sigma, alpha, 1.0).expect("strategy builds valid pairs")
        })
}

/// Vectors with components in [-10, 10].
pub fn arbitrary_vector<const D: usize>() -> impl Strategy<Value = VecD<D>>
where
    Dim<D>: Dimension,
{
    proptest::collection::vec(-10.0f64..10.0, D).prop_map(|c| VecD::<D>::from_fn(|k| c[k]))
}

/// Unit vectors, from normalised Gaussian-like components.
pub fn arbitrary_unit<const D: usize>() -> impl Strategy<Value = VecD<D>>
where
    Dim<D>: Dimension,
{
    arbitrary_vector::<D>()
        .prop_filter("non-degenerate direction", |v| v.length_squared() > 1e-6)
        .prop_map(|v| v / v.length())
}

/// Runs [`collision_invariants`] on `cases` random approaching pairs; on failure returns the
/// shrunk counterexample and the violated invariant.
pub fn check_rule<K: EnskogCollision, const D: usize>(rule: &K, cases: u32) -> Result<(), String>
where
    Dim<D>: Dimension,
{
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        arbitrary_pair(),
        arbitrary_vector::<D>(),
        arbitrary_vector::<D>(),
        arbitrary_unit::<D>(),
    )
        .prop_filter("approaching pairs", |(_, v1, v2, n)| {
            n.dot(*v1 - *v2) > 1e-9
        });
    runner
        .run(&strategy, |(pair, v1, v2, n)| {
            collision_invariants::<K, D>(rule, &pair, v1, v2, n).map_err(TestCaseError::fail)
        })
        .map_err(|e| e.to_string())
}
