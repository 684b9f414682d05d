//! Steady uniform shear flow of a dilute mixture in Grad's approximation.
//!
//! The Boltzmann limit (χ_ij = 1, no collisional transfer) of the paper's kinetic equation
//! (3)-(4) under the flow (1), solved by the method of Montanero & Garzó (Physica A 310, 17
//! (2002)) in d dimensions. Each species is a Maxwellian at its own temperature T_i times
//! [1 + (m_i/(2 n_i T_i²)) Π_i:VV], Π_i the traceless part of its pressure tensor P_i, and the
//! collisional moments are kept linear in the Π_i:
//!
//! Σ_j ∫ m_i VV J_ij dV = −p_i ζ_i I − τ_ii Π_i − τ_ij Π_j,
//!
//! with the Maxwellian partial cooling rates ζ_i at T_i and the pair rates of the theory notes
//! (their Eqs. (3.1) and §3.1). The yy and xy moment balances give Π_yy = −τ⁻¹(p_i ζ_i) and
//! P_xy = −a τ⁻¹ P_yy; the energy balance a P_i,xy = −(d/2) p_i ζ_i, the paper's Eq. (2) for
//! each species, fixes the ratios T_i/T_s and the shear rate. The linear closure gives
//! P_zz = P_yy (no second normal stress difference). All reduced quantities depend only on the
//! mass and size ratios, the mole fractions and the α_ij; the paper's μ, θ, Π of Eqs.
//! (13)-(15) pick up their φ dependence from the collision frequency ∝ n alone: θ ∝ φ⁻²,
//! μ, Π ∝ φ⁻¹.
//!
//! The equations are solved per particle (every species quantity divided by n_i), so the
//! tracer limits x_i → 0, including x_i = 0 exactly, stay well conditioned.

use super::temperatures::{Drift, scaled_difference, solve_temperatures};
use super::{Params, cooling::maxwellian_rates, k_d, log_ratio_root, numerics::solve_linear};
use crate::dim::{Dim, Dimension, Tensor};
use crate::error::{Error, Result};
use crate::mixture::Mixture;
use crate::observe::{ReducedUnits, Rheology};

/// The steady USF state of a dilute mixture in Grad's approximation, at the temperature unit
/// T = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct GradSolution<const D: usize> {
    /// Shear rate a of the steady state at T = 1 (u = a y x̂, paper Eq. (1)).
    pub shear_rate: f64,
    /// a* = a/ν with ν = n σ_12^(d−1) v_0, v_0 = [2T(m_1+m_2)/(m_1m_2)]^(1/2) (the theory
    /// notes' unit; σ_12 = σ_1 and m_2 = m_1 for one species). With three or more species
    /// "2" is the last one, so that splitting any other species in parts leaves a* alone.
    pub reduced_shear_rate: f64,
    /// T_1/T_2 of the first two species (1 for one species);
    /// [`temperature_fractions`](Self::temperature_fractions) has every species.
    pub temperature_ratio: f64,
    /// T_i/T.
    pub temperature_fractions: Vec<f64>,
    /// Partial pressure tensors P_i/(nT) (kinetic only: the Boltzmann limit has no
    /// collisional transfer).
    pub partial_pressure: Vec<Tensor<D>>,
    /// Partial cooling rates ζ_i at T = 1 (Maxwellian at T_i).
    pub partial_cooling_rates: Vec<f64>,
    /// Total cooling rate ζ = Σ_i x_i γ_i ζ_i at T = 1.
    pub cooling_rate: f64,
    /// Number density n.
    pub number_density: f64,
    /// The paper's reduced units (species 1, index 0).
    pub units: ReducedUnits,
    /// ν_0 = [8K_d/(d+2)] n σ_12^(d−1) [2T/(m_1+m_2)]^(1/2) at T = 1 (species "2" the last
    /// one, as in a*), the elastic Navier–Stokes frequency p/η_0 for identical species.
    pub nu0: f64,
    /// Number of distinct roots of the energy-balance residual found for ln(T_1/T_2) in
    /// [−40, 40] for two species (1 for one species). The solution is the root nearest
    /// equipartition; more than one root has not been seen (theory notes, §5). For three or
    /// more species 1: the root Newton's method reaches, with no scan for others.
    pub roots: usize,
}

