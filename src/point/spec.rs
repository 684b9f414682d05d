//! What a state point is, as data: the species, the restitution of every pair, the density,
//! the shear rate and, for rough particles, the tangential restitution and the moments of
//! inertia. Every type here reads from and writes to JSON or TOML (with the `serde` feature),
//! so a point given on the command line, in a mixture file or by a script is the same value.

use crate::collision::RoughInelastic;
use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::mixture::{DiscreteMixture, Mixture as _};

/// One species: mass m_i, diameter σ_i and mole fraction x_i.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Species {
    /// Mass m_i (> 0).
    pub mass: f64,
    /// Diameter σ_i (> 0).
    pub diameter: f64,
    /// Mole fraction x_i (≥ 0; the fractions sum to 1).
    pub fraction: f64,
}

/// A value for one pair of species, numbered from 1 as in α_12.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PairValue {
    /// Species i, from 1.
    pub i: usize,
    /// Species j, from 1.
    pub j: usize,
    /// The value for the pair (i, j), which is also that of (j, i).
    pub value: f64,
}

impl PairValue {
    /// Parses `I:J:VALUE`, the form of `--alpha-pair` and `--beta-pair`; `flag` names the
    /// source in errors.
    pub fn parse(text: &str, flag: &'static str) -> Result<Self> {
        let bad = || Error::InvalidInput {
            name: flag,
            value: text.to_string(),
            expected: "I:J:VALUE with species numbers I, J from 1 and a number, e.g. 1:2:0.8",
        };
        let parts: Vec<&str> = text.split(':').collect();
        let [i, j, value] = parts[..] else {
            return Err(bad());
        };
        Ok(Self {
            i: i.trim().parse().map_err(|_| bad())?,
            j: j.trim().parse().map_err(|_| bad())?,
            value: value.trim().parse().map_err(|_| bad())?,
        })
    }

    /// The pair's indices from 0, checked against `species`.
    fn indices(&self, species: usize, what: &'static str) -> Result<(usize, usize)> {
        for k in [self.i, self.j] {
            if k == 0 || k > species {
                return Err(Error::OutOfRange {
                    name: what,
                    value: k as f64,
                    expected: "a species number from 1 to the number of species",
                });
            }
        }
        Ok((self.i - 1, self.j - 1))
    }
}

impl Species {
    /// Parses `MASS:DIAMETER:FRACTION`, the form of `--species`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || Error::InvalidInput {
            name: "--species",
            value: text.to_string(),
            expected: "MASS:DIAMETER:FRACTION, three numbers, e.g. 1:1:0.5",
        };
        let parts: Vec<f64> = text
            .split(':')
            .map(|p| p.trim().parse::<f64>().map_err(|_| bad()))
            .collect::<Result<_>>()?;
        let [mass, diameter, fraction] = parts[..] else {
            return Err(bad());
        };
        Ok(Self {
            mass,
            diameter,
            fraction,
        })
    }
}

/// A mixture as data: the species, α for every pair (one value, then single pairs over it),
/// the packing fraction and the contact model.
///
/// ```
/// use granular_rheology::Mixture;
/// use granular_rheology::point::{MixtureSpec, PairValue};
/// let spec = MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2);
/// let mix = spec.mixture::<2>()?;
/// assert_eq!((mix.mass(0), mix.mass(1)), (1.0, 0.25));
/// // One pair of a ternary mixture made more dissipative.
/// let mut ternary = MixtureSpec::binary(1.0, 1.0, 0.5, 0.9, 0.1);
/// ternary.species.push(ternary.species[1]);
/// for s in &mut ternary.species { s.fraction = 1.0 / 3.0; }
/// ternary.alpha_pairs.push(PairValue { i: 1, j: 3, value: 0.5 });
/// assert_eq!(ternary.mixture::<3>()?.restitution(2, 0), 0.5);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MixtureSpec {
    /// The species; the first sets the reduced units (m_1, σ_1).
    pub species: Vec<Species>,
    /// α of every pair not in `alpha_pairs`.
    pub alpha: f64,
    /// α of single pairs, over `alpha`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub alpha_pairs: Vec<PairValue>,
    /// Packing fraction φ.
    pub packing_fraction: f64,
    /// The Boltzmann limit: χ_ij = 1 and no collisional transfer.
    #[cfg_attr(feature = "serde", serde(default))]
    pub boltzmann: bool,
}

