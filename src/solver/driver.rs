//! One run driver for every [`Solver`]: warm-up, the steady-state checks, measurement
//! windows, the stop flag and progress.
//!
//! A sheared state is steady when the viscous heating −a P_xy balances the collisional
//! cooling (Eq. (2)). The driver checks that balance twice, against the one tolerance
//! [`RunPlan::steady_tolerance`]: over the last quarter of the warm-up, where the solver
//! measures its warm-up pieces (ESMC does, MD does not, so as not to disturb its
//! trajectories), and over the measurement. Each check allows three standard errors on top of
//! the tolerance. In the first half of a sheared warm-up the driver also jumps the
//! temperature towards the balance, where the solver can rescale its velocities: with the
//! shear rate fixed, heating ∝ a²√T and cooling ∝ T^(3/2) near the Newtonian regime, so the
//! balance sits near T · heating/cooling.
//!
//! Observers see the measurement only: the warm-up runs with no observer, and each closed
//! window goes to [`Observer::sample`] and [`Observer::window`].

use std::time::Instant;

use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::observe::{Observer, Rheology, WindowSample};
use crate::run::{Progress, RunCounters, RunPlan, RunReport, Stage};
use crate::solver::{Mark, Solver, Target};

/// Pieces the warm-up is cut into: the points where the driver checks the stop flag, reports
/// progress and, for a solver that measures its warm-up, reads the energy balance.
pub const WARM_UP_PIECES: usize = 20;

/// Runs `solver` as `plan` says and returns the estimates of its measurement windows.
///
/// Errors: a bad plan; [`Error::NotSteady`] for an elastic sheared state (before any
/// warm-up), a warm-up that ends out of balance, or a measurement whose energy balance is
/// off (with `plan.require_steady`); [`Error::TooFewSamples`] when the stop flag ends the run
/// before a window is measured; what the solver's steps return.
pub fn run<const D: usize, S: Solver<D> + ?Sized>(
    solver: &mut S,
    plan: &RunPlan,
    observer: &mut dyn Observer<D>,
) -> Result<RunReport<D>>
where
    Dim<D>: Dimension,
{
    run_with_checkpoints(solver, plan, observer, None, &mut |_, _| Ok(()))
}

/// How far a run has come: with the solver's own state, what [`run_with_checkpoints`] needs to
/// continue it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunProgress<const D: usize> {
    /// Where the measurement began.
    pub measure_start: Mark,
    /// The measurement windows finished so far (empty windows included in the count).
    pub windows_done: usize,
    /// The windows measured so far, as the solver closed them.
    pub windows: Vec<WindowSample<D>>,
    /// The solver's counters when the run began.
    pub counters_before: RunCounters,
    /// Wall-clock seconds of the warm-up.
    pub warm_up_seconds: f64,
    /// Wall-clock seconds of the measurement so far.
    pub measure_seconds: f64,
}

/// What [`run_with_checkpoints`] calls at every measurement window's end, with the solver
/// and the run's progress: a point from which the run can be continued exactly.
pub type CheckpointCallback<'a, S, const D: usize> =
    dyn FnMut(&S, &RunProgress<D>) -> Result<()> + 'a;

