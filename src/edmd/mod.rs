//! Event-driven molecular dynamics of smooth inelastic hard disks and spheres under
//! Lees–Edwards boundaries.
//!
//! The dynamics is exact: particles fly on straight lines between binary collisions, which
//! apply the rule of [`EnskogCollision`] (for [`SmoothInelastic`], the inverse of the paper's
//! Eq. (5) with restitution α_ij) at the instant of contact. Uniform shear flow, Eq. (1), is
//! imposed by sliding-brick boundaries: the image box above moves at +aL_y along x, so a
//! particle leaving through the top re-enters at the bottom shifted by −δ(t) in x with its
//! x-velocity lowered by aL_y, which keeps the peculiar velocity V = v − a (y − L_y/2) x̂
//! continuous. [`HomogeneousCooling`](crate::HomogeneousCooling) is the ordinary periodic box
//! at no extra cost.
//!
//! The algorithm follows the notes, Part B: delayed states (each particle stores its position,
//! lab velocity and the time they refer to, and only particles taking part in an event are
//! updated), cell lists whose top and bottom rows see the shifted rows of images (B.5,
//! four-column windows with global shift events) or, under shear by default, rows of cells
//! that slide with the flow so that it does not carry particles across cells (see
//! [`EdmdConfig::sliding_cells`]), cancellation-free collision prediction
//! with the overlap-and-approach rule of Bannerman et al. (B.2), and an event queue with
//! per-particle collision counters behind [`EventQueue`] (B.6). The TC model of Luding &
//! McNamara (restitution 1 when a partner collided less than t_c ago) guards against
//! inelastic collapse, and a watchdog reports [`Error::InelasticCollapse`] when the clock
//! stalls.
//!
//! Measurements follow Eqs. (6)-(10): the kinetic tensor integrated exactly in the peculiar
//! frame, the collisional tensor from the impulses at contact, partial temperatures, the
//! cooling power, collision frequencies and speed moments, see [`WindowSample`].
//!
//! A solver starts from a random insertion or a melted lattice, or from positions and
//! peculiar velocities of the user's own ([`EdmdBuilder::initial_state`], checked for
//! overlaps), and gives them back with [`Edmd::positions`] and [`Edmd::peculiar_velocities`].
//! With the `serde` feature an [`Edmd`] is a checkpoint of itself: particles, cells,
//! Lees–Edwards data and the event queue with every pending event serialise, and a restored
//! solver executes the same events as the original (`docs/checkpoints.md`).
//!
//! ```
//! use granular_rheology::prelude::*;
//! use granular_rheology::edmd::{Edmd, EdmdConfig};
//!
//! let mix = DiscreteMixture::<2>::binary()
//!     .mass_ratio(4.0)
//!     .restitution(0.9)
//!     .packing_fraction(0.2)
//!     .build()?;
//! let config = EdmdConfig { particles: 200, ..EdmdConfig::default() };
//! let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0)?, config)?;
//! let plan = RunPlan::steady_state().warm_up(20.0).measure(20.0).windows(4);
//! let report = md.run(&plan, &mut ())?;
//! assert!(report.rheology.reduced_viscosity.unwrap().mean > 0.0);
//! md.check_state()?;
//! # Ok::<(), granular_rheology::Error>(())
//! ```

// Loops over `0..D` index vectors, arrays and tensors together.
#![allow(clippy::needless_range_loop)]

mod build;
mod builder;
mod cells;
mod config;
mod diagnostics;
mod events;
mod init;
mod lees_edwards;
mod measure;
mod nlist;
mod predict;
mod queue;
mod replicas;
mod run;
mod storage;

pub use builder::{ConfiguredQueue, EdmdBuilder, GivenQueue, QueueSource};
pub use config::{EdmdConfig, EventCounts};
pub use measure::Homogeneity;
pub use queue::{Event, EventQueue, HeapQueue, QueueKind, QueueSelect, SingleEventQueue};

use std::sync::OnceLock;

use cells::Grid;
use lees_edwards::LeesEdwards;
use measure::{ProfileAccumulator, WindowAccumulator};
use nlist::NeighbourLists;
use run::SnapshotData;
use storage::State;

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::mixture::PairTable;
use crate::observe::ReducedUnits;
use crate::shear::{ShearState, UniformShear};

#[cfg(doc)]
use crate::{error::Error, observe::WindowSample};