impl<const D: usize> GradSolution<D>
where
    Dim<D>: Dimension,
{
    /// The total pressure tensor P/(nT) = Σ_i P_i/(nT).
    pub fn pressure(&self) -> Tensor<D> {
        self.partial_pressure
            .iter()
            .fold(Tensor::ZERO, |acc, p| acc + *p)
    }

    /// a/ν_0, the usual one-component reduced shear rate for identical species.
    pub fn shear_rate_over_nu0(&self) -> f64 {
        self.shear_rate / self.nu0
    }

    /// The non-Newtonian shear viscosity η* = −P*_xy/a* (P* = P/(nT), a* = a/ν).
    pub fn reduced_viscosity(&self) -> f64 {
        -self.pressure().get(0, 1) / self.reduced_shear_rate
    }

    /// The state as a [`Rheology`], every field exact; kurtosis is not computed (`None`),
    /// and p/(nT) = 1 in the Boltzmann limit.
    pub fn rheology(&self) -> Rheology {
        let p_star = self.pressure();
        let p_red = p_star.trace() / D as f64;
        super::SteadyShear {
            dimension: D,
            number_density: self.number_density,
            shear_rate: self.shear_rate,
            units: &self.units,
            temperature_ratio: self.temperature_ratio,
            temperature_fractions: &self.temperature_fractions,
            cooling_rate: self.cooling_rate,
            compressibility: p_red,
            shear_stress: self.number_density * p_star.get(0, 1),
            normal_stress_differences: (
                (p_star.get(0, 0) - p_star.get(1, 1)) / p_red,
                (D == 3).then(|| (p_star.get(1, 1) - p_star.get(D - 1, D - 1)) / p_red),
            ),
        }
        .rheology()
    }
}

/// Per-particle linear problem at fixed partial temperatures.
struct Moments {
    /// L_i = T_i ζ_i.
    loss: Vec<f64>,
    /// π_i = Π_i,yy/n_i.
    pi_yy: Vec<f64>,
    /// ξ_i = −P_i,xy/(a n_i).
    xi: Vec<f64>,
    /// Maxwellian partial cooling rates ζ_i.
    zeta: Vec<f64>,
}

/// The per-particle collision matrix M (M_ii = τ_ii, M_ij = τ_ij n_j/n_i) at the given
/// temperatures, Boltzmann limit.
fn collision_matrix(p: &Params, k: f64, temps: &[f64]) -> Vec<f64> {
    let s = p.s;
    let d = p.d;
    let a_d = 2.0 * k / (d * (d + 2.0));
    let c = core::f64::consts::SQRT_2 * a_d;
    let mut m = vec![0.0; s * s];
    for i in 0..s {
        let wi = temps[i] / p.mass[i];
        for j in 0..s {
            let wj = temps[j] / p.mass[j];
            let sum = wi + wj;
            let one_plus = 1.0 + p.alpha(i, j);
            let lambda = p.mu(j, i) * one_plus;
            let root = sum.sqrt();
            // ν_ij: relaxation of Π_i by i–j collisions.
            let nu = c
                * p.n_i(j)
                * p.sigma_dm1(i, j)
                * lambda
                * ((2.0 * d + 6.0) * wi + (2.0 * d + 4.0) * wj - 3.0 * lambda * sum)
                / root;
            // ν′_ij/n_i: transfer from Π_j to species i.
            let nu_prime_per_ni =
                c * p.sigma_dm1(i, j) * p.mu(i, j) * one_plus * (3.0 * lambda * sum - 2.0 * wi)
                    / root;
            m[i * s + i] += nu;
            m[i * s + j] -= p.n_i(j) * nu_prime_per_ni;
        }
    }
    m
}

