//! Checkpoints of an [`Esmc`] solver (the `serde` feature): its whole state, so that a
//! restored solver continues bit for bit as the original would.
//!
//! A checkpoint holds the velocities and the time they refer to, the state of the solver's
//! own xoshiro256++ stream, the majorant's bounds, proposal categories and alias table, the
//! sums of the last sync point, the window accumulators, the counters, and the
//! configuration, pair table, units, shear state and rule. Between steps the solver sits at
//! a sync point, so a checkpoint taken between any two calls restarts exactly.
//!
//! The candidate loop reads particles without bounds checks, relying on sizes that
//! construction establishes. A deserialised solver is therefore checked before it is
//! returned: a checkpoint whose tables do not fit one another (damaged, or edited by hand) is
//! refused with a deserialisation error instead of reaching that loop.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::bounds::{EpochBounds, FrozenSampler};
use super::bounds_loop::Category;
use super::measure::{Accumulators, SyncSums};
use super::rng::Xoshiro256PlusPlus;
use super::{Esmc, EsmcConfig, PairType};
use crate::collision::Spin;
use crate::dim::{Dim, Dimension, VecD};
use crate::mixture::PairTable;
use crate::observe::ReducedUnits;

/// The serialised form of [`Esmc`]: every field, by name. Serde's remote derive reads and
/// writes the solver's own fields through it, and the compiler keeps it in step with the
/// solver (a field missing here, or of another type, does not compile).
#[derive(Serialize, Deserialize)]
#[serde(remote = "Esmc")]
struct EsmcFields<const D: usize, K, S>
where
    Dim<D>: Dimension,
{
    table: PairTable,
    rule: K,
    shear: S,
    config: EsmcConfig,
    units: ReducedUnits,
    dilute: bool,
    velocities: Vec<VecD<D>>,
    spins: Vec<Spin>,
    reference_time: f64,
    offsets: Vec<usize>,
    species_of_type: Vec<PairType>,
    speed_bounds: Vec<f64>,
    bounds: EpochBounds,
    categories: Vec<Category>,
    sampler: FrozenSampler,
    total_rate: f64,
    remainders: Vec<f64>,
    rng: Xoshiro256PlusPlus,
    time: f64,
    reference_temperature: f64,
    rescale: bool,
    sync_sums: Option<SyncSums<D>>,
    accumulators: Accumulators<D>,
    measuring: bool,
    elastic: bool,
    candidates: u64,
    collisions: u64,
    majorant_raises: u64,
}

impl<const D: usize, K: Serialize, S: Serialize> Serialize for Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn serialize<Se: Serializer>(&self, serializer: Se) -> Result<Se::Ok, Se::Error> {
        EsmcFields::serialize(self, serializer)
    }
}

impl<'de, const D: usize, K: Deserialize<'de>, S: Deserialize<'de>> Deserialize<'de>
    for Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn deserialize<De: Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        let solver = EsmcFields::deserialize(deserializer)?;
        match solver.misfit() {
            None => Ok(solver),
            Some(what) => Err(serde::de::Error::custom(format_args!(
                "not an ESMC checkpoint: {what}"
            ))),
        }
    }
}

impl<const D: usize, K, S> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// The first of the sizes that construction establishes which does not hold, `None`
    /// when all do.
    fn misfit(&self) -> Option<&'static str> {
        if !self.table.is_consistent() {
            return Some("the pair table's sizes disagree");
        }
        let s = self.table.species();
        let n = self.velocities.len();
        let types = s * (s + 1) / 2;
        let offsets = &self.offsets;
        // In order, each evaluated only once those before it hold (later ones index by what
        // earlier ones check).
        let checks: [(&dyn Fn() -> bool, &'static str); 6] = [
            (
                &|| {
                    offsets.len() == s + 1
                        && offsets[0] == 0
                        && offsets.windows(2).all(|w| w[1] >= w[0] + 2)
                        && offsets[s] == n
                        && n == self.config.particles
                },
                "the species offsets do not fit the velocities",
            ),
            (
                &|| {
                    self.species_of_type.len() == types
                        && (0..s)
                            .flat_map(|i| (i..s).map(move |j| (i, j)))
                            .zip(&self.species_of_type)
                            .all(|((i, j), t)| (t.i, t.j) == (i, j))
                },
                "the pair types do not fit the species",
            ),
            (
                &|| self.speed_bounds.len() == s && self.remainders.len() == types,
                "the species' speed bounds do not fit the species",
            ),
            (
                &|| self.bounds.fits(offsets),
                "the particle bounds do not fit the particles",
            ),
            (
                &|| {
                    self.categories
                        .iter()
                        .all(|c| c.fits(&self.species_of_type, offsets))
                },
                "the proposal categories do not fit the species",
            ),
            (
                &|| {
                    self.accumulators.fits(s)
                        && self
                            .sync_sums
                            .as_ref()
                            .is_none_or(|sums| sums.species.is_empty() || sums.species.len() == s)
                },
                "the measurement sums do not fit the species",
            ),
        ];
        checks.iter().find(|(ok, _)| !ok()).map(|(_, what)| *what)
    }
}
