//! Running a sweep: one task by its method, and a [`SweepRunner`] that runs a shard's pending
//! tasks in parallel, appends each record as it finishes, honours the stop flag and shows
//! progress.

use std::collections::HashSet;
use std::sync::{Arc, Mutex};

use super::storage::{Sink, open_for_append};
use super::{Sweep, SweepFiles, SweepRecord, SweepTask};
use crate::error::{Error, Result};
use crate::point::{PointControl, PointRequest, run_point};
use crate::run::StopFlag;

impl Sweep {
    /// Runs one task and returns its record, or `None` when `stop` ended the run early (a
    /// run that completed before the flag was seen is kept). A failed run is a record with
    /// its error. Rerunning a task gives the same record up to
    /// wall-clock times.
    pub fn run_task(&self, task: &SweepTask, stop: &StopFlag) -> Option<SweepRecord> {
        self.run_task_with(task, stop, &self.fingerprint())
    }

    fn run_task_with(
        &self,
        task: &SweepTask,
        stop: &StopFlag,
        fingerprint: &str,
    ) -> Option<SweepRecord> {
        let point = self.points[task.point_index];
        let spec = &self.methods[task.method_index];
        let request = PointRequest {
            point: point.spec(),
            method: spec.settings.clone(),
            seed: task.seed,
            closure: None,
        };
        let control = PointControl {
            stop: stop.clone(),
            ..PointControl::default()
        };
        let (rheology, error, cost, warnings) = match run_point(&request, &control) {
            // A partial measurement is not a result: the point runs again on resume.
            Ok(report) if report.stopped => return None,
            // A run stopped during its warm-up reports too few samples: interrupted, not failed.
            Err(_) if stop.is_stopped() => return None,
            Ok(report) => (
                Some(report.rheology),
                None,
                report.counters,
                report.warnings,
            ),
            Err(e) => (None, Some(e.to_string()), None, Vec::new()),
        };
        Some(SweepRecord {
            fingerprint: fingerprint.to_string(),
            index: task.index,
            key: task.key.clone(),
            label: spec.label.clone(),
            method: spec.settings.method(),
            point,
            seed: task.seed,
            rheology,
            error,
            cost,
            warnings,
            version: env!("CARGO_PKG_VERSION").to_string(),
        })
    }

    /// A runner for this sweep: all tasks, the global thread pool, a progress bar, a fresh
    /// stop flag.
    pub fn runner(&self) -> SweepRunner<'_> {
        SweepRunner {
            sweep: self,
            shard: (0, 1),
            threads: None,
            stop: StopFlag::new(),
            progress: true,
            on_record: None,
        }
    }
}

/// What a sweep run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SweepSummary {
    /// Tasks in this shard.
    pub tasks: usize,
    /// Tasks skipped because the files already held them.
    pub skipped: usize,
    /// Tasks run and written by this call (including failed ones).
    pub written: usize,
    /// Of those, tasks that failed (recorded with their error).
    pub failed: usize,
    /// Tasks left for a later call (the stop flag was set).
    pub remaining: usize,
}

impl SweepSummary {
    /// True when every task of the shard has a record.
    pub fn is_complete(&self) -> bool {
        self.remaining == 0
    }
}

impl core::fmt::Display for SweepSummary {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} tasks: {} already done, {} written ({} failed), {} remaining",
            self.tasks, self.skipped, self.written, self.failed, self.remaining
        )
    }
}

/// A callback for each record as it is written.
pub type RecordCallback = Arc<dyn Fn(&SweepRecord) + Send + Sync>;

/// Reads a shard `K/N` as given on a command line (`0 <= K < N`), for drivers of job arrays.
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((k, n)) if n > 0 && k < n => Ok((k, n)),
        _ => Err(Error::InvalidSweep {
            reason: format!("shard '{text}' is not K/N with 0 <= K < N"),
        }),
    }
}

/// Runs a [`Sweep`] (or one shard of it) into [`SweepFiles`].
#[derive(Clone)]
pub struct SweepRunner<'a> {
    sweep: &'a Sweep,
    shard: (usize, usize),
    threads: Option<usize>,
    stop: StopFlag,
    progress: bool,
    on_record: Option<RecordCallback>,
}

impl core::fmt::Debug for SweepRunner<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SweepRunner")
            .field("shard", &self.shard)
            .field("threads", &self.threads)
            .field("stopped", &self.stop.is_stopped())
            .field("progress", &self.progress)
            .finish_non_exhaustive()
    }
}

