//! Steady uniform shear flow of a moderately dense mixture: Grad's solution of the Enskog
//! equation, with the contact shift kept to all orders in the shear rate.
//!
//! The Enskog equation (3)-(4) of the paper under the flow (1): species i collides with
//! species j at contact distance σ_ij with the pair correlation χ_ij, and the partner's
//! distribution is taken at r ± σ_ij σ̂, where the flow differs by a σ_ij σ̂_y x̂. Each species
//! is closed by Grad's trial function, the one [`super::dilute_grad`] uses:
//!
//! f_i = n_i (m_i/2πT_i)^(d/2) exp(−m_i V²/2T_i) [1 + (m_i/(2 n_i T_i²)) Π_i:VV],
//!
//! with T_i the partial temperature and Π_i the traceless part of the kinetic partial pressure
//! P^k_i. The steady balance of the second moments of species i is (`docs/theory.md`, Eq. E.5)
//!
//! a (δ_kx P^k_i,yl + δ_lx P^k_i,yk) = Σ_j Λ_ij,kl,   Λ_ij = ∫ m_i VV J_ij[f_i, f_j] dV,
//!
//! and the collisional transfer (the paper's Eq. (8)) is
//!
//! P^c = Σ_ij ½(1+α_ij) m_i μ_ji σ_ij^d χ_ij n_i n_j ∫dσ̂ σ̂σ̂ ⟨Θ(σ̂·g)(σ̂·g)²⟩,
//!
//! g = V_1 − V_2 − a σ_ij σ̂_y x̂ in both. The moments Λ_ij and the transfer are linear in the
//! Π's (Grad's closure) but keep their full dependence on the shift: the velocity integrals are
//! done in closed form (erfc and exp of the shift), the σ̂ integral by a product cubature with
//! exponential convergence ([`moments`], [`sphere`]). Nothing is sampled: the solution is
//! deterministic and smooth in its parameters.
//!
//! At fixed shear rate a and partial temperatures, the traceless parts of the balances are a
//! linear system for the Π's; the traces (one energy balance per species) fix a and the
//! ratios T_i/T, found by Newton's method in (ln a, ln T_i/T_s) from the dilute Grad solution.
//! In the Boltzmann limit (χ_ij = 1, no shift, no transfer) the equations are those of
//! [`super::dilute_grad`]; at α = 1 and zero shear the trace of P^c is the Enskog equation of
//! state ([`super::enskog_compressibility`]).

mod moments;
mod sphere;

use super::{Params, k_d, mixture_temperature, numerics::solve_linear};
use crate::dim::{Dim, Dimension, Tensor};
use crate::error::{Error, Result};
use crate::mixture::Mixture;
use crate::observe::{PressureTensor, ReducedUnits, Rheology};
use moments::{PairMoments, Sym, basis_len, pair_moments, traceless};

/// Resolution of the σ̂ cubature: 48 nodes on the half circle, 12 × 24 on the quarter sphere.
/// Already level 1 (half the nodes) agrees with level 4 to 1e−6 relative in the kinetic,
/// transfer and dissipation moments at a σ_ij/√(T_i/m_i + T_j/m_j) ≈ 2.8, beyond the densest
/// states solved (test `cubature_converges_to_one_part_in_a_million`); at this level the
/// solution moves by less than 1e−9 when the level is doubled, at (α, φ) = (0.9, 0.2) and
/// (0.5, 0.4) in both dimensions (test `energy_balance_and_cubature_convergence_*`).
const CUBATURE_LEVEL: usize = 2;

/// Newton iterations before the solve gives up.
const MAX_ITERATIONS: usize = 60;

/// The steady USF state of a mixture in the Enskog–Grad theory, at the temperature unit
/// T = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct EnskogGradSolution<const D: usize> {
    /// Shear rate a of the steady state at T = 1.
    pub shear_rate: f64,
    /// a* = a/ν, ν = n σ_12^(d−1) v_0, v_0 = [2T(m_1+m_2)/(m_1m_2)]^(1/2), as in
    /// [`super::GradSolution::reduced_shear_rate`] (species 1 and the last species).
    pub reduced_shear_rate: f64,
    /// T_1/T_2 (1 for one species).
    pub temperature_ratio: f64,
    /// T_i/T.
    pub temperature_fractions: Vec<f64>,
    /// Kinetic partial pressure tensors P^k_i/(nT).
    pub kinetic_pressure: Vec<Tensor<D>>,
    /// Collisional transfer P^c/(nT) (zero in the Boltzmann limit).
    pub collisional_pressure: Tensor<D>,
    /// Cooling rate ζ at T = 1: the energy dissipated in collisions per unit time, over
    /// (d/2) n T.
    pub cooling_rate: f64,
    /// Number density n.
    pub number_density: f64,
    /// The paper's reduced units (species 1, index 0).
    pub units: ReducedUnits,
    /// Newton iterations used.
    pub iterations: usize,
    /// Largest scaled energy-balance residual at the solution (≲ 1e−12).
    pub residual: f64,
}

