//! Enskog Simulation Monte Carlo (ESMC) for sheared and cooling mixtures.
//!
//! Solves the Enskog equation (3) with the collision operator (4) in the homogeneous
//! Lagrangian frame of uniform shear flow: a population of N peculiar velocities, no
//! positions. Between collisions velocities stream exactly, V_x → V_x − a V_y t. Each
//! unordered pair (k, ℓ) of species (i, j) collides at rate (n/N) χ_ij σ_ij^(d−1)
//! ∫dσ̂ Θ(s) s with s = σ̂·(V_k − V_ℓ) − a σ_ij σ̂_x σ̂_y, the normal approach speed with the
//! contact shift of Eq. (4) (σ̂ points from k to ℓ; the partner at contact sits at
//! +σ_ij σ̂ and so flows faster by a σ_ij σ̂_y). Collisions follow the inverse of Eq. (5). The
//! Boltzmann limit drops χ and the shift.
//!
//! Candidates are thinned from a majorant in two stages: a pair is proposed at a rate bounded
//! by the speeds of its particles (per-particle bounds c_k + c_ℓ in the exact scheme's default,
//! the species' largest speeds otherwise), accepted with the ratio of its own relative speed
//! to that bound, and given a σ̂ drawn from the cosine law of hard-sphere collisions about g
//! (plus, under Enskog shear, a part with directions ∝ (−a σ̂_x σ̂_y)⁺ that bounds the
//! shift); the shift is then accepted exactly. The *exact* scheme runs the candidates as a Poisson
//! process in continuous time, streaming each particle lazily when it is touched; the *stepped*
//! scheme is the paper's operator splitting with Strang half-steps.
//!
//! Estimators: the kinetic tensor (7) from exact flight integrals (Eq. (11) integrated in
//! time), the collisional tensor (8) from σ_ij σ̂ ⊗ J σ̂ of accepted collisions (Eq. (12); the
//! pair scheme counts each collision once, so there is no factor 1/2), partial temperatures (9),
//! and the cooling rate (10) from the energy dissipated in collisions.
//!
//! A solver starts from a Maxwellian draw or from velocities of the user's own
//! ([`EsmcBuilder::velocities`], checked), and gives them back with [`Esmc::velocities`].
//! With the `serde` feature an [`Esmc`] is a checkpoint of itself: its whole state, random
//! stream included, serialises, and a restored solver continues bit for bit
//! (`docs/checkpoints.md`).

mod bounds;
mod bounds_loop;
mod builder;
#[cfg(feature = "serde")]
mod checkpoint;
mod config;
mod flight;
mod kernel;
mod measure;
mod rng;
mod run;
pub mod sampling;
mod schemes;

use bounds::{EpochBounds, FrozenSampler};
use bounds_loop::Category;
use measure::{Accumulators, SyncSums};
use rng::Xoshiro256PlusPlus;
use run::rough_steady_shear_rate;

pub use crate::replicas::combine_replicas;
#[cfg(feature = "checkpoint")]
pub(crate) use crate::replicas::finished_replicas;
pub use builder::EsmcBuilder;
pub use config::{EsmcConfig, Majorant, Observables, Scheme, TemperatureControl};

use rand_distr::{Distribution, Exp1};

use crate::collision::{EnskogCollision, SmoothInelastic, Spin};
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result};
use crate::mixture::{Mixture, PairTable};
use crate::observe::ReducedUnits;
use crate::run::RunCounters;
use crate::shear::{ShearState, UniformShear};
use crate::solver::{Solver, StepStats};

