//! Homogeneous cooling state (HCS) of the Enskog mixture.
//!
//! The partial cooling rate ζ_i (∂_t T_i = −ζ_i T_i) of Maxwellians at the partial
//! temperatures T_i is
//!
//! ζ_i = Z_d Σ_j n_j χ_ij σ_ij^(d−1) μ_ji (1+α_ij) S_ij^(1/2) [2 − μ_ji(1+α_ij) S_ij/w_i],
//!
//! with w_i = T_i/m_i, S_ij = w_i + w_j and Z_d = 2√2 K_d/d (√(2π) for disks, 4√(2π)/3 for
//! spheres); the total ζ = Σ_i x_i γ_i ζ_i is the paper's Eq. (10) at zero shear, with the
//! contact values (16)-(17). In the HCS all T_i decay at one rate, so ζ_i = ζ_s fixes the
//! ratios T_i/T_s (Garzó & Dufty, Phys. Rev. E 60, 5706 (1999)): for two species by a scan
//! of ln(T_1/T_2) that counts the roots, for more by Newton's method from equipartition. The
//! first-Sonine correction f_i = f_M,i [1 + a_i S_2(c_i²)] follows from the linearised ⟨V²⟩
//! and ⟨V⁴⟩ balances; for one species it is van Noije & Ernst's a₂ with ζ = ζ_M (1 + 3a₂/16).
//! One species cools by Haff's law T(t) = T_0/(1 + ζ_0 t/2)².

use super::temperatures::{Drift, scaled_difference, solve_temperatures};
use super::{
    Params, check_temperatures, k_d, log_ratio_root, mixture_temperature, numerics::solve_linear,
};
use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::mixture::Mixture;
use crate::observe::{Estimate, Rheology};

/// Maxwellian partial cooling rates at the given partial temperatures (any number of species).
pub(crate) fn maxwellian_rates(p: &Params, k_d: f64, temps: &[f64]) -> Vec<f64> {
    let z = 2.0 * core::f64::consts::SQRT_2 * k_d / p.d;
    (0..p.s)
        .map(|i| {
            let wi = temps[i] / p.mass[i];
            z * (0..p.s)
                .map(|j| {
                    let wj = temps[j] / p.mass[j];
                    let s = wi + wj;
                    let lambda = p.mu(j, i) * (1.0 + p.alpha(i, j));
                    p.n_i(j)
                        * p.chi(i, j)
                        * p.sigma_dm1(i, j)
                        * lambda
                        * s.sqrt()
                        * (2.0 - lambda * s / wi)
                })
                .sum::<f64>()
        })
        .collect()
}

/// Partial cooling rates ζ_i of Maxwellians at the given partial temperatures, for any number
/// of species, with the mixture's contact values χ_ij (1 in the Boltzmann limit).
///
/// The sum Σ_i x_i T_i ζ_i / T is the total cooling rate of the paper's Eq. (10) at zero shear.
/// Errors: one finite positive temperature per species is required.
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// // One species of disks, Boltzmann limit: ζ = √π (1 − α²) n σ √(T/m).
/// let mix = DiscreteMixture::<2>::builder()
///     .species(1.0, 1.0, 1.0)
///     .restitution(0.5)
///     .number_density(1.0)
///     .boltzmann()
///     .build()?;
/// let zeta = theory::partial_cooling_rates::<2>(&mix, &[1.0])?;
/// assert!((zeta[0] - core::f64::consts::PI.sqrt() * 0.75).abs() < 1e-14);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn partial_cooling_rates<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    partial_temperatures: &[f64],
) -> Result<Vec<f64>>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    check_temperatures(&p, partial_temperatures)?;
    Ok(maxwellian_rates(&p, k_d::<D>(), partial_temperatures))
}

/// van Noije & Ernst's fourth cumulant of the one-component HCS in the linear first-Sonine
/// approximation: a₂ = 16(1−α)(1−2α²)/[9 + 24d + (8d−41)α + 30α²(1−α)].
///
/// Errors: α must lie in (0, 1].
pub fn van_noije_ernst_a2<const D: usize>(alpha: f64) -> Result<f64>
where
    Dim<D>: Dimension,
{
    if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1.0) {
        return Err(Error::OutOfRange {
            name: "alpha",
            value: alpha,
            expected: "0 < alpha <= 1",
        });
    }
    let d = D as f64;
    Ok(16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha)
        / (9.0 + 24.0 * d + (8.0 * d - 41.0) * alpha + 30.0 * alpha * alpha * (1.0 - alpha)))
}