impl<const D: usize> EnskogGradSolution<D>
where
    Dim<D>: Dimension,
{
    /// The pressure tensor in units of nT, kinetic (summed over species) and collisional.
    pub fn reduced_pressure_tensor(&self) -> PressureTensor<D> {
        PressureTensor {
            kinetic: self
                .kinetic_pressure
                .iter()
                .fold(Tensor::ZERO, |acc, p| acc + *p),
            collisional: self.collisional_pressure,
        }
    }

    /// The state as a [`Rheology`], every field exact; kurtosis is not computed (`None`).
    pub fn rheology(&self) -> Rheology {
        let p_star = self.reduced_pressure_tensor().total();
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

/// The balance equations at one shear rate and one set of partial temperatures.
struct Balance {
    /// Π_i/n_i in the basis of [`traceless`], per species.
    distortion: Vec<[f64; 3]>,
    /// Energy-balance residual per species, over the energy it exchanges in collisions.
    residual: Vec<f64>,
    /// The pair moments, row-major s × s.
    pairs: Vec<PairMoments>,
}

/// The projection of a tensor on the traceless equations: (xx − yy)/2 and xy for disks,
/// xx − tr/3, yy − tr/3 and xy for spheres.
fn project(d: usize, t: &Sym, e: usize) -> f64 {
    if d == 2 {
        [0.5 * (t.xx - t.yy), t.xy][e]
    } else {
        let third = t.trace(3) / 3.0;
        [t.xx - third, t.yy - third, t.xy][e]
    }
}

/// The shear work a(δ_kx P_yl + δ_lx P_yk) per particle of a species with temperature `t` and
/// distortion `c`.
fn shear_work(d: usize, a: f64, t: f64, c: &[f64]) -> Sym {
    let pi = traceless(d, c);
    Sym {
        xx: 2.0 * a * pi.xy,
        yy: 0.0,
        zz: 0.0,
        xy: a * (t + pi.yy),
    }
}

fn balance(p: &Params, nodes: &[sphere::Node], a: f64, temps: &[f64]) -> Option<Balance> {
    let s = p.s;
    let d = p.d as usize;
    let nb = basis_len(d);
    let mut pairs = Vec::with_capacity(s * s);
    for i in 0..s {
        for j in 0..s {
            let shift = if p.dilute { 0.0 } else { a * p.sigma(i, j) };
            pairs.push(pair_moments(
                d,
                temps[i] / p.mass[i],
                temps[j] / p.mass[j],
                p.mu(j, i) * (1.0 + p.alpha(i, j)),
                shift,
                nodes,
            ));
        }
    }
    // Λ_i/n_i = Σ_j w_ij [K0 + g_i Σ_k c_ik K_own,k + g_j Σ_k c_jk K_partner,k], with
    // w_ij = χ_ij σ_ij^(d−1) n_j m_i and g_i = m_i/(2T_i²) from A_i = g_i Π_i/n_i.
    let weight = |i: usize, j: usize| p.chi(i, j) * p.sigma_dm1(i, j) * p.n_i(j) * p.mass[i];
    let g: Vec<f64> = (0..s)
        .map(|i| p.mass[i] / (2.0 * temps[i] * temps[i]))
        .collect();
    let n = s * nb;
    let mut matrix = vec![0.0; n * n];
    let mut rhs = vec![0.0; n];
    for i in 0..s {
        let unit = |k: usize| {
            let mut c = [0.0; 3];
            c[k] = 1.0;
            c
        };
        let work0 = shear_work(d, a, temps[i], &[0.0; 3]);
        for e in 0..nb {
            let row = i * nb + e;
            rhs[row] = project(d, &work0, e);
            for k in 0..nb {
                let work = shear_work(d, a, 0.0, &unit(k));
                matrix[row * n + i * nb + k] -= project(d, &work, e);
            }
            for j in 0..s {
                let pm = &pairs[i * s + j];
                let w = weight(i, j);
                rhs[row] -= w * project(d, &pm.kinetic, e);
                for k in 0..nb {
                    matrix[row * n + i * nb + k] += w * g[i] * project(d, &pm.kinetic_own[k], e);
                    matrix[row * n + j * nb + k] +=
                        w * g[j] * project(d, &pm.kinetic_partner[k], e);
                }
            }
        }
    }
    let solution = solve_linear(matrix, rhs)?;
    let distortion: Vec<[f64; 3]> = (0..s)
        .map(|i| {
            let mut c = [0.0; 3];
            c[..nb].copy_from_slice(&solution[i * nb..(i + 1) * nb]);
            c
        })
        .collect();
    let residual = (0..s)
        .map(|i| {
            let mut lambda = Sym::default();
            let mut exchange = 0.0;
            for j in 0..s {
                let pm = &pairs[i * s + j];
                let w = weight(i, j);
                lambda.add_scaled(w, &pm.kinetic);
                exchange += w * pm.exchange;
                for k in 0..nb {
                    lambda.add_scaled(w * g[i] * distortion[i][k], &pm.kinetic_own[k]);
                    lambda.add_scaled(w * g[j] * distortion[j][k], &pm.kinetic_partner[k]);
                }
            }
            let produced = lambda.trace(d);
            let work = shear_work(d, a, temps[i], &distortion[i]).trace(d);
            // Against the energy exchanged, which never vanishes: a ratio to |produced| + |work|
            // would saturate at ±1 where the collisional work outweighs the dissipation.
            (produced - work) / exchange
        })
        .collect::<Vec<f64>>();
    residual.iter().all(|r| r.is_finite()).then_some(Balance {
        distortion,
        residual,
        pairs,
    })
}

/// Partial temperatures T_i = e^(y_i)/Σ_j x_j e^(y_j) (T = 1), with y_(s−1) = 0.
fn temperatures(p: &Params, y: &[f64]) -> Vec<f64> {
    let raw: Vec<f64> = (0..p.s)
        .map(|i| if i + 1 < p.s { y[i].exp() } else { 1.0 })
        .collect();
    let t = mixture_temperature(p, &raw);
    raw.iter().map(|r| r / t).collect()
}

/// The residual vector at z = (ln a, y_0, …, y_(s−2)).
fn residual_at(p: &Params, nodes: &[sphere::Node], z: &[f64]) -> Option<Vec<f64>> {
    balance(p, nodes, z[0].exp(), &temperatures(p, &z[1..])).map(|b| b.residual)
}

fn norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Steady uniform shear flow of an Enskog mixture (any number of species) in Grad's
/// approximation with the contact shift to all orders in the shear rate, at T = 1.
///
/// Uses the mixture's contact values χ_ij; a mixture in the Boltzmann limit gives the dilute
/// Grad solution (no shift, no transfer). The solve starts from [`super::dilute_grad`], with
/// the shear rate scaled by the mean contact value, and refines (ln a, ln T_i/T_s) by Newton's
/// method with a finite-difference Jacobian and step halving.
///
/// Errors: an invalid mixture; all α_ij = 1 ([`Error::OutOfRange`]: elastic particles have
/// no steady shear state); no convergence, a singular moment system or a non-positive normal
/// stress ([`Error::NoConvergence`], naming where).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// // The paper's 2D state: m1/m2 = 4, α = 0.9, φ = 0.2.
/// let mix = DiscreteMixture::<2>::binary()
///     .mass_ratio(4.0)
///     .restitution(0.9)
///     .packing_fraction(0.2)
///     .build()?;
/// let eg = theory::enskog_grad_usf::<2>(&mix)?;
/// let r = eg.rheology();
/// // The energy balance (2) holds: −a P_xy = (d/2) n T ζ.
/// assert!((r.energy_balance.unwrap().mean - 1.0).abs() < 1e-10);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn enskog_grad_usf<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
) -> Result<EnskogGradSolution<D>>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    p.require_dissipation()?;
    solve_at_level::<D>(mixture, &p, CUBATURE_LEVEL)
}

