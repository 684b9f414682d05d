//! Navier–Stokes shear viscosity of the moderately dense Enskog mixture and its prediction for
//! steady uniform shear flow (the paper's Fig. 6 lines).
//!
//! Chapman–Enskog solution of the Enskog equation (3)-(4) to first order in the shear rate,
//! in the leading Sonine approximation with Maxwellian weights at the homogeneous-cooling
//! partial temperatures (Garzó & Montanero, Phys. Rev. E 68, 041302 (2003); Garzó, Dufty &
//! Hrenya, Phys. Rev. E 76, 031303 (2007), in d dimensions). The kinetic parts solve
//!
//! Σ_j (τ_ij − ½ ζ δ_ij) η_j^k = b_i,
//!
//! where τ_ij are the Sonine collision frequencies (with χ_ij), ζ the HCS cooling rate and b_i
//! = n_i T_i plus the collisional-transfer source of the shifted partner in Eq. (4); the
//! collisional part η^c adds the transfer of the kinetic stresses and the shear response of
//! the contact pairs (the Maxwellian bulk-viscosity integral κ). The hydrostatic pressure is
//! the Enskog equation of state at the HCS T_i. Closing the steady balance (2) with the NS law
//! P_xy = −η a gives a² = d n T ζ/(2η), and from it the reduced μ, θ, Π of Eqs. (13)-(15).
//! The NS law is used far outside its range here; it is exact only as α → 1.
//!
//! The −½ζ term comes from expanding about the homogeneous cooling state (the primary reading
//! of the paper); [`ChapmanEnskogReference`] offers the steady and Gaussian-thermostat
//! variants for comparison.

use super::{
    Params, cooling::hcs_temperatures, cooling::maxwellian_rates, eos::compressibility_of, k_d,
    mixture_temperature, numerics::solve_linear,
};
use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::mixture::Mixture;
use crate::observe::{ReducedUnits, Rheology};

/// The reference state of the Chapman–Enskog expansion, which sets the cooling term of the
/// viscosity equations Σ_j (τ_ij − c ζ δ_ij) η_j^k = b_i.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChapmanEnskogReference {
    /// Free cooling about the homogeneous cooling state, c = 1/2 (Garzó & Montanero 2003; the
    /// paper's Fig. 6).
    #[default]
    HomogeneousCooling,
    /// A reference held steady with no velocity-dependent force, c = 0.
    Steady,
    /// A reference held at constant temperature by a Gaussian thermostat, c = 1.
    GaussianThermostat,
}

impl ChapmanEnskogReference {
    fn cooling_factor(self) -> f64 {
        match self {
            Self::HomogeneousCooling => 0.5,
            Self::Steady => 0.0,
            Self::GaussianThermostat => 1.0,
        }
    }
}

/// The Navier–Stokes prediction for steady uniform shear flow of an Enskog mixture, at the
/// temperature unit T = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct NavierStokesSolution {
    /// Dimension d.
    pub dimension: usize,
    /// Steady shear rate a at T = 1, from η a² = (d/2) n T ζ.
    pub shear_rate: f64,
    /// T_1/T_2 of the first two species in the homogeneous cooling state (1 for one species);
    /// [`temperature_fractions`](Self::temperature_fractions) has every species.
    pub temperature_ratio: f64,
    /// T_i/T.
    pub temperature_fractions: Vec<f64>,
    /// HCS cooling rate ζ at T = 1 (Maxwellian).
    pub cooling_rate: f64,
    /// p/(nT), the Enskog equation of state at the HCS partial temperatures.
    pub compressibility: f64,
    /// Shear viscosity η = Σ_i η_i^k + η^c at T = 1.
    pub viscosity: f64,
    /// Kinetic parts η_i^k at T = 1.
    pub kinetic_viscosities: Vec<f64>,
    /// Collisional part η^c at T = 1 (0 in the Boltzmann limit).
    pub collisional_viscosity: f64,
    /// The Maxwellian bulk-viscosity integral κ at T = 1, which enters η^c as d κ/(d+2).
    pub bulk_viscosity: f64,
    /// η/η_0, with η_0 = (d+2)√(m_1 T)/(8 K_d σ_1^(d−1)) the elastic dilute viscosity of
    /// species 1.
    pub reduced_viscosity: f64,
    /// Number density n.
    pub number_density: f64,
    /// The paper's reduced units (species 1, index 0).
    pub units: ReducedUnits,
}