/// Haff's law of one species cooling freely: T(t) = T_0/(1 + ζ_0 t/2)², where ζ_0 is the
/// cooling rate at T_0 (ζ ∝ √T).
///
/// Errors: [`Error::OutOfRange`] unless T_0 is finite and > 0, ζ_0 finite and ≥ 0 and t
/// finite and ≥ 0. The result is then finite, and positive unless ζ_0 t is so large
/// (≳ 1e154) that T underflows to 0.
///
/// ```
/// use granular_rheology::theory;
/// // T falls to a quarter when ζ_0 t = 2.
/// assert_eq!(theory::haff_temperature(2.0, 0.5, 4.0)?, 0.5);
/// assert!(theory::haff_temperature(1.0, -0.1, 1.0).is_err());
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn haff_temperature(t0: f64, zeta0: f64, t: f64) -> Result<f64> {
    let check = |name: &'static str, value: f64, ok: bool, expected: &'static str| {
        if value.is_finite() && ok {
            Ok(())
        } else {
            Err(Error::OutOfRange {
                name,
                value,
                expected,
            })
        }
    };
    check(
        "t0 (initial temperature)",
        t0,
        t0 > 0.0,
        "a finite value > 0",
    )?;
    check(
        "zeta0 (initial cooling rate)",
        zeta0,
        zeta0 >= 0.0,
        "a finite value >= 0",
    )?;
    check("t (time)", t, t >= 0.0, "a finite value >= 0")?;
    let s = 1.0 + 0.5 * zeta0 * t;
    Ok(t0 / (s * s))
}

/// The first-Sonine (fourth-cumulant) branch of the homogeneous cooling state.
#[derive(Debug, Clone, PartialEq)]
pub struct SonineCooling {
    /// T_1/T_2 of the first two species, from ζ_i = ζ_s with the cumulant corrections (1 for
    /// one species).
    pub temperature_ratio: f64,
    /// T_i/T, every species.
    pub temperature_fractions: Vec<f64>,
    /// Cumulants a_i, ⟨V⁴⟩_i = d(d+2)(T_i/m_i)²(1 + a_i) (Garzó–Dufty's c_i = 2a_i).
    pub cumulants: Vec<f64>,
    /// Partial cooling rates ζ_i at T = 1, with their linear cumulant corrections.
    pub partial_cooling_rates: Vec<f64>,
    /// Total cooling rate ζ = Σ x_i γ_i ζ_i at T = 1.
    pub cooling_rate: f64,
    /// p/(nT) of the Enskog equation of state at these partial temperatures (it needs only
    /// the second moments).
    pub compressibility: f64,
}

/// The homogeneous cooling state of a mixture, at the temperature unit T = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct CoolingState {
    /// Dimension d.
    pub dimension: usize,
    /// Number density n.
    pub number_density: f64,
    /// m_1 (species index 0), the paper's mass unit.
    pub reference_mass: f64,
    /// σ_1, the paper's length unit.
    pub reference_diameter: f64,
    /// T_1/T_2 of the first two species in the Maxwellian theory, from ζ_i = ζ_s (1 for one
    /// species); [`temperature_fractions`](Self::temperature_fractions) has every species.
    pub temperature_ratio: f64,
    /// T_i/T, Maxwellian theory, every species.
    pub temperature_fractions: Vec<f64>,
    /// Maxwellian partial cooling rates ζ_i at T = 1 (all equal in the HCS).
    pub partial_cooling_rates: Vec<f64>,
    /// Maxwellian total cooling rate ζ at T = 1.
    pub cooling_rate: f64,
    /// p/(nT) of the Enskog equation of state at the HCS partial temperatures.
    pub compressibility: f64,
    /// Number of distinct roots of ζ_1 = ζ_2 found for ln(T_1/T_2) in [−40, 40] for two
    /// species; the state is the root nearest equipartition. 1 for one species, and for
    /// elastic or identical species, where equipartition is taken without a scan. For three
    /// or more species 1: the root Newton's method reaches from equipartition, with no scan
    /// for others.
    pub roots: usize,
    /// The first-Sonine branch; `None` where its linearised equations have no root (for
    /// three or more species: none that Newton's method reaches from the Maxwellian
    /// temperatures) or give a cumulant |a_i| ≥ 1, outside their range.
    pub sonine: Option<SonineCooling>,
}

