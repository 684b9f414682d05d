//! Runs: the warm-up and measurement stages, the steady-state check, and replicas.
//!
//! A run warms up in chunks, under shear with Newton-like jumps of the temperature towards the
//! energy balance of Eq. (2), fails if that balance is still off at the end, and then measures
//! in windows. Independent replicas run on streams of one seed and combine into one report,
//! whose error bars are the larger of those from the scatter of the replica means and from the
//! autocorrelation of the windows. A rough one-component estimate of the cooling rate and the
//! viscosity gives the initial temperature under shear and the heating rate of elastic
//! particles.

use std::time::Instant;

use super::{Esmc, EsmcConfig};
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, Vector};
use crate::error::{Error, Result};
use crate::mixture::{Mixture, PairTable};
use crate::observe::{Observer, ReducedUnits, Rheology, Snapshot, WindowSample};
use crate::run::{Progress, RunCounters, RunLength, RunPlan, RunReport, Stage};
use crate::shear::ShearState;
use crate::solver::{EsmcSolver, StepStats};

/// The shortest stretch, in epochs, that a stage measured in collisions per particle runs
/// to reach its target (see [`Esmc::run_stage`]).
const MIN_TAIL_EPOCH: f64 = 0.25;

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn collisions_per_particle(&self) -> f64 {
        2.0 * self.collisions as f64 / self.velocities.len() as f64
    }

    /// Runs one stage up to `length` from now, in `chunks` pieces; calls `each` after each
    /// piece. Returns false if the stop flag ended it.
    fn run_stage<O: Observer<D>>(
        &mut self,
        length: RunLength,
        chunks: usize,
        plan: &RunPlan,
        stage: Stage,
        observer: &mut O,
        mut each: impl FnMut(&mut Self, &mut O) -> Result<()>,
    ) -> Result<bool> {
        let start_time = self.time;
        let start_c = self.collisions_per_particle();
        for chunk in 1..=chunks {
            let fraction = chunk as f64 / chunks as f64;
            match length {
                RunLength::Time(total) => {
                    let target = start_time + total * fraction;
                    while self.time < target * (1.0 - 1e-14) - 1e-300 {
                        self.advance_bounded(target, observer)?;
                    }
                }
                RunLength::CollisionsPerParticle(total) => {
                    let target = start_c + total * fraction;
                    while self.collisions_per_particle() < target {
                        // Clip the epoch at the expected time of the target, so a stage cut
                        // into many pieces still ends each piece close to its share. A piece
                        // that falls short by less than a quarter epoch overshoots instead:
                        // every epoch costs a pass over the particles, however short.
                        let remaining = target - self.collisions_per_particle();
                        let nu = self.collision_frequency(self.sync_temperature());
                        let shortest = MIN_TAIL_EPOCH * self.config.epoch;
                        let limit = self.time + remaining.max(shortest) / nu;
                        self.advance_bounded(limit, observer)?;
                    }
                }
            }
            each(self, observer)?;
            plan.report(&Progress {
                stage,
                fraction,
                time: self.time,
                collisions: self.collisions,
                temperature: self.temperature(),
            });
            if plan.stop.is_stopped() {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Fails with [`Error::NotSteady`] when the energy balance of Eq. (2) is still off at the
    /// end of the warm-up: when the mean of heating/cooling − 1 over its last quarter exceeds
    /// the tolerance plus three standard errors. The temperature then drifts at the relative
    /// rate ζ · (heating/cooling − 1).
    fn check_steady(&self, history: &[(f64, f64)]) -> Result<()> {
        let quarter = (history.len() / 4).max(2).min(history.len());
        let last = &history[history.len() - quarter..];
        if last.iter().any(|p| !p.1.is_finite()) {
            return Err(Error::NotSteady {
                time: self.time,
                rate: f64::MAX,
            });
        }
        let m = last.len() as f64;
        let mean = last.iter().map(|p| p.1).sum::<f64>() / m;
        let var = last.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0);
        if mean.abs() > self.config.steady_tolerance + 3.0 * (var / m).sqrt() {
            return Err(Error::NotSteady {
                time: self.time,
                rate: mean * last[last.len() - 1].0,
            });
        }
        Ok(())
    }

    /// Runs `config.replicas` independent replicas of this solver's set-up (streams
    /// 0..replicas of the seed), in parallel when the `rayon` feature is on, and combines
    /// them: the error bars come from the scatter of the replica averages. The same seed and
    /// replica count give the same numbers bit for bit, whatever the thread count.
    pub fn run_replicas<M: Mixture<D> + Sync + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        plan: &RunPlan,
    ) -> Result<RunReport<D>>
    where
        K: Send + Sync,
        S: Send + Sync,
    {
        // Zero replicas would otherwise reach the combination with nothing to combine, and
        // fail there without naming the parameter.
        config.validate()?;
        let replicas = config.replicas;
        let started = std::time::Instant::now();
        let run_one = |r: usize| -> Result<RunReport<D>> {
            let mut solver = Self::with_rule(mixture, shear, rule.clone(), config, r as u64)?;
            solver.run(plan, &mut ())
        };
        #[cfg(feature = "rayon")]
        let reports: Vec<Result<RunReport<D>>> = {
            use rayon::prelude::*;
            (0..replicas).into_par_iter().map(run_one).collect()
        };
        #[cfg(not(feature = "rayon"))]
        let reports: Vec<Result<RunReport<D>>> = (0..replicas).map(run_one).collect();
        let reports: Vec<RunReport<D>> = reports.into_iter().collect::<Result<_>>()?;
        // With more replicas than threads the slowest replica is not the wall time: split
        // the measured wall time between the stages in proportion to the replicas' own.
        let (warm, measure) = reports.iter().fold((0.0, 0.0), |(w, m), r| {
            (
                w + r.counters.warm_up_seconds,
                m + r.counters.measure_seconds,
            )
        });
        let wall = started.elapsed().as_secs_f64();
        let mut combined = combine_replicas(&ReducedUnits::of(mixture), reports)?;
        if warm + measure > 0.0 {
            combined.counters.warm_up_seconds = wall * warm / (warm + measure);
            combined.counters.measure_seconds = wall * measure / (warm + measure);
        }
        Ok(combined)
    }
}

