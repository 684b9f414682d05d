//! Mixtures of smooth inelastic hard disks or spheres.
//!
//! A mixture is s species with masses m_i, diameters σ_i and mole fractions x_i, a symmetric
//! matrix of normal restitution coefficients α_ij ∈ (0, 1], a total number density n (or
//! packing fraction φ = v_d Σ_i n_i σ_i^d) and contact values χ_ij (paper Eqs. (16)-(17)).
//! The derived quantities follow the paper's Sec. II: σ_ij = (σ_i + σ_j)/2,
//! μ_ij = m_i/(m_i + m_j), n_i = x_i n, φ_i = n_i v_d σ_i^d, material densities
//! ϱ_i = m_i/(v_d σ_i^d), and the 1–1 mean free path λ_11 = 1/(√2 n_1 σ̃_11) with σ̃ the total
//! cross-section (under Eq. (11)).
//!
//! Solvers never query a [`Mixture`] in their hot loops: they compile it once into a
//! [`PairTable`].

mod contact;

pub use contact::{ContactModel, enskog_contact_value, monodisperse_contact_value};

use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result, check};

#[cfg(feature = "serde")]
mod fields;

/// Fails unless every mole fraction is positive: the solvers simulate each species with
/// particles of its own, where theory admits an absent one (x_i = 0).
pub(crate) fn require_every_species(mole_fractions: &[f64]) -> Result<()> {
    if mole_fractions.contains(&0.0) {
        return Err(Error::OutOfRange {
            name: "mole_fraction",
            value: 0.0,
            expected: "a positive mole fraction for every simulated species \
                       (leave an absent species out of the mixture)",
        });
    }
    Ok(())
}

/// A granular mixture as the solvers and the theory see it.
///
/// Species are indexed `0..species()`; the paper's species 1 is index 0 and sets the
/// reduced units of Eqs. (13)-(15).
pub trait Mixture<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Number of species s.
    fn species(&self) -> usize;
    /// Mass m_i.
    fn mass(&self, i: usize) -> f64;
    /// Diameter σ_i.
    fn diameter(&self, i: usize) -> f64;
    /// Mole fraction x_i = n_i/n.
    fn mole_fraction(&self, i: usize) -> f64;
    /// Normal restitution coefficient α_ij = α_ji.
    fn restitution(&self, i: usize, j: usize) -> f64;
    /// Total number density n.
    fn number_density(&self) -> f64;
    /// Pair correlation at contact χ_ij (1 in the Boltzmann limit).
    fn contact_value(&self, i: usize, j: usize) -> f64;
    /// True in the Boltzmann (dilute) limit: χ = 1, no collisional transfer, no contact
    /// shift.
    fn is_dilute(&self) -> bool;

    /// Partial number density n_i = x_i n.
    fn partial_density(&self, i: usize) -> f64 {
        self.mole_fraction(i) * self.number_density()
    }
    /// Partial packing fraction φ_i = n_i v_d σ_i^d.
    fn partial_packing_fraction(&self, i: usize) -> f64 {
        self.partial_density(i) * Dim::<D>::VOLUME_FACTOR * self.diameter(i).powi(D as i32)
    }
    /// Packing (solid area or volume) fraction φ = Σ_i φ_i.
    fn packing_fraction(&self) -> f64 {
        (0..self.species())
            .map(|i| self.partial_packing_fraction(i))
            .sum()
    }
    /// Contact distance σ_ij = (σ_i + σ_j)/2.
    fn contact_distance(&self, i: usize, j: usize) -> f64 {
        0.5 * (self.diameter(i) + self.diameter(j))
    }
    /// Mass fraction μ_ij = m_i/(m_i + m_j).
    fn mass_fraction(&self, i: usize, j: usize) -> f64 {
        mass_fraction(self.mass(i), self.mass(j))
    }
    /// Reduced mass m_i m_j/(m_i + m_j).
    fn reduced_mass(&self, i: usize, j: usize) -> f64 {
        reduced_mass(self.mass(i), self.mass(j))
    }
    /// Material density ϱ_i = m_i/(v_d σ_i^d): 4m_i/(πσ_i²) for disks, 6m_i/(πσ_i³) for
    /// spheres.
    fn material_density(&self, i: usize) -> f64 {
        self.mass(i) / (Dim::<D>::VOLUME_FACTOR * self.diameter(i).powi(D as i32))
    }
    /// Mass density Σ_i n_i m_i.
    fn mass_density(&self) -> f64 {
        (0..self.species())
            .map(|i| self.partial_density(i) * self.mass(i))
            .sum()
    }
    /// Total cross-section σ̃_ij: 2σ_ij for disks, πσ_ij² for spheres.
    fn cross_section(&self, i: usize, j: usize) -> f64 {
        Dim::<D>::CROSS_SECTION_FACTOR * self.contact_distance(i, j).powi(D as i32 - 1)
    }
    /// Mean free path of species i among its own kind, λ_ii = 1/(√2 n_i σ̃_ii); infinite
    /// when x_i = 0.
    fn species_mean_free_path(&self, i: usize) -> f64 {
        1.0 / (core::f64::consts::SQRT_2 * self.partial_density(i) * self.cross_section(i, i))
    }
    /// The paper's λ_11 (under Eq. (11)), the length unit of its ESMC time step.
    fn mean_free_path(&self) -> f64 {
        self.species_mean_free_path(0)
    }
    /// Compiles the mixture into the table the solvers use.
    fn pair_table(&self) -> Result<PairTable> {
        PairTable::from_mixture::<D, _>(self)
    }
}

