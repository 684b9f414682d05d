//! Kinetic theory of granular mixtures: the analytic route to the same [`Rheology`](crate::Rheology) that the
//! Enskog Monte Carlo and event-driven solvers measure.
//!
//! Five models, all generic over the dimension (`D = 2` disks, `D = 3` spheres), all for any
//! number of species and all evaluated at the temperature unit T = 1:
//!
//! * [`dilute_grad`]: the Boltzmann limit of steady uniform shear flow (paper Eq. (1)) in
//!   Grad's approximation (Montanero & Garzó, Physica A 310, 17 (2002), in d dimensions): the
//!   per-species moment balances of the kinetic equation (3) with the collision operator (4)
//!   at χ_ij = 1, closed by the leading anisotropic Sonine term, with the steady energy balance
//!   (2) holding species by species. Its reduced viscosity, temperature and pressure (13)-(15)
//!   carry their exact φ dependence, θ ∝ φ⁻² and μ, Π ∝ φ⁻¹.
//! * [`cooling_state`]: the homogeneous cooling state of the Enskog mixture, with the partial
//!   cooling rates (the Maxwellian form of Eq. (10) species by species, contact values (16)-(17)),
//!   the partial temperatures from one common rate ζ_i = ζ_s, and the first-Sonine
//!   (fourth-cumulant) correction;
//!   [`haff_temperature`] is Haff's law T(t) = T_0/(1 + ζ_0 t/2)².
//! * [`rough_cooling_state`]: the homogeneous cooling state of a mixture of rough particles
//!   ([`RoughInelastic`](crate::collision::RoughInelastic), any number of species) in the
//!   Maxwellian approximation: translational and rotational temperatures of every species,
//!   all decaying at one rate ζ (Huthmann & Zippelius, Phys. Rev. E 56, R6275 (1997);
//!   Santos, Kremer & Garzó, Prog. Theor. Phys. Suppl. 184, 31 (2010)).
//! * [`enskog_compressibility`]: the Enskog equation of state p/(nT) with partial
//!   temperatures, the trace of the collisional transfer (8) at zero shear.
//! * [`shear_viscosity`] and [`navier_stokes_usf`]: the Chapman–Enskog Navier–Stokes shear viscosity of the moderately
//!   dense mixture in the first Sonine approximation (Garzó & Montanero, Phys. Rev. E 68,
//!   041302 (2003)), applied to steady shear through the balance (2), η a² = (d/2) n T ζ, as
//!   in the paper's Fig. 6.
//!
//! Equation numbers are the reference paper's printed ones (Montanero, Garzó, Alam, Luding,
//! Granular Matter 8, 103 (2006)). The per-dimension constants come from [`Dimension`]: the
//! solid angle S_d, through K_d = π^((d−1)/2)/Γ(d/2) = S_d/(2√π), and the particle volume
//! factor v_d. Every result is finite or an [`Error`].
//!
//! The partial temperatures of one or two species come from a scan of ln(T_1/T_2) that finds
//! every root in [−40, 40] and takes the one nearest equipartition; three or more species are
//! solved by damped Newton in ln(T_i/T_s) from equipartition, which finds one root and does not
//! look for others. `temperature_ratio` is always T_1/T_2 of the first two species.
//!
//! ```
//! use granular_rheology::prelude::*;
//! use granular_rheology::theory;
//!
//! // The paper's Fig. 6 state at α = 0.9: spheres, m1/m2 = 4, φ = 0.1.
//! let mix = DiscreteMixture::<3>::binary()
//!     .mass_ratio(4.0)
//!     .mole_fraction(0.5)
//!     .restitution(0.9)
//!     .packing_fraction(0.1)
//!     .build()?;
//! let ns = theory::navier_stokes_usf::<3>(&mix)?;
//! let rheology = ns.rheology();
//! let theta = rheology.reduced_temperature.unwrap().mean;
//! assert!((theta - 3.666366).abs() < 5e-7);
//! # Ok::<(), granular_rheology::Error>(())
//! ```

// The formulas are sums over species pairs (i, j) indexing several per-species tables at
// once; index loops read like the equations.
#![allow(clippy::needless_range_loop)]

mod cooling;
mod enskog_grad;
mod eos;
mod grad;
mod navier_stokes;
mod numerics;
mod rough_cooling;
mod temperatures;