fn moments(p: &Params, k: f64, temps: &[f64]) -> Option<Moments> {
    let zeta = maxwellian_rates(p, k, temps);
    let loss: Vec<f64> = temps.iter().zip(&zeta).map(|(t, z)| t * z).collect();
    let m = collision_matrix(p, k, temps);
    let pi_yy = solve_linear(m.clone(), loss.iter().map(|l| -l).collect())?;
    let q: Vec<f64> = temps.iter().zip(&pi_yy).map(|(t, pi)| t + pi).collect();
    let xi = solve_linear(m, q)?;
    Some(Moments {
        loss,
        pi_yy,
        xi,
        zeta,
    })
}

/// Steady uniform shear flow of a dilute (Boltzmann) mixture of any number of species in
/// Grad's approximation, at T = 1.
///
/// The mixture's number density sets the collision frequency; its contact values are not used
/// (this is the χ_ij = 1 limit whatever the contact model). The partial temperatures make the
/// scaled energy-balance residuals ξ_i L_s − ξ_s L_i vanish (ξ_i = −P_i,xy/(a n_i), L_i =
/// T_i ζ_i). For two species that is the root in ln(T_1/T_2) ∈ [−40, 40] nearest
/// equipartition, bracketed on a grid and refined by Brent's method; every refined root is
/// re-checked, so a sign change across a singular collision matrix is not taken for a root,
/// and the number of roots is reported in [`GradSolution::roots`]. Three or more species are
/// solved by damped Newton in ln(T_i/T_s) from equipartition, with a pseudo-time relaxation
/// of the energy balances as a second start.
///
/// Errors: an invalid mixture; all α_ij = 1 ([`Error::OutOfRange`]: elastic particles have
/// no steady shear state); no root (the detail says where the moment equations are singular,
/// if anywhere), or a root with a* ≤ 0 or a non-positive normal stress
/// ([`Error::NoConvergence`]).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// let mix = DiscreteMixture::<2>::binary()
///     .mass_ratio(4.0)
///     .restitution(0.9)
///     .packing_fraction(0.05)
///     .boltzmann()
///     .build()?;
/// let grad = theory::dilute_grad::<2>(&mix)?;
/// assert!((grad.reduced_shear_rate - 0.4965577).abs() < 1e-7);
/// assert!((grad.temperature_ratio - 1.2487830).abs() < 1e-7);
/// let theta = grad.rheology().reduced_temperature.unwrap().mean;
/// assert!((theta - 100.06915).abs() < 5e-6);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn dilute_grad<const D: usize>(mixture: &(impl Mixture<D> + ?Sized)) -> Result<GradSolution<D>>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?.boltzmann();
    p.require_dissipation()?;
    let k = k_d::<D>();
    let (temps, roots) = match p.s {
        1 => (vec![1.0], 1),
        2 => {
            let mut residual = |s: f64| match moments(&p, k, &p.binary_temperatures(s)) {
                Some(mo) => {
                    let u = mo.xi[0] * mo.loss[1];
                    let v = mo.xi[1] * mo.loss[0];
                    (u - v) / (u.abs() + v.abs())
                }
                None => f64::NAN,
            };
            let root = log_ratio_root(
                "Grad USF temperature ratio (energy balance per species)",
                &mut residual,
            )?;
            (p.binary_temperatures(root.s), root.roots)
        }
        s => {
            let last = s - 1;
            let mut residual = |t: &[f64]| {
                let mo = moments(&p, k, t)?;
                Some(
                    (0..last)
                        .map(|i| {
                            scaled_difference(mo.xi[i] * mo.loss[last], mo.xi[last] * mo.loss[i])
                        })
                        .collect(),
                )
            };
            let temps = solve_temperatures(
                "Grad USF temperatures (energy balance per species)",
                &p.x,
                &vec![1.0; s],
                Drift::Rises,
                &mut residual,
            )?;
            (temps, 1)
        }
    };
    let mo = moments(&p, k, &temps).ok_or_else(|| Error::NoConvergence {
        what: "Grad USF moment equations",
        detail: format!("singular collision matrix at T_i = {temps:?}"),
    })?;
    let d = p.d;
    let loss: f64 = (0..p.s).map(|i| p.x[i] * mo.loss[i]).sum();
    let visc: f64 = (0..p.s).map(|i| p.x[i] * mo.xi[i]).sum();
    let a2 = 0.5 * d * loss / visc;
    if !(a2.is_finite() && a2 > 0.0) {
        return Err(Error::NoConvergence {
            what: "Grad USF shear rate",
            detail: format!("a^2 = {a2:e} at T_i/T = {temps:?}"),
        });
    }
    let a = a2.sqrt();
    let mut partial = Vec::with_capacity(p.s);
    for i in 0..p.s {
        let xx = p.x[i] * (temps[i] - (d - 1.0) * mo.pi_yy[i]);
        let yy = p.x[i] * (temps[i] + mo.pi_yy[i]);
        let xy = -a * p.x[i] * mo.xi[i];
        let per_particle_yy = temps[i] + mo.pi_yy[i];
        let per_particle_xx = temps[i] - (d - 1.0) * mo.pi_yy[i];
        if !(per_particle_yy > 0.0 && per_particle_xx > 0.0 && xy.is_finite()) {
            return Err(Error::NoConvergence {
                what: "Grad USF pressure tensor",
                detail: format!(
                    "species {i}: non-positive normal stress (P_xx, P_yy per particle = \
                     {per_particle_xx:e}, {per_particle_yy:e})"
                ),
            });
        }
        let mut t = Tensor::<D>::ZERO;
        t.0[0][0] = xx;
        for kk in 1..D {
            t.0[kk][kk] = yy;
        }
        t.0[0][1] = xy;
        t.0[1][0] = xy;
        partial.push(t);
    }
    let (m1, m2) = (p.mass[0], p.mass[p.s - 1]);
    let sigma12 = p.sigma(0, p.s - 1);
    let freq = p.n * sigma12.powi(D as i32 - 1);
    let v0 = (2.0 * (m1 + m2) / (m1 * m2)).sqrt();
    let nu0 = 8.0 * k / (d + 2.0) * freq * (2.0 / (m1 + m2)).sqrt();
    Ok(GradSolution {
        shear_rate: a,
        reduced_shear_rate: a / (freq * v0),
        temperature_ratio: if p.s >= 2 { temps[0] / temps[1] } else { 1.0 },
        cooling_rate: (0..p.s).map(|i| p.x[i] * mo.loss[i]).sum(),
        partial_cooling_rates: mo.zeta,
        temperature_fractions: temps,
        partial_pressure: partial,
        number_density: p.n,
        units: ReducedUnits::of::<D, _>(mixture),
        nu0,
        roots,
    })
}

