//! Rough inelastic hard particles: a tangential restitution that couples translation and spin.
//!
//! Particle 1 (species i, mass m_i, diameter σ_i, spin ω₁) meets particle 2 (species j) with
//! σ̂ the unit vector from 1 to 2. The velocity of the contact point of 1 relative to that
//! of 2 is
//!
//! g_c = v₁ − v₂ + (σ_i/2) ω₁ × σ̂ + (σ_j/2) ω₂ × σ̂,
//!
//! and the rule (Bridges, Hatzes and Lin, Nature 309, 333 (1984); Lun, J. Fluid Mech. 233,
//! 539 (1991)) reverses and scales its normal and tangential parts,
//! g_n' = −α_ij g_n and g_t' = −β_ij g_t, with β_ij ∈ [−1, 1]: −1 is smooth (the spins are
//! untouched), +1 perfectly rough. With the impulse J on particle 1 (−J on particle 2),
//! the moment of inertia I_i = q_i m_i (σ_i/2)² and the effective masses
//! 1/m_ij = 1/m_i + 1/m_j and 1/M_t = 1/m_ij + 1/(q_i m_i) + 1/(q_j m_j),
//!
//! J = −m_ij (1 + α_ij) g_n σ̂ − M_t (1 + β_ij) g_t,
//! v₁' = v₁ + J/m_i,  v₂' = v₂ − J/m_j,
//! ω₁' = ω₁ + σ̂ × J/(q_i m_i σ_i/2),  ω₂' = ω₂ + σ̂ × J/(q_j m_j σ_j/2),
//!
//! and the energy, translational and rotational, falls by
//! ΔE = (1 − α²) m_ij g_n²/2 + (1 − β²) M_t |g_t|²/2. The derivation, with the
//! energy balance under shear, is in `docs/model.md`. Disks spin about ẑ: ω × σ̂ stays in
//! the plane, and σ̂ × J points along ẑ.
//!
//! The normal part is [`normal_collision`] itself and a smooth pair (β = −1) takes no other
//! path, so a rough rule with β = −1 everywhere gives the smooth rule's numbers bit for bit.

use glam::DVec3;

use crate::collision::{CollisionOutcome, EnskogCollision, Spin, SpinOutcome, normal_collision};
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result, check};
use crate::mixture::{Mixture, PairParams, PairTable};

/// Rough inelastic hard disks or spheres: normal restitution α_ij from the mixture,
/// tangential restitution β_ij and the reduced moment of inertia q_i of this rule.
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::collision::RoughInelastic;
/// let mix = DiscreteMixture::<3>::binary().restitution(0.9).build()?;
/// let rule = RoughInelastic::new(&mix).beta(0.5)?;
/// let pair = PairParams::new(1.0, 1.0, 1.0, 0.9, 1.0)?;
/// // A grazing contact at a spin-free pair: the tangential slip is reversed to −β g_t.
/// let (v1, v2) = (glam::DVec3::new(1.0, 1.0, 0.0), glam::DVec3::ZERO);
/// let out = rule.collide_with_spin::<3>(&pair, v1, v2, [glam::DVec3::ZERO; 2], glam::DVec3::X, 1.0, glam::DVec3::ZERO);
/// let g = out.outcome.v1 - out.outcome.v2;
/// let slip = g.y + 0.5 * (out.spins[0].cross(glam::DVec3::X).y + out.spins[1].cross(glam::DVec3::X).y);
/// assert!((slip + 0.5).abs() < 1e-14);
/// assert!((g.x + 0.9).abs() < 1e-14);
/// // Uniform spheres by default: I = (2/5) m (σ/2)².
/// assert!((rule.moment_of_inertia(0) - 0.1).abs() < 1e-15);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoughInelastic {
    /// Number of species s.
    species: usize,
    /// m_i, as the mixture has them.
    masses: Vec<f64>,
    /// σ_i, as the mixture has them.
    diameters: Vec<f64>,
    /// q_i, with I_i = q_i m_i (σ_i/2)².
    inertia: Vec<f64>,
    /// β_ij, row-major s × s, symmetric.
    beta: Vec<f64>,
}

impl RoughInelastic {
    /// The rule for `mixture`: smooth (β = −1) for every pair, and uniform particles,
    /// q = 1/2 for disks and 2/5 for spheres. Set roughness with [`Self::beta`].
    pub fn new<const D: usize, M: Mixture<D> + ?Sized>(mixture: &M) -> Self
    where
        Dim<D>: Dimension,
    {
        let s = mixture.species();
        let q = if D == 2 { 0.5 } else { 0.4 };
        Self {
            species: s,
            masses: (0..s).map(|i| mixture.mass(i)).collect(),
            diameters: (0..s).map(|i| mixture.diameter(i)).collect(),
            inertia: vec![q; s],
            beta: vec![-1.0; s * s],
        }
    }

