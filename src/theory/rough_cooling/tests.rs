//! Tests of the rough cooling state, each against an independent number.
use super::*;
use crate::collision::Spin;
use crate::dim::{VecD, Vector};
use crate::mixture::DiscreteMixture;
use core::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

fn one_species<const D: usize>(alpha: f64, dense: bool) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    let b = DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(alpha);
    if dense {
        b.packing_fraction(0.25).build().unwrap()
    } else {
        b.number_density(1.0).boltzmann().build().unwrap()
    }
}

/// The positive root of p r² − u r − c = 0 (p, c > 0), (u + √(u² + 4pc))/(2p), in the
/// form 2c/(√(u² + 4pc) − u) where u < 0 would cancel.
fn positive_root(p: f64, u: f64, c: f64) -> f64 {
    let root = (u * u + 4.0 * p * c).sqrt();
    if u >= 0.0 {
        (u + root) / (2.0 * p)
    } else {
        2.0 * c / (root - u)
    }
}

/// Huthmann & Zippelius's one-species spheres: η = q(1+β)/(2(1+q)),
/// A = (1−α²)/4 + η(1−η), B = η²/q, C = (η/q)(1−η/q); dT/dt = (4ν/3)(−AT + BR),
/// dR/dt = (4ν/3)(BT − CR), ν = 4√π nχσ²√(T/m). Returns R/T and ζ*/χ, the latter from
/// the rotational equation, (16√π/3)(C − B/r), which does not cancel as β → −1.
fn spheres_closed_form(alpha: f64, beta: f64, q: f64) -> (f64, f64) {
    let eta = q * (1.0 + beta) / (2.0 * (1.0 + q));
    let a = 0.25 * (1.0 - alpha * alpha) + eta * (1.0 - eta);
    let b = eta * eta / q;
    let c = eta / q * (1.0 - eta / q);
    let r = positive_root(b, a - c, b);
    (r, 16.0 * PI.sqrt() / 3.0 * (c - b / r))
}

/// One species of disks (d = 2, one rotational degree of freedom), from the production
/// rates of the module documentation with m = σ = 1, G = 2T, W = 2R/q, a = b = 1/2,
/// m_ij = 1/2, M_t = q/(2(1+q)) and η = M_t(1+β) = q(1+β)/(2(1+q)):
///
/// ⟨ΔE_tr⟩ = ½[−(1+α)·2T − η·2T] + ½[(1+α)²T + η²(2T + 2R/q)]
///         = −[(1−α²)/2 + η(1−η)] T + (η²/q) R,
/// ⟨ΔE_rot⟩ = −½ η (2R/q) + η²(2T + 2R/q)/(2q) = (η²/q) T − (η/q)(1 − η/q) R,
///
/// and with dT/dt = (2/d) ν ⟨ΔE_tr⟩, dR/dt = (2/1) ν ⟨ΔE_rot⟩, ν = 2√π nχσ√(T/m):
/// dT/dt = ν(−A₂T + BR), dR/dt = 2ν(BT − CR), A₂ = (1−α²)/2 + η(1−η), B, C as for
/// spheres. Equal decay rates, −A₂ + Br = 2B/r − 2C, give Br² − (A₂ − 2C)r − 2B = 0,
/// r = [(A₂ − 2C) + √((A₂ − 2C)² + 8B²)]/(2B), and ζ* = 2√π χ (A₂ − Br) = 2√π χ·2(C − B/r).
/// At α = β = 1, η = q/(1+q) and A₂ = B = C = q/(1+q)², so r = (−1 + 3)/2 = 1.
fn disks_closed_form(alpha: f64, beta: f64, q: f64) -> (f64, f64) {
    let eta = q * (1.0 + beta) / (2.0 * (1.0 + q));
    let a2 = 0.5 * (1.0 - alpha * alpha) + eta * (1.0 - eta);
    let b = eta * eta / q;
    let c = eta / q * (1.0 - eta / q);
    let r = positive_root(b, a2 - 2.0 * c, 2.0 * b);
    (r, 2.0 * PI.sqrt() * 2.0 * (c - b / r))
}

