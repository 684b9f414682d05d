//! Time integration: the exact scheme's epochs and the stepped scheme's Strang steps.
//!
//! An epoch of the exact scheme runs the candidates as a Poisson process in continuous time,
//! for a length set by the mean free time and, under shear, capped at a strain of 1/2. Its
//! majorant is either the per-particle bounds or the species' largest speeds, with a pair type
//! drawn by rate and its two particles uniformly. The stepped scheme is the paper's operator
//! splitting: half a step of free streaming, each pair type's candidates counted by the
//! no-time-counter rule with carried remainders, and the other half step.

use rand::RngExt;

use super::flight::shear_stretch;
use super::{Esmc, Majorant, Scheme};
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, Tensor, Vector};
use crate::error::{Error, Result};
use crate::observe::Observer;
use crate::shear::ShearState;
use crate::solver::StepStats;

/// Largest shear strain a h of one exact-scheme epoch. With the species maximum the
/// velocities are held at the epoch's midpoint, so a candidate streams them by at most half
/// of it: a speed stretches by at most `shear_stretch(1/4)` < 1.13 over the epoch.
const MAX_EPOCH_STRAIN: f64 = 0.5;

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// Recomputes speed bounds B_i from the (synchronised) population and the candidate
    /// rates for an epoch or step with speed growth factor `growth`.
    fn refresh_majorant(&mut self, growth: f64) {
        for i in 0..self.table.species() {
            let range = self.offsets[i]..self.offsets[i + 1];
            let max2 = self.velocities[range]
                .iter()
                .map(|v| v.length_squared())
                .fold(0.0f64, f64::max);
            self.speed_bounds[i] = max2.sqrt();
        }
        self.refresh_rates(growth);
    }

    fn refresh_rates(&mut self, growth: f64) {
        let b1 = Dim::<D>::hemisphere_moment(1);
        self.refresh_shift_bounds();
        let mut total = 0.0;
        for ty in &mut self.species_of_type {
            ty.speed_bound = (self.speed_bounds[ty.i] + self.speed_bounds[ty.j]) * growth;
            ty.rate = ty.pairs * ty.kernel * (b1 * ty.speed_bound + ty.shift_bound);
            total += ty.rate;
        }
        self.total_rate = total;
    }

    /// Picks a pair type by its rate.
    #[inline]
    fn pick_type(&mut self) -> usize {
        if self.species_of_type.len() == 1 {
            return 0;
        }
        let mut target = self.rng.random::<f64>() * self.total_rate;
        let last = self.species_of_type.len() - 1;
        for (q, t) in self.species_of_type.iter().enumerate() {
            if target < t.rate {
                return q;
            }
            target -= t.rate;
        }
        last
    }

    /// Picks a pair type by rate and two distinct particles of it.
    #[inline]
    fn pick_pair(&mut self) -> (usize, usize, usize) {
        let ty = self.pick_type();
        let (k, l) = self.pick_partners(ty);
        (ty, k, l)
    }

    /// Two distinct particles, uniformly, of the species of pair type `ty`.
    #[inline]
    fn pick_partners(&mut self, ty: usize) -> (usize, usize) {
        let pt = self.species_of_type[ty];
        let ni = self.species_count(pt.i);
        let k = self.offsets[pt.i] + self.rng.random_range(0..ni);
        let l = if pt.i == pt.j {
            let mut l = self.offsets[pt.i] + self.rng.random_range(0..ni - 1);
            if l >= k {
                l += 1;
            }
            l
        } else {
            self.offsets[pt.j] + self.rng.random_range(0..self.species_count(pt.j))
        };
        (k, l)
    }

    /// The exact scheme up to `end`: candidates as a Poisson process of rate Λ, lazy
    /// streaming of the two particles each candidate touches.
    fn exact_until<const SHEARED: bool, const SHIFT: bool, O: Observer<D> + ?Sized>(
        &mut self,
        end: f64,
        growth: f64,
        observer: &mut O,
    ) -> StepStats {
        let start = self.work_counters();
        loop {
            let next = self.time + self.exponential() / self.total_rate;
            if next >= end {
                break;
            }
            self.time = next;
            self.candidates += 1;
            let (ty, k, l) = self.pick_pair();
            let lag = next - self.reference_time;
            let vk = self.current_velocity::<SHEARED>(k, lag);
            let vl = self.current_velocity::<SHEARED>(l, lag);
            let raises = self.majorant_raises;
            self.try_candidate::<SHIFT, O>(ty, k, l, vk, vl, (lag, end - next), observer);
            if self.majorant_raises != raises {
                self.refresh_rates(growth);
            }
        }
        let t_end = end;
        self.synchronise(t_end);
        self.time = t_end;
        self.stats_since(start)
    }

    /// Streams every particle over `tau` (stepped scheme), integrating the kinetic tensor
    /// from the species' Σ V⊗V gathered on the way.
    fn stream_all(&mut self, tau: f64) {
        let mut seconds = Vec::with_capacity(if self.measuring {
            self.table.species()
        } else {
            0
        });
        for i in 0..self.table.species() {
            let mut second = Tensor::ZERO;
            for v in &mut self.velocities[self.offsets[i]..self.offsets[i + 1]] {
                if self.measuring {
                    second.add_outer(1.0, *v, *v);
                }
                if S::SHEARED {
                    *v = self.shear.stream(*v, tau);
                }
            }
            if self.measuring {
                seconds.push(second);
            }
        }
        self.book_flights(seconds, tau);
        if self.measuring {
            self.accumulators.shear_integral += self.shear.shear_rate() * tau;
        }
    }

    /// One Strang step of length `dt`: half stream, collisions (NTC candidate counts with
    /// carried remainders), half stream.
    fn stepped<const SHIFT: bool, O: Observer<D> + ?Sized>(
        &mut self,
        dt: f64,
        observer: &mut O,
    ) -> StepStats {
        let start = self.work_counters();
        self.stream_all(0.5 * dt);
        self.time += 0.5 * dt;
        self.refresh_majorant(1.0);
        for ty in 0..self.species_of_type.len() {
            let expected = self.species_of_type[ty].rate * dt + self.remainders[ty];
            let count = expected.floor();
            self.remainders[ty] = expected - count;
            for _ in 0..count as u64 {
                self.candidates += 1;
                let (k, l) = self.pick_partners(ty);
                let (vk, vl) = (self.velocities[k], self.velocities[l]);
                let raises = self.majorant_raises;
                // Collisions sit at the step's midpoint; the second half-stream integrates
                // the new velocities, so nothing is booked ahead (rest = 0).
                self.try_candidate::<SHIFT, O>(ty, k, l, vk, vl, (0.0, 0.0), observer);
                if self.majorant_raises != raises {
                    // The bound must hold for the rest of this step's candidates.
                    self.refresh_rates(1.0);
                }
            }
        }
        self.stream_all(0.5 * dt);
        self.time += 0.5 * dt;
        self.reference_time = self.time;
        self.stats_since(start)
    }

    /// Advances by one epoch (exact) or one step (stepped), but not beyond `limit`.
    pub(super) fn advance_bounded<O: Observer<D> + ?Sized>(
        &mut self,
        limit: f64,
        observer: &mut O,
    ) -> Result<StepStats> {
        if self.rescale {
            self.rescale_temperature();
        } else if self.cools_freely() {
            self.remove_free_cooling_drift()?;
        }
        let tau_mf = self.mean_free_time();
        if !(tau_mf.is_finite() && tau_mf > 0.0) {
            return Err(Error::NonFinite {
                quantity: "mean free time",
                time: self.time,
            });
        }
        // What follows changes the velocities; only the bound majorant's epoch gathers the
        // sums again. A measurement uses the species' moment sums here (the speed moments,
        // and the exact scheme's kinetic integral): the closing pass or the rescaling
        // gathered them, or one pass does now.
        let sums = self.sync_sums.take();
        let needs_moments =
            self.config.observables.velocity_moments || matches!(self.config.scheme, Scheme::Exact);
        let start_sums = match sums {
            Some(sums) if !sums.species.is_empty() => Some(sums),
            _ if self.measuring && needs_moments => Some(self.gather::<true>(0.0)),
            sums => sums,
        };
        if let Some(sums) = &start_sums {
            self.record_moments(sums);
        }
        let shift = S::SHEARED && !self.dilute;
        let stats = match self.config.scheme {
            Scheme::Exact => {
                // Under shear the epoch is also capped at a strain of 1/2, so the speed
                // stretch factor of the majorant stays below 1.13 however large a* is.
                let mut h = self.config.epoch * tau_mf;
                if S::SHEARED && self.shear.shear_rate() != 0.0 {
                    h = h.min(MAX_EPOCH_STRAIN / self.shear.shear_rate().abs());
                }
                // The span to the limit is cut into equal epochs, none longer than h: an
                // epoch costs passes over the particles however short it is, so a span of
                // 1.1 h takes two epochs of 0.55 h and not one of h and one of 0.1 h.
                let span = limit - self.time;
                if span <= h {
                    h = span;
                } else if span.is_finite() {
                    h = span / (span / h).ceil();
                }
                let end = self.time + h;
                let start = self.time;
                if let Some(sums) = &start_sums {
                    self.book_flights(sums.species.iter().map(|&(second, _)| second), h);
                }
                // With the species maximum under shear the velocities are held at the epoch's
                // midpoint: a candidate streams them by at most h/2 either way. The bound
                // majorant bounds each flight from wherever the velocities are held.
                let growth = if S::SHEARED {
                    shear_stretch(0.5 * self.shear.shear_rate() * h)
                } else {
                    1.0
                };
                if self.config.majorant == Majorant::SpeciesMaximum {
                    if S::SHEARED {
                        self.synchronise(start + 0.5 * h);
                    }
                    self.refresh_majorant(growth);
                }
                let stats = match (self.config.majorant, S::SHEARED, shift) {
                    (Majorant::ParticleBounds, true, true) => {
                        self.exact_bounds_until::<true, true, O>(end, observer)
                    }
                    (Majorant::ParticleBounds, true, false) => {
                        self.exact_bounds_until::<true, false, O>(end, observer)
                    }
                    (Majorant::ParticleBounds, false, _) => {
                        self.exact_bounds_until::<false, false, O>(end, observer)
                    }
                    (Majorant::SpeciesMaximum, true, true) => {
                        self.exact_until::<true, true, O>(end, growth, observer)
                    }
                    (Majorant::SpeciesMaximum, true, false) => {
                        self.exact_until::<true, false, O>(end, growth, observer)
                    }
                    (Majorant::SpeciesMaximum, false, _) => {
                        self.exact_until::<false, false, O>(end, growth, observer)
                    }
                };
                if self.measuring {
                    self.accumulators.shear_integral += self.shear.shear_rate() * (end - start);
                }
                stats
            }
            Scheme::Stepped { dt } => {
                let step = (dt * tau_mf).min(limit - self.time);
                if shift || !self.dilute {
                    self.stepped::<true, O>(step, observer)
                } else {
                    self.stepped::<false, O>(step, observer)
                }
            }
        };
        let finite = match &self.sync_sums {
            // A non-finite velocity makes its sums non-finite.
            Some(sums) => sums.energy.is_finite() && sums.momentum.is_finite(),
            None => self.velocities.iter().all(|v| v.is_finite()),
        };
        if !finite {
            return Err(Error::NonFinite {
                quantity: "velocity",
                time: self.time,
            });
        }
        Ok(stats)
    }
}
