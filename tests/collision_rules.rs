//! Property tests of the collision rules, written once and run for disks and spheres:
//! momentum conservation, normal restitution against the rule's own, the energy loss
//! (1 − e²) m_ij (n·g)²/2, exchange symmetry, over mass ratios 1e-6 to 1e6 and an infinite
//! mass; and checks that the published checks catch wrong rules.

use granular_rheology::prelude::*;
use granular_rheology::testing::{
    approaching_pair, arbitrary_pair, arbitrary_unit, arbitrary_vector, check_rule,
    collision_invariants, elastic_invariants,
};
use granular_rheology::{PairParams, Vector};
use proptest::prelude::*;

fn invariants_hold<const D: usize>()
where
    Dim<D>: Dimension,
{
    check_rule::<_, D>(&SmoothInelastic, 4096).unwrap();
}

#[test]
fn smooth_inelastic_rule_satisfies_invariants_in_2d() {
    invariants_hold::<2>();
}

#[test]
fn smooth_inelastic_rule_satisfies_invariants_in_3d() {
    invariants_hold::<3>();
}

fn elastic_rule_conserves_energy<const D: usize>(
    v1: VecD<D>,
    v2: VecD<D>,
    n: VecD<D>,
    m1: f64,
    m2: f64,
) where
    Dim<D>: Dimension,
{
    let gn = n.dot(v1 - v2);
    if gn <= 0.0 {
        return;
    }
    let pair = PairParams::new(m1, m2, 1.0, 1.0, 1.0).unwrap();
    let out = SmoothInelastic.collide::<D>(&pair, v1, v2, n, gn);
    let e = |a: VecD<D>, b: VecD<D>| m1 * a.length_squared() + m2 * b.length_squared();
    let before = e(v1, v2);
    assert!((e(out.v1, out.v2) - before).abs() <= 1e-12 * before.max(1e-300));
    assert_eq!(out.energy_loss, 0.0);
}

proptest! {
    #[test]
    fn elastic_collisions_conserve_energy_2d(
        v1 in arbitrary_vector::<2>(), v2 in arbitrary_vector::<2>(), n in arbitrary_unit::<2>(),
        m1 in 0.01f64..100.0, m2 in 0.01f64..100.0,
    ) {
        elastic_rule_conserves_energy::<2>(v1, v2, n, m1, m2);
    }

    #[test]
    fn elastic_collisions_conserve_energy_3d(
        v1 in arbitrary_vector::<3>(), v2 in arbitrary_vector::<3>(), n in arbitrary_unit::<3>(),
        m1 in 0.01f64..100.0, m2 in 0.01f64..100.0,
    ) {
        elastic_rule_conserves_energy::<3>(v1, v2, n, m1, m2);
    }
}

/// The checks must be able to fail: a rule that forgets the restitution factor is caught.
#[derive(Debug)]
struct AlwaysElastic;

impl EnskogCollision for AlwaysElastic {
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> granular_rheology::CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        let elastic = PairParams {
            alpha: 1.0,
            ..*pair
        };
        SmoothInelastic.collide::<D>(&elastic, v1, v2, n, gn)
    }
    fn restitution(&self, pair: &PairParams, _gn: f64) -> f64 {
        pair.alpha
    }
    fn is_elastic(&self, pair: &PairParams) -> bool {
        pair.alpha == 1.0
    }
}

#[test]
fn a_wrong_rule_is_rejected() {
    let err = check_rule::<_, 3>(&AlwaysElastic, 256).unwrap_err();
    assert!(err.contains("alpha") || err.contains("energy"), "{err}");
    let pair = PairParams::new(1.0, 2.0, 1.0, 0.5, 1.0).unwrap();
    let v1 = VecD::<2>::new(1.0, 0.0);
    let v2 = VecD::<2>::new(-1.0, 0.3);
    assert!(collision_invariants::<_, 2>(&AlwaysElastic, &pair, v1, v2, VecD::<2>::X).is_err());
    assert!(collision_invariants::<_, 2>(&SmoothInelastic, &pair, v1, v2, VecD::<2>::X).is_ok());
}

#[test]
fn strategies_cover_extreme_mass_ratios() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut lo, mut hi, mut walls) = (f64::INFINITY, 0.0f64, 0);
    for _ in 0..2000 {
        let p = arbitrary_pair().new_tree(&mut runner).unwrap().current();
        if p.mass_j.is_infinite() {
            walls += 1;
            continue;
        }
        let r = p.mass_i / p.mass_j;
        lo = lo.min(r);
        hi = hi.max(r);
    }
    assert!(lo < 1e-5 && hi > 1e5 && walls > 0, "{lo} {hi} {walls}");
}

#[test]
fn a_velocity_dependent_rule_passes_the_published_checks() {
    let rule = Viscoelastic::new(0.3)
        .unwrap()
        .with_pair(0, 1, 0.1)
        .unwrap();
    check_rule::<_, 2>(&rule, 2048).unwrap();
    check_rule::<_, 3>(&rule, 2048).unwrap();
    check_rule::<_, 3>(&Elastic(rule), 512).unwrap();
}

#[test]
fn the_approaching_pair_strategy_never_rejects() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let mut slow = 0;
    for _ in 0..5000 {
        let (_, v1, v2, n) = approaching_pair::<3>()
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let gn = n.dot(v1 - v2);
        assert!(gn > 0.0, "n.g = {gn}");
        slow += usize::from(gn < 0.1);
    }
    // Speed-dependent rules must also meet slow impacts.
    assert!(slow > 100, "{slow} slow impacts of 5000");
}