/// [`run`], calling `checkpoint` at the end of every measurement window, and continuing from
/// `resume` when given: the progress saved beside the solver's state at such a point. A run
/// continued from any checkpoint gives the report of the uninterrupted run, wall-clock fields
/// aside, provided the solver was restored to the state saved with the progress. The
/// observer sees only the windows measured after the restart.
///
/// Errors: those of [`run`], and what `checkpoint` returns (the run stops there).
pub fn run_with_checkpoints<const D: usize, S: Solver<D> + ?Sized>(
    solver: &mut S,
    plan: &RunPlan,
    observer: &mut dyn Observer<D>,
    resume: Option<RunProgress<D>>,
    checkpoint: &mut CheckpointCallback<'_, S, D>,
) -> Result<RunReport<D>>
where
    Dim<D>: Dimension,
{
    plan.validate()?;
    let sheared = solver.shear_rate() != 0.0 && !solver.cools_freely();
    let (mut progress, finished) = match resume {
        Some(progress) => (progress, true),
        None => {
            if plan.require_steady && sheared && solver.is_elastic() {
                return Err(Error::NotSteady {
                    rate: solver.elastic_heating_rate()?,
                    time: solver.time(),
                });
            }
            let counters_before = solver.counters();
            let started = Instant::now();
            let finished = warm_up(solver, plan, sheared)?;
            let progress = RunProgress {
                measure_start: solver.mark(),
                windows_done: 0,
                windows: Vec::with_capacity(plan.windows),
                counters_before,
                warm_up_seconds: started.elapsed().as_secs_f64(),
                measure_seconds: 0.0,
            };
            (progress, finished)
        }
    };
    let mut stopped = !finished;
    if finished {
        stopped = measure(solver, plan, observer, &mut progress, checkpoint)?;
    }
    let RunProgress {
        mut windows,
        counters_before: before,
        warm_up_seconds,
        measure_seconds,
        ..
    } = progress;
    if windows.is_empty() {
        return Err(Error::TooFewSamples {
            what: "measurement windows (the run was stopped or measured no time)",
            needed: 1,
            found: 0,
        });
    }
    if solver.cools_freely() {
        // Free cooling: the windows scaled to the first one's temperature form the
        // stationary series of the scaled cooling state.
        let reference = windows[0].temperature();
        for w in &mut windows {
            *w = w.scaled_to_temperature(reference);
        }
    }
    let rheology = Rheology::from_series(&solver.reduced_units(), &[&windows])?;
    if plan.require_steady && sheared && !stopped && windows.len() >= 2 {
        check_measured_balance(plan, &rheology, &windows, solver.time())?;
    }
    let all: Vec<(f64, &WindowSample<D>)> = windows.iter().map(|w| (w.duration, w)).collect();
    let mean = WindowSample::weighted_average(&all);
    let after = solver.counters();
    Ok(RunReport {
        rheology,
        reduced_pressure_tensor: mean
            .pressure
            .scaled(1.0 / (mean.number_density * mean.temperature())),
        windows,
        counters: RunCounters {
            candidates: after.candidates - before.candidates,
            collisions: after.collisions - before.collisions,
            majorant_raises: after.majorant_raises - before.majorant_raises,
            warm_up_seconds,
            measure_seconds,
        },
        stopped,
    })
}

/// The warm-up in [`WARM_UP_PIECES`] pieces; false when the stop flag ended it.
fn warm_up<const D: usize, S: Solver<D> + ?Sized>(
    solver: &mut S,
    plan: &RunPlan,
    sheared: bool,
) -> Result<bool>
where
    Dim<D>: Dimension,
{
    let start = solver.mark();
    // (cooling rate, heating/cooling − 1) of each measured piece.
    let mut history: Vec<(f64, f64)> = Vec::new();
    solver.open_window(Stage::WarmUp);
    for piece in 1..=WARM_UP_PIECES {
        let fraction = piece as f64 / WARM_UP_PIECES as f64;
        let target = Target {
            start,
            length: plan.warm_up,
            fraction,
        };
        let interrupted = solver.advance_to(&target, &plan.stop, &mut ())?;
        let measured = solver.close_window(Stage::WarmUp)?;
        // A piece whose target an earlier step already passed is empty: it holds no
        // balance to test.
        if let Some(sample) = measured.filter(|s| s.duration > 0.0) {
            let heating = -sample.shear_rate * sample.pressure.shear_stress();
            if sheared && history.len() < WARM_UP_PIECES / 2 && sample.cooling_power > 0.0 {
                let ratio = (heating / sample.cooling_power).clamp(0.01, 100.0);
                if ratio.is_finite() {
                    solver.rescale_temperature(ratio);
                }
            }
            let imbalance = if sample.cooling_power > 0.0 {
                heating / sample.cooling_power - 1.0
            } else {
                f64::INFINITY
            };
            history.push((sample.cooling_rate(), imbalance));
        }
        if piece < WARM_UP_PIECES {
            solver.open_window(Stage::WarmUp);
        }
        plan.report(&progress_of(solver, Stage::WarmUp, fraction));
        if interrupted || plan.stop.is_stopped() {
            return Ok(false);
        }
    }
    if plan.require_steady && sheared && !history.is_empty() {
        check_warm_up_balance(plan, &history, solver.time())?;
    }
    Ok(true)
}