/// μ_ij = m_i/(m_i + m_j), written so that an infinite m_j gives 0, an infinite m_i gives 1,
/// and mass ratios up to the overflow limit stay exact.
#[inline]
pub fn mass_fraction(m_i: f64, m_j: f64) -> f64 {
    1.0 / (1.0 + m_j / m_i)
}

/// Reduced mass m_i m_j/(m_i + m_j), finite when one mass is infinite.
#[inline]
pub fn reduced_mass(m_i: f64, m_j: f64) -> f64 {
    if m_i <= m_j {
        m_i * mass_fraction(m_j, m_i)
    } else {
        m_j * mass_fraction(m_i, m_j)
    }
}

/// Everything a collision between a particle of species i and one of species j needs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PairParams {
    /// Species i.
    pub i: usize,
    /// Species j.
    pub j: usize,
    /// Mass m_i (may be infinite, not both).
    pub mass_i: f64,
    /// Mass m_j.
    pub mass_j: f64,
    /// μ_ij = m_i/(m_i + m_j).
    pub mu_ij: f64,
    /// μ_ji = m_j/(m_i + m_j).
    pub mu_ji: f64,
    /// Reduced mass m_i m_j/(m_i + m_j).
    pub reduced_mass: f64,
    /// Contact distance σ_ij.
    pub sigma: f64,
    /// Restitution coefficient α_ij.
    pub alpha: f64,
    /// Contact value χ_ij.
    pub chi: f64,
}