fn check_one_species<const D: usize>(closed: fn(f64, f64, f64) -> (f64, f64), qs: &[f64])
where
    Dim<D>: Dimension,
{
    for dense in [false, true] {
        for alpha in [0.3, 0.7, 0.9, 1.0] {
            for beta in [-0.9, -0.5, 0.0, 0.5, 1.0] {
                for &q in qs {
                    if alpha == 1.0 && beta == 1.0 {
                        continue;
                    }
                    let mix = one_species::<D>(alpha, dense);
                    let chi = if dense { mix.contact_value(0, 0) } else { 1.0 };
                    let rule = RoughInelastic::new(&mix).beta(beta).unwrap();
                    let rule = rule.inertia(q).unwrap();
                    let hcs = rough_cooling_state::<D>(&mix, &rule).unwrap();
                    let (r, zeta) = closed(alpha, beta, q);
                    let case = format!("d = {D}, α = {alpha}, β = {beta}, q = {q}");
                    assert!(
                        close(hcs.rotational_temperature_ratios[0], r, 1e-12),
                        "{case}"
                    );
                    assert!(close(hcs.rotational_temperature, r, 1e-12), "{case}");
                    assert!(
                        close(hcs.reduced_cooling_rate(), chi * zeta, 1e-12),
                        "{case}: {} vs {}",
                        hcs.reduced_cooling_rate(),
                        chi * zeta
                    );
                    assert_eq!(hcs.temperature_fractions, vec![1.0]);
                }
            }
        }
    }
    // Elastic and perfectly rough: equipartition and no cooling.
    for &q in qs {
        let mix = one_species::<D>(1.0, true);
        let rule = RoughInelastic::new(&mix)
            .beta(1.0)
            .unwrap()
            .inertia(q)
            .unwrap();
        let hcs = rough_cooling_state::<D>(&mix, &rule).unwrap();
        assert!((hcs.rotational_temperature_ratios[0] - 1.0).abs() < 1e-13);
        assert!(hcs.reduced_cooling_rate().abs() < 1e-13);
        assert!(close(closed(1.0, 1.0, q).0, 1.0, 1e-14));
    }
}

#[test]
fn one_species_spheres_match_the_closed_form() {
    check_one_species::<3>(spheres_closed_form, &[0.1, 0.4, 2.0 / 3.0]);
    // A number to quote: α = 0.9, β = 0.5, q = 2/5.
    let (r, zeta) = spheres_closed_form(0.9, 0.5, 0.4);
    assert!((r - 0.867_077_381_262_197).abs() < 1e-14);
    assert!((zeta - 1.099_681_440_929_503).abs() < 1e-13);
}

#[test]
fn one_species_disks_match_the_closed_form() {
    check_one_species::<2>(disks_closed_form, &[0.1, 0.5, 2.0 / 3.0]);
    let (r, zeta) = disks_closed_form(0.9, 0.5, 0.5);
    assert!((r - 0.790_391_520_093_981).abs() < 1e-14);
    assert!((zeta - 0.651_203_302_383_206).abs() < 1e-13);
}

/// A (m 1, σ 1) and B (m 0.4, σ 0.7) with pair-dependent α, β and q, at φ = 0.2; with
/// `split`, A is two species with half its mole fraction each and A's parameters.
fn split_pair<const D: usize>(split: bool) -> (DiscreteMixture<D>, RoughInelastic)
where
    Dim<D>: Dimension,
{
    let alpha = [[0.9, 0.8], [0.8, 0.7]];
    let beta = [[0.3, -0.2], [-0.2, 0.6]];
    let q = if D == 2 { [0.5, 0.3] } else { [0.4, 0.25] };
    let kinds: Vec<usize> = if split { vec![0, 0, 1] } else { vec![0, 1] };
    let mut b = DiscreteMixture::<D>::builder();
    for &k in &kinds {
        let share = if split && k == 0 { 0.5 } else { 1.0 };
        b = match k {
            0 => b.species(1.0, 1.0, 0.6 * share),
            _ => b.species(0.4, 0.7, 0.4),
        };
    }
    let matrix = kinds
        .iter()
        .map(|&k| kinds.iter().map(|&l| alpha[k][l]).collect())
        .collect();
    let mix = b
        .restitution_matrix(matrix)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let mut rule = RoughInelastic::new(&mix);
    for (i, &k) in kinds.iter().enumerate() {
        rule = rule.species_inertia(i, q[k]).unwrap();
        for (j, &l) in kinds.iter().enumerate() {
            rule = rule.beta_pair(i, j, beta[k][l]).unwrap();
        }
    }
    (mix, rule)
}