/// Event-driven MD of a granular mixture under a [`ShearState`] `S`, with collision rule `K`
/// and event queue `Q`.
///
/// `Clone` and `Sync` (for rules and queues that are): a clone is an independent copy of the
/// whole state, events and queue included, that continues exactly as the original would, so
/// a steady state can be forked into several runs. With the `serde` feature it is
/// `Serialize` and `Deserialize` (for rules, states and queues that are): a checkpoint of
/// itself, from which a restored solver continues exactly (`docs/checkpoints.md`).
#[derive(Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Edmd<const D: usize, K = SmoothInelastic, S = UniformShear, Q = QueueSelect>
where
    Dim<D>: Dimension,
{
    rule: K,
    shear: S,
    queue: Q,
    pairs: PairTable,
    units: ReducedUnits,
    config: EdmdConfig,
    length: VecD<D>,
    inv_length: VecD<D>,
    volume: f64,
    grid: Grid<D>,
    /// Width of the ordinary cells (the largest contact distance times the size factor).
    cell_width: f64,
    /// Neighbour lists for pair prediction (unsheared boxes); `None` when cells are used.
    lists: Option<NeighbourLists<D>>,
    /// Sliding rows: offset of row j at `le.t_ref` (mod L_x) and its velocity along x.
    row_base: Vec<f64>,
    row_velocity: Vec<f64>,
    state: Vec<State<D>>,
    stamps: Vec<u64>,
    /// Time of each particle's last collision, for the TC model (empty without it).
    last_collision: Vec<f64>,
    /// Spins by storage slot, for a rule with [`crate::EnskogCollision::SPIN`] only (empty
    /// otherwise); free flight does not change them.
    spins: Vec<crate::collision::Spin>,
    offsets: Vec<usize>,
    masses: Vec<f64>,
    sigma2: Vec<f64>,
    le: LeesEdwards,
    time: f64,
    counts: EventCounts,
    pair_counts: Vec<u64>,
    watch_events: u64,
    watch_time: f64,
    time_scale: f64,
    /// Collisions are made by the rule's elastic counterpart (melting a lattice start).
    force_elastic: bool,
    /// The rule conserves energy for every pair ([`crate::EnskogCollision::is_elastic`]).
    elastic: bool,
    measuring: bool,
    window: WindowAccumulator<D>,
    profiles: ProfileAccumulator,
    /// Positions and peculiar velocities in particle order, built when first asked for
    /// after an event; not part of a checkpoint.
    #[cfg_attr(feature = "serde", serde(skip))]
    snapshot: OnceLock<SnapshotData<D>>,
    compact_limit: usize,
    /// The particle (as numbered outside) held in each storage slot. Every internal index is
    /// a slot; the storage is renumbered by position from time to time for cache locality,
    /// within each species' range, so that `offsets` holds for slots and ids alike.
    id_of: Vec<u32>,
    /// Collisions per particle between renumberings, `None` when never.
    reorder_interval: Option<f64>,
    /// The collision count at which the next renumbering is due.
    next_reorder: u64,
}

impl<const D: usize, K, S, Q> core::fmt::Debug for Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: core::fmt::Debug,
    S: core::fmt::Debug,
{
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Edmd")
            .field("dimension", &D)
            .field("particles", &self.state.len())
            .field("rule", &self.rule)
            .field("shear", &self.shear)
            .field("time", &self.time)
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// Number of particles N.
    pub fn particles(&self) -> usize {
        self.state.len()
    }
    /// Particles per species, N_i.
    pub fn species_counts(&self) -> Vec<usize> {
        self.offsets.windows(2).map(|w| w[1] - w[0]).collect()
    }
    /// Box lengths L_x, L_y (, L_z).
    pub fn box_lengths(&self) -> VecD<D> {
        self.length
    }
    /// Box volume (area in 2D).
    pub fn volume(&self) -> f64 {
        self.volume
    }
    /// Number density N/V.
    pub fn number_density(&self) -> f64 {
        self.state.len() as f64 / self.volume
    }
    /// The imposed shear rate a.
    pub fn shear_rate(&self) -> f64 {
        self.shear.shear_rate()
    }
    /// The configuration in use.
    pub fn config(&self) -> &EdmdConfig {
        &self.config
    }
    /// The Lees–Edwards offset δ(t) ∈ [0, L_x) of the image box above, at the current time.
    pub fn lees_edwards_offset(&self) -> f64 {
        let d = self.offset_at(self.time).rem_euclid(self.length[0]);
        if d >= self.length[0] { 0.0 } else { d }
    }
    /// Event counts by kind since construction (after melting).
    pub fn event_counts(&self) -> EventCounts {
        self.counts
    }
    /// Collisions between species i and j since construction, row-major s × s and symmetric.
    pub fn collision_counts(&self) -> &[u64] {
        &self.pair_counts
    }
    /// Cells per axis of the cell lists (of the list centres with neighbour lists).
    pub fn cells(&self) -> [usize; D] {
        self.grid.n
    }
    /// True when the rows of cells slide with the flow ([`EdmdConfig::sliding_cells`] under
    /// shear with at least 7 cells along x).
    pub fn sliding_cells(&self) -> bool {
        self.grid.sliding
    }
    /// Events stored in the queue, stale ones included.
    pub fn queued_events(&self) -> usize {
        self.queue.len()
    }

    /// Lab-frame total momentum Σ m v.
    pub fn momentum(&self) -> VecD<D> {
        let mut p = VecD::<D>::ZERO;
        for (k, s) in self.state.iter().enumerate() {
            p += s.v * self.mass_of(k);
        }
        p
    }
    /// Total peculiar momentum Σ m V at the current time.
    pub fn peculiar_momentum(&self) -> VecD<D> {
        let mut p = VecD::<D>::ZERO;
        for k in 0..self.state.len() {
            p += self.peculiar_now(k) * self.mass_of(k);
        }
        p
    }
    /// Peculiar kinetic energy Σ m V²/2 at the current time.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.state.len())
            .map(|k| 0.5 * self.mass_of(k) * self.peculiar_now(k).length_squared())
            .sum()
    }
    /// Partial temperatures T_i = m_i⟨V²⟩_i/d at the current time.
    pub fn partial_temperatures(&self) -> Vec<f64> {
        (0..self.pairs.species())
            .map(|i| {
                let (a, b) = (self.offsets[i], self.offsets[i + 1]);
                if b == a {
                    return 0.0;
                }
                let e: f64 = (a..b)
                    .map(|k| self.peculiar_now(k).length_squared())
                    .sum::<f64>();
                self.masses[i] * e / (D as f64 * (b - a) as f64)
            })
            .collect()
    }
}
