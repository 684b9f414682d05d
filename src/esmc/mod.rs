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

mod bounds;
mod config;
mod rng;

use bounds::{EpochBounds, FrozenSampler, Pick};
use rng::Xoshiro256PlusPlus;

pub use config::{EsmcConfig, Majorant, Observables, Scheme, TemperatureControl};

use std::time::Instant;

use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp1};

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
use crate::error::{Error, Result};
use crate::mixture::{Mixture, PairTable};
use crate::observe::{CollisionRecord, Observer, ReducedUnits, Rheology, Snapshot, WindowSample};
use crate::prefetch;
use crate::run::{Progress, RunCounters, RunLength, RunPlan, RunReport, Stage};
use crate::shear::{ShearState, UniformShear};
use crate::solver::{EsmcSolver, StepStats};

/// One unordered species pair (i ≤ j) of the candidate process.
#[derive(Debug, Clone, Copy)]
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

/// One proposal category of the bound majorant, with what [`Esmc::draw_frozen`] and
/// [`Esmc::resolve`] need to select a pair from it without further look-ups.
#[derive(Debug, Clone, Copy)]
struct Category {
    /// The velocity part's rate over the weight W = Σ c_k of `species`.
    coefficient: f64,
    /// The species drawn first: by bound in the velocity parts, uniformly in the
    /// shift part.
    species: usize,
    /// First storage index and particle count of `species` and of the other species, whose
    /// particle is drawn uniformly.
    offset: usize,
    count: usize,
    partner_offset: usize,
    partner_count: usize,
    /// Both particles are of one species (the partner is drawn among the others).
    same: bool,
    /// The first particle drawn is the pair's second (species j): the velocity part with
    /// the weighted particle from species j and the partner uniform in i.
    swapped: bool,
    ty: usize,
    /// A velocity part (the first particle by its bound, thinned by |g|/(b_k + b_ℓ)), or
    /// else the shift part (both uniform, σ̂ from the shift's law).
    velocity_part: bool,
}

impl Category {
    /// Whether every candidate drawn from `pick` of this category has its particles and its
    /// pair type in range: the pick's member positions lie in the category's species, whose
    /// range and the partners' lie among the `particles`, a partner other than the first
    /// exists, and the type is one of `types`. Members are storage indices of their own
    /// species (see [`EpochBounds::rebuild`]), so a member less the offset is below `count`.
    fn resolves_in_range(&self, pick: &Pick, particles: usize, types: usize) -> bool {
        let (start, end) = (
            pick.start as usize,
            pick.start as usize + pick.count as usize,
        );
        pick.count > 0
            && self.offset <= start
            && end <= self.offset + self.count
            && self.offset + self.count <= particles
            && self.partner_count > usize::from(self.same)
            && self.partner_offset + self.partner_count <= particles
            && self.ty < types
    }

    /// Pushes `pick` of this category with `weight` to `sampler`, asserting first that a
    /// pick the sampler keeps (a positive weight) [resolves in range](Self::resolves_in_range)
    /// of `(particles, types)`.
    fn push_checked(
        &self,
        sampler: &mut FrozenSampler,
        pick: Pick,
        weight: f64,
        (particles, types): (usize, usize),
    ) {
        if weight > 0.0 {
            assert!(self.resolves_in_range(&pick, particles, types));
        }
        sampler.push(pick, weight);
    }
}

/// A candidate of the bound majorant: its time, pair type and particles, and whether it
/// is of a velocity part (thinned by |g|/(b_k + b_ℓ)) or of the shift part.
///
/// Drawn from a pick that [`Category::resolves_in_range`], or from the excess part (which
/// checks its pair), its `k` and `l` are below the number of particles and its `ty` below
/// that of pair types: the candidate loop reads them without bounds checks.
#[derive(Debug, Clone, Copy, Default)]
struct Candidate {
    time: f64,
    ty: u32,
    k: u32,
    l: u32,
    velocity_part: bool,
}

/// A frozen-part candidate drawn but not yet resolved to its particles: the category, the
/// member position in the level groups, and the partner's random bits.
#[derive(Debug, Clone, Copy, Default)]
struct Drawn {
    time: f64,
    category: u32,
    position: u32,
    partner: u64,
}

/// How many frozen-part candidates are drawn ahead of the one being tested. A candidate is
/// drawn (and its member position requested from the cache) [`LOOKAHEAD`] candidates before its
/// test, resolved to its particles (and their velocities and bounds requested)
/// [`RESOLVE_AHEAD`] before it: two dependent cache misses, both off the critical path.
const LOOKAHEAD: usize = 8;
/// See [`LOOKAHEAD`].
const RESOLVE_AHEAD: usize = 4;

/// The state of one epoch's candidate loop of the bound majorant (`Esmc::bounds_step`).
struct BoundsLoop {
    /// The work counters at the epoch start.
    start: [u64; 3],
    /// The epoch's end.
    end: f64,
    /// The mean time between frozen candidates.
    mean_gap: f64,
    /// Frozen candidates drawn ahead, in a ring from `head`: the next [`RESOLVE_AHEAD`]
    /// are resolved to their pairs in `resolved`.
    drawn: [Drawn; LOOKAHEAD],
    resolved: [Candidate; LOOKAHEAD],
    /// The time of the last frozen candidate drawn.
    last: f64,
    head: usize,
    /// The excess part's clock: its rate, the time it last changed, and what is left of
    /// the standard exponential that ends its current waiting time, in units of the
    /// integrated rate. The next frozen candidate comes first unless the rate over the
    /// time to it uses that up: a product and a comparison, where a deadline in time would
    /// need a division after every collision, at the end of its chain of dependent
    /// operations.
    excess_rate: f64,
    excess_since: f64,
    excess_left: f64,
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

/// ⌊x n / 2^64⌋: an index below `n` from 64 random bits (Lemire's multiply; the bias is
/// below n/2^64).
#[inline(always)]
fn below(x: u64, n: usize) -> usize {
    ((u128::from(x) * n as u128) >> 64) as usize
}

/// A partner index uniform over the `n` particles of its species, from the uniform bits `x`:
/// for a pair of one species (`same`), uniform over the n − 1 others than `p`.
#[inline(always)]
fn uniform_partner(x: u64, p: usize, same: bool, n: usize) -> usize {
    // Without a branch: whether the pair is of one species changes from one candidate to
    // the next at random.
    let same = usize::from(same);
    let q = below(x, n - same);
    q + (same & usize::from(q >= p))
}

/// Measurement sums of the current window.
#[derive(Debug, Clone)]
struct Accumulators<const D: usize> {
    start: f64,
    kinetic: Vec<Tensor<D>>,
    collisional: Tensor<D>,
    energy_loss: f64,
    collisions: u64,
    shear_integral: f64,
    moments: Vec<[f64; 2]>,
    moment_samples: u64,
}

impl<const D: usize> Accumulators<D> {
    fn new(species: usize, start: f64) -> Self {
        Self {
            start,
            kinetic: vec![Tensor::ZERO; species],
            collisional: Tensor::ZERO,
            energy_loss: 0.0,
            collisions: 0,
            shear_integral: 0.0,
            moments: vec![[0.0; 2]; species],
            moment_samples: 0,
        }
    }
}

/// Sums of the velocities at a sync point, gathered while they are streamed to it: enough
/// for the temperature, the momentum and a finiteness check, and per species for the next
/// epoch's kinetic integral and the speed moments, without another pass.
#[derive(Debug, Clone)]
struct SyncSums<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Σ m V.
    momentum: VecD<D>,
    /// Σ m |V|².
    energy: f64,
    /// Per species Σ V⊗V and Σ |V|⁴, gathered only while measuring (empty otherwise).
    species: Vec<(Tensor<D>, f64)>,
}

/// Adds v's share to a species' moment sums (Σ V⊗V, Σ |V|⁴).
#[inline(always)]
fn add_moments<const D: usize>(sums: &mut (Tensor<D>, f64), v: VecD<D>)
where
    Dim<D>: Dimension,
{
    sums.0.add_outer(1.0, v, v);
    let v2 = v.length_squared();
    sums.1 += v2 * v2;
}

/// Largest shear strain a h of one exact-scheme epoch. With the species maximum the
/// velocities are held at the epoch's midpoint, so a candidate streams them by at most half
/// of it: a speed stretches by at most `shear_stretch(1/4)` < 1.13 over the epoch.
const MAX_EPOCH_STRAIN: f64 = 0.5;

/// Below this mean squared speed of the heaviest species, a freely cooling run stops with
/// [`Error::TemperatureUnderflow`]: products of two squared speeds would leave the normal
/// range of f64.
const SMALLEST_SQUARED_SPEED: f64 = 1e-140;

/// The shortest stretch, in epochs, that a stage measured in collisions per particle runs
/// to reach its target (see [`Esmc::run_stage`]).
const MIN_TAIL_EPOCH: f64 = 0.25;

/// The largest factor by which free streaming over a strain γ = a t can stretch a speed: the
/// operator norm |γ|/2 + √(1 + γ²/4) of V ↦ V − γ V_y x̂ (tighter than 1 + |γ|).
#[inline]
fn shear_stretch(strain: f64) -> f64 {
    let half = 0.5 * strain.abs();
    half + (1.0 + half * half).sqrt()
}