impl NavierStokesSolution {
    /// The pressure tensor at Navier–Stokes order in units of nT, at T = 1:
    /// P^k = nT I − η^k a (x̂ŷ + ŷx̂) and P^c = (p − nT) I − η^c a (x̂ŷ + ŷx̂).
    ///
    /// ```
    /// use granular_rheology::prelude::*;
    /// use granular_rheology::theory::navier_stokes_usf;
    /// let mix = DiscreteMixture::<2>::binary().restitution(0.9).packing_fraction(0.2).build()?;
    /// let ns = navier_stokes_usf::<2>(&mix)?;
    /// let p = ns.reduced_pressure_tensor::<2>();
    /// // The trace over d is p/(nT).
    /// assert!(((p.total().trace() / 2.0) - ns.compressibility).abs() < 1e-12);
    /// # Ok::<(), granular_rheology::Error>(())
    /// ```
    pub fn reduced_pressure_tensor<const D: usize>(&self) -> crate::observe::PressureTensor<D>
    where
        crate::dim::Dim<D>: crate::dim::Dimension,
    {
        use crate::dim::Tensor;
        let (n, a) = (self.number_density, self.shear_rate);
        let shear = |eta: f64, diagonal: f64| {
            let mut t = Tensor::<D>::identity().scaled(diagonal);
            t.0[0][1] = -eta * a / n;
            t.0[1][0] = -eta * a / n;
            t
        };
        let eta_k: f64 = self.kinetic_viscosities.iter().sum();
        crate::observe::PressureTensor {
            kinetic: shear(eta_k, 1.0),
            collisional: shear(self.collisional_viscosity, self.compressibility - 1.0),
        }
    }

    /// The state as a [`Rheology`]: P = p I − η a (x̂ŷ + ŷx̂), so both normal stress
    /// differences vanish; kurtosis not computed.
    pub fn rheology(&self) -> Rheology {
        super::SteadyShear {
            dimension: self.dimension,
            number_density: self.number_density,
            shear_rate: self.shear_rate,
            units: &self.units,
            temperature_ratio: self.temperature_ratio,
            temperature_fractions: &self.temperature_fractions,
            cooling_rate: self.cooling_rate,
            compressibility: self.compressibility,
            shear_stress: -self.viscosity * self.shear_rate,
            normal_stress_differences: (0.0, (self.dimension == 3).then_some(0.0)),
        }
        .rheology()
    }
}

/// The first-Sonine Navier–Stokes shear viscosity of an Enskog mixture at its
/// homogeneous-cooling partial temperatures, at T = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct ShearViscosity {
    /// η = Σ_i η_i^k + η^c at T = 1 (η ∝ √T).
    pub viscosity: f64,
    /// Kinetic parts η_i^k at T = 1.
    pub kinetic: Vec<f64>,
    /// Collisional part η^c at T = 1 (0 in the Boltzmann limit).
    pub collisional: f64,
    /// The Maxwellian bulk-viscosity integral κ at T = 1, which enters η^c as d κ/(d+2).
    pub bulk: f64,
    /// η/η_0, with η_0 = (d+2)√(m_1 T)/(8 K_d σ_1^(d−1)) the elastic dilute first-Sonine
    /// viscosity of species 1 alone.
    pub reduced: f64,
    /// HCS T_i/T used in the weights.
    pub temperature_fractions: Vec<f64>,
    /// HCS cooling rate ζ at T = 1 (0 for elastic particles).
    pub cooling_rate: f64,
}

