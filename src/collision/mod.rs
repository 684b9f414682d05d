//! Binary collision rules.
//!
//! The paper's Eq. (5) gives the *restituting* velocities (with α⁻¹) that lead to a given
//! post-collision state. Simulations need the direct map, its inverse: for σ̂ pointing from
//! particle 1 (species i) to particle 2 (species j) and a normal approach speed
//! g_n = σ̂·g > 0 at contact,
//!
//! V₁' = V₁ − μ_ji (1 + e) g_n σ̂,   V₂' = V₂ + μ_ij (1 + e) g_n σ̂,
//!
//! which conserves momentum, reverses the normal relative velocity and scales it by the
//! normal restitution e, leaves the tangential part unchanged, and dissipates
//! (1 − e²) m_ij g_n²/2 with m_ij the reduced mass. The paper's model has e = α_ij for every
//! contact ([`SmoothInelastic`]); [`Viscoelastic`] lets e fall with the impact speed. Writing
//! μ_ji as 1/(1 + m_i/m_j) keeps the rule finite for mass ratios up to the overflow limit and
//! for one infinite mass (a wall).
//!
//! `g_n` is passed in, not recomputed: under shear the Enskog kernel evaluates it with the
//! contact shift of Eq. (4), which the rule cannot know.
//!
//! A rule is the solvers' only source of what a collision does: whether a state can be
//! steady under shear is decided from [`EnskogCollision::is_elastic`], and the collapse
//! guard and the melting of a lattice start substitute the rule's own
//! [`EnskogCollision::collide_elastic`] ([`Elastic`] is that substitution as a rule of its
//! own), never a rewritten `pair.alpha`.

mod rough;
mod viscoelastic;

pub use rough::RoughInelastic;
pub use viscoelastic::Viscoelastic;

use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::mixture::PairParams;

/// The spin ω of a particle, its angular velocity; disks spin about ẑ and use only the z
/// component. Solvers store spins only for rules with [`EnskogCollision::SPIN`].
pub type Spin = glam::DVec3;

/// What a collision did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionOutcome<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Post-collision velocity of particle 1.
    pub v1: VecD<D>,
    /// Post-collision velocity of particle 2.
    pub v2: VecD<D>,
    /// Magnitude J of the impulse along σ̂: particle 2 receives +J σ̂, particle 1 −J σ̂. The
    /// collisional pressure tensor accumulates σ_ij σ̂ ⊗ J σ̂ (Eq. (12)).
    pub normal_impulse: f64,
    /// Kinetic energy dissipated, the contribution to the cooling rate of Eq. (10).
    pub energy_loss: f64,
}

/// Rotational degrees of freedom of a particle in `d` dimensions: 1 for disks (spin about
/// ẑ), 3 for spheres.
pub const fn rotational_dof(d: usize) -> usize {
    if d == 2 { 1 } else { 3 }
}

/// Spins at equipartition with a translational temperature `temperature`: every rotational
/// component normal with variance T/I_i, so T_rot,i = T (disks spin about ẑ only). The
/// solvers draw them from a random stream of their own, so that a rough run starts from
/// the very translational state a smooth run with the same seed draws.
pub(crate) fn equipartition_spins<const D: usize, K, R>(
    rule: &K,
    species_of: impl IntoIterator<Item = usize>,
    temperature: f64,
    rng: &mut R,
) -> Vec<Spin>
where
    K: EnskogCollision + ?Sized,
    R: rand::Rng + ?Sized,
{
    use rand::RngExt;
    species_of
        .into_iter()
        .map(|i| {
            let inertia = rule.moment_of_inertia(i);
            let spread = if inertia > 0.0 && inertia.is_finite() {
                (temperature / inertia).sqrt()
            } else {
                0.0
            };
            let mut normal = || rng.sample::<f64, _>(rand_distr::StandardNormal) * spread;
            if D == 2 {
                Spin::new(0.0, 0.0, normal())
            } else {
                Spin::new(normal(), normal(), normal())
            }
        })
        .collect()
}

/// Checks spins given by a user: `particles` of them, all finite.
pub(crate) fn check_spins(spins: &[Spin], particles: usize) -> crate::error::Result<()> {
    if spins.len() != particles {
        return Err(crate::error::Error::InitialState {
            name: "spins",
            problem: format!("{} spins for {particles} particles", spins.len()),
            fix: "give one spin per particle, in the order the solver's spins() returns",
        });
    }
    if let Some(k) = spins.iter().position(|w| !w.is_finite()) {
        return Err(crate::error::Error::InitialState {
            name: "spins",
            problem: format!("spin {k} is {}", spins[k]),
            fix: "give finite spins",
        });
    }
    Ok(())
}

