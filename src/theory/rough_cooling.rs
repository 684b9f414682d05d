//! Homogeneous cooling state (HCS) of a mixture of rough inelastic hard disks or spheres.
//!
//! The collision rule is [`RoughInelastic`] (Lun, J. Fluid Mech. 233, 539 (1991)): with σ̂
//! from particle 1 (species i) to particle 2 (species j), g = v₁ − v₂ and the slip of the
//! contact points g_c = g + (σ_i/2) ω₁ × σ̂ + (σ_j/2) ω₂ × σ̂, particle 1 receives
//!
//! J = −κⁿ_ij g_n σ̂ − κᵗ_ij g_ct,  κⁿ_ij = m_ij (1 + α_ij),  κᵗ_ij = M_t,ij (1 + β_ij),
//!
//! with g_ct the part of g_c perpendicular to σ̂, m_ij the reduced mass and
//! 1/M_t,ij = 1/m_ij + 1/(q_i m_i) + 1/(q_j m_j) (moment of inertia I_i = q_i m_i (σ_i/2)²).
//! The energy of particle 1 changes by ΔE_tr = J·v₁ + |J|²/(2m_i) and
//! ΔE_rot = J·w₁ + |J_t|²/(2 q_i m_i), w₁ = (σ_i/2) ω₁ × σ̂.
//!
//! In the Maxwellian approximation every species has Maxwellian velocities at its
//! translational temperature T_i and Maxwellian spins at its rotational temperature R_i
//! (T_rot,i), uncorrelated, and pairs meet with the Enskog contact values χ_ij. The
//! tangential vector w₁ is then Gaussian with variance R_i/(q_i m_i) in each of the d − 1
//! directions perpendicular to σ̂. An i–j collision happens at the rate
//! ν_ij = n_j χ_ij σ_ij^(d−1) S_d √(G_ij/(2π)), and averaged over collisions (weight g_n
//! for g_n > 0: ⟨g_n²⟩ = 2G, ⟨|g_t|²⟩ = (d−1)G, ⟨|w|²⟩ = (d−1)W)
//!
//! (d/2) dT_i/dt = Σ_j ν_ij [−(T_i/m_i)(2κⁿ + (d−1)κᵗ) + (2κⁿ² + (d−1)κᵗ²) G/(2m_i)
//!                 + (d−1) κᵗ² W/(2m_i)],
//!
//! (d_r/2) dR_i/dt = Σ_j ν_ij (d−1) κᵗ [−R_i/(q_i m_i) + κᵗ (G + W)/(2 q_i m_i)],
//!
//! G_ij = T_i/m_i + T_j/m_j, W_ij = R_i/(q_i m_i) + R_j/(q_j m_j), with d_r = 1 rotational
//! degree of freedom for disks (spin about ẑ) and 3 for spheres. At β_ij = −1 (κᵗ = 0) the
//! first line is the smooth Maxwellian rate of [`super::cooling_state`]. The same
//! approximation for one species is Huthmann & Zippelius, Phys. Rev. E 56, R6275 (1997)
//! (spheres) and Luding, Huthmann, McNamara & Zippelius, Phys. Rev. E 58, 3416 (1998)
//! (disks and spheres); for mixtures of spheres, Santos, Kremer & Garzó, Prog. Theor. Phys.
//! Suppl. 184, 31 (2010).
//!
//! In the HCS all 2s temperatures decay at one rate, dT_i/dt = −ζ T_i and dR_i/dt = −ζ R_i,
//! so ζ is also the energy dissipated per volume and time over the energy density
//! Σ_i n_i (d T_i + d_r R_i)/2. One species of spheres has the closed form (Huthmann &
//! Zippelius) dT/dt = (4ν/3)(−A T + B R), dR/dt = (4ν/3)(B T − C R), ν = 4√π n χ σ² √(T/m),
//!
//! η = q(1+β)/(2(1+q)), A = (1−α²)/4 + η(1−η), B = η²/q, C = (η/q)(1 − η/q),
//! R/T = [(A − C) + √((A − C)² + 4B²)]/(2B),
//!
//! and one species of disks dT/dt = ν(−A₂ T + B R), dR/dt = 2ν(B T − C R),
//! ν = 2√π n χ σ √(T/m), A₂ = (1−α²)/2 + η(1−η), so
//! R/T = [(A₂ − 2C) + √((A₂ − 2C)² + 8B²)]/(2B). Elastic perfectly rough particles
//! (α = β = 1) keep equipartition, R/T = 1, ζ = 0.
//!
//! The right-hand sides are A(T) Y for Y = (T_1, …, T_s, R_1, …, R_s), with A depending on
//! the translational temperatures only through √G_ij and non-negative off its diagonal, so
//! the HCS is the eigenvector of A(T) with positive entries (Perron–Frobenius). It is found by
//! shifted inverse iteration (the shift the largest rate F_k/Y_k, an upper bound of that
//! eigenvalue) and polished by Newton's method in ln Y to a spread of the rates F_k/Y_k of
//! 1e−13 ζ, or to their rounding. Newton starts from equipartition, so where the equations
//! have several positive solutions it returns the one that iteration reaches.
//!
//! The smooth limit is singular. As β → −1 the spins lose their energy at a rate ∝ (1 + β)
//! but feed translation only ∝ (1 + β)², so in the HCS R/T grows like (1 + β)⁻² (one species:
//! (1 − α²)(1 + q)²/(q (1 + β)²) for spheres, twice that for disks) and ζ* falls to zero like
//! (1 + β): the translational state is carried by a slowly draining rotational reservoir and
//! does not tend to the smooth HCS, whose cooling rate is the limit of the translational
//! rates alone.
//! At β = −1 exactly the spins decouple and keep their energy, there is no common rate, and
//! [`rough_cooling_state`] refuses a species without a rough partner.

