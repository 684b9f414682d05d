//! Run control shared by the solvers: warm-up and measurement lengths, progress reports, a
//! stop flag that ends a run early without losing what was measured, and the report a run
//! returns.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::dim::{Dim, Dimension};
use crate::error::{Result, check};
use crate::observe::{PressureTensor, Rheology, WindowSample};

/// How long a stage of a run lasts.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum RunLength {
    /// Accepted collisions per particle (each collision counts for both particles).
    CollisionsPerParticle(f64),
    /// Simulated time.
    Time(f64),
}

impl RunLength {
    fn value(&self) -> f64 {
        match *self {
            RunLength::CollisionsPerParticle(c) => c,
            RunLength::Time(t) => t,
        }
    }

    fn validate(&self, name: &'static str) -> Result<()> {
        let value = self.value();
        check(name, value, value >= 0.0, "a finite length >= 0").map(|_| ())
    }
}

/// Which stage a run is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Stage {
    /// Relaxation towards the steady (or scaled cooling) state, not measured.
    WarmUp,
    /// Measurement.
    Measure,
}

/// What a progress callback receives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Current stage.
    pub stage: Stage,
    /// Fraction of the stage done, in [0, 1].
    pub fraction: f64,
    /// Simulated time.
    pub time: f64,
    /// Accepted collisions so far (all stages).
    pub collisions: u64,
    /// Current mixture temperature.
    pub temperature: f64,
}

impl core::fmt::Display for Progress {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let stage = match self.stage {
            Stage::WarmUp => "warm-up",
            Stage::Measure => "measure",
        };
        write!(
            f,
            "{stage} {:5.1} %  t = {:.4e}  collisions = {}  T = {:.4e}",
            100.0 * self.fraction,
            self.time,
            self.collisions,
            self.temperature
        )
    }
}

/// A flag another thread (a signal handler, a GUI) sets to end a run early. Clones share the
/// flag.
#[derive(Debug, Clone, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// A fresh, unset flag.
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks every run holding this flag to stop at its next window boundary.
    pub fn stop(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    /// True once [`StopFlag::stop`] was called.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A progress callback.
pub type ProgressCallback = Arc<dyn Fn(&Progress) + Send + Sync>;

/// Warm-up, measurement, windows, progress and stop flag of a run.
#[derive(Clone)]
pub struct RunPlan {
    /// Length of the unmeasured warm-up.
    pub warm_up: RunLength,
    /// Length of the measurement.
    pub measure: RunLength,
    /// Number of measurement windows the measurement is cut into; their scatter, corrected
    /// for the correlation between neighbouring windows (the Γ-method of
    /// [`crate::observe::gamma_method`]), gives the error bars. Where one step of a solver
    /// (an ESMC epoch, an MD collision) passes several windows' ends at once, the windows it
    /// leaves empty are dropped, so a report can hold fewer.
    pub windows: usize,
    /// Reject sheared runs that are not steady (the [`crate::Error::NotSteady`] checks of
    /// [`crate::solver::run`]). On by default.
    pub require_steady: bool,
    /// The largest |heating/cooling − 1| a steady run may show, beyond three standard
    /// errors (default 0.05), both over the last quarter of a measured warm-up and over the
    /// measurement. The temperature then drifts at most at the relative rate ζ · tolerance.
    pub steady_tolerance: f64,
    /// Called at every window boundary.
    pub progress: Option<ProgressCallback>,
    /// Ends the run early, keeping the finished windows.
    pub stop: StopFlag,
}

impl core::fmt::Debug for RunPlan {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("RunPlan")
            .field("warm_up", &self.warm_up)
            .field("measure", &self.measure)
            .field("windows", &self.windows)
            .field("require_steady", &self.require_steady)
            .field("steady_tolerance", &self.steady_tolerance)
            .field("progress", &self.progress.is_some())
            .field("stop", &self.stop.is_stopped())
            .finish()
    }
}

impl Default for RunPlan {
    fn default() -> Self {
        Self::steady_state()
    }
}