impl CoolingState {
    /// ζ/(n σ_1^(d−1) √(T/m_1)) of the Maxwellian theory.
    pub fn reduced_cooling_rate(&self) -> f64 {
        self.cooling_rate / self.rate_unit()
    }

    fn rate_unit(&self) -> f64 {
        self.number_density
            * self.reference_diameter.powi(self.dimension as i32 - 1)
            * (1.0 / self.reference_mass).sqrt()
    }

    fn build(
        &self,
        ratio: f64,
        fractions: &[f64],
        zeta: f64,
        kurtosis: Vec<Option<Estimate>>,
    ) -> Rheology {
        let s = fractions.len();
        Rheology {
            shear_rate: 0.0,
            reduced_viscosity: None,
            reduced_temperature: None,
            reduced_pressure: None,
            reduced_shear_rate: Estimate::exact(0.0),
            temperature_ratio: Estimate::exact(if s >= 2 { ratio } else { 1.0 }),
            temperature_fractions: fractions.iter().map(|&g| Estimate::exact(g)).collect(),
            compressibility: Estimate::exact(self.compressibility),
            reduced_cooling_rate: Estimate::exact(zeta / self.rate_unit()),
            first_normal_stress_difference: Estimate::exact(0.0),
            second_normal_stress_difference: (self.dimension == 3).then(|| Estimate::exact(0.0)),
            kurtosis,
            energy_balance: None,
            rotational_temperature_ratios: Vec::new(),
            mean_spins: Vec::new(),
        }
    }

    /// The Maxwellian HCS as a [`Rheology`]: zero shear rate, the shear-dependent fields
    /// `None`, isotropic stress (normal stress differences 0), kurtosis not computed.
    pub fn rheology(&self) -> Rheology {
        self.build(
            self.temperature_ratio,
            &self.temperature_fractions,
            self.cooling_rate,
            vec![None; self.temperature_fractions.len()],
        )
    }

    /// The first-Sonine HCS as a [`Rheology`], with the cumulants a_i as kurtosis; `None`
    /// where that branch is unavailable.
    pub fn sonine_rheology(&self) -> Option<Rheology> {
        let b = self.sonine.as_ref()?;
        let mut r = self.build(
            b.temperature_ratio,
            &b.temperature_fractions,
            b.cooling_rate,
            b.cumulants
                .iter()
                .map(|&a| Some(Estimate::exact(a)))
                .collect(),
        );
        r.compressibility = Estimate::exact(b.compressibility);
        Some(r)
    }
}

/// The HCS temperatures (T = 1) of the Maxwellian theory: T_1/T_2 from ζ_1 = ζ_2 for two
/// species, T = 1 for one, ζ_i = ζ_s for every i by Newton's method for more; with the number
/// of roots found (1 where no scan is needed, and for three or more species).
pub(crate) fn hcs_temperatures(p: &Params, k: f64) -> Result<(Vec<f64>, usize)> {
    match p.s {
        1 => Ok((vec![1.0], 1)),
        2 => {
            if p.elastic() || p.identical_species() {
                return Ok((vec![1.0, 1.0], 1));
            }
            let mut residual = |s: f64| {
                let z = maxwellian_rates(p, k, &p.binary_temperatures(s));
                (z[0] - z[1]) / (z[0].abs() + z[1].abs())
            };
            let root = log_ratio_root("HCS temperature ratio (zeta_1 = zeta_2)", &mut residual)?;
            Ok((p.binary_temperatures(root.s), root.roots))
        }
        s => {
            if p.elastic() || p.identical_species() {
                return Ok((vec![1.0; s], 1));
            }
            let mut residual = |t: &[f64]| Some(equal_rates(&maxwellian_rates(p, k, t)));
            let temps = solve_temperatures(
                "HCS temperatures (zeta_i = zeta_s for every species i)",
                &p.x,
                &vec![1.0; s],
                Drift::Falls,
                &mut residual,
            )?;
            Ok((temps, 1))
        }
    }
}

/// The scaled residuals of one common cooling rate, (ζ_i − ζ_s)/(|ζ_i| + |ζ_s|), i < s.
fn equal_rates(zeta: &[f64]) -> Vec<f64> {
    let last = zeta[zeta.len() - 1];
    zeta[..zeta.len() - 1]
        .iter()
        .map(|&z| scaled_difference(z, last))
        .collect()
}