/// One unordered species pair (i ≤ j) of the candidate process.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct PairType {
    i: usize,
    j: usize,
    /// Distinct particle pairs M_ij: N_i N_j, or N_i(N_i − 1)/2 for i = j.
    pairs: f64,
    /// (n/N) χ_ij σ_ij^(d−1).
    kernel: f64,
    /// Bound of |g| over the epoch, (B_i + B_j) times the epoch's growth factor (the
    /// stretch of half its strain under shear).
    speed_bound: f64,
    /// Integral over directions of the shift term's bound |a| σ_ij (−sgn(a) σ̂_x σ̂_y)⁺:
    /// Q_d |a| σ_ij with Q_d = [`Dimension::SHEAR_MOMENT`] (zero without shift).
    shift_bound: f64,
    /// a σ_ij: the contact shift changes the approach speed by −a σ_ij σ̂_x σ̂_y.
    shift_scale: f64,
    /// Candidate rate Λ_ij with the species maximum: M_ij kernel (B_1 speed_bound +
    /// shift_bound). (The bound majorant keeps its rates in its [`FrozenSampler`].)
    rate: f64,
}

/// `counts` Maxwellian peculiar velocities per species at `temperature`, stored one species
/// after another at `offsets`, with the total momentum removed (the temperature is restored
/// once the solver is built).
fn maxwellian<const D: usize>(
    rng: &mut Xoshiro256PlusPlus,
    temperature: f64,
    counts: &[usize],
    offsets: &[usize],
    table: &PairTable,
) -> Vec<VecD<D>>
where
    Dim<D>: Dimension,
{
    let mut velocities = Vec::with_capacity(offsets[counts.len()]);
    crate::huge_pages::advise(&mut velocities);
    for (&m, &count) in table.masses().iter().zip(counts) {
        let width = (temperature / m).sqrt();
        for _ in 0..count {
            velocities.push(Dim::<D>::random_gaussian(&mut *rng) * width);
        }
    }
    // Remove the total momentum.
    let mut momentum = VecD::<D>::ZERO;
    let mut mass = 0.0;
    for (i, &m) in table.masses().iter().enumerate() {
        for v in &velocities[offsets[i]..offsets[i + 1]] {
            momentum += *v * m;
            mass += m;
        }
    }
    let drift = momentum / mass;
    velocities.iter_mut().for_each(|v| *v -= drift);
    velocities
}