/// Combines independent replica reports: one duration-weighted sample per replica, errors
/// from their scatter; counters add up (wall times are the slowest replica's, the wall time
/// of replicas that ran side by side; [`Esmc::run_replicas`] replaces them by the measured
/// wall time of the whole run).
pub fn combine_replicas<const D: usize>(
    units: &ReducedUnits,
    mut reports: Vec<RunReport<D>>,
) -> Result<RunReport<D>>
where
    Dim<D>: Dimension,
{
    if reports.len() == 1 {
        return Ok(reports.pop().unwrap());
    }
    let per_replica: Vec<WindowSample<D>> = reports
        .iter()
        .map(|r| {
            let w: Vec<(f64, &WindowSample<D>)> =
                r.windows.iter().map(|w| (w.duration, w)).collect();
            WindowSample::weighted_average(&w)
        })
        .collect();
    // Error bars from the scatter of the replica means, and from the autocorrelation of all
    // replicas' window series; few replicas make the first unreliable, and a transient
    // that differs from replica to replica shows only in it, so the larger of the two is
    // reported.
    let from_replicas = Rheology::from_samples(units, &per_replica)?;
    let series: Vec<&[WindowSample<D>]> = reports.iter().map(|r| r.windows.as_slice()).collect();
    let from_windows = Rheology::from_series(units, &series)?;
    let rheology = from_replicas.with_larger_errors(&from_windows);
    let all: Vec<(f64, &WindowSample<D>)> = per_replica.iter().map(|w| (w.duration, w)).collect();
    let mean = WindowSample::weighted_average(&all);
    let mut counters = RunCounters::default();
    for r in &reports {
        counters.candidates += r.counters.candidates;
        counters.collisions += r.counters.collisions;
        counters.majorant_raises += r.counters.majorant_raises;
        counters.warm_up_seconds = counters.warm_up_seconds.max(r.counters.warm_up_seconds);
        counters.measure_seconds = counters.measure_seconds.max(r.counters.measure_seconds);
    }
    Ok(RunReport {
        rheology,
        reduced_pressure_tensor: mean
            .pressure
            .scaled(1.0 / (mean.number_density * mean.temperature())),
        stopped: reports.iter().any(|r| r.stopped),
        windows: reports.into_iter().flat_map(|r| r.windows).collect(),
        counters,
    })
}