impl PairParams {
    /// Pair parameters, validated: masses > 0 (one of them may be infinite), σ ≥ 0 finite,
    /// α ∈ [0, 1], χ > 0 finite.
    pub fn new(mass_i: f64, mass_j: f64, sigma: f64, alpha: f64, chi: f64) -> Result<Self> {
        for (name, m) in [("mass_i", mass_i), ("mass_j", mass_j)] {
            if m.is_nan() || m <= 0.0 {
                return Err(Error::OutOfRange {
                    name,
                    value: m,
                    expected: "a mass > 0 (one of the pair may be infinite)",
                });
            }
        }
        if mass_i.is_infinite() && mass_j.is_infinite() {
            return Err(Error::OutOfRange {
                name: "mass_j",
                value: mass_j,
                expected: "a finite mass when mass_i is infinite",
            });
        }
        check("sigma", sigma, sigma >= 0.0, "a finite diameter >= 0")?;
        check(
            "alpha",
            alpha,
            (0.0..=1.0).contains(&alpha),
            "0 <= alpha <= 1",
        )?;
        check("chi", chi, chi > 0.0, "a finite contact value > 0")?;
        Ok(Self {
            i: 0,
            j: 0,
            mass_i,
            mass_j,
            mu_ij: mass_fraction(mass_i, mass_j),
            mu_ji: mass_fraction(mass_j, mass_i),
            reduced_mass: reduced_mass(mass_i, mass_j),
            sigma,
            alpha,
            chi,
        })
    }

    /// The same pair seen from the other particle (i and j exchanged).
    pub fn swapped(&self) -> Self {
        Self {
            i: self.j,
            j: self.i,
            mass_i: self.mass_j,
            mass_j: self.mass_i,
            mu_ij: self.mu_ji,
            mu_ji: self.mu_ij,
            ..*self
        }
    }
}

/// A mixture compiled for the solvers: per-species arrays and an s×s table of
/// [`PairParams`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PairTable {
    species: usize,
    pairs: Vec<PairParams>,
    masses: Vec<f64>,
    diameters: Vec<f64>,
    mole_fractions: Vec<f64>,
    number_density: f64,
    dilute: bool,
}

impl PairTable {
    /// Compiles any [`Mixture`].
    pub fn from_mixture<const D: usize, M: Mixture<D> + ?Sized>(mixture: &M) -> Result<Self>
    where
        Dim<D>: Dimension,
    {
        let s = mixture.species();
        let mut pairs = Vec::with_capacity(s * s);
        for i in 0..s {
            for j in 0..s {
                let mut p = PairParams::new(
                    mixture.mass(i),
                    mixture.mass(j),
                    mixture.contact_distance(i, j),
                    mixture.restitution(i, j),
                    mixture.contact_value(i, j),
                )?;
                p.i = i;
                p.j = j;
                pairs.push(p);
            }
        }
        Ok(Self {
            species: s,
            pairs,
            masses: (0..s).map(|i| mixture.mass(i)).collect(),
            diameters: (0..s).map(|i| mixture.diameter(i)).collect(),
            mole_fractions: (0..s).map(|i| mixture.mole_fraction(i)).collect(),
            number_density: mixture.number_density(),
            dilute: mixture.is_dilute(),
        })
    }

    /// Number of species.
    pub fn species(&self) -> usize {
        self.species
    }
    /// Parameters of the (i, j) pair.
    #[inline]
    pub fn pair(&self, i: usize, j: usize) -> &PairParams {
        &self.pairs[i * self.species + j]
    }
    /// Masses m_i.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }
    /// Diameters σ_i.
    pub fn diameters(&self) -> &[f64] {
        &self.diameters
    }
    /// Mole fractions x_i.
    pub fn mole_fractions(&self) -> &[f64] {
        &self.mole_fractions
    }
    /// Number density n.
    pub fn number_density(&self) -> f64 {
        self.number_density
    }
    /// True in the Boltzmann limit.
    pub fn is_dilute(&self) -> bool {
        self.dilute
    }
    /// Whether every table has one entry per species (pairs: s × s), as a compiled table
    /// does; a deserialised one is checked with it.
    #[cfg(feature = "serde")]
    pub(crate) fn is_consistent(&self) -> bool {
        let s = self.species;
        s > 0
            && s.checked_mul(s) == Some(self.pairs.len())
            && self.masses.len() == s
            && self.diameters.len() == s
            && self.mole_fractions.len() == s
    }
}

