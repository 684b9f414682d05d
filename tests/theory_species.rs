//! The theory for three or more species.
//!
//! The sharpest check needs no reference numbers: a species split into two identical halves
//! is the same fluid, so a ternary A(x/2), A(x/2), B must reproduce the binary A–B answers,
//! which come from the separate one-dimensional root scan. The equations are the same; only
//! the solvers differ (Newton in ln(T_i/T_s) against a scan and Brent in ln(T_1/T_2)), so the
//! two agree to the resolution of the roots, far below the 1e−10 required here.

use std::cell::Cell;

use granular_rheology::prelude::*;
use granular_rheology::start::{StartTemperature, steady_temperature};
use granular_rheology::theory::{self, ChapmanEnskogReference};

/// The largest relative difference a split comparison may show.
const SPLIT: f64 = 1e-10;

thread_local! {
    /// The largest relative difference seen by [`agree`] in this test thread.
    static WORST: Cell<(f64, &'static str)> = const { Cell::new((0.0, "")) };
}

/// |a − b| ≤ [`SPLIT`] max(|a|, |b|), with an absolute floor for quantities that are zero up
/// to rounding (a normal stress difference of order 1e−17).
fn agree(what: &'static str, a: f64, b: f64, context: &str) {
    let scale = a.abs().max(b.abs());
    let rel = if a == b { 0.0 } else { (a - b).abs() / scale };
    assert!(
        a.is_finite() && b.is_finite() && ((a - b).abs() <= SPLIT * scale || (a - b).abs() < 1e-15),
        "{context}: {what}: split {a:e}, binary {b:e} (relative {rel:e})"
    );
    if (a - b).abs() >= 1e-15 {
        WORST.with(|w| {
            if rel > w.get().0 {
                w.set((rel, what));
            }
        });
    }
}

fn report(test: &str) {
    let (rel, what) = WORST.with(|w| w.get());
    eprintln!("{test}: largest relative difference {rel:e} ({what})");
}

/// A binary state: species A and B as (mass, diameter), x_A, the restitution matrix and φ.
#[derive(Debug, Clone, Copy)]
struct State {
    name: &'static str,
    a: (f64, f64),
    b: (f64, f64),
    x_a: f64,
    alpha: [[f64; 2]; 2],
    phi: f64,
}

/// Which species of a [`State`] is split in two halves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Split {
    None,
    A,
    B,
}

impl Split {
    /// The binary species (0 = A, 1 = B) behind each species of the mixture.
    fn kinds(self) -> Vec<usize> {
        match self {
            Split::None => vec![0, 1],
            Split::A => vec![0, 0, 1],
            Split::B => vec![0, 1, 1],
        }
    }
}

fn states<const D: usize>() -> Vec<State> {
    let d = D as i32;
    vec![
        State {
            name: "m1/m2 = 4, alpha = 0.9, phi = 0.2",
            a: (1.0, 1.0),
            b: (0.25, 1.0),
            x_a: 0.5,
            alpha: [[0.9; 2]; 2],
            phi: 0.2,
        },
        // Masses ∝ σ^d: one material.
        State {
            name: "sigma1/sigma2 = 2, alpha = 0.7, phi = 0.2",
            a: (1.0, 1.0),
            b: (0.5f64.powi(d), 0.5),
            x_a: 0.3,
            alpha: [[0.7; 2]; 2],
            phi: 0.2,
        },
        State {
            name: "pair-dependent alpha, m1/m2 = 2, sigma1/sigma2 = 1.5, phi = 0.3",
            a: (1.0, 1.0),
            b: (0.5, 1.0 / 1.5),
            x_a: 0.6,
            alpha: [[0.95, 0.8], [0.8, 0.7]],
            phi: 0.3,
        },
        State {
            name: "B a tracer, m1/m2 = 2, sigma2/sigma1 = 1.2, alpha = 0.8, phi = 0.1",
            a: (1.0, 1.0),
            b: (0.5, 1.2),
            x_a: 1.0,
            alpha: [[0.8; 2]; 2],
            phi: 0.1,
        },
        // Newton from equipartition stalls far from the Grad temperatures of this tracer,
        // T_A/T_B ≈ 2e6; the second start, the relaxation of the energy balances, reaches it.
        State {
            name: "A a tracer 1000 times heavier than B, alpha = 0.9, phi = 0.1",
            a: (1.0, 1.0),
            b: (1e-3, 1.0),
            x_a: 0.0,
            alpha: [[0.9; 2]; 2],
            phi: 0.1,
        },
    ]
}