/// The Enskog shear viscosity of a mixture of any number of species in the leading Sonine
/// approximation, expanded about the chosen reference state, with the HCS partial
/// temperatures of [`cooling_state`](super::cooling_state) and its cooling rate (elastic
/// particles: equipartition and ζ = 0, the classical Enskog viscosity).
///
/// Errors: an invalid mixture; no HCS temperatures or a non-positive viscosity
/// ([`Error::NoConvergence`]).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory::{self, ChapmanEnskogReference};
/// // Elastic hard disks, one species: η/η_0 = (1 + φχ)²/χ + 8φ²χ/π.
/// let mix = DiscreteMixture::<2>::builder()
///     .species(1.0, 1.0, 1.0)
///     .packing_fraction(0.3)
///     .build()?;
/// let eta = theory::shear_viscosity::<2>(&mix, ChapmanEnskogReference::HomogeneousCooling)?;
/// let chi = mix.contact_value(0, 0);
/// let classical = (1.0 + 0.3 * chi).powi(2) / chi + 8.0 * 0.09 * chi / core::f64::consts::PI;
/// assert!((eta.reduced - classical).abs() < 1e-12);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn shear_viscosity<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    reference: ChapmanEnskogReference,
) -> Result<ShearViscosity>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    shear_viscosity_of::<D>(&p, reference)
}

fn shear_viscosity_of<const D: usize>(
    p: &Params,
    reference: ChapmanEnskogReference,
) -> Result<ShearViscosity>
where
    Dim<D>: Dimension,
{
    let k = k_d::<D>();
    let (temps, _) = hcs_temperatures(p, k)?;
    let rates = maxwellian_rates(p, k, &temps);
    let zeta = (0..p.s).map(|i| p.x[i] * temps[i] * rates[i]).sum::<f64>()
        / mixture_temperature(p, &temps);
    viscosity_at::<D>(p, temps, zeta, reference)
}

/// The viscosity at given cooling-state temperatures and cooling rate.
fn viscosity_at<const D: usize>(
    p: &Params,
    temps: Vec<f64>,
    zeta: f64,
    reference: ChapmanEnskogReference,
) -> Result<ShearViscosity>
where
    Dim<D>: Dimension,
{
    let k = k_d::<D>();
    let v = viscosity(p, k, &temps, zeta, reference.cooling_factor())?;
    let eta0 = (p.d + 2.0) * p.mass[0].sqrt() / (8.0 * k * p.diameter[0].powi(D as i32 - 1));
    Ok(ShearViscosity {
        viscosity: v.total,
        kinetic: v.kinetic,
        collisional: v.collisional,
        bulk: v.kappa,
        reduced: v.total / eta0,
        temperature_fractions: temps,
        cooling_rate: zeta,
    })
}

/// The steady shear state of the viscosity `v`: a from η a² = (d/2) n T ζ, the Enskog
/// pressure at its temperatures.
fn usf_solution<const D: usize>(
    p: &Params,
    mixture: &(impl Mixture<D> + ?Sized),
    v: ShearViscosity,
) -> Result<NavierStokesSolution>
where
    Dim<D>: Dimension,
{
    let zeta = v.cooling_rate;
    if !(zeta.is_finite() && zeta > 0.0) {
        return Err(Error::NoConvergence {
            what: "Navier-Stokes USF cooling rate",
            detail: format!("zeta = {zeta:e} is not positive"),
        });
    }
    let a = (0.5 * p.d * p.n * zeta / v.viscosity).sqrt();
    let temps = v.temperature_fractions;
    Ok(NavierStokesSolution {
        dimension: D,
        shear_rate: a,
        temperature_ratio: if p.s >= 2 { temps[0] / temps[1] } else { 1.0 },
        compressibility: compressibility_of(p, &temps),
        temperature_fractions: temps,
        cooling_rate: zeta,
        viscosity: v.viscosity,
        kinetic_viscosities: v.kinetic,
        collisional_viscosity: v.collisional,
        bulk_viscosity: v.bulk,
        reduced_viscosity: v.reduced,
        number_density: p.n,
        units: ReducedUnits::of::<D, _>(mixture),
    })
}