/// Coefficients of the linearised first-Sonine moments for one pair (i, j) at temperatures
/// w_i, w_j (variances T/m): (E_0, E_i, E_j, F_0, F_i, F_j) of the theory notes' §4.3, per
/// unit n_j χ_ij σ_ij^(d−1).
fn sonine_pair(
    d: f64,
    k_d: f64,
    lambda: f64,
    mu_ji_one_plus_alpha: f64,
    wi: f64,
    wj: f64,
) -> [f64; 6] {
    let kk = core::f64::consts::SQRT_2 * k_d * mu_ji_one_plus_alpha;
    let s = wi + wj;
    let l = lambda;
    let (l2, l3) = (l * l, l * l * l);
    let (s2, s3) = (s * s, s * s * s);
    let e0 = kk * s.sqrt() * (l * s - 2.0 * wi);
    let ei = kk * s.powf(-1.5) * wi * wi * (0.375 * l * s - (4.0 * s - wi) / 4.0);
    let ej = kk * s.powf(-1.5) * wj * wj * (0.375 * l * s + wi / 4.0);
    let f0 = kk / s.sqrt()
        * (8.0 * l3 * s3 - 32.0 * l2 * s2 * wi + 4.0 * l * s * wi * ((d + 2.0) * s + 9.0 * wi)
            - 8.0 * wi * wi * ((d + 2.0) * s + wi));
    let fi = kk
        * s.powf(-2.5)
        * wi
        * wi
        * (15.0 * l3 * s3 - 12.0 * l2 * s2 * (4.0 * s + wi)
            + 1.5 * l * s * (4.0 * (d + 8.0) * s2 + (d + 26.0) * s * wi - 3.0 * wi * wi)
            - (8.0 * (d + 2.0) * s3 + 8.0 * (d + 5.0) * s2 * wi - (d + 14.0) * s * wi * wi
                + 3.0 * wi * wi * wi));
    let fj = kk
        * s.powf(-2.5)
        * wj
        * wj
        * (15.0 * l3 * s3 - 12.0 * l2 * s2 * wi
            + 1.5 * l * s * wi * ((d + 2.0) * s - 3.0 * wi)
            + wi * wi * ((d + 2.0) * s - 3.0 * wi));
    [e0, ei, ej, f0, fi, fj]
}

/// At fixed partial temperatures: the cumulants a_i of the linearised HCS ⟨V⁴⟩ balance and the
/// corrected partial cooling rates. `None` for a singular system.
pub(crate) fn sonine_at(p: &Params, k: f64, temps: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let s = p.s;
    let d = p.d;
    let zeta_m = maxwellian_rates(p, k, temps);
    let w: Vec<f64> = (0..s).map(|i| temps[i] / p.mass[i]).collect();
    // Rows: species i; unknowns a_0..a_{s-1}. E-coefficients for δζ_i as well.
    let mut a = vec![0.0; s * s];
    let mut rhs = vec![0.0; s];
    let mut dz = vec![0.0; s * s]; // δζ_i = Σ_k dz[i][k] a_k
    for i in 0..s {
        let c4 = 2.0 * d * (d + 2.0) * w[i] * w[i];
        let mut constant = c4 * zeta_m[i];
        a[i * s + i] += c4 * zeta_m[i];
        for j in 0..s {
            let c = p.n_i(j) * p.chi(i, j) * p.sigma_dm1(i, j);
            let lambda = p.mu(j, i) * (1.0 + p.alpha(i, j));
            let [_, ei, ej, f0, fi, fj] = sonine_pair(d, k, lambda, lambda, w[i], w[j]);
            constant += c * f0;
            let ez = -2.0 / (d * w[i]) * c;
            dz[i * s + i] += ez * ei;
            dz[i * s + j] += ez * ej;
            a[i * s + i] += c * fi;
            a[i * s + j] += c * fj;
        }
        for kk in 0..s {
            a[i * s + kk] += c4 * dz[i * s + kk];
        }
        rhs[i] = -constant;
    }
    let cumulants = solve_linear(a, rhs)?;
    let zeta = (0..s)
        .map(|i| zeta_m[i] + (0..s).map(|kk| dz[i * s + kk] * cumulants[kk]).sum::<f64>())
        .collect();
    Some((cumulants, zeta))
}