use super::Params;
use super::numerics::solve_linear;
use crate::collision::{EnskogCollision, RoughInelastic};
use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::mixture::{Mixture, reduced_mass};

/// The homogeneous cooling state of a rough mixture in the Maxwellian approximation, at the
/// translational temperature unit T_tr = Σ x_i T_tr,i = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughCoolingState {
    /// Dimension d.
    pub dimension: usize,
    /// Number density n.
    pub number_density: f64,
    /// m_1 (species index 0), the mass unit.
    pub reference_mass: f64,
    /// σ_1, the length unit.
    pub reference_diameter: f64,
    /// T_tr,i/T_tr per species.
    pub temperature_fractions: Vec<f64>,
    /// T_rot,i/T_tr,i per species.
    pub rotational_temperature_ratios: Vec<f64>,
    /// T_rot/T_tr = Σ x_i T_rot,i / Σ x_i T_tr,i.
    pub rotational_temperature: f64,
    /// ζ = −d ln T/dt at T_tr = 1, the rate at which every temperature decays: the
    /// dissipation per volume and time over the translational and rotational energy density.
    pub cooling_rate: f64,
    /// p/(n T_tr), the Enskog equation of state at the partial temperatures (the collisional
    /// transfer of isotropic states carries no tangential part on average).
    pub compressibility: f64,
}

impl RoughCoolingState {
    /// The state as a [`crate::Rheology`] with zero errors, in the units the simulations
    /// report: the reduced cooling rate of Eq. (10), which divides the dissipation by the
    /// translational energy alone, ζ (1 + (d_rot/d) T_rot/T_tr); the rotational ratios; mean
    /// spins of zero; the shear-dependent fields `None`.
    pub fn rheology(&self) -> crate::Rheology {
        use crate::observe::Estimate;
        let d = self.dimension as f64;
        let d_rot = crate::collision::rotational_dof(self.dimension) as f64;
        let translational =
            self.reduced_cooling_rate() * (1.0 + d_rot / d * self.rotational_temperature);
        let s = self.temperature_fractions.len();
        let exact = |v: &[f64]| v.iter().map(|&x| Estimate::exact(x)).collect::<Vec<_>>();
        crate::Rheology {
            shear_rate: 0.0,
            reduced_viscosity: None,
            reduced_temperature: None,
            reduced_pressure: None,
            reduced_shear_rate: Estimate::exact(0.0),
            temperature_ratio: Estimate::exact(if s >= 2 {
                self.temperature_fractions[0] / self.temperature_fractions[1]
            } else {
                1.0
            }),
            temperature_fractions: exact(&self.temperature_fractions),
            compressibility: Estimate::exact(self.compressibility),
            reduced_cooling_rate: Estimate::exact(translational),
            first_normal_stress_difference: Estimate::exact(0.0),
            second_normal_stress_difference: (self.dimension == 3).then(|| Estimate::exact(0.0)),
            kurtosis: vec![None; s],
            energy_balance: None,
            rotational_temperature_ratios: exact(&self.rotational_temperature_ratios),
            mean_spins: vec![Estimate::exact(0.0); s],
        }
    }

