//! Checks of a user's initial state, shared by the routes: one entry per particle, finite
//! values, and no total momentum, each refused with an [`Error::InitialState`] that names
//! the argument and says what to do.

use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result};

/// Relative tolerance of the momentum check: |Σ m V| ≤ this × Σ m |V|.
pub(crate) const MOMENTUM_TOLERANCE: f64 = 1e-9;

/// `found` entries of `name` where the species counts `counts` (in species order) call for
/// their sum.
pub(crate) fn check_count(name: &'static str, found: usize, counts: &[usize]) -> Result<()> {
    let expected: usize = counts.iter().sum();
    if found == expected {
        return Ok(());
    }
    Err(Error::InitialState {
        name,
        problem: format!(
            "{found} entries given, {expected} expected (species counts {counts:?}, in species \
             order)"
        ),
        fix: "give one entry per particle, the species one after another with the counts the \
              solver's species_counts() reports for this configuration",
    })
}

/// Every vector of `values` finite.
pub(crate) fn check_finite<const D: usize>(name: &'static str, values: &[VecD<D>]) -> Result<()>
where
    Dim<D>: Dimension,
{
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(Error::InitialState {
            name,
            problem: format!("particle {k} has the non-finite value {:?}", values[k]),
            fix: "give finite components only",
        }),
    }
}

/// No total momentum: |Σ m V| ≤ [`MOMENTUM_TOLERANCE`] Σ m |V|, with the species stored one
/// after another at `offsets` and of masses `masses`.
pub(crate) fn check_momentum<const D: usize>(
    velocities: &[VecD<D>],
    offsets: &[usize],
    masses: &[f64],
) -> Result<()>
where
    Dim<D>: Dimension,
{
    let (mut momentum, mut scale) = (VecD::<D>::ZERO, 0.0);
    for (i, &m) in masses.iter().enumerate() {
        for v in &velocities[offsets[i]..offsets[i + 1]] {
            momentum += *v * m;
            scale += m * v.length();
        }
    }
    if momentum.length() <= MOMENTUM_TOLERANCE * scale {
        return Ok(());
    }
    Err(Error::InitialState {
        name: "velocities",
        problem: format!(
            "the total momentum {momentum:?} is not zero: |sum m V| = {:e} exceeds 1e-9 sum m|V| \
             = {:e}",
            momentum.length(),
            MOMENTUM_TOLERANCE * scale
        ),
        fix: "subtract the drift, the mass-weighted mean velocity sum m V / sum m, from every \
              velocity",
    })
}
