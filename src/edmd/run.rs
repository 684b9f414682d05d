//! MD under the solver contract: measurement windows over which the estimators of
//! Eqs. (6)-(10) are accumulated and closed into [`WindowSample`]s, and the [`Solver`] and
//! [`EventDrivenSolver`] interfaces through which [`crate::solver::run`] drives it.
//!
//! The warm-up is not measured: opening a window brings every particle to the common time,
//! which would change the rounding of the trajectories and so the run. MD does not jump its
//! temperature either; a sheared run should start near the steady temperature
//! ([`crate::EdmdConfig::temperature`]).

use super::events::Target as StageEnd;
use super::{Edmd, EventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
use crate::error::{Error, Result};
use crate::observe::{Observer, PressureTensor, ReducedUnits, Snapshot, WindowSample};
use crate::run::{RunCounters, RunLength, Stage, StopFlag};
use crate::shear::ShearState;
use crate::solver::{EventDrivenSolver, EventRecord, Solver, StepStats, Target};

#[derive(Clone)]
pub(super) struct SnapshotData<const D: usize>
where
    Dim<D>: Dimension,
{
    positions: Vec<VecD<D>>,
    velocities: Vec<VecD<D>>,
    /// In particle order; empty for a rule without spins.
    spins: Vec<crate::collision::Spin>,
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    fn begin_window(&mut self) {
        self.sync_all();
        self.window.clear(self.time);
        if K::SPIN {
            self.window.spin =
                crate::observe::SpinIntegrals::open_grouped(&self.spins, &self.offsets, self.time);
        }
        self.measuring = true;
    }

    /// Closes the current window (particles must be synchronised).
    fn finish_window(&mut self) -> WindowSample<D> {
        let tau = self.time - self.window.start;
        let s = self.pairs.species();
        let spin = K::SPIN.then(|| {
            let counts = self.species_counts();
            let inertia = (0..s).map(|i| self.rule.moment_of_inertia(i)).collect();
            let time = self.time;
            let mut spin =
                self.window
                    .spin
                    .close(time, &counts, inertia, crate::collision::rotational_dof(D));
            spin.antisymmetric_stress = crate::observe::antisymmetric_part(
                &self.window.tangential.scaled(1.0 / (self.volume * tau)),
            );
            spin
        });
        let collisional = if K::SPIN {
            self.window.collisional + self.window.tangential
        } else {
            self.window.collisional
        };
        let n = self.state.len();
        let rate = self.shear.shear_rate();
        let scale = 1.0 / (self.volume * tau);
        let mut kinetic = Tensor::<D>::ZERO;
        let mut partial_temperatures = vec![0.0; s];
        let mut speed_moments = vec![[0.0; 2]; s];
        for i in 0..s {
            let k = self
                .window
                .kinetic_integral(i, if S::SHEARED { rate } else { 0.0 });
            kinetic += k;
            let ni = self.offsets[i + 1] - self.offsets[i];
            if ni > 0 {
                partial_temperatures[i] = k.trace() / (D as f64 * ni as f64 * tau);
                let (mut v2, mut v4) = (0.0, 0.0);
                for p in self.offsets[i]..self.offsets[i + 1] {
                    let w = self.peculiar_now(p).length_squared();
                    v2 += w;
                    v4 += w * w;
                }
                speed_moments[i] = [v2 / ni as f64, v4 / ni as f64];
            }
        }
        WindowSample {
            duration: tau,
            shear_rate: rate,
            number_density: n as f64 / self.volume,
            mole_fractions: self
                .species_counts()
                .iter()
                .map(|&c| c as f64 / n as f64)
                .collect(),
            pressure: PressureTensor {
                kinetic: kinetic.scaled(scale),
                collisional: collisional.scaled(scale),
            },
            partial_temperatures,
            cooling_power: self.window.loss * scale,
            speed_moments,
            collision_frequency: 2.0 * self.window.collisions as f64 / (n as f64 * tau),
            spin,
        }
    }

    /// The positions at the current time, folded into the box [0, L_a), in particle order
    /// (species order): the snapshot's, as a `Vec` for [`crate::EdmdBuilder::initial_state`].
    pub fn positions(&self) -> Vec<VecD<D>> {
        self.snapshot_data().positions.clone()
    }
    /// The peculiar velocities V = v − a (y − L_y/2) x̂ at the current time, in particle
    /// order (species order): the snapshot's, as a `Vec` for [`crate::EdmdBuilder::initial_state`].
    pub fn peculiar_velocities(&self) -> Vec<VecD<D>> {
        self.snapshot_data().velocities.clone()
    }

    /// The particles' spins in particle order: empty unless the rule has
    /// [`EnskogCollision::SPIN`].
    pub fn spins(&self) -> Vec<crate::collision::Spin> {
        let mut spins = vec![crate::collision::Spin::ZERO; self.spins.len()];
        for (k, w) in self.spins.iter().enumerate() {
            spins[self.id(k)] = *w;
        }
        spins
    }
    /// Replaces the spins, given in particle order (that of [`Edmd::spins`]), for example to
    /// start far from equipartition. Spins do not move particles: no event changes.
    ///
    /// Errors: [`Error::NotModelled`] for a rule without spins, [`Error::InitialState`] for
    /// a wrong count or a spin that is not finite.
    pub fn set_spins(&mut self, spins: &[crate::collision::Spin]) -> Result<()> {
        if !K::SPIN {
            return Err(Error::NotModelled {
                solver: "event-driven MD",
                what: "spins for a rule without them",
                fix: "use a rule with EnskogCollision::SPIN, such as RoughInelastic",
            });
        }
        crate::collision::check_spins(spins, self.state.len())?;
        for k in 0..self.spins.len() {
            self.spins[k] = spins[self.id(k)];
        }
        self.snapshot.take();
        Ok(())
    }

    fn snapshot_data(&self) -> &SnapshotData<D> {
        self.snapshot.get_or_init(|| {
            let n = self.state.len();
            let mut positions = vec![VecD::<D>::ZERO; n];
            let mut velocities = vec![VecD::<D>::ZERO; n];
            for k in 0..n {
                positions[self.id(k)] = self.wrapped(k);
                velocities[self.id(k)] = self.peculiar_now(k);
            }
            SnapshotData {
                positions,
                velocities,
                spins: self.spins(),
            }
        })
    }
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// The end of `target` in MD's own clock: a time, or a whole number of collisions.
    fn stage_end(&self, target: &Target) -> StageEnd {
        match target.length {
            RunLength::CollisionsPerParticle(_) => {
                StageEnd::Collisions(target.collision_count(self.state.len()).unwrap_or(0))
            }
            RunLength::Time(_) => StageEnd::Time(target.time().unwrap_or(self.time)),
        }
    }
}

impl<const D: usize, K, S, Q> Solver<D> for Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    fn time(&self) -> f64 {
        self.time
    }

    fn temperature(&self) -> f64 {
        let n = self.state.len();
        let e: f64 = (0..n)
            .map(|k| self.mass_of(k) * self.peculiar_now(k).length_squared())
            .sum();
        e / (D as f64 * n as f64)
    }

    fn snapshot(&self) -> Snapshot<'_, D> {
        let data = self.snapshot_data();
        Snapshot {
            time: self.time,
            shear_rate: self.shear.shear_rate(),
            velocities: &data.velocities,
            species_offsets: &self.offsets,
            positions: Some(&data.positions),
            spins: K::SPIN.then_some(data.spins.as_slice()),
        }
    }

    fn particles(&self) -> usize {
        self.state.len()
    }

    fn shear_rate(&self) -> f64 {
        self.shear.shear_rate()
    }

    fn reduced_units(&self) -> ReducedUnits {
        self.units
    }

    fn counters(&self) -> RunCounters {
        RunCounters {
            candidates: self.counts.processed,
            collisions: self.counts.collisions,
            ..RunCounters::default()
        }
    }

    fn is_elastic(&self) -> bool {
        self.elastic
    }

    fn cools_freely(&self) -> bool {
        !(S::SHEARED && self.shear.shear_rate() != 0.0)
    }

    /// A batch of events holding N/2 collisions, one per particle on average.
    fn step(&mut self) -> Result<StepStats> {
        let (events, collisions) = (self.counts.processed, self.counts.collisions);
        let batch = (self.state.len() as u64 / 2).max(1);
        self.advance_until(StageEnd::Collisions(collisions + batch), None, &mut ())?;
        Ok(StepStats {
            time: self.time,
            candidates: self.counts.processed - events,
            collisions: self.counts.collisions - collisions,
            majorant_raises: 0,
        })
    }

    fn advance_to(
        &mut self,
        target: &Target,
        stop: &StopFlag,
        observer: &mut dyn Observer<D>,
    ) -> Result<bool> {
        let end = self.stage_end(target);
        let events_before = self.counts.processed;
        // Collision records are built only for an observer that reads them; the other
        // path is the same code with the observer compiled out.
        let result = if self.measuring && observer.wants_collisions() {
            self.advance_until(end, Some(stop), observer)
        } else {
            self.advance_until(end, Some(stop), &mut ())
        };
        let interrupted = match result {
            Ok(interrupted) => interrupted,
            Err(e) => {
                self.measuring = false;
                return Err(e);
            }
        };
        if self.measuring
            && !interrupted
            && self.time <= self.window.start
            && self.counts.processed > events_before
        {
            // The window's collisions all happened at one instant: the clock has stalled in
            // an inelastic collapse that the watchdog's window did not span.
            self.measuring = false;
            return Err(Error::InelasticCollapse {
                events: self.counts.processed - events_before,
                window: 0.0,
            });
        }
        Ok(interrupted)
    }

    fn open_window(&mut self, stage: Stage) {
        if stage == Stage::Measure {
            self.begin_window();
        }
    }

    fn close_window(&mut self, stage: Stage) -> Result<Option<WindowSample<D>>> {
        if stage == Stage::WarmUp || !self.measuring {
            return Ok(None);
        }
        self.sync_all();
        self.measuring = false;
        let measured = self.time > self.window.start;
        let window = self.finish_window();
        if measured {
            self.record_homogeneity();
        }
        Ok(Some(window))
    }

    fn begin_measurement(&mut self) {
        self.profiles.clear();
    }

    /// Measured: the drift of ln T over N more collisions.
    fn elastic_heating_rate(&mut self) -> Result<f64> {
        let (t0, time0) = (self.temperature(), self.time);
        let end = StageEnd::Collisions(self.counts.collisions + self.state.len() as u64);
        self.advance_until(end, None, &mut ())?;
        Ok((self.temperature() / t0).ln() / (self.time - time0).max(f64::MIN_POSITIVE))
    }
}

impl<const D: usize, K, S, Q> EventDrivenSolver<D> for Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    fn next_event(&mut self) -> Result<EventRecord<D>> {
        match self.execute_next(f64::INFINITY, &mut ())? {
            Some(record) => Ok(record),
            None => Err(Error::NonFinite {
                quantity: "next event time",
                time: self.time,
            }),
        }
    }

    fn check_state(&self) -> Result<()> {
        self.check_consistency()
    }
}
