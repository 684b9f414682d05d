//! Sync points, temperature control and measurement windows.
//!
//! At a sync point every velocity is streamed to the current time, and one pass gathers the
//! momentum, the energy and, while measuring, each species' Σ V⊗V and Σ |V|⁴. The same pass
//! rescales to the reference temperature (the constant-T formulation) or, in free cooling,
//! removes the round-off drift of the centre of mass. A window closes into the kinetic (7) and
//! collisional (8) pressure tensors, the partial temperatures (9), the cooling power behind
//! (10), the speed moments and the collision frequency.

use super::Esmc;
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
use crate::error::{Error, Result};
use crate::observe::{SpinIntegrals, WindowSample};
use crate::shear::ShearState;
use crate::solver::Solver;

/// Measurement sums of the current window.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct Accumulators<const D: usize> {
    start: f64,
    pub(super) kinetic: Vec<Tensor<D>>,
    pub(super) collisional: Tensor<D>,
    pub(super) energy_loss: f64,
    pub(super) collisions: u64,
    pub(super) shear_integral: f64,
    moments: Vec<[f64; 2]>,
    moment_samples: u64,
    /// Spin integrals, kept only for a rule with spins (empty otherwise).
    pub(super) spin: SpinIntegrals,
    /// The collisional transfer of the impulses perpendicular to σ̂ (rules with spins).
    pub(super) tangential: Tensor<D>,
}

impl<const D: usize> Accumulators<D> {
    pub(super) fn new(species: usize, start: f64) -> Self {
        Self {
            start,
            kinetic: vec![Tensor::ZERO; species],
            collisional: Tensor::ZERO,
            energy_loss: 0.0,
            collisions: 0,
            shear_integral: 0.0,
            moments: vec![[0.0; 2]; species],
            moment_samples: 0,
            spin: SpinIntegrals::default(),
            tangential: Tensor::ZERO,
        }
    }
}

impl<const D: usize> Accumulators<D> {
    /// Whether the sums are sized for `species` species (a restored checkpoint is checked).
    #[cfg(feature = "serde")]
    pub(super) fn fits(&self, species: usize) -> bool {
        self.kinetic.len() == species && self.moments.len() == species
    }
}

/// Sums of the velocities at a sync point, gathered while they are streamed to it: enough
/// for the temperature, the momentum and a finiteness check, and per species for the next
/// epoch's kinetic integral and the speed moments, without another pass.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct SyncSums<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Σ m V.
    pub(super) momentum: VecD<D>,
    /// Σ m |V|².
    pub(super) energy: f64,
    /// Per species Σ V⊗V and Σ |V|⁴, gathered only while measuring (empty otherwise).
    pub(super) species: Vec<(Tensor<D>, f64)>,
}

/// Adds v's share to a species' moment sums (Σ V⊗V, Σ |V|⁴).
#[inline(always)]
fn add_moments<const D: usize>(sums: &mut (Tensor<D>, f64), v: VecD<D>)
where
    Dim<D>: Dimension,
{
    sums.0.add_outer(1.0, v, v);
    let v2 = v.length_squared();
    sums.1 += v2 * v2;
}