/// Every temperature of the returned state decays at the returned rate.
fn check_common_rate<const D: usize>(mix: &DiscreteMixture<D>, rule: &RoughInelastic)
where
    Dim<D>: Dimension,
{
    let hcs = rough_cooling_state::<D>(mix, rule).unwrap();
    let p = Params::of::<D, _>(mix).unwrap();
    let rates = ProductionRates::new(&p, rule, true);
    let s = p.s;
    let t = &hcs.temperature_fractions;
    let mut y = t.clone();
    y.extend((0..s).map(|i| hcs.rotational_temperature_ratios[i] * t[i]));
    let (a, _) = rates.linearise(&y);
    let (rho, _) = rates_of(&a, &y);
    for (k, r) in rho.iter().enumerate() {
        assert!(
            close(-r, hcs.cooling_rate, 1e-12),
            "d = {D}, Y_{k}: {r} vs {}",
            -hcs.cooling_rate
        );
    }
    let t: f64 = (0..s).map(|i| p.x[i] * y[i]).sum();
    assert!((t - 1.0).abs() < 1e-15);
}

fn check_split<const D: usize>()
where
    Dim<D>: Dimension,
{
    let (mix2, rule2) = split_pair::<D>(false);
    let (mix3, rule3) = split_pair::<D>(true);
    let two = rough_cooling_state::<D>(&mix2, &rule2).unwrap();
    let three = rough_cooling_state::<D>(&mix3, &rule3).unwrap();
    for (k, &i) in [0, 0, 1].iter().enumerate() {
        assert!(close(
            three.temperature_fractions[k],
            two.temperature_fractions[i],
            1e-12
        ));
        assert!(close(
            three.rotational_temperature_ratios[k],
            two.rotational_temperature_ratios[i],
            1e-12
        ));
    }
    assert!(close(
        three.temperature_fractions[0],
        three.temperature_fractions[1],
        1e-14
    ));
    assert!(close(
        three.rotational_temperature_ratios[0],
        three.rotational_temperature_ratios[1],
        1e-14
    ));
    assert!(close(three.cooling_rate, two.cooling_rate, 1e-12));
    assert!(close(
        three.rotational_temperature,
        two.rotational_temperature,
        1e-12
    ));
    // The state is one of unequal temperatures, not a trivial one.
    assert!((two.temperature_fractions[0] / two.temperature_fractions[1] - 1.0).abs() > 1e-2);
    check_common_rate::<D>(&mix2, &rule2);
    check_common_rate::<D>(&mix3, &rule3);
}

#[test]
fn splitting_a_species_in_two_changes_nothing() {
    check_split::<2>();
    check_split::<3>();
}

fn three_species<const D: usize>() -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 0.5)
        .species(4.0, 1.6, 0.2)
        .species(0.2, 0.6, 0.3)
        .restitution_matrix(vec![
            vec![0.9, 0.8, 0.7],
            vec![0.8, 0.6, 0.95],
            vec![0.7, 0.95, 0.85],
        ])
        .packing_fraction(0.2)
        .build()
        .unwrap()
}

fn three_species_rule<const D: usize>(mix: &DiscreteMixture<D>) -> RoughInelastic
where
    Dim<D>: Dimension,
{
    RoughInelastic::new(mix)
        .beta_pair(0, 0, 0.5)
        .and_then(|r| r.beta_pair(0, 1, -0.4))
        .and_then(|r| r.beta_pair(0, 2, 0.9))
        .and_then(|r| r.beta_pair(1, 1, 0.1))
        .and_then(|r| r.beta_pair(1, 2, -0.8))
        .and_then(|r| r.beta_pair(2, 2, 0.7))
        .and_then(|r| r.species_inertia(1, 0.2))
        .and_then(|r| r.species_inertia(2, 0.6))
        .unwrap()
}

