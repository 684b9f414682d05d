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

mod cells;
mod init;
mod measure;
mod nlist;
mod queue;

pub use measure::Homogeneity;
pub use queue::{Event, EventQueue, HeapQueue, QueueKind, QueueSelect, SingleEventQueue};

use std::cell::OnceCell;
use std::time::Instant;

use rand::SeedableRng;
use rand_pcg::Pcg64;

use cells::{Grid, NIL, Slide, Visit, fold};
use measure::{ProfileAccumulator, WindowAccumulator};
use nlist::NeighbourLists;

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
use crate::error::{Error, Result, check};
use crate::mixture::{Mixture, PairTable};
use crate::observe::{
    CollisionRecord, Observer, PressureTensor, ReducedUnits, Rheology, Snapshot, WindowSample,
};
use crate::prefetch;
use crate::run::{Progress, RunCounters, RunLength, RunPlan, RunReport, Stage, StopFlag};
use crate::shear::{ShearState, UniformShear};
use crate::solver::{EventDrivenSolver, EventKind, EventRecord};

/// Default neighbour-list skin, in units of the largest contact distance.
const DEFAULT_SKIN: f64 = 0.6;

/// Packing fractions from which neighbour lists are the default without shear (2D, 3D):
/// below, list renewals cost more than the cell scans they save (measured at N ≈ 10⁴).
const LIST_PACKING: [f64; 2] = [0.7, 0.45];

/// Particles from which the storage is renumbered by position by default, and the
/// collisions per particle between renumberings: below, the particle data fit in the cache.
const REORDER_PARTICLES: usize = 30_000;
const REORDER_INTERVAL: f64 = 50.0;

/// Largest twice-expected list length for which lists are used: a list holds at most
/// `u16::MAX` partners.
const MAX_LIST_CAPACITY: usize = 16_384;

/// Face code of a neighbour-list expiry event (an axis beyond any dimension).
const EXPIRY_FACE: u32 = 2 * 8;

/// Time until an approaching pair at separation `dr` with relative velocity `dv` reaches the
/// squared contact distance `sigma_sq`: whether it can do so within `window` (approaching,
/// on course to touch, and not excluded by the bound t ≥ c/(−2b); the caller still compares
/// the time with its horizon), the time (of no meaning when not), and whether the pair
/// already overlaps while approaching (time 0, resolved at once instead of being pushed
/// apart).
#[inline(always)]
fn contact_time<V: Vector>(dr: V, dv: V, sigma_sq: f64, window: f64) -> (bool, f64, bool) {
    let b = dr.dot(dv);
    let c = dr.length_squared() - sigma_sq;
    let disc = b * b - dv.length_squared() * c;
    // Approaching, on course to touch, and (the root being at least c/(−2b)) able to beat
    // the window. Overlapping approaching pairs pass all three (disc ≥ b², c ≤ 0 < −2b·w).
    // The tests are combined without short-circuits: each alone is close to a coin flip,
    // and one rarely taken branch costs less than three mispredicted ones.
    let hit = (b < 0.0) & (disc >= 0.0) & (c < -2.0 * b * window);
    // Computed whether or not it is needed: cheaper than a branch that is a coin flip.
    let t = c.max(0.0) / (disc.max(0.0).sqrt() - b);
    (hit, t, (c <= 0.0) & hit)
}

/// Largest tolerated steady-state energy imbalance |heating/cooling − 1| of a sheared
/// measurement, beyond three standard errors, before [`Error::NotSteady`].
const STEADY_TOLERANCE: f64 = 0.05;

/// Settings of [`Edmd`]. Every field has a documented default.
///
/// [`crate::Preset`] picks three measured points (`Preset::md` returns the configuration with
/// its [`crate::RunPlan`]). At the paper's 2D state (φ = 0.2, α = 0.9, m1/m2 = 4, sheared,
/// `cargo run --release --example tradeoff`), errors relative to the 1/N extrapolation of
/// MD itself (the finite size included; the Enskog–MD difference of 8–9 % is not an error
/// of MD):
///
/// | preset | N | warm-up + measured collisions per particle | CPU s | error μ | error T1/T2 |
/// |---|---|---|---|---|---|
/// | `Quick` | 500 | 100 + 200 | 0.15 | 3.5 % | 3.4 % |
/// | `Standard` | 2000 | 100 + 500 | 0.83 | 1.3 % | 1.3 % |
/// | `Publication` | 8000 | 200 + 2000 | 17 | 0.26 % | 0.21 % |
///
/// (CPU-seconds on the 2-core AMD EPYC named on that page.)
///
/// Boxes of several thousand disks start to lose homogeneity at this state (clustering index
/// above 1 at N = 8000): read [`Edmd::homogeneity`] of every run.
#[derive(Debug, Clone, PartialEq)]
pub struct EdmdConfig {
    /// Number of particles N (default 1000); N_i follow the mole fractions.
    pub particles: usize,
    /// Seed of the initial state (default 2006). The dynamics itself is deterministic.
    pub seed: u64,
    /// Event queue (default [`QueueKind::SingleEvent`]).
    pub queue: QueueKind,
    /// TC model: collisions of a particle that collided less than t_c ago are elastic.
    /// `None` (default) disables it; choose t_c ≪ the mean free time, e.g. 1e-4 of it, and
    /// check the fraction of collisions it made elastic ([`EventCounts::guarded_fraction`]):
    /// in a strongly dissipative 3D state with a heavy species
    /// (docs/validation.md, "The collapse guard") 0.2–0.5 % left the result unchanged, while
    /// 1 % lowered T1/T2 by about 1.5 % and 6 % by 9 %.
    pub collapse_guard: Option<f64>,
    /// Cell width over the largest contact distance, ≥ 1 (default 1).
    pub cell_size_factor: f64,
    /// Number of bins across y of the homogeneity profiles (default 16).
    pub profile_bins: usize,
    /// Initial temperature (default 1).
    pub temperature: f64,
    /// Elastic collisions per particle that melt a lattice start (default 20); random
    /// insertion starts are not melted.
    pub melt_collisions: f64,
    /// Under shear, let the rows of cells slide with the flow (default true), so that the
    /// flow does not carry particles across cells. Needs at least 7 cells along x; with fewer
    /// the solver falls back to a fixed grid.
    pub sliding_cells: bool,
}

impl Default for EdmdConfig {
    fn default() -> Self {
        Self {
            particles: 1000,
            seed: 2006,
            queue: QueueKind::SingleEvent,
            collapse_guard: None,
            cell_size_factor: 1.0,
            profile_bins: 16,
            temperature: 1.0,
            melt_collisions: 20.0,
            sliding_cells: true,
        }
    }
}

impl EdmdConfig {
    /// Sets [`EdmdConfig::temperature`] to the Navier–Stokes estimate of the steady
    /// temperature of uniform shear flow at `shear_rate`, T = θ m_1 σ_1² a² with θ from
    /// [`crate::theory::navier_stokes_usf`], so the warm-up starts near the steady state.
    /// From T = 1 weak dissipation (α near 1) heats for hundreds of collisions per particle
    /// before it is steady. Leaves the temperature as it was when the theory has no
    /// solution for the mixture (an error is returned only for a bad shear rate).
    pub fn with_steady_temperature<const D: usize, M: Mixture<D> + ?Sized>(
        mut self,
        mixture: &M,
        shear_rate: f64,
    ) -> Result<Self>
    where
        Dim<D>: Dimension,
    {
        check(
            "shear_rate",
            shear_rate,
            shear_rate.is_finite() && shear_rate != 0.0,
            "a finite, nonzero shear rate",
        )?;
        let theta = crate::theory::navier_stokes_usf::<D>(mixture)
            .ok()
            .and_then(|ns| ns.rheology().reduced_temperature)
            .map(|t| t.mean)
            .filter(|t| t.is_finite() && *t > 0.0);
        if let Some(theta) = theta {
            let sigma = mixture.diameter(0);
            self.temperature = theta * mixture.mass(0) * (sigma * shear_rate).powi(2);
        }
        Ok(self)
    }