/// Reports e = α but applies e = α only to half the impulse: the energy it reports and the
/// restitution it claims disagree with what the velocities did.
#[derive(Debug)]
struct HalfImpulse;

impl EnskogCollision for HalfImpulse {
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> granular_rheology::CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        let full = SmoothInelastic.collide::<D>(pair, v1, v2, n, gn);
        granular_rheology::CollisionOutcome {
            v1: (full.v1 + v1) * 0.5,
            v2: (full.v2 + v2) * 0.5,
            ..full
        }
    }
    fn restitution(&self, pair: &PairParams, _gn: f64) -> f64 {
        pair.alpha
    }
    fn is_elastic(&self, pair: &PairParams) -> bool {
        pair.alpha == 1.0
    }
}

/// Doubles the normal relative velocity: momentum is kept, energy is created.
#[derive(Debug)]
struct Superelastic;

impl EnskogCollision for Superelastic {
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> granular_rheology::CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        granular_rheology::collision::normal_collision(pair, 2.0, v1, v2, n, gn)
    }
    fn restitution(&self, _pair: &PairParams, _gn: f64) -> f64 {
        2.0
    }
    fn is_elastic(&self, _pair: &PairParams) -> bool {
        false
    }
    // Its "elastic" counterpart is the superelastic collision too.
    fn collide_elastic<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> granular_rheology::CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        self.collide(pair, v1, v2, n, gn)
    }
}

#[test]
fn rules_that_misreport_or_create_energy_are_rejected() {
    let err = check_rule::<_, 2>(&HalfImpulse, 256).unwrap_err();
    assert!(err.contains("restitution"), "{err}");
    let err = check_rule::<_, 3>(&Superelastic, 256).unwrap_err();
    assert!(
        err.contains("restitution") || err.contains("energy"),
        "{err}"
    );
    let pair = PairParams::new(1.0, 3.0, 1.0, 0.5, 1.0).unwrap();
    let (v1, v2) = (
        VecD::<3>::new(1.0, 0.2, 0.0),
        VecD::<3>::new(-1.0, 0.0, 0.4),
    );
    let err = elastic_invariants::<_, 3>(&Superelastic, &pair, v1, v2, VecD::<3>::X).unwrap_err();
    assert!(err.contains("collide_elastic"), "{err}");
    // The viscoelastic rule at this impact: e = 1 − 0.2 · 2^(1/5).
    let rule = Viscoelastic::new(0.2).unwrap();
    let e = rule.restitution(&pair, 2.0);
    assert!((e - (1.0 - 0.2 * 2f64.powf(0.2))).abs() < 1e-15);
    let out = rule.collide::<3>(&pair, v1, v2, VecD::<3>::X, 2.0);
    assert!((out.energy_loss - 0.5 * pair.reduced_mass * (1.0 - e * e) * 4.0).abs() < 1e-14);
}

/// The rough rule keeps momentum and the angular momentum about the contact point, scales
/// the contact point's normal and tangential slip by −α and −β, and loses exactly the closed
/// form, over the public strategies, for disks and spheres.
#[test]
fn rough_rule_keeps_its_invariants() {
    granular_rheology::testing::check_rough_rule::<2>(2000).unwrap();
    granular_rheology::testing::check_rough_rule::<3>(2000).unwrap();
}

/// β = −1 is the smooth rule, bit for bit, whatever the spins.
#[test]
fn smooth_rough_rule_is_the_smooth_rule() {
    use granular_rheology::collision::RoughInelastic;
    use granular_rheology::testing::{approaching_pair, arbitrary_spin};
    use proptest::test_runner::{Config, TestRunner};
    let mix = granular_rheology::DiscreteMixture::<3>::binary()
        .size_ratio(2.0)
        .build()
        .unwrap();
    let rough = RoughInelastic::new(&mix);
    let mut runner = TestRunner::new(Config::with_cases(500));
    runner
        .run(
            &(approaching_pair::<3>(), arbitrary_spin(), arbitrary_spin()),
            |((pair, v1, v2, n), w1, w2)| {
                let gn = n.dot(v1 - v2);
                let smooth = SmoothInelastic.collide::<3>(&pair, v1, v2, n, gn);
                let out =
                    rough.collide_with_spin::<3>(&pair, v1, v2, [w1, w2], n, gn, glam::DVec3::ZERO);
                assert_eq!(out.outcome, smooth);
                assert_eq!(out.spins, [w1, w2]);
                Ok(())
            },
        )
        .unwrap();
}

/// Rough rules built for one mixture refuse a solver of another.
#[test]
fn rough_rule_of_another_mixture_is_refused() {
    use granular_rheology::collision::RoughInelastic;
    let mix = granular_rheology::DiscreteMixture::<2>::binary()
        .mass_ratio(2.0)
        .build()
        .unwrap();
    let other = granular_rheology::DiscreteMixture::<2>::binary()
        .mass_ratio(3.0)
        .build()
        .unwrap();
    let rule = RoughInelastic::new(&other).beta(0.5).unwrap();
    let err = Esmc::builder(&mix).rule(rule.clone()).build().unwrap_err();
    assert!(err.to_string().contains("RoughInelastic"), "{err}");
    let err = Edmd::builder(&mix).rule(rule).build().unwrap_err();
    assert!(
        err.to_string().contains("build it from the mixture"),
        "{err}"
    );
}