pub use cooling::{
    CoolingState, SonineCooling, cooling_state, haff_temperature, partial_cooling_rates,
    van_noije_ernst_a2,
};
pub use enskog_grad::{EnskogGradSolution, enskog_grad_usf};
pub use eos::{elastic_compressibility, enskog_compressibility};
pub use grad::{GradSolution, dilute_grad};
pub use navier_stokes::{
    ChapmanEnskogReference, NavierStokesSolution, ShearViscosity, navier_stokes_usf,
    navier_stokes_usf_closure, navier_stokes_usf_with, shear_viscosity,
};
pub use rough_cooling::{RoughCoolingState, rough_cooling_state};

use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::mixture::{Mixture, mass_fraction};

/// The closure of the velocity distributions in the cooling-state temperatures that a theory
/// uses.
///
/// The Maxwellian closure takes every species Maxwellian at its own temperature; the
/// first-Sonine closure adds the fourth cumulants a_i ([`CoolingState::sonine`]), which move
/// the temperature ratio and the cooling rate. Grad's trial functions under shear are built on
/// the Maxwellian, so the Grad theories take the Maxwellian closure only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Closure {
    /// Maxwellians at the partial temperatures.
    Maxwellian,
    /// Maxwellians times the first Sonine polynomial, with the cumulants of the
    /// linearised fourth-moment balance.
    Sonine,
}

impl Closure {
    /// `maxwellian` or `sonine`, as the command line spells them.
    pub fn name(&self) -> &'static str {
        match self {
            Closure::Maxwellian => "maxwellian",
            Closure::Sonine => "sonine",
        }
    }
}

/// K_d = π^((d−1)/2)/Γ(d/2) = S_d/(2√π): √π for disks, 2√π for spheres.
pub(crate) fn k_d<const D: usize>() -> f64
where
    Dim<D>: Dimension,
{
    Dim::<D>::SOLID_ANGLE / (2.0 * core::f64::consts::PI.sqrt())
}

/// A steady shear state at the temperature unit T = 1, in the quantities both the Grad and
/// the Navier–Stokes solutions produce.
pub(crate) struct SteadyShear<'a> {
    pub dimension: usize,
    pub number_density: f64,
    pub shear_rate: f64,
    pub units: &'a crate::observe::ReducedUnits,
    pub temperature_ratio: f64,
    pub temperature_fractions: &'a [f64],
    pub cooling_rate: f64,
    /// p/(nT).
    pub compressibility: f64,
    /// P_xy.
    pub shear_stress: f64,
    /// (P_xx − P_yy)/p and, in 3D, (P_yy − P_zz)/p.
    pub normal_stress_differences: (f64, Option<f64>),
}

impl SteadyShear<'_> {
    /// The state as a [`crate::Rheology`] with zero errors, through the same reduced units
    /// (paper Eqs. (13)-(15)) the simulations use.
    pub fn rheology(&self) -> crate::Rheology {
        use crate::observe::Estimate;
        let n = self.number_density;
        let a = self.shear_rate;
        let m1 = self.units.mass;
        let s1 = self.units.diameter;
        let rho1 = self.units.material_density;
        let p = self.compressibility * n;
        let frequency = n * s1.powi(self.dimension as i32 - 1) * (1.0 / m1).sqrt();
        crate::Rheology {
            shear_rate: a,
            reduced_viscosity: Some(Estimate::exact(
                self.shear_stress.abs() / (rho1 * s1 * s1 * a * a),
            )),
            reduced_temperature: Some(Estimate::exact(1.0 / (m1 * s1 * s1 * a * a))),
            reduced_pressure: Some(Estimate::exact(p / (rho1 * s1 * s1 * a * a))),
            reduced_shear_rate: Estimate::exact(a / frequency),
            temperature_ratio: Estimate::exact(self.temperature_ratio),
            temperature_fractions: self
                .temperature_fractions
                .iter()
                .map(|&g| Estimate::exact(g))
                .collect(),
            compressibility: Estimate::exact(self.compressibility),
            reduced_cooling_rate: Estimate::exact(self.cooling_rate / frequency),
            first_normal_stress_difference: Estimate::exact(self.normal_stress_differences.0),
            second_normal_stress_difference: self.normal_stress_differences.1.map(Estimate::exact),
            kurtosis: vec![None; self.temperature_fractions.len()],
            energy_balance: Some(Estimate::exact(
                -a * self.shear_stress / (0.5 * self.dimension as f64 * n * self.cooling_rate),
            )),
            rotational_temperature_ratios: Vec::new(),
            mean_spins: Vec::new(),
        }
    }
}