/// The largest squared speed |V(t)|² of a free flight whose velocity at the reference time
/// is `v`, over lags t in [`lags.0`, `lags.1`]. Streaming is affine in t, so |V(t)|² is a
/// convex quadratic and its largest value sits at one end of the interval. Without shear it
/// is |v|².
#[inline(always)]
fn flight_bound2<const D: usize, const SHEARED: bool, S: ShearState<D>>(
    shear: &S,
    v: VecD<D>,
    lags: (f64, f64),
) -> f64
where
    Dim<D>: Dimension,
{
    if SHEARED {
        // From lag 0 (a collision's new velocity, or an epoch start) the flight starts at v.
        let early = if lags.0 == 0.0 {
            v.length_squared()
        } else {
            shear.stream(v, lags.0).length_squared()
        };
        let late = shear.stream(v, lags.1).length_squared();
        larger(early, late)
    } else {
        v.length_squared()
    }
}

/// The exact time integral of Σ_k V_k⊗V_k over free flights of length τ under shear rate a,
/// from M = Σ_k V_k⊗V_k at their start. Streaming is S(t)V = V − a V_y t x̂, so the integral
/// is linear in V⊗V: τ M − (a τ²/2)(x̂⊗M_y + M_y⊗x̂) + a² M_yy τ³/3 x̂⊗x̂, M_y the row (and
/// column) y of M.
fn second_moment_flight<const D: usize>(second: &Tensor<D>, tau: f64, rate: f64) -> Tensor<D> {
    let mut flight = second.scaled(tau);
    if rate != 0.0 {
        let half = 0.5 * rate * tau * tau;
        for l in 0..D {
            flight.0[0][l] -= half * second.0[1][l];
            flight.0[l][0] -= half * second.0[l][1];
        }
        flight.0[0][0] += rate * rate * tau * tau * tau / 3.0 * second.0[1][1];
    }
    flight
}

/// What a velocity jump v → v′ at lag 0 of a free flight of length τ changes in the flight
/// integral m∫S(t)v ⊗ S(t)v dt, booked without its symmetrisation. With Δ = v′ − v and
/// Σ = v′ + v, v′⊗v′ − v⊗v is the symmetric part of Δ⊗Σ, and streaming is linear, so the
/// change is m times the symmetric part of ∫₀^τ S(t)Δ ⊗ S(t)Σ dt with S(t)V = V − a V_y t x̂:
/// τ Δ⊗Σ − (a τ²/2)(Δ_y x̂⊗Σ + Σ_y Δ⊗x̂) + a² Δ_y Σ_y τ³/3 x̂⊗x̂. One bilinear term replaces
/// the difference of two flights, at half the cost; the window takes the symmetric part.
#[inline(always)]
fn add_flight_change<const D: usize>(
    acc: &mut Tensor<D>,
    mass: f64,
    (before, after): (VecD<D>, VecD<D>),
    tau: f64,
    rate: f64,
    sheared: bool,
) where
    Dim<D>: Dimension,
{
    let jump = (after - before) * (mass * tau);
    let sum = after + before;
    acc.add_outer(1.0, jump, sum);
    if sheared {
        let half = 0.5 * rate * tau;
        let (jump_y, sum_y) = (half * jump[1], half * sum[1]);
        for l in 0..D {
            acc.0[0][l] -= jump_y * sum[l];
            acc.0[l][0] -= sum_y * jump[l];
        }
        acc.0[0][0] += jump_y * sum_y * (4.0 / 3.0);
    }
}