impl SweepRunner<'_> {
    /// Runs only the tasks with `index % n == k` (shard k of n, 0 ≤ k < n).
    pub fn shard(mut self, k: usize, n: usize) -> Self {
        self.shard = (k, n);
        self
    }
    /// Runs on a pool of `threads` threads instead of rayon's global pool (ignored without
    /// the `rayon` feature).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = Some(threads);
        self
    }
    /// Uses `stop` to end the sweep early; an I/O error while writing sets it too.
    pub fn stop_flag(mut self, stop: StopFlag) -> Self {
        self.stop = stop;
        self
    }
    /// Shows a progress bar on standard error (on by default; hidden when standard error is
    /// not a terminal, and without the `progress` feature).
    pub fn progress_bar(mut self, show: bool) -> Self {
        self.progress = show;
        self
    }
    /// Calls `callback` with each record once it is written and flushed.
    pub fn on_record(mut self, callback: impl Fn(&SweepRecord) + Send + Sync + 'static) -> Self {
        self.on_record = Some(Arc::new(callback));
        self
    }

    /// The tasks of this runner's shard, in index order.
    pub fn tasks(&self) -> Vec<SweepTask> {
        let (k, n) = self.shard;
        self.sweep
            .tasks()
            .into_iter()
            .filter(|t| n > 0 && t.index % n == k)
            .collect()
    }

    /// Runs the shard's tasks that `files` does not hold yet, appending each record to both
    /// files as it finishes. Creates the files (and their folders) when missing.
    ///
    /// Errors: an invalid sweep or shard, a file of another sweep ([`Error::SweepMismatch`]),
    /// a damaged or unwritable file ([`Error::Io`]). Failed points are records, not errors.
    pub fn run(&self, files: &SweepFiles) -> Result<SweepSummary> {
        self.sweep.validate()?;
        let (k, n) = self.shard;
        if n == 0 || k >= n {
            return Err(Error::InvalidSweep {
                reason: format!("shard {k} of {n}: expected 0 <= k < n"),
            });
        }
        let fingerprint = self.sweep.fingerprint();
        let existing = open_for_append(files, &fingerprint)?;
        let done: HashSet<String> = existing.into_iter().map(|r| r.key).collect();
        let tasks = self.tasks();
        let todo: Vec<SweepTask> = tasks
            .iter()
            .filter(|t| !done.contains(&t.key))
            .cloned()
            .collect();
        let sink = Sink::open(files)?;
        let state = Mutex::new(RunState {
            sink,
            written: 0,
            failed: 0,
            error: None,
        });
        let bar = ProgressDisplay::new(self.progress, todo.len());
        let run_one = |task: &SweepTask| {
            if self.stop.is_stopped() {
                return;
            }
            let Some(record) = self.sweep.run_task_with(task, &self.stop, &fingerprint) else {
                return;
            };
            let mut state = state.lock().unwrap_or_else(|e| e.into_inner());
            if state.error.is_some() {
                return;
            }
            match state.sink.append(&record) {
                Ok(()) => {
                    state.written += 1;
                    if record.error.is_some() {
                        state.failed += 1;
                    }
                    drop(state);
                    bar.advance(&record);
                    if let Some(callback) = &self.on_record {
                        callback(&record);
                    }
                }
                Err(e) => {
                    state.error = Some(e);
                    self.stop.stop();
                }
            }
        };
        self.for_each(&todo, run_one);
        bar.finish();
        let state = state.into_inner().unwrap_or_else(|e| e.into_inner());
        if let Some(e) = state.error {
            return Err(e);
        }
        Ok(SweepSummary {
            tasks: tasks.len(),
            skipped: tasks.len() - todo.len(),
            written: state.written,
            failed: state.failed,
            remaining: todo.len() - state.written,
        })
    }

    #[cfg(feature = "rayon")]
    fn for_each(&self, tasks: &[SweepTask], f: impl Fn(&SweepTask) + Send + Sync) {
        use rayon::prelude::*;
        // One task per job, so long and short points balance.
        let run = || tasks.par_iter().with_max_len(1).for_each(&f);
        match self
            .threads
            .and_then(|t| rayon::ThreadPoolBuilder::new().num_threads(t).build().ok())
        {
            Some(pool) => pool.install(run),
            None => run(),
        }
    }

    #[cfg(not(feature = "rayon"))]
    fn for_each(&self, tasks: &[SweepTask], f: impl Fn(&SweepTask)) {
        tasks.iter().for_each(f);
    }
}

struct RunState {
    sink: Sink,
    written: usize,
    failed: usize,
    error: Option<Error>,
}

/// The progress bar, or nothing.
struct ProgressDisplay {
    #[cfg(feature = "progress")]
    bar: Option<indicatif::ProgressBar>,
}

impl ProgressDisplay {
    #[cfg_attr(not(feature = "progress"), allow(unused_variables))]
    fn new(show: bool, tasks: usize) -> Self {
        #[cfg(feature = "progress")]
        {
            let bar = show.then(|| {
                let bar = indicatif::ProgressBar::new(tasks as u64);
                if let Ok(style) = indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} points, eta {eta} {msg}",
                ) {
                    bar.set_style(style.progress_chars("=> "));
                }
                // Redraws the clock while long points run.
                bar.enable_steady_tick(std::time::Duration::from_millis(500));
                bar
            });
            Self { bar }
        }
        #[cfg(not(feature = "progress"))]
        Self {}
    }
    #[cfg_attr(not(feature = "progress"), allow(unused_variables))]
    fn advance(&self, record: &SweepRecord) {
        #[cfg(feature = "progress")]
        if let Some(bar) = &self.bar {
            bar.set_message(record.key.clone());
            bar.inc(1);
        }
    }
    fn finish(&self) {
        #[cfg(feature = "progress")]
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