fn check_smooth_translation<const D: usize>()
where
    Dim<D>: Dimension,
{
    // The translational rates at β = −1 are the smooth partial cooling rates, at any
    // temperatures, with or without spins in the state.
    let mix = three_species::<D>();
    let smooth = RoughInelastic::new(&mix);
    let p = Params::of::<D, _>(&mix).unwrap();
    let temps = [1.3, 0.7, 1.1];
    let zeta = super::super::partial_cooling_rates::<D>(&mix, &temps).unwrap();
    for spins in [false, true] {
        let rates = ProductionRates::new(&p, &smooth, spins);
        let mut y = temps.to_vec();
        if spins {
            y.extend([0.4, 2.0, 0.9]);
        }
        let (a, _) = rates.linearise(&y);
        let (rho, _) = rates_of(&a, &y);
        for i in 0..3 {
            assert!(
                close(-rho[i], zeta[i], 1e-13),
                "d = {D}: {} vs {}",
                -rho[i],
                zeta[i]
            );
        }
        if spins {
            // Smooth pairs leave the spins alone.
            assert!(rho[3..].iter().all(|&r| r == 0.0));
        }
    }
    // The translational HCS at β = −1 is the smooth cooling state.
    for dense in [false, true] {
        let b = DiscreteMixture::<D>::binary()
            .mass_ratio(4.0)
            .size_ratio(1.5)
            .mole_fraction(0.3)
            .restitution_11(0.9)
            .restitution_22(0.7)
            .restitution_12(0.8);
        let mix = if dense {
            b.packing_fraction(0.2).build().unwrap()
        } else {
            b.number_density(0.5).build().unwrap().to_dilute()
        };
        let smooth = RoughInelastic::new(&mix);
        let p = Params::of::<D, _>(&mix).unwrap();
        let rates = ProductionRates::new(&p, &smooth, false);
        let (y, lambda) = solve_hcs(&rates, &p.x).unwrap();
        let hcs = super::super::cooling_state::<D>(&mix).unwrap();
        for i in 0..2 {
            assert!(close(y[i], hcs.temperature_fractions[i], 1e-12));
        }
        let unit = p.n * p.diameter[0].powi(D as i32 - 1) / p.mass[0].sqrt();
        assert!(close(-lambda / unit, hcs.reduced_cooling_rate(), 1e-12));
        assert!((y[0] / y[1] - 1.0).abs() > 1e-2);
    }
}

#[test]
fn translation_at_beta_minus_one_is_the_smooth_cooling_state() {
    check_smooth_translation::<2>();
    check_smooth_translation::<3>();
}

#[test]
fn smooth_spins_are_refused_and_the_smooth_limit_is_singular() {
    let mix = one_species::<3>(0.9, true);
    let smooth = RoughInelastic::new(&mix);
    match rough_cooling_state::<3>(&mix, &smooth) {
        Err(Error::OutOfRange { name: "beta", .. }) => {}
        other => panic!("expected an error naming beta, got {other:?}"),
    }
    // A species whose pairs are all smooth is refused too; one rough pair suffices.
    let mix = three_species::<2>();
    let rule = three_species_rule::<2>(&mix);
    let cut = rule
        .clone()
        .beta_pair(0, 0, -1.0)
        .and_then(|r| r.beta_pair(0, 1, -1.0))
        .and_then(|r| r.beta_pair(0, 2, -1.0))
        .unwrap();
    assert!(matches!(
        rough_cooling_state::<2>(&mix, &cut),
        Err(Error::OutOfRange { name: "beta", .. })
    ));
    let one_pair = cut.beta_pair(0, 2, 0.0).unwrap();
    assert!(rough_cooling_state::<2>(&mix, &one_pair).is_ok());
    // Near β = −1: R/T ∝ (1+β)⁻² towards (1−α²)(1+q)²/(q(1+β)²), ζ* ∝ (1+β).
    let (alpha, q) = (0.9, 0.4);
    let mix = one_species::<3>(alpha, false);
    for beta in [-1.0 + 1e-3, -1.0 + 1e-6, -1.0 + 1e-9] {
        let eps = 1.0 + beta;
        let rule = RoughInelastic::new(&mix).beta(beta).unwrap();
        let hcs = rough_cooling_state::<3>(&mix, &rule).unwrap();
        let (r, zeta) = spheres_closed_form(alpha, beta, q);
        let ratio = hcs.rotational_temperature_ratios[0];
        assert!(close(ratio, r, 1e-12), "ε = {eps}: {ratio} vs {r}");
        assert!(close(hcs.reduced_cooling_rate(), zeta, 1e-12), "ε = {eps}");
        let limit = (1.0 - alpha * alpha) * (1.0 + q).powi(2) / q;
        assert!(close(ratio * eps * eps, limit, 10.0 * eps), "ε = {eps}");
        assert!(hcs.reduced_cooling_rate() < 2.0 * eps * 16.0 * PI.sqrt() / 3.0);
    }
}