/// Rough cooling rate and shear viscosity at temperature `t` of an equivalent one-component
/// fluid (mole-fraction averages of m, σ, α and χ): the Maxwellian ζ and the dilute
/// first-Sonine viscosity divided by χ. Only for initial guesses and error messages.
fn rough_transport<const D: usize>(table: &PairTable, t: f64) -> (f64, f64)
where
    Dim<D>: Dimension,
{
    let s = table.species();
    let x = table.mole_fractions();
    let (mut m, mut sigma, mut alpha, mut chi) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..s {
        m += x[i] * table.masses()[i];
        sigma += x[i] * table.diameters()[i];
        for j in 0..s {
            let p = table.pair(i, j);
            alpha += x[i] * x[j] * p.alpha;
            chi += x[i] * x[j] * if table.is_dilute() { 1.0 } else { p.chi };
        }
    }
    let d = D as f64;
    let n = table.number_density();
    // K_d = π^((d−1)/2)/Γ(d/2) = B_0/√π.
    let k_d = Dim::<D>::hemisphere_moment(0) / core::f64::consts::PI.sqrt();
    let area = sigma.powi(D as i32 - 1);
    let zeta = 2.0 / d * k_d * chi * (1.0 - alpha * alpha) * n * area * (t / m).sqrt();
    let eta = (d + 2.0) * (m * t).sqrt() / (8.0 * k_d * area) / chi;
    (zeta, eta)
}

