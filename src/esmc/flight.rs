//! Free flights under uniform shear: streaming, speed bounds and kinetic-tensor integrals.
//!
//! Between collisions a peculiar velocity streams as S(t)V = V − a V_y t x̂, a one-parameter
//! group, so a velocity is stored at one reference time and streamed to any other on demand.
//! The speed along a flight is bounded by the operator norm of S(t), or exactly by the larger
//! end of the convex quadratic |S(t)V|². The kinetic tensor (7) is booked from the exact time
//! integral of V⊗V over each flight (Eq. (11) integrated in time), and a collision replaces the
//! rest of the flights of its two particles by one bilinear change.

use super::{Esmc, larger};
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
use crate::shear::ShearState;

/// The largest factor by which free streaming over a strain γ = a t can stretch a speed: the
/// operator norm |γ|/2 + √(1 + γ²/4) of V ↦ V − γ V_y x̂ (tighter than 1 + |γ|).
#[inline]
pub(super) fn shear_stretch(strain: f64) -> f64 {
    let half = 0.5 * strain.abs();
    half + (1.0 + half * half).sqrt()
}

/// The largest squared speed |V(t)|² of a free flight whose velocity at the reference time
/// is `v`, over lags t in [`lags.0`, `lags.1`]. Streaming is affine in t, so |V(t)|² is a
/// convex quadratic and its largest value sits at one end of the interval. Without shear it
/// is |v|².
#[inline(always)]
pub(super) fn flight_bound2<const D: usize, const SHEARED: bool, S: ShearState<D>>(
    shear: &S,
    v: VecD<D>,
    lags: (f64, f64),
) -> f64
where
    Dim<D>: Dimension,
{
    if SHEARED {
        // From lag 0 (a collision's new velocity, or an epoch start) the flight starts at v.
        let early = if lags.0 == 0.0 {
            v.length_squared()
        } else {
            shear.stream(v, lags.0).length_squared()
        };
        let late = shear.stream(v, lags.1).length_squared();
        larger(early, late)
    } else {
        v.length_squared()
    }
}

/// The exact time integral of Σ_k V_k⊗V_k over free flights of length τ under shear rate a,
/// from M = Σ_k V_k⊗V_k at their start. Streaming is S(t)V = V − a V_y t x̂, so the integral
/// is linear in V⊗V: τ M − (a τ²/2)(x̂⊗M_y + M_y⊗x̂) + a² M_yy τ³/3 x̂⊗x̂, M_y the row (and
/// column) y of M.
fn second_moment_flight<const D: usize>(second: &Tensor<D>, tau: f64, rate: f64) -> Tensor<D> {
    let mut flight = second.scaled(tau);
    if rate != 0.0 {
        let half = 0.5 * rate * tau * tau;
        for l in 0..D {
            flight.0[0][l] -= half * second.0[1][l];
            flight.0[l][0] -= half * second.0[l][1];
        }
        flight.0[0][0] += rate * rate * tau * tau * tau / 3.0 * second.0[1][1];
    }
    flight
}

/// What a velocity jump v → v′ at lag 0 of a free flight of length τ changes in the flight
/// integral m∫S(t)v ⊗ S(t)v dt, booked without its symmetrisation. With Δ = v′ − v and
/// Σ = v′ + v, v′⊗v′ − v⊗v is the symmetric part of Δ⊗Σ, and streaming is linear, so the
/// change is m times the symmetric part of ∫₀^τ S(t)Δ ⊗ S(t)Σ dt with S(t)V = V − a V_y t x̂:
/// τ Δ⊗Σ − (a τ²/2)(Δ_y x̂⊗Σ + Σ_y Δ⊗x̂) + a² Δ_y Σ_y τ³/3 x̂⊗x̂. One bilinear term replaces
/// the difference of two flights, at half the cost; the window takes the symmetric part.
#[inline(always)]
pub(super) fn add_flight_change<const D: usize>(
    acc: &mut Tensor<D>,
    mass: f64,
    (before, after): (VecD<D>, VecD<D>),
    tau: f64,
    rate: f64,
    sheared: bool,
) where
    Dim<D>: Dimension,
{
    let jump = (after - before) * (mass * tau);
    let sum = after + before;
    acc.add_outer(1.0, jump, sum);
    if sheared {
        let half = 0.5 * rate * tau;
        let (jump_y, sum_y) = (half * jump[1], half * sum[1]);
        for l in 0..D {
            acc.0[0][l] -= jump_y * sum[l];
            acc.0[l][0] -= sum_y * jump[l];
        }
        acc.0[0][0] += jump_y * sum_y * (4.0 / 3.0);
    }
}

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// Particle k's velocity `lag` after the epoch start, streamed from its stored value
    /// without storing it: rejected candidates leave the population untouched.
    #[inline(always)]
    pub(super) fn current_velocity<const SHEARED: bool>(&self, k: usize, lag: f64) -> VecD<D> {
        self.streamed::<SHEARED>(self.velocities[k], lag)
    }

    /// A stored velocity streamed by `lag` (unchanged without shear).
    #[inline(always)]
    pub(super) fn streamed<const SHEARED: bool>(&self, v: VecD<D>, lag: f64) -> VecD<D> {
        if SHEARED {
            self.shear.stream(v, lag)
        } else {
            v
        }
    }

    /// Books the kinetic-tensor integral of every particle's free flight over `tau` from the
    /// species' Σ V⊗V at its start (`seconds`): the exact integral, or with sampled
    /// observables V⊗V weighted by `tau`. In the exact scheme this books the whole epoch at
    /// its start, and a collision later replaces the rest of its two flights (see
    /// [`Self::perform_collision`]), so the sum is exact.
    pub(super) fn book_flights(&mut self, seconds: impl IntoIterator<Item = Tensor<D>>, tau: f64) {
        if !self.measuring || tau <= 0.0 {
            return;
        }
        let a = if S::SHEARED {
            self.shear.shear_rate()
        } else {
            0.0
        };
        for (i, second) in seconds.into_iter().enumerate() {
            let flight = if self.config.observables.exact_kinetic_integrals {
                second_moment_flight::<D>(&second, tau, a)
            } else {
                second.scaled(tau)
            };
            self.accumulators.kinetic[i] += flight.scaled(self.table.masses()[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// The bilinear flight change, symmetrised, is the difference of the two flights it
    /// replaces, with and without shear.
    #[test]
    fn flight_change_is_the_difference_of_two_flights() {
        let (before, after) = (DVec3::new(0.3, -1.2, 0.7), DVec3::new(-0.9, 0.4, 1.1));
        let (mass, tau) = (2.5, 0.37);
        for (rate, sheared) in [(0.0, false), (1.3, true), (-0.6, true)] {
            let flight =
                |v: DVec3| second_moment_flight::<3>(&Tensor::outer(v, v), tau, rate).scaled(mass);
            let difference = flight(after) - flight(before);
            let mut change = Tensor::<3>::ZERO;
            add_flight_change::<3>(&mut change, mass, (before, after), tau, rate, sheared);
            let change = (change + change.transpose()).scaled(0.5);
            for k in 0..3 {
                for l in 0..3 {
                    let (a, b) = (change.get(k, l), difference.get(k, l));
                    assert!((a - b).abs() < 1e-13, "({k}, {l}): {a} against {b}");
                }
            }
        }
    }
}