fn check_energy_balance<const D: usize>()
where
    Dim<D>: Dimension,
{
    let mix = three_species::<D>();
    let rule = three_species_rule::<D>(&mix);
    let p = Params::of::<D, _>(&mix).unwrap();
    let rates = ProductionRates::new(&p, &rule, true);
    let weights = rates.energy_weights();
    // At any temperatures the production rates sum to minus the dissipation.
    let y = [1.3, 0.7, 1.1, 0.4, 2.0, 0.9];
    let (a, _) = rates.linearise(&y);
    let produced: f64 = (0..6)
        .map(|k| weights[k] * (0..6).map(|l| a[k * 6 + l] * y[l]).sum::<f64>())
        .sum();
    let loss = rates.dissipation(&p, &rule, &y);
    assert!(loss > 0.0);
    assert!(
        close(-produced, loss, 1e-13),
        "d = {D}: {produced} vs {loss}"
    );
    // In the HCS, ζ is the dissipation over the energy density.
    let hcs = rough_cooling_state::<D>(&mix, &rule).unwrap();
    let t = &hcs.temperature_fractions;
    let mut y = t.clone();
    y.extend((0..3).map(|i| hcs.rotational_temperature_ratios[i] * t[i]));
    let energy: f64 = weights.iter().zip(&y).map(|(e, y)| e * y).sum();
    let zeta = rates.dissipation(&p, &rule, &y) / energy;
    assert!(
        close(hcs.cooling_rate, zeta, 1e-12),
        "d = {D}: {} vs {zeta}",
        hcs.cooling_rate
    );
    check_common_rate::<D>(&mix, &rule);
}

#[test]
fn cooling_rate_is_the_dissipation_over_the_energy() {
    check_energy_balance::<2>();
    check_energy_balance::<3>();
}

#[test]
fn elastic_perfectly_rough_mixtures_keep_equipartition() {
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 0.5)
        .species(4.0, 1.6, 0.2)
        .species(0.2, 0.6, 0.3)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let rough = RoughInelastic::new(&mix)
        .beta(1.0)
        .and_then(|r| r.species_inertia(1, 0.2))
        .unwrap();
    // Elastic, also where some pairs are smooth.
    for rule in [rough.clone(), rough.beta_pair(0, 2, -1.0).unwrap()] {
        let hcs = rough_cooling_state::<3>(&mix, &rule).unwrap();
        for i in 0..3 {
            assert!((hcs.temperature_fractions[i] - 1.0).abs() < 1e-13);
            assert!((hcs.rotational_temperature_ratios[i] - 1.0).abs() < 1e-13);
        }
        assert!(hcs.reduced_cooling_rate().abs() < 1e-13);
    }
}

