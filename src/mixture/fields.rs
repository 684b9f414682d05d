//! A [`DiscreteMixture`] read back from its serialised fields: through the builder, so that a
//! file cannot hold a mixture the builder would refuse.

use super::{ContactModel, DiscreteMixture};
use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};

/// The fields of a [`DiscreteMixture`] as they are written, read back through the builder.
#[derive(serde::Deserialize)]
pub(super) struct MixtureFields {
    masses: Vec<f64>,
    diameters: Vec<f64>,
    mole_fractions: Vec<f64>,
    restitution: Vec<f64>,
    number_density: f64,
    contact: ContactModel,
    // Derived from the rest; the builder recomputes it.
    #[allow(dead_code)]
    contact_values: Vec<f64>,
}

impl<const D: usize> TryFrom<MixtureFields> for DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    type Error = Error;
    fn try_from(f: MixtureFields) -> Result<Self> {
        let s = f.masses.len();
        if f.restitution.len() != s * s {
            return Err(Error::Shape {
                name: "restitution",
                found: f.restitution.len(),
                expected: s * s,
            });
        }
        let alpha = f
            .restitution
            .chunks(s.max(1))
            .map(<[f64]>::to_vec)
            .collect();
        let mut b = Self::builder()
            .restitution_matrix(alpha)
            .number_density(f.number_density)
            .contact(f.contact);
        for i in 0..s {
            let at = |v: &[f64]| v.get(i).copied().unwrap_or(f64::NAN);
            b = b.species(f.masses[i], at(&f.diameters), at(&f.mole_fractions));
        }
        b.build()
    }
}
