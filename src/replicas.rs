//! Independent replicas of one state point, run side by side and combined.
//!
//! Both simulation routes run replicas the same way: each replica is an independent run
//! (its own random stream in ESMC, its own initial state in MD), they run in parallel on
//! the rayon pool, and [`combine_replicas`] merges their reports: one duration-weighted
//! sample per replica, with the error bar the larger of the scatter between the replica
//! means and the Γ-method error of the pooled window series. A stop keeps the replicas that
//! finished a measurement window.

use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::observe::{ReducedUnits, Rheology, WindowSample};
use crate::run::{RunCounters, RunReport};

/// The most replicas one state point runs; more independent runs are a sweep over seeds.
pub const MAX_REPLICAS: usize = 1024;

/// Runs `f(0)`, …, `f(n − 1)` on the rayon pool (in order without the `rayon` feature),
/// results in index order.
pub(crate) fn in_parallel<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(f).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        (0..n).map(f).collect()
    }
}

/// The replicas' results: all of them, or after a stop (`stopped`) those that finished a
/// measurement window, with whether any was left out. A stop reaches the replicas at
/// different stages (with more replicas than threads, some before they start), and those
/// without a window have nothing to give.
pub(crate) fn finished_replicas<T, const D: usize>(
    results: Vec<Result<T>>,
    stopped: bool,
    report: impl Fn(&T) -> &RunReport<D>,
) -> Result<(Vec<T>, bool)>
where
    Dim<D>: Dimension,
{
    if !stopped {
        return Ok((results.into_iter().collect::<Result<_>>()?, false));
    }
    let started = results.len();
    let kept: Vec<T> = results
        .into_iter()
        .filter_map(|r| r.ok().filter(|t| !report(t).windows.is_empty()))
        .collect();
    if kept.is_empty() {
        return Err(Error::TooFewSamples {
            what: "measurement windows (the run was stopped before a replica finished one)",
            needed: 1,
            found: 0,
        });
    }
    let dropped = kept.len() < started;
    Ok((kept, dropped))
}

/// Combines independent replica reports: one duration-weighted sample per replica, errors
/// from their scatter; counters add up (wall times are the slowest replica's, the wall time
/// of replicas that ran side by side; [`crate::Esmc::run_replicas`] and
/// [`crate::Edmd::run_replicas`] replace them by the measured wall time of the whole run).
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