/// A validated copy of the mixture parameters the formulas use.
#[derive(Debug, Clone)]
pub(crate) struct Params {
    /// Number of species.
    pub s: usize,
    /// Dimension d as a float.
    pub d: f64,
    /// Masses m_i.
    pub mass: Vec<f64>,
    /// Diameters σ_i.
    pub diameter: Vec<f64>,
    /// Mole fractions x_i.
    pub x: Vec<f64>,
    /// Total number density n.
    pub n: f64,
    /// α_ij, row-major s × s.
    alpha: Vec<f64>,
    /// χ_ij, row-major s × s (all 1 in the Boltzmann limit).
    chi: Vec<f64>,
    /// Boltzmann limit: no collisional transfer.
    pub dilute: bool,
    /// Solid angle S_d.
    pub solid_angle: f64,
    /// Dimension d as an integer exponent.
    dim: i32,
}

impl Params {
    /// Reads and validates a mixture: masses and diameters finite and positive, mole fractions
    /// in [0, 1] summing to 1, α_ij in (0, 1] and symmetric, χ_ij finite and positive, n > 0.
    pub fn of<const D: usize, M: Mixture<D> + ?Sized>(mixture: &M) -> Result<Self>
    where
        Dim<D>: Dimension,
    {
        let s = mixture.species();
        if s == 0 {
            return Err(Error::Shape {
                name: "species",
                found: 0,
                expected: 1,
            });
        }
        let mut mass = Vec::with_capacity(s);
        let mut diameter = Vec::with_capacity(s);
        let mut x = Vec::with_capacity(s);
        for i in 0..s {
            let m = mixture.mass(i);
            positive("mass", m)?;
            mass.push(m);
            let sigma = mixture.diameter(i);
            positive("diameter", sigma)?;
            diameter.push(sigma);
            let xi = mixture.mole_fraction(i);
            if !(xi.is_finite() && (0.0..=1.0).contains(&xi)) {
                return Err(Error::OutOfRange {
                    name: "mole_fraction",
                    value: xi,
                    expected: "0 <= mole fraction <= 1",
                });
            }
            x.push(xi);
        }
        let sum: f64 = x.iter().sum();
        if (sum - 1.0).abs() > 1e-9 {
            return Err(Error::Composition { sum });
        }
        let n = mixture.number_density();
        positive("number_density", n)?;
        let mut alpha = Vec::with_capacity(s * s);
        let mut chi = Vec::with_capacity(s * s);
        for i in 0..s {
            for j in 0..s {
                let a = mixture.restitution(i, j);
                if !(a.is_finite() && a > 0.0 && a <= 1.0) {
                    return Err(Error::OutOfRange {
                        name: "restitution alpha_ij",
                        value: a,
                        expected: "0 < alpha <= 1",
                    });
                }
                if a != mixture.restitution(j, i) {
                    return Err(Error::AsymmetricRestitution {
                        i,
                        j,
                        alpha_ij: a,
                        alpha_ji: mixture.restitution(j, i),
                    });
                }
                alpha.push(a);
                let c = if mixture.is_dilute() {
                    1.0
                } else {
                    mixture.contact_value(i, j)
                };
                positive("contact value chi_ij", c)?;
                chi.push(c);
            }
        }
        Ok(Self {
            s,
            d: D as f64,
            mass,
            diameter,
            x,
            n,
            alpha,
            chi,
            dilute: mixture.is_dilute(),
            solid_angle: Dim::<D>::SOLID_ANGLE,
            dim: D as i32,
        })
    }