fn mixture<const D: usize>(state: &State, split: Split) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    let kinds = split.kinds();
    let halves = |k: usize| kinds.iter().filter(|&&l| l == k).count() as f64;
    let mut b = DiscreteMixture::<D>::builder();
    for &k in &kinds {
        let ((m, sigma), x) = if k == 0 {
            (state.a, state.x_a)
        } else {
            (state.b, 1.0 - state.x_a)
        };
        b = b.species(m, sigma, x / halves(k));
    }
    let matrix = kinds
        .iter()
        .map(|&k| kinds.iter().map(|&l| state.alpha[k][l]).collect())
        .collect();
    b.restitution_matrix(matrix)
        .packing_fraction(state.phi)
        .build()
        .unwrap()
}

/// Per-species values of the split mixture against the binary ones they stand for.
fn agree_each(what: &'static str, split: &[f64], binary: &[f64], kinds: &[usize], ctx: &str) {
    assert_eq!(split.len(), kinds.len(), "{ctx}: {what}");
    for (i, &k) in kinds.iter().enumerate() {
        agree(what, split[i], binary[k], ctx);
    }
}

/// Extensive per-species values (kinetic viscosities, partial pressures) summed over the
/// halves.
fn summed(values: &[f64], kinds: &[usize]) -> [f64; 2] {
    let mut sum = [0.0; 2];
    for (v, &k) in values.iter().zip(kinds) {
        sum[k] += v;
    }
    sum
}

fn agree_rheology(split: &Rheology, binary: &Rheology, ctx: &str) {
    let mean = |e: &Option<Estimate>| e.as_ref().map(|e| e.mean);
    for (what, a, b) in [
        (
            "reduced viscosity mu",
            mean(&split.reduced_viscosity),
            mean(&binary.reduced_viscosity),
        ),
        (
            "reduced temperature theta",
            mean(&split.reduced_temperature),
            mean(&binary.reduced_temperature),
        ),
        (
            "reduced pressure Pi",
            mean(&split.reduced_pressure),
            mean(&binary.reduced_pressure),
        ),
        (
            "second normal stress difference",
            mean(&split.second_normal_stress_difference),
            mean(&binary.second_normal_stress_difference),
        ),
    ] {
        assert_eq!(a.is_some(), b.is_some(), "{ctx}: {what}");
        if let (Some(a), Some(b)) = (a, b) {
            agree(what, a, b, ctx);
        }
    }
    for (what, a, b) in [
        (
            "reduced shear rate",
            split.reduced_shear_rate.mean,
            binary.reduced_shear_rate.mean,
        ),
        (
            "compressibility",
            split.compressibility.mean,
            binary.compressibility.mean,
        ),
        (
            "reduced cooling rate",
            split.reduced_cooling_rate.mean,
            binary.reduced_cooling_rate.mean,
        ),
        (
            "first normal stress difference",
            split.first_normal_stress_difference.mean,
            binary.first_normal_stress_difference.mean,
        ),
    ] {
        agree(what, a, b, ctx);
    }
    if let Some(e) = &split.energy_balance {
        agree(
            "energy balance",
            e.mean,
            binary.energy_balance.as_ref().unwrap().mean,
            ctx,
        );
    }
}