/// The shear rate at which [`rough_transport`] balances a² η = (d/2) n T ζ at temperature t.
pub(super) fn rough_steady_shear_rate<const D: usize>(table: &PairTable, t: f64) -> f64
where
    Dim<D>: Dimension,
{
    let (zeta, eta) = rough_transport::<D>(table, t);
    (0.5 * D as f64 * table.number_density() * t * zeta / eta).sqrt()
}

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> EsmcSolver<D> for Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn advance(&mut self) -> Result<StepStats> {
        self.advance_bounded(f64::INFINITY, &mut ())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn temperature(&self) -> f64 {
        let n = self.velocities.len() as f64;
        let mut sum = 0.0;
        for i in 0..self.table.species() {
            let m = self.table.masses()[i];
            sum += m * self.velocities[self.offsets[i]..self.offsets[i + 1]]
                .iter()
                .map(|v| v.length_squared())
                .sum::<f64>();
        }
        sum / (D as f64 * n)
    }

    fn snapshot(&self) -> Snapshot<'_, D> {
        Snapshot {
            time: self.time,
            shear_rate: self.shear.shear_rate(),
            velocities: &self.velocities,
            species_offsets: &self.offsets,
            positions: None,
        }
    }

    fn run<O: Observer<D>>(&mut self, plan: &RunPlan, observer: &mut O) -> Result<RunReport<D>> {
        plan.validate()?;
        let s = self.table.species();
        let elastic = (0..s).all(|i| (0..s).all(|j| self.table.pair(i, j).alpha == 1.0));
        if plan.require_steady && S::SHEARED && self.shear.shear_rate() != 0.0 && elastic {
            // Elastic particles under shear only heat, at the relative rate
            // 2 a² η/(d n T) > 0: there is no steady state.
            let t = self.temperature();
            let (_, eta) = rough_transport::<D>(&self.table, t);
            let a = self.shear.shear_rate();
            let rate = 2.0 * a * a * eta / (D as f64 * self.table.number_density() * t);
            return Err(Error::NotSteady {
                time: self.time,
                rate,
            });
        }
        let started = Instant::now();
        let mut history = Vec::new();
        let warm_chunks = 20;
        let accelerate = S::SHEARED && self.shear.shear_rate() != 0.0;
        self.begin_window();
        let finished = self.run_stage(
            plan.warm_up,
            warm_chunks,
            plan,
            Stage::WarmUp,
            observer,
            |me, _| {
                let sample = me.close_window();
                // A chunk whose target an earlier epoch already passed is empty: it holds
                // no balance to test.
                if sample.duration <= 0.0 {
                    me.begin_window();
                    return Ok(());
                }
                if accelerate && history.len() < warm_chunks / 2 && sample.cooling_power > 0.0 {
                    // Newton-like jump towards the steady temperature: with the shear rate
                    // fixed, heating −a P_xy ∝ a²√T and cooling ∝ T^(3/2) near the
                    // Newtonian regime, so the balance sits near T · heating/cooling; far
                    // above it P_xy saturates and the jump undershoots, so repeated jumps
                    // converge from either side. Rescaling V by λ is the same jump.
                    let heating = -sample.shear_rate * sample.pressure.shear_stress();
                    let ratio = (heating / sample.cooling_power).clamp(0.01, 100.0);
                    if ratio.is_finite() {
                        let lambda = ratio.sqrt();
                        me.velocities.iter_mut().for_each(|v| *v *= lambda);
                        me.sync_sums = None;
                        if me.rescale {
                            me.reference_temperature *= ratio;
                        }
                    }
                }
                let heating = -sample.shear_rate * sample.pressure.shear_stress();
                let imbalance = if sample.cooling_power > 0.0 {
                    heating / sample.cooling_power - 1.0
                } else {
                    f64::INFINITY
                };
                history.push((sample.cooling_rate(), imbalance));
                me.begin_window();
                Ok(())
            },
        )?;
        self.measuring = false;
        let warm_up_seconds = started.elapsed().as_secs_f64();
        if finished && plan.require_steady && S::SHEARED {
            self.check_steady(&history)?;
        }
        let measure_started = Instant::now();
        let mut windows = Vec::with_capacity(plan.windows);
        let mut stopped = !finished;
        if finished {
            self.begin_window();
            self.observing = true;
            let completed = self.run_stage(
                plan.measure,
                plan.windows,
                plan,
                Stage::Measure,
                observer,
                |me, obs| {
                    // An epoch can pass several short windows' targets at once (a long
                    // `EsmcConfig::epoch`, or more windows than collisions): the windows it
                    // leaves empty carry no time and nothing to average.
                    let window = me.close_window();
                    if window.duration > 0.0 {
                        windows.push(window);
                        obs.sample(&me.snapshot());
                    }
                    me.begin_window();
                    Ok(())
                },
            )?;
            stopped = !completed;
        }
        self.measuring = false;
        self.observing = false;
        if windows.is_empty() {
            return Err(Error::TooFewSamples {
                what: "ESMC measurement windows",
                needed: 1,
                found: 0,
            });
        }
        if self.cools_freely() {
            // Free cooling: the windows scaled to the initial temperature form the stationary
            // series of the scaled cooling state (`WindowSample::scaled_to_temperature`), the
            // same for every replica.
            for w in &mut windows {
                *w = w.scaled_to_temperature(self.reference_temperature);
            }
        }
        let rheology = Rheology::from_series(&self.units, &[&windows])?;
        let all: Vec<(f64, &WindowSample<D>)> = windows.iter().map(|w| (w.duration, w)).collect();
        let mean = WindowSample::weighted_average(&all);
        Ok(RunReport {
            rheology,
            reduced_pressure_tensor: mean
                .pressure
                .scaled(1.0 / (mean.number_density * mean.temperature())),
            windows,
            counters: RunCounters {
                candidates: self.candidates,
                collisions: self.collisions,
                majorant_raises: self.majorant_raises,
                warm_up_seconds,
                measure_seconds: measure_started.elapsed().as_secs_f64(),
            },
            stopped,
        })
    }
}
