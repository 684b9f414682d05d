//! Where a simulation starts: the temperature at which a sheared state is near its steady
//! balance of Eq. (2).
//!
//! A run started far from the steady temperature spends its warm-up heating or cooling
//! towards it; at weak dissipation (α near 1) that takes hundreds of collisions per particle.
//! [`steady_temperature`] estimates it from the Chapman–Enskog Navier–Stokes solution
//! ([`crate::theory::navier_stokes_usf`]): T = θ m_1 σ_1² a², with θ the reduced temperature
//! of Eq. (14), for any number of species. Where the theory has no answer (elastic
//! particles, or partial temperatures it cannot solve for) it says why instead of picking a
//! number, so a driver can tell its user.
//!
//! The solvers themselves take the temperature through their configuration
//! ([`crate::EdmdConfig::temperature`], [`crate::EsmcConfig::initial_temperature`]); this module
//! sits above them and above the theory, so neither solver depends on the theory.

use crate::dim::{Dim, Dimension};
use crate::error::{Result, check};
use crate::mixture::Mixture;

/// The outcome of [`steady_temperature`].
#[derive(Debug, Clone, PartialEq)]
pub enum StartTemperature {
    /// The Navier–Stokes estimate of the steady temperature.
    Steady(f64),
    /// No estimate; the reason, to pass on to the user.
    Unknown(String),
}

impl StartTemperature {
    /// The estimate, or `fallback` when there is none.
    pub fn or(&self, fallback: f64) -> f64 {
        match self {
            StartTemperature::Steady(t) => *t,
            StartTemperature::Unknown(_) => fallback,
        }
    }
}

/// The Navier–Stokes estimate T = θ m_1 σ_1² a² of the steady temperature of uniform shear
/// flow of `mixture` at `shear_rate`.
///
/// [`StartTemperature::Unknown`] carries the theory's reason where it has no solution: all
/// α_ij = 1 (elastic particles heat up without end), or no partial temperatures found.
///
/// Errors: [`crate::Error::OutOfRange`] for a shear rate that is zero or not finite (the
/// cooling state has no steady temperature).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::start::{StartTemperature, steady_temperature};
/// let mix = DiscreteMixture::<2>::binary().mass_ratio(4.0).restitution(0.9)
///     .packing_fraction(0.2).build()?;
/// let StartTemperature::Steady(t) = steady_temperature(&mix, 2.0)? else { panic!() };
/// // T scales as a²: θ is a property of the state.
/// let at_one = steady_temperature(&mix, 1.0)?.or(f64::NAN);
/// assert!((t / at_one - 4.0).abs() < 1e-12);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn steady_temperature<const D: usize, M: Mixture<D> + ?Sized>(
    mixture: &M,
    shear_rate: f64,
) -> Result<StartTemperature>
where
    Dim<D>: Dimension,
{
    check(
        "shear_rate",
        shear_rate,
        shear_rate.is_finite() && shear_rate != 0.0,
        "a finite, nonzero shear rate",
    )?;
    let theta = match crate::theory::navier_stokes_usf::<D>(mixture) {
        Ok(ns) => ns.rheology().reduced_temperature.map(|t| t.mean),
        Err(e) => return Ok(StartTemperature::Unknown(e.to_string())),
    };
    Ok(match theta.filter(|t| t.is_finite() && *t > 0.0) {
        Some(theta) => {
            let sigma = mixture.diameter(0);
            StartTemperature::Steady(theta * mixture.mass(0) * (sigma * shear_rate).powi(2))
        }
        None => StartTemperature::Unknown(
            "the Navier-Stokes solution has no finite positive steady temperature here".into(),
        ),
    })
}

/// The temperature a run at `shear_rate` starts from, and a note for the user when it falls
/// back to `fallback`: the steady estimate of [`steady_temperature`] under shear, `fallback`
/// in the cooling state (`shear_rate` zero) or where the theory has no estimate.
///
/// This is the one decision the command-line driver and the sweeps share for MD, so that a
/// state point and a seed give one answer in both. (ESMC, given no temperature, makes the
/// same kind of estimate from its own collision table; see
/// [`crate::EsmcConfig::initial_temperature`].)
///
/// Errors: [`crate::Error::OutOfRange`] for a shear rate that is not finite.
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::start::{start_temperature, steady_temperature};
/// let mix = DiscreteMixture::<3>::binary().restitution(0.7).packing_fraction(0.1).build()?;
/// let (t, note) = start_temperature(&mix, 1.0, 1.0)?;
/// assert_eq!(t, steady_temperature(&mix, 1.0)?.or(f64::NAN));
/// assert!(note.is_none());
/// // The cooling state keeps the configured temperature.
/// assert_eq!(start_temperature(&mix, 0.0, 2.5)?, (2.5, None));
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn start_temperature<const D: usize, M: Mixture<D> + ?Sized>(
    mixture: &M,
    shear_rate: f64,
    fallback: f64,
) -> Result<(f64, Option<String>)>
where
    Dim<D>: Dimension,
{
    check(
        "shear_rate",
        shear_rate,
        shear_rate.is_finite(),
        "a finite shear rate",
    )?;
    if shear_rate == 0.0 {
        return Ok((fallback, None));
    }
    Ok(match steady_temperature(mixture, shear_rate)? {
        StartTemperature::Steady(t) => (t, None),
        StartTemperature::Unknown(why) => (
            fallback,
            Some(format!(
                "starts at T = {fallback} (no estimate of the steady temperature: {why})"
            )),
        ),
    })
}