#[test]
fn a_rule_for_another_mixture_is_refused() {
    let mix = one_species::<3>(0.9, true);
    let other = DiscreteMixture::<3>::binary()
        .restitution(0.9)
        .build()
        .unwrap();
    let rule = RoughInelastic::new(&other).beta(0.0).unwrap();
    assert!(matches!(
        rough_cooling_state::<3>(&mix, &rule),
        Err(Error::RuleMismatch { .. })
    ));
    let heavier = DiscreteMixture::<3>::builder()
        .species(2.0, 1.0, 1.0)
        .restitution(0.9)
        .packing_fraction(0.25)
        .build()
        .unwrap();
    let rule = RoughInelastic::new(&heavier).beta(0.0).unwrap();
    assert!(matches!(
        rough_cooling_state::<3>(&mix, &rule),
        Err(Error::RuleMismatch { .. })
    ));
}

/// The production rates against collisions of the rule itself: Maxwellian pairs drawn
/// at the given temperatures, directions σ̂ uniform, each collision weighted by
/// g_n = g·σ̂ > 0, the energy changes read off `collide_with_spin`.
fn check_sampled_collisions<const D: usize>()
where
    Dim<D>: Dimension,
{
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let mix = DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 0.5)
        .species(0.3, 0.7, 0.5)
        .restitution_matrix(vec![vec![0.8, 0.6], vec![0.6, 0.9]])
        .packing_fraction(0.15)
        .build()
        .unwrap();
    let rule = RoughInelastic::new(&mix)
        .beta_pair(0, 0, 0.4)
        .and_then(|r| r.beta_pair(0, 1, -0.3))
        .and_then(|r| r.beta_pair(1, 1, 0.9))
        .and_then(|r| r.species_inertia(0, 0.4))
        .and_then(|r| r.species_inertia(1, 0.6))
        .unwrap();
    let table = mix.pair_table().unwrap();
    let p = Params::of::<D, _>(&mix).unwrap();
    let rates = ProductionRates::new(&p, &rule, true);
    let y = [1.3, 0.6, 0.8, 2.1];
    let (a, _) = rates.linearise(&y);
    let exact: Vec<f64> = (0..4)
        .map(|k| (0..4).map(|l| a[k * 4 + l] * y[l]).sum())
        .collect();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2024);
    let mut gauss = move || -> f64 { StandardNormal.sample(&mut rng) };
    let samples = 1_000_000;
    let (d, dr) = (D as f64, if D == 2 { 1.0 } else { 3.0 });
    // dT_i/dt and dR_i/dt estimated, with their variances.
    let mut sampled = [0.0; 4];
    let mut variance = [0.0; 4];
    for i in 0..2 {
        for j in 0..2 {
            let pair = *table.pair(i, j);
            let (mi, mj) = (p.mass[i], p.mass[j]);
            let (ii, ij) = (rule.moment_of_inertia(i), rule.moment_of_inertia(j));
            let spread = [
                (y[i] / mi).sqrt(),
                (y[j] / mj).sqrt(),
                (y[2 + i] / ii).sqrt(),
                (y[2 + j] / ij).sqrt(),
            ];
            let mut sums = [0.0; 2];
            let mut squares = [0.0; 2];
            for _ in 0..samples {
                let v1 = VecD::<D>::from_fn(|_| spread[0] * gauss());
                let v2 = VecD::<D>::from_fn(|_| spread[1] * gauss());
                let mut spins = [Spin::ZERO; 2];
                for (spin, sd) in spins.iter_mut().zip([spread[2], spread[3]]) {
                    *spin = if D == 2 {
                        Spin::new(0.0, 0.0, sd * gauss())
                    } else {
                        Spin::new(sd * gauss(), sd * gauss(), sd * gauss())
                    };
                }
                let raw = VecD::<D>::from_fn(|_| gauss());
                let n = raw * (1.0 / raw.length());
                let gn = (v1 - v2).dot(n);
                if gn <= 0.0 {
                    continue;
                }
                let out = rule.collide_with_spin::<D>(&pair, v1, v2, spins, n, gn, VecD::<D>::ZERO);
                let de_tr = 0.5 * mi * (out.outcome.v1.length_squared() - v1.length_squared());
                let de_rot = 0.5 * ii * (out.spins[0].length_squared() - spins[0].length_squared());
                for (k, de) in [de_tr, de_rot].into_iter().enumerate() {
                    sums[k] += gn * de;
                    squares[k] += (gn * de).powi(2);
                }
            }
            // ν_ij ⟨ΔE⟩ = n_j χ_ij σ_ij^(d−1) S_d E[g_n Θ(g_n) ΔE].
            let c = p.n_i(j) * p.chi(i, j) * p.sigma_dm1(i, j) * p.solid_angle;
            let count = samples as f64;
            for (k, dof) in [(i, d), (2 + i, dr)] {
                let which = usize::from(k >= 2);
                let mean = sums[which] / count;
                let var = (squares[which] / count - mean * mean) / count;
                sampled[k] += 2.0 / dof * c * mean;
                variance[k] += (2.0 / dof * c).powi(2) * var;
            }
        }
    }
    for k in 0..4 {
        let error = variance[k].sqrt();
        assert!(
            (sampled[k] - exact[k]).abs() < 5.0 * error && error < 0.02 * exact[k].abs(),
            "d = {D}, Y_{k}: sampled {} ± {error}, exact {}",
            sampled[k],
            exact[k]
        );
    }
}