    fn validate(&self) -> Result<()> {
        if self.particles < 2 || self.particles >= (u32::MAX / 2) as usize {
            return Err(Error::OutOfRange {
                name: "particles",
                value: self.particles as f64,
                expected: "2 <= particles < 2^31",
            });
        }
        check(
            "cell_size_factor",
            self.cell_size_factor,
            self.cell_size_factor >= 1.0,
            "a cell size factor >= 1",
        )?;
        if let Some(tc) = self.collapse_guard {
            check("collapse_guard", tc, tc > 0.0, "a contact duration t_c > 0")?;
        }
        if self.profile_bins == 0 {
            return Err(Error::OutOfRange {
                name: "profile_bins",
                value: 0.0,
                expected: "at least 1 bin",
            });
        }
        check(
            "temperature",
            self.temperature,
            self.temperature > 0.0,
            "a temperature > 0",
        )?;
        check(
            "melt_collisions",
            self.melt_collisions,
            self.melt_collisions >= 0.0,
            "collisions per particle >= 0",
        )?;
        Ok(())
    }
}

/// Counts of executed events by kind, since construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EventCounts {
    /// Events taken from the queue, stale ones included.
    pub processed: u64,
    /// Accepted collisions.
    pub collisions: u64,
    /// Collisions made elastic by the TC model.
    pub guarded: u64,
    /// Ordinary cell crossings (periodic wraps included).
    pub cell_crossings: u64,
    /// Crossings of the sheared boundary (Lees–Edwards wraps).
    pub boundary_crossings: u64,
    /// Shifts of the Lees–Edwards neighbour window.
    pub shifts: u64,
    /// Stale events discarded or re-predicted.
    pub stale: u64,
    /// Predicted contacts that were no longer approaching when executed (round-off).
    pub null_collisions: u64,
    /// Pairs found overlapping and approaching at prediction (collided at once).
    pub overlaps_resolved: u64,
    /// Neighbour-list renewals (expiry events).
    pub list_renewals: u64,
}

impl EventCounts {
    /// The share of the collisions that the collapse guard made elastic (0 without
    /// collisions): above about 1 % it starts to bias the result
    /// ([`EdmdConfig::collapse_guard`]).
    pub fn guarded_fraction(&self) -> f64 {
        self.guarded as f64 / self.collisions.max(1) as f64
    }
}

/// Position, lab velocity and the time they refer to (the delayed state), with the species,
/// so that a pair test reads one cache line per partner.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct State<const D: usize>
where
    Dim<D>: Dimension,
{
    r: VecD<D>,
    v: VecD<D>,
    t: f64,
    species: u32,
}

/// One particle's collision prediction against candidate partners: the state every pair
/// test needs, and the earliest collision found so far.
struct PairScan<'a, const D: usize, Q>
where
    Dim<D>: Dimension,
{
    state: &'a [State<D>],
    /// Squared contact distances of k's species with each species.
    sigma2: &'a [f64],
    stamps: &'a [u64],
    queue: &'a mut Q,
    k: usize,
    /// k's position and velocity at `now`.
    rk: VecD<D>,
    vk: VecD<D>,
    now: f64,
    stamp: u64,
    keep_all: bool,
    /// Collisions at or after this time are of no use.
    horizon: f64,
    best: Event,
    overlaps: u64,
}

impl<const D: usize, Q: EventQueue> PairScan<'_, D, Q>
where
    Dim<D>: Dimension,
{
    /// Separation r_k − r_l at `now`, with l's image displaced by `shift`.
    #[inline(always)]
    fn separation(&self, l: usize, shift: VecD<D>) -> VecD<D> {
        let sl = &self.state[l];
        self.rk - (sl.r + sl.v * (self.now - sl.t) + shift)
    }

    /// Tests the pair (k, l) at separation `dr`, l's image moving at `vshift` along x
    /// relative to l: keeps or pushes its collision when it comes before the horizon.
    #[inline(always)]
    fn test(&mut self, l: usize, dr: VecD<D>, vshift: f64) {
        let sl = &self.state[l];
        let mut dv = self.vk - sl.v;
        dv[0] -= vshift;
        let sigma_sq = self.sigma2[sl.species as usize];
        let (hit, dt, overlapping) = contact_time(dr, dv, sigma_sq, self.horizon - self.now);
        self.overlaps += u64::from(overlapping);
        let t = self.now + dt;
        if hit & (t < self.horizon) {
            let e = Event::collision(t, self.k, l, self.stamp, self.stamps[l]);
            if self.keep_all {
                self.queue.push_collision(e);
            } else {
                self.best = e;
                self.horizon = t;
            }
        }
    }
}

/// Lees–Edwards bookkeeping: δ(t) = base + aL_y (t − t_ref) inside the current window.
#[derive(Debug, Clone, Copy)]
struct LeesEdwards {
    /// Velocity aL_y of the image box above.
    velocity: f64,
    /// δ at `t_ref`.
    base: f64,
    t_ref: f64,
    /// Window index q.
    q: i64,
    /// Time between window shifts: ℓ_x/(|a| L_y) with a fixed grid, ℓ_x/(|a| ℓ_y) with
    /// sliding rows; infinite without shear.
    interval: f64,
    /// Sliding rows: Δ(t_ref)/ℓ_x mod 2n_x, where Δ(t) = a ℓ_y t is the offset between
    /// adjacent rows.
    col: i64,
    shifts: u64,
    next: f64,
}

struct SnapshotData<const D: usize>
where
    Dim<D>: Dimension,
{
    positions: Vec<VecD<D>>,
    velocities: Vec<VecD<D>>,
}

/// When a run stage ends.
#[derive(Debug, Clone, Copy)]
enum Target {
    Collisions(u64),
    Time(f64),
}

/// Event-driven MD of a granular mixture under a [`ShearState`] `S`, with collision rule `K`
/// and event queue `Q`.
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
    force_elastic: bool,
    measuring: bool,
    window: WindowAccumulator<D>,
    profiles: ProfileAccumulator,
    snapshot: OnceCell<SnapshotData<D>>,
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

impl<const D: usize, S> Edmd<D, SmoothInelastic, S, QueueSelect>
where
    Dim<D>: Dimension,
    S: ShearState<D>,
{
    /// Builds the initial state of `config.particles` particles of `mixture` at its packing
    /// fraction, in the imposed state `shear`, with the smooth inelastic rule and the queue
    /// `config.queue`.
    ///
    /// Errors: [`Error::OutOfRange`] for a bad config or an infinite mass,
    /// [`Error::InfeasiblePacking`] when the box is too small for the cell lists or no
    /// non-overlapping configuration is found, [`Error::NotModelled`] for a mixture in the
    /// Boltzmann limit.
    pub fn new<M: Mixture<D> + ?Sized>(mixture: &M, shear: S, config: EdmdConfig) -> Result<Self> {
        Self::with_rule(mixture, shear, config, SmoothInelastic)
    }
}