/// The larger of `a` and `b` as a single comparison. `f64::max` also orders NaN, which
/// costs several instructions in the hot loops; a NaN there comes from a non-finite
/// velocity, which the epoch's finiteness check reports.
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// The smaller of `a` and `b` as a single comparison (see [`larger`]).
#[inline(always)]
fn smaller(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// Enskog Simulation Monte Carlo solver for one replica.
///
/// With the `serde` feature it is `Serialize` and `Deserialize` (for rules and states that
/// are): a checkpoint of itself, from which a restored solver continues bit for bit
/// (`docs/checkpoints.md`; a checkpoint whose sizes do not fit is refused).
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::esmc::{Esmc, EsmcConfig};
/// let mix = DiscreteMixture::<3>::binary()
///     .mass_ratio(4.0).restitution(0.9).packing_fraction(0.1).build()?;
/// let config = EsmcConfig { particles: 2000, ..EsmcConfig::default() };
/// let mut esmc = Esmc::<3>::new(&mix, UniformShear::new(1.0)?, config)?;
/// let plan = RunPlan::steady_state().warm_up(30.0).measure(30.0).windows(6);
/// let report = esmc.run(&plan, &mut ())?;
/// let energy_balance = report.rheology.energy_balance.unwrap();
/// assert!((energy_balance.mean - 1.0).abs() < 0.05);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Esmc<const D: usize, K = SmoothInelastic, S = UniformShear>
where
    Dim<D>: Dimension,
{
    table: PairTable,
    rule: K,
    shear: S,
    config: EsmcConfig,
    units: ReducedUnits,
    dilute: bool,
    /// Velocities streamed to `reference_time`: particle k's velocity at time t of the
    /// current epoch is `shear.stream(velocities[k], t - reference_time)` (free streaming is
    /// a one-parameter group, so a velocity set at a collision is stored streamed back by
    /// the time since the reference). No per-particle time stamp is needed. At every sync
    /// point `reference_time` is the current time and these are the velocities themselves.
    velocities: Vec<VecD<D>>,
    /// Spins of the particles, for a rule with [`EnskogCollision::SPIN`] only (empty
    /// otherwise). Free flight does not change them.
    spins: Vec<Spin>,
    /// The time the stored velocities refer to: the current time at a sync point; during an
    /// exact-scheme epoch its start (bound majorant) or, under shear with the species
    /// maximum, its midpoint (so that no candidate streams a velocity by more than half the
    /// epoch, which halves that majorant's stretch).
    reference_time: f64,
    offsets: Vec<usize>,
    species_of_type: Vec<PairType>,
    speed_bounds: Vec<f64>,
    /// Per-particle speed bounds of the bound majorant.
    bounds: EpochBounds,
    /// Proposal categories of the bound majorant (built at the first epoch).
    categories: Vec<Category>,
    /// Draws a frozen-part category and level by rate.
    sampler: FrozenSampler,
    total_rate: f64,
    remainders: Vec<f64>,
    rng: Xoshiro256PlusPlus,
    time: f64,
    reference_temperature: f64,
    rescale: bool,
    /// The sums of the velocities at the current sync point, where the last epoch gathered
    /// them; `None` once anything else has changed the velocities.
    sync_sums: Option<SyncSums<D>>,
    accumulators: Accumulators<D>,
    /// Window sums are being accumulated (measurement, and the warm-up's balance checks).
    measuring: bool,
    /// The rule conserves energy for every pair ([`crate::EnskogCollision::is_elastic`]).
    elastic: bool,
    candidates: u64,
    collisions: u64,
    majorant_raises: u64,
}

impl<const D: usize, S: ShearState<D>> Esmc<D, SmoothInelastic, S>
where
    Dim<D>: Dimension,
{
    /// A solver for `mixture` in the state `shear` with the smooth inelastic rule, one replica
    /// (stream 0 of `config.seed`).
    pub fn new<M: Mixture<D> + ?Sized>(mixture: &M, shear: S, config: EsmcConfig) -> Result<Self> {
        Self::with_rule(mixture, shear, SmoothInelastic, config, 0)
    }
}

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// A solver with a user collision rule, on random stream `replica` of `config.seed`.
    pub fn with_rule<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        replica: u64,
    ) -> Result<Self> {
        Self::construct(mixture, shear, rule, config, replica, None)
    }

    /// [`Esmc::with_rule`], starting from the peculiar velocities `initial` (in species
    /// order, checked) where given, else from a Maxwellian draw.
    pub(super) fn construct<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        replica: u64,
        initial: Option<Vec<VecD<D>>>,
    ) -> Result<Self> {
        config.validate()?;
        let table = mixture.pair_table()?;
        let s = table.species();
        let n = config.particles;
        // Largest-remainder apportionment of N among the species.
        let mut counts: Vec<usize> = table
            .mole_fractions()
            .iter()
            .map(|x| (x * n as f64).floor() as usize)
            .collect();
        let mut missing = n - counts.iter().sum::<usize>();
        let mut order: Vec<usize> = (0..s).collect();
        order.sort_by(|&a, &b| {
            let ra = table.mole_fractions()[a] * n as f64 - counts[a] as f64;
            let rb = table.mole_fractions()[b] * n as f64 - counts[b] as f64;
            rb.total_cmp(&ra)
        });
        for &i in order.iter().cycle() {
            if missing == 0 {
                break;
            }
            counts[i] += 1;
            missing -= 1;
        }
        // No particle number gives an absent species its two particles.
        crate::mixture::require_every_species(table.mole_fractions())?;
        if counts.iter().any(|&c| c < 2) {
            return Err(Error::OutOfRange {
                name: "particles",
                value: n as f64,
                expected: "enough particles that every species has at least 2 (N >= 2/x_min)",
            });
        }
        let mut offsets = vec![0];
        for c in &counts {
            offsets.push(offsets.last().unwrap() + c);
        }
        let rescale = match config.temperature_control {
            crate::esmc::TemperatureControl::Auto => !S::SHEARED || shear.shear_rate() == 0.0,
            crate::esmc::TemperatureControl::Free => false,
            crate::esmc::TemperatureControl::Rescale => true,
        };
        // A user's velocities, checked, with their temperature.
        let given = initial
            .map(|v| builder::check_velocities::<D>(v, &counts, &offsets, &table))
            .transpose()?;
        let temperature = match (&given, config.initial_temperature) {
            (Some((_, t)), _) => *t,
            (None, Some(t)) => t,
            (None, None) if S::SHEARED && shear.shear_rate() != 0.0 => {
                let a1 = rough_steady_shear_rate::<D>(&table, 1.0);
                if a1 > 0.0 {
                    (shear.shear_rate() / a1).powi(2)
                } else {
                    1.0
                }
            }
            (None, None) => 1.0,
        };
        let mut rng = Xoshiro256PlusPlus::new(config.seed, replica);
        let drawn = given.is_none();
        let velocities = match given {
            Some((velocities, _)) => velocities,
            None => maxwellian::<D>(&mut rng, temperature, &counts, &offsets, &table),
        };
        rule.check_mixture(&table)?;
        let spins = if K::SPIN {
            let mut stream =
                Xoshiro256PlusPlus::new(crate::collision::spin_seed(config.seed), replica);
            let species = (0..counts.len()).flat_map(|i| core::iter::repeat_n(i, counts[i]));
            crate::collision::equipartition_spins::<D, _, _>(
                &rule,
                species,
                temperature,
                &mut stream,
            )
        } else {
            Vec::new()
        };
        let mut solver = Self {
            units: ReducedUnits::of(mixture),
            dilute: table.is_dilute(),
            rule,
            shear,
            config,
            spins,
            velocities,
            reference_time: 0.0,
            offsets,
            species_of_type: Vec::new(),
            speed_bounds: vec![0.0; s],
            bounds: EpochBounds::new(&counts),
            categories: Vec::new(),
            sampler: FrozenSampler::default(),
            total_rate: 0.0,
            remainders: Vec::new(),
            rng,
            time: 0.0,
            reference_temperature: temperature,
            rescale,
            sync_sums: None,
            accumulators: Accumulators::new(s, 0.0),
            measuring: false,
            elastic: false,
            candidates: 0,
            collisions: 0,
            majorant_raises: 0,
            table,
        };
        solver.elastic = crate::collision::is_elastic_for(&solver.rule, &solver.table);
        if drawn {
            // Restore the temperature exactly (a user's velocities are taken as they are).
            let t_now = Solver::temperature(&solver);
            let factor = (temperature / t_now).sqrt();
            solver.velocities.iter_mut().for_each(|v| *v *= factor);
        }
        for i in 0..s {
            for j in i..s {
                let pair = solver.table.pair(i, j);
                let (ni, nj) = (counts[i] as f64, counts[j] as f64);
                let pairs = if i == j {
                    ni * (ni - 1.0) / 2.0
                } else {
                    ni * nj
                };
                let chi = if solver.dilute { 1.0 } else { pair.chi };
                let kernel =
                    solver.table.number_density() / n as f64 * chi * pair.sigma.powi(D as i32 - 1);
                solver.species_of_type.push(PairType {
                    i,
                    j,
                    pairs,
                    kernel,
                    speed_bound: 0.0,
                    shift_bound: 0.0,
                    shift_scale: 0.0,
                    rate: 0.0,
                });
            }
        }
        solver.remainders = vec![0.0; solver.species_of_type.len()];
        Ok(solver)
    }

    /// The configuration.
    pub fn config(&self) -> &EsmcConfig {
        &self.config
    }

    /// The current shear state (its rate floats under [`TemperatureControl::Rescale`]).
    pub fn shear(&self) -> &S {
        &self.shear
    }

    /// The peculiar velocities at the current time, in species order
    /// ([`Esmc::species_counts`] particles of each species, one species after another): what
    /// [`crate::EsmcBuilder::velocities`] takes. During a step the stored velocities refer
    /// to a time of the step; between calls they are current.
    pub fn velocities(&self) -> &[VecD<D>] {
        debug_assert_eq!(self.reference_time, self.time);
        &self.velocities
    }

    /// The particles' spins, in the order of [`Esmc::velocities`]: empty unless the rule has
    /// [`EnskogCollision::SPIN`].
    pub fn spins(&self) -> &[Spin] {
        &self.spins
    }
    /// Replaces the spins, given in the order of [`Esmc::spins`], for example to start far
    /// from equipartition.
    ///
    /// Errors: [`Error::NotModelled`] for a rule without spins, [`Error::InitialState`] for
    /// a wrong count or a spin that is not finite.
    pub fn set_spins(&mut self, spins: &[Spin]) -> Result<()> {
        if !K::SPIN {
            return Err(Error::NotModelled {
                solver: "ESMC",
                what: "spins for a rule without them",
                fix: "use a rule with EnskogCollision::SPIN, such as RoughInelastic",
            });
        }
        crate::collision::check_spins(spins, self.velocities.len())?;
        self.spins.copy_from_slice(spins);
        Ok(())
    }

    /// Particles per species.
    pub fn species_counts(&self) -> Vec<usize> {
        self.offsets.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// Work counters since construction: candidates, collisions, majorant raises.
    pub fn counters(&self) -> RunCounters {
        RunCounters {
            candidates: self.candidates,
            collisions: self.collisions,
            majorant_raises: self.majorant_raises,
            ..RunCounters::default()
        }
    }

    /// Heap memory held per simulated particle, in bytes: velocity and speed bound
    /// of each particle (the fixed per-species and per-pair tables are not counted).
    pub fn memory_per_particle(&self) -> f64 {
        let n = self.velocities.len() as f64;
        let vectors = self.velocities.capacity() * core::mem::size_of::<VecD<D>>();
        let spins = self.spins.capacity() * core::mem::size_of::<Spin>();
        (vectors + spins + self.bounds.heap_bytes()) as f64 / n
    }

    /// The Maxwellian collision frequency per particle at temperature `t`:
    /// ν = (2/N) Σ_pairs M_ij (n/N) χ_ij σ_ij^(d−1) B_1 ⟨|g|⟩_ij, with
    /// ⟨|g|⟩ = √(2T/m_ij) Γ((d+1)/2)/Γ(d/2). Its inverse is the mean free time.
    pub fn collision_frequency(&self, t: f64) -> f64 {
        let b0 = Dim::<D>::hemisphere_moment(0);
        let mut total = 0.0;
        for ty in &self.species_of_type {
            let m = self.table.pair(ty.i, ty.j).reduced_mass;
            total += ty.pairs * ty.kernel * b0 * (2.0 * t / (core::f64::consts::PI * m)).sqrt();
        }
        2.0 * total / self.velocities.len() as f64
    }

    fn species_count(&self, i: usize) -> usize {
        self.offsets[i + 1] - self.offsets[i]
    }

    /// The mean free time at the current sync point.
    fn mean_free_time(&self) -> f64 {
        1.0 / self.collision_frequency(self.sync_temperature())
    }

    /// Candidates, collisions and majorant raises so far.
    fn work_counters(&self) -> [u64; 3] {
        [self.candidates, self.collisions, self.majorant_raises]
    }

    /// What was done since `start` (from [`Self::work_counters`]).
    fn stats_since(&self, start: [u64; 3]) -> StepStats {
        StepStats {
            time: self.time,
            candidates: self.candidates - start[0],
            collisions: self.collisions - start[1],
            majorant_raises: self.majorant_raises - start[2],
        }
    }

    /// A standard exponential variate: the waiting time of a unit-rate Poisson process.
    #[inline(always)]
    fn exponential(&mut self) -> f64 {
        Exp1.sample(&mut self.rng)
    }
}