/// The seed of the spins' random stream, derived from a run's seed ("spin" in ASCII).
pub(crate) fn spin_seed(seed: u64) -> u64 {
    seed ^ 0x7370_696e_0000_0000
}

/// What a collision of a rule with [`EnskogCollision::SPIN`] did: the outcome, the pair's
/// spins after it, and the part of the impulse that is not along σ̂.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinOutcome<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Velocities, normal impulse and the energy dissipated, translational and rotational
    /// together.
    pub outcome: CollisionOutcome<D>,
    /// Spins of particles 1 and 2 after the collision.
    pub spins: [Spin; 2],
    /// The impulse particle 2 receives perpendicular to σ̂ (particle 1 receives its
    /// opposite). The collisional pressure tensor accumulates σ_ij σ̂ ⊗ (J σ̂ + this), which
    /// is not symmetric for rough particles.
    pub tangential_impulse: VecD<D>,
}

impl<const D: usize> SpinOutcome<D>
where
    Dim<D>: Dimension,
{
    /// An outcome that leaves the spins as they were and pushes only along σ̂.
    #[inline(always)]
    pub fn spinless(outcome: CollisionOutcome<D>, spins: [Spin; 2]) -> Self {
        Self {
            outcome,
            spins,
            tangential_impulse: VecD::<D>::ZERO,
        }
    }
}

/// A binary collision rule for the Enskog kernel and for event-driven dynamics.
///
/// The dimension is on the method, not the trait: one rule value serves disks and spheres.
/// `testing::check_rule` (feature `proptest`) checks an implementation against
/// momentum conservation, its own [`EnskogCollision::restitution`], the energy and impulse
/// it reports, and exchange symmetry.
pub trait EnskogCollision: Send + Sync + core::fmt::Debug {
    /// True for a rule that reads and changes the particles' spins (rough particles). The
    /// solvers store a spin per particle only for such a rule and call
    /// [`EnskogCollision::collide_with_spin`]; for every other rule they allocate no spin and
    /// their loops carry no spin code, since the branch on this constant is resolved at
    /// compile time.
    const SPIN: bool = false;

    /// Post-collision state of a pair in contact.
    ///
    /// `n` is the unit vector from particle 1 to particle 2, and `gn > 0` the normal
    /// approach speed n·(v₁ − v₂) at contact (including any contact shift).
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> CollisionOutcome<D>
    where
        Dim<D>: Dimension;

    /// The normal restitution e of a contact of `pair` approaching at `gn > 0`: after
    /// [`EnskogCollision::collide`] the normal relative velocity is −e `gn`.
    fn restitution(&self, pair: &PairParams, gn: f64) -> f64;

    /// True when every collision of `pair` conserves the kinetic energy, whatever its
    /// speed. A sheared state whose pairs are all elastic only heats and has no steady state.
    fn is_elastic(&self, pair: &PairParams) -> bool;

    /// The energy-conserving counterpart of [`EnskogCollision::collide`], which the collapse
    /// guard ([`crate::EdmdConfig::collapse_guard`]) and the melting of a lattice start
    /// substitute for it. The default is the smooth elastic reflection, e = 1; a rule that
    /// also acts on internal degrees of freedom overrides it with its own energy-conserving
    /// limit.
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
        normal_collision(pair, 1.0, v1, v2, n, gn)
    }

    /// The collision of a pair whose spins are `spins`: the outcome and the spins after it.
    /// What the solvers call for a rule with [`EnskogCollision::SPIN`]; the default is
    /// [`EnskogCollision::collide`] with the spins unchanged. The outcome's energy loss is then
    /// the loss of translational and rotational energy together.
    ///
    /// `shift` is the part of the relative velocity at contact that `v1 − v2` lacks: the
    /// flow's −a σ_ij σ̂_y x̂ where ESMC evaluates the Enskog kernel with its contact shift
    /// (whose normal part `gn` already holds), zero in MD, whose velocities are those of the
    /// particles at their positions. A rule that needs the tangential relative velocity at
    /// contact takes `v1 − v2 + shift`; the velocities it returns are the particles' own.
    #[inline]
    #[allow(clippy::too_many_arguments)]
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
        let _ = shift;
        SpinOutcome::spinless(self.collide(pair, v1, v2, n, gn), spins)
    }

    /// The energy-conserving counterpart of [`EnskogCollision::collide_with_spin`], for the
    /// collapse guard and the lattice melting of a rule with [`EnskogCollision::SPIN`]; the
    /// default is [`EnskogCollision::collide_elastic`] with the spins unchanged.
    #[inline]
    #[allow(clippy::too_many_arguments)]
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
        let _ = shift;
        SpinOutcome::spinless(self.collide_elastic(pair, v1, v2, n, gn), spins)
    }

    /// The moment of inertia I_i of a particle of `species`, which weighs its spin in the
    /// rotational temperature T_rot,i = I_i⟨(ω − ⟨ω⟩_i)²⟩/d_rot. Zero (the default) for a
    /// rule without spins.
    fn moment_of_inertia(&self, species: usize) -> f64 {
        let _ = species;
        0.0
    }

    /// Checks that the rule fits the mixture a solver is built for (`table`): a rule that
    /// carries per-species data of its own refuses a table whose species differ, instead of
    /// giving silently wrong collisions. Both solvers call it when they are built; the
    /// default accepts every table.
    fn check_mixture(&self, table: &crate::mixture::PairTable) -> crate::error::Result<()> {
        let _ = table;
        Ok(())
    }
}