/// [`enskog_grad_usf`] with the σ̂ cubature at `level`.
fn solve_at_level<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    p: &Params,
    level: usize,
) -> Result<EnskogGradSolution<D>>
where
    Dim<D>: Dimension,
{
    let p = p.clone();
    let nodes = sphere::nodes(D, level);
    let start = start_point::<D>(mixture, &p);
    let (z, iterations, residual) = newton(&p, &nodes, start)?;
    let a = z[0].exp();
    let temps = temperatures(&p, &z[1..]);
    let b = balance(&p, &nodes, a, &temps).ok_or_else(|| Error::NoConvergence {
        what: "Enskog-Grad moment equations",
        detail: format!("singular moment system at the solution a = {a:e}, T_i = {temps:?}"),
    })?;
    assemble::<D>(mixture, &p, a, temps, &b, iterations, residual)
}

/// The start of the Newton iteration: the dilute Grad temperatures and shear rate, the shear
/// rate scaled by the mean χ_ij σ_ij^(d−1) over the mean σ_ij^(d−1), since every collision
/// frequency carries χ_ij.
fn start_point<const D: usize>(mixture: &(impl Mixture<D> + ?Sized), p: &Params) -> Vec<f64>
where
    Dim<D>: Dimension,
{
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..p.s {
        for j in 0..p.s {
            let w = p.x[i] * p.x[j] * p.sigma_dm1(i, j);
            num += w * p.chi(i, j);
            den += w;
        }
    }
    let chi_mean = if den > 0.0 { num / den } else { 1.0 };
    let mut z = vec![0.0; p.s];
    match super::dilute_grad::<D>(mixture) {
        Ok(g) => {
            z[0] = (g.shear_rate * chi_mean).ln();
            let last = g.temperature_fractions[p.s - 1];
            for i in 0..p.s - 1 {
                z[i + 1] = (g.temperature_fractions[i] / last).ln();
            }
        }
        Err(_) => {
            let k = k_d::<D>();
            z[0] = (k * p.n * p.sigma_dm1(0, 0) * chi_mean).ln();
        }
    }
    z
}

