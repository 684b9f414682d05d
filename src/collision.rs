//! Binary collision rules.
//!
//! The paper's Eq. (5) gives the *restituting* velocities (with α⁻¹) that lead to a given
//! post-collision state. Simulations need the direct map, its inverse: for σ̂ pointing from
//! particle 1 (species i) to particle 2 (species j) and a normal approach speed
//! g_n = σ̂·g > 0 at contact,
//!
//! V₁' = V₁ − μ_ji (1 + α_ij) g_n σ̂,   V₂' = V₂ + μ_ij (1 + α_ij) g_n σ̂,
//!
//! which conserves momentum, reverses the normal relative velocity and scales it by α_ij,
//! leaves the tangential part unchanged, and dissipates (1 − α_ij²) m_ij g_n²/2 with m_ij the
//! reduced mass. Writing μ_ji as 1/(1 + m_i/m_j) keeps the rule finite for mass ratios up to
//! the overflow limit and for one infinite mass (a wall).
//!
//! `g_n` is passed in, not recomputed: under shear the Enskog kernel evaluates it with the
//! contact shift of Eq. (4), which the rule cannot know.

use crate::dim::{Dim, Dimension, VecD};
use crate::mixture::PairParams;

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

/// A binary collision rule for the Enskog kernel and for event-driven dynamics.
///
/// The dimension is on the method, not the trait: one rule value serves disks and spheres.
pub trait EnskogCollision: Send + Sync + core::fmt::Debug {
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
}

/// Smooth inelastic hard particles with constant normal restitution α_ij: the paper's model.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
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
        let restitution = 1.0 + pair.alpha;
        let kick = n * (restitution * gn);
        CollisionOutcome {
            v1: v1 - kick * pair.mu_ji,
            v2: v2 + kick * pair.mu_ij,
            normal_impulse: pair.reduced_mass * restitution * gn,
            energy_loss: 0.5 * pair.reduced_mass * (1.0 - pair.alpha * pair.alpha) * gn * gn,
        }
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