/// The stock [`Mixture`]: any number of species, validated by [`MixtureBuilder`] or
/// [`BinaryMixtureBuilder`]. With the `serde` feature it is written as its fields and read
/// back through the builder, so a file cannot hold a mixture the builder would refuse.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "fields::MixtureFields",
        bound(deserialize = "Dim<D>: Dimension")
    )
)]
pub struct DiscreteMixture<const D: usize> {
    masses: Vec<f64>,
    diameters: Vec<f64>,
    mole_fractions: Vec<f64>,
    restitution: Vec<f64>,
    number_density: f64,
    contact: ContactModel,
    contact_values: Vec<f64>,
}

impl<const D: usize> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    /// A builder for any number of species.
    pub fn builder() -> MixtureBuilder<D> {
        MixtureBuilder::default()
    }

    /// A builder for the paper's binary mixtures, parametrised by ratios.
    pub fn binary() -> BinaryMixtureBuilder<D> {
        BinaryMixtureBuilder::default()
    }

    /// The contact model in use.
    pub fn contact_model(&self) -> &ContactModel {
        &self.contact
    }

    /// The same mixture in the Boltzmann limit (χ = 1, no collisional transfer), at the same
    /// number density.
    pub fn to_dilute(&self) -> Self {
        let s = self.masses.len();
        Self {
            contact: ContactModel::Boltzmann,
            contact_values: vec![1.0; s * s],
            ..self.clone()
        }
    }
}

impl<const D: usize> Mixture<D> for DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    fn species(&self) -> usize {
        self.masses.len()
    }
    fn mass(&self, i: usize) -> f64 {
        self.masses[i]
    }
    fn diameter(&self, i: usize) -> f64 {
        self.diameters[i]
    }
    fn mole_fraction(&self, i: usize) -> f64 {
        self.mole_fractions[i]
    }
    fn restitution(&self, i: usize, j: usize) -> f64 {
        self.restitution[i * self.masses.len() + j]
    }
    fn number_density(&self) -> f64 {
        self.number_density
    }
    fn contact_value(&self, i: usize, j: usize) -> f64 {
        self.contact_values[i * self.masses.len() + j]
    }
    fn is_dilute(&self) -> bool {
        self.contact.is_dilute()
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum DensitySpec {
    PackingFraction(f64),
    NumberDensity(f64),
}

#[derive(Debug, Clone, PartialEq)]
enum RestitutionSpec {
    Uniform(f64),
    Matrix(Vec<Vec<f64>>),
}

/// Builds a [`DiscreteMixture`] with any number of species and validates it.
///
/// ```
/// use granular_rheology::prelude::*;
/// let mix = DiscreteMixture::<3>::builder()
///     .species(1.0, 1.0, 0.3)
///     .species(0.25, 0.5, 0.7)
///     .restitution(0.8)
///     .packing_fraction(0.1)
///     .build()?;
/// assert_eq!(mix.species(), 2);
/// assert!((mix.packing_fraction() - 0.1).abs() < 1e-12);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MixtureBuilder<const D: usize> {
    species: Vec<(f64, f64, f64)>,
    restitution: RestitutionSpec,
    pair_overrides: Vec<(usize, usize, f64)>,
    density: DensitySpec,
    contact: ContactModel,
}

impl<const D: usize> Default for MixtureBuilder<D> {
    fn default() -> Self {
        Self {
            species: Vec::new(),
            restitution: RestitutionSpec::Uniform(1.0),
            pair_overrides: Vec::new(),
            density: DensitySpec::PackingFraction(0.1),
            contact: ContactModel::Enskog,
        }
    }
}