    /// The same tangential restitution β ∈ [−1, 1] for every pair.
    pub fn beta(mut self, beta: f64) -> Result<Self> {
        check_beta("beta", beta)?;
        self.beta.iter_mut().for_each(|b| *b = beta);
        Ok(self)
    }

    /// The tangential restitution β_ij = β_ji ∈ [−1, 1] of one pair of species.
    pub fn beta_pair(mut self, i: usize, j: usize, beta: f64) -> Result<Self> {
        self.check_species(i)?;
        self.check_species(j)?;
        check_beta("beta_ij", beta)?;
        let s = self.species;
        self.beta[i * s + j] = beta;
        self.beta[j * s + i] = beta;
        Ok(self)
    }

    /// The same reduced moment of inertia q ∈ (0, 2/3] for every species (2/3 is a thin
    /// spherical shell, the largest a sphere can have; a ring of disks has 1, which the
    /// 3D bound also refuses for them).
    pub fn inertia(mut self, q: f64) -> Result<Self> {
        check_inertia("inertia", q)?;
        self.inertia.iter_mut().for_each(|x| *x = q);
        Ok(self)
    }

    /// The reduced moment of inertia q_i ∈ (0, 2/3] of one species.
    pub fn species_inertia(mut self, i: usize, q: f64) -> Result<Self> {
        self.check_species(i)?;
        check_inertia("inertia_i", q)?;
        self.inertia[i] = q;
        Ok(self)
    }

    /// β_ij.
    pub fn tangential_restitution(&self, i: usize, j: usize) -> f64 {
        self.beta[i * self.species + j]
    }

    /// q_i.
    pub fn reduced_inertia(&self, i: usize) -> f64 {
        self.inertia[i]
    }

    /// σ_i, the diameter the rule takes for species i: the contact point lies σ_i/2 from
    /// the centre.
    pub fn diameter(&self, i: usize) -> f64 {
        self.diameters[i]
    }

    /// Number of species the rule was built for.
    pub fn species(&self) -> usize {
        self.species
    }

    /// 1/M_t = 1/m_i + 1/m_j + 1/(q_i m_i) + 1/(q_j m_j) of a pair: the mass the tangential
    /// slip at the contact point responds with.
    pub fn tangential_mass(&self, i: usize, j: usize) -> f64 {
        self.tangential_mass_of(i, j, self.masses[i], self.masses[j])
    }

    /// M_t of species i and j with masses `mi` and `mj` (a collision takes the pair's).
    #[inline(always)]
    fn tangential_mass_of(&self, i: usize, j: usize, mi: f64, mj: f64) -> f64 {
        1.0 / ((1.0 + 1.0 / self.inertia[i]) / mi + (1.0 + 1.0 / self.inertia[j]) / mj)
    }

    fn check_species(&self, i: usize) -> Result<()> {
        if i < self.species {
            Ok(())
        } else {
            Err(Error::OutOfRange {
                name: "species",
                value: i as f64,
                expected: "an index below the mixture's number of species",
            })
        }
    }
}

fn check_beta(name: &'static str, beta: f64) -> Result<f64> {
    check(
        name,
        beta,
        (-1.0..=1.0).contains(&beta),
        "a tangential restitution in [-1, 1] (-1 smooth, 1 perfectly rough)",
    )
}

fn check_inertia(name: &'static str, q: f64) -> Result<f64> {
    check(
        name,
        q,
        q > 0.0 && q <= 2.0 / 3.0,
        "a reduced moment of inertia in (0, 2/3] (2/5 uniform spheres, 1/2 uniform disks)",
    )
}

/// The vector in three dimensions, z = 0 for disks.
#[inline(always)]
fn lift<const D: usize>(v: VecD<D>) -> DVec3
where
    Dim<D>: Dimension,
{
    DVec3::new(v[0], v[1], if D == 3 { v[2] } else { 0.0 })
}

/// The first D components.
#[inline(always)]
fn project<const D: usize>(v: DVec3) -> VecD<D>
where
    Dim<D>: Dimension,
{
    VecD::<D>::from_fn(|k| v[k])
}