    /// α_ij.
    pub fn alpha(&self, i: usize, j: usize) -> f64 {
        self.alpha[i * self.s + j]
    }
    /// χ_ij (1 in the Boltzmann limit).
    pub fn chi(&self, i: usize, j: usize) -> f64 {
        self.chi[i * self.s + j]
    }
    /// The same parameters with every χ_ij = 1 and no collisional transfer.
    pub fn boltzmann(&self) -> Self {
        Self {
            chi: vec![1.0; self.s * self.s],
            dilute: true,
            ..self.clone()
        }
    }
    /// σ_ij = (σ_i + σ_j)/2.
    pub fn sigma(&self, i: usize, j: usize) -> f64 {
        0.5 * (self.diameter[i] + self.diameter[j])
    }
    /// σ_ij^(d−1).
    pub fn sigma_dm1(&self, i: usize, j: usize) -> f64 {
        self.sigma(i, j).powi(self.dim - 1)
    }
    /// σ_ij^d.
    pub fn sigma_d(&self, i: usize, j: usize) -> f64 {
        self.sigma(i, j).powi(self.dim)
    }
    /// μ_ij = m_i/(m_i + m_j).
    pub fn mu(&self, i: usize, j: usize) -> f64 {
        mass_fraction(self.mass[i], self.mass[j])
    }
    /// Partial density n_i.
    pub fn n_i(&self, i: usize) -> f64 {
        self.x[i] * self.n
    }
    /// True when every α_ij = 1.
    pub fn elastic(&self) -> bool {
        self.alpha.iter().all(|&a| a == 1.0)
    }
    /// Refuses an elastic mixture (every α_ij = 1), which has no steady shear state: shear
    /// heating has nothing to balance it.
    pub fn require_dissipation(&self) -> Result<()> {
        if self.elastic() {
            return Err(Error::OutOfRange {
                name: "restitution alpha_ij",
                value: 1.0,
                expected: "at least one alpha_ij < 1 (elastic particles have no steady shear state)",
            });
        }
        Ok(())
    }
    /// True when all species have the same mass, diameter and restitution coefficients, so
    /// that the mixture is one component with labels.
    pub fn identical_species(&self) -> bool {
        let a = self.alpha[0];
        self.mass.iter().all(|&m| m == self.mass[0])
            && self.diameter.iter().all(|&d| d == self.diameter[0])
            && self.alpha.iter().all(|&v| v == a)
            && self.chi.iter().all(|&c| c == self.chi[0])
    }
    /// Partial temperatures T_i = γ_i T at T = 1 for a binary mixture with T_1/T_2 = exp(s):
    /// γ_2 = 1/(x_1 e^s + x_2), γ_1 = e^s γ_2. One species: T_1 = 1.
    pub fn binary_temperatures(&self, log_ratio: f64) -> Vec<f64> {
        if self.s == 1 {
            return vec![1.0];
        }
        let r = log_ratio.exp();
        let g2 = 1.0 / (self.x[0] * r + self.x[1]);
        vec![r * g2, g2]
    }
}

fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            expected: "a finite value > 0",
        })
    }
}

/// Checks a list of partial temperatures against the mixture: one finite positive value per
/// species.
pub(crate) fn check_temperatures(params: &Params, temperatures: &[f64]) -> Result<()> {
    if temperatures.len() != params.s {
        return Err(Error::Shape {
            name: "partial_temperatures",
            found: temperatures.len(),
            expected: params.s,
        });
    }
    for &t in temperatures {
        positive("partial temperature", t)?;
    }
    Ok(())
}

/// Mixture temperature T = Σ x_i T_i.
pub(crate) fn mixture_temperature(params: &Params, temperatures: &[f64]) -> f64 {
    params.x.iter().zip(temperatures).map(|(x, t)| x * t).sum()
}

/// |F| below which a refined root of a scaled residual F ∈ [−1, 1] is accepted outright.
/// Brent refines s to ~1e−15 and F is mostly gentle, leaving |F| ≲ 1e−10 at a root.
const ROOT_RESIDUAL: f64 = 1e-6;

/// Whether a refined sign change `s` of F, with |F(s)| = `at_root`, is a root and not a jump.
///
/// Near-elastic tracers make F a steep step (|dF/ds| ~ 1e9, and F loses digits to the
/// cancellation in the loss terms), so |F| at a true root can exceed [`ROOT_RESIDUAL`]. Such a
/// root is still continuous: |F| grows away from it, to many times |F(s)| a step of
/// 1e−12 (1 + |s|) away on either side. Across a jump or pole (a singular collision matrix)
/// |F| stays of the same order on both sides instead.
fn is_root(residual: &mut dyn FnMut(f64) -> f64, s: f64, at_root: f64) -> bool {
    if at_root <= ROOT_RESIDUAL {
        return true;
    }
    let h = 1e-12 * (1.0 + s.abs());
    let (below, above) = (residual(s - h).abs(), residual(s + h).abs());
    below.is_finite() && above.is_finite() && at_root <= 0.1 * below.min(above)
}

/// A root of a temperature-ratio residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LogRatioRoot {
    /// s = ln(T_1/T_2) of the root nearest equipartition.
    pub s: f64,
    /// Number of distinct roots found for s ∈ [−40, 40].
    pub roots: usize,
}

