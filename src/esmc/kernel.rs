//! The Enskog kernel of one candidate pair: thinning, contact normal, collision and its records.
//!
//! A candidate (k, ℓ) of pair type (i, j) is accepted with the ratio of its own rate, B_1 |g|
//! plus under Enskog shear the shift's bound Q_d |a| σ_ij, to the majorant's. Its contact normal
//! σ̂ follows the cosine law of hard-sphere collisions about g, or the shift's law
//! ∝ (−a σ̂_x σ̂_y)⁺, and the exact approach speed s = σ̂·g − a σ_ij σ̂_x σ̂_y thins it once more.
//! An accepted candidate collides by the rule (the inverse of Eq. (5)) and books its
//! collisional transfer σ_ij σ̂ ⊗ J σ̂ (Eq. (12)), its energy loss, and the change of the two
//! flights it ends.

use rand::RngExt;

use super::Esmc;
use super::flight::add_flight_change;
use super::larger;
use super::sampling::Samplers;
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::observe::{CollisionRecord, Observer};
use crate::shear::ShearState;

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// One candidate of type `ty` between particles k and ℓ whose velocities are at the
    /// current time; returns true if it collided. `SHIFT` is whether the kernel carries the
    /// Enskog contact shift.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn try_candidate<const SHIFT: bool, O: Observer<D> + ?Sized>(
        &mut self,
        ty: usize,
        k: usize,
        l: usize,
        vk: VecD<D>,
        vl: VecD<D>,
        (lag, rest): (f64, f64),
        observer: &mut O,
    ) -> bool {
        let pt = self.species_of_type[ty];
        let b1 = Dim::<D>::hemisphere_moment(1);
        let g = vk - vl;
        let g2 = g.length_squared();
        let gabs = g2.sqrt();
        debug_assert!(
            gabs <= pt.speed_bound * (1.0 + 1e-9) + 1e-300,
            "majorant violated: |g| = {gabs} > {}",
            pt.speed_bound
        );
        let proposal = b1 * gabs + pt.shift_bound;
        let bound = b1 * pt.speed_bound + pt.shift_bound;
        if self.rng.random::<f64>() * bound >= proposal {
            return false;
        }
        let (n, s) = if SHIFT {
            let n = if self.rng.random::<f64>() * proposal < b1 * gabs {
                Dim::<D>::random_cosine_weighted(g / gabs, &mut self.rng)
            } else {
                Dim::<D>::random_shear_weighted(-pt.shift_scale, &mut self.rng)
            };
            let Some(s) = self.thin_shifted(pt.shift_scale, n, n.dot(g)) else {
                return false;
            };
            (n, s)
        } else {
            let n = Dim::<D>::random_cosine_weighted(g / gabs, &mut self.rng);
            let s = n.dot(g);
            if s <= 0.0 {
                return false;
            }
            (n, s)
        };
        self.perform_collision::<SHIFT, O>(ty, (k, vk), (l, vl), n, s, (lag, rest), observer);
        // A collision can raise an individual peculiar speed above the species bound; the
        // bound is then raised (and counted) so the majorant stays valid. The bounds are of
        // the stored velocities (at the reference time), which the epoch's growth factor
        // covers for every candidate time.
        let (sk, sl) = (
            self.velocities[k].length_squared(),
            self.velocities[l].length_squared(),
        );
        let (bi, bj) = (self.speed_bounds[pt.i], self.speed_bounds[pt.j]);
        if sk > bi * bi || sl > bj * bj {
            self.speed_bounds[pt.i] = bi.max(sk.sqrt());
            self.speed_bounds[pt.j] = self.speed_bounds[pt.j].max(sl.sqrt());
            self.majorant_raises += 1;
        }
        true
    }

    /// The approach speed s = σ̂·g − a σ_ij σ̂_x σ̂_y of a candidate with the contact shift
    /// (`shift_scale` = a σ_ij, `ng` = σ̂·g), if it survives the thinning by s over the
    /// proposal density (σ̂·g)⁺ + (−a σ_ij σ̂_x σ̂_y)⁺ of the velocity and shift parts.
    #[inline(always)]
    pub(super) fn thin_shifted(&mut self, shift_scale: f64, n: VecD<D>, ng: f64) -> Option<f64> {
        let shift = -shift_scale * n[0] * n[1];
        let s = ng + shift;
        if s <= 0.0 || self.rng.random::<f64>() * (larger(ng, 0.0) + larger(shift, 0.0)) >= s {
            None
        } else {
            Some(s)
        }
    }

    /// Applies the collision rule to the pair (k, ℓ) of type `ty`, whose velocities at the
    /// current time are given, with contact normal `n` and approach speed `s`, and records
    /// it; returns the new velocities at the current time. `lag` is the time since the
    /// epoch start (the new velocities are stored streamed back by it), `rest` the time to
    /// the end of the epoch, over which the flights booked with the old velocities are
    /// replaced by the new ones.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn perform_collision<const SHIFT: bool, O: Observer<D> + ?Sized>(
        &mut self,
        ty: usize,
        (k, vk): (usize, VecD<D>),
        (l, vl): (usize, VecD<D>),
        n: VecD<D>,
        s: f64,
        (lag, rest): (f64, f64),
        observer: &mut O,
    ) -> (VecD<D>, VecD<D>) {
        let pt = self.species_of_type[ty];
        let pair = *self.table.pair(pt.i, pt.j);
        let mut tangential = VecD::<D>::ZERO;
        let out = if K::SPIN {
            let spins = [self.spins[k], self.spins[l]];
            // The flow's relative velocity at the contact, −a σ_ij σ̂_y x̂, whose normal part
            // is the shift already in `s`: its tangential part turns spins.
            let shift = if SHIFT {
                VecD::<D>::UNIT_X * (-pt.shift_scale * n[1])
            } else {
                VecD::<D>::ZERO
            };
            let rough = self
                .rule
                .collide_with_spin::<D>(&pair, vk, vl, spins, n, s, shift);
            [self.spins[k], self.spins[l]] = rough.spins;
            tangential = rough.tangential_impulse;
            if self.measuring {
                let t = self.time;
                let spin = &mut self.accumulators.spin;
                spin.change(pt.i, spins[0], rough.spins[0], t);
                spin.change(pt.j, spins[1], rough.spins[1], t);
            }
            rough.outcome
        } else {
            self.rule.collide::<D>(&pair, vk, vl, n, s)
        };
        if S::SHEARED {
            self.velocities[k] = self.shear.stream(out.v1, -lag);
            self.velocities[l] = self.shear.stream(out.v2, -lag);
        } else {
            self.velocities[k] = out.v1;
            self.velocities[l] = out.v2;
        }
        if self.measuring && rest > 0.0 && self.config.observables.exact_kinetic_integrals {
            let a = self.shear.shear_rate();
            for (species, mass, jump) in [
                (pt.i, pair.mass_i, (vk, out.v1)),
                (pt.j, pair.mass_j, (vl, out.v2)),
            ] {
                let kinetic = &mut self.accumulators.kinetic[species];
                add_flight_change::<D>(kinetic, mass, jump, rest, a, S::SHEARED);
            }
        }
        self.collisions += 1;
        if self.measuring {
            let acc = &mut self.accumulators;
            acc.collisions += 1;
            acc.energy_loss += out.energy_loss;
            if SHIFT || !self.dilute {
                acc.collisional
                    .add_outer(pair.sigma * out.normal_impulse, n, n);
                if K::SPIN {
                    acc.tangential.add_outer(pair.sigma, n, tangential);
                }
            }
            if observer.wants_collisions() {
                observer.collision(&CollisionRecord {
                    time: self.time,
                    k,
                    l,
                    species_k: pt.i,
                    species_l: pt.j,
                    normal: n,
                    normal_speed: s,
                    impulse: out.normal_impulse,
                    energy_loss: out.energy_loss,
                });
            }
        }
        (out.v1, out.v2)
    }

    /// The shift part's bounds for the current shear rate: the shift −a σ_ij σ̂_x σ̂_y of
    /// the approach speed is at most |a| σ_ij (−sgn(a) σ̂_x σ̂_y)⁺, whose integral over
    /// directions is Q_d |a| σ_ij (zero without the Enskog shift). Bounding it by its
    /// largest value |a| σ_ij/2 in every direction instead would propose S_d/(2 Q_d) = 3π/2
    /// (3D) or π (2D) times as many shift candidates.
    pub(super) fn refresh_shift_bounds(&mut self) {
        if !S::SHEARED || self.dilute {
            return;
        }
        let a = self.shear.shear_rate();
        for ty in &mut self.species_of_type {
            let sigma = self.table.pair(ty.i, ty.j).sigma;
            ty.shift_scale = a * sigma;
            ty.shift_bound = Dim::<D>::SHEAR_MOMENT * a.abs() * sigma;
        }
    }
}