    /// ζ/(n σ_1^(d−1) √(T_tr/m_1)).
    pub fn reduced_cooling_rate(&self) -> f64 {
        self.cooling_rate
            / (self.number_density
                * self.reference_diameter.powi(self.dimension as i32 - 1)
                * (1.0 / self.reference_mass).sqrt())
    }
}

/// Relative spread of the rates F_k/Y_k accepted as one common rate.
const TOLERANCE: f64 = 1e-13;
/// Shifted inverse iterations before Newton's method takes over.
const INVERSE_ITERATIONS: usize = 200;
/// Relative spread at which inverse iteration hands over to Newton's method.
const HANDOVER: f64 = 1e-6;
/// Newton iterations.
const NEWTON_ITERATIONS: usize = 60;

/// The per-pair constants of the Maxwellian production rates, and the state vector's layout:
/// Y = (T_1, …, T_s) followed, with spins, by (R_1, …, R_s).
#[derive(Debug, Clone)]
struct ProductionRates {
    s: usize,
    /// Dimension d.
    d: f64,
    /// Tangential dimensions d − 1.
    dt: f64,
    /// Rotational degrees of freedom d_r: 1 for disks, 3 for spheres.
    dr: f64,
    mass: Vec<f64>,
    /// q_i.
    q: Vec<f64>,
    /// n_i.
    density: Vec<f64>,
    /// n_j χ_ij σ_ij^(d−1) S_d/√(2π), so that ν_ij = freq_ij √G_ij.
    freq: Vec<f64>,
    /// κⁿ_ij = m_ij (1 + α_ij).
    kn: Vec<f64>,
    /// κᵗ_ij = M_t,ij (1 + β_ij).
    kt: Vec<f64>,
    /// Whether Y carries the rotational temperatures; without, only the translational rows
    /// (exact where every κᵗ = 0).
    spins: bool,
}

impl ProductionRates {
    fn new(p: &Params, rule: &RoughInelastic, spins: bool) -> Self {
        let s = p.s;
        let root_2pi = (2.0 * core::f64::consts::PI).sqrt();
        let mut freq = Vec::with_capacity(s * s);
        let mut kn = Vec::with_capacity(s * s);
        let mut kt = Vec::with_capacity(s * s);
        for i in 0..s {
            for j in 0..s {
                freq.push(p.n_i(j) * p.chi(i, j) * p.sigma_dm1(i, j) * p.solid_angle / root_2pi);
                kn.push(reduced_mass(p.mass[i], p.mass[j]) * (1.0 + p.alpha(i, j)));
                kt.push(rule.tangential_mass(i, j) * (1.0 + rule.tangential_restitution(i, j)));
            }
        }
        Self {
            s,
            d: p.d,
            dt: p.d - 1.0,
            dr: if p.d == 2.0 { 1.0 } else { 3.0 },
            mass: p.mass.clone(),
            q: (0..s).map(|i| rule.reduced_inertia(i)).collect(),
            density: (0..s).map(|i| p.n_i(i)).collect(),
            freq,
            kn,
            kt,
            spins,
        }
    }

    /// Length of Y.
    fn len(&self) -> usize {
        if self.spins { 2 * self.s } else { self.s }
    }

    /// The energy density per unit of each entry of Y: n_i d/2 and n_i d_r/2.
    fn energy_weights(&self) -> Vec<f64> {
        let mut e: Vec<f64> = self.density.iter().map(|n| 0.5 * self.d * n).collect();
        if self.spins {
            e.extend(self.density.iter().map(|n| 0.5 * self.dr * n));
        }
        e
    }

