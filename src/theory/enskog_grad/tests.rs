//! The Enskog–Grad solution against its limits: the dilute Grad solution, the Enskog
//! equation of state, the energy balance and the convergence of its cubature.
use super::*;
use crate::mixture::DiscreteMixture;
use crate::theory::{dilute_grad, enskog_compressibility};

fn binary<const D: usize>(
    mass_ratio: f64,
    size_ratio: f64,
    alpha: f64,
    phi: f64,
    boltzmann: bool,
) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    let b = DiscreteMixture::<D>::binary()
        .mass_ratio(mass_ratio)
        .size_ratio(size_ratio)
        .restitution(alpha)
        .packing_fraction(phi);
    if boltzmann {
        b.boltzmann().build()
    } else {
        b.build()
    }
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// In the Boltzmann limit the equations are those of the dilute Grad solution.
fn boltzmann_limit<const D: usize>()
where
    Dim<D>: Dimension,
{
    for (mr, sr, alpha) in [(4.0, 1.0, 0.9), (0.5, 2.0, 0.7), (1.0, 1.0, 0.5)] {
        let mix = binary::<D>(mr, sr, alpha, 0.1, true);
        let eg = enskog_grad_usf::<D>(&mix).unwrap();
        let g = dilute_grad::<D>(&mix).unwrap();
        assert!(
            rel(eg.shear_rate, g.shear_rate) < 1e-10,
            "D = {D}: a {} vs {}",
            eg.shear_rate,
            g.shear_rate
        );
        assert!(rel(eg.temperature_ratio, g.temperature_ratio) < 1e-10);
        let (pe, pg) = (eg.reduced_pressure_tensor().total(), g.pressure());
        for k in 0..D {
            for l in 0..D {
                assert!(
                    (pe.get(k, l) - pg.get(k, l)).abs() < 1e-10,
                    "D = {D}: P[{k}][{l}]"
                );
            }
        }
        assert!(rel(eg.cooling_rate, g.cooling_rate) < 1e-10);
        assert_eq!(eg.collisional_pressure, Tensor::ZERO);
    }
}

#[test]
fn boltzmann_mixtures_give_the_dilute_grad_solution_disks() {
    boltzmann_limit::<2>();
}

#[test]
fn boltzmann_mixtures_give_the_dilute_grad_solution_spheres() {
    boltzmann_limit::<3>();
}

/// As φ → 0 the Enskog mixture tends to the dilute one, linearly in φ.
fn dilute_limit<const D: usize>()
where
    Dim<D>: Dimension,
{
    let deviation = |phi: f64| {
        let eg = enskog_grad_usf::<D>(&binary::<D>(4.0, 1.0, 0.9, phi, false)).unwrap();
        let g = dilute_grad::<D>(&binary::<D>(4.0, 1.0, 0.9, phi, true)).unwrap();
        let (re, rg) = (eg.rheology(), g.rheology());
        [
            rel(
                re.reduced_viscosity.unwrap().mean,
                rg.reduced_viscosity.unwrap().mean,
            ),
            rel(
                re.reduced_temperature.unwrap().mean,
                rg.reduced_temperature.unwrap().mean,
            ),
            rel(
                re.reduced_pressure.unwrap().mean,
                rg.reduced_pressure.unwrap().mean,
            ),
            rel(re.temperature_ratio.mean, rg.temperature_ratio.mean),
        ]
    };
    let small = deviation(1e-6);
    let larger = deviation(1e-5);
    for (k, (s, l)) in small.iter().zip(&larger).enumerate() {
        assert!(*s < 1e-5, "D = {D}, quantity {k}: {s:e} at phi = 1e-6");
        // Linear in φ: ten times the density, ten times the deviation.
        assert!(
            (l / s - 10.0).abs() < 0.5,
            "D = {D}, quantity {k}: {s:e} -> {l:e}"
        );
    }
}

