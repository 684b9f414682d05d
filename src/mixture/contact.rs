//! Pair correlation at contact, χ_ij.
//!
//! The paper uses the Jenkins–Mancini form for disks, Eq. (16), and the
//! Boublík–Grundke–Henderson (BMCSL) form for spheres, Eq. (17). Both are
//!
//! χ_ij = 1/(1−φ) + c₁ β q_ij/(1−φ)² + c₂ (β q_ij)²/(1−φ)³,
//!
//! with q_ij = σ_iσ_j/σ_ij, β = v_d Σ_k n_k σ_k^(d−1), and (c₁, c₂) = (9/16, 0) in 2D,
//! (3/2, 1/2) in 3D; for one species β q = φ and they reduce to Henderson's
//! (1 − 7φ/16)/(1−φ)² and Carnahan–Starling's (1 − φ/2)/(1−φ)³. The coefficients live in
//! [`Dimension`].

use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};

/// How the mixture's pair correlation at contact is modelled.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ContactModel {
    /// The paper's Enskog contact values, Eqs. (16) for disks and (17) for spheres.
    #[default]
    Enskog,
    /// The Boltzmann (dilute) limit: χ_ij = 1, no collisional transfer and no contact
    /// shift. The packing fraction then only sets the number density.
    Boltzmann,
    /// User-supplied contact values, an s×s symmetric table of positive numbers, used with
    /// the full Enskog kernel (collisional transfer and contact shift).
    Table(Vec<Vec<f64>>),
}

impl ContactModel {
    /// True for the Boltzmann limit.
    pub fn is_dilute(&self) -> bool {
        matches!(self, ContactModel::Boltzmann)
    }

    /// Contact values χ_ij as a flat s×s row-major table for the given species.
    ///
    /// `partial_densities` are the n_i, `diameters` the σ_i.
    pub fn contact_values<const D: usize>(
        &self,
        partial_densities: &[f64],
        diameters: &[f64],
    ) -> Result<Vec<f64>>
    where
        Dim<D>: Dimension,
    {
        let s = diameters.len();
        match self {
            ContactModel::Boltzmann => Ok(vec![1.0; s * s]),
            ContactModel::Enskog => {
                let phi: f64 = partial_densities
                    .iter()
                    .zip(diameters)
                    .map(|(n, sigma)| n * Dim::<D>::VOLUME_FACTOR * sigma.powi(D as i32))
                    .sum();
                let beta: f64 = partial_densities
                    .iter()
                    .zip(diameters)
                    .map(|(n, sigma)| n * Dim::<D>::VOLUME_FACTOR * sigma.powi(D as i32 - 1))
                    .sum();
                let mut table = Vec::with_capacity(s * s);
                for i in 0..s {
                    for j in 0..s {
                        let sigma_ij = 0.5 * (diameters[i] + diameters[j]);
                        let q = diameters[i] * diameters[j] / sigma_ij;
                        table.push(enskog_contact_value::<D>(phi, beta * q));
                    }
                }
                Ok(table)
            }
            ContactModel::Table(rows) => {
                if rows.len() != s {
                    return Err(Error::Shape {
                        name: "contact value table",
                        found: rows.len(),
                        expected: s,
                    });
                }
                let mut table = Vec::with_capacity(s * s);
                for row in rows {
                    if row.len() != s {
                        return Err(Error::Shape {
                            name: "contact value table row",
                            found: row.len(),
                            expected: s,
                        });
                    }
                    for &chi in row {
                        crate::error::check(
                            "contact value chi_ij",
                            chi,
                            chi > 0.0,
                            "a finite number > 0",
                        )?;
                        table.push(chi);
                    }
                }
                for i in 0..s {
                    for j in 0..i {
                        if table[i * s + j] != table[j * s + i] {
                            return Err(Error::OutOfRange {
                                name: "contact value table",
                                value: table[i * s + j] - table[j * s + i],
                                expected: "a symmetric table (chi_ij = chi_ji)",
                            });
                        }
                    }
                }
                Ok(table)
            }
        }
    }
}

/// The contact value 1/(1−φ) + c₁ y/(1−φ)² + c₂ y²/(1−φ)³ with y = β σ_iσ_j/σ_ij.
pub fn enskog_contact_value<const D: usize>(packing_fraction: f64, beta_q: f64) -> f64
where
    Dim<D>: Dimension,
{
    let free = 1.0 - packing_fraction;
    1.0 / free
        + Dim::<D>::CONTACT_LINEAR * beta_q / (free * free)
        + Dim::<D>::CONTACT_QUADRATIC * beta_q * beta_q / (free * free * free)
}

/// One-species contact value: Henderson's (1 − 7φ/16)/(1−φ)² for disks and
/// Carnahan–Starling's (1 − φ/2)/(1−φ)³ for spheres.
pub fn monodisperse_contact_value<const D: usize>(packing_fraction: f64) -> f64
where
    Dim<D>: Dimension,
{
    enskog_contact_value::<D>(packing_fraction, packing_fraction)
}