    /// The matrix A(Y) (row-major, len × len) with dY/dt = A(Y) Y, and N(Y) with
    /// ∂(dY/dt)/∂Y = A + N, the part that comes from the collision rates ν_ij ∝ √G_ij.
    fn linearise(&self, y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let s = self.s;
        let n = self.len();
        let mut a = vec![0.0; n * n];
        let mut nu_part = vec![0.0; n * n];
        let (d, dt, dr) = (self.d, self.dt, self.dr);
        for i in 0..s {
            let (mi, qi) = (self.mass[i], self.q[i]);
            for j in 0..s {
                let (mj, qj) = (self.mass[j], self.q[j]);
                let g = y[i] / mi + y[j] / mj;
                let nu = self.freq[i * s + j] * g.sqrt();
                let (kn, kt) = (self.kn[i * s + j], self.kt[i * s + j]);
                let mut push = |row: usize, entries: &[(usize, f64)]| {
                    let mut f = 0.0;
                    for &(col, v) in entries {
                        a[row * n + col] += v;
                        f += v * y[col];
                    }
                    // ∂√G/∂T_i = √G/(2G m_i), ∂√G/∂T_j = √G/(2G m_j).
                    nu_part[row * n + i] += f / (2.0 * g * mi);
                    nu_part[row * n + j] += f / (2.0 * g * mj);
                };
                let ct = 2.0 / d * nu;
                let normal_and_slip = 2.0 * kn * kn + dt * kt * kt;
                let mut row = vec![
                    (
                        i,
                        ct * (-(2.0 * kn + dt * kt) / mi + normal_and_slip / (2.0 * mi * mi)),
                    ),
                    (j, ct * normal_and_slip / (2.0 * mi * mj)),
                ];
                if self.spins {
                    let spin_feed = ct * dt * kt * kt / (2.0 * mi);
                    row.push((s + i, spin_feed / (qi * mi)));
                    row.push((s + j, spin_feed / (qj * mj)));
                }
                push(i, &row);
                if self.spins {
                    let cr = 2.0 / dr * nu * dt * kt / (qi * mi);
                    let half_kt = 0.5 * kt;
                    push(
                        s + i,
                        &[
                            (s + i, cr * (half_kt / (qi * mi) - 1.0)),
                            (s + j, cr * half_kt / (qj * mj)),
                            (i, cr * half_kt / mi),
                            (j, cr * half_kt / mj),
                        ],
                    );
                }
            }
        }
        (a, nu_part)
    }

    /// The energy dissipated per volume and time, from the loss of one collision
    /// (1 − α²) m_ij g_n²/2 + (1 − β²) M_t |g_ct|²/2 averaged over collisions, each counted
    /// once: ½ Σ_ij n_i ν_ij [(1 − α²) m_ij G + (1 − β²) M_t (d−1)(G + W)/2].
    #[cfg(test)]
    fn dissipation(&self, p: &Params, rule: &RoughInelastic, y: &[f64]) -> f64 {
        let s = self.s;
        let mut total = 0.0;
        for i in 0..s {
            for j in 0..s {
                let g = y[i] / p.mass[i] + y[j] / p.mass[j];
                let w = if self.spins {
                    y[s + i] / (self.q[i] * p.mass[i]) + y[s + j] / (self.q[j] * p.mass[j])
                } else {
                    0.0
                };
                let nu = self.freq[i * s + j] * g.sqrt();
                let alpha = p.alpha(i, j);
                let beta = rule.tangential_restitution(i, j);
                let normal = (1.0 - alpha * alpha) * reduced_mass(p.mass[i], p.mass[j]) * g;
                let slip = (1.0 - beta * beta) * rule.tangential_mass(i, j) * self.dt * (g + w);
                total += 0.5 * p.n_i(i) * nu * (normal + 0.5 * slip);
            }
        }
        total
    }
}

/// The rates F_k/Y_k of a state, with the scale of the terms summed into each (the rounding
/// floor of the rate).
fn rates_of(a: &[f64], y: &[f64]) -> (Vec<f64>, f64) {
    let n = y.len();
    let mut floor = 0.0f64;
    let rho = (0..n)
        .map(|k| {
            let (mut f, mut size) = (0.0, 0.0);
            for l in 0..n {
                let term = a[k * n + l] * y[l];
                f += term;
                size += term.abs();
            }
            floor = floor.max(size / y[k]);
            f / y[k]
        })
        .collect();
    (rho, floor)
}

/// The HCS being sought: Y, its rates and how far they are from one common rate.
struct Iterate {
    y: Vec<f64>,
    rho: Vec<f64>,
    /// The energy-weighted rate Σ e_k F_k / Σ e_k Y_k = d ln E/dt.
    lambda: f64,
    /// max_k F_k/Y_k − min_k F_k/Y_k.
    spread: f64,
    /// The spread accepted as converged.
    tolerance: f64,
    a: Vec<f64>,
    nu_part: Vec<f64>,
}

