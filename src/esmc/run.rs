//! ESMC under the solver contract, and replicas.
//!
//! [`crate::solver::run`] drives a run: warm-up in pieces, under shear with jumps of the
//! temperature towards the energy balance of Eq. (2) (ESMC measures its warm-up pieces and
//! rescales its velocities for the jump), the steady-state checks, then windows. Independent
//! replicas run on streams of one seed and combine into one report, whose error bars are the
//! larger of those from the scatter of the replica means and from the autocorrelation of the
//! windows. A rough one-component estimate of the cooling rate and the viscosity gives the
//! initial temperature under shear and the heating rate of elastic particles.

use super::{Esmc, EsmcConfig};
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::Result;
use crate::mixture::{Mixture, PairTable};
use crate::observe::{Observer, ReducedUnits, Snapshot, WindowSample};
use crate::run::{RunCounters, RunLength, RunPlan, RunReport, Stage, StopFlag};
use crate::shear::ShearState;
use crate::solver::{EsmcSolver, Solver, StepStats, Target};

/// The shortest stretch, in epochs, that a stage measured in collisions per particle runs
/// to reach its target (see [`Esmc::advance_to_target`]).
const MIN_TAIL_EPOCH: f64 = 0.25;

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn collisions_per_particle(&self) -> f64 {
        2.0 * self.collisions as f64 / self.velocities.len() as f64
    }

    /// Advances epoch by epoch to `target`; true when `stop` ended it first.
    fn advance_to_target<O: Observer<D> + ?Sized>(
        &mut self,
        target: &Target,
        stop: &StopFlag,
        observer: &mut O,
    ) -> Result<bool> {
        match target.length {
            RunLength::Time(_) => {
                let end = target.time().unwrap_or(self.time);
                while self.time < end * (1.0 - 1e-14) - 1e-300 {
                    if stop.is_stopped() {
                        return Ok(true);
                    }
                    self.advance_bounded(end, observer)?;
                }
            }
            RunLength::CollisionsPerParticle(_) => {
                let end = target
                    .collisions_per_particle(self.velocities.len())
                    .unwrap_or(0.0);
                while self.collisions_per_particle() < end {
                    if stop.is_stopped() {
                        return Ok(true);
                    }
                    // Clip the epoch at the expected time of the target, so a stage cut into
                    // many pieces still ends each piece close to its share. A piece that
                    // falls short by less than a quarter epoch overshoots instead: every
                    // epoch costs a pass over the particles, however short.
                    let remaining = end - self.collisions_per_particle();
                    let nu = self.collision_frequency(self.sync_temperature());
                    let shortest = MIN_TAIL_EPOCH * self.config.epoch;
                    let limit = self.time + remaining.max(shortest) / nu;
                    self.advance_bounded(limit, observer)?;
                }
            }
        }
        Ok(false)
    }

    /// Runs `config.replicas` independent replicas of this solver's set-up (streams
    /// 0..replicas of the seed), in parallel when the `rayon` feature is on, and combines
    /// them: the error bars come from the scatter of the replica averages. The same seed and
    /// replica count give the same numbers bit for bit, whatever the thread count. The
    /// builder's [`crate::esmc::EsmcBuilder::run_replicas`] is the same call.
    pub fn run_replicas<M: Mixture<D> + Sync + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        plan: &RunPlan,
    ) -> Result<RunReport<D>> {
        Self::run_replicas_observed(mixture, shear, rule, config, plan, |_| ()).map(|(r, _)| r)
    }

    /// As [`Esmc::run_replicas`], with an observer for each replica from
    /// `make_observer(replica)`; returns them beside the combined report, in replica order.
    /// When the plan's stop flag ends the run, the replicas that had finished no measurement
    /// window are left out, with their observers.
    pub fn run_replicas_observed<M, O, F>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        plan: &RunPlan,
        make_observer: F,
    ) -> Result<(RunReport<D>, Vec<O>)>
    where
        M: Mixture<D> + Sync + ?Sized,
        O: Observer<D> + Send,
        F: Fn(usize) -> O + Sync,
    {
        Self::replicas_observed(mixture, shear, rule, config, None, plan, make_observer)
    }

    /// [`Esmc::run_replicas_observed`], every replica starting from the peculiar velocities
    /// `initial` where given ([`crate::EsmcBuilder::velocities`]).
    pub(super) fn replicas_observed<M, O, F>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        initial: Option<&[VecD<D>]>,
        plan: &RunPlan,
        make_observer: F,
    ) -> Result<(RunReport<D>, Vec<O>)>
    where
        M: Mixture<D> + Sync + ?Sized,
        O: Observer<D> + Send,
        F: Fn(usize) -> O + Sync,
    {
        // Zero replicas would otherwise reach the combination with nothing to combine, and
        // fail there without naming the parameter.
        config.validate()?;
        let replicas = config.replicas;
        let started = std::time::Instant::now();
        let run_one = |r: usize| -> Result<(RunReport<D>, O)> {
            let initial = initial.map(<[VecD<D>]>::to_vec);
            let mut solver =
                Self::construct(mixture, shear, rule.clone(), config, r as u64, initial)?;
            let mut observer = make_observer(r);
            let report = Solver::run(&mut solver, plan, &mut observer)?;
            Ok((report, observer))
        };
        #[cfg(feature = "rayon")]
        let results: Vec<Result<(RunReport<D>, O)>> = {
            use rayon::prelude::*;
            (0..replicas).into_par_iter().map(run_one).collect()
        };
        #[cfg(not(feature = "rayon"))]
        let results: Vec<Result<(RunReport<D>, O)>> = (0..replicas).map(run_one).collect();
        let (kept, dropped) =
            crate::replicas::finished_replicas(results, plan.stop.is_stopped(), |(r, _)| r)?;
        let (reports, observers): (Vec<RunReport<D>>, Vec<O>) = kept.into_iter().unzip();
        // With more replicas than threads the slowest replica is not the wall time: split
        // the measured wall time between the stages in proportion to the replicas' own.
        let (warm, measure) = reports.iter().fold((0.0, 0.0), |(w, m), r| {
            (
                w + r.counters.warm_up_seconds,
                m + r.counters.measure_seconds,
            )
        });
        let wall = started.elapsed().as_secs_f64();
        let mut combined = crate::replicas::combine_replicas(&ReducedUnits::of(mixture), reports)?;
        // A replica left out makes the run a partial one, even where every kept replica
        // finished before the stop.
        combined.stopped |= dropped;
        if warm + measure > 0.0 {
            combined.counters.warm_up_seconds = wall * warm / (warm + measure);
            combined.counters.measure_seconds = wall * measure / (warm + measure);
        }
        Ok((combined, observers))
    }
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

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Solver<D> for Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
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
            spins: K::SPIN.then_some(self.spins.as_slice()),
        }
    }

    fn particles(&self) -> usize {
        self.velocities.len()
    }

    fn shear_rate(&self) -> f64 {
        self.shear.shear_rate()
    }

    fn reduced_units(&self) -> ReducedUnits {
        self.units
    }

    fn counters(&self) -> RunCounters {
        Esmc::counters(self)
    }

    fn is_elastic(&self) -> bool {
        self.elastic
    }

    fn cools_freely(&self) -> bool {
        Esmc::cools_freely(self)
    }

    fn step(&mut self) -> Result<StepStats> {
        self.advance_bounded(f64::INFINITY, &mut ())
    }

    fn advance_to(
        &mut self,
        target: &Target,
        stop: &StopFlag,
        observer: &mut dyn Observer<D>,
    ) -> Result<bool> {
        // The candidate loop is compiled once with the observer's calls and once without;
        // a run that records no collisions takes the second, as fast as with no observer.
        if self.measuring && observer.wants_collisions() {
            self.advance_to_target(target, stop, observer)
        } else {
            self.advance_to_target(target, stop, &mut ())
        }
    }

    fn open_window(&mut self, _stage: Stage) {
        self.begin_window();
    }

    fn close_window(&mut self, _stage: Stage) -> Result<Option<WindowSample<D>>> {
        let window = self.close_window_sample();
        self.measuring = false;
        Ok(Some(window))
    }

    fn rescale_temperature(&mut self, ratio: f64) -> bool {
        let lambda = ratio.sqrt();
        self.velocities.iter_mut().for_each(|v| *v *= lambda);
        if K::SPIN {
            self.spins.iter_mut().for_each(|w| *w *= lambda);
            if self.measuring {
                let t = self.time;
                self.accumulators.spin.rescale(lambda, t);
            }
        }
        self.sync_sums = None;
        if self.rescale {
            self.reference_temperature *= ratio;
        }
        true
    }

    /// Estimated: elastic particles under shear heat at the relative rate 2 a² η/(d n T) > 0,
    /// with the rough one-component viscosity.
    fn elastic_heating_rate(&mut self) -> Result<f64> {
        let t = Solver::temperature(self);
        let (_, eta) = rough_transport::<D>(&self.table, t);
        let a = self.shear.shear_rate();
        Ok(2.0 * a * a * eta / (D as f64 * self.table.number_density() * t))
    }
}

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> EsmcSolver<D> for Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn collision_frequency(&self, t: f64) -> f64 {
        Esmc::collision_frequency(self, t)
    }
}