impl RunPlan {
    /// A steady-state plan: 100 collisions per particle of warm-up, 400 measured in 40
    /// windows.
    pub fn steady_state() -> Self {
        Self {
            warm_up: RunLength::CollisionsPerParticle(100.0),
            measure: RunLength::CollisionsPerParticle(400.0),
            windows: 40,
            require_steady: true,
            steady_tolerance: 0.05,
            progress: None,
            stop: StopFlag::new(),
        }
    }
    /// Warm-up length in collisions per particle.
    pub fn warm_up(mut self, collisions_per_particle: f64) -> Self {
        self.warm_up = RunLength::CollisionsPerParticle(collisions_per_particle);
        self
    }
    /// Measurement length in collisions per particle.
    pub fn measure(mut self, collisions_per_particle: f64) -> Self {
        self.measure = RunLength::CollisionsPerParticle(collisions_per_particle);
        self
    }
    /// Warm-up length in simulated time.
    pub fn warm_up_time(mut self, time: f64) -> Self {
        self.warm_up = RunLength::Time(time);
        self
    }
    /// Measurement length in simulated time.
    pub fn measure_time(mut self, time: f64) -> Self {
        self.measure = RunLength::Time(time);
        self
    }
    /// Number of measurement windows.
    pub fn windows(mut self, windows: usize) -> Self {
        self.windows = windows;
        self
    }
    /// Whether a temperature drift at the end of the warm-up is an error.
    pub fn require_steady(mut self, require: bool) -> Self {
        self.require_steady = require;
        self
    }
    /// The tolerance of the steady-state checks ([`RunPlan::steady_tolerance`]).
    pub fn steady_tolerance(mut self, tolerance: f64) -> Self {
        self.steady_tolerance = tolerance;
        self
    }
    /// Sets the progress callback.
    pub fn progress(mut self, callback: impl Fn(&Progress) + Send + Sync + 'static) -> Self {
        self.progress = Some(Arc::new(callback));
        self
    }
    /// Uses `stop` as the stop flag.
    pub fn stop_flag(mut self, stop: StopFlag) -> Self {
        self.stop = stop;
        self
    }
    /// Checks the lengths and the window count.
    pub fn validate(&self) -> Result<()> {
        self.warm_up.validate("warm_up")?;
        self.measure.validate("measure")?;
        // A zero warm-up measures the transient; a zero measurement measures nothing.
        let measure = self.measure.value();
        check("measure", measure, measure > 0.0, "a finite length > 0")?;
        check(
            "steady_tolerance",
            self.steady_tolerance,
            self.steady_tolerance > 0.0,
            "a tolerance > 0",
        )?;
        if self.windows < 2 {
            return Err(crate::Error::OutOfRange {
                name: "windows",
                value: self.windows as f64,
                expected: "at least 2 measurement windows",
            });
        }
        Ok(())
    }
    /// Reports progress, if a callback is set.
    pub fn report(&self, progress: &Progress) {
        if let Some(callback) = &self.progress {
            callback(progress);
        }
    }
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunCounters {
    /// Candidate pairs tested (ESMC) or events processed (event-driven MD).
    pub candidates: u64,
    /// Accepted collisions.
    pub collisions: u64,
    /// Times the majorant had to be raised (ESMC): a collision made a speed exceed its bound.
    /// Routine with the per-particle bounds, whose excess part covers it exactly; rare with
    /// the species maximum.
    pub majorant_raises: u64,
    /// Wall-clock seconds in the warm-up.
    #[cfg_attr(feature = "serde", serde(with = "crate::float_text"))]
    pub warm_up_seconds: f64,
    /// Wall-clock seconds in the measurement.
    #[cfg_attr(feature = "serde", serde(with = "crate::float_text"))]
    pub measure_seconds: f64,
}

impl RunCounters {
    /// Accepted collisions over candidates.
    pub fn acceptance_ratio(&self) -> f64 {
        self.collisions as f64 / self.candidates.max(1) as f64
    }
    /// Accepted collisions per wall-clock second, both stages.
    pub fn collisions_per_second(&self) -> f64 {
        self.collisions as f64 / (self.warm_up_seconds + self.measure_seconds).max(1e-12)
    }
}

/// What a run returns.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunReport<const D: usize>
where
    Dim<D>: Dimension,
{
    /// The rheology with error bars.
    pub rheology: Rheology,
    /// The mean pressure tensor in units of nT.
    pub reduced_pressure_tensor: PressureTensor<D>,
    /// The measurement windows behind the estimates (none of zero duration; see
    /// [`RunPlan::windows`]). In a freely cooling run (no shear, no rescaling) they are
    /// scaled to the first window's temperature
    /// ([`WindowSample::scaled_to_temperature`]).
    pub windows: Vec<WindowSample<D>>,
    /// Work counters of this run (warm-up and measurement).
    pub counters: RunCounters,
    /// True when the stop flag ended the run early; the finished windows are kept.
    pub stopped: bool,
}