impl<const D: usize> MixtureBuilder<D>
where
    Dim<D>: Dimension,
{
    /// Adds a species with mass m_i, diameter σ_i and mole fraction x_i.
    pub fn species(mut self, mass: f64, diameter: f64, mole_fraction: f64) -> Self {
        self.species.push((mass, diameter, mole_fraction));
        self
    }
    /// Sets every α_ij to `alpha` (default 1, elastic).
    pub fn restitution(mut self, alpha: f64) -> Self {
        self.restitution = RestitutionSpec::Uniform(alpha);
        self
    }
    /// Sets α_ij = α_ji for one pair, after the uniform value or matrix.
    pub fn pair_restitution(mut self, i: usize, j: usize, alpha: f64) -> Self {
        self.pair_overrides.push((i, j, alpha));
        self
    }
    /// Sets the full s×s restitution matrix; it must be symmetric.
    pub fn restitution_matrix(mut self, alpha: Vec<Vec<f64>>) -> Self {
        self.restitution = RestitutionSpec::Matrix(alpha);
        self
    }
    /// Sets the packing fraction φ (default 0.1).
    pub fn packing_fraction(mut self, phi: f64) -> Self {
        self.density = DensitySpec::PackingFraction(phi);
        self
    }
    /// Sets the total number density n instead of φ.
    pub fn number_density(mut self, n: f64) -> Self {
        self.density = DensitySpec::NumberDensity(n);
        self
    }
    /// Sets the contact model (default: the paper's Enskog contact values).
    pub fn contact(mut self, contact: ContactModel) -> Self {
        self.contact = contact;
        self
    }
    /// Shorthand for the Boltzmann limit, [`ContactModel::Boltzmann`].
    pub fn boltzmann(self) -> Self {
        self.contact(ContactModel::Boltzmann)
    }

    /// Validates and builds the mixture.
    pub fn build(self) -> Result<DiscreteMixture<D>> {
        let s = self.species.len();
        if s == 0 {
            return Err(Error::Shape {
                name: "species",
                found: 0,
                expected: 1,
            });
        }
        for &(mass, diameter, x) in &self.species {
            check("mass", mass, mass > 0.0, "a finite mass > 0")?;
            check(
                "diameter",
                diameter,
                diameter > 0.0,
                "a finite diameter > 0",
            )?;
            check("mole_fraction", x, x >= 0.0, "0 <= mole fraction <= 1")?;
        }
        let sum: f64 = self.species.iter().map(|s| s.2).sum();
        if (sum - 1.0).abs() > 1e-9 {
            return Err(Error::Composition { sum });
        }
        let mut alpha = match &self.restitution {
            RestitutionSpec::Uniform(a) => vec![*a; s * s],
            RestitutionSpec::Matrix(rows) => {
                if rows.len() != s {
                    return Err(Error::Shape {
                        name: "restitution matrix",
                        found: rows.len(),
                        expected: s,
                    });
                }
                let mut flat = Vec::with_capacity(s * s);
                for row in rows {
                    if row.len() != s {
                        return Err(Error::Shape {
                            name: "restitution matrix row",
                            found: row.len(),
                            expected: s,
                        });
                    }
                    flat.extend_from_slice(row);
                }
                flat
            }
        };
        for &(i, j, a) in &self.pair_overrides {
            if i >= s || j >= s {
                return Err(Error::Shape {
                    name: "pair_restitution species index",
                    found: i.max(j) + 1,
                    expected: s,
                });
            }
            alpha[i * s + j] = a;
            alpha[j * s + i] = a;
        }
        for &a in &alpha {
            check(
                "restitution alpha_ij",
                a,
                a > 0.0 && a <= 1.0,
                "0 < alpha <= 1",
            )?;
        }
        for i in 0..s {
            for j in 0..i {
                if alpha[i * s + j] != alpha[j * s + i] {
                    return Err(Error::AsymmetricRestitution {
                        i,
                        j,
                        alpha_ij: alpha[i * s + j],
                        alpha_ji: alpha[j * s + i],
                    });
                }
            }
        }
        let volume_per_particle: f64 = self
            .species
            .iter()
            .map(|&(_, sigma, x)| x * Dim::<D>::VOLUME_FACTOR * sigma.powi(D as i32))
            .sum();
        let (number_density, phi) = match self.density {
            DensitySpec::PackingFraction(phi) => {
                check_packing::<D>(phi)?;
                (phi / volume_per_particle, phi)
            }
            DensitySpec::NumberDensity(n) => {
                check("number_density", n, n > 0.0, "a finite density > 0")?;
                let phi = n * volume_per_particle;
                check_packing::<D>(phi)?;
                (n, phi)
            }
        };
        debug_assert!(phi > 0.0);
        let masses: Vec<f64> = self.species.iter().map(|s| s.0).collect();
        let diameters: Vec<f64> = self.species.iter().map(|s| s.1).collect();
        let mole_fractions: Vec<f64> = self.species.iter().map(|s| s.2).collect();
        let partial: Vec<f64> = mole_fractions.iter().map(|x| x * number_density).collect();
        let contact_values = self.contact.contact_values::<D>(&partial, &diameters)?;
        Ok(DiscreteMixture {
            masses,
            diameters,
            mole_fractions,
            restitution: alpha,
            number_density,
            contact: self.contact,
            contact_values,
        })
    }
}