/// The measurement windows from `progress.windows_done` on; returns true when the stop flag
/// ended it before the last one.
fn measure<const D: usize, S: Solver<D> + ?Sized>(
    solver: &mut S,
    plan: &RunPlan,
    observer: &mut dyn Observer<D>,
    progress: &mut RunProgress<D>,
    checkpoint: &mut CheckpointCallback<'_, S, D>,
) -> Result<bool>
where
    Dim<D>: Dimension,
{
    if progress.windows_done == 0 {
        solver.begin_measurement();
    }
    for w in progress.windows_done + 1..=plan.windows {
        let started = Instant::now();
        let fraction = w as f64 / plan.windows as f64;
        let target = Target {
            start: progress.measure_start,
            length: plan.measure,
            fraction,
        };
        solver.open_window(Stage::Measure);
        let interrupted = solver.advance_to(&target, &plan.stop, observer)?;
        // A step can pass several short windows' targets at once (a long ESMC epoch, more
        // windows than collisions): the windows it leaves empty carry nothing to average.
        if let Some(window) = solver.close_window(Stage::Measure)?
            && window.duration > 0.0
        {
            observer.sample(&solver.snapshot());
            observer.window(&window);
            progress.windows.push(window);
        }
        progress.measure_seconds += started.elapsed().as_secs_f64();
        plan.report(&progress_of(solver, Stage::Measure, fraction));
        // A window the stop flag cut short is not the plan's: even the last one makes the
        // run a stopped one, whose results a sweep must not record as finished.
        if interrupted {
            return Ok(true);
        }
        if plan.stop.is_stopped() {
            return Ok(w < plan.windows);
        }
        progress.windows_done = w;
        checkpoint(solver, progress)?;
    }
    Ok(false)
}

fn progress_of<const D: usize, S: Solver<D> + ?Sized>(
    solver: &S,
    stage: Stage,
    fraction: f64,
) -> Progress
where
    Dim<D>: Dimension,
{
    Progress {
        stage,
        fraction,
        time: solver.time(),
        collisions: solver.counters().collisions,
        temperature: solver.temperature(),
    }
}

/// [`Error::NotSteady`] when the mean of heating/cooling − 1 over the last quarter of the
/// warm-up exceeds the tolerance plus three standard errors; the temperature then drifts at
/// the relative rate ζ · (heating/cooling − 1).
fn check_warm_up_balance(plan: &RunPlan, history: &[(f64, f64)], time: f64) -> Result<()> {
    let quarter = (history.len() / 4).max(2).min(history.len());
    let last = &history[history.len() - quarter..];
    if last.iter().any(|p| !p.1.is_finite()) {
        return Err(Error::NotSteady {
            time,
            rate: f64::MAX,
        });
    }
    let m = last.len() as f64;
    let mean = last.iter().map(|p| p.1).sum::<f64>() / m;
    let var = last.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0);
    if mean.abs() > plan.steady_tolerance + 3.0 * (var / m).sqrt() {
        return Err(Error::NotSteady {
            time,
            rate: mean * last[last.len() - 1].0,
        });
    }
    Ok(())
}

/// [`Error::NotSteady`] when the measured heating/cooling is off 1 by more than the tolerance
/// plus three standard errors: the measurement holds a transient (a warm-up too short for
/// weak dissipation, or a start far from the steady temperature). The rate reported is the
/// drift of ln T from the first window to the last.
fn check_measured_balance<const D: usize>(
    plan: &RunPlan,
    rheology: &Rheology,
    windows: &[WindowSample<D>],
    time: f64,
) -> Result<()> {
    let Some(balance) = rheology.energy_balance else {
        return Ok(());
    };
    if (balance.mean - 1.0).abs() <= plan.steady_tolerance + 3.0 * balance.std_error {
        return Ok(());
    }
    let (first, last) = (&windows[0], &windows[windows.len() - 1]);
    let span = 0.5 * (first.duration + last.duration)
        + windows[1..windows.len() - 1]
            .iter()
            .map(|w| w.duration)
            .sum::<f64>();
    Err(Error::NotSteady {
        time,
        rate: (last.temperature() / first.temperature()).ln() / span.max(f64::MIN_POSITIVE),
    })
}