fn cooling_splits<const D: usize>()
where
    Dim<D>: Dimension,
{
    for state in states::<D>() {
        let binary = theory::cooling_state::<D>(&mixture::<D>(&state, Split::None)).unwrap();
        for split in [Split::A, Split::B] {
            let ctx = format!("d = {D}, {}, split {split:?}", state.name);
            let kinds = split.kinds();
            let hcs = theory::cooling_state::<D>(&mixture::<D>(&state, split)).unwrap();
            agree_each(
                "T_i/T",
                &hcs.temperature_fractions,
                &binary.temperature_fractions,
                &kinds,
                &ctx,
            );
            agree_each(
                "zeta_i",
                &hcs.partial_cooling_rates,
                &binary.partial_cooling_rates,
                &kinds,
                &ctx,
            );
            agree("zeta", hcs.cooling_rate, binary.cooling_rate, &ctx);
            agree(
                "zeta*",
                hcs.reduced_cooling_rate(),
                binary.reduced_cooling_rate(),
                &ctx,
            );
            agree("p/nT", hcs.compressibility, binary.compressibility, &ctx);
            assert_eq!(hcs.roots, 1, "{ctx}");
            // The halves are one species: equal temperatures to rounding, whichever is split.
            let halves: Vec<f64> = kinds
                .iter()
                .zip(&hcs.temperature_fractions)
                .filter(|&(&k, _)| kinds.iter().filter(|&&l| l == k).count() == 2)
                .map(|(_, &t)| t)
                .collect();
            agree("T of the two halves", halves[0], halves[1], &ctx);
            agree_rheology(&hcs.rheology(), &binary.rheology(), &ctx);

            let (s, b) = (hcs.sonine.as_ref(), binary.sonine.as_ref());
            let (s, b) = (s.expect(&ctx), b.expect(&ctx));
            agree_each(
                "Sonine T_i/T",
                &s.temperature_fractions,
                &b.temperature_fractions,
                &kinds,
                &ctx,
            );
            agree_each("Sonine a_i", &s.cumulants, &b.cumulants, &kinds, &ctx);
            agree_each(
                "Sonine zeta_i",
                &s.partial_cooling_rates,
                &b.partial_cooling_rates,
                &kinds,
                &ctx,
            );
            agree("Sonine zeta", s.cooling_rate, b.cooling_rate, &ctx);
            agree("Sonine p/nT", s.compressibility, b.compressibility, &ctx);
            agree_rheology(
                &hcs.sonine_rheology().unwrap(),
                &binary.sonine_rheology().unwrap(),
                &ctx,
            );
        }
    }
}

#[test]
fn a_split_species_cools_as_one_disks() {
    cooling_splits::<2>();
    report("cooling, disks");
}

#[test]
fn a_split_species_cools_as_one_spheres() {
    cooling_splits::<3>();
    report("cooling, spheres");
}

fn grad_splits<const D: usize>()
where
    Dim<D>: Dimension,
{
    for state in states::<D>() {
        let binary = theory::dilute_grad::<D>(&mixture::<D>(&state, Split::None)).unwrap();
        for split in [Split::A, Split::B] {
            let ctx = format!("d = {D}, {}, split {split:?}", state.name);
            let kinds = split.kinds();
            let grad = theory::dilute_grad::<D>(&mixture::<D>(&state, split)).unwrap();
            agree_each(
                "T_i/T",
                &grad.temperature_fractions,
                &binary.temperature_fractions,
                &kinds,
                &ctx,
            );
            agree_each(
                "zeta_i",
                &grad.partial_cooling_rates,
                &binary.partial_cooling_rates,
                &kinds,
                &ctx,
            );
            agree("a", grad.shear_rate, binary.shear_rate, &ctx);
            agree(
                "a*",
                grad.reduced_shear_rate,
                binary.reduced_shear_rate,
                &ctx,
            );
            agree(
                "a/nu_0",
                grad.shear_rate_over_nu0(),
                binary.shear_rate_over_nu0(),
                &ctx,
            );
            agree("zeta", grad.cooling_rate, binary.cooling_rate, &ctx);
            agree(
                "eta*",
                grad.reduced_viscosity(),
                binary.reduced_viscosity(),
                &ctx,
            );
            let (p, q) = (grad.pressure(), binary.pressure());
            for r in 0..D {
                for c in 0..D {
                    agree("P/nT", p.get(r, c), q.get(r, c), &ctx);
                    let parts: Vec<f64> =
                        grad.partial_pressure.iter().map(|t| t.get(r, c)).collect();
                    let sums = summed(&parts, &kinds);
                    for (sum, part) in sums.iter().zip(&binary.partial_pressure) {
                        agree("P_i/nT summed over the halves", *sum, part.get(r, c), &ctx);
                    }
                }
            }
            assert_eq!(grad.roots, 1, "{ctx}");
            agree_rheology(&grad.rheology(), &binary.rheology(), &ctx);
        }
    }
}

#[test]
fn a_split_species_shears_as_one_in_grad_disks() {
    grad_splits::<2>();
    report("Grad, disks");
}

#[test]
fn a_split_species_shears_as_one_in_grad_spheres() {
    grad_splits::<3>();
    report("Grad, spheres");
}