impl RoughInelastic {
    /// The collision with tangential restitution `beta` (normal restitution `e`).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn rough_collision<const D: usize>(
        &self,
        pair: &PairParams,
        e: f64,
        beta: f64,
        (v1, v2): (VecD<D>, VecD<D>),
        spins: [Spin; 2],
        (n, gn, shift): (VecD<D>, f64, VecD<D>),
    ) -> SpinOutcome<D>
    where
        Dim<D>: Dimension,
    {
        let normal = normal_collision(pair, e, v1, v2, n, gn);
        if beta == -1.0 {
            return SpinOutcome::spinless(normal, spins);
        }
        let (i, j) = (pair.i, pair.j);
        let (ri, rj) = (0.5 * self.diameters[i], 0.5 * self.diameters[j]);
        let n3 = lift::<D>(n);
        let rolling = if D == 2 {
            // Disks: only ω_z counts, whatever else a caller stored.
            (ri * spins[0].z + rj * spins[1].z) * DVec3::Z.cross(n3)
        } else {
            ri * spins[0].cross(n3) + rj * spins[1].cross(n3)
        };
        let contact = lift::<D>(v1 - v2 + shift) + rolling;
        let slip = contact - contact.dot(n3) * n3;
        // The pair's masses, not the rule's copies: one wall-like infinite mass is allowed.
        let (mi, mj) = (pair.mass_i, pair.mass_j);
        let tangential_mass = self.tangential_mass_of(i, j, mi, mj);
        // Impulse on particle 1 perpendicular to σ̂.
        let kick = -(tangential_mass * (1.0 + beta)) * slip;
        let turn = n3.cross(kick);
        let mut after = [
            spins[0] + turn / (self.inertia[i] * mi * ri),
            spins[1] + turn / (self.inertia[j] * mj * rj),
        ];
        if D == 2 {
            after = [
                Spin::new(spins[0].x, spins[0].y, after[0].z),
                Spin::new(spins[1].x, spins[1].y, after[1].z),
            ];
        }
        let kick_d = project::<D>(kick);
        SpinOutcome {
            outcome: CollisionOutcome {
                v1: normal.v1 + kick_d / mi,
                v2: normal.v2 - kick_d / mj,
                normal_impulse: normal.normal_impulse,
                energy_loss: normal.energy_loss
                    + 0.5 * tangential_mass * (1.0 - beta * beta) * slip.length_squared(),
            },
            spins: after,
            tangential_impulse: -kick_d,
        }
    }
}

impl EnskogCollision for RoughInelastic {
    const SPIN: bool = true;

    /// The collision of a pair that does not spin (both ω = 0).
    #[inline]
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        self.collide_with_spin(pair, v1, v2, [Spin::ZERO; 2], n, gn, VecD::<D>::ZERO)
            .outcome
    }

    fn restitution(&self, pair: &PairParams, _gn: f64) -> f64 {
        pair.alpha
    }

    fn is_elastic(&self, pair: &PairParams) -> bool {
        pair.alpha == 1.0 && self.tangential_restitution(pair.i, pair.j).abs() == 1.0
    }

    /// The energy-conserving counterpart for a pair that does not spin.
    #[inline]
    fn collide_elastic<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        self.collide_elastic_with_spin(pair, v1, v2, [Spin::ZERO; 2], n, gn, VecD::<D>::ZERO)
            .outcome
    }

    #[inline]
    fn collide_with_spin<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        spins: [Spin; 2],
        n: VecD<D>,
        gn: f64,
        shift: VecD<D>,
    ) -> SpinOutcome<D>
    where
        Dim<D>: Dimension,
    {
        let beta = self.tangential_restitution(pair.i, pair.j);
        self.rough_collision(pair, pair.alpha, beta, (v1, v2), spins, (n, gn, shift))
    }

    /// α = 1 with the energy-conserving β nearer the pair's own: +1 for a pair rougher than
    /// β = 0, −1 (smooth) otherwise, so a guarded contact still turns spins where the pair
    /// is mostly rough.
    #[inline]
    fn collide_elastic_with_spin<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        spins: [Spin; 2],
        n: VecD<D>,
        gn: f64,
        shift: VecD<D>,
    ) -> SpinOutcome<D>
    where
        Dim<D>: Dimension,
    {
        let beta = if self.tangential_restitution(pair.i, pair.j) > 0.0 {
            1.0
        } else {
            -1.0
        };
        self.rough_collision(pair, 1.0, beta, (v1, v2), spins, (n, gn, shift))
    }

    fn moment_of_inertia(&self, species: usize) -> f64 {
        let r = 0.5 * self.diameters[species];
        self.inertia[species] * self.masses[species] * r * r
    }

    fn check_mixture(&self, table: &PairTable) -> Result<()> {
        if table.species() != self.species
            || table.masses() != self.masses.as_slice()
            || table.diameters() != self.diameters.as_slice()
        {
            return Err(Error::RuleMismatch {
                rule: "RoughInelastic",
                reason: format!(
                    "built for masses {:?} and diameters {:?}, the solver's mixture has {:?} and {:?}",
                    self.masses,
                    self.diameters,
                    table.masses(),
                    table.diameters()
                ),
            });
        }
        Ok(())
    }
}