impl<const D: usize, K, S> Edmd<D, K, S, QueueSelect>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
{
    /// As [`Edmd::new`] with another collision rule.
    pub fn with_rule<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        config: EdmdConfig,
        rule: K,
    ) -> Result<Self> {
        let queue = QueueSelect::new(config.queue);
        Self::with_queue(mixture, shear, config, rule, queue)
    }
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// As [`Edmd::with_rule`] with a queue of any [`EventQueue`] type (`config.queue` is then
    /// ignored).
    pub fn with_queue<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        config: EdmdConfig,
        rule: K,
        queue: Q,
    ) -> Result<Self> {
        config.validate()?;
        if mixture.is_dilute() {
            return Err(Error::NotModelled {
                solver: "event-driven MD",
                what: "the Boltzmann limit (chi_ij = 1, no collisional transfer)",
                fix: "use ESMC or the theory module for it, or MD at a low packing fraction",
            });
        }
        let pairs = mixture.pair_table()?;
        let s = pairs.species();
        for &m in pairs.masses() {
            check(
                "mass",
                m,
                m > 0.0,
                "a finite mass (event-driven MD has no walls)",
            )?;
        }
        let n = config.particles;
        let phi = mixture.packing_fraction();
        // An absent species has no temperature: its T_i/T would be reported as 0.
        crate::mixture::require_every_species(pairs.mole_fractions())?;
        let counts = init::composition(pairs.mole_fractions(), n);
        if counts.contains(&0) {
            return Err(Error::OutOfRange {
                name: "particles",
                value: n as f64,
                expected: "enough particles that every species has at least 1 (N >= 1/x_min)",
            });
        }
        let mut offsets = vec![0usize; s + 1];
        for i in 0..s {
            offsets[i + 1] = offsets[i] + counts[i];
        }
        let species: Vec<u32> = (0..s)
            .flat_map(|i| core::iter::repeat_n(i as u32, counts[i]))
            .collect();
        let diam = pairs.diameters().to_vec();
        let solid: f64 = (0..s)
            .map(|i| counts[i] as f64 * Dim::<D>::VOLUME_FACTOR * diam[i].powi(D as i32))
            .sum();
        let volume = solid / phi;
        let side = volume.powf(1.0 / D as f64);
        let length = VecD::<D>::from_fn(|_| side);
        let mut sigma2 = vec![0.0; s * s];
        let mut sigma_max: f64 = 0.0;
        for i in 0..s {
            for j in 0..s {
                let sig = pairs.pair(i, j).sigma;
                sigma2[i * s + j] = sig * sig;
                if counts[i] > 0 && counts[j] > 0 {
                    sigma_max = sigma_max.max(sig);
                }
            }
        }
        let infeasible = |reason| Error::InfeasiblePacking {
            particles: n,
            packing_fraction: phi,
            reason,
        };
        let mut min_cells = [3usize; D];
        if S::SHEARED {
            min_cells[0] = 4;
        }
        let width = sigma_max * config.cell_size_factor * (1.0 + 1e-9);
        let mut grid = Grid::<D>::new(length, width, n, min_cells).ok_or_else(|| {
            infeasible("the box holds fewer than 3 (4 along x under shear) cells per axis: use more particles or a smaller cell size factor")
        })?;
        grid.sliding = S::SHEARED && config.sliding_cells && grid.n[0] >= 7;
        let rate = shear.shear_rate();
        let le_velocity = rate * length[1];
        let interval = if S::SHEARED && rate != 0.0 {
            if grid.sliding {
                grid.width[0] / (rate * grid.width[1]).abs()
            } else {
                grid.width[0] / le_velocity.abs()
            }
        } else {
            f64::INFINITY
        };
        // δ starts at 0; for a < 0 it decreases from L_x, in window n_x − 1.
        let (base, q) = if S::SHEARED && rate < 0.0 {
            if grid.sliding {
                (0.0, grid.n[0] as i64 - 1)
            } else {
                (length[0], grid.n[0] as i64 - 1)
            }
        } else {
            (0.0, 0)
        };
        let ny = grid.n[1];
        let row_velocity: Vec<f64> = if grid.sliding {
            (0..ny)
                .map(|j| (2 * j as i64 - ny as i64 + 1) as f64 * 0.5 * rate * grid.width[1])
                .collect()
        } else {
            Vec::new()
        };
        let row_base = vec![0.0; row_velocity.len()];
        let le = LeesEdwards {
            velocity: le_velocity,
            base,
            t_ref: 0.0,
            q,
            interval,
            col: 0,
            shifts: 0,
            next: interval,
        };

        // Positions.
        let mut rng = Pcg64::seed_from_u64(config.seed);
        let particle_diam: Vec<f64> = species.iter().map(|&i| diam[i as usize]).collect();
        let rsa_limit = if D == 2 { 0.5 } else { 0.36 };
        let mut positions = None;
        let mut lattice_start = false;
        if phi <= rsa_limit {
            // Insert the largest particles first.
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| particle_diam[b].total_cmp(&particle_diam[a]));
            let sorted: Vec<f64> = order.iter().map(|&k| particle_diam[k]).collect();
            if let Some(p) =
                init::random_insertion::<D, _>(length, &sorted, sigma_max, 5000, &mut rng)
            {
                let mut placed = vec![VecD::<D>::ZERO; n];
                for (slot, &k) in order.iter().enumerate() {
                    placed[k] = p[slot];
                }
                positions = Some(placed);
            }
        }
        let positions = match positions {
            Some(p) => p,
            None => {
                lattice_start = true;
                let (mut sites, gap) = init::lattice::<D>(length, n);
                if gap < sigma_max * (1.0 + 1e-9) {
                    return Err(infeasible(
                        "no lattice with the required spacing fits in the box: lower the packing fraction or use more particles",
                    ));
                }
                init::shuffle(&mut sites, &mut rng);
                sites.truncate(n);
                sites
            }
        };
        let masses = pairs.masses().to_vec();
        let particle_mass: Vec<f64> = species.iter().map(|&i| masses[i as usize]).collect();
        let peculiar = init::maxwellian::<D, _>(&particle_mass, config.temperature, &mut rng);
        let centre = 0.5 * length[1];
        let state: Vec<State<D>> = positions
            .iter()
            .zip(&peculiar)
            .zip(&species)
            .map(|((&r, &v), &species)| State {
                r,
                v: v + shear.flow_velocity(r - VecD::<D>::UNIT_Y * centre),
                t: 0.0,
                species,
            })
            .collect();

        let lambda = mixture.mean_free_path().min(mixture.diameter(0));
        let time_scale = lambda / (config.temperature / masses[0]).sqrt();
        let mut md = Self {
            rule,
            shear,
            queue,
            units: ReducedUnits::of(mixture),
            pairs,
            length,
            inv_length: VecD::<D>::from_fn(|k| 1.0 / length[k]),
            volume,
            grid,
            cell_width: width,
            lists: None,
            row_base,
            row_velocity,
            state,
            stamps: vec![0; n],
            last_collision: if config.collapse_guard.is_some() {
                vec![f64::NEG_INFINITY; n]
            } else {
                Vec::new()
            },
            offsets,
            masses,
            sigma2,
            le,
            time: 0.0,
            counts: EventCounts::default(),
            pair_counts: vec![0; s * s],
            watch_events: 0,
            watch_time: 0.0,
            time_scale,
            force_elastic: false,
            measuring: false,
            window: WindowAccumulator::new(s),
            profiles: ProfileAccumulator::new(config.profile_bins),
            snapshot: OnceCell::new(),
            compact_limit: 8 * n + 1024,
            id_of: (0..n as u32).collect(),
            reorder_interval: None,
            next_reorder: u64::MAX,
            config,
        };
        for k in 0..n {
            let mut c = md.grid.locate(md.state[k].r);
            if md.grid.sliding {
                c[0] = md.column_in_row(md.state[k].r[0], c[1], md.time);
            }
            let idx = md.grid.index(c);
            md.grid.insert(k, idx);
        }
        md.rebuild_queue();
        if lattice_start && md.config.melt_collisions > 0.0 {
            md.force_elastic = true;
            let target = md.counts.collisions + (md.config.melt_collisions * n as f64 / 2.0) as u64;
            md.advance_until(Target::Collisions(target), None, &mut ())?;
            md.force_elastic = false;
            md.sync_all();
            // Fresh Maxwellian velocities on the melted structure.
            let peculiar =
                init::maxwellian::<D, _>(&particle_mass, md.config.temperature, &mut rng);
            for k in 0..n {
                let r = md.state[k].r;
                md.state[k].v = peculiar[k] + md.flow(r);
                md.stamps[k] += 1;
            }
            md.counts = EventCounts::default();
            md.pair_counts.iter_mut().for_each(|c| *c = 0);
            md.last_collision
                .iter_mut()
                .for_each(|t| *t = f64::NEG_INFINITY);
            md.rebuild_queue();
        }
        if !S::SHEARED && phi >= LIST_PACKING[(D == 3) as usize] {
            // Falls back to cells when the box is too small for lists.
            let _ = md.set_neighbour_skin(Some(DEFAULT_SKIN));
        }
        if n >= REORDER_PARTICLES {
            md.set_reorder_interval(Some(REORDER_INTERVAL))?;
        }
        Ok(md)
    }

    /// Renumbers the particle storage by position (along a Z-order curve through the cells,
    /// within each species) every `interval` collisions per particle, or never when `None`,
    /// so that neighbours in space are neighbours in memory. The particle numbers seen
    /// outside (events, collision records, snapshots, errors) do not change, and neither
    /// does the dynamics: only the tie-breaking of events at exactly equal times. The
    /// default is `Some(50.0)` from 30 000 particles, where the particle data outgrow the
    /// cache, and `None` below. The first renumbering is done at once.
    ///
    /// Errors: [`Error::OutOfRange`] for an interval that is not positive and finite.
    pub fn set_reorder_interval(&mut self, interval: Option<f64>) -> Result<()> {
        if let Some(c) = interval {
            check(
                "reorder_interval",
                c,
                c > 0.0 && c.is_finite(),
                "collisions per particle > 0",
            )?;
            self.reorder_interval = interval;
            self.reorder();
        } else {
            self.reorder_interval = None;
            self.next_reorder = u64::MAX;
        }
        Ok(())
    }

    /// The collisions per particle between renumberings of the storage, `None` when never.
    pub fn reorder_interval(&self) -> Option<f64> {
        self.reorder_interval
    }

    /// Uses Verlet neighbour lists with skin `skin` (in units of the largest contact
    /// distance, 0 < skin < 1) for pair prediction, or cells when `None`. Lists are used
    /// only without shear. The default is `Some(0.6)` without shear at packing fractions
    /// φ ≥ 0.45 (3D) or φ ≥ 0.7 (2D), where they are faster, and `None` otherwise. The
    /// collision sequence is the same either way (to round-off in near-ties).
    ///
    /// Errors: [`Error::OutOfRange`] for a skin outside (0, 1) or under shear,
    /// [`Error::InfeasiblePacking`] when the box holds fewer than 3 list cells per axis, or
    /// when a list would hold several thousand partners (the solver then keeps the cells it
    /// had).
    pub fn set_neighbour_skin(&mut self, skin: Option<f64>) -> Result<()> {
        self.sync_all();
        let n = self.state.len();
        let Some(skin) = skin else {
            if self.lists.is_none() {
                return Ok(());
            }
            self.wrap_all();
            let grid = Grid::<D>::new(self.length, self.cell_width, n, [3; D])
                .expect("the cells fitted at construction");
            self.install_grid(grid);
            self.lists = None;
            self.rebuild_queue();
            return Ok(());
        };
        if S::SHEARED {
            return Err(Error::OutOfRange {
                name: "neighbour_skin",
                value: skin,
                expected: "no neighbour lists under shear (cells are used)",
            });
        }
        check(
            "neighbour_skin",
            skin,
            skin > 0.0 && skin < 1.0,
            "a skin in (0, 1) contact distances",
        )?;
        let sigma_max = self.cell_width / self.config.cell_size_factor / (1.0 + 1e-9);
        let skin_abs = skin * sigma_max;
        let width = (sigma_max + skin_abs) * (1.0 + 1e-9);
        let Some(grid) = Grid::<D>::new(self.length, width, n, [3; D]) else {
            return Err(Error::InfeasiblePacking {
                particles: n,
                packing_fraction: self.number_density(),
                reason: "the box holds fewer than 3 neighbour-list cells per axis: use cells",
            });
        };
        // Expected partners: the density times the ball of radius σ_max + skin, doubled.
        let ball = Dim::<D>::VOLUME_FACTOR * (2.0 * (sigma_max + skin_abs)).powi(D as i32);
        let capacity = (2.0 * self.number_density() * ball).ceil() as usize + 4;
        if capacity > MAX_LIST_CAPACITY {
            return Err(Error::InfeasiblePacking {
                particles: n,
                packing_fraction: self.number_density(),
                reason: "too many partners per neighbour list (extreme size ratio): use cells",
            });
        }
        self.wrap_all();
        self.install_grid(grid);
        let mut lists = NeighbourLists::<D>::new(n, skin_abs, capacity);
        lists.reach = (sigma_max + skin_abs) * (1.0 + 1e-9);
        lists.relative = skin;
        for k in 0..n {
            lists.centre[k] = self.state[k].r;
        }
        self.lists = Some(lists);
        for k in 0..n {
            self.build_list(k, true);
        }
        if let Some(lists) = self.lists.as_mut() {
            lists.compact();
        }
        self.rebuild_queue();
        Ok(())
    }

    /// The neighbour-list skin in units of the largest contact distance, `None` when cells
    /// are used for pair prediction.
    pub fn neighbour_skin(&self) -> Option<f64> {
        self.lists.as_ref().map(|l| l.relative)
    }

    // ---------------------------------------------------------------- public accessors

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
    /// Approximate heap memory of the solver in bytes (particle data, cells and queue).
    pub fn memory_bytes(&self) -> usize {
        let n = self.state.len();
        let per_particle = core::mem::size_of::<State<D>>()
            + 8 // stamp
            + 3 * 4 // cell links
            + 4 * D // cell coordinates
            + 4; // particle number of the slot
        let queue = if self.queue.keeps_every_event() {
            self.queue.len().max(n) * core::mem::size_of::<Event>()
        } else {
            n * 2 * core::mem::size_of::<Event>() + SingleEventQueue::tree_bytes(n)
        };
        let lists = self.lists.as_ref().map_or(0, |l| l.memory_bytes());
        let guard = self.last_collision.len() * 8;
        n * per_particle + self.grid.cells() * 4 + self.row_base.len() * 16 + queue + lists + guard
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
    /// The homogeneity diagnostics accumulated since the last
    /// [`Edmd::reset_homogeneity`] (by [`EventDrivenSolver::run`] at every window end, or by
    /// [`Edmd::record_homogeneity`]).
    pub fn homogeneity(&self) -> Homogeneity {
        self.profiles.result::<D>(self.length, self.volume)
    }
    /// Clears the homogeneity diagnostics.
    pub fn reset_homogeneity(&mut self) {
        self.profiles.clear();
    }
    /// Adds the current state to the homogeneity diagnostics.
    pub fn record_homogeneity(&mut self) {
        self.sync_all();
        let r: Vec<VecD<D>> = (0..self.state.len()).map(|k| self.wrapped(k)).collect();
        let v: Vec<VecD<D>> = self.state.iter().map(|s| s.v).collect();
        let state = &self.state;
        let masses = &self.masses;
        let rate = if S::SHEARED {
            self.shear.shear_rate()
        } else {
            0.0
        };
        self.profiles.record::<D>(
            self.length,
            &r,
            &v,
            |k| masses[state[k].species as usize],
            rate,
        );
    }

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

    /// The largest overlap among all pairs by an O(N²) scan with the Lees–Edwards minimum
    /// image, as `(k, l, depth)`; `None` when no pair overlaps by more than `tolerance` times
    /// its contact distance.
    pub fn max_overlap_brute(&self, tolerance: f64) -> Option<(usize, usize, f64)> {
        let n = self.state.len();
        let pos: Vec<VecD<D>> = (0..n).map(|k| self.position_now(k)).collect();
        let mut worst: Option<(usize, usize, f64)> = None;
        for k in 0..n {
            for l in k + 1..n {
                let (dr, _) = self.minimum_image(pos[k] - pos[l], self.time);
                let s2 = self.pair_sigma2(k, l);
                let d = dr.length();
                let depth = s2.sqrt() - d;
                if depth > tolerance * s2.sqrt() && worst.is_none_or(|w| depth > w.2) {
                    worst = Some((k, l, depth));
                }
            }
        }
        worst.map(|(k, l, depth)| (self.id(k), self.id(l), depth))
    }

    // ---------------------------------------------------------------- internals

    #[inline]
    fn mass_of(&self, k: usize) -> f64 {
        self.masses[self.state[k].species as usize]
    }

    #[inline]
    fn pair_sigma2(&self, k: usize, l: usize) -> f64 {
        let s = self.pairs.species();
        self.sigma2[self.state[k].species as usize * s + self.state[l].species as usize]
    }

    #[inline]
    fn flow(&self, r: VecD<D>) -> VecD<D> {
        self.shear
            .flow_velocity(r - VecD::<D>::UNIT_Y * (0.5 * self.length[1]))
    }

    #[inline]
    fn position_now(&self, k: usize) -> VecD<D> {
        let s = &self.state[k];
        s.r + s.v * (self.time - s.t)
    }

    /// Position folded into the box (for diagnostics).
    fn wrapped(&self, k: usize) -> VecD<D> {
        let r = self.position_now(k);
        VecD::<D>::from_fn(|a| {
            let x = r[a].rem_euclid(self.length[a]);
            if x >= self.length[a] { 0.0 } else { x }
        })
    }

    #[inline]
    fn peculiar_now(&self, k: usize) -> VecD<D> {
        let r = self.position_now(k);
        self.shear.peculiar(
            r - VecD::<D>::UNIT_Y * (0.5 * self.length[1]),
            self.state[k].v,
        )
    }

    #[inline]
    fn offset_at(&self, t: f64) -> f64 {
        if S::SHEARED {
            self.le.base + self.le.velocity * (t - self.le.t_ref)
        } else {
            0.0
        }
    }

    #[inline]
    fn slide(&self) -> Slide {
        Slide {
            sheared: S::SHEARED,
            offset: self.offset_at(self.time),
            q: self.le.q,
            velocity: self.le.velocity,
        }
    }

    /// Sliding rows: the x-offset of row `row` at time t (mod L_x).
    #[inline]
    fn row_offset(&self, row: usize, t: f64) -> f64 {
        self.row_base[row] + self.row_velocity[row] * (t - self.le.t_ref)
    }

    /// Sliding rows: the column of lab abscissa x in row `row` at time t.
    fn column_in_row(&self, x: f64, row: usize, t: f64) -> usize {
        let xi = (x - self.row_offset(row, t)).rem_euclid(self.length[0]);
        let c = xi * self.grid.inv_width[0];
        if c <= 0.0 {
            0
        } else {
            (c as usize).min(self.grid.n[0] - 1)
        }
    }

    /// Sliding rows: the row offsets at `le.t_ref`, from the window column `le.col`.
    fn update_rows(&mut self) {
        let ny = self.grid.n[1] as i64;
        let two_nx = 2 * self.grid.n[0] as i64;
        let half = 0.5 * self.grid.width[0];
        for j in 0..self.row_base.len() {
            let m = 2 * j as i64 - ny + 1;
            self.row_base[j] = (m * self.le.col).rem_euclid(two_nx) as f64 * half;
        }
    }

    /// Checks that every particle lies in its cell (to round-off).
    fn check_cells(&self) -> Result<()> {
        if let Some(lists) = &self.lists {
            for k in 0..self.state.len() {
                let d = (self.position_now(k) - lists.centre[k]).length();
                let c = lists.centre[k];
                let in_box = (0..D).all(|a| (0.0..self.length[a]).contains(&c[a]));
                let cell = self.grid.index(self.grid.locate(c));
                if d > lists.half * (1.0 + 1e-9) + 1e-12 * self.length[0]
                    || !in_box
                    || cell != self.grid.cell_of[k] as usize
                {
                    return Err(Error::Overlap {
                        k: self.id(k),
                        l: self.id(k),
                        depth: d - lists.half,
                        time: self.time,
                    });
                }
            }
            return Ok(());
        }
        for k in 0..self.state.len() {
            let r = self.position_now(k);
            let c = self.grid.coords_of(k);
            for a in 0..D {
                let w = self.grid.width[a];
                let centre = (c[a] as f64 + 0.5) * w;
                let x = if a == 0 && self.grid.sliding {
                    r[0] - self.row_offset(c[1], self.time)
                } else {
                    r[a]
                };
                let d = fold(x - centre, self.length[a], self.inv_length[a]);
                if d.abs() > 0.5 * w * (1.0 + 1e-9) + 1e-9 * self.length[a] {
                    return Err(Error::Overlap {
                        k: self.id(k),
                        l: self.id(k),
                        depth: d.abs() - 0.5 * w,
                        time: self.time,
                    });
                }
            }
        }
        Ok(())
    }

    /// Minimum image of a separation r_k − r_l at time t, and the x-velocity of l's image.
    #[inline]
    fn minimum_image(&self, mut dr: VecD<D>, t: f64) -> (VecD<D>, f64) {
        let mut w = 0.0;
        let mut first = 0;
        if S::SHEARED {
            let ny = (dr[1] / self.length[1]).round();
            dr[1] -= ny * self.length[1];
            dr[0] -= ny * self.offset_at(t);
            w = ny * self.le.velocity;
            dr[0] -= self.length[0] * (dr[0] / self.length[0]).round();
            first = 2;
        }
        for a in first..D {
            dr[a] -= self.length[a] * (dr[a] / self.length[a]).round();
        }
        (dr, w)
    }

    /// Brings particle k to the current time, adding its flight to the window integrals.
    #[inline]
    fn advance(&mut self, k: usize) {
        let now = self.time;
        let s = self.state[k];
        let dt = now - s.t;
        if dt == 0.0 {
            return;
        }
        if self.measuring {
            let i = self.state[k].species as usize;
            let v0 = self
                .shear
                .peculiar(s.r - VecD::<D>::UNIT_Y * (0.5 * self.length[1]), s.v);
            self.window
                .flight(i, self.masses[i], v0, s.v[1], dt, S::SHEARED);
        }
        let st = &mut self.state[k];
        st.r = s.r + s.v * dt;
        st.t = now;
    }

    /// Brings every particle to the current time.
    fn sync_all(&mut self) {
        for k in 0..self.state.len() {
            self.advance(k);
        }
        self.snapshot.take();
    }

    /// Folds every stored position into the box (unsheared boxes only).
    fn wrap_all(&mut self) {
        debug_assert!(!S::SHEARED);
        for st in &mut self.state {
            for a in 0..D {
                let x = st.r[a].rem_euclid(self.length[a]);
                st.r[a] = if x >= self.length[a] { 0.0 } else { x };
            }
        }
    }

    /// Replaces the cell grid and files every particle by its stored position.
    fn install_grid(&mut self, grid: Grid<D>) {
        self.grid = grid;
        for k in 0..self.state.len() {
            let idx = self.grid.index(self.grid.locate(self.state[k].r));
            self.grid.insert(k, idx);
        }
    }

    /// Adds to k's list (and symmetrically) every particle whose list centre lies within
    /// σ_max + skin of k's (a superset of the pairs within σ_kl + skin); only partners l > k
    /// when `initial`.
    fn build_list(&mut self, k: usize, initial: bool) {
        let Some(lists) = self.lists.as_mut() else {
            return;
        };
        let ck = lists.centre[k];
        let reach = lists.reach * lists.reach;
        let coords = self.grid.coords_of(k);
        let grid = &self.grid;
        // Centres lie in the box and in their cells, so the image shifts of the cells are
        // exact.
        let mut occupied = [(NIL, VecD::<D>::ZERO); 27];
        let count = grid.occupied_unsheared(coords, Visit::All, &mut occupied);
        for &(head, shift) in &occupied[..count] {
            let ck = ck - shift;
            grid.for_each_from(head, |l| {
                if l != k && !(initial && l < k) && (ck - lists.centre[l]).length_squared() < reach
                {
                    lists.push(k, l);
                    lists.push(l, k);
                }
            });
        }
    }

    /// Renews k's neighbour list around its current position (its expiry event).
    fn renew_list(&mut self, k: usize) {
        self.advance(k);
        let mut r = self.state[k].r;
        for a in 0..D {
            let x = r[a].rem_euclid(self.length[a]);
            r[a] = if x >= self.length[a] { 0.0 } else { x };
        }
        self.state[k].r = r;
        let Some(lists) = self.lists.as_mut() else {
            return;
        };
        for i in 0..lists.partners(k).len() {
            let l = lists.partners(k)[i] as usize;
            lists.remove(l, k);
        }
        lists.clear(k);
        lists.centre[k] = r;
        let idx = self.grid.index(self.grid.locate(r));
        if idx != self.grid.cell_of[k] as usize {
            self.grid.relocate(k, idx);
        }
        self.build_list(k, false);
        // k's velocity is unchanged: the predictions of others that involve k stay valid.
        self.predict_all(k);
        self.counts.list_renewals += 1;
    }

    /// Renumbers the storage slots along a Z-order curve through the cells (within each
    /// species' range) and predicts every event again.
    fn reorder(&mut self) {
        let Some(interval) = self.reorder_interval else {
            return;
        };
        let n = self.state.len();
        let every = ((interval * n as f64 / 2.0).round() as u64).max(1);
        self.next_reorder = self.counts.collisions.saturating_add(every);
        // order[new slot] = old slot.
        let mut order: Vec<u32> = (0..n as u32).collect();
        let keys: Vec<u64> = (0..n).map(|p| self.grid.z_order(p)).collect();
        for w in self.offsets.windows(2) {
            order[w[0]..w[1]].sort_unstable_by_key(|&p| (keys[p as usize], p));
        }
        let mut new_of = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_of[old as usize] = new as u32;
        }
        fn permuted<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
            order.iter().map(|&o| v[o as usize]).collect()
        }
        self.state = permuted(&self.state, &order);
        self.stamps = permuted(&self.stamps, &order);
        if !self.last_collision.is_empty() {
            self.last_collision = permuted(&self.last_collision, &order);
        }
        self.id_of = permuted(&self.id_of, &order);
        let cells = permuted(&self.grid.cell_of, &order);
        self.grid.refile(&cells);
        if let Some(lists) = self.lists.as_mut() {
            lists.permute(&order, &new_of);
        }
        self.snapshot.take();
        self.rebuild_queue();
    }

    /// The particle number seen outside of storage slot `k`.
    #[inline]
    fn id(&self, k: usize) -> usize {
        self.id_of[k] as usize
    }

    /// An event kind with storage slots replaced by particle numbers.
    fn exported(&self, kind: EventKind) -> EventKind {
        match kind {
            EventKind::Collision { k, l } => EventKind::Collision {
                k: self.id(k),
                l: self.id(l),
            },
            EventKind::CellCrossing { k } => EventKind::CellCrossing { k: self.id(k) },
            EventKind::BoundaryCrossing { k } => EventKind::BoundaryCrossing { k: self.id(k) },
            other => other,
        }
    }

    fn rebuild_queue(&mut self) {
        self.queue.reset(self.state.len());
        for k in 0..self.state.len() {
            self.predict_all(k);
        }
        self.watch_events = self.counts.processed;
        self.watch_time = self.time;
    }

    /// The next cell crossing of particle k, from its stored state.
    #[inline]
    fn crossing_event(&self, k: usize) -> Event {
        let s = self.state[k];
        if let Some(lists) = &self.lists {
            // Leaves the ball of radius δ around its list centre: |d + v t|² = δ².
            let d = s.r + s.v * (self.time - s.t) - lists.centre[k];
            let a = s.v.length_squared();
            if a == 0.0 {
                return Event::NONE;
            }
            let b = d.dot(s.v);
            let c = d.length_squared() - lists.half * lists.half;
            let dt = if c >= 0.0 {
                0.0
            } else {
                let q = (b * b - a * c).sqrt();
                if b > 0.0 { -c / (b + q) } else { (q - b) / a }
            };
            return Event::crossing(self.time + dt, k, EXPIRY_FACE, self.stamps[k]);
        }
        let c = self.grid.coords_of(k);
        let mut best = f64::INFINITY;
        let mut face = 0u32;
        for a in 0..D {
            let w = self.grid.width[a];
            if a == 0 && self.grid.sliding {
                // Relative to the row, from the cell centre, at the current time (the stored
                // state may be far behind).
                let v = s.v[0] - self.row_velocity[c[1]];
                let lag = self.time - s.t;
                let xi = s.r[0] + s.v[0] * lag - self.row_offset(c[1], self.time);
                let d = fold(
                    xi - (c[0] as f64 + 0.5) * w,
                    self.length[0],
                    self.inv_length[0],
                );
                if v > 0.0 {
                    best = lag + (0.5 * w - d) / v;
                    face = 1;
                } else if v < 0.0 {
                    best = lag + (-0.5 * w - d) / v;
                    face = 0;
                }
                continue;
            }
            // The sign of v and the earliest axis are coin flips: both are selected without
            // a branch.
            let v = s.v[a];
            let up = v > 0.0;
            let edge = (c[a] as f64 + f64::from(u8::from(up))) * w;
            let t = if v != 0.0 {
                (edge - s.r[a]) / v
            } else {
                f64::INFINITY
            };
            face = core::hint::select_unpredictable(t < best, 2 * a as u32 + u32::from(up), face);
            best = t.min(best);
        }
        if best == f64::INFINITY {
            return Event::NONE;
        }
        let time = (s.t + best).max(self.time);
        Event::crossing(time, k, face, self.stamps[k])
    }

    /// Schedules the next cell crossing of particle k.
    #[inline]
    fn schedule_crossing(&mut self, k: usize) {
        let e = self.crossing_event(k);
        self.queue.push_crossing(e);
    }

    /// Predicts collisions of particle k with the particles of the neighbour cells selected
    /// by `visit`. A queue that keeps every event receives each prediction; otherwise the
    /// earliest one before `horizon` is returned and nothing is pushed.
    #[inline]
    fn scan(&mut self, k: usize, visit: Visit, horizon: f64) -> Event {
        let now = self.time;
        let sk = self.state[k];
        let s = self.pairs.species();
        let keep_all = self.queue.keeps_every_event();
        // Only sheared walks need the images' offset.
        let slide = if S::SHEARED {
            self.slide()
        } else {
            Slide::UNSHEARED
        };
        let mut pairs = PairScan {
            state: &self.state,
            sigma2: &self.sigma2[sk.species as usize * s..][..s],
            stamps: &self.stamps,
            queue: &mut self.queue,
            k,
            rk: sk.r + sk.v * (now - sk.t),
            vk: sk.v,
            now,
            stamp: self.stamps[k],
            keep_all,
            horizon,
            best: Event::NONE,
            overlaps: 0,
        };
        if let Some(lists) = &self.lists {
            debug_assert_eq!(visit, Visit::All);
            let (length, inv_length) = (self.length, self.inv_length);
            let partners = lists.partners(k);
            // The partner states are scattered in memory: request them all before the first
            // is needed, so that their loads overlap.
            for &l in partners {
                prefetch::line(&pairs.state[l as usize]);
            }
            for &l in partners {
                let li = l as usize;
                let mut dr = pairs.separation(li, VecD::<D>::ZERO);
                for a in 0..D {
                    dr[a] = fold(dr[a], length[a], inv_length[a]);
                }
                pairs.test(li, dr, 0.0);
            }
        } else {
            let grid = &self.grid;
            let coords = grid.coords_of(k);
            if !S::SHEARED && matches!(visit, Visit::All | Visit::Layer(..)) {
                let mut occupied = [(NIL, VecD::<D>::ZERO); 27];
                let count = grid.occupied_unsheared(coords, visit, &mut occupied);
                // The first particles' states are scattered: request them all before the
                // first is needed.
                for &(head, _) in &occupied[..count] {
                    prefetch::line(&pairs.state[head as usize]);
                }
                for &(head, shift) in &occupied[..count] {
                    grid.for_each_from(head, |l| {
                        if l != k {
                            let dr = pairs.separation(l, shift);
                            pairs.test(l, dr, 0.0);
                        }
                    });
                }
            } else {
                let sliding = grid.sliding;
                let (lx, inv_lx) = (self.length[0], self.inv_length[0]);
                let mut occupied = [(NIL, VecD::<D>::ZERO, 0.0); 36];
                let count = grid.occupied(coords, &slide, visit, &mut occupied);
                for &(head, _, _) in &occupied[..count] {
                    prefetch::line(&pairs.state[head as usize]);
                }
                for &(head, shift, vshift) in &occupied[..count] {
                    grid.for_each_from(head, |l| {
                        if l != k {
                            let mut dr = pairs.separation(l, shift);
                            if sliding {
                                dr[0] = fold(dr[0], lx, inv_lx);
                            }
                            pairs.test(l, dr, vshift);
                        }
                    });
                }
            }
        }
        let (best, overlaps) = (pairs.best, pairs.overlaps);
        self.counts.overlaps_resolved += overlaps;
        best
    }

    /// Scans part of k's neighbourhood and keeps the earliest collision in the queue.
    #[inline]
    fn scan_into_queue(&mut self, k: usize, visit: Visit) {
        let horizon = self.queue.horizon(k);
        let best = self.scan(k, visit, horizon);
        if best.time < f64::INFINITY {
            self.queue.push_collision(best);
        }
    }

    /// Invalidates and predicts everything for particle k.
    #[inline]
    fn predict_all(&mut self, k: usize) {
        let crossing = self.crossing_event(k);
        if self.queue.keeps_every_event() {
            self.queue.push_crossing(crossing);
            self.scan(k, Visit::All, f64::INFINITY);
        } else {
            let best = self.scan(k, Visit::All, f64::INFINITY);
            self.queue.replace(k, best, crossing);
        }
    }

    fn purge_if_needed(&mut self) {
        if self.queue.keeps_every_event() && self.queue.len() > self.compact_limit {
            let stamps = &self.stamps;
            self.queue.retain(&mut |e: &Event| {
                e.owner_stamp == stamps[e.owner as usize]
                    && e.partner().is_none_or(|p| e.other_stamp == stamps[p])
            });
            self.compact_limit = (2 * self.queue.len()).max(8 * self.state.len() + 1024);
        }
    }

    fn watchdog(&mut self) -> Result<()> {
        // About ten events per particle: normal dynamics advances the clock by several mean
        // free times over such a window, while a collapsing cluster advances it by far less
        // than the threshold below, so the check stays free of false alarms and still fires
        // well before a short run could end on a stalled clock.
        let n = self.state.len() as u64;
        let window = 10 * n + 1_000;
        if self.counts.processed - self.watch_events >= window {
            let elapsed = self.time - self.watch_time;
            let temperature = self.temperature().max(f64::MIN_POSITIVE);
            let scale = self.time_scale * (self.config.temperature / temperature).sqrt();
            if elapsed < 1e-4 * scale {
                return Err(Error::InelasticCollapse {
                    events: self.counts.processed - self.watch_events,
                    window: elapsed,
                });
            }
            self.watch_events = self.counts.processed;
            self.watch_time = self.time;
        }
        Ok(())
    }

    /// Moves the sliding rows' windows by one column at the scheduled time.
    fn shift_rows(&mut self) {
        let nx = self.grid.n[0] as i64;
        let ny = self.grid.n[1] as i64;
        let width = self.grid.width[0];
        let le = &mut self.le;
        le.shifts += 1;
        let up = le.velocity > 0.0;
        // Row offsets are odd multiples of Δ/2, so the column count runs modulo 2 n_x.
        if up {
            le.col = (le.col + 1).rem_euclid(2 * nx);
            le.q = le.col.rem_euclid(nx);
        } else {
            le.col = (le.col - 1).rem_euclid(2 * nx);
            le.q = (le.col - 1).rem_euclid(nx);
        }
        // δ = n_y Δ, pinned to a multiple of ℓ_x at the event.
        le.base = (ny * le.col).rem_euclid(nx) as f64 * width;
        le.t_ref = le.shifts as f64 * le.interval;
        le.next = (le.shifts + 1) as f64 * le.interval;
        self.counts.shifts += 1;
        self.update_rows();
        // Every particle meets the column that entered the window of the row above; the new
        // column of the row below holds the same pairs.
        for k in 0..self.state.len() {
            self.scan_into_queue(k, Visit::ShiftColumn { low_end: up });
        }
        self.purge_if_needed();
    }

    /// Moves the Lees–Edwards window by one column at the scheduled time.
    fn shift_window(&mut self) {
        if self.grid.sliding {
            self.shift_rows();
            return;
        }
        let le = &mut self.le;
        le.shifts += 1;
        let t_event = le.shifts as f64 * le.interval;
        let nx = self.grid.n[0] as i64;
        let width = self.grid.width[0];
        if le.velocity > 0.0 {
            le.q = (le.q + 1).rem_euclid(nx);
            // δ advanced incrementally by one cell width and wrapped into [0, L_x), snapped to
            // the exact multiple so that it cannot drift.
            let advanced =
                self.shear
                    .advance_offset(le.base, le.interval, self.length[1], self.length[0]);
            le.base = (advanced / width).round().rem_euclid(nx as f64) * width;
            debug_assert_eq!(le.base, le.q as f64 * width);
        } else {
            le.q -= 1;
            if le.q < 0 {
                le.q += nx;
            }
            le.base = (le.q + 1) as f64 * width;
        }
        le.t_ref = t_event;
        le.next = (le.shifts + 1) as f64 * le.interval;
        self.counts.shifts += 1;
        // Predict the top row against the image column that entered its window; the bottom
        // row's new column holds the same pairs.
        let ny = self.grid.n[1];
        let nz = if D == 3 { self.grid.n[D - 1] } else { 1 };
        let up = self.le.velocity > 0.0;
        for z in 0..nz {
            for x in 0..self.grid.n[0] {
                let mut c = [0usize; D];
                c[0] = x;
                c[1] = ny - 1;
                if D == 3 {
                    c[D - 1] = z;
                }
                let cell = self.grid.index(c);
                let mut p = self.grid.head[cell];
                while p != NIL {
                    let k = p as usize;
                    p = self.grid.next[k];
                    self.scan_into_queue(k, Visit::ShiftColumn { low_end: up });
                }
            }
        }
        self.purge_if_needed();
    }

    /// Executes the crossing of particle k through `face`.
    fn cross(&mut self, k: usize, axis: usize, positive: bool) -> EventKind {
        let mut c = self.grid.coords_of(k);
        let n = self.grid.n[axis];
        let dir: i64 = if positive { 1 } else { -1 };
        let at_edge = if positive {
            c[axis] == n - 1
        } else {
            c[axis] == 0
        };
        if S::SHEARED && axis == 1 && at_edge {
            // Lees–Edwards wrap: position, x-velocity and x-cell change.
            self.advance(k);
            let delta = self.offset_at(self.time);
            let sign = dir as f64;
            let (lx, ly) = (self.length[0], self.length[1]);
            let mut st = self.state[k];
            st.r[1] -= sign * ly;
            st.r[0] -= sign * delta;
            st.v[0] -= sign * self.le.velocity;
            let x = st.r[0].rem_euclid(lx);
            st.r[0] = if x >= lx { 0.0 } else { x };
            self.state[k] = st;
            c[1] = if positive { 0 } else { n - 1 };
            c[0] = if self.grid.sliding {
                self.column_in_row(st.r[0], c[1], self.time)
            } else {
                self.grid.locate(st.r)[0]
            };
            let cell = self.grid.index(c);
            self.grid.relocate(k, cell);
            self.stamps[k] += 1;
            self.predict_all(k);
            self.counts.boundary_crossings += 1;
            return EventKind::BoundaryCrossing { k };
        }
        if self.grid.sliding && axis < 2 {
            let visit = if axis == 0 {
                let nx = self.grid.n[0];
                c[0] = if positive {
                    (c[0] + 1) % nx
                } else {
                    (c[0] + nx - 1) % nx
                };
                let lx = self.length[0];
                let x = &mut self.state[k].r[0];
                if !(0.0..lx).contains(x) {
                    *x = x.rem_euclid(lx);
                }
                Visit::Layer(0, dir)
            } else {
                let old_col = c[0] as i64;
                c[1] = if positive { c[1] + 1 } else { c[1] - 1 };
                let s = self.state[k];
                let x = s.r[0] + s.v[0] * (self.time - s.t);
                c[0] = self.column_in_row(x, c[1], self.time);
                Visit::RowChange { dir, old_col }
            };
            let cell = self.grid.index(c);
            self.grid.relocate(k, cell);
            self.schedule_crossing(k);
            self.scan_into_queue(k, visit);
            self.counts.cell_crossings += 1;
            return EventKind::CellCrossing { k };
        }
        if at_edge {
            let shift = self.length[axis];
            let st = &mut self.state[k];
            if positive {
                c[axis] = 0;
                st.r[axis] -= shift;
            } else {
                c[axis] = n - 1;
                st.r[axis] += shift;
            }
        } else if positive {
            c[axis] += 1;
        } else {
            c[axis] -= 1;
        }
        let cell = self.grid.index(c);
        self.grid.relocate(k, cell);
        self.schedule_crossing(k);
        self.scan_into_queue(k, Visit::Layer(axis, dir));
        self.counts.cell_crossings += 1;
        EventKind::CellCrossing { k }
    }

    /// Executes a predicted collision of k and l at the current time; `None` when round-off
    /// left the pair no longer approaching (both are then predicted again).
    fn collide<O: Observer<D>>(
        &mut self,
        k: usize,
        l: usize,
        observer: &mut O,
    ) -> Result<Option<EventRecord<D>>> {
        self.advance(k);
        self.advance(l);
        let now = self.time;
        let (dr, w) = self.minimum_image(self.state[k].r - self.state[l].r, now);
        let dist = dr.length();
        let n = dr * (-1.0 / dist);
        let vk = self.state[k].v;
        let mut vl = self.state[l].v;
        vl[0] += w;
        let gn = n.dot(vk - vl);
        if gn.is_nan() || gn <= 0.0 {
            // Round-off: not approaching any more. Treat as a velocity change so that every
            // pending event of the pair is re-predicted.
            self.counts.null_collisions += 1;
            self.stamps[k] += 1;
            self.stamps[l] += 1;
            self.predict_all(k);
            self.predict_all(l);
            return Ok(None);
        }
        let (si, sj) = (
            self.state[k].species as usize,
            self.state[l].species as usize,
        );
        let mut pair = *self.pairs.pair(si, sj);
        let guard = self.config.collapse_guard.is_some();
        let guarded = match self.config.collapse_guard {
            Some(tc) => now - self.last_collision[k] < tc || now - self.last_collision[l] < tc,
            None => false,
        };
        if guarded && pair.alpha != 1.0 {
            self.counts.guarded += 1;
        }
        if self.force_elastic || guarded {
            pair.alpha = 1.0;
        }
        let out = self.rule.collide::<D>(&pair, vk, vl, n, gn);
        if !(out.v1.is_finite() && out.v2.is_finite()) {
            return Err(Error::NonFinite {
                quantity: "post-collision velocity",
                time: now,
            });
        }
        self.state[k].v = out.v1;
        let mut v2 = out.v2;
        v2[0] -= w;
        self.state[l].v = v2;
        self.stamps[k] += 1;
        self.stamps[l] += 1;
        if guard {
            self.last_collision[k] = now;
            self.last_collision[l] = now;
        }
        self.counts.collisions += 1;
        let s = self.pairs.species();
        self.pair_counts[si * s + sj] += 1;
        if si != sj {
            self.pair_counts[sj * s + si] += 1;
        }
        if self.measuring {
            self.window
                .collisional
                .add_outer(1.0, dr, n * (-out.normal_impulse));
            self.window.loss += out.energy_loss;
            self.window.collisions += 1;
            if observer.wants_collisions() {
                observer.collision(&CollisionRecord {
                    time: now,
                    k: self.id(k),
                    l: self.id(l),
                    species_k: si,
                    species_l: sj,
                    normal: n,
                    normal_speed: gn,
                    impulse: out.normal_impulse,
                    energy_loss: out.energy_loss,
                });
            }
        }
        self.predict_all(k);
        self.predict_all(l);
        self.purge_if_needed();
        Ok(Some(EventRecord {
            time: now,
            kind: EventKind::Collision {
                k: self.id(k),
                l: self.id(l),
            },
            normal: n,
        }))
    }

    /// Executes the next event before `until`; `None` when the clock reached `until` first.
    fn step<O: Observer<D>>(
        &mut self,
        until: f64,
        observer: &mut O,
    ) -> Result<Option<EventRecord<D>>> {
        self.snapshot.take();
        if self.counts.collisions >= self.next_reorder {
            self.reorder();
        }
        loop {
            let tq = self.queue.peek_time();
            let ts = if S::SHEARED {
                self.le.next
            } else {
                f64::INFINITY
            };
            let next = tq.min(ts);
            if until < next {
                self.time = until.max(self.time);
                return Ok(None);
            }
            if next.is_nan() {
                return Err(Error::NonFinite {
                    quantity: "event time",
                    time: self.time,
                });
            }
            if next == f64::INFINITY {
                return Err(Error::NonFinite {
                    quantity: "next event time (nothing moves)",
                    time: self.time,
                });
            }
            self.watchdog()?;
            if ts <= tq {
                self.time = ts.max(self.time);
                self.shift_window();
                return Ok(Some(EventRecord {
                    time: self.time,
                    kind: EventKind::Bookkeeping,
                    normal: VecD::<D>::ZERO,
                }));
            }
            let Some(event) = self.queue.pop() else {
                continue;
            };
            self.counts.processed += 1;
            let k = event.owner as usize;
            if event.owner_stamp != self.stamps[k] {
                self.counts.stale += 1;
                continue;
            }
            self.time = event.time.max(self.time);
            if let Some((axis, positive)) = event.face() {
                if axis >= D {
                    self.renew_list(k);
                    return Ok(Some(EventRecord {
                        time: self.time,
                        kind: EventKind::Bookkeeping,
                        normal: VecD::<D>::ZERO,
                    }));
                }
                let kind = self.cross(k, axis, positive);
                return Ok(Some(EventRecord {
                    time: self.time,
                    kind: self.exported(kind),
                    normal: VecD::<D>::ZERO,
                }));
            }
            let l = event.other as usize;
            if event.other_stamp != self.stamps[l] {
                self.counts.stale += 1;
                if !self.queue.keeps_every_event() {
                    self.scan_into_queue(k, Visit::All);
                }
                continue;
            }
            if let Some(record) = self.collide(k, l, observer)? {
                return Ok(Some(record));
            }
        }
    }

    /// Runs until `target`; returns true when the stop flag ended it early.
    fn advance_until<O: Observer<D>>(
        &mut self,
        target: Target,
        stop: Option<&StopFlag>,
        observer: &mut O,
    ) -> Result<bool> {
        let mut since_check = 0u32;
        loop {
            let until = match target {
                Target::Collisions(c) => {
                    if self.counts.collisions >= c {
                        return Ok(false);
                    }
                    f64::INFINITY
                }
                Target::Time(t) => {
                    if self.time >= t {
                        return Ok(false);
                    }
                    t
                }
            };
            if self.step(until, observer)?.is_none() {
                return Ok(false);
            }
            since_check += 1;
            if since_check >= 4096 {
                since_check = 0;
                if stop.is_some_and(|s| s.is_stopped()) {
                    return Ok(true);
                }
            }
        }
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
        let now = self.time;
        for (k, s) in self.state.iter().enumerate() {
            if !(s.r.is_finite() && s.v.is_finite() && s.t.is_finite()) {
                return Err(Error::NonFinite {
                    quantity: if s.v.is_finite() {
                        "position"
                    } else {
                        "velocity"
                    },
                    time: now,
                });
            }
            let _ = k;
        }
        self.check_cells()?;
        let s = self.pairs.species();
        if let Some(lists) = &self.lists {
            for k in 0..self.state.len() {
                let rk = self.position_now(k);
                let row = self.state[k].species as usize * s;
                for &l in lists.partners(k) {
                    let li = l as usize;
                    let mut dr = rk - self.position_now(li);
                    for a in 0..D {
                        dr[a] = fold(dr[a], self.length[a], self.inv_length[a]);
                    }
                    let sigma = self.sigma2[row + self.state[li].species as usize].sqrt();
                    let depth = sigma - dr.length();
                    if depth > 1e-9 * sigma {
                        return Err(Error::Overlap {
                            k: self.id(k),
                            l: self.id(li),
                            depth,
                            time: now,
                        });
                    }
                }
            }
            return Ok(());
        }
        let slide = self.slide();
        for k in 0..self.state.len() {
            let rk = self.position_now(k);
            let coords = self.grid.coords_of(k);
            let row = self.state[k].species as usize * s;
            let mut found: Option<Error> = None;
            self.grid
                .neighbours(coords, &slide, Visit::All, |cell, shift, _| {
                    let mut l = self.grid.head[cell];
                    while l != NIL {
                        let li = l as usize;
                        l = self.grid.next[li];
                        if li <= k || found.is_some() {
                            continue;
                        }
                        let mut dr = rk - self.position_now(li) - shift;
                        if self.grid.sliding {
                            dr[0] = fold(dr[0], self.length[0], self.inv_length[0]);
                        }
                        let sigma = self.sigma2[row + self.state[li].species as usize].sqrt();
                        let depth = sigma - dr.length();
                        if depth > 1e-9 * sigma {
                            found = Some(Error::Overlap {
                                k: self.id(k),
                                l: self.id(li),
                                depth,
                                time: now,
                            });
                        }
                    }
                });
            if let Some(e) = found {
                return Err(e);
            }
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::contact_time;
    use glam::DVec2;

    #[test]
    fn contact_time_of_approaching_receding_grazing_and_overlapping_pairs() {
        let approach = DVec2::new(-1.0, 0.0);
        // Head-on from distance 3 at closing speed 1 with σ = 1: contact after 2.
        let (hit, t, overlapping) = contact_time(DVec2::new(3.0, 0.0), approach, 1.0, 10.0);
        assert!(hit && !overlapping);
        assert!((t - 2.0).abs() < 1e-15, "t = {t}");
        // An infinite window accepts it. The window test is the early reject t ≥ c/(−2b)
        // = 8/6: below that it fails; above, the caller compares t with its horizon.
        assert!(contact_time(DVec2::new(3.0, 0.0), approach, 1.0, f64::INFINITY).0);
        assert!(!contact_time(DVec2::new(3.0, 0.0), approach, 1.0, 1.3).0);
        let (hit, t, _) = contact_time(DVec2::new(3.0, 0.0), approach, 1.0, 1.9);
        assert!(hit && t > 1.9);
        // Receding, or passing by with impact parameter 1.5 > σ: never.
        assert!(!contact_time(DVec2::new(3.0, 0.0), -approach, 1.0, f64::INFINITY).0);
        assert!(!contact_time(DVec2::new(3.0, 1.5), approach, 1.0, f64::INFINITY).0);
        // Impact parameter 0.6: contact when the x-separation is 0.8.
        let (hit, t, _) = contact_time(DVec2::new(3.0, 0.6), approach, 1.0, 10.0);
        assert!(hit && (t - 2.2).abs() < 1e-14, "t = {t}");
        // Overlapping and approaching: at once, flagged. Overlapping and receding: left
        // alone.
        assert_eq!(
            contact_time(DVec2::new(0.9, 0.0), approach, 1.0, 5.0),
            (true, 0.0, true)
        );
        assert!(!contact_time(DVec2::new(0.9, 0.0), -approach, 1.0, 5.0).0);
        // At rest relative to each other: never, even with an infinite window.
        assert!(!contact_time(DVec2::new(3.0, 0.0), DVec2::ZERO, 1.0, f64::INFINITY).0);
    }
}