#[test]
fn production_rates_match_sampled_collisions_of_the_rule() {
    check_sampled_collisions::<2>();
    check_sampled_collisions::<3>();
}

/// Mixtures of two to four species across the parameter ranges (mass ratios to 10⁴,
/// α from 0.1, β to within 1e−6 of −1, φ to 0.3), in both dimensions: the solve
/// converges to one common rate everywhere.
fn check_wide_range<const D: usize>()
where
    Dim<D>: Dimension,
{
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(99);
    let mut worst = 0.0f64;
    for case in 0..300 {
        let s = 2 + case % 3;
        let mut b = DiscreteMixture::<D>::builder();
        let raw: Vec<f64> = (0..s).map(|_| rng.random_range(0.05..1.0)).collect();
        let total: f64 = raw.iter().sum();
        for &share in &raw {
            let mass = 10f64.powf(rng.random_range(-2.0..2.0));
            let diameter = 10f64.powf(rng.random_range(-0.5..0.5));
            b = b.species(mass, diameter, share / total);
        }
        let mut alpha = vec![vec![1.0; s]; s];
        for i in 0..s {
            for j in i..s {
                let a = rng.random_range(0.1..1.0);
                alpha[i][j] = a;
                alpha[j][i] = a;
            }
        }
        let phi = rng.random_range(0.001..0.3);
        let mix = b
            .restitution_matrix(alpha)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let mut rule = RoughInelastic::new(&mix);
        for i in 0..s {
            rule = rule
                .species_inertia(i, rng.random_range(0.05..2.0 / 3.0))
                .unwrap();
            for j in i..s {
                let beta = if rng.random_range(0.0..1.0) < 0.2 {
                    -1.0 + 10f64.powf(rng.random_range(-6.0..-1.0))
                } else {
                    rng.random_range(-1.0..1.0)
                };
                rule = rule.beta_pair(i, j, beta).unwrap();
            }
        }
        let hcs = rough_cooling_state::<D>(&mix, &rule)
            .unwrap_or_else(|e| panic!("d = {D}, case {case}: {e}"));
        let p = Params::of::<D, _>(&mix).unwrap();
        let rates = ProductionRates::new(&p, &rule, true);
        let t = &hcs.temperature_fractions;
        let mut y = t.clone();
        y.extend((0..s).map(|i| hcs.rotational_temperature_ratios[i] * t[i]));
        let (a, _) = rates.linearise(&y);
        let (rho, _) = rates_of(&a, &y);
        for r in rho {
            worst = worst.max((-r / hcs.cooling_rate - 1.0).abs());
        }
    }
    // 1e−13 or the rounding of the rates: a nearly smooth species' translational balance
    // cancels to ζ/ν (up to 1e−10 relative here, at ζ* ~ 1e−6).
    assert!(worst < 1e-9, "d = {D}: {worst:e}");
}

#[test]
fn converges_across_the_parameter_ranges() {
    check_wide_range::<2>();
    check_wide_range::<3>();
}
