//! Measurement runs: a warm-up, then windows over which the estimators of Eqs. (6)-(10)
//! are accumulated and closed into [`WindowSample`]s. Under shear the energy balance of
//! the steady state, heating −a P_xy against cooling (Eq. (2)), is checked before the
//! rheology is reported; without shear the windows are scaled to the first one's
//! temperature, the stationary series of the homogeneous cooling state. Also the
//! [`EventDrivenSolver`] interface: single events, the temperature and snapshots.

use std::time::Instant;

use super::events::Target;
use super::{Edmd, EventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
use crate::error::{Error, Result};
use crate::observe::{Observer, PressureTensor, Rheology, Snapshot, WindowSample};
use crate::run::{Progress, RunCounters, RunLength, RunPlan, RunReport, Stage};
use crate::shear::ShearState;
use crate::solver::{EventDrivenSolver, EventRecord};

/// Largest tolerated steady-state energy imbalance |heating/cooling − 1| of a sheared
/// measurement, beyond three standard errors, before [`Error::NotSteady`].
const STEADY_TOLERANCE: f64 = 0.05;

pub(super) struct SnapshotData<const D: usize>
where
    Dim<D>: Dimension,
{
    positions: Vec<VecD<D>>,
    velocities: Vec<VecD<D>>,
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// Runs one measured window of the given length from the current state, without warm-up.
    pub fn measure_window(&mut self, length: RunLength) -> Result<WindowSample<D>> {
        self.begin_window();
        let target = self.target(length, self.time, self.counts.collisions, 1.0);
        let result = self.advance_until(target, None, &mut ());
        self.sync_all();
        self.measuring = false;
        result?;
        Ok(self.finish_window())
    }

    fn target(&self, length: RunLength, start_time: f64, start_collisions: u64, f: f64) -> Target {
        match length {
            RunLength::CollisionsPerParticle(c) => Target::Collisions(
                start_collisions + (f * c * self.state.len() as f64 / 2.0).round() as u64,
            ),
            RunLength::Time(t) => Target::Time(start_time + f * t),
        }
    }

    fn begin_window(&mut self) {
        self.sync_all();
        self.window.clear(self.time);
        self.measuring = true;
    }

    /// Closes the current window (particles must be synchronised).
    fn finish_window(&mut self) -> WindowSample<D> {
        let tau = self.time - self.window.start;
        let s = self.pairs.species();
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
                collisional: self.window.collisional.scaled(scale),
            },
            partial_temperatures,
            cooling_power: self.window.loss * scale,
            speed_moments,
            collision_frequency: 2.0 * self.window.collisions as f64 / (n as f64 * tau),
        }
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
            }
        })
    }

    fn progress(&self, stage: Stage, fraction: f64) -> Progress {
        Progress {
            stage,
            fraction,
            time: self.time,
            collisions: self.counts.collisions,
            temperature: self.temperature(),
        }
    }

    fn all_elastic(&self) -> bool {
        let s = self.pairs.species();
        (0..s).all(|i| (0..s).all(|j| self.pairs.pair(i, j).alpha == 1.0))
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
        match self.step(f64::INFINITY, &mut ())? {
            Some(record) => Ok(record),
            None => Err(Error::NonFinite {
                quantity: "next event time",
                time: self.time,
            }),
        }
    }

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
        }
    }

    fn check_state(&self) -> Result<()> {
        self.check_consistency()
    }

    fn run<O: Observer<D>>(&mut self, plan: &RunPlan, observer: &mut O) -> Result<RunReport<D>> {
        plan.validate()?;
        let chunks = plan.windows;
        let collisions_start = self.counts.collisions;
        let events_start = self.counts.processed;
        let wall = Instant::now();
        let (warm_time, warm_collisions) = (self.time, self.counts.collisions);
        let t_start = self.temperature();
        for c in 1..=chunks {
            let target = self.target(
                plan.warm_up,
                warm_time,
                warm_collisions,
                c as f64 / chunks as f64,
            );
            let stopped = self.advance_until(target, Some(&plan.stop), observer)?;
            plan.report(&self.progress(Stage::WarmUp, c as f64 / chunks as f64));
            if stopped || plan.stop.is_stopped() {
                return Err(Error::TooFewSamples {
                    what: "rheology (stopped during warm-up)",
                    needed: 1,
                    found: 0,
                });
            }
        }
        let warm_up_seconds = wall.elapsed().as_secs_f64();
        let sheared = S::SHEARED && self.shear.shear_rate() != 0.0;
        if sheared && plan.require_steady && self.all_elastic() {
            // Elastic particles under shear heat without bound: measure the drift and stop.
            let (mut t0, mut time0) = (t_start, warm_time);
            if self.time <= warm_time {
                t0 = self.temperature();
                time0 = self.time;
                let target = Target::Collisions(self.counts.collisions + self.state.len() as u64);
                self.advance_until(target, Some(&plan.stop), observer)?;
            }
            let t1 = self.temperature();
            let rate = (t1 / t0).ln() / (self.time - time0).max(f64::MIN_POSITIVE);
            return Err(Error::NotSteady {
                time: self.time,
                rate,
            });
        }
        let wall = Instant::now();
        self.profiles.clear();
        let (measure_time, measure_collisions) = (self.time, self.counts.collisions);
        let mut windows = Vec::with_capacity(plan.windows);
        let mut stopped = false;
        self.begin_window();
        for w in 1..=plan.windows {
            let target = self.target(
                plan.measure,
                measure_time,
                measure_collisions,
                w as f64 / plan.windows as f64,
            );
            let events_before = self.counts.processed;
            let result = self.advance_until(target, Some(&plan.stop), observer);
            self.sync_all();
            let interrupted = match result {
                Ok(s) => s,
                Err(e) => {
                    self.measuring = false;
                    return Err(e);
                }
            };
            // A window whose target the previous one already reached (more windows than
            // collisions) processes no event and is skipped below.
            if !interrupted
                && self.time <= self.window.start
                && self.counts.processed > events_before
            {
                // The window's collisions all happened at one instant: the clock has
                // stalled in an inelastic collapse that the watchdog's window did not span.
                self.measuring = false;
                return Err(Error::InelasticCollapse {
                    events: self.counts.processed - events_start,
                    window: 0.0,
                });
            }
            if self.time > self.window.start {
                windows.push(self.finish_window());
                self.record_homogeneity();
                let snapshot = self.snapshot();
                observer.sample(&snapshot);
            }
            plan.report(&self.progress(Stage::Measure, w as f64 / plan.windows as f64));
            if interrupted || plan.stop.is_stopped() {
                stopped = w < plan.windows;
                break;
            }
            self.window.clear(self.time);
        }
        self.measuring = false;
        let measure_seconds = wall.elapsed().as_secs_f64();
        // Without shear the temperature falls freely, by orders of magnitude over a run: the
        // windows are scaled to the first one's temperature, which makes them the stationary
        // series of the scaled cooling state (`WindowSample::scaled_to_temperature`).
        if !sheared && let Some(first) = windows.first() {
            let reference = first.temperature();
            for w in &mut windows {
                *w = w.scaled_to_temperature(reference);
            }
        }
        let rheology = Rheology::from_series(&self.units, &[&windows])?;
        if sheared && plan.require_steady && !stopped && windows.len() >= 2 {
            // The heating −a P_xy must balance the cooling (Eq. (2)) within 5 % and three
            // standard errors, or the measurement holds a transient (a warm-up too short for
            // weak dissipation, or a start far from the steady temperature).
            if let Some(balance) = rheology.energy_balance
                && (balance.mean - 1.0).abs() > STEADY_TOLERANCE + 3.0 * balance.std_error
            {
                let (first, last) = (&windows[0], &windows[windows.len() - 1]);
                let span = 0.5 * (first.duration + last.duration)
                    + windows[1..windows.len() - 1]
                        .iter()
                        .map(|w| w.duration)
                        .sum::<f64>();
                return Err(Error::NotSteady {
                    time: self.time,
                    rate: (last.temperature() / first.temperature()).ln()
                        / span.max(f64::MIN_POSITIVE),
                });
            }
        }
        let refs: Vec<(f64, &WindowSample<D>)> = windows.iter().map(|w| (w.duration, w)).collect();
        let mean = WindowSample::weighted_average(&refs);
        let nt = mean.number_density * mean.temperature();
        Ok(RunReport {
            rheology,
            reduced_pressure_tensor: mean.pressure.scaled(1.0 / nt),
            windows,
            counters: RunCounters {
                candidates: self.counts.processed - events_start,
                collisions: self.counts.collisions - collisions_start,
                majorant_raises: 0,
                warm_up_seconds,
                measure_seconds,
            },
            stopped,
        })
    }
}