/// Below this mean squared speed of the heaviest species, a freely cooling run stops with
/// [`Error::TemperatureUnderflow`]: products of two squared speeds would leave the normal
/// range of f64.
const SMALLEST_SQUARED_SPEED: f64 = 1e-140;

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// Streams every stored velocity from the reference time to `t`, which becomes the
    /// reference. The kinetic tensor is not integrated here: [`Self::book_flights`]
    /// booked each flight up front.
    pub(super) fn synchronise(&mut self, t: f64) {
        if S::SHEARED {
            let lag = t - self.reference_time;
            for v in &mut self.velocities {
                *v = self.shear.stream(*v, lag);
            }
        }
        self.reference_time = t;
    }

    /// Streams every stored velocity to `t`, which becomes the reference, and gathers their
    /// sums there.
    pub(super) fn synchronise_with_sums(&mut self, t: f64) {
        let lag = t - self.reference_time;
        self.sync_sums = Some(self.gather_sums(lag));
        self.reference_time = t;
    }

    /// The sums of the stored velocities streamed by `lag` (stored so, under shear with
    /// `lag` ≠ 0).
    fn gather_sums(&mut self, lag: f64) -> SyncSums<D> {
        if self.measuring {
            self.gather::<true>(lag)
        } else {
            self.gather::<false>(lag)
        }
    }

    /// [`Self::gather_sums`], with the species' moment sums where `MOMENTS`: only a
    /// measurement uses them.
    pub(super) fn gather<const MOMENTS: bool>(&mut self, lag: f64) -> SyncSums<D> {
        let stream = S::SHEARED && lag != 0.0;
        let mut momentum = VecD::<D>::ZERO;
        let mut energy = 0.0;
        let species_count = self.table.species();
        let mut species = Vec::with_capacity(if MOMENTS { species_count } else { 0 });
        for i in 0..species_count {
            let m = self.table.masses()[i];
            let (mut sum, mut sum2) = (VecD::<D>::ZERO, 0.0);
            let mut moments = (Tensor::ZERO, 0.0);
            for v in &mut self.velocities[self.offsets[i]..self.offsets[i + 1]] {
                if stream {
                    *v = self.shear.stream(*v, lag);
                }
                sum += *v;
                sum2 += v.length_squared();
                if MOMENTS {
                    add_moments(&mut moments, *v);
                }
            }
            momentum += sum * m;
            energy += sum2 * m;
            if MOMENTS {
                species.push(moments);
            }
        }
        SyncSums {
            momentum,
            energy,
            species,
        }
    }

    /// The temperature at the current sync point, from the gathered sums where they are
    /// valid.
    pub(super) fn sync_temperature(&self) -> f64 {
        match &self.sync_sums {
            Some(sums) => sums.energy / (D as f64 * self.velocities.len() as f64),
            None => self.temperature(),
        }
    }

    /// Rescales to the reference temperature (constant-T formulation), at a sync point.
    ///
    /// The total momentum, zero at the start and conserved by collisions and streaming, is
    /// first set back to zero: rounding leaves a drift of order ε, and every rescaling
    /// amplifies it relative to the cooling peculiar motion by the factor the temperature
    /// fell, until after several hundred mean free times the whole population would move
    /// together and almost no candidate would collide.
    pub(super) fn rescale_temperature(&mut self) {
        let (drift, energy, t) = self.take_drift_and_temperature();
        if !(t > 0.0 && t.is_finite()) {
            self.velocities.iter_mut().for_each(|v| *v -= drift);
            return;
        }
        let factor = (self.reference_temperature / t).sqrt();
        // Where a measurement uses them, the species' sums of the rescaled velocities come
        // with the rescaling.
        let species = if self.measuring {
            self.rescale_pass::<true>(drift, factor)
        } else {
            self.rescale_pass::<false>(drift, factor)
        };
        self.shear = self.shear.scaled(factor);
        if K::SPIN {
            // Spins scale with the velocities: the similarity of the cooling state.
            self.spins.iter_mut().for_each(|w| *w *= factor);
            if self.measuring {
                let t = self.time;
                self.accumulators.spin.rescale(factor, t);
            }
        }
        self.sync_sums = Some(SyncSums {
            momentum: VecD::<D>::ZERO,
            energy: energy * factor * factor,
            species,
        });
    }

    /// The population's drift u = Σ m V / M, its energy about the drift Σ m |V − u|² and its
    /// temperature, from the closing pass's sums (taken) or from a pass now. Σ m |V − u|² =
    /// Σ m |V|² − M |u|², so removing the drift and rescaling then take one pass.
    fn take_drift_and_temperature(&mut self) -> (VecD<D>, f64, f64) {
        let mass: f64 = (0..self.table.species())
            .map(|i| self.table.masses()[i] * self.species_count(i) as f64)
            .sum();
        let sums = match self.sync_sums.take() {
            Some(sums) => sums,
            None => self.gather_sums(0.0),
        };
        let drift = sums.momentum / mass;
        let energy = sums.energy - mass * drift.length_squared();
        (
            drift,
            energy,
            energy / (D as f64 * self.velocities.len() as f64),
        )
    }

    /// Whether the temperature falls freely: no shear, and no rescaling.
    pub(super) fn cools_freely(&self) -> bool {
        let sheared = S::SHEARED && self.shear.shear_rate() != 0.0;
        !sheared && !self.rescale
    }

    /// Free cooling: subtracts the drift of the total momentum, as the rescaling does.
    /// Round-off moves the centre of mass by some 1e-16 of the initial thermal speed, and
    /// once the temperature has fallen by 30 orders of magnitude that drift is as large as
    /// the thermal speeds. Fails with [`Error::TemperatureUnderflow`] before the squared
    /// speeds of the heaviest species approach the smallest normal number, where no collision
    /// could be resolved any more and a run in collisions per particle would never end.
    pub(super) fn remove_free_cooling_drift(&mut self) -> Result<()> {
        let heaviest = self.table.masses().iter().copied().fold(0.0, f64::max);
        let (drift, energy, t) = self.take_drift_and_temperature();
        if t / heaviest < SMALLEST_SQUARED_SPEED {
            return Err(Error::TemperatureUnderflow {
                temperature: t,
                time: self.time,
            });
        }
        let species = if self.measuring {
            self.rescale_pass::<true>(drift, 1.0)
        } else {
            self.rescale_pass::<false>(drift, 1.0)
        };
        self.sync_sums = Some(SyncSums {
            momentum: VecD::<D>::ZERO,
            energy,
            species,
        });
        Ok(())
    }

    /// Sets every velocity V to (V − `drift`) `factor`; where `MOMENTS`, returns the
    /// species' Σ V⊗V and Σ |V|⁴ of the new velocities (else nothing).
    fn rescale_pass<const MOMENTS: bool>(
        &mut self,
        drift: VecD<D>,
        factor: f64,
    ) -> Vec<(Tensor<D>, f64)> {
        let species_count = self.table.species();
        let mut species = Vec::with_capacity(if MOMENTS { species_count } else { 0 });
        for i in 0..species_count {
            let mut moments = (Tensor::ZERO, 0.0);
            for v in &mut self.velocities[self.offsets[i]..self.offsets[i + 1]] {
                *v = (*v - drift) * factor;
                if MOMENTS {
                    add_moments(&mut moments, *v);
                }
            }
            if MOMENTS {
                species.push(moments);
            }
        }
        species
    }

    /// Samples the species' second and fourth speed moments from their sums at a sync point.
    pub(super) fn record_moments(&mut self, sums: &SyncSums<D>) {
        if !self.measuring || !self.config.observables.velocity_moments {
            return;
        }
        for (i, (second, fourth)) in sums.species.iter().enumerate() {
            let count = self.species_count(i) as f64;
            self.accumulators.moments[i][0] += second.trace() / count;
            self.accumulators.moments[i][1] += fourth / count;
        }
        self.accumulators.moment_samples += 1;
    }

    pub(super) fn begin_window(&mut self) {
        self.accumulators = Accumulators::new(self.table.species(), self.time);
        if K::SPIN {
            self.accumulators.spin =
                SpinIntegrals::open_grouped(&self.spins, &self.offsets, self.time);
        }
        self.measuring = true;
    }

    pub(super) fn close_window_sample(&mut self) -> WindowSample<D> {
        let spin = K::SPIN.then(|| {
            let species = self.table.species();
            let counts: Vec<usize> = (0..species).map(|i| self.species_count(i)).collect();
            let inertia = (0..species)
                .map(|i| self.rule.moment_of_inertia(i))
                .collect();
            let time = self.time;
            self.accumulators.spin.close(
                time,
                &counts,
                inertia,
                crate::collision::rotational_dof(D),
            )
        });
        let acc = &self.accumulators;
        let duration = self.time - acc.start;
        let n = self.velocities.len() as f64;
        let volume = n / self.table.number_density();
        let norm = 1.0 / (volume * duration);
        let mut collisional = acc.collisional;
        let spin = spin.map(|mut spin| {
            collisional += acc.tangential;
            spin.antisymmetric_stress =
                crate::observe::antisymmetric_part(&acc.tangential.scaled(norm));
            spin
        });
        let mut kinetic = Tensor::ZERO;
        for t in &acc.kinetic {
            kinetic += *t;
        }
        // The collisions book their flight changes unsymmetrised (`add_flight_change`).
        let kinetic = (kinetic + kinetic.transpose()).scaled(0.5);
        let species = self.table.species();
        let samples = acc.moment_samples.max(1) as f64;
        WindowSample {
            duration,
            shear_rate: acc.shear_integral / duration,
            number_density: self.table.number_density(),
            mole_fractions: (0..species)
                .map(|i| self.species_count(i) as f64 / n)
                .collect(),
            pressure: crate::observe::PressureTensor {
                kinetic: kinetic.scaled(norm),
                collisional: collisional.scaled(norm),
            },
            partial_temperatures: (0..species)
                .map(|i| {
                    acc.kinetic[i].trace() / (D as f64 * self.species_count(i) as f64 * duration)
                })
                .collect(),
            cooling_power: acc.energy_loss * norm,
            speed_moments: if acc.moment_samples > 0 {
                acc.moments
                    .iter()
                    .map(|m| [m[0] / samples, m[1] / samples])
                    .collect()
            } else {
                Vec::new()
            },
            collision_frequency: 2.0 * acc.collisions as f64 / (n * duration),
            spin,
        }
    }
}