#[cfg(test)]
mod tests {
    //! Monte Carlo evaluation of the Grad collision moments, independent of the closed forms.
    use super::*;
    use crate::dim::Vector;
    use crate::mixture::DiscreteMixture;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    /// ∫ m_i V_x V_y J_ij dV per n_i n_j σ_ij^(d−1), by sampling V_1 ~ Maxwellian(T_i),
    /// V_2 ~ Maxwellian(T_j) and σ̂ uniform, with the Grad weight of an xy perturbation on
    /// particle 1 (`on_partner = false`) or on particle 2, and the energy moment.
    fn mc<const D: usize>(
        mi: f64,
        mj: f64,
        ti: f64,
        tj: f64,
        alpha: f64,
        on_partner: bool,
        samples: usize,
    ) -> ([f64; 2], [f64; 2])
    where
        Dim<D>: Dimension,
    {
        let mut rng = Pcg64::seed_from_u64(7);
        let mu_ji = mj / (mi + mj);
        let (si, sj) = ((ti / mi).sqrt(), (tj / mj).sqrt());
        let (mut xy, mut energy, mut xy2, mut energy2) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..samples {
            let v1 = Dim::<D>::random_gaussian(&mut rng) * si;
            let v2 = Dim::<D>::random_gaussian(&mut rng) * sj;
            let n = Dim::<D>::random_unit(&mut rng);
            let g = v1 - v2;
            let gn = n.dot(g);
            if gn <= 0.0 {
                continue;
            }
            let v1p = v1 - n * (mu_ji * (1.0 + alpha) * gn);
            // Grad weight for Π_xy: (m/(2 n T²)) 2 Π_xy V_x V_y, per unit Π_xy/n.
            let weight = if on_partner {
                mj * v2[0] * v2[1] / (tj * tj)
            } else {
                mi * v1[0] * v1[1] / (ti * ti)
            };
            let term = gn * weight * mi * (v1p[0] * v1p[1] - v1[0] * v1[1]);
            xy += term;
            xy2 += term * term;
            let de = gn * mi * (v1p.length_squared() - v1.length_squared());
            energy += de;
            energy2 += de * de;
        }
        let m = samples as f64;
        let solid = Dim::<D>::SOLID_ANGLE / m;
        let se = |sum: f64, sum2: f64| {
            Dim::<D>::SOLID_ANGLE * ((sum2 / m - (sum / m).powi(2)) / m).sqrt()
        };
        (
            [xy * solid, se(xy, xy2)],
            [energy * solid, se(energy, energy2)],
        )
    }