/// Newton's method on the scaled residuals with a forward-difference Jacobian and step
/// halving; returns the root, the iterations and the final residual.
fn newton(p: &Params, nodes: &[sphere::Node], mut z: Vec<f64>) -> Result<(Vec<f64>, usize, f64)> {
    let dim = z.len();
    let mut f = residual_at(p, nodes, &z).ok_or_else(|| Error::NoConvergence {
        what: "Enskog-Grad USF",
        detail: format!("singular moment system at the start point {z:?}"),
    })?;
    for iteration in 0..MAX_ITERATIONS {
        let current = norm(&f);
        if current < 1e-13 {
            return Ok((z, iteration, current));
        }
        let h = 1e-7;
        let mut jac = vec![0.0; dim * dim];
        for col in 0..dim {
            let mut zp = z.clone();
            zp[col] += h;
            let fp = residual_at(p, nodes, &zp).ok_or_else(|| Error::NoConvergence {
                what: "Enskog-Grad USF",
                detail: format!("singular moment system near {z:?}"),
            })?;
            for row in 0..dim {
                jac[row * dim + col] = (fp[row] - f[row]) / h;
            }
        }
        let step = solve_linear(jac, f.iter().map(|v| -v).collect()).ok_or_else(|| {
            Error::NoConvergence {
                what: "Enskog-Grad USF",
                detail: format!("singular Jacobian at (ln a, ln T_i/T_s) = {z:?}"),
            }
        })?;
        // At most a factor e in a or in a temperature ratio per step.
        let biggest = norm(&step);
        let mut t = if biggest > 1.0 { 1.0 / biggest } else { 1.0 };
        let mut accepted = false;
        for _ in 0..40 {
            let trial: Vec<f64> = z.iter().zip(&step).map(|(z, s)| z + t * s).collect();
            if let Some(ft) = residual_at(p, nodes, &trial)
                && norm(&ft) < current
            {
                z = trial;
                f = ft;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            if current < 1e-10 {
                return Ok((z, iteration, current));
            }
            return Err(Error::NoConvergence {
                what: "Enskog-Grad USF",
                detail: format!(
                    "no Newton step reduces the energy-balance residual {current:e} at \
                     (ln a, ln T_i/T_s) = {z:?}"
                ),
            });
        }
    }
    let last = norm(&f);
    if last < 1e-10 {
        return Ok((z, MAX_ITERATIONS, last));
    }
    Err(Error::NoConvergence {
        what: "Enskog-Grad USF",
        detail: format!("residual {last:e} after {MAX_ITERATIONS} Newton iterations"),
    })
}

fn to_tensor<const D: usize>(t: &Sym) -> Tensor<D> {
    let mut out = Tensor::<D>::ZERO;
    out.0[0][0] = t.xx;
    out.0[1][1] = t.yy;
    if D == 3 {
        out.0[D - 1][D - 1] = t.zz;
    }
    out.0[0][1] = t.xy;
    out.0[1][0] = t.xy;
    out
}

fn assemble<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    p: &Params,
    a: f64,
    temps: Vec<f64>,
    b: &Balance,
    iterations: usize,
    residual: f64,
) -> Result<EnskogGradSolution<D>>
where
    Dim<D>: Dimension,
{
    let s = p.s;
    let d = D;
    let nb = basis_len(d);
    let g: Vec<f64> = (0..s)
        .map(|i| p.mass[i] / (2.0 * temps[i] * temps[i]))
        .collect();
    let mut kinetic = Vec::with_capacity(s);
    for i in 0..s {
        let pi = traceless(d, &b.distortion[i]);
        let per_particle = Sym {
            xx: temps[i] + pi.xx,
            yy: temps[i] + pi.yy,
            zz: if d == 3 { temps[i] + pi.zz } else { 0.0 },
            xy: pi.xy,
        };
        let diagonal_ok =
            per_particle.xx > 0.0 && per_particle.yy > 0.0 && (d == 2 || per_particle.zz > 0.0);
        if !(diagonal_ok && per_particle.xy.is_finite()) {
            return Err(Error::NoConvergence {
                what: "Enskog-Grad USF pressure tensor",
                detail: format!(
                    "species {i}: non-positive normal stress (P_xx, P_yy, P_zz per particle = \
                     {:e}, {:e}, {:e})",
                    per_particle.xx, per_particle.yy, per_particle.zz
                ),
            });
        }
        kinetic.push(to_tensor::<D>(&per_particle) * p.x[i]);
    }
    // P^c/(nT) and ζ from the same pair moments: per unit n, n_i n_j/n = x_i n_j.
    let mut transfer = Sym::default();
    let mut loss = 0.0;
    for i in 0..s {
        for j in 0..s {
            let pm = &b.pairs[i * s + j];
            let reduced_mass = p.mass[i] * p.mu(j, i);
            let pair = p.x[i] * p.n_i(j) * p.chi(i, j);
            let mut average = pm.transfer;
            let mut dissipated = pm.dissipation;
            for k in 0..nb {
                average.add_scaled(g[i] * b.distortion[i][k], &pm.transfer_own[k]);
                average.add_scaled(g[j] * b.distortion[j][k], &pm.transfer_partner[k]);
                dissipated += g[i] * b.distortion[i][k] * pm.dissipation_own[k]
                    + g[j] * b.distortion[j][k] * pm.dissipation_partner[k];
            }
            if !p.dilute {
                let w = 0.5 * (1.0 + p.alpha(i, j)) * reduced_mass * p.sigma_d(i, j) * pair;
                transfer.add_scaled(w, &average);
            }
            loss += pair
                * p.sigma_dm1(i, j)
                * (1.0 - p.alpha(i, j).powi(2))
                * 0.5
                * reduced_mass
                * dissipated;
        }
    }
    let cooling_rate = loss / d as f64;
    let (m1, m2) = (p.mass[0], p.mass[s - 1]);
    let freq = p.n * p.sigma(0, s - 1).powi(D as i32 - 1);
    let v0 = (2.0 * (m1 + m2) / (m1 * m2)).sqrt();
    Ok(EnskogGradSolution {
        shear_rate: a,
        reduced_shear_rate: a / (freq * v0),
        temperature_ratio: if s >= 2 { temps[0] / temps[1] } else { 1.0 },
        temperature_fractions: temps,
        kinetic_pressure: kinetic,
        collisional_pressure: to_tensor::<D>(&transfer),
        cooling_rate,
        number_density: p.n,
        units: ReducedUnits::of::<D, _>(mixture),
        iterations,
        residual,
    })
}

#[cfg(test)]
mod tests;
