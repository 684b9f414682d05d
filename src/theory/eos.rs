//! Enskog equation of state of a mixture with partial temperatures.
//!
//! In a homogeneous isotropic state the trace of the collisional transfer, the paper's
//! Eq. (8) at zero shear, needs only the second moments, so with the kinetic part nT
//!
//! p = nT + C_d Σ_i Σ_j μ_ji (1+α_ij) χ_ij σ_ij^d n_i n_j T_i,  C_d = S_d/(2d)
//!
//! (π/2 for disks, 2π/3 for spheres) holds for any isotropic f_i once the T_i are known. At
//! α_ij = 1 and T_i = T it is 1 + C_d n Σ_ij x_i x_j σ_ij^d χ_ij, independent of the masses:
//! Henderson's (disks) and Carnahan–Starling's (spheres) equations of state for one species,
//! 1 + 2φχ and 1 + 4φχ, with the contact values (16)-(17). In the Boltzmann limit p = nT.

use super::{Params, check_temperatures, mixture_temperature};
use crate::dim::{Dim, Dimension};
use crate::error::Result;
use crate::mixture::Mixture;

/// p/(nT) at the given partial temperatures (validated by the caller).
pub(crate) fn compressibility_of(p: &Params, temps: &[f64]) -> f64 {
    if p.dilute {
        return 1.0;
    }
    let c_d = p.solid_angle / (2.0 * p.d);
    let mut sum = 0.0;
    for i in 0..p.s {
        for j in 0..p.s {
            sum += p.mu(j, i)
                * (1.0 + p.alpha(i, j))
                * p.chi(i, j)
                * p.sigma_d(i, j)
                * p.x[i]
                * p.x[j]
                * temps[i];
        }
    }
    1.0 + c_d * p.n * sum / mixture_temperature(p, temps)
}

/// The Enskog compressibility factor p/(nT) of a mixture whose species have the given partial
/// temperatures (any units; T = Σ x_i T_i), any number of species.
///
/// Exact within Enskog theory for isotropic velocity distributions; 1 in the Boltzmann
/// limit. Errors: one finite positive temperature per species, and a valid mixture.
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::theory;
/// // Elastic disks at φ = 0.2: Henderson's 1 + 2φχ.
/// let mix = DiscreteMixture::<2>::binary().packing_fraction(0.2).build()?;
/// let z = theory::enskog_compressibility::<2>(&mix, &[1.0, 1.0])?;
/// assert!((z - 1.5703125).abs() < 1e-12);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn enskog_compressibility<const D: usize>(
    mixture: &(impl Mixture<D> + ?Sized),
    partial_temperatures: &[f64],
) -> Result<f64>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    check_temperatures(&p, partial_temperatures)?;
    Ok(compressibility_of(&p, partial_temperatures))
}

/// The elastic limit of [`enskog_compressibility`]: α_ij = 1 and equal temperatures,
/// p/(nT) = 1 + C_d n Σ_ij x_i x_j σ_ij^d χ_ij, whatever the mixture's α_ij and masses.
///
/// Errors: an invalid mixture.
pub fn elastic_compressibility<const D: usize>(mixture: &(impl Mixture<D> + ?Sized)) -> Result<f64>
where
    Dim<D>: Dimension,
{
    let p = Params::of::<D, _>(mixture)?;
    if p.dilute {
        return Ok(1.0);
    }
    let c_d = p.solid_angle / (2.0 * p.d);
    let mut sum = 0.0;
    for i in 0..p.s {
        for j in 0..p.s {
            sum += p.x[i] * p.x[j] * p.sigma_d(i, j) * p.chi(i, j);
        }
    }
    Ok(1.0 + c_d * p.n * sum)
}