fn navier_stokes_splits<const D: usize>()
where
    Dim<D>: Dimension,
{
    for state in states::<D>() {
        let binary_mix = mixture::<D>(&state, Split::None);
        for split in [Split::A, Split::B] {
            let ctx = format!("d = {D}, {}, split {split:?}", state.name);
            let kinds = split.kinds();
            let mix = mixture::<D>(&state, split);
            for reference in [
                ChapmanEnskogReference::HomogeneousCooling,
                ChapmanEnskogReference::Steady,
                ChapmanEnskogReference::GaussianThermostat,
            ] {
                let v = theory::shear_viscosity::<D>(&mix, reference).unwrap();
                let b = theory::shear_viscosity::<D>(&binary_mix, reference).unwrap();
                agree("eta", v.viscosity, b.viscosity, &ctx);
                agree("eta/eta_0", v.reduced, b.reduced, &ctx);
                let sums = summed(&v.kinetic, &kinds);
                for (sum, eta) in sums.iter().zip(&b.kinetic) {
                    agree("eta_i^k summed over the halves", *sum, *eta, &ctx);
                }
                agree("eta^c", v.collisional, b.collisional, &ctx);
                agree("kappa", v.bulk, b.bulk, &ctx);
                agree("zeta", v.cooling_rate, b.cooling_rate, &ctx);
                agree_each(
                    "T_i/T",
                    &v.temperature_fractions,
                    &b.temperature_fractions,
                    &kinds,
                    &ctx,
                );
            }
            let ns = theory::navier_stokes_usf::<D>(&mix).unwrap();
            let b = theory::navier_stokes_usf::<D>(&binary_mix).unwrap();
            agree("a", ns.shear_rate, b.shear_rate, &ctx);
            agree("eta", ns.viscosity, b.viscosity, &ctx);
            agree("eta/eta_0", ns.reduced_viscosity, b.reduced_viscosity, &ctx);
            agree("p/nT", ns.compressibility, b.compressibility, &ctx);
            agree("zeta", ns.cooling_rate, b.cooling_rate, &ctx);
            let sums = summed(&ns.kinetic_viscosities, &kinds);
            for (sum, eta) in sums.iter().zip(&b.kinetic_viscosities) {
                agree("eta_i^k summed over the halves", *sum, *eta, &ctx);
            }
            agree_rheology(&ns.rheology(), &b.rheology(), &ctx);
            let (p, q) = (
                ns.reduced_pressure_tensor::<D>(),
                b.reduced_pressure_tensor::<D>(),
            );
            agree("P/nT xy", p.total().get(0, 1), q.total().get(0, 1), &ctx);
        }
    }
}

#[test]
fn a_split_species_shears_as_one_in_navier_stokes_disks() {
    navier_stokes_splits::<2>();
    report("Navier-Stokes, disks");
}

#[test]
fn a_split_species_shears_as_one_in_navier_stokes_spheres() {
    navier_stokes_splits::<3>();
    report("Navier-Stokes, spheres");
}

/// The start temperature of a run follows the Navier–Stokes solution to any number of
/// species, so a split mixture starts where the binary does.
#[test]
fn a_ternary_gets_the_start_temperature_of_its_binary() {
    for state in states::<3>() {
        let binary = steady_temperature(&mixture::<3>(&state, Split::None), 1.5).unwrap();
        let ternary = steady_temperature(&mixture::<3>(&state, Split::A), 1.5).unwrap();
        let (StartTemperature::Steady(t), StartTemperature::Steady(b)) = (&ternary, &binary) else {
            panic!("{}: {ternary:?} vs {binary:?}", state.name);
        };
        agree("start temperature", *t, *b, state.name);
    }
}

/// Ten species of one material, diameters 0.8 to 1.2 and masses ∝ σ^d, equal mole fractions.
fn polydisperse<const D: usize>(alpha: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    let mut b = DiscreteMixture::<D>::builder();
    for i in 0..10 {
        let sigma = 0.8 + 0.4 * i as f64 / 9.0;
        b = b.species(sigma.powi(D as i32), sigma, 0.1);
    }
    b.restitution(alpha).packing_fraction(phi).build().unwrap()
}