/// The first-Sonine HCS from the Maxwellian temperatures `maxwell`: for two species the root
/// of ζ_1 = ζ_2 nearest the Maxwellian ratio, for more Newton's method started there.
fn sonine_branch(p: &Params, k: f64, maxwell: &[f64]) -> Option<SonineCooling> {
    let temps = match p.s {
        1 => vec![1.0],
        2 => {
            let maxwell_log_ratio = (maxwell[0] / maxwell[1]).ln();
            let mut residual = |s: f64| match sonine_at(p, k, &p.binary_temperatures(s)) {
                Some((_, z)) => (z[0] - z[1]) / (z[0].abs() + z[1].abs()),
                None => f64::NAN,
            };
            let s = if p.elastic() || p.identical_species() {
                0.0
            } else {
                let roots = super::numerics::scan_roots(&mut residual, -40.0, 40.0, 0.1, 0.0372);
                roots.into_iter().min_by(|a, b| {
                    (a - maxwell_log_ratio)
                        .abs()
                        .total_cmp(&(b - maxwell_log_ratio).abs())
                })?
            };
            p.binary_temperatures(s)
        }
        s if p.elastic() || p.identical_species() => vec![1.0; s],
        _ => {
            let mut residual = |t: &[f64]| sonine_at(p, k, t).map(|(_, z)| equal_rates(&z));
            solve_temperatures(
                "first-Sonine HCS temperatures",
                &p.x,
                maxwell,
                Drift::Falls,
                &mut residual,
            )
            .ok()?
        }
    };
    let (cumulants, rates) = sonine_at(p, k, &temps)?;
    if cumulants.iter().any(|a| !a.is_finite() || a.abs() >= 1.0)
        || rates.iter().any(|z| !z.is_finite())
    {
        return None;
    }
    let cooling_rate = (0..p.s).map(|i| p.x[i] * temps[i] * rates[i]).sum::<f64>()
        / mixture_temperature(p, &temps);
    Some(SonineCooling {
        temperature_ratio: if p.s >= 2 { temps[0] / temps[1] } else { 1.0 },
        temperature_fractions: temps.clone(),
        cumulants,
        partial_cooling_rates: rates,
        cooling_rate,
        compressibility: super::eos::compressibility_of(p, &temps),
    })
}

/// The homogeneous cooling state of a mixture of any number of species at T = 1: the
/// Maxwellian partial temperatures from one common cooling rate ζ_i = ζ_s, the partial and
/// total cooling rates, the Enskog compressibility at those temperatures, and the
/// first-Sonine branch.
///
/// Two species are solved by a scan of ln(T_1/T_2) ∈ [−40, 40] that takes the root nearest
/// equipartition; three or more by damped Newton in ln(T_i/T_s) from equipartition, with a
/// pseudo-time relaxation of the cooling towards its attracting state as a second start.
/// Uses the mixture's contact values χ_ij (1 in the Boltzmann limit). Elastic mixtures give
/// equipartition and ζ = 0. Errors: an invalid mixture, or no root of ζ_i = ζ_s
/// ([`Error::NoConvergence`]; for two species none with ln(T_1/T_2) in [−40, 40]).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// let mix = DiscreteMixture::<3>::binary()
///     .mass_ratio(4.0)
///     .restitution(0.9)
///     .packing_fraction(0.1)
///     .build()?;
/// let hcs = theory::cooling_state::<3>(&mix)?;
/// assert!((hcs.temperature_ratio - 1.156641).abs() < 1e-6);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn cooling_state<const D: usize>(mixture: &(impl Mixture<D> + ?Sized)) -> Result<CoolingState>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    let k = k_d::<D>();
    let (temps, roots) = hcs_temperatures(&p, k)?;
    let rates = maxwellian_rates(&p, k, &temps);
    let cooling_rate = (0..p.s).map(|i| p.x[i] * temps[i] * rates[i]).sum::<f64>();
    let compressibility = super::eos::compressibility_of(&p, &temps);
    let ratio = if p.s >= 2 { temps[0] / temps[1] } else { 1.0 };
    let sonine = sonine_branch(&p, k, &temps);
    if !(cooling_rate.is_finite() && rates.iter().all(|z| z.is_finite())) {
        return Err(Error::NoConvergence {
            what: "HCS cooling rates",
            detail: format!("non-finite cooling rates {rates:?}"),
        });
    }
    Ok(CoolingState {
        dimension: D,
        number_density: p.n,
        reference_mass: p.mass[0],
        reference_diameter: p.diameter[0],
        temperature_ratio: ratio,
        temperature_fractions: temps,
        partial_cooling_rates: rates,
        cooling_rate,
        compressibility,
        roots,
        sonine,
    })
}