/// The Navier–Stokes prediction for steady USF of an Enskog mixture of any number of species
/// (the paper's Fig. 6 lines): HCS partial temperatures and cooling rate, Enskog pressure,
/// first-Sonine shear viscosity about the homogeneous cooling state, and a from the balance
/// η a² = (d/2) n T ζ.
///
/// Uses the mixture's contact values; in the Boltzmann limit the collisional parts vanish.
/// Errors: an invalid mixture; all α_ij = 1 ([`Error::OutOfRange`]); no HCS temperatures or a
/// non-positive viscosity ([`Error::NoConvergence`]).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// let mix = DiscreteMixture::<3>::binary()
///     .mass_ratio(4.0)
///     .restitution(0.5)
///     .packing_fraction(0.1)
///     .build()?;
/// let ns = theory::navier_stokes_usf::<3>(&mix)?;
/// assert!((ns.reduced_viscosity - 1.1397688).abs() < 1e-7);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn navier_stokes_usf<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
) -> Result<NavierStokesSolution>
where
    Dim<D>: Dimension,
{
    navier_stokes_usf_with::<D>(mixture, ChapmanEnskogReference::HomogeneousCooling)
}

/// [`navier_stokes_usf`] with a chosen Chapman–Enskog reference state.
///
/// Errors: as [`navier_stokes_usf`].
pub fn navier_stokes_usf_with<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    reference: ChapmanEnskogReference,
) -> Result<NavierStokesSolution>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    p.require_dissipation()?;
    let v = shear_viscosity_of::<D>(&p, reference)?;
    usf_solution::<D>(&p, mixture, v)
}

struct Viscosity {
    total: f64,
    kinetic: Vec<f64>,
    collisional: f64,
    kappa: f64,
}

/// The first-Sonine Enskog shear viscosity at partial temperatures `temps` and cooling rate
/// `zeta`, cooling term `c ζ`.
fn viscosity(p: &Params, k: f64, temps: &[f64], zeta: f64, c: f64) -> Result<Viscosity> {
    let s = p.s;
    let d = p.d;
    let a_d = 2.0 * k / (d * (d + 2.0));
    let b_d = p.solid_angle / (2.0 * d * (d + 2.0));
    let kappa_d = core::f64::consts::SQRT_2 * k / (d * d);
    let sqrt2 = core::f64::consts::SQRT_2;
    let w: Vec<f64> = (0..s).map(|i| temps[i] / p.mass[i]).collect();
    let mut tau = vec![0.0; s * s];
    let mut b = vec![0.0; s];
    for i in 0..s {
        let aii = p.alpha(i, i);
        tau[i * s + i] += a_d
            * p.n_i(i)
            * p.sigma_dm1(i, i)
            * p.chi(i, i)
            * (1.0 + aii)
            * (2.0 * d + 3.0 - 3.0 * aii)
            * w[i].sqrt();
        b[i] = p.n_i(i) * temps[i];
        for j in 0..s {
            let aij = p.alpha(i, j);
            let lambda = p.mu(j, i) * (1.0 + aij);
            let sum = w[i] + w[j];
            if j != i {
                tau[i * s + i] += a_d
                    * sqrt2
                    * p.n_i(j)
                    * p.chi(i, j)
                    * p.sigma_dm1(i, j)
                    * lambda
                    * ((2.0 * d + 6.0) * w[i] + (2.0 * d + 4.0) * w[j] - 3.0 * lambda * sum)
                    / sum.sqrt();
                tau[i * s + j] = -a_d
                    * sqrt2
                    * p.n_i(i)
                    * p.chi(i, j)
                    * p.sigma_dm1(i, j)
                    * p.mu(i, j)
                    * (1.0 + aij)
                    * (3.0 * lambda * sum - 2.0 * w[i])
                    / sum.sqrt();
            }
            if !p.dilute {
                b[i] += b_d
                    * p.mass[i]
                    * p.n_i(i)
                    * p.n_i(j)
                    * p.mu(j, i)
                    * p.sigma_d(i, j)
                    * p.chi(i, j)
                    * (1.0 + aij)
                    * (p.mu(j, i) * (3.0 * aij - 1.0) * sum
                        - 4.0 * (temps[i] - temps[j]) / (p.mass[i] + p.mass[j]));
            }
        }
        tau[i * s + i] -= c * zeta;
    }
    let kinetic = solve_linear(tau, b).ok_or_else(|| Error::NoConvergence {
        what: "Navier-Stokes kinetic viscosity",
        detail: "singular Sonine collision matrix".to_string(),
    })?;
    let (mut collisional, mut kappa) = (0.0, 0.0);
    if !p.dilute {
        for i in 0..s {
            for j in 0..s {
                let one_plus = 1.0 + p.alpha(i, j);
                collisional += 2.0
                    * b_d
                    * p.mu(j, i)
                    * p.n_i(j)
                    * p.sigma_d(i, j)
                    * p.chi(i, j)
                    * one_plus
                    * kinetic[i];
                let reduced_mass = p.mass[i] * p.mu(j, i);
                kappa += kappa_d
                    * reduced_mass
                    * p.n_i(i)
                    * p.n_i(j)
                    * p.sigma_d(i, j)
                    * p.sigma(i, j)
                    * p.chi(i, j)
                    * one_plus
                    * (w[i] + w[j]).sqrt();
            }
        }
        collisional += d / (d + 2.0) * kappa;
    }
    let total = kinetic.iter().sum::<f64>() + collisional;
    if !(total.is_finite() && total > 0.0) {
        return Err(Error::NoConvergence {
            what: "Navier-Stokes shear viscosity",
            detail: format!("eta = {total:e} is not positive (kinetic parts {kinetic:?})"),
        });
    }
    Ok(Viscosity {
        total,
        kinetic,
        collisional,
        kappa,
    })
}

