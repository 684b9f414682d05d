//! Property checks for collision rules, public so users can run them on their own
//! [`EnskogCollision`] (feature `proptest`).
//!
//! [`collision_invariants`] checks one collision of any rule against what every rule must
//! satisfy: finite results, momentum conserved, the normal relative velocity reversed and
//! scaled by the rule's own [`EnskogCollision::restitution`], no energy gained, the reported
//! energy loss and impulse equal to what the velocities did, and the same outcome with the
//! particles exchanged. [`check_rule`] runs it, and the same checks on the rule's
//! [`EnskogCollision::collide_elastic`] (which must conserve energy), over
//! [`approaching_pair`]: mass ratios from 1e-6 to 1e6, restitution in [0, 1], one infinite mass
//! now and then, and speeds from 1e-3 to 10; it shrinks any failure to a minimal case. The
//! strategies are public for users' own proptests.
//!
//! ```
//! use granular_rheology::prelude::*;
//! use granular_rheology::collision::Viscoelastic;
//! use granular_rheology::testing::check_rule;
//! check_rule::<_, 2>(&SmoothInelastic, 256).unwrap();
//! check_rule::<_, 3>(&Viscoelastic::new(0.2)?, 256).unwrap();
//! # Ok::<(), granular_rheology::Error>(())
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
    let e = rule.restitution(pair, gn);
    if !(0.0..=1.0).contains(&e) {
        return Err(format!("restitution {e} outside [0, 1] at gn = {gn}"));
    }
    let out = rule.collide::<D>(pair, v1, v2, n, gn);
    outcome_invariants(pair, (v1, v2), n, gn, e, &out)?;
    let swapped = rule.collide::<D>(&pair.swapped(), v2, v1, -n, gn);
    let tol_v = ROUNDING * (v1.length() + v2.length() + gn);
    let asym = (swapped.v1 - out.v2).length() + (swapped.v2 - out.v1).length();
    if asym > 2.0 * tol_v {
        return Err(format!(
            "exchanging the particles changes the outcome by {asym}"
        ));
    }
    Ok(())
}

/// The checks of [`collision_invariants`] on a computed outcome `out` of the approaching pair
/// `(v1, v2)` with restitution `e`.
fn outcome_invariants<const D: usize>(
    pair: &PairParams,
    (v1, v2): (VecD<D>, VecD<D>),
    n: VecD<D>,
    gn: f64,
    e: f64,
    out: &crate::collision::CollisionOutcome<D>,
) -> Result<(), String>
where
    Dim<D>: Dimension,
{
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
    let tol_v = ROUNDING * (v1.length() + v2.length() + gn);
    let gn_after = n.dot(out.v1 - out.v2);
    if (gn_after + e * gn).abs() > tol_v {
        return Err(format!(
            "normal relative velocity {gn_after} is not -e times {gn} (the rule's restitution e = {e})"
        ));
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
        let p_scale = m1 * v1.length() + m2 * v2.length() + out.normal_impulse.abs();
        let dp = (out.v1 * m1 + out.v2 * m2 - (v1 * m1 + v2 * m2)).length();
        if dp > ROUNDING * p_scale {
            return Err(format!("momentum changed by {dp} (scale {p_scale})"));
        }
        let kinetic =
            |a: VecD<D>, b: VecD<D>| 0.5 * (m1 * a.length_squared() + m2 * b.length_squared());
        let (e_before, e_after) = (kinetic(v1, v2), kinetic(out.v1, out.v2));
        let e_scale = e_before + e_after;
        let lost = e_before - e_after;
        if lost < -ROUNDING * e_scale {
            return Err(format!("the collision gained energy {}", -lost));
        }
        if (out.energy_loss - lost).abs() > ROUNDING * e_scale {
            return Err(format!(
                "reported energy loss {} differs from the kinetic energy lost, {lost}",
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
    Ok(())
}

/// Checks the rule's energy-conserving counterpart [`EnskogCollision::collide_elastic`] on
/// one approaching pair: the invariants of [`collision_invariants`] with e = 1, no energy
/// lost.
pub fn elastic_invariants<K: EnskogCollision, const D: usize>(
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
    let out = rule.collide_elastic::<D>(pair, v1, v2, n, gn);
    outcome_invariants(pair, (v1, v2), n, gn, 1.0, &out)
        .map_err(|e| format!("collide_elastic: {e}"))?;
    let scale = pair.reduced_mass * gn * gn;
    if out.energy_loss.abs() > ROUNDING * scale {
        return Err(format!(
            "collide_elastic reports an energy loss {}",
            out.energy_loss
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

/// Pairs that approach at contact: pair parameters from [`arbitrary_pair`], velocities from
/// [`arbitrary_vector`] and a unit vector n with n·(v1 − v2) > 0 (n is flipped when the draw
/// recedes, and a normal approach of 1 added when it grazes), so no case is rejected. The
/// velocities are scaled by 10^u, u in [−3, 0], so that speed-dependent rules see slow
/// impacts as well as fast ones.
pub fn approaching_pair<const D: usize>()
-> impl Strategy<Value = (PairParams, VecD<D>, VecD<D>, VecD<D>)>
where
    Dim<D>: Dimension,
{
    (
        arbitrary_pair(),
        arbitrary_vector::<D>(),
        arbitrary_vector::<D>(),
        arbitrary_unit::<D>(),
        -3.0f64..=0.0,
    )
        .prop_map(|(pair, v1, v2, n, log_scale)| {
            let scale = 10f64.powf(log_scale);
            let (mut v1, v2) = (v1 * scale, v2 * scale);
            let mut n = n;
            let gn = n.dot(v1 - v2);
            if gn < 0.0 {
                n = -n;
            }
            if n.dot(v1 - v2) <= 1e-9 * (v1.length() + v2.length()).max(1e-300) {
                v1 += n * scale;
            }
            (pair, v1, v2, n)
        })
}

/// Runs [`collision_invariants`] and [`elastic_invariants`] on `cases` pairs of
/// [`approaching_pair`]; on failure returns the shrunk counterexample and the violated
/// invariant.
pub fn check_rule<K: EnskogCollision, const D: usize>(rule: &K, cases: u32) -> Result<(), String>
where
    Dim<D>: Dimension,
{
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&approaching_pair::<D>(), |(pair, v1, v2, n)| {
            collision_invariants::<K, D>(rule, &pair, v1, v2, n)
                .and_then(|()| elastic_invariants::<K, D>(rule, &pair, v1, v2, n))
                .map_err(TestCaseError::fail)
        })
        .map_err(|e| e.to_string())
}
