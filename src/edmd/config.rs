//! Settings of the event-driven solver, and the counts of the events it executes.
//!
//! [`EdmdConfig`] fixes the system (N, the seed of the initial state, the initial
//! temperature and the melting of lattice starts), the machinery (event queue, cell size,
//! sliding rows of cells) and the TC model's contact duration t_c against inelastic
//! collapse. [`EventCounts`] tallies what the dynamics did, collisions and crossings by
//! kind, so that a run can be judged (how many collisions the guard made elastic, how many
//! predicted contacts round-off undid).

#[cfg(doc)]
use super::Edmd;
use super::QueueKind;

use crate::error::{Error, Result, check};

/// Settings of [`Edmd`]. Every field has a documented default.
///
/// [`crate::Preset`] picks three measured points (`Preset::md` returns the configuration with
/// its [`crate::RunPlan`]). At the paper's 2D state (φ = 0.2, α = 0.9, m1/m2 = 4, sheared,
/// `cargo run --release -p granular-rheology-tools --bin tradeoff`), errors relative to the 1/N extrapolation of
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    /// Initial temperature (default 1). Under shear, start near the steady one:
    /// [`crate::start::steady_temperature`].
    pub temperature: f64,
    /// Elastic collisions per particle that melt a lattice start (default 20); random
    /// insertion starts are not melted.
    pub melt_collisions: f64,
    /// Under shear, let the rows of cells slide with the flow (default true), so that the
    /// flow does not carry particles across cells. Needs at least 7 cells along x; with fewer
    /// the solver falls back to a fixed grid.
    pub sliding_cells: bool,
    /// Independent boxes of `particles` each that [`Edmd::run_replicas`] runs side by side
    /// (default 1), box r from its own initial state (box 0 from `seed`, the others from
    /// seeds derived from it), combined as ESMC combines its replicas. [`Edmd::new`] builds
    /// one box whatever this says.
    #[cfg_attr(feature = "serde", serde(default = "one_box"))]
    pub replicas: usize,
}

#[cfg(feature = "serde")]
fn one_box() -> usize {
    1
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
            replicas: 1,
        }
    }
}

impl EdmdConfig {
    pub(super) fn validate(&self) -> Result<()> {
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
        if !(1..=crate::replicas::MAX_REPLICAS).contains(&self.replicas) {
            return Err(Error::OutOfRange {
                name: "replicas",
                value: self.replicas as f64,
                expected: "1 <= replicas <= 1024",
            });
        }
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EventCounts {
    /// Events taken from the queue, stale ones included.
    pub processed: u64,
    /// Accepted collisions.
    pub collisions: u64,
    /// Collisions made elastic by the TC model.
    pub guarded: u64,
    /// Of the guarded collisions, those that a guard of a tenth of the contact duration
    /// would still have made elastic. Where they are most of `guarded`, shortening t_c does
    /// not shrink the guarded share: the collisions come in ever faster sequences, and the
    /// state is beyond the guard (inelastic collapse).
    #[cfg_attr(feature = "serde", serde(default))]
    pub guarded_at_tenth: u64,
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