impl MixtureSpec {
    /// A binary mixture with m_1 = σ_1 = 1: species 2 has mass 1/`mass_ratio` and diameter
    /// 1/`size_ratio`; x_1 = `x1`, every α_ij = `alpha`, φ = `phi`.
    pub fn binary(mass_ratio: f64, size_ratio: f64, x1: f64, alpha: f64, phi: f64) -> Self {
        Self {
            species: vec![
                Species {
                    mass: 1.0,
                    diameter: 1.0,
                    fraction: x1,
                },
                Species {
                    mass: 1.0 / mass_ratio,
                    diameter: 1.0 / size_ratio,
                    fraction: 1.0 - x1,
                },
            ],
            alpha,
            alpha_pairs: Vec::new(),
            packing_fraction: phi,
            boltzmann: false,
        }
    }

    /// The mixture in dimension `D`; an error names the field out of range.
    pub fn mixture<const D: usize>(&self) -> Result<DiscreteMixture<D>>
    where
        Dim<D>: Dimension,
    {
        let s = self.species.len();
        let mut alpha = vec![vec![self.alpha; s]; s];
        for p in &self.alpha_pairs {
            let (i, j) = p.indices(s, "alpha_pairs species")?;
            alpha[i][j] = p.value;
            alpha[j][i] = p.value;
        }
        let mut b = DiscreteMixture::<D>::builder()
            .restitution_matrix(alpha)
            .packing_fraction(self.packing_fraction);
        for sp in &self.species {
            b = b.species(sp.mass, sp.diameter, sp.fraction);
        }
        if self.boltzmann {
            b = b.boltzmann();
        }
        b.build()
    }
}

/// Rough particles as data: β for every pair (one value, then single pairs over it) and the
/// reduced moment of inertia q = I/(m (σ/2)²) of every species.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RoughSpec {
    /// β of every pair not in `beta_pairs`: −1 smooth … 1 perfectly rough.
    pub beta: f64,
    /// β of single pairs, over `beta`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub beta_pairs: Vec<PairValue>,
    /// q of every species (0 < q ≤ 2/3); `None`: 1/2 for disks, 2/5 for spheres.
    #[cfg_attr(feature = "serde", serde(default))]
    pub inertia: Option<f64>,
}

impl RoughSpec {
    /// The rough rule for `mixture`.
    pub fn rule<const D: usize>(&self, mixture: &DiscreteMixture<D>) -> Result<RoughInelastic>
    where
        Dim<D>: Dimension,
    {
        let s = mixture.species();
        let mut rule = RoughInelastic::new(mixture).beta(self.beta)?;
        for p in &self.beta_pairs {
            let (i, j) = p.indices(s, "beta_pairs species")?;
            rule = rule.beta_pair(i, j, p.value)?;
        }
        match self.inertia {
            Some(q) => rule.inertia(q),
            None => Ok(rule),
        }
    }

    /// The β matrix of `species` species.
    pub fn beta_matrix(&self, species: usize) -> Vec<Vec<f64>> {
        let mut beta = vec![vec![self.beta; species]; species];
        for p in &self.beta_pairs {
            if (1..=species).contains(&p.i) && (1..=species).contains(&p.j) {
                beta[p.i - 1][p.j - 1] = p.value;
                beta[p.j - 1][p.i - 1] = p.value;
            }
        }
        beta
    }
}

/// A state point: the dimension, the mixture, the shear rate (0: the homogeneous cooling
/// state) and, for rough particles, their roughness.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PointSpec {
    /// d: 2 (disks) or 3 (spheres).
    pub dimension: usize,
    /// The mixture.
    pub mixture: MixtureSpec,
    /// Shear rate a; 0 gives the homogeneous cooling state.
    pub shear_rate: f64,
    /// Rough particles; `None` for smooth ones.
    #[cfg_attr(feature = "serde", serde(default))]
    pub rough: Option<RoughSpec>,
}

impl PointSpec {
    /// Checks the dimension (the rest is checked where the mixture is built).
    pub fn check_dimension(&self) -> Result<()> {
        if matches!(self.dimension, 2 | 3) {
            Ok(())
        } else {
            Err(Error::OutOfRange {
                name: "dimension",
                value: self.dimension as f64,
                expected: "2 (disks) or 3 (spheres)",
            })
        }
    }
}
