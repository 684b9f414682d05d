//! The simulation routes as traits, so drivers, observers and convergence loops are written
//! once for either.
//!
//! [`Solver`] is the contract both routes keep: time, temperature, snapshot, one step, one
//! measurement window, and a whole run. It is dyn-compatible, so `Box<dyn Solver<D>>` holds
//! Enskog Monte Carlo or event-driven MD alike. Its [`Solver::run`] is [`run`], one driver
//! for every solver: warm-up, the steady-state checks of Eq. (2), measurement windows, stop
//! flag and progress, with the same [`RunPlan`] giving the same semantics in both routes.
//!
//! [`EsmcSolver`] solves the Enskog equation (3)-(4) by Enskog Simulation Monte Carlo in the
//! homogeneous Lagrangian frame; [`EventDrivenSolver`] integrates the exact N-particle
//! dynamics of inelastic hard disks or spheres under Lees–Edwards boundaries. Each adds what
//! only its route has.

mod driver;

pub use driver::{CheckpointCallback, RunProgress, WARM_UP_PIECES, run, run_with_checkpoints};

use crate::dim::{Dim, Dimension, VecD};
use crate::error::Result;
use crate::observe::{Observer, ReducedUnits, Snapshot, WindowSample};
use crate::run::{RunCounters, RunLength, RunPlan, RunReport, Stage, StopFlag};

/// What one call of [`Solver::step`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStats {
    /// Simulated time at the end of the step.
    pub time: f64,
    /// Candidate pairs tested (ESMC) or events processed (MD).
    pub candidates: u64,
    /// Collisions accepted.
    pub collisions: u64,
    /// Majorant raises: a post-collision speed exceeded its bound, which was then raised
    /// (see [`crate::run::RunCounters::majorant_raises`]).
    pub majorant_raises: u64,
}

/// Where a solver stands: its simulated time and the collisions it has accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Mark {
    /// Simulated time.
    pub time: f64,
    /// Accepted collisions since construction.
    pub collisions: u64,
}

/// The end of a stretch of a run: `fraction` of `length`, counted from `start`.
///
/// Kept in this form, not as an absolute time or count, so that each solver rounds it as
/// its own clock needs: ESMC compares collisions per particle as a real number, MD counts
/// whole collisions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Where the stage began.
    pub start: Mark,
    /// The stage's whole length.
    pub length: RunLength,
    /// The share of it to reach, in (0, 1].
    pub fraction: f64,
}

impl Target {
    /// The whole of `length` from `start`.
    pub fn after(start: Mark, length: RunLength) -> Self {
        Self {
            start,
            length,
            fraction: 1.0,
        }
    }

    /// The simulated time to reach, for a length in time.
    pub fn time(&self) -> Option<f64> {
        match self.length {
            RunLength::Time(t) => Some(self.start.time + t * self.fraction),
            RunLength::CollisionsPerParticle(_) => None,
        }
    }

    /// The collisions per particle to reach (2 × collisions / N), for a length in
    /// collisions.
    pub fn collisions_per_particle(&self, particles: usize) -> Option<f64> {
        match self.length {
            RunLength::CollisionsPerParticle(c) => {
                Some(2.0 * self.start.collisions as f64 / particles as f64 + c * self.fraction)
            }
            RunLength::Time(_) => None,
        }
    }

    /// The accepted collisions to reach, rounded to the nearest count, for a length in
    /// collisions.
    pub fn collision_count(&self, particles: usize) -> Option<u64> {
        match self.length {
            RunLength::CollisionsPerParticle(c) => Some(
                self.start.collisions + (self.fraction * c * particles as f64 / 2.0).round() as u64,
            ),
            RunLength::Time(_) => None,
        }
    }
}