/// [`navier_stokes_usf_with`] in a chosen closure of the cooling-state temperatures: the
/// Maxwellian one, or the first-Sonine one ([`super::SonineCooling`]), whose partial
/// temperatures and cooling rate then enter the viscosity and the balance η a² = (d/2) n T ζ.
///
/// Errors: as [`navier_stokes_usf`]; with [`super::Closure::Sonine`], also
/// [`Error::NoConvergence`] where the mixture has no first-Sonine cooling state.
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory::{self, ChapmanEnskogReference, Closure};
/// let mix = DiscreteMixture::<3>::binary().mass_ratio(4.0).restitution(0.7)
///     .packing_fraction(0.1).build()?;
/// let hc = ChapmanEnskogReference::HomogeneousCooling;
/// let maxwellian = theory::navier_stokes_usf_closure::<3>(&mix, hc, Closure::Maxwellian)?;
/// assert_eq!(maxwellian, theory::navier_stokes_usf::<3>(&mix)?);
/// let sonine = theory::navier_stokes_usf_closure::<3>(&mix, hc, Closure::Sonine)?;
/// let hcs = theory::cooling_state::<3>(&mix)?.sonine.unwrap();
/// assert_eq!(sonine.temperature_fractions, hcs.temperature_fractions);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn navier_stokes_usf_closure<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    reference: ChapmanEnskogReference,
    closure: super::Closure,
) -> Result<NavierStokesSolution>
where
    Dim<D>: Dimension,
{
    if closure == super::Closure::Maxwellian {
        return navier_stokes_usf_with::<D>(mixture, reference);
    }
    let p = Params::of::<D, _>(mixture)?;
    p.require_dissipation()?;
    let sonine =
        super::cooling_state::<D>(mixture)?
            .sonine
            .ok_or_else(|| Error::NoConvergence {
                what: "first-Sonine cooling state (closure sonine)",
                detail:
                    "its linearised equations have no root here, or give a cumulant |a_i| >= 1; \
                     use the Maxwellian closure"
                        .to_string(),
            })?;
    let v = viscosity_at::<D>(
        &p,
        sonine.temperature_fractions,
        sonine.cooling_rate,
        reference,
    )?;
    usf_solution::<D>(&p, mixture, v)
}