impl Iterate {
    fn at(rates: &ProductionRates, weights: &[f64], y: Vec<f64>) -> Self {
        let (a, nu_part) = rates.linearise(&y);
        let (rho, floor) = rates_of(&a, &y);
        let (max, min) = rho
            .iter()
            .fold((f64::NEG_INFINITY, f64::INFINITY), |(hi, lo), &r| {
                (hi.max(r), lo.min(r))
            });
        let energy: f64 = weights.iter().zip(&y).map(|(e, y)| e * y).sum();
        let lambda = weights
            .iter()
            .zip(&y)
            .zip(&rho)
            .map(|((e, y), r)| e * y * r)
            .sum::<f64>()
            / energy;
        Self {
            spread: max - min,
            tolerance: TOLERANCE * lambda.abs() + 4.0 * f64::EPSILON * floor,
            y,
            rho,
            lambda,
            a,
            nu_part,
        }
    }

    fn converged(&self) -> bool {
        self.spread <= self.tolerance
    }

    fn is_finite(&self) -> bool {
        self.spread.is_finite() && self.lambda.is_finite()
    }
}

/// Scales Y to Σ x_i T_i = 1.
fn normalise(y: &mut [f64], x: &[f64]) {
    let t: f64 = x.iter().zip(y.iter()).map(|(x, t)| x * t).sum();
    y.iter_mut().for_each(|v| *v /= t);
}

/// The HCS of the production rates: Y with Σ x_i T_i = 1 and the common rate λ = −ζ.
fn solve_hcs(rates: &ProductionRates, x: &[f64]) -> Result<(Vec<f64>, f64)> {
    let n = rates.len();
    let weights = rates.energy_weights();
    let mut it = Iterate::at(rates, &weights, vec![1.0; n]);
    // Shifted inverse iteration: with μ above the largest eigenvalue of the scaled matrix
    // Ã_kl = A_kl Y_l/Y_k (the largest row sum F_k/Y_k bounds it), (μ − Ã)⁻¹ is positive and
    // its dominant eigenvector is the HCS.
    for _ in 0..INVERSE_ITERATIONS {
        let scale = it.rho.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        if !it.is_finite() || it.converged() || it.spread <= HANDOVER * scale {
            break;
        }
        let mu = it.rho.iter().fold(f64::NEG_INFINITY, |m, &r| m.max(r)) + 1e-3 * it.spread;
        let mut m = vec![0.0; n * n];
        for k in 0..n {
            for l in 0..n {
                m[k * n + l] = -it.a[k * n + l] * it.y[l] / it.y[k];
            }
            m[k * n + k] += mu;
        }
        let Some(z) = solve_linear(m, vec![1.0; n]) else {
            break;
        };
        if !z.iter().all(|v| v.is_finite() && *v > 0.0) {
            break;
        }
        let mut y: Vec<f64> = it.y.iter().zip(&z).map(|(y, z)| y * z).collect();
        normalise(&mut y, x);
        it = Iterate::at(rates, &weights, y);
    }
    // Newton's method on ln Y and λ: F_k/Y_k = λ for every k, Σ x_i T_i = 1.
    for _ in 0..NEWTON_ITERATIONS {
        if !it.is_finite() {
            break;
        }
        if it.converged() {
            return Ok((it.y, it.lambda));
        }
        let m = n + 1;
        let mut jac = vec![0.0; m * m];
        let mut rhs = vec![0.0; m];
        for k in 0..n {
            for l in 0..n {
                jac[k * m + l] = (it.a[k * n + l] + it.nu_part[k * n + l]) * it.y[l] / it.y[k];
            }
            jac[k * m + k] -= it.rho[k];
            jac[k * m + n] = -1.0;
            rhs[k] = it.lambda - it.rho[k];
        }
        for i in 0..rates.s {
            jac[n * m + i] = x[i] * it.y[i];
        }
        let Some(step) = solve_linear(jac, rhs) else {
            break;
        };
        let largest = step[..n].iter().fold(0.0f64, |v, s| v.max(s.abs()));
        let mut t = if largest > 4.0 { 4.0 / largest } else { 1.0 };
        let mut next = None;
        for _ in 0..40 {
            let mut y: Vec<f64> =
                it.y.iter()
                    .zip(&step)
                    .map(|(y, du)| y * (t * du).exp())
                    .collect();
            normalise(&mut y, x);
            let trial = Iterate::at(rates, &weights, y);
            if trial.is_finite() && trial.spread < it.spread {
                next = Some(trial);
                break;
            }
            t *= 0.5;
        }
        match next {
            Some(trial) => it = trial,
            // No step lowers the spread: accept it where it is down to rounding.
            None if it.spread <= 1e3 * it.tolerance => return Ok((it.y, it.lambda)),
            None => break,
        }
    }
    if it.is_finite() && it.converged() {
        return Ok((it.y, it.lambda));
    }
    Err(Error::NoConvergence {
        what: "rough HCS temperatures (one decay rate for every T_tr,i and T_rot,i)",
        detail: format!(
            "rates F_k/Y_k spread by {:e} (accepted {:e}) at Y = {:?}",
            it.spread, it.tolerance, it.y
        ),
    })
}