fn check_packing<const D: usize>(phi: f64) -> Result<f64>
where
    Dim<D>: Dimension,
{
    let expected = if D == 2 {
        "0 < phi < 0.82 (random close packing of disks)"
    } else {
        "0 < phi < 0.64 (random close packing of spheres)"
    };
    check(
        "packing_fraction",
        phi,
        phi > 0.0 && phi < Dim::<D>::RANDOM_CLOSE_PACKING,
        expected,
    )
}

/// Builds the paper's binary mixtures from ratios: species 1 (index 0) has mass
/// `reference_mass` (default 1) and diameter `reference_diameter` (default 1); species 2 has
/// m_2 = m_1/(m_1/m_2) and σ_2 = σ_1/(σ_1/σ_2).
///
/// ```
/// use granular_rheology::prelude::*;
/// let mix = DiscreteMixture::<2>::binary()
///     .mass_ratio(4.0)
///     .size_ratio(1.0)
///     .mole_fraction(0.5)
///     .restitution(0.9)
///     .packing_fraction(0.2)
///     .build()?;
/// assert_eq!(mix.mass(1), 0.25);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BinaryMixtureBuilder<const D: usize> {
    mass_ratio: f64,
    size_ratio: f64,
    mole_fraction: f64,
    reference_mass: f64,
    reference_diameter: f64,
    alpha: [f64; 3],
    density: DensitySpec,
    contact: ContactModel,
}

impl<const D: usize> Default for BinaryMixtureBuilder<D> {
    fn default() -> Self {
        Self {
            mass_ratio: 1.0,
            size_ratio: 1.0,
            mole_fraction: 0.5,
            reference_mass: 1.0,
            reference_diameter: 1.0,
            alpha: [1.0; 3],
            density: DensitySpec::PackingFraction(0.1),
            contact: ContactModel::Enskog,
        }
    }
}