/// True when `rule` conserves energy for every pair of species of `table`: a sheared state
/// of such pairs only heats ([`EnskogCollision::is_elastic`]).
pub fn is_elastic_for<K: EnskogCollision + ?Sized>(
    rule: &K,
    table: &crate::mixture::PairTable,
) -> bool {
    let s = table.species();
    (0..s).all(|i| (i..s).all(|j| rule.is_elastic(table.pair(i, j))))
}

/// The smooth collision with normal restitution `e`: the map of the module notes. Public so
/// that a rule with its own e(g_n) needs to supply only e.
#[inline(always)]
pub fn normal_collision<const D: usize>(
    pair: &PairParams,
    e: f64,
    v1: VecD<D>,
    v2: VecD<D>,
    n: VecD<D>,
    gn: f64,
) -> CollisionOutcome<D>
where
    Dim<D>: Dimension,
{
    let restitution = 1.0 + e;
    let kick = n * (restitution * gn);
    CollisionOutcome {
        v1: v1 - kick * pair.mu_ji,
        v2: v2 + kick * pair.mu_ij,
        normal_impulse: pair.reduced_mass * restitution * gn,
        energy_loss: 0.5 * pair.reduced_mass * (1.0 - e * e) * gn * gn,
    }
}

/// Smooth inelastic hard particles with constant normal restitution α_ij: the paper's model.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SmoothInelastic;

impl EnskogCollision for SmoothInelastic {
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
        normal_collision(pair, pair.alpha, v1, v2, n, gn)
    }

    #[inline]
    fn restitution(&self, pair: &PairParams, _gn: f64) -> f64 {
        pair.alpha
    }

    fn is_elastic(&self, pair: &PairParams) -> bool {
        pair.alpha == 1.0
    }
}

/// The energy-conserving counterpart of a rule, as a rule of its own: every collision is
/// `K`'s [`EnskogCollision::collide_elastic`]. What the collapse guard and the lattice
/// melting apply to a guarded contact; useful to equilibrate a state before a measurement.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Elastic<K>(pub K);

impl<K: EnskogCollision> EnskogCollision for Elastic<K> {
    const SPIN: bool = K::SPIN;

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
        self.0.collide_elastic(pair, v1, v2, n, gn)
    }

    fn restitution(&self, _pair: &PairParams, _gn: f64) -> f64 {
        1.0
    }

    fn is_elastic(&self, _pair: &PairParams) -> bool {
        true
    }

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
        self.0.collide_elastic(pair, v1, v2, n, gn)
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
        self.0
            .collide_elastic_with_spin(pair, v1, v2, spins, n, gn, shift)
    }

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
        self.0
            .collide_elastic_with_spin(pair, v1, v2, spins, n, gn, shift)
    }

    fn moment_of_inertia(&self, species: usize) -> f64 {
        self.0.moment_of_inertia(species)
    }

    fn check_mixture(&self, table: &crate::mixture::PairTable) -> crate::error::Result<()> {
        self.0.check_mixture(table)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn head_on_elastic_equal_masses_exchange_velocities() {
        let pair = PairParams::new(1.0, 1.0, 1.0, 1.0, 1.0).unwrap();
        let out = SmoothInelastic.collide::<3>(
            &pair,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::X,
            2.0,
        );
        assert_eq!(out.v1, DVec3::new(-1.0, 0.0, 0.0));
        assert_eq!(out.v2, DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(out.energy_loss, 0.0);
    }

    #[test]
    fn infinite_mass_acts_as_a_wall() {
        let pair = PairParams::new(1.0, f64::INFINITY, 1.0, 0.5, 1.0).unwrap();
        let out = SmoothInelastic.collide::<3>(&pair, DVec3::X, DVec3::ZERO, DVec3::X, 1.0);
        assert_eq!(out.v2, DVec3::ZERO);
        assert_eq!(out.v1, DVec3::new(-0.5, 0.0, 0.0));
        assert!(out.normal_impulse.is_finite() && out.energy_loss.is_finite());
    }
}