/// A simulation of a granular mixture that [`run`] can drive: the contract of both routes.
///
/// The methods fall in three groups. What anyone reads: [`Solver::time`],
/// [`Solver::temperature`], [`Solver::snapshot`], [`Solver::counters`]. What a hand-written
/// loop calls: [`Solver::step`] and [`Solver::measure_window`]. What the driver needs of a
/// route: [`Solver::advance_to`], the window pair [`Solver::open_window`] /
/// [`Solver::close_window`], and a few questions and hooks with defaults. A user's own
/// solver implements the last group and gets [`Solver::run`] for free.
///
/// ```
/// use granular_rheology::prelude::*;
/// let mix = DiscreteMixture::<2>::binary()
///     .mass_ratio(4.0).restitution(0.9).packing_fraction(0.1).build()?;
/// let shear = UniformShear::new(1.0)?;
/// let mut routes: Vec<Box<dyn Solver<2>>> = vec![
///     Box::new(Esmc::builder(&mix).shear(shear)
///         .config(EsmcConfig { particles: 2000, ..EsmcConfig::default() }).build()?),
///     Box::new(Edmd::builder(&mix).shear(shear)
///         .config(EdmdConfig { particles: 500, temperature: 0.3, ..EdmdConfig::default() })
///         .build()?),
/// ];
/// let plan = RunPlan::steady_state().warm_up(50.0).measure(40.0).windows(8);
/// for solver in &mut routes {
///     let report = solver.run(&plan, &mut ())?;
///     // Both reach the steady state of Eq. (2): heating balances cooling.
///     let balance = report.rheology.energy_balance.unwrap();
///     assert!((balance.mean - 1.0).abs() < 0.1, "{balance:?}");
/// }
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub trait Solver<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Simulated time.
    fn time(&self) -> f64;
    /// Current mixture temperature T = Σ x_i T_i in the peculiar frame.
    fn temperature(&self) -> f64;
    /// The population at the current time.
    fn snapshot(&self) -> Snapshot<'_, D>;
    /// Number of simulated particles.
    fn particles(&self) -> usize;
    /// The imposed shear rate a now (0 in the cooling state; it floats in runs at constant
    /// temperature).
    fn shear_rate(&self) -> f64;
    /// The units of the reduced quantities, from the mixture.
    fn reduced_units(&self) -> ReducedUnits;
    /// Work counters since construction (the wall-clock fields are left at 0).
    fn counters(&self) -> RunCounters;
    /// True when every collision the solver can make conserves energy, as its collision
    /// rule says ([`crate::EnskogCollision::is_elastic`]): under shear such a state only
    /// heats.
    fn is_elastic(&self) -> bool;
    /// True when the temperature falls freely: no shear, no rescaling. The driver then scales
    /// the windows to one temperature ([`WindowSample::scaled_to_temperature`]).
    fn cools_freely(&self) -> bool;

    /// One step: an epoch of the majorant or a time step (ESMC), or a batch of events with
    /// one collision per particle on average (MD). Nothing is measured.
    fn step(&mut self) -> Result<StepStats>;

    /// Advances to `target`, reporting collisions to `observer` while a measurement window
    /// is open. Returns true when `stop` ended it early.
    fn advance_to(
        &mut self,
        target: &Target,
        stop: &StopFlag,
        observer: &mut dyn Observer<D>,
    ) -> Result<bool>;

    /// Opens a window of `stage`: from here the solver accumulates window sums (a solver
    /// may leave warm-up windows unmeasured).
    fn open_window(&mut self, stage: Stage);

    /// Closes the window opened last and returns its averages; `None` for a warm-up window
    /// the solver did not measure. A window of zero duration is returned as such and
    /// dropped by the driver.
    fn close_window(&mut self, stage: Stage) -> Result<Option<WindowSample<D>>>;

    /// One measurement window of `length` from now: open, advance, close.
    fn measure_window(
        &mut self,
        length: RunLength,
        observer: &mut dyn Observer<D>,
    ) -> Result<WindowSample<D>> {
        self.open_window(Stage::Measure);
        let start = self.mark();
        self.advance_to(&Target::after(start, length), &StopFlag::new(), observer)?;
        let window = self.close_window(Stage::Measure)?;
        Ok(window.expect("a measurement window is always measured"))
    }

    /// The current [`Mark`].
    fn mark(&self) -> Mark {
        Mark {
            time: self.time(),
            collisions: self.counters().collisions,
        }
    }

    /// Called once before the first window of a measurement (MD resets its homogeneity
    /// profiles there).
    fn begin_measurement(&mut self) {}

    /// Multiplies the temperature by `ratio` at once, by rescaling the peculiar velocities:
    /// the driver's jump towards the steady temperature in the first half of a sheared
    /// warm-up. Returns false when the solver does not jump (then the warm-up relaxes on
    /// its own).
    fn rescale_temperature(&mut self, _ratio: f64) -> bool {
        false
    }

    /// The relative heating rate (1/T) dT/dt of an elastic sheared state, for the
    /// [`crate::Error::NotSteady`] the driver returns instead of running it. The solver may
    /// measure it by advancing.
    fn elastic_heating_rate(&mut self) -> Result<f64>;

    /// Warm-up and measurement as `plan` says, reporting to `observer`: [`run`].
    fn run(&mut self, plan: &RunPlan, observer: &mut dyn Observer<D>) -> Result<RunReport<D>> {
        run(self, plan, observer)
    }
}

/// An Enskog Simulation Monte Carlo solver: what ESMC adds to [`Solver`].
pub trait EsmcSolver<const D: usize>: Solver<D>
where
    Dim<D>: Dimension,
{
    /// Advances the population by one time step (time-stepped scheme) or one epoch of the
    /// majorant (exact scheme), and brings every particle to the common time: the same as
    /// [`Solver::step`].
    fn advance(&mut self) -> Result<StepStats> {
        self.step()
    }
    /// The Maxwellian collision frequency per particle at temperature `t`.
    fn collision_frequency(&self, t: f64) -> f64;
}

/// Kinds of events an event-driven solver executes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A binary collision between particles k and l.
    Collision {
        /// First particle.
        k: usize,
        /// Second particle.
        l: usize,
    },
    /// Particle k crossed a cell boundary.
    CellCrossing {
        /// The particle.
        k: usize,
    },
    /// Particle k crossed the Lees–Edwards boundary.
    BoundaryCrossing {
        /// The particle.
        k: usize,
    },
    /// A scheduled measurement.
    Sample,
    /// Any other bookkeeping event (queue rebuilds, neighbour-list refreshes).
    Bookkeeping,
}

/// One executed event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventRecord<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Time of the event.
    pub time: f64,
    /// What happened.
    pub kind: EventKind,
    /// For collisions, the unit vector from k to l at contact; zero otherwise.
    pub normal: VecD<D>,
}

/// An event-driven molecular dynamics solver: what MD adds to [`Solver`].
pub trait EventDrivenSolver<const D: usize>: Solver<D>
where
    Dim<D>: Dimension,
{
    /// Executes exactly one event.
    fn next_event(&mut self) -> Result<EventRecord<D>>;
    /// Checks for overlaps beyond rounding and non-finite values.
    fn check_state(&self) -> Result<()>;
}