#[test]
fn dilute_enskog_mixtures_tend_to_the_dilute_grad_solution_disks() {
    dilute_limit::<2>();
}

#[test]
fn dilute_enskog_mixtures_tend_to_the_dilute_grad_solution_spheres() {
    dilute_limit::<3>();
}

/// At zero shear the Maxwellian transfer is the Enskog equation of state, at any T_i.
fn equation_of_state<const D: usize>()
where
    Dim<D>: Dimension,
{
    for alpha in [1.0, 0.8] {
        let mix = binary::<D>(3.0, 1.5, alpha, 0.3, false);
        let p = Params::of::<D, _>(&mix).unwrap();
        let temps = [1.3 / (0.5 * 1.3 + 0.5 * 0.7), 0.7 / (0.5 * 1.3 + 0.5 * 0.7)];
        let nodes = sphere::nodes(D, CUBATURE_LEVEL);
        let b = balance(&p, &nodes, 0.0, &temps).unwrap();
        assert!(b.distortion.iter().flatten().all(|c| c.abs() < 1e-13));
        let s = assemble::<D>(&mix, &p, 0.0, temps.to_vec(), &b, 0, 0.0).unwrap();
        let z = 1.0 + s.collisional_pressure.trace() / D as f64;
        let eos = enskog_compressibility::<D>(&mix, &temps).unwrap();
        assert!(
            rel(z, eos) < 1e-13,
            "D = {D}, alpha = {alpha}: {z} vs {eos}"
        );
        assert!(s.collisional_pressure.get(0, 1).abs() < 1e-14);
    }
    // And the steady state tends to it as α → 1, where the shear rate vanishes.
    let mix = binary::<D>(4.0, 1.0, 0.9999, 0.3, false);
    let eg = enskog_grad_usf::<D>(&mix).unwrap();
    let eos = enskog_compressibility::<D>(&mix, &[1.0, 1.0]).unwrap();
    let z = eg.rheology().compressibility.mean;
    assert!(rel(z, eos) < 1e-3, "D = {D}: {z} vs {eos}");
}

#[test]
fn the_unsheared_transfer_is_the_enskog_equation_of_state_disks() {
    equation_of_state::<2>();
}

#[test]
fn the_unsheared_transfer_is_the_enskog_equation_of_state_spheres() {
    equation_of_state::<3>();
}

/// The dissipation integral and the shear work balance (Eq. (2)), and the solution does not
/// move when the cubature is refined.
fn balance_and_cubature<const D: usize>()
where
    Dim<D>: Dimension,
{
    for (alpha, phi) in [(0.9, 0.2), (0.5, 0.4)] {
        let mix = binary::<D>(4.0, 1.0, alpha, phi, false);
        let coarse = enskog_grad_usf::<D>(&mix).unwrap();
        let r = coarse.rheology();
        assert!((r.energy_balance.unwrap().mean - 1.0).abs() < 1e-10);
        let p = Params::of::<D, _>(&mix).unwrap();
        let fine = solve_at_level::<D>(&mix, &p, 4).unwrap();
        let rf = fine.rheology();
        for (c, f) in [
            (
                r.reduced_viscosity.unwrap().mean,
                rf.reduced_viscosity.unwrap().mean,
            ),
            (
                r.reduced_temperature.unwrap().mean,
                rf.reduced_temperature.unwrap().mean,
            ),
            (
                r.reduced_pressure.unwrap().mean,
                rf.reduced_pressure.unwrap().mean,
            ),
            (r.temperature_ratio.mean, rf.temperature_ratio.mean),
        ] {
            assert!(
                rel(c, f) < 1e-9,
                "D = {D}, alpha = {alpha}, phi = {phi}: {c} vs {f}"
            );
        }
    }
}

#[test]
fn energy_balance_and_cubature_convergence_disks() {
    balance_and_cubature::<2>();
}

#[test]
fn energy_balance_and_cubature_convergence_spheres() {
    balance_and_cubature::<3>();
}