/// Enskog Simulation Monte Carlo solver for one replica.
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
    /// The measurement stage proper: observers are called.
    observing: bool,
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
        let temperature = match config.initial_temperature {
            Some(t) => t,
            None if S::SHEARED && shear.shear_rate() != 0.0 => {
                let a1 = rough_steady_shear_rate::<D>(&table, 1.0);
                if a1 > 0.0 {
                    (shear.shear_rate() / a1).powi(2)
                } else {
                    1.0
                }
            }
            None => 1.0,
        };
        let mut rng = Xoshiro256PlusPlus::new(config.seed, replica);
        let mut velocities = Vec::with_capacity(n);
        crate::huge_pages::advise(&mut velocities);
        for (&m, &count) in table.masses().iter().zip(&counts) {
            let width = (temperature / m).sqrt();
            for _ in 0..count {
                velocities.push(Dim::<D>::random_gaussian(&mut rng) * width);
            }
        }
        // Remove the total momentum, then restore the temperature exactly.
        let mut momentum = VecD::<D>::ZERO;
        let mut mass = 0.0;
        for i in 0..s {
            let m = table.masses()[i];
            for v in &velocities[offsets[i]..offsets[i + 1]] {
                momentum += *v * m;
                mass += m;
            }
        }
        let drift = momentum / mass;
        velocities.iter_mut().for_each(|v| *v -= drift);
        let mut solver = Self {
            units: ReducedUnits::of(mixture),
            dilute: table.is_dilute(),
            rule,
            shear,
            config,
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
            observing: false,
            candidates: 0,
            collisions: 0,
            majorant_raises: 0,
            table,
        };
        let t_now = solver.temperature();
        let factor = (temperature / t_now).sqrt();
        solver.velocities.iter_mut().for_each(|v| *v *= factor);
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
        (vectors + self.bounds.heap_bytes()) as f64 / n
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

    /// Recomputes speed bounds B_i from the (synchronised) population and the candidate
    /// rates for an epoch or step with speed growth factor `growth`.
    fn refresh_majorant(&mut self, growth: f64) {
        for i in 0..self.table.species() {
            let range = self.offsets[i]..self.offsets[i + 1];
            let max2 = self.velocities[range]
                .iter()
                .map(|v| v.length_squared())
                .fold(0.0f64, f64::max);
            self.speed_bounds[i] = max2.sqrt();
        }
        self.refresh_rates(growth);
    }

    fn refresh_rates(&mut self, growth: f64) {
        let b1 = Dim::<D>::hemisphere_moment(1);
        self.refresh_shift_bounds();
        let mut total = 0.0;
        for ty in &mut self.species_of_type {
            ty.speed_bound = (self.speed_bounds[ty.i] + self.speed_bounds[ty.j]) * growth;
            ty.rate = ty.pairs * ty.kernel * (b1 * ty.speed_bound + ty.shift_bound);
            total += ty.rate;
        }
        self.total_rate = total;
    }

    /// Particle k's velocity `lag` after the epoch start, streamed from its stored value
    /// without storing it: rejected candidates leave the population untouched.
    #[inline(always)]
    fn current_velocity<const SHEARED: bool>(&self, k: usize, lag: f64) -> VecD<D> {
        self.streamed::<SHEARED>(self.velocities[k], lag)
    }

    /// [`Self::current_velocity`] without a bounds check, for the candidate loop.
    ///
    /// # Safety
    ///
    /// `k` must be below the number of particles.
    #[inline(always)]
    unsafe fn current_velocity_unchecked<const SHEARED: bool>(
        &self,
        k: usize,
        lag: f64,
    ) -> VecD<D> {
        // SAFETY: the caller's precondition.
        let v = unsafe { *self.velocities.get_unchecked(k) };
        self.streamed::<SHEARED>(v, lag)
    }

    /// A stored velocity streamed by `lag` (unchanged without shear).
    #[inline(always)]
    fn streamed<const SHEARED: bool>(&self, v: VecD<D>, lag: f64) -> VecD<D> {
        if SHEARED {
            self.shear.stream(v, lag)
        } else {
            v
        }
    }

    /// Streams every stored velocity from the reference time to `t`, which becomes the
    /// reference. The kinetic tensor is not integrated here: [`Self::book_flights`]
    /// booked each flight up front.
    fn synchronise(&mut self, t: f64) {
        if S::SHEARED {
            let lag = t - self.reference_time;
            for v in &mut self.velocities {
                *v = self.shear.stream(*v, lag);
            }
        }
        self.reference_time = t;
    }

    /// Streams every stored velocity to `t`, which becomes the reference, and gathers their
    /// sums there.
    fn synchronise_with_sums(&mut self, t: f64) {
        let lag = t - self.reference_time;
        self.sync_sums = Some(self.gather_sums(lag));
        self.reference_time = t;
    }

    /// The sums of the stored velocities streamed by `lag` (stored so, under shear with
    /// `lag` ≠ 0).
    fn gather_sums(&mut self, lag: f64) -> SyncSums<D> {
        if self.measuring {
            self.gather::<true>(lag)
        } else {
            self.gather::<false>(lag)
        }
    }

    /// [`Self::gather_sums`], with the species' moment sums where `MOMENTS`: only a
    /// measurement uses them.
    fn gather<const MOMENTS: bool>(&mut self, lag: f64) -> SyncSums<D> {
        let stream = S::SHEARED && lag != 0.0;
        let mut momentum = VecD::<D>::ZERO;
        let mut energy = 0.0;
        let species_count = self.table.species();
        let mut species = Vec::with_capacity(if MOMENTS { species_count } else { 0 });
        for i in 0..species_count {
            let m = self.table.masses()[i];
            let (mut sum, mut sum2) = (VecD::<D>::ZERO, 0.0);
            let mut moments = (Tensor::ZERO, 0.0);
            for v in &mut self.velocities[self.offsets[i]..self.offsets[i + 1]] {
                if stream {
                    *v = self.shear.stream(*v, lag);
                }
                sum += *v;
                sum2 += v.length_squared();
                if MOMENTS {
                    add_moments(&mut moments, *v);
                }
            }
            momentum += sum * m;
            energy += sum2 * m;
            if MOMENTS {
                species.push(moments);
            }
        }
        SyncSums {
            momentum,
            energy,
            species,
        }
    }

    /// The temperature at the current sync point, from the gathered sums where they are
    /// valid.
    fn sync_temperature(&self) -> f64 {
        match &self.sync_sums {
            Some(sums) => sums.energy / (D as f64 * self.velocities.len() as f64),
            None => self.temperature(),
        }
    }

    /// Books the kinetic-tensor integral of every particle's free flight over `tau` from the
    /// species' Σ V⊗V at its start (`seconds`): the exact integral, or with sampled
    /// observables V⊗V weighted by `tau`. In the exact scheme this books the whole epoch at
    /// its start, and a collision later replaces the rest of its two flights (see
    /// [`Self::perform_collision`]), so the sum is exact.
    fn book_flights(&mut self, seconds: impl IntoIterator<Item = Tensor<D>>, tau: f64) {
        if !self.measuring || tau <= 0.0 {
            return;
        }
        let a = if S::SHEARED {
            self.shear.shear_rate()
        } else {
            0.0
        };
        for (i, second) in seconds.into_iter().enumerate() {
            let flight = if self.config.observables.exact_kinetic_integrals {
                second_moment_flight::<D>(&second, tau, a)
            } else {
                second.scaled(tau)
            };
            self.accumulators.kinetic[i] += flight.scaled(self.table.masses()[i]);
        }
    }

    /// Rescales to the reference temperature (constant-T formulation), at a sync point.
    ///
    /// The total momentum, zero at the start and conserved by collisions and streaming, is
    /// first set back to zero: rounding leaves a drift of order ε, and every rescaling
    /// amplifies it relative to the cooling peculiar motion by the factor the temperature
    /// fell, until after several hundred mean free times the whole population would move
    /// together and almost no candidate would collide.
    fn rescale_temperature(&mut self) {
        let (drift, energy, t) = self.take_drift_and_temperature();
        if !(t > 0.0 && t.is_finite()) {
            self.velocities.iter_mut().for_each(|v| *v -= drift);
            return;
        }
        let factor = (self.reference_temperature / t).sqrt();
        // Where a measurement uses them, the species' sums of the rescaled velocities come
        // with the rescaling.
        let species = if self.measuring {
            self.rescale_pass::<true>(drift, factor)
        } else {
            self.rescale_pass::<false>(drift, factor)
        };
        self.shear = self.shear.scaled(factor);
        self.sync_sums = Some(SyncSums {
            momentum: VecD::<D>::ZERO,
            energy: energy * factor * factor,
            species,
        });
    }

    /// The population's drift u = Σ m V / M, its energy about the drift Σ m |V − u|² and its
    /// temperature, from the closing pass's sums (taken) or from a pass now. Σ m |V − u|² =
    /// Σ m |V|² − M |u|², so removing the drift and rescaling then take one pass.
    fn take_drift_and_temperature(&mut self) -> (VecD<D>, f64, f64) {
        let mass: f64 = (0..self.table.species())
            .map(|i| self.table.masses()[i] * self.species_count(i) as f64)
            .sum();
        let sums = match self.sync_sums.take() {
            Some(sums) => sums,
            None => self.gather_sums(0.0),
        };
        let drift = sums.momentum / mass;
        let energy = sums.energy - mass * drift.length_squared();
        (
            drift,
            energy,
            energy / (D as f64 * self.velocities.len() as f64),
        )
    }

    /// Whether the temperature falls freely: no shear, and no rescaling.
    fn cools_freely(&self) -> bool {
        let sheared = S::SHEARED && self.shear.shear_rate() != 0.0;
        !sheared && !self.rescale
    }

    /// Free cooling: subtracts the drift of the total momentum, as the rescaling does.
    /// Round-off moves the centre of mass by some 1e-16 of the initial thermal speed, and
    /// once the temperature has fallen by 30 orders of magnitude that drift is as large as
    /// the thermal speeds. Fails with [`Error::TemperatureUnderflow`] before the squared
    /// speeds of the heaviest species approach the smallest normal number, where no collision
    /// could be resolved any more and a run in collisions per particle would never end.
    fn remove_free_cooling_drift(&mut self) -> Result<()> {
        let heaviest = self.table.masses().iter().copied().fold(0.0, f64::max);
        let (drift, energy, t) = self.take_drift_and_temperature();
        if t / heaviest < SMALLEST_SQUARED_SPEED {
            return Err(Error::TemperatureUnderflow {
                temperature: t,
                time: self.time,
            });
        }
        let species = if self.measuring {
            self.rescale_pass::<true>(drift, 1.0)
        } else {
            self.rescale_pass::<false>(drift, 1.0)
        };
        self.sync_sums = Some(SyncSums {
            momentum: VecD::<D>::ZERO,
            energy,
            species,
        });
        Ok(())
    }

    /// Sets every velocity V to (V − `drift`) `factor`; where `MOMENTS`, returns the
    /// species' Σ V⊗V and Σ |V|⁴ of the new velocities (else nothing).
    fn rescale_pass<const MOMENTS: bool>(
        &mut self,
        drift: VecD<D>,
        factor: f64,
    ) -> Vec<(Tensor<D>, f64)> {
        let species_count = self.table.species();
        let mut species = Vec::with_capacity(if MOMENTS { species_count } else { 0 });
        for i in 0..species_count {
            let mut moments = (Tensor::ZERO, 0.0);
            for v in &mut self.velocities[self.offsets[i]..self.offsets[i + 1]] {
                *v = (*v - drift) * factor;
                if MOMENTS {
                    add_moments(&mut moments, *v);
                }
            }
            if MOMENTS {
                species.push(moments);
            }
        }
        species
    }

    /// Samples the species' second and fourth speed moments from their sums at a sync point.
    fn record_moments(&mut self, sums: &SyncSums<D>) {
        if !self.measuring || !self.config.observables.velocity_moments {
            return;
        }
        for (i, (second, fourth)) in sums.species.iter().enumerate() {
            let count = self.species_count(i) as f64;
            self.accumulators.moments[i][0] += second.trace() / count;
            self.accumulators.moments[i][1] += fourth / count;
        }
        self.accumulators.moment_samples += 1;
    }

    /// One candidate of type `ty` between particles k and ℓ whose velocities are at the
    /// current time; returns true if it collided. `SHIFT` is whether the kernel carries the
    /// Enskog contact shift.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn try_candidate<const SHIFT: bool, O: Observer<D>>(
        &mut self,
        ty: usize,
        k: usize,
        l: usize,
        vk: VecD<D>,
        vl: VecD<D>,
        (lag, rest): (f64, f64),
        observer: &mut O,
    ) -> bool {
        let pt = self.species_of_type[ty];
        let b1 = Dim::<D>::hemisphere_moment(1);
        let g = vk - vl;
        let g2 = g.length_squared();
        let gabs = g2.sqrt();
        debug_assert!(
            gabs <= pt.speed_bound * (1.0 + 1e-9) + 1e-300,
            "majorant violated: |g| = {gabs} > {}",
            pt.speed_bound
        );
        let proposal = b1 * gabs + pt.shift_bound;
        let bound = b1 * pt.speed_bound + pt.shift_bound;
        if self.rng.random::<f64>() * bound >= proposal {
            return false;
        }
        let (n, s) = if SHIFT {
            let n = if self.rng.random::<f64>() * proposal < b1 * gabs {
                Dim::<D>::random_cosine_weighted(g / gabs, &mut self.rng)
            } else {
                Dim::<D>::random_shear_weighted(-pt.shift_scale, &mut self.rng)
            };
            let Some(s) = self.thin_shifted(pt.shift_scale, n, n.dot(g)) else {
                return false;
            };
            (n, s)
        } else {
            let n = Dim::<D>::random_cosine_weighted(g / gabs, &mut self.rng);
            let s = n.dot(g);
            if s <= 0.0 {
                return false;
            }
            (n, s)
        };
        self.perform_collision::<SHIFT, O>(ty, (k, vk), (l, vl), n, s, (lag, rest), observer);
        // A collision can raise an individual peculiar speed above the species bound; the
        // bound is then raised (and counted) so the majorant stays valid. The bounds are of
        // the stored velocities (at the reference time), which the epoch's growth factor
        // covers for every candidate time.
        let (sk, sl) = (
            self.velocities[k].length_squared(),
            self.velocities[l].length_squared(),
        );
        let (bi, bj) = (self.speed_bounds[pt.i], self.speed_bounds[pt.j]);
        if sk > bi * bi || sl > bj * bj {
            self.speed_bounds[pt.i] = bi.max(sk.sqrt());
            self.speed_bounds[pt.j] = self.speed_bounds[pt.j].max(sl.sqrt());
            self.majorant_raises += 1;
        }
        true
    }

    /// The approach speed s = σ̂·g − a σ_ij σ̂_x σ̂_y of a candidate with the contact shift
    /// (`shift_scale` = a σ_ij, `ng` = σ̂·g), if it survives the thinning by s over the
    /// proposal density (σ̂·g)⁺ + (−a σ_ij σ̂_x σ̂_y)⁺ of the velocity and shift parts.
    #[inline(always)]
    fn thin_shifted(&mut self, shift_scale: f64, n: VecD<D>, ng: f64) -> Option<f64> {
        let shift = -shift_scale * n[0] * n[1];
        let s = ng + shift;
        if s <= 0.0 || self.rng.random::<f64>() * (larger(ng, 0.0) + larger(shift, 0.0)) >= s {
            None
        } else {
            Some(s)
        }
    }

    /// Applies the collision rule to the pair (k, ℓ) of type `ty`, whose velocities at the
    /// current time are given, with contact normal `n` and approach speed `s`, and records
    /// it; returns the new velocities at the current time. `lag` is the time since the
    /// epoch start (the new velocities are stored streamed back by it), `rest` the time to
    /// the end of the epoch, over which the flights booked with the old velocities are
    /// replaced by the new ones.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn perform_collision<const SHIFT: bool, O: Observer<D>>(
        &mut self,
        ty: usize,
        (k, vk): (usize, VecD<D>),
        (l, vl): (usize, VecD<D>),
        n: VecD<D>,
        s: f64,
        (lag, rest): (f64, f64),
        observer: &mut O,
    ) -> (VecD<D>, VecD<D>) {
        let pt = self.species_of_type[ty];
        let pair = *self.table.pair(pt.i, pt.j);
        let out = self.rule.collide::<D>(&pair, vk, vl, n, s);
        if S::SHEARED {
            self.velocities[k] = self.shear.stream(out.v1, -lag);
            self.velocities[l] = self.shear.stream(out.v2, -lag);
        } else {
            self.velocities[k] = out.v1;
            self.velocities[l] = out.v2;
        }
        if self.measuring && rest > 0.0 && self.config.observables.exact_kinetic_integrals {
            let a = self.shear.shear_rate();
            for (species, mass, jump) in [
                (pt.i, pair.mass_i, (vk, out.v1)),
                (pt.j, pair.mass_j, (vl, out.v2)),
            ] {
                let kinetic = &mut self.accumulators.kinetic[species];
                add_flight_change::<D>(kinetic, mass, jump, rest, a, S::SHEARED);
            }
        }
        self.collisions += 1;
        if self.measuring {
            let acc = &mut self.accumulators;
            acc.collisions += 1;
            acc.energy_loss += out.energy_loss;
            if SHIFT || !self.dilute {
                acc.collisional
                    .add_outer(pair.sigma * out.normal_impulse, n, n);
            }
            if self.observing && observer.wants_collisions() {
                observer.collision(&CollisionRecord {
                    time: self.time,
                    k,
                    l,
                    species_k: pt.i,
                    species_l: pt.j,
                    normal: n,
                    normal_speed: s,
                    impulse: out.normal_impulse,
                    energy_loss: out.energy_loss,
                });
            }
        }
        (out.v1, out.v2)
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

    /// The shift part's bounds for the current shear rate: the shift −a σ_ij σ̂_x σ̂_y of
    /// the approach speed is at most |a| σ_ij (−sgn(a) σ̂_x σ̂_y)⁺, whose integral over
    /// directions is Q_d |a| σ_ij (zero without the Enskog shift). Bounding it by its
    /// largest value |a| σ_ij/2 in every direction instead would propose S_d/(2 Q_d) = 3π/2
    /// (3D) or π (2D) times as many shift candidates.
    fn refresh_shift_bounds(&mut self) {
        if !S::SHEARED || self.dilute {
            return;
        }
        let a = self.shear.shear_rate();
        for ty in &mut self.species_of_type {
            let sigma = self.table.pair(ty.i, ty.j).sigma;
            ty.shift_scale = a * sigma;
            ty.shift_bound = Dim::<D>::SHEAR_MOMENT * a.abs() * sigma;
        }
    }

    /// Picks a pair type by its rate.
    #[inline]
    fn pick_type(&mut self) -> usize {
        if self.species_of_type.len() == 1 {
            return 0;
        }
        let mut target = self.rng.random::<f64>() * self.total_rate;
        let last = self.species_of_type.len() - 1;
        for (q, t) in self.species_of_type.iter().enumerate() {
            if target < t.rate {
                return q;
            }
            target -= t.rate;
        }
        last
    }

    /// The proposal categories of the bound majorant, built once: for each pair type the
    /// velocity part with the weighted particle drawn from species i, from species j (i ≠ j
    /// only), and under Enskog shear the shift part.
    fn build_categories(&mut self) {
        let b1 = Dim::<D>::hemisphere_moment(1);
        let shifted = S::SHEARED && !self.dilute;
        self.categories.clear();
        for (ty, pt) in self.species_of_type.iter().enumerate() {
            let (oi, oj) = (self.offsets[pt.i], self.offsets[pt.j]);
            let (ni, nj) = (self.offsets[pt.i + 1] - oi, self.offsets[pt.j + 1] - oj);
            let same = pt.i == pt.j;
            // Σ_pairs (c_k + c_ℓ) = N_j W_i + N_i W_j, or (N_i − 1) W_i for i = j.
            let (side_i, side_j) = if same {
                (ni as f64 - 1.0, 0.0)
            } else {
                (nj as f64, ni as f64)
            };
            let from_i = Category {
                coefficient: pt.kernel * b1 * side_i,
                species: pt.i,
                offset: oi,
                count: ni,
                partner_offset: oj,
                partner_count: nj,
                same,
                swapped: false,
                ty,
                velocity_part: true,
            };
            self.categories.push(from_i);
            if !same {
                self.categories.push(Category {
                    coefficient: pt.kernel * b1 * side_j,
                    species: pt.j,
                    offset: oj,
                    count: nj,
                    partner_offset: oi,
                    partner_count: ni,
                    swapped: true,
                    velocity_part: true,
                    ..from_i
                });
            }
            if shifted {
                self.categories.push(Category {
                    coefficient: 0.0,
                    velocity_part: false,
                    ..from_i
                });
            }
        }
        // Per species, the sum of the coefficients of the velocity parts that draw it by
        // weight: the excess rate is Σ_i coefficient_i Σ_(k∈i) E_k.
        let mut coefficients = vec![0.0; self.table.species()];
        for c in self.categories.iter().filter(|c| c.velocity_part) {
            coefficients[c.species] += c.coefficient;
        }
        self.bounds.set_excess_coefficients(&coefficients);
    }

    /// The frozen part's sampler and total rate for the epoch. A velocity part has rate
    /// kernel · B_1 · (N_j W_i or N_i W_j), W_i = Σ_(k∈i) F_k, split over the levels of
    /// species i by their weights; the shift part has rate M_ij · kernel · Q_d |a| σ_ij (set
    /// at the epoch start by [`Self::refresh_shift_bounds`]) over uniform first particles.
    ///
    /// Every pick it lets the sampler draw is checked to resolve to particles in range
    /// ([`Category::resolves_in_range`]): the candidate loop reads them without bounds
    /// checks.
    #[inline]
    fn refresh_category_rates(&mut self) {
        self.sampler.clear();
        let range = (self.velocities.len(), self.species_of_type.len());
        for (c, cat) in self.categories.iter().enumerate() {
            let category = c as u32;
            if cat.velocity_part {
                for (start, count, weight) in self.bounds.levels(cat.species) {
                    let pick = Pick {
                        category,
                        start,
                        count,
                    };
                    cat.push_checked(&mut self.sampler, pick, cat.coefficient * weight, range);
                }
            } else {
                let ty = &self.species_of_type[cat.ty];
                // The member list is a permutation of the species, so a uniform member
                // of all of it is a uniform particle, drawn the same way as a level's.
                let pick = Pick {
                    category,
                    start: cat.offset as u32,
                    count: cat.count as u32,
                };
                let weight = ty.pairs * ty.kernel * ty.shift_bound;
                cat.push_checked(&mut self.sampler, pick, weight, range);
            }
        }
        self.sampler.build();
        self.total_rate = self.sampler.total();
    }

    /// The pair (k, ℓ) of category `cat` whose first particle, of `cat.species`, has index
    /// `p` in its species, and whose partner comes from the random bits `x`.
    #[inline(always)]
    fn pair_of(cat: &Category, p: usize, x: u64, time: f64) -> Candidate {
        let q = uniform_partner(x, p, cat.same, cat.partner_count);
        let (first, second) = (cat.offset + p, cat.partner_offset + q);
        let (k, l) = if cat.swapped {
            (second, first)
        } else {
            (first, second)
        };
        Candidate {
            time,
            ty: cat.ty as u32,
            k: k as u32,
            l: l as u32,
            velocity_part: cat.velocity_part,
        }
    }

    /// Draws a candidate of the frozen part at `time`: a category and level by their
    /// frozen rate, then a member of the level uniformly (for the shift part a member of the
    /// whole species) and its partner uniformly. It depends on nothing a collision
    /// changes. The member is read when the candidate is resolved ([`Self::resolve`]); its
    /// memory is requested from the cache now.
    #[inline(always)]
    ///
    /// Only called while the frozen part's rate is positive, so the sampler holds a pick.
    fn draw_frozen(&mut self, time: f64) -> Drawn {
        // SAFETY: the frozen rate is the sampler's total, positive by the precondition.
        let pick = unsafe { self.sampler.sample(self.rng.next_u64()) };
        // SAFETY: a pick holds the index of the category it was pushed for, and the
        // categories do not change once built.
        let cat = unsafe { self.categories.get_unchecked(pick.category as usize) };
        let partner = self.rng.next_u64();
        // The partner's index takes the high word of its bits times the partner count; the
        // low word is uniform given it, and draws the member.
        let choices = cat.partner_count - usize::from(cat.same);
        let spare = (u128::from(partner) * choices as u128) as u64;
        let position = pick.start as usize + below(spare, pick.count as usize);
        // SAFETY: the pick resolves in range, and the position is below its end.
        prefetch::line(unsafe { self.bounds.member_slot_unchecked(position) });
        Drawn {
            time,
            category: pick.category,
            position: position as u32,
            partner,
        }
    }

    /// The candidate pair of a drawn frozen-part candidate, with its memory requested from
    /// the cache.
    #[inline(always)]
    fn resolve(&self, drawn: &Drawn) -> Candidate {
        // SAFETY: as in `draw_frozen`, which drew the category and the position.
        let cat = unsafe { self.categories.get_unchecked(drawn.category as usize) };
        let p = unsafe { self.bounds.member_unchecked(drawn.position as usize) } - cat.offset;
        let candidate = Self::pair_of(cat, p, drawn.partner, drawn.time);
        self.prefetch(&candidate);
        candidate
    }

    /// A candidate of the excess part at `time`, whose rate `rate` must be positive: a
    /// velocity category by its excess rate, one particle with probability ∝ E_k and its
    /// partner uniformly. `None` where the rate is only the rounding of its running sums
    /// (every excess of the epoch gone again): such a candidate proposes no pair.
    #[inline]
    fn excess_candidate(&mut self, time: f64, rate: f64) -> Option<Candidate> {
        let mut target = self.rng.random::<f64>() * rate;
        let mut chosen = None;
        for (c, cat) in self.categories.iter().enumerate() {
            if !cat.velocity_part {
                continue;
            }
            let w = cat.coefficient * self.bounds.excess_weight(cat.species);
            if w > 0.0 {
                chosen = Some(c);
                if target < w {
                    break;
                }
                target -= w;
            }
        }
        let cat = self.categories[chosen?];
        let rng = &mut self.rng;
        let k = self.bounds.sample_excess(cat.species, || rng.next_u64())?;
        let candidate = Self::pair_of(&cat, k - cat.offset, self.rng.next_u64(), time);
        // The loop reads the pair without bounds checks (see `Candidate`); this part is
        // rare enough to check it.
        let n = self.velocities.len() as u32;
        assert!(candidate.k < n && candidate.l < n);
        assert!((candidate.ty as usize) < self.species_of_type.len());
        Some(candidate)
    }

    /// A standard exponential variate: the waiting time of a unit-rate Poisson process.
    #[inline(always)]
    fn exponential(&mut self) -> f64 {
        Exp1.sample(&mut self.rng)
    }

    /// Hints the cache to load what testing `candidate` reads.
    #[inline(always)]
    fn prefetch(&self, candidate: &Candidate) {
        let (k, l) = (candidate.k as usize, candidate.l as usize);
        // SAFETY: a candidate's particles are in range (see `Candidate`).
        unsafe {
            prefetch::object(self.velocities.get_unchecked(k));
            prefetch::object(self.velocities.get_unchecked(l));
            // A bound (16 bytes, aligned to 16) never straddles two cache lines, so its
            // first byte's line is all of it.
            prefetch::line(self.bounds.get_unchecked(k));
            prefetch::line(self.bounds.get_unchecked(l));
        }
    }

    /// Starts an epoch of the exact scheme with per-particle bounds, ending at `end`: the
    /// frozen bounds, level groups and alias table, and the first candidates drawn ahead.
    fn begin_bounds_epoch<const SHEARED: bool>(&mut self, end: f64) -> BoundsLoop {
        let start = self.work_counters();
        // Each particle's frozen bound is the largest speed of its own free flight over the
        // epoch, from the stored velocity at the reference time: the first and the last
        // candidate times bracket every lag.
        let lags = (self.time - self.reference_time, end - self.reference_time);
        for i in 0..self.table.species() {
            let range = self.offsets[i]..self.offsets[i + 1];
            let shear = self.shear;
            self.bounds.rebuild(i, &self.velocities[range], |v| {
                flight_bound2::<D, SHEARED, S>(&shear, v, lags)
            });
        }
        self.refresh_shift_bounds();
        if self.categories.is_empty() {
            self.build_categories();
        }
        self.refresh_category_rates();
        let mean_gap = 1.0 / self.total_rate;
        let mut drawn = [Drawn::default(); LOOKAHEAD];
        let mut resolved = [Candidate::default(); LOOKAHEAD];
        let mut last = self.time;
        if self.total_rate > 0.0 {
            for slot in &mut drawn {
                last += self.exponential() * mean_gap;
                *slot = self.draw_frozen(last);
            }
            for a in 0..RESOLVE_AHEAD {
                resolved[a] = self.resolve(&drawn[a]);
            }
        } else {
            // No frozen candidates (every particle at rest): only the excess part proposes.
            resolved[0].time = f64::INFINITY;
        }
        BoundsLoop {
            start,
            end,
            mean_gap,
            drawn,
            resolved,
            last,
            head: 0,
            excess_rate: 0.0,
            excess_since: self.time,
            excess_left: self.exponential(),
        }
    }

    /// One arrival of the epoch's candidate loop ([`Self::begin_bounds_epoch`]): a frozen or
    /// excess candidate, tested and, if accepted, collided. False once the epoch's end is
    /// reached.
    #[inline(always)]
    fn bounds_step<const SHEARED: bool, const SHIFT: bool, O: Observer<D>>(
        &mut self,
        st: &mut BoundsLoop,
        observer: &mut O,
    ) -> bool {
        let end = st.end;
        let mean_gap = st.mean_gap;
        let frozen_next = st.resolved[st.head].time;
        // Without frozen candidates the time is infinite, and 0 × ∞ is NaN: no arrival.
        let from_excess = st.excess_rate * (frozen_next - st.excess_since) >= st.excess_left;
        let candidate = if from_excess {
            // The arrival time, which rounding could put a few ulps after the frozen
            // candidate's.
            let arrival = smaller(
                st.excess_since + larger(st.excess_left, 0.0) / st.excess_rate,
                frozen_next,
            );
            if arrival >= end {
                return false;
            }
            // The waiting time is used up; the next one is a fresh exponential.
            st.excess_since = arrival;
            st.excess_left = self.exponential();
            let Some(candidate) = self.excess_candidate(arrival, st.excess_rate) else {
                return true;
            };
            candidate
        } else {
            let candidate = st.resolved[st.head];
            if candidate.time >= end {
                return false;
            }
            let later = (st.head + RESOLVE_AHEAD) % LOOKAHEAD;
            st.resolved[later] = self.resolve(&st.drawn[later]);
            st.last += self.exponential() * mean_gap;
            st.drawn[st.head] = self.draw_frozen(st.last);
            st.head = (st.head + 1) % LOOKAHEAD;
            candidate
        };
        let next = candidate.time;
        self.time = next;
        self.candidates += 1;
        let (ty, k, l) = (
            candidate.ty as usize,
            candidate.k as usize,
            candidate.l as usize,
        );
        // SAFETY: a candidate's type and particles are in range (see `Candidate`).
        let pt = unsafe { *self.species_of_type.get_unchecked(ty) };
        let lag = next - self.reference_time;
        let (vk, vl) = unsafe {
            (
                self.current_velocity_unchecked::<SHEARED>(k, lag),
                self.current_velocity_unchecked::<SHEARED>(l, lag),
            )
        };
        let g = vk - vl;
        let (n, s) = if !SHIFT || candidate.velocity_part {
            // SAFETY: as above.
            let bound =
                unsafe { self.bounds.get_unchecked(k).total + self.bounds.get_unchecked(l).total };
            let g2 = g.length_squared();
            debug_assert!(
                g2.sqrt() <= bound * (1.0 + 1e-9),
                "bound majorant violated: |g| = {} > {bound}",
                g2.sqrt()
            );
            // u b < |g| compared squared: the test need not wait for the square root,
            // which only an accepted candidate needs.
            let threshold = self.rng.random::<f64>() * bound;
            if threshold * threshold >= g2 {
                return true;
            }
            // σ̂ = w/|w|, with w = A/|w| the approach speed's velocity part and
            // B/|w|² its shift. The shift's thinning of `thin_shifted`, multiplied
            // through by |w|², needs no division: s|w|² = A|w| + B > 0 and
            // u (A⁺|w| + B⁺) < A|w| + B.
            let (w, length, length2) =
                Dim::<D>::random_cosine_weighted_unnormalised(g, g2.sqrt(), g2, &mut self.rng);
            let a = w.dot(g);
            let b = if SHIFT {
                -pt.shift_scale * w[0] * w[1]
            } else {
                0.0
            };
            let scaled = a * length + b;
            // A NaN comes from a non-finite velocity, which the epoch reports.
            if scaled.is_nan() || scaled <= 0.0 {
                return true;
            }
            if SHIFT
                && self.rng.random::<f64>() * (larger(a, 0.0) * length + larger(b, 0.0)) >= scaled
            {
                return true;
            }
            // 1/|w|² runs beside the square root, not after it: the collision and the
            // bounds after it form one long chain of dependent operations.
            let inverse2 = 1.0 / length2;
            (w * (length * inverse2), scaled * inverse2)
        } else {
            let n = Dim::<D>::random_shear_weighted(-pt.shift_scale, &mut self.rng);
            let Some(s) = self.thin_shifted(pt.shift_scale, n, n.dot(g)) else {
                return true;
            };
            (n, s)
        };
        let lags = (lag, end - next);
        let (new_k, new_l) =
            self.perform_collision::<SHIFT, O>(ty, (k, vk), (l, vl), n, s, lags, observer);
        // The new velocities only need to be bounded for the rest of the epoch. They are
        // bounded from their values now, not from the stored ones streamed back: the
        // bound ends a long chain of dependent operations, and the two differ only by
        // the rounding of two streams, within the bounds' margin.
        let rest = (0.0, end - next);
        let (bk, bl) = (
            flight_bound2::<D, SHEARED, S>(&self.shear, new_k, rest),
            flight_bound2::<D, SHEARED, S>(&self.shear, new_l, rest),
        );
        // SAFETY: the species of a pair type, and a candidate's particles (see
        // `Candidate`), are in range.
        let ((raised_k, change_k), (raised_l, change_l)) = unsafe {
            (
                self.bounds.set_unchecked(pt.i, k, bk),
                self.bounds.set_unchecked(pt.j, l, bl),
            )
        };
        self.majorant_raises += u64::from(raised_k | raised_l);
        // The clock spends what the old rate used up to now; the rest waits at the new
        // rate (exact for a Poisson process with piecewise-constant rate). The rate is
        // a running sum in the loop's own variable.
        st.excess_left -= st.excess_rate * (next - st.excess_since);
        st.excess_since = next;
        st.excess_rate += change_k + change_l;
        true
    }

    /// Ends the epoch begun by [`Self::begin_bounds_epoch`]: the closing pass at its end.
    fn finish_bounds_epoch(&mut self, st: &BoundsLoop) -> StepStats {
        self.synchronise_with_sums(st.end);
        self.time = st.end;
        self.stats_since(st.start)
    }

    /// The exact scheme with per-particle speed bounds: a candidate pair is proposed with
    /// rate ∝ b_k + b_ℓ and thinned by |g|/(b_k + b_ℓ); directions follow the cosine law, and
    /// under Enskog shear a part with directions ∝ (−a σ̂_x σ̂_y)⁺ bounds the contact shift.
    ///
    /// The frozen part (and the shift part), whose rates are fixed for the epoch, is drawn
    /// [`LOOKAHEAD`] candidates ahead, their particles prefetched; the excess part runs as a
    /// second Poisson process whose rate changes at collisions. Its clock holds what is left
    /// of a standard exponential in units of the integrated rate, which each collision
    /// spends at the old rate: exact for a Poisson process with piecewise-constant rate.
    ///
    /// The loop is a function of its own: kept out of the epoch's driver, it compiles to
    /// faster code in 3D (bit-identical results; `docs/performance.md`).
    #[inline(never)]
    fn exact_bounds_until<const SHEARED: bool, const SHIFT: bool, O: Observer<D>>(
        &mut self,
        end: f64,
        observer: &mut O,
    ) -> StepStats {
        let mut st = self.begin_bounds_epoch::<SHEARED>(end);
        while self.bounds_step::<SHEARED, SHIFT, O>(&mut st, observer) {}
        self.finish_bounds_epoch(&st)
    }

    /// Picks a pair type by rate and two distinct particles of it.
    #[inline]
    fn pick_pair(&mut self) -> (usize, usize, usize) {
        let ty = self.pick_type();
        let (k, l) = self.pick_partners(ty);
        (ty, k, l)
    }

    /// Two distinct particles, uniformly, of the species of pair type `ty`.
    #[inline]
    fn pick_partners(&mut self, ty: usize) -> (usize, usize) {
        let pt = self.species_of_type[ty];
        let ni = self.species_count(pt.i);
        let k = self.offsets[pt.i] + self.rng.random_range(0..ni);
        let l = if pt.i == pt.j {
            let mut l = self.offsets[pt.i] + self.rng.random_range(0..ni - 1);
            if l >= k {
                l += 1;
            }
            l
        } else {
            self.offsets[pt.j] + self.rng.random_range(0..self.species_count(pt.j))
        };
        (k, l)
    }

    /// The exact scheme up to `end`: candidates as a Poisson process of rate Λ, lazy
    /// streaming of the two particles each candidate touches.
    fn exact_until<const SHEARED: bool, const SHIFT: bool, O: Observer<D>>(
        &mut self,
        end: f64,
        growth: f64,
        observer: &mut O,
    ) -> StepStats {
        let start = self.work_counters();
        loop {
            let next = self.time + self.exponential() / self.total_rate;
            if next >= end {
                break;
            }
            self.time = next;
            self.candidates += 1;
            let (ty, k, l) = self.pick_pair();
            let lag = next - self.reference_time;
            let vk = self.current_velocity::<SHEARED>(k, lag);
            let vl = self.current_velocity::<SHEARED>(l, lag);
            let raises = self.majorant_raises;
            self.try_candidate::<SHIFT, O>(ty, k, l, vk, vl, (lag, end - next), observer);
            if self.majorant_raises != raises {
                self.refresh_rates(growth);
            }
        }
        let t_end = end;
        self.synchronise(t_end);
        self.time = t_end;
        self.stats_since(start)
    }

    /// Streams every particle over `tau` (stepped scheme), integrating the kinetic tensor
    /// from the species' Σ V⊗V gathered on the way.
    fn stream_all(&mut self, tau: f64) {
        let mut seconds = Vec::with_capacity(if self.measuring {
            self.table.species()
        } else {
            0
        });
        for i in 0..self.table.species() {
            let mut second = Tensor::ZERO;
            for v in &mut self.velocities[self.offsets[i]..self.offsets[i + 1]] {
                if self.measuring {
                    second.add_outer(1.0, *v, *v);
                }
                if S::SHEARED {
                    *v = self.shear.stream(*v, tau);
                }
            }
            if self.measuring {
                seconds.push(second);
            }
        }
        self.book_flights(seconds, tau);
        if self.measuring {
            self.accumulators.shear_integral += self.shear.shear_rate() * tau;
        }
    }

    /// One Strang step of length `dt`: half stream, collisions (NTC candidate counts with
    /// carried remainders), half stream.
    fn stepped<const SHIFT: bool, O: Observer<D>>(
        &mut self,
        dt: f64,
        observer: &mut O,
    ) -> StepStats {
        let start = self.work_counters();
        self.stream_all(0.5 * dt);
        self.time += 0.5 * dt;
        self.refresh_majorant(1.0);
        for ty in 0..self.species_of_type.len() {
            let expected = self.species_of_type[ty].rate * dt + self.remainders[ty];
            let count = expected.floor();
            self.remainders[ty] = expected - count;
            for _ in 0..count as u64 {
                self.candidates += 1;
                let (k, l) = self.pick_partners(ty);
                let (vk, vl) = (self.velocities[k], self.velocities[l]);
                let raises = self.majorant_raises;
                // Collisions sit at the step's midpoint; the second half-stream integrates
                // the new velocities, so nothing is booked ahead (rest = 0).
                self.try_candidate::<SHIFT, O>(ty, k, l, vk, vl, (0.0, 0.0), observer);
                if self.majorant_raises != raises {
                    // The bound must hold for the rest of this step's candidates.
                    self.refresh_rates(1.0);
                }
            }
        }
        self.stream_all(0.5 * dt);
        self.time += 0.5 * dt;
        self.reference_time = self.time;
        self.stats_since(start)
    }

    /// Advances by one epoch (exact) or one step (stepped), but not beyond `limit`.
    fn advance_bounded<O: Observer<D>>(
        &mut self,
        limit: f64,
        observer: &mut O,
    ) -> Result<StepStats> {
        if self.rescale {
            self.rescale_temperature();
        } else if self.cools_freely() {
            self.remove_free_cooling_drift()?;
        }
        let tau_mf = self.mean_free_time();
        if !(tau_mf.is_finite() && tau_mf > 0.0) {
            return Err(Error::NonFinite {
                quantity: "mean free time",
                time: self.time,
            });
        }
        // What follows changes the velocities; only the bound majorant's epoch gathers the
        // sums again. A measurement uses the species' moment sums here (the speed moments,
        // and the exact scheme's kinetic integral): the closing pass or the rescaling
        // gathered them, or one pass does now.
        let sums = self.sync_sums.take();
        let needs_moments =
            self.config.observables.velocity_moments || matches!(self.config.scheme, Scheme::Exact);
        let start_sums = match sums {
            Some(sums) if !sums.species.is_empty() => Some(sums),
            _ if self.measuring && needs_moments => Some(self.gather::<true>(0.0)),
            sums => sums,
        };
        if let Some(sums) = &start_sums {
            self.record_moments(sums);
        }
        let shift = S::SHEARED && !self.dilute;
        let stats = match self.config.scheme {
            Scheme::Exact => {
                // Under shear the epoch is also capped at a strain of 1/2, so the speed
                // stretch factor of the majorant stays below 1.13 however large a* is.
                let mut h = self.config.epoch * tau_mf;
                if S::SHEARED && self.shear.shear_rate() != 0.0 {
                    h = h.min(MAX_EPOCH_STRAIN / self.shear.shear_rate().abs());
                }
                // The span to the limit is cut into equal epochs, none longer than h: an
                // epoch costs passes over the particles however short it is, so a span of
                // 1.1 h takes two epochs of 0.55 h and not one of h and one of 0.1 h.
                let span = limit - self.time;
                if span <= h {
                    h = span;
                } else if span.is_finite() {
                    h = span / (span / h).ceil();
                }
                let end = self.time + h;
                let start = self.time;
                if let Some(sums) = &start_sums {
                    self.book_flights(sums.species.iter().map(|&(second, _)| second), h);
                }
                // With the species maximum under shear the velocities are held at the epoch's
                // midpoint: a candidate streams them by at most h/2 either way. The bound
                // majorant bounds each flight from wherever the velocities are held.
                let growth = if S::SHEARED {
                    shear_stretch(0.5 * self.shear.shear_rate() * h)
                } else {
                    1.0
                };
                if self.config.majorant == Majorant::SpeciesMaximum {
                    if S::SHEARED {
                        self.synchronise(start + 0.5 * h);
                    }
                    self.refresh_majorant(growth);
                }
                let stats = match (self.config.majorant, S::SHEARED, shift) {
                    (Majorant::ParticleBounds, true, true) => {
                        self.exact_bounds_until::<true, true, O>(end, observer)
                    }
                    (Majorant::ParticleBounds, true, false) => {
                        self.exact_bounds_until::<true, false, O>(end, observer)
                    }
                    (Majorant::ParticleBounds, false, _) => {
                        self.exact_bounds_until::<false, false, O>(end, observer)
                    }
                    (Majorant::SpeciesMaximum, true, true) => {
                        self.exact_until::<true, true, O>(end, growth, observer)
                    }
                    (Majorant::SpeciesMaximum, true, false) => {
                        self.exact_until::<true, false, O>(end, growth, observer)
                    }
                    (Majorant::SpeciesMaximum, false, _) => {
                        self.exact_until::<false, false, O>(end, growth, observer)
                    }
                };
                if self.measuring {
                    self.accumulators.shear_integral += self.shear.shear_rate() * (end - start);
                }
                stats
            }
            Scheme::Stepped { dt } => {
                let step = (dt * tau_mf).min(limit - self.time);
                if shift || !self.dilute {
                    self.stepped::<true, O>(step, observer)
                } else {
                    self.stepped::<false, O>(step, observer)
                }
            }
        };
        let finite = match &self.sync_sums {
            // A non-finite velocity makes its sums non-finite.
            Some(sums) => sums.energy.is_finite() && sums.momentum.is_finite(),
            None => self.velocities.iter().all(|v| v.is_finite()),
        };
        if !finite {
            return Err(Error::NonFinite {
                quantity: "velocity",
                time: self.time,
            });
        }
        Ok(stats)
    }

    fn begin_window(&mut self) {
        self.accumulators = Accumulators::new(self.table.species(), self.time);
        self.measuring = true;
    }

    fn close_window(&mut self) -> WindowSample<D> {
        let acc = &self.accumulators;
        let duration = self.time - acc.start;
        let n = self.velocities.len() as f64;
        let volume = n / self.table.number_density();
        let norm = 1.0 / (volume * duration);
        let mut kinetic = Tensor::ZERO;
        for t in &acc.kinetic {
            kinetic += *t;
        }
        // The collisions book their flight changes unsymmetrised (`add_flight_change`).
        let kinetic = (kinetic + kinetic.transpose()).scaled(0.5);
        let species = self.table.species();
        let samples = acc.moment_samples.max(1) as f64;
        WindowSample {
            duration,
            shear_rate: acc.shear_integral / duration,
            number_density: self.table.number_density(),
            mole_fractions: (0..species)
                .map(|i| self.species_count(i) as f64 / n)
                .collect(),
            pressure: crate::observe::PressureTensor {
                kinetic: kinetic.scaled(norm),
                collisional: acc.collisional.scaled(norm),
            },
            partial_temperatures: (0..species)
                .map(|i| {
                    acc.kinetic[i].trace() / (D as f64 * self.species_count(i) as f64 * duration)
                })
                .collect(),
            cooling_power: acc.energy_loss * norm,
            speed_moments: if acc.moment_samples > 0 {
                acc.moments
                    .iter()
                    .map(|m| [m[0] / samples, m[1] / samples])
                    .collect()
            } else {
                Vec::new()
            },
            collision_frequency: 2.0 * acc.collisions as f64 / (n * duration),
        }
    }

    fn collisions_per_particle(&self) -> f64 {
        2.0 * self.collisions as f64 / self.velocities.len() as f64
    }

    /// Runs one stage up to `length` from now, in `chunks` pieces; calls `each` after each
    /// piece. Returns false if the stop flag ended it.
    fn run_stage<O: Observer<D>>(
        &mut self,
        length: RunLength,
        chunks: usize,
        plan: &RunPlan,
        stage: Stage,
        observer: &mut O,
        mut each: impl FnMut(&mut Self, &mut O) -> Result<()>,
    ) -> Result<bool> {
        let start_time = self.time;
        let start_c = self.collisions_per_particle();
        for chunk in 1..=chunks {
            let fraction = chunk as f64 / chunks as f64;
            match length {
                RunLength::Time(total) => {
                    let target = start_time + total * fraction;
                    while self.time < target * (1.0 - 1e-14) - 1e-300 {
                        self.advance_bounded(target, observer)?;
                    }
                }
                RunLength::CollisionsPerParticle(total) => {
                    let target = start_c + total * fraction;
                    while self.collisions_per_particle() < target {
                        // Clip the epoch at the expected time of the target, so a stage cut
                        // into many pieces still ends each piece close to its share. A piece
                        // that falls short by less than a quarter epoch overshoots instead:
                        // every epoch costs a pass over the particles, however short.
                        let remaining = target - self.collisions_per_particle();
                        let nu = self.collision_frequency(self.sync_temperature());
                        let shortest = MIN_TAIL_EPOCH * self.config.epoch;
                        let limit = self.time + remaining.max(shortest) / nu;
                        self.advance_bounded(limit, observer)?;
                    }
                }
            }
            each(self, observer)?;
            plan.report(&Progress {
                stage,
                fraction,
                time: self.time,
                collisions: self.collisions,
                temperature: self.temperature(),
            });
            if plan.stop.is_stopped() {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Fails with [`Error::NotSteady`] when the energy balance of Eq. (2) is still off at the
    /// end of the warm-up: when the mean of heating/cooling − 1 over its last quarter exceeds
    /// the tolerance plus three standard errors. The temperature then drifts at the relative
    /// rate ζ · (heating/cooling − 1).
    fn check_steady(&self, history: &[(f64, f64)]) -> Result<()> {
        let quarter = (history.len() / 4).max(2).min(history.len());
        let last = &history[history.len() - quarter..];
        if last.iter().any(|p| !p.1.is_finite()) {
            return Err(Error::NotSteady {
                time: self.time,
                rate: f64::MAX,
            });
        }
        let m = last.len() as f64;
        let mean = last.iter().map(|p| p.1).sum::<f64>() / m;
        let var = last.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0);
        if mean.abs() > self.config.steady_tolerance + 3.0 * (var / m).sqrt() {
            return Err(Error::NotSteady {
                time: self.time,
                rate: mean * last[last.len() - 1].0,
            });
        }
        Ok(())
    }

    /// Runs `config.replicas` independent replicas of this solver's set-up (streams
    /// 0..replicas of the seed), in parallel when the `rayon` feature is on, and combines
    /// them: the error bars come from the scatter of the replica averages. The same seed and
    /// replica count give the same numbers bit for bit, whatever the thread count.
    pub fn run_replicas<M: Mixture<D> + Sync + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EsmcConfig,
        plan: &RunPlan,
    ) -> Result<RunReport<D>>
    where
        K: Send + Sync,
        S: Send + Sync,
    {
        // Zero replicas would otherwise reach the combination with nothing to combine, and
        // fail there without naming the parameter.
        config.validate()?;
        let replicas = config.replicas;
        let started = std::time::Instant::now();
        let run_one = |r: usize| -> Result<RunReport<D>> {
            let mut solver = Self::with_rule(mixture, shear, rule.clone(), config, r as u64)?;
            solver.run(plan, &mut ())
        };
        #[cfg(feature = "rayon")]
        let reports: Vec<Result<RunReport<D>>> = {
            use rayon::prelude::*;
            (0..replicas).into_par_iter().map(run_one).collect()
        };
        #[cfg(not(feature = "rayon"))]
        let reports: Vec<Result<RunReport<D>>> = (0..replicas).map(run_one).collect();
        let reports: Vec<RunReport<D>> = reports.into_iter().collect::<Result<_>>()?;
        // With more replicas than threads the slowest replica is not the wall time: split
        // the measured wall time between the stages in proportion to the replicas' own.
        let (warm, measure) = reports.iter().fold((0.0, 0.0), |(w, m), r| {
            (
                w + r.counters.warm_up_seconds,
                m + r.counters.measure_seconds,
            )
        });
        let wall = started.elapsed().as_secs_f64();
        let mut combined = combine_replicas(&ReducedUnits::of(mixture), reports)?;
        if warm + measure > 0.0 {
            combined.counters.warm_up_seconds = wall * warm / (warm + measure);
            combined.counters.measure_seconds = wall * measure / (warm + measure);
        }
        Ok(combined)
    }
}

/// Combines independent replica reports: one duration-weighted sample per replica, errors
/// from their scatter; counters add up (wall times are the slowest replica's, the wall time
/// of replicas that ran side by side; [`Esmc::run_replicas`] replaces them by the measured
/// wall time of the whole run).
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

/// Rough cooling rate and shear viscosity at temperature `t` of an equivalent one-component
/// fluid (mole-fraction averages of m, σ, α and χ): the Maxwellian ζ and the dilute
/// first-Sonine viscosity divided by χ. Only for initial guesses and error messages.
fn rough_transport<const D: usize>(table: &PairTable, t: f64) -> (f64, f64)
where
    Dim<D>: Dimension,
{
    let s = table.species();
    let x = table.mole_fractions();
    let (mut m, mut sigma, mut alpha, mut chi) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..s {
        m += x[i] * table.masses()[i];
        sigma += x[i] * table.diameters()[i];
        for j in 0..s {
            let p = table.pair(i, j);
            alpha += x[i] * x[j] * p.alpha;
            chi += x[i] * x[j] * if table.is_dilute() { 1.0 } else { p.chi };
        }
    }
    let d = D as f64;
    let n = table.number_density();
    // K_d = π^((d−1)/2)/Γ(d/2) = B_0/√π.
    let k_d = Dim::<D>::hemisphere_moment(0) / core::f64::consts::PI.sqrt();
    let area = sigma.powi(D as i32 - 1);
    let zeta = 2.0 / d * k_d * chi * (1.0 - alpha * alpha) * n * area * (t / m).sqrt();
    let eta = (d + 2.0) * (m * t).sqrt() / (8.0 * k_d * area) / chi;
    (zeta, eta)
}

/// The shear rate at which [`rough_transport`] balances a² η = (d/2) n T ζ at temperature t.
fn rough_steady_shear_rate<const D: usize>(table: &PairTable, t: f64) -> f64
where
    Dim<D>: Dimension,
{
    let (zeta, eta) = rough_transport::<D>(table, t);
    (0.5 * D as f64 * table.number_density() * t * zeta / eta).sqrt()
}

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> EsmcSolver<D> for Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    fn advance(&mut self) -> Result<StepStats> {
        self.advance_bounded(f64::INFINITY, &mut ())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn temperature(&self) -> f64 {
        let n = self.velocities.len() as f64;
        let mut sum = 0.0;
        for i in 0..self.table.species() {
            let m = self.table.masses()[i];
            sum += m * self.velocities[self.offsets[i]..self.offsets[i + 1]]
                .iter()
                .map(|v| v.length_squared())
                .sum::<f64>();
        }
        sum / (D as f64 * n)
    }

    fn snapshot(&self) -> Snapshot<'_, D> {
        Snapshot {
            time: self.time,
            shear_rate: self.shear.shear_rate(),
            velocities: &self.velocities,
            species_offsets: &self.offsets,
            positions: None,
        }
    }

    fn run<O: Observer<D>>(&mut self, plan: &RunPlan, observer: &mut O) -> Result<RunReport<D>> {
        plan.validate()?;
        let s = self.table.species();
        let elastic = (0..s).all(|i| (0..s).all(|j| self.table.pair(i, j).alpha == 1.0));
        if plan.require_steady && S::SHEARED && self.shear.shear_rate() != 0.0 && elastic {
            // Elastic particles under shear only heat, at the relative rate
            // 2 a² η/(d n T) > 0: there is no steady state.
            let t = self.temperature();
            let (_, eta) = rough_transport::<D>(&self.table, t);
            let a = self.shear.shear_rate();
            let rate = 2.0 * a * a * eta / (D as f64 * self.table.number_density() * t);
            return Err(Error::NotSteady {
                time: self.time,
                rate,
            });
        }
        let started = Instant::now();
        let mut history = Vec::new();
        let warm_chunks = 20;
        let accelerate = S::SHEARED && self.shear.shear_rate() != 0.0;
        self.begin_window();
        let finished = self.run_stage(
            plan.warm_up,
            warm_chunks,
            plan,
            Stage::WarmUp,
            observer,
            |me, _| {
                let sample = me.close_window();
                // A chunk whose target an earlier epoch already passed is empty: it holds
                // no balance to test.
                if sample.duration <= 0.0 {
                    me.begin_window();
                    return Ok(());
                }
                if accelerate && history.len() < warm_chunks / 2 && sample.cooling_power > 0.0 {
                    // Newton-like jump towards the steady temperature: with the shear rate
                    // fixed, heating −a P_xy ∝ a²√T and cooling ∝ T^(3/2) near the
                    // Newtonian regime, so the balance sits near T · heating/cooling; far
                    // above it P_xy saturates and the jump undershoots, so repeated jumps
                    // converge from either side. Rescaling V by λ is the same jump.
                    let heating = -sample.shear_rate * sample.pressure.shear_stress();
                    let ratio = (heating / sample.cooling_power).clamp(0.01, 100.0);
                    if ratio.is_finite() {
                        let lambda = ratio.sqrt();
                        me.velocities.iter_mut().for_each(|v| *v *= lambda);
                        me.sync_sums = None;
                        if me.rescale {
                            me.reference_temperature *= ratio;
                        }
                    }
                }
                let heating = -sample.shear_rate * sample.pressure.shear_stress();
                let imbalance = if sample.cooling_power > 0.0 {
                    heating / sample.cooling_power - 1.0
                } else {
                    f64::INFINITY
                };
                history.push((sample.cooling_rate(), imbalance));
                me.begin_window();
                Ok(())
            },
        )?;
        self.measuring = false;
        let warm_up_seconds = started.elapsed().as_secs_f64();
        if finished && plan.require_steady && S::SHEARED {
            self.check_steady(&history)?;
        }
        let measure_started = Instant::now();
        let mut windows = Vec::with_capacity(plan.windows);
        let mut stopped = !finished;
        if finished {
            self.begin_window();
            self.observing = true;
            let completed = self.run_stage(
                plan.measure,
                plan.windows,
                plan,
                Stage::Measure,
                observer,
                |me, obs| {
                    // An epoch can pass several short windows' targets at once (a long
                    // `EsmcConfig::epoch`, or more windows than collisions): the windows it
                    // leaves empty carry no time and nothing to average.
                    let window = me.close_window();
                    if window.duration > 0.0 {
                        windows.push(window);
                        obs.sample(&me.snapshot());
                    }
                    me.begin_window();
                    Ok(())
                },
            )?;
            stopped = !completed;
        }
        self.measuring = false;
        self.observing = false;
        if windows.is_empty() {
            return Err(Error::TooFewSamples {
                what: "ESMC measurement windows",
                needed: 1,
                found: 0,
            });
        }
        if self.cools_freely() {
            // Free cooling: the windows scaled to the initial temperature form the stationary
            // series of the scaled cooling state (`WindowSample::scaled_to_temperature`), the
            // same for every replica.
            for w in &mut windows {
                *w = w.scaled_to_temperature(self.reference_temperature);
            }
        }
        let rheology = Rheology::from_series(&self.units, &[&windows])?;
        let all: Vec<(f64, &WindowSample<D>)> = windows.iter().map(|w| (w.duration, w)).collect();
        let mean = WindowSample::weighted_average(&all);
        Ok(RunReport {
            rheology,
            reduced_pressure_tensor: mean
                .pressure
                .scaled(1.0 / (mean.number_density * mean.temperature())),
            windows,
            counters: RunCounters {
                candidates: self.candidates,
                collisions: self.collisions,
                majorant_raises: self.majorant_raises,
                warm_up_seconds,
                measure_seconds: measure_started.elapsed().as_secs_f64(),
            },
            stopped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// The once-per-epoch check that lets the candidate loop skip its bounds checks refuses
    /// every pick that could resolve outside the particles or the pair types.
    #[test]
    fn a_pick_resolves_in_range_only_within_its_species() {
        // Species 0 holds particles 0..4, species 1 the one particle 4.
        let cat = Category {
            coefficient: 1.0,
            species: 0,
            offset: 0,
            count: 4,
            partner_offset: 4,
            partner_count: 1,
            same: false,
            swapped: false,
            ty: 1,
            velocity_part: true,
        };
        let pick = |start, count| Pick {
            category: 0,
            start,
            count,
        };
        assert!(cat.resolves_in_range(&pick(0, 4), 5, 3));
        assert!(cat.resolves_in_range(&pick(2, 1), 5, 3));
        // Beyond the species, empty, beyond the particles, or an unknown type.
        assert!(!cat.resolves_in_range(&pick(3, 2), 5, 3));
        assert!(!cat.resolves_in_range(&pick(1, 0), 5, 3));
        assert!(!cat.resolves_in_range(&pick(0, 4), 4, 3));
        assert!(!cat.resolves_in_range(&pick(0, 4), 5, 1));
        // A pair within a species of one particle has no partner.
        let alone = Category {
            species: 1,
            offset: 4,
            count: 1,
            partner_offset: 4,
            partner_count: 1,
            same: true,
            ..cat
        };
        assert!(!alone.resolves_in_range(&pick(4, 1), 5, 3));
    }

    /// The bilinear flight change, symmetrised, is the difference of the two flights it
    /// replaces, with and without shear.
    #[test]
    fn flight_change_is_the_difference_of_two_flights() {
        let (before, after) = (DVec3::new(0.3, -1.2, 0.7), DVec3::new(-0.9, 0.4, 1.1));
        let (mass, tau) = (2.5, 0.37);
        for (rate, sheared) in [(0.0, false), (1.3, true), (-0.6, true)] {
            let flight =
                |v: DVec3| second_moment_flight::<3>(&Tensor::outer(v, v), tau, rate).scaled(mass);
            let difference = flight(after) - flight(before);
            let mut change = Tensor::<3>::ZERO;
            add_flight_change::<3>(&mut change, mass, (before, after), tau, rate, sheared);
            let change = (change + change.transpose()).scaled(0.5);
            for k in 0..3 {
                for l in 0..3 {
                    let (a, b) = (change.get(k, l), difference.get(k, l));
                    assert!((a - b).abs() < 1e-13, "({k}, {l}): {a} against {b}");
                }
            }
        }
    }
}