fn check_polydisperse<const D: usize>()
where
    Dim<D>: Dimension,
{
    let d = D as f64;
    for (alpha, phi) in [(0.9, 0.2), (0.6, 0.35)] {
        let ctx = format!("d = {D}, alpha = {alpha}, phi = {phi}");
        let mix = polydisperse::<D>(alpha, phi);
        let unit = |t: &[f64], what: &str| {
            assert_eq!(t.len(), 10, "{ctx}: {what}");
            assert!(
                t.iter().all(|t| t.is_finite() && *t > 0.0),
                "{ctx}: {what}: {t:?}"
            );
            let sum: f64 = t.iter().map(|t| 0.1 * t).sum();
            assert!(
                (sum - 1.0).abs() < 1e-13,
                "{ctx}: {what}: sum x_i T_i/T = {sum}"
            );
        };

        let hcs = theory::cooling_state::<D>(&mix).unwrap();
        unit(&hcs.temperature_fractions, "HCS");
        // One common rate, and the heavier (larger) particles hotter.
        for z in &hcs.partial_cooling_rates {
            assert!(
                (z / hcs.cooling_rate - 1.0).abs() < 1e-12,
                "{ctx}: {:?}",
                hcs.partial_cooling_rates
            );
        }
        let t = &hcs.temperature_fractions;
        assert!(t.windows(2).all(|w| w[0] < w[1]), "{ctx}: HCS T_i/T {t:?}");
        assert_eq!(hcs.temperature_ratio, t[0] / t[1]);
        assert!(hcs.reduced_cooling_rate().is_finite() && hcs.compressibility > 1.0);
        let sonine = hcs.sonine.as_ref().expect(&ctx);
        unit(&sonine.temperature_fractions, "Sonine HCS");
        assert!(
            sonine
                .cumulants
                .iter()
                .all(|a| a.is_finite() && a.abs() < 1.0)
        );
        for z in &sonine.partial_cooling_rates {
            assert!(
                (z / sonine.cooling_rate - 1.0).abs() < 1e-12,
                "{ctx}: Sonine"
            );
        }

        let grad = theory::dilute_grad::<D>(&mix).unwrap();
        unit(&grad.temperature_fractions, "Grad");
        // Each species balances its own viscous heating: a P_i,xy = −(d/2) x_i T_i ζ_i.
        for i in 0..10 {
            let work = grad.shear_rate * grad.partial_pressure[i].get(0, 1);
            let loss =
                -0.5 * d * 0.1 * grad.temperature_fractions[i] * grad.partial_cooling_rates[i];
            assert!(
                (work - loss).abs() < 1e-12 * loss.abs(),
                "{ctx}: Grad species {i}: {work} vs {loss}"
            );
        }
        let r = grad.rheology();
        assert!(
            r.reduced_viscosity.unwrap().mean.is_finite()
                && r.reduced_temperature.unwrap().mean > 0.0
        );

        let ns = theory::navier_stokes_usf::<D>(&mix).unwrap();
        unit(&ns.temperature_fractions, "Navier-Stokes");
        assert_eq!(ns.temperature_fractions, hcs.temperature_fractions);
        assert!(
            ns.shear_rate > 0.0
                && ns.viscosity > 0.0
                && ns.kinetic_viscosities.iter().all(|e| e.is_finite())
        );
        let r = ns.rheology();
        assert!(
            r.reduced_temperature.unwrap().mean > 0.0 && r.reduced_pressure.unwrap().mean > 0.0
        );
    }
}

#[test]
fn ten_species_of_one_material_disks() {
    check_polydisperse::<2>();
}

#[test]
fn ten_species_of_one_material_spheres() {
    check_polydisperse::<3>();
}