impl<const D: usize> BinaryMixtureBuilder<D>
where
    Dim<D>: Dimension,
{
    /// m_1/m_2 (default 1).
    pub fn mass_ratio(mut self, ratio: f64) -> Self {
        self.mass_ratio = ratio;
        self
    }
    /// σ_1/σ_2 (default 1).
    pub fn size_ratio(mut self, ratio: f64) -> Self {
        self.size_ratio = ratio;
        self
    }
    /// x_1 (default 1/2).
    pub fn mole_fraction(mut self, x1: f64) -> Self {
        self.mole_fraction = x1;
        self
    }
    /// m_1 (default 1).
    pub fn reference_mass(mut self, m1: f64) -> Self {
        self.reference_mass = m1;
        self
    }
    /// σ_1 (default 1).
    pub fn reference_diameter(mut self, sigma1: f64) -> Self {
        self.reference_diameter = sigma1;
        self
    }
    /// Sets α_11 = α_22 = α_12 = `alpha` (default 1).
    pub fn restitution(mut self, alpha: f64) -> Self {
        self.alpha = [alpha; 3];
        self
    }
    /// α_11.
    pub fn restitution_11(mut self, alpha: f64) -> Self {
        self.alpha[0] = alpha;
        self
    }
    /// α_22.
    pub fn restitution_22(mut self, alpha: f64) -> Self {
        self.alpha[1] = alpha;
        self
    }
    /// α_12 = α_21.
    pub fn restitution_12(mut self, alpha: f64) -> Self {
        self.alpha[2] = alpha;
        self
    }
    /// Packing fraction φ (default 0.1).
    pub fn packing_fraction(mut self, phi: f64) -> Self {
        self.density = DensitySpec::PackingFraction(phi);
        self
    }
    /// Number density n instead of φ.
    pub fn number_density(mut self, n: f64) -> Self {
        self.density = DensitySpec::NumberDensity(n);
        self
    }
    /// Contact model (default Enskog).
    pub fn contact(mut self, contact: ContactModel) -> Self {
        self.contact = contact;
        self
    }
    /// Shorthand for the Boltzmann limit.
    pub fn boltzmann(self) -> Self {
        self.contact(ContactModel::Boltzmann)
    }

    /// Validates and builds the mixture.
    pub fn build(self) -> Result<DiscreteMixture<D>> {
        check(
            "mass_ratio",
            self.mass_ratio,
            self.mass_ratio > 0.0,
            "a finite m1/m2 > 0",
        )?;
        check(
            "size_ratio",
            self.size_ratio,
            self.size_ratio > 0.0,
            "a finite sigma1/sigma2 > 0",
        )?;
        check(
            "mole_fraction",
            self.mole_fraction,
            (0.0..=1.0).contains(&self.mole_fraction),
            "0 <= x1 <= 1",
        )?;
        let m1 = self.reference_mass;
        let s1 = self.reference_diameter;
        let [a11, a22, a12] = self.alpha;
        let builder = MixtureBuilder::<D> {
            species: vec![
                (m1, s1, self.mole_fraction),
                (
                    m1 / self.mass_ratio,
                    s1 / self.size_ratio,
                    1.0 - self.mole_fraction,
                ),
            ],
            restitution: RestitutionSpec::Matrix(vec![vec![a11, a12], vec![a12, a22]]),
            pair_overrides: Vec::new(),
            density: self.density,
            contact: self.contact,
        };
        builder.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn mass_fraction_handles_extremes() {
        assert_eq!(mass_fraction(1.0, f64::INFINITY), 0.0);
        assert_eq!(mass_fraction(f64::INFINITY, 1.0), 1.0);
        assert_eq!(reduced_mass(2.0, f64::INFINITY), 2.0);
        assert_eq!(reduced_mass(f64::INFINITY, 3.0), 3.0);
        assert_relative_eq!(mass_fraction(1e300, 1e300), 0.5);
        assert_relative_eq!(reduced_mass(1e300, 1e300), 0.5e300);
    }

    #[test]
    fn density_from_packing_fraction() {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(4.0)
            .size_ratio(2.0)
            .mole_fraction(0.25)
            .packing_fraction(0.3)
            .build()
            .unwrap();
        assert_relative_eq!(mix.packing_fraction(), 0.3, epsilon = 1e-14);
        // n = φ / (π/4 (x1 σ1² + x2 σ2²)), σ1 = 1, σ2 = 1/2.
        let expected = 0.3 / (core::f64::consts::FRAC_PI_4 * (0.25 + 0.75 * 0.25));
        assert_relative_eq!(mix.number_density(), expected, epsilon = 1e-14);
        assert_relative_eq!(
            mix.material_density(1),
            0.25 / (core::f64::consts::FRAC_PI_4 * 0.25)
        );
    }
}
