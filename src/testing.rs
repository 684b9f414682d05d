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
//! strategies are public for users' own proptests. A rule with spins
//! ([`EnskogCollision::SPIN`]) is checked there on pairs that do not spin, whose rotation can
//! only take energy; [`check_rough_rule`] checks the rough rule with spins, the angular
//! momentum and the closed-form loss included.
//!
//! ```
//! use granular_rheology::prelude::*;
//! use granular_rheology::collision::Viscoelastic;
//! use granular_rheology::testing::check_rule;
//! check_rule::<_, 2>(&SmoothInelastic, 256).unwrap();
//! check_rule::<_, 3>(&Viscoelastic::new(0.2)?, 256).unwrap();
//! let mix = DiscreteMixture::<3>::binary().build()?;
//! let rough = granular_rheology::collision::RoughInelastic::new(&mix).beta(0.5)?;
//! check_rule::<_, 3>(&rough, 256).unwrap();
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
    outcome_invariants(pair, (v1, v2), n, gn, e, &out, K::SPIN)?;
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
    spins: bool,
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
        // A rule with spins starts these pairs without spin: what translation loses beyond
        // the dissipation went into rotation ([`rough_invariants`] checks that account).
        let mismatch = if spins {
            out.energy_loss - lost
        } else {
            (out.energy_loss - lost).abs()
        };
        if mismatch > ROUNDING * e_scale {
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
    outcome_invariants(pair, (v1, v2), n, gn, 1.0, &out, K::SPIN)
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

/// Spins with components in [-10, 10] (disks use only z; the rule ignores the rest).
pub fn arbitrary_spin() -> impl Strategy<Value = crate::collision::Spin> {
    (-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0)
        .prop_map(|(x, y, z)| crate::collision::Spin::new(x, y, z))
}

/// Rough rules for a binary mixture of size ratio 10^u, u in [−1, 1]: one tangential
/// restitution per pair, drawn in [−1, 1] with the smooth (−1) and perfectly rough (+1)
/// ends now and then, and reduced moments of inertia in (0, 2/3]. The pair of a collision
/// is `(0, 1)` with the masses of [`arbitrary_pair`]: the rule takes masses from the pair.
pub fn rough_rule<const D: usize>() -> impl Strategy<Value = crate::collision::RoughInelastic>
where
    Dim<D>: Dimension,
{
    let beta = prop_oneof![
        1 => Just(-1.0),
        1 => Just(1.0),
        6 => -1.0f64..=1.0,
    ];
    (
        -1.0f64..=1.0,
        [beta.clone(), beta.clone(), beta],
        [0.01f64..=2.0 / 3.0, 0.01f64..=2.0 / 3.0],
    )
        .prop_map(|(log_size, [b11, b22, b12], [q1, q2])| {
            let mix = crate::mixture::DiscreteMixture::<D>::binary()
                .size_ratio(10f64.powf(log_size))
                .packing_fraction(0.01)
                .build()
                .expect("strategy builds valid mixtures");
            crate::collision::RoughInelastic::new(&mix)
                .beta_pair(0, 0, b11)
                .and_then(|r| r.beta_pair(1, 1, b22))
                .and_then(|r| r.beta_pair(0, 1, b12))
                .and_then(|r| r.species_inertia(0, q1))
                .and_then(|r| r.species_inertia(1, q2))
                .expect("strategy builds valid rules")
        })
}

/// The vector in three dimensions (z = 0 for disks).
fn lift<const D: usize>(v: VecD<D>) -> glam::DVec3
where
    Dim<D>: Dimension,
{
    glam::DVec3::new(v[0], v[1], if D == 3 { v[2] } else { 0.0 })
}

/// Checks one collision of the rough rule `rule` for the pair `pair` (species `pair.i`,
/// `pair.j` of the rule, finite masses), velocities `v1`, `v2`, spins `spins` and unit
/// vector `n` from 1 to 2, approaching: momentum and the angular momentum about the contact
/// point conserved; the contact point's normal slip reversed and scaled by α_ij and its
/// tangential slip by β_ij; the translational plus rotational energy lost equal to the
/// reported loss and to the closed form (1 − α²) m_ij g_n²/2 + (1 − β²) M_t |g_t|²/2, never
/// negative; the same collision with the particles exchanged; and the energy-conserving
/// counterpart losing nothing. Disks spin about ẑ: only the z components are compared.
pub fn rough_invariants<const D: usize>(
    rule: &crate::collision::RoughInelastic,
    pair: &PairParams,
    (v1, v2): (VecD<D>, VecD<D>),
    spins: [crate::collision::Spin; 2],
    n: VecD<D>,
) -> Result<(), String>
where
    Dim<D>: Dimension,
{
    use crate::collision::Spin;
    let gn = n.dot(v1 - v2);
    if gn <= 0.0 {
        return Err(format!("the pair does not approach: n.g = {gn}"));
    }
    let spins = if D == 2 {
        [Spin::Z * spins[0].z, Spin::Z * spins[1].z]
    } else {
        spins
    };
    let (i, j) = (pair.i, pair.j);
    let (mi, mj) = (pair.mass_i, pair.mass_j);
    let (ri, rj) = (0.5 * rule.diameter(i), 0.5 * rule.diameter(j));
    let (ii, ij) = (
        rule.reduced_inertia(i) * mi * ri * ri,
        rule.reduced_inertia(j) * mj * rj * rj,
    );
    let n3 = lift::<D>(n);
    let slip = |a: VecD<D>, b: VecD<D>, w: [Spin; 2]| {
        lift::<D>(a - b) + ri * w[0].cross(n3) + rj * w[1].cross(n3)
    };
    let energy = |a: VecD<D>, b: VecD<D>, w: [Spin; 2]| {
        0.5 * (mi * a.length_squared() + mj * b.length_squared())
            + 0.5 * (ii * w[0].length_squared() + ij * w[1].length_squared())
    };
    let angular = |a: VecD<D>, b: VecD<D>, w: [Spin; 2]| {
        (-ri * n3).cross(lift::<D>(a)) * mi
            + (rj * n3).cross(lift::<D>(b)) * mj
            + w[0] * ii
            + w[1] * ij
    };
    let (alpha, beta) = (pair.alpha, rule.tangential_restitution(i, j));
    let before = slip(v1, v2, spins);
    let normal_before = before.dot(n3);
    let tangential_before = before - normal_before * n3;
    let out = rule.collide_with_spin::<D>(pair, v1, v2, spins, n, gn, VecD::<D>::ZERO);
    let (w1, w2) = (out.outcome.v1, out.outcome.v2);
    let after = slip(w1, w2, out.spins);
    let speed = v1.length() + v2.length() + ri * spins[0].length() + rj * spins[1].length();
    let tol = ROUNDING * 4.0 * speed;
    if !(w1.is_finite() && w2.is_finite() && out.spins[0].is_finite() && out.spins[1].is_finite()) {
        return Err("non-finite outcome".into());
    }
    let momentum = (v1 * mi + v2 * mj - (w1 * mi + w2 * mj)).length();
    if momentum > tol * (mi + mj) {
        return Err(format!("momentum changes by {momentum}"));
    }
    let l_scale = (mi * ri + mj * rj) * speed;
    let dl = (angular(v1, v2, spins) - angular(w1, w2, out.spins)).length();
    if dl > ROUNDING * 8.0 * l_scale {
        return Err(format!(
            "angular momentum about the contact point changes by {dl}"
        ));
    }
    if (after.dot(n3) + alpha * normal_before).abs() > tol {
        return Err(format!(
            "normal slip {} after, expected -alpha * {normal_before}",
            after.dot(n3)
        ));
    }
    let tangential_after = after - after.dot(n3) * n3;
    if (tangential_after + beta * tangential_before).length() > tol {
        return Err(format!(
            "tangential slip {tangential_after} after, expected -beta * {tangential_before}"
        ));
    }
    let reduced = mi * mj / (mi + mj);
    let tangential_mass = 1.0
        / ((1.0 + 1.0 / rule.reduced_inertia(i)) / mi + (1.0 + 1.0 / rule.reduced_inertia(j)) / mj);
    let closed = 0.5 * reduced * (1.0 - alpha * alpha) * normal_before * normal_before
        + 0.5 * tangential_mass * (1.0 - beta * beta) * tangential_before.length_squared();
    let e_scale = energy(v1, v2, spins) + reduced * gn * gn;
    let lost = energy(v1, v2, spins) - energy(w1, w2, out.spins);
    let e_tol = ROUNDING * 8.0 * e_scale;
    if out.outcome.energy_loss < -e_tol {
        return Err(format!("negative energy loss {}", out.outcome.energy_loss));
    }
    if (out.outcome.energy_loss - closed).abs() > e_tol {
        return Err(format!(
            "reported loss {} against the closed form {closed}",
            out.outcome.energy_loss
        ));
    }
    if (lost - closed).abs() > e_tol {
        return Err(format!(
            "the velocities and spins lost {lost}, the closed form is {closed}"
        ));
    }
    let swapped = rule.collide_with_spin::<D>(
        &pair.swapped(),
        v2,
        v1,
        [spins[1], spins[0]],
        -n,
        gn,
        VecD::<D>::ZERO,
    );
    let asym = (swapped.outcome.v1 - w2).length()
        + (swapped.outcome.v2 - w1).length()
        + ri * (swapped.spins[1] - out.spins[0]).length()
        + rj * (swapped.spins[0] - out.spins[1]).length();
    if asym > 4.0 * tol {
        return Err(format!(
            "exchanging the particles changes the outcome by {asym}"
        ));
    }
    let elastic = rule.collide_elastic_with_spin::<D>(pair, v1, v2, spins, n, gn, VecD::<D>::ZERO);
    let elastic_lost =
        energy(v1, v2, spins) - energy(elastic.outcome.v1, elastic.outcome.v2, elastic.spins);
    if elastic_lost.abs() > e_tol || elastic.outcome.energy_loss.abs() > e_tol {
        return Err(format!(
            "the energy-conserving counterpart loses {elastic_lost} (reports {})",
            elastic.outcome.energy_loss
        ));
    }
    Ok(())
}

/// Runs [`rough_invariants`] on `cases` draws of [`rough_rule`], an approaching pair of
/// species 0 and 1 with finite masses, and [`arbitrary_spin`]s; returns the shrunk
/// counterexample on failure.
pub fn check_rough_rule<const D: usize>(cases: u32) -> Result<(), String>
where
    Dim<D>: Dimension,
{
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let case = (
        rough_rule::<D>(),
        approaching_pair::<D>().prop_filter("finite masses", |(p, ..)| p.mass_j.is_finite()),
        arbitrary_spin(),
        arbitrary_spin(),
        0u8..3,
    );
    runner
        .run(&case, |(rule, (pair, v1, v2, n), w1, w2, species)| {
            // Like pairs now and then, so β_11 and β_22 are exercised too.
            let (i, j) = [(0, 1), (0, 0), (1, 1)][species as usize];
            let pair = PairParams { i, j, ..pair };
            rough_invariants::<D>(&rule, &pair, (v1, v2), [w1, w2], n).map_err(TestCaseError::fail)
        })
        .map_err(|e| e.to_string())
}