/// The root of a scaled residual F(s) ∈ [−1, 1] in s = ln(T_1/T_2) nearest to equipartition
/// (s = 0), scanning s ∈ [−40, 40], with the number of roots found.
///
/// Every sign change is refined by Brent's method and then re-checked: a point where |F| is
/// neither small nor continuously rising away from it is a jump of F across a singular
/// point, not a root, and is discarded. F may
/// return NaN where its equations are singular; the error then names where.
pub(crate) fn log_ratio_root(
    what: &'static str,
    residual: &mut dyn FnMut(f64) -> f64,
) -> Result<LogRatioRoot> {
    let mut singular: Vec<f64> = Vec::new();
    let mut tracked = |s: f64| {
        let f = residual(s);
        if !f.is_finite() {
            singular.push(s);
        }
        f
    };
    // Equipartition is never a grid node; an exact zero there (identical species) comes
    // first, so that the refined copy of it is merged into s = 0 exactly.
    let mut candidates = Vec::new();
    if tracked(0.0) == 0.0 {
        candidates.push(0.0);
    }
    candidates.extend(numerics::scan_roots(&mut tracked, -40.0, 40.0, 0.1, 0.0372));
    let mut roots: Vec<f64> = Vec::new();
    let mut jumps: Vec<(f64, f64)> = Vec::new();
    for s in candidates {
        let f = tracked(s);
        if f.is_finite() && is_root(&mut tracked, s, f.abs()) {
            if roots.iter().all(|r| (r - s).abs() > 1e-9) {
                roots.push(s);
            }
        } else {
            jumps.push((s, f));
        }
    }
    if let Some(&s) = roots.iter().min_by(|a, b| a.abs().total_cmp(&b.abs())) {
        return Ok(LogRatioRoot {
            s,
            roots: roots.len(),
        });
    }
    let detail = if let Some(&(s, f)) = jumps.first() {
        format!(
            "the temperature-ratio residual changes sign only across a singular point: \
             |F| = {:e} at ln(T1/T2) = {s:e}, not a root",
            f.abs()
        )
    } else if let Some(&s) = singular.first() {
        format!(
            "no root of the temperature-ratio residual for ln(T1/T2) in [-40, 40]; its \
             equations are singular at s = {s:e} ({} singular points scanned)",
            singular.len()
        )
    } else {
        "no sign change of the temperature-ratio residual for ln(T1/T2) in [-40, 40]".to_string()
    };
    Err(Error::NoConvergence { what, detail })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detail(r: Result<LogRatioRoot>) -> String {
        match r {
            Err(Error::NoConvergence { detail, .. }) => detail,
            other => panic!("expected NoConvergence, got {other:?}"),
        }
    }

    #[test]
    fn nearest_root_and_count() {
        let mut f = |s: f64| {
            let g = (s - 1.0) * (s + 2.0);
            g / (1.0 + g.abs())
        };
        let root = log_ratio_root("test", &mut f).unwrap();
        assert!((root.s - 1.0).abs() < 1e-14);
        assert_eq!(root.roots, 2);
        let mut zero = |s: f64| s / (1.0 + s.abs());
        assert_eq!(
            log_ratio_root("test", &mut zero).unwrap(),
            LogRatioRoot { s: 0.0, roots: 1 }
        );
    }

    #[test]
    fn steep_root_is_accepted() {
        let mut f = |s: f64| (1e9 * (s - 0.5)).tanh();
        let root = log_ratio_root("test", &mut f).unwrap();
        assert!((root.s - 0.5).abs() < 1e-14);
    }

    #[test]
    fn jump_is_not_a_root() {
        let mut f = |s: f64| if s < 1.3 { 0.4 } else { -0.6 };
        let d = detail(log_ratio_root("test", &mut f));
        assert!(
            d.contains("singular point") && d.contains("not a root"),
            "{d}"
        );
        // A pole with a sign change: F = 1/(s − 1.3), scaled.
        let mut pole = |s: f64| {
            let g = 1.0 / (s - 1.3);
            g / (1.0 + g.abs())
        };
        let d = detail(log_ratio_root("test", &mut pole));
        assert!(d.contains("not a root"), "{d}");
    }

    #[test]
    fn singular_equations_are_named() {
        let mut f = |s: f64| if s > 2.0 { f64::NAN } else { 1.0 };
        let d = detail(log_ratio_root("test", &mut f));
        assert!(d.contains("singular at s = 2.0"), "{d}");
        let mut none = |_: f64| 1.0;
        let d = detail(log_ratio_root("test", &mut none));
        assert!(d.contains("no sign change"), "{d}");
    }
}
