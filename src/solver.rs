//! The two simulation routes as traits, so drivers can be written once for either.
//!
//! [`EsmcSolver`] solves the Enskog equation (3)-(4) by Enskog Simulation Monte Carlo in the
//! homogeneous Lagrangian frame; [`EventDrivenSolver`] integrates the exact N-particle
//! dynamics of inelastic hard disks or spheres under Lees–Edwards boundaries. Both measure
//! the observables of [`crate::observe`] and return a [`RunReport`] from the same
//! [`RunPlan`].

use crate::dim::{Dim, Dimension, VecD};
use crate::error::Result;
use crate::observe::{Observer, Snapshot};
use crate::run::{RunPlan, RunReport};

/// What one call of [`EsmcSolver::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStats {
    /// Simulated time at the end of the step.
    pub time: f64,
    /// Candidate pairs tested.
    pub candidates: u64,
    /// Collisions accepted.
    pub collisions: u64,
    /// Majorant raises: a post-collision speed exceeded its bound, which was then raised
    /// (see [`crate::run::RunCounters::majorant_raises`]).
    pub majorant_raises: u64,
}

/// An Enskog Simulation Monte Carlo solver.
pub trait EsmcSolver<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Advances the population by one time step (time-stepped scheme) or one epoch of the
    /// majorant (exact scheme), and brings every particle to the common time.
    fn advance(&mut self) -> Result<StepStats>;
    /// Simulated time.
    fn time(&self) -> f64;
    /// Current mixture temperature T = Σ x_i T_i.
    fn temperature(&self) -> f64;
    /// The population at the current time.
    fn snapshot(&self) -> Snapshot<'_, D>;
    /// Warm-up and measurement as `plan` says, reporting to `observer`.
    fn run<O: Observer<D>>(&mut self, plan: &RunPlan, observer: &mut O) -> Result<RunReport<D>>;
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

/// An event-driven molecular dynamics solver.
pub trait EventDrivenSolver<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Executes exactly one event.
    fn next_event(&mut self) -> Result<EventRecord<D>>;
    /// Simulated time.
    fn time(&self) -> f64;
    /// Current mixture temperature in the peculiar frame.
    fn temperature(&self) -> f64;
    /// Positions and peculiar velocities at the current time.
    fn snapshot(&self) -> Snapshot<'_, D>;
    /// Checks for overlaps beyond rounding and non-finite values.
    fn check_state(&self) -> Result<()>;
    /// Warm-up and measurement as `plan` says, reporting to `observer`.
    fn run<O: Observer<D>>(&mut self, plan: &RunPlan, observer: &mut O) -> Result<RunReport<D>>;
}