/// Reads the mixture and checks the rule against it.
fn setup<const D: usize, M: Mixture<D> + ?Sized>(
    mixture: &M,
    rule: &RoughInelastic,
) -> Result<Params>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    if rule.species() != p.s {
        return Err(Error::RuleMismatch {
            rule: "RoughInelastic",
            reason: format!(
                "built for {} species, the mixture has {}",
                rule.species(),
                p.s
            ),
        });
    }
    rule.check_mixture(&mixture.pair_table()?)?;
    Ok(p)
}

/// The homogeneous cooling state of a mixture of rough inelastic disks (`D = 2`) or spheres
/// (`D = 3`) with any number of species, in the Maxwellian approximation of the module
/// documentation: T_tr,i/T_tr, T_rot,i/T_tr,i and the cooling rate ζ at T_tr = 1.
///
/// Normal restitution α_ij and contact values χ_ij (1 in the Boltzmann limit) come from the
/// mixture, β_ij and q_i from the rule. Errors: an invalid mixture, a rule built for another
/// mixture ([`Error::RuleMismatch`]), a species whose every pair with a species present is
/// smooth (β = −1: its spin never cools, [`Error::OutOfRange`] naming `beta`; use
/// [`super::cooling_state`]), or no common decay rate found ([`Error::NoConvergence`]).
///
/// ```
/// use granular_rheology::collision::RoughInelastic;
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// // One species of uniform spheres, α = 0.9, β = 0.5: T_rot/T_tr from
/// // [(A − C) + √((A − C)² + 4B²)]/(2B).
/// let mix = DiscreteMixture::<3>::builder()
///     .species(1.0, 1.0, 1.0)
///     .restitution(0.9)
///     .number_density(1.0)
///     .boltzmann()
///     .build()?;
/// let rule = RoughInelastic::new(&mix).beta(0.5)?.inertia(0.4)?;
/// let hcs = theory::rough_cooling_state::<3>(&mix, &rule)?;
/// assert!((hcs.rotational_temperature_ratios[0] - 0.8670773812622).abs() < 1e-12);
/// assert!((hcs.reduced_cooling_rate() - 1.0996814409295).abs() < 1e-12);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn rough_cooling_state<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    rule: &RoughInelastic,
) -> Result<RoughCoolingState>
where
    Dim<D>: Dimension,
{
    let p = setup::<D, _>(mixture, rule)?;
    for i in 0..p.s {
        let rough_partner =
            (0..p.s).any(|j| p.x[j] > 0.0 && rule.tangential_restitution(i, j) > -1.0);
        if !rough_partner {
            return Err(Error::OutOfRange {
                name: "beta",
                value: -1.0,
                expected: "beta_ij > -1 for some pair of every species with a species present: \
                           beta = -1 for every pair of a species decouples its spin, whose \
                           energy is then conserved and T_rot/T_tr grows without bound; use \
                           the smooth theory::cooling_state",
            });
        }
    }
    let rates = ProductionRates::new(&p, rule, true);
    let (y, lambda) = solve_hcs(&rates, &p.x)?;
    let s = p.s;
    let state = RoughCoolingState {
        dimension: D,
        number_density: p.n,
        reference_mass: p.mass[0],
        reference_diameter: p.diameter[0],
        temperature_fractions: y[..s].to_vec(),
        rotational_temperature_ratios: (0..s).map(|i| y[s + i] / y[i]).collect(),
        rotational_temperature: (0..s).map(|i| p.x[i] * y[s + i]).sum(),
        cooling_rate: -lambda,
        compressibility: crate::theory::enskog_compressibility::<D>(mixture, &y[..s])?,
    };
    let finite = state.cooling_rate.is_finite()
        && state.rotational_temperature.is_finite()
        && y.iter().all(|v| v.is_finite() && *v > 0.0);
    if !finite {
        return Err(Error::NoConvergence {
            what: "rough HCS temperatures (one decay rate for every T_tr,i and T_rot,i)",
            detail: format!("non-finite or non-positive state {y:?}, rate {lambda:e}"),
        });
    }
    Ok(state)
}

#[cfg(test)]
mod tests;