/// A tracer (x = 0) added to a binary host leaves the host's answers alone, wherever it sits
/// in the species list, and takes the cooling rate of the host (its equations are per
/// particle, so x = 0 is no limit to take).
fn check_tracer<const D: usize>()
where
    Dim<D>: Dimension,
{
    let host = [(1.0, 1.0, 0.4), (0.5, 0.8, 0.6)];
    let tracer = (3.0, 1.5, 0.0);
    let build = |species: &[(f64, f64, f64)]| {
        let mut b = DiscreteMixture::<D>::builder();
        for &(m, s, x) in species {
            b = b.species(m, s, x);
        }
        b.restitution(0.8).packing_fraction(0.25).build().unwrap()
    };
    let binary = build(&host);
    let hcs_b = theory::cooling_state::<D>(&binary).unwrap();
    let grad_b = theory::dilute_grad::<D>(&binary).unwrap();
    let ns_b = theory::navier_stokes_usf::<D>(&binary).unwrap();
    for at in [0, 1, 2] {
        let ctx = format!("d = {D}, tracer at {at}");
        let mut species = host.to_vec();
        species.insert(at, tracer);
        let mix = build(&species);
        let hosts: Vec<usize> = (0..3).filter(|&i| i != at).collect();
        let hcs = theory::cooling_state::<D>(&mix).unwrap();
        let grad = theory::dilute_grad::<D>(&mix).unwrap();
        let ns = theory::navier_stokes_usf::<D>(&mix).unwrap();
        for (k, &i) in hosts.iter().enumerate() {
            agree(
                "HCS host T_i/T",
                hcs.temperature_fractions[i],
                hcs_b.temperature_fractions[k],
                &ctx,
            );
            agree(
                "Grad host T_i/T",
                grad.temperature_fractions[i],
                grad_b.temperature_fractions[k],
                &ctx,
            );
            agree(
                "NS host T_i/T",
                ns.temperature_fractions[i],
                ns_b.temperature_fractions[k],
                &ctx,
            );
        }
        agree("HCS zeta", hcs.cooling_rate, hcs_b.cooling_rate, &ctx);
        agree(
            "tracer HCS zeta_i",
            hcs.partial_cooling_rates[at],
            hcs.cooling_rate,
            &ctx,
        );
        agree("Grad a", grad.shear_rate, grad_b.shear_rate, &ctx);
        agree("NS eta", ns.viscosity, ns_b.viscosity, &ctx);
        agree("NS a", ns.shear_rate, ns_b.shear_rate, &ctx);
        // The heavy tracer runs hotter than its host in both states.
        let t = |f: &[f64]| f[at] > hosts.iter().map(|&i| f[i]).fold(0.0, f64::max);
        assert!(
            t(&hcs.temperature_fractions),
            "{ctx}: {:?}",
            hcs.temperature_fractions
        );
        assert!(
            t(&grad.temperature_fractions),
            "{ctx}: {:?}",
            grad.temperature_fractions
        );
        assert!(hcs.sonine.is_some(), "{ctx}");
    }
}

#[test]
fn a_tracer_among_three_species_disks() {
    check_tracer::<2>();
}

#[test]
fn a_tracer_among_three_species_spheres() {
    check_tracer::<3>();
}

fn enskog_grad_splits<const D: usize>()
where
    Dim<D>: Dimension,
{
    for state in states::<D>() {
        let binary = theory::enskog_grad_usf::<D>(&mixture::<D>(&state, Split::None)).unwrap();
        for split in [Split::A, Split::B] {
            let ctx = format!("d = {D}, {}, split {split:?}", state.name);
            let kinds = split.kinds();
            let eg = theory::enskog_grad_usf::<D>(&mixture::<D>(&state, split)).unwrap();
            agree_each(
                "T_i/T",
                &eg.temperature_fractions,
                &binary.temperature_fractions,
                &kinds,
                &ctx,
            );
            agree("a", eg.shear_rate, binary.shear_rate, &ctx);
            agree("zeta", eg.cooling_rate, binary.cooling_rate, &ctx);
            let (p, q) = (
                eg.reduced_pressure_tensor(),
                binary.reduced_pressure_tensor(),
            );
            for r in 0..D {
                for c in 0..D {
                    agree("P^k/nT", p.kinetic.get(r, c), q.kinetic.get(r, c), &ctx);
                    agree(
                        "P^c/nT",
                        p.collisional.get(r, c),
                        q.collisional.get(r, c),
                        &ctx,
                    );
                    let parts: Vec<f64> = eg.kinetic_pressure.iter().map(|t| t.get(r, c)).collect();
                    let sums = summed(&parts, &kinds);
                    for (sum, part) in sums.iter().zip(&binary.kinetic_pressure) {
                        agree(
                            "P^k_i/nT summed over the halves",
                            *sum,
                            part.get(r, c),
                            &ctx,
                        );
                    }
                }
            }
            agree_rheology(&eg.rheology(), &binary.rheology(), &ctx);
        }
    }
}

#[test]
fn a_split_species_shears_as_one_in_enskog_grad_disks() {
    enskog_grad_splits::<2>();
    report("Enskog-Grad, disks");
}

#[test]
fn a_split_species_shears_as_one_in_enskog_grad_spheres() {
    enskog_grad_splits::<3>();
    report("Enskog-Grad, spheres");
}