    fn check<const D: usize>()
    where
        Dim<D>: Dimension,
    {
        let (m1, m2, t1, t2, alpha) = (1.0, 0.3, 1.4, 0.7, 0.7);
        // Species 1 as a tracer (n_1 = 0) in species 2 at n_2 = 1: then M_11 = ν_12,
        // M_12 = −ν′_12/n_1 and ζ_1 = ζ_12, each per unit n_2 σ_12^(d−1).
        let mix = DiscreteMixture::<D>::builder()
            .species(m1, 1.0, 0.0)
            .species(m2, 1.0, 1.0)
            .restitution(alpha)
            .number_density(1.0)
            .boltzmann()
            .build()
            .unwrap();
        let p = Params::of::<D, _>(&mix).unwrap();
        let k = k_d::<D>();
        let temps = [t1, t2];
        let m = collision_matrix(&p, k, &temps);
        let zeta = maxwellian_rates(&p, k, &temps);
        let samples = 4_000_000;
        let (self_xy, energy) = mc::<D>(m1, m2, t1, t2, alpha, false, samples);
        let (cross_xy, _) = mc::<D>(m1, m2, t1, t2, alpha, true, samples);
        let d = D as f64;
        // Agreement within four standard errors of the sampling (a 2e8-sample run agrees
        // within 1.7 standard errors in both dimensions).
        let agree = |[mean, se]: [f64; 2], exact: f64, what: &str| {
            assert!(
                (mean - exact).abs() < 4.0 * se,
                "D = {D}, {what}: Monte Carlo {mean} ± {se}, closed form {exact}"
            );
        };
        // ∫ m_1 V² J_12 dV = −d n_1 T_1 ζ_12.
        agree(energy, -d * t1 * zeta[0], "energy moment (zeta_12)");
        // The Π_1 term is −ν_12 Π_1,xy; the Π_2 term is +ν′_12 Π_2,xy.
        agree(self_xy, -m[0], "nu_12");
        agree(cross_xy, -m[1], "nu'_12");
    }

    #[test]
    fn collision_rates_match_monte_carlo_disks() {
        check::<2>();
    }

    #[test]
    fn collision_rates_match_monte_carlo_spheres() {
        check::<3>();
    }
}
