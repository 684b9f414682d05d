//! Parameter sweeps: many state points by several methods, run in parallel, written point by
//! point to CSV and JSON lines, resumable, shardable across a cluster job array.
//!
//! A [`Sweep`] is a list of binary-mixture [`StatePoint`]s (d, φ, α_ij, m_1/m_2, σ_1/σ_2,
//! x_1, shear rate, Boltzmann flag) times a list of [`MethodSpec`]s (ESMC, event-driven MD,
//! Grad's dilute theory, Navier–Stokes Enskog theory, each with its run settings). Every
//! combination is a task with an index (method-major: all points of the first method, then
//! all points of the second, ...), a key (method label and state point, see
//! [`Sweep::task_key`]) and a seed derived from the sweep seed and the key, so a point rerun
//! alone ([`Sweep::run_task`]) gives the same numbers bit for bit, whatever else the sweep
//! holds and in whatever order the points run.
//!
//! ```no_run
//! use granular_rheology::sweep::{EsmcSettings, MethodSpec, StatePoint, Sweep, SweepFiles};
//!
//! // The paper's Fig. 1: 2D, φ = 0.05, α = 0.9, x1 = 1/2, equal sizes, m1/m2 from 1 to 10.
//! let base = StatePoint::new(2).packing_fraction(0.05).restitution(0.9);
//! let sweep = Sweep::new(2006)
//!     .points([1.0, 2.0, 4.0, 6.0, 8.0, 10.0].map(|m| base.mass_ratio(m)))
//!     .method(MethodSpec::grad())
//!     .method(MethodSpec::esmc(EsmcSettings::quick()));
//! let summary = sweep.runner().run(&SweepFiles::in_dir("out", "fig1"))?;
//! println!("{summary}");
//! # Ok::<(), granular_rheology::Error>(())
//! ```
//!
//! # Output
//!
//! Each finished point is appended at once to both files and flushed:
//! - `STEM.jsonl`: one JSON object per line ([`SweepRecord::to_json`]) with `fingerprint`,
//!   `index`, `key`, `label`, `method`, `seed`, `point` (`dim`, `phi`, `alpha11`, `alpha22`,
//!   `alpha12`, `mass_ratio`, `size_ratio`, `x1`, `shear_rate`, `boltzmann`), `rheology`
//!   (`shear_rate`, then `mu`, `theta`, `pi`, `reduced_shear_rate`, `t1_t2`, `t_over_t` (per
//!   species), `p_over_nt`, `zeta_reduced`, `normal_stress_1`, `normal_stress_2`, `a2` (per
//!   species), `energy_balance`, each `{"mean", "stderr", "samples"}` or `null` where it does
//!   not apply), `error` (the message of a failed point, else `null`), `cost` (`candidates`,
//!   `collisions`, `majorant_raises`, `warm_up_seconds`, `measure_seconds`; `null` for theory)
//!   and `version`. Floats are written in shortest round-trip form, so they read back bit for
//!   bit; infinite or undefined values (the error of a single replica) are the strings `"inf"`,
//!   `"-inf"` and `"NaN"`. `pandas.read_json(path, lines=True)` reads the file.
//! - `STEM.csv`: the same, flat, one row per point with `NAME` and `NAME_err` columns
//!   ([`SweepRecord::csv_header`]). The JSON lines are the reference: on resume the CSV is
//!   rewritten from them.
//!
//! The order of the lines is the order the points finished. [`merge`] writes them sorted by
//! index.
//!
//! # Resuming
//!
//! Run the same sweep into the same files again and the points already in the JSON-lines file
//! are skipped; an interrupted last line (a killed job) is dropped and its point run again. A
//! [`StopFlag`] ([`SweepRunner::stop_flag`]) ends a sweep early: no new point starts, running
//! simulations stop at their next window boundary and are discarded (a partial measurement is
//! not a result), and the finished ones are kept. A point that failed (say, a run that is not
//! steady) is recorded with its error and not retried; delete its line to retry it.
//!
//! # The fingerprint
//!
//! [`Sweep::fingerprint`] hashes the whole description (points, methods with every setting,
//! seed) and is written in every record. Resuming into a file holding another fingerprint, or
//! merging files of different fingerprints, fails with [`Error::SweepMismatch`], so results of
//! different descriptions cannot mix. Changing any setting therefore starts a new sweep: write
//! it to a fresh folder. The hash also covers what a setting cannot show: the random stream of
//! ESMC's exact scheme (its scheme label), and whether freely cooling tasks (MD, or ESMC with
//! [`TemperatureControl::Free`], at zero shear) are estimated from windows scaled to one
//! temperature, as they are since the raw windows were found to bias the cooling rate.
//!
//! # Parallelism
//!
//! Points run in parallel on one rayon pool (the global one, or [`SweepRunner::threads`]
//! threads). ESMC runs its replicas on the same pool, so the two levels share the threads
//! instead of multiplying them: the machine is never oversubscribed, and a sweep of a few
//! many-replica points still uses every core. Results do not depend on the thread count.
//! Without the `rayon` feature points run one after another.
//!
//! # Sharding on a cluster
//!
//! [`SweepRunner::shard`]`(k, n)` runs only the tasks with `index % n == k`. Give every shard
//! its own files ([`SweepFiles::shard`]), then [`merge`] them. Method-major indices spread
//! each method's points evenly over the shards. Build once, then start the binary (concurrent
//! `cargo run`s would queue on the build lock). With SLURM, a job array of 8 tasks, each on
//! its cores:
//!
//! ```text
//! cargo build --release --example sweep
//! sbatch --array=0-7 --cpus-per-task=16 --wrap \
//!     'target/release/examples/sweep --shard $SLURM_ARRAY_TASK_ID/8 --threads $SLURM_CPUS_PER_TASK --out results'
//! # once every task has finished:
//! target/release/examples/sweep --out results --merge results/fig1-shard-*-of-8.jsonl
//! ```
//!
//! With GNU parallel, 4 shards on one 16-core host (give each shard its share of the cores,
//! or every shard starts a pool as large as the machine), or across hosts with
//! `--sshloginfile`:
//!
//! ```text
//! parallel -j 4 target/release/examples/sweep --shard {}/4 --threads 4 --out results ::: 0 1 2 3
//! target/release/examples/sweep --out results --merge results/fig1-shard-*-of-4.jsonl
//! ```
//!
//! A shard that was killed (time limit) resumes when it is submitted again.

mod json;
mod record;

pub use record::SweepRecord;

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use crate::collision::SmoothInelastic;
use crate::dim::{Dim, Dimension};
use crate::edmd::{Edmd, EdmdConfig, QueueKind};
use crate::error::{Error, Result};
use crate::esmc::{Esmc, EsmcConfig, Majorant, Observables, Scheme, TemperatureControl};
use crate::mixture::DiscreteMixture;
use crate::observe::Rheology;
use crate::run::{RunCounters, RunLength, RunPlan, StopFlag};
use crate::shear::{HomogeneousCooling, ShearState, UniformShear};
use crate::solver::EventDrivenSolver;
use crate::theory;

/// One state point of a binary mixture under uniform shear flow (or, at zero shear rate, in
/// the homogeneous cooling state). Species 1 (index 0) sets the reduced units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatePoint {
    /// Dimension d: 2 (disks) or 3 (spheres).
    pub dimension: usize,
    /// Packing fraction φ.
    pub packing_fraction: f64,
    /// Restitution coefficients [α_11, α_22, α_12].
    pub restitution: [f64; 3],
    /// m_1/m_2.
    pub mass_ratio: f64,
    /// σ_1/σ_2.
    pub size_ratio: f64,
    /// Mole fraction x_1.
    pub mole_fraction: f64,
    /// Shear rate a; 0 gives the homogeneous cooling state.
    pub shear_rate: f64,
    /// The Boltzmann (dilute) limit: χ_ij = 1, no collisional transfer.
    pub boltzmann: bool,
}

impl StatePoint {
    /// The paper's defaults in `dimension` d: φ = 0.1, α = 0.9, m_1/m_2 = 1, σ_1/σ_2 = 1,
    /// x_1 = 1/2, a = 1, Enskog contact values.
    pub fn new(dimension: usize) -> Self {
        Self {
            dimension,
            packing_fraction: 0.1,
            restitution: [0.9; 3],
            mass_ratio: 1.0,
            size_ratio: 1.0,
            mole_fraction: 0.5,
            shear_rate: 1.0,
            boltzmann: false,
        }
    }
    /// Sets φ.
    pub fn packing_fraction(mut self, phi: f64) -> Self {
        self.packing_fraction = phi;
        self
    }
    /// Sets every α_ij to `alpha`.
    pub fn restitution(mut self, alpha: f64) -> Self {
        self.restitution = [alpha; 3];
        self
    }
    /// Sets α_11, α_22 and α_12.
    pub fn pair_restitution(mut self, alpha_11: f64, alpha_22: f64, alpha_12: f64) -> Self {
        self.restitution = [alpha_11, alpha_22, alpha_12];
        self
    }
    /// Sets m_1/m_2.
    pub fn mass_ratio(mut self, ratio: f64) -> Self {
        self.mass_ratio = ratio;
        self
    }
    /// Sets σ_1/σ_2.
    pub fn size_ratio(mut self, ratio: f64) -> Self {
        self.size_ratio = ratio;
        self
    }
    /// Sets x_1.
    pub fn mole_fraction(mut self, x1: f64) -> Self {
        self.mole_fraction = x1;
        self
    }
    /// Sets the shear rate (0: homogeneous cooling state).
    pub fn shear_rate(mut self, a: f64) -> Self {
        self.shear_rate = a;
        self
    }
    /// Sets the Boltzmann flag.
    pub fn boltzmann(mut self, dilute: bool) -> Self {
        self.boltzmann = dilute;
        self
    }

    /// The point's key, e.g. `d=2|phi=0.05|alpha=0.9/0.9/0.9|m1/m2=4.0|s1/s2=1.0|x1=0.5|a=1.0|enskog`.
    /// Floats are in shortest round-trip form, so different points have different keys.
    pub fn key(&self) -> String {
        let [a11, a22, a12] = self.restitution;
        format!(
            "d={}|phi={:?}|alpha={a11:?}/{a22:?}/{a12:?}|m1/m2={:?}|s1/s2={:?}|x1={:?}|a={:?}|{}",
            self.dimension,
            self.packing_fraction,
            self.mass_ratio,
            self.size_ratio,
            self.mole_fraction,
            self.shear_rate,
            if self.boltzmann {
                "boltzmann"
            } else {
                "enskog"
            }
        )
    }

    /// The mixture of this point (dimension `D` must equal [`StatePoint::dimension`]), with
    /// m_1 = σ_1 = 1.
    pub fn mixture<const D: usize>(&self) -> Result<DiscreteMixture<D>>
    where
        Dim<D>: Dimension,
    {
        let [a11, a22, a12] = self.restitution;
        let mut b = DiscreteMixture::<D>::binary()
            .mass_ratio(self.mass_ratio)
            .size_ratio(self.size_ratio)
            .mole_fraction(self.mole_fraction)
            .restitution_11(a11)
            .restitution_22(a22)
            .restitution_12(a12)
            .packing_fraction(self.packing_fraction);
        if self.boltzmann {
            b = b.boltzmann();
        }
        b.build()
    }
}

/// Warm-up, measurement and windows of a simulation, as in [`RunPlan`] without its callbacks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSettings {
    /// Unmeasured warm-up.
    pub warm_up: RunLength,
    /// Measurement.
    pub measure: RunLength,
    /// Measurement windows (at least 2).
    pub windows: usize,
    /// Whether a temperature still drifting after the warm-up is an error.
    pub require_steady: bool,
}

impl Default for RunSettings {
    /// [`RunPlan::steady_state`]: 100 collisions per particle of warm-up, 400 measured in 40
    /// windows, steadiness required.
    fn default() -> Self {
        let p = RunPlan::steady_state();
        Self {
            warm_up: p.warm_up,
            measure: p.measure,
            windows: p.windows,
            require_steady: p.require_steady,
        }
    }
}

impl RunSettings {
    /// Warm-up and measurement in collisions per particle, and the window count.
    pub fn collisions(warm_up: f64, measure: f64, windows: usize) -> Self {
        Self {
            warm_up: RunLength::CollisionsPerParticle(warm_up),
            measure: RunLength::CollisionsPerParticle(measure),
            windows,
            require_steady: true,
        }
    }
    /// The plan of a run, ending early when `stop` is set.
    pub fn plan(&self, stop: StopFlag) -> RunPlan {
        RunPlan {
            warm_up: self.warm_up,
            measure: self.measure,
            windows: self.windows,
            require_steady: self.require_steady,
            progress: None,
            stop,
        }
    }
}

/// ESMC settings of a sweep. The config's `seed` is replaced by each point's seed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EsmcSettings {
    /// Particles, replicas, scheme, majorant, temperature control.
    pub config: EsmcConfig,
    /// Run length.
    pub run: RunSettings,
}

impl EsmcSettings {
    /// A quick look (seconds per point): 2000 particles, 4 replicas, 50 collisions per
    /// particle of warm-up and 100 measured in 10 windows. Error bars of a few per cent.
    pub fn quick() -> Self {
        Self {
            config: EsmcConfig {
                particles: 2000,
                replicas: 4,
                ..EsmcConfig::default()
            },
            run: RunSettings::collisions(50.0, 100.0, 10),
        }
    }
}

impl EsmcSettings {
    /// The settings of a [`crate::Preset`]: its configuration and run length.
    pub fn preset(preset: crate::Preset) -> Self {
        Self {
            config: preset.esmc_config(),
            run: RunSettings::from(&preset.esmc_plan()),
        }
    }
}

impl MdSettings {
    /// The settings of a [`crate::Preset`]: its configuration and run length.
    pub fn preset(preset: crate::Preset) -> Self {
        Self {
            config: preset.md_config(),
            run: RunSettings::from(&preset.md_plan()),
        }
    }
}

impl From<&RunPlan> for RunSettings {
    /// The lengths of a plan, without its callback and stop flag.
    fn from(plan: &RunPlan) -> Self {
        Self {
            warm_up: plan.warm_up,
            measure: plan.measure,
            windows: plan.windows,
            require_steady: plan.require_steady,
        }
    }
}

/// Event-driven MD settings of a sweep. The config's `seed` is replaced by each point's seed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MdSettings {
    /// Particles, queue, collapse guard.
    pub config: EdmdConfig,
    /// Run length.
    pub run: RunSettings,
}

/// The four routes to a [`Rheology`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Enskog simulation Monte Carlo ([`Esmc::run_replicas`]).
    Esmc,
    /// Event-driven molecular dynamics ([`Edmd`]).
    Md,
    /// Grad's solution of the Boltzmann equation ([`theory::dilute_grad`]); at zero shear the
    /// dilute cooling state.
    Grad,
    /// The Navier–Stokes Chapman–Enskog solution ([`theory::navier_stokes_usf`]); at zero
    /// shear the Enskog cooling state.
    NavierStokes,
}

impl Method {
    /// `esmc`, `md`, `grad` or `navier-stokes`, as the `rheology` example spells them.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Esmc => "esmc",
            Method::Md => "md",
            Method::Grad => "grad",
            Method::NavierStokes => "navier-stokes",
        }
    }
    /// The inverse of [`Method::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        [Method::Esmc, Method::Md, Method::Grad, Method::NavierStokes]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// A method with its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum MethodSettings {
    /// ESMC.
    Esmc(EsmcSettings),
    /// Event-driven MD.
    Md(MdSettings),
    /// Grad's dilute theory.
    Grad,
    /// Navier–Stokes Enskog theory.
    NavierStokes,
}

impl MethodSettings {
    /// The method.
    pub fn method(&self) -> Method {
        match self {
            MethodSettings::Esmc(_) => Method::Esmc,
            MethodSettings::Md(_) => Method::Md,
            MethodSettings::Grad => Method::Grad,
            MethodSettings::NavierStokes => Method::NavierStokes,
        }
    }
}

/// A method of a sweep: a label (unique in the sweep, part of every key) and its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSpec {
    /// The label; by default the method's name. Give two runs of one method (say ESMC at two
    /// particle numbers) different labels.
    pub label: String,
    /// The method and its settings.
    pub settings: MethodSettings,
}

impl MethodSpec {
    /// ESMC with `settings`, labelled `esmc`.
    pub fn esmc(settings: EsmcSettings) -> Self {
        Self::from(MethodSettings::Esmc(settings))
    }
    /// Event-driven MD with `settings`, labelled `md`.
    pub fn md(settings: MdSettings) -> Self {
        Self::from(MethodSettings::Md(settings))
    }
    /// Grad's dilute theory, labelled `grad`.
    pub fn grad() -> Self {
        Self::from(MethodSettings::Grad)
    }
    /// Navier–Stokes Enskog theory, labelled `navier-stokes`.
    pub fn navier_stokes() -> Self {
        Self::from(MethodSettings::NavierStokes)
    }
    /// Replaces the label.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// Every setting as text, for the fingerprint. Written out field by field (destructured,
    /// so a new config field fails to compile here until it is included).
    fn canonical(&self) -> String {
        fn length(l: &RunLength) -> String {
            match l {
                RunLength::CollisionsPerParticle(c) => format!("collisions:{c:?}"),
                RunLength::Time(t) => format!("time:{t:?}"),
            }
        }
        fn run(r: &RunSettings) -> String {
            let RunSettings {
                warm_up,
                measure,
                windows,
                require_steady,
            } = r;
            format!(
                "warm_up={} measure={} windows={windows} require_steady={require_steady}",
                length(warm_up),
                length(measure)
            )
        }
        let settings = match &self.settings {
            MethodSettings::Esmc(s) => {
                let EsmcConfig {
                    particles,
                    replicas,
                    scheme,
                    epoch,
                    majorant,
                    temperature_control,
                    initial_temperature,
                    steady_tolerance,
                    seed: _,
                    observables,
                } = s.config;
                // The exact scheme's label changes with its random stream, so that files of
                // an earlier stream neither merge nor resume with new ones.
                let scheme = match scheme {
                    Scheme::Exact => "exact-kept-excess-entries".to_string(),
                    Scheme::Stepped { dt } => format!("stepped:{dt:?}"),
                };
                let majorant = match majorant {
                    Majorant::ParticleBounds => "particle-level-bounds",
                    Majorant::SpeciesMaximum => "species-maximum",
                };
                let control = match temperature_control {
                    TemperatureControl::Auto => "auto",
                    TemperatureControl::Free => "free",
                    TemperatureControl::Rescale => "rescale",
                };
                format!(
                    "esmc particles={particles} replicas={replicas} scheme={scheme} epoch={epoch:?} \
                     majorant={majorant} temperature_control={control} initial_temperature={initial_temperature:?} \
                     steady_tolerance={steady_tolerance:?}{} {}",
                    // Absent when everything is observed, so fingerprints of sweeps made
                    // before the setting existed stay valid.
                    if observables == Observables::ALL {
                        String::new()
                    } else {
                        format!(
                            " exact_kinetic_integrals={} velocity_moments={}",
                            observables.exact_kinetic_integrals, observables.velocity_moments
                        )
                    },
                    run(&s.run)
                )
            }
            MethodSettings::Md(s) => {
                let EdmdConfig {
                    particles,
                    seed: _,
                    queue,
                    collapse_guard,
                    cell_size_factor,
                    profile_bins,
                    temperature,
                    melt_collisions,
                    sliding_cells,
                } = &s.config;
                let queue = match queue {
                    QueueKind::BinaryHeap => "binary-heap",
                    QueueKind::SingleEvent => "single-event",
                };
                format!(
                    "md particles={particles} queue={queue} collapse_guard={collapse_guard:?} \
                     cell_size_factor={cell_size_factor:?} profile_bins={profile_bins} \
                     temperature={temperature:?} melt_collisions={melt_collisions:?} \
                     sliding_cells={sliding_cells} {}",
                    run(&s.run)
                )
            }
            MethodSettings::Grad => "grad".to_string(),
            MethodSettings::NavierStokes => "navier-stokes".to_string(),
        };
        format!("{}: {settings}", self.label)
    }
}

impl From<MethodSettings> for MethodSpec {
    fn from(settings: MethodSettings) -> Self {
        Self {
            label: settings.method().name().to_string(),
            settings,
        }
    }
}

/// One task of a sweep: a state point by one method.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepTask {
    /// Index in the sweep: `method * points + point`.
    pub index: usize,
    /// Index of the state point.
    pub point_index: usize,
    /// Index of the method.
    pub method_index: usize,
    /// The task's key ([`Sweep::task_key`]).
    pub key: String,
    /// The task's seed ([`Sweep::task_seed`]).
    pub seed: u64,
}

/// A sweep description: state points times methods, and one seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The sweep seed every task seed derives from.
    pub seed: u64,
    /// The state points.
    pub points: Vec<StatePoint>,
    /// The methods.
    pub methods: Vec<MethodSpec>,
}

impl Sweep {
    /// An empty sweep with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            points: Vec::new(),
            methods: Vec::new(),
        }
    }
    /// Adds a state point.
    pub fn point(mut self, point: StatePoint) -> Self {
        self.points.push(point);
        self
    }
    /// Adds state points.
    pub fn points(mut self, points: impl IntoIterator<Item = StatePoint>) -> Self {
        self.points.extend(points);
        self
    }
    /// Adds a method.
    pub fn method(mut self, method: impl Into<MethodSpec>) -> Self {
        self.methods.push(method.into());
        self
    }

    /// Number of tasks, points × methods.
    pub fn len(&self) -> usize {
        self.points.len() * self.methods.len()
    }
    /// True when there is nothing to run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks the description: at least one point and one method, dimensions 2 or 3, no
    /// repeated point, no repeated method label.
    pub fn validate(&self) -> Result<()> {
        if self.is_empty() {
            return Err(Error::InvalidSweep {
                reason: "a sweep needs at least one state point and one method".into(),
            });
        }
        let mut keys = HashSet::new();
        for (i, p) in self.points.iter().enumerate() {
            if p.dimension != 2 && p.dimension != 3 {
                return Err(Error::OutOfRange {
                    name: "dimension",
                    value: p.dimension as f64,
                    expected: "2 (disks) or 3 (spheres)",
                });
            }
            if !keys.insert(p.key()) {
                return Err(Error::InvalidSweep {
                    reason: format!("state point {i} ({}) appears twice", p.key()),
                });
            }
        }
        let mut labels = HashSet::new();
        for m in &self.methods {
            if m.label.is_empty() || m.label.contains('|') {
                return Err(Error::InvalidSweep {
                    reason: format!("method label '{}' is empty or contains '|'", m.label),
                });
            }
            if !labels.insert(&m.label) {
                return Err(Error::InvalidSweep {
                    reason: format!(
                        "method label '{}' appears twice; give each method its own label",
                        m.label
                    ),
                });
            }
        }
        Ok(())
    }

    /// Whether some task cools freely: MD, or ESMC without the constant-temperature
    /// rescaling, at a point of zero shear rate.
    fn has_free_cooling_task(&self) -> bool {
        let cooling = self.points.iter().any(|p| p.shear_rate == 0.0);
        cooling
            && self.methods.iter().any(|m| match &m.settings {
                MethodSettings::Md(_) => true,
                MethodSettings::Esmc(s) => s.config.temperature_control == TemperatureControl::Free,
                MethodSettings::Grad | MethodSettings::NavierStokes => false,
            })
    }

    /// The fingerprint: 32 hex digits of a 128-bit FNV-1a hash of the description (seed, every
    /// method with every setting, every point, in order). Stable across platforms and
    /// releases of this crate's format version 1.
    pub fn fingerprint(&self) -> String {
        let mut text = format!("granular-rheology sweep v1\nseed={}\n", self.seed);
        for m in &self.methods {
            text.push_str("method ");
            text.push_str(&m.canonical());
            text.push('\n');
        }
        for p in &self.points {
            text.push_str("point ");
            text.push_str(&p.key());
            text.push('\n');
        }
        // Freely cooling tasks are estimated from windows scaled to one temperature; before,
        // from raw windows, whose reduced cooling rate was biased by large factors. Only a
        // sweep that holds such a task says so, so files of the old estimates neither resume
        // nor merge with it, while sheared and rescaled sweeps keep their fingerprints.
        if self.has_free_cooling_task() {
            text.push_str("free-cooling=scaled-windows\n");
        }
        format!("{:032x}", fnv1a_128(text.as_bytes()))
    }

    /// The key of a task: `LABEL|` followed by the point's [`StatePoint::key`].
    pub fn task_key(&self, point_index: usize, method_index: usize) -> String {
        format!(
            "{}|{}",
            self.methods[method_index].label,
            self.points[point_index].key()
        )
    }

    /// The seed of the task with `key`: the sweep seed and the key, hashed. It depends on
    /// nothing else, so a point keeps its seed when the sweep around it changes.
    pub fn task_seed(&self, key: &str) -> u64 {
        let h = fnv1a_128(format!("{}|{key}", self.seed).as_bytes());
        splitmix64((h as u64) ^ ((h >> 64) as u64))
    }

    /// The task with `index` (method-major), or `None` past the end.
    pub fn task(&self, index: usize) -> Option<SweepTask> {
        if index >= self.len() {
            return None;
        }
        let point_index = index % self.points.len();
        let method_index = index / self.points.len();
        let key = self.task_key(point_index, method_index);
        Some(SweepTask {
            index,
            point_index,
            method_index,
            seed: self.task_seed(&key),
            key,
        })
    }

    /// Every task, in index order.
    pub fn tasks(&self) -> Vec<SweepTask> {
        (0..self.len()).filter_map(|i| self.task(i)).collect()
    }

    /// The tasks without a record among `records` (for example after a [`merge`]).
    pub fn pending(&self, records: &[SweepRecord]) -> Vec<SweepTask> {
        let fingerprint = self.fingerprint();
        let done: HashSet<&str> = records
            .iter()
            .filter(|r| r.fingerprint == fingerprint)
            .map(|r| r.key.as_str())
            .collect();
        self.tasks()
            .into_iter()
            .filter(|t| !done.contains(t.key.as_str()))
            .collect()
    }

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
        let outcome = match point.dimension {
            2 => run_point::<2>(&point, &spec.settings, task.seed, stop),
            3 => run_point::<3>(&point, &spec.settings, task.seed, stop),
            d => Err(Error::OutOfRange {
                name: "dimension",
                value: d as f64,
                expected: "2 (disks) or 3 (spheres)",
            }),
        };
        let (rheology, error, cost) = match outcome {
            Ok(None) => return None,
            // A run stopped during its warm-up reports too few samples: interrupted, not failed.
            Err(_) if stop.is_stopped() => return None,
            Ok(Some((rheology, cost))) => (Some(rheology), None, cost),
            Err(e) => (None, Some(e.to_string()), None),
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

/// Rheology and cost of one point, `None` when stopped.
type PointOutcome = Option<(Rheology, Option<RunCounters>)>;

fn run_point<const D: usize>(
    point: &StatePoint,
    settings: &MethodSettings,
    seed: u64,
    stop: &StopFlag,
) -> Result<PointOutcome>
where
    Dim<D>: Dimension,
{
    let mix = point.mixture::<D>()?;
    let sheared = point.shear_rate != 0.0;
    match settings {
        MethodSettings::Grad | MethodSettings::NavierStokes => {
            let grad = matches!(settings, MethodSettings::Grad);
            let mix = if grad || point.boltzmann {
                mix.to_dilute()
            } else {
                mix
            };
            let rheology = if !sheared {
                let state = theory::cooling_state::<D>(&mix)?;
                state.sonine_rheology().unwrap_or_else(|| state.rheology())
            } else if grad {
                theory::dilute_grad::<D>(&mix)?.rheology()
            } else {
                theory::navier_stokes_usf::<D>(&mix)?.rheology()
            };
            Ok(Some((rheology, None)))
        }
        MethodSettings::Esmc(s) => {
            let config = EsmcConfig { seed, ..s.config };
            let plan = s.run.plan(stop.clone());
            if sheared {
                esmc::<D, _>(&mix, UniformShear::new(point.shear_rate)?, config, &plan)
            } else {
                esmc::<D, _>(&mix, HomogeneousCooling, config, &plan)
            }
        }
        MethodSettings::Md(s) => {
            let config = EdmdConfig {
                seed,
                ..s.config.clone()
            };
            let plan = s.run.plan(stop.clone());
            if sheared {
                md::<D, _>(&mix, UniformShear::new(point.shear_rate)?, config, &plan)
            } else {
                md::<D, _>(&mix, HomogeneousCooling, config, &plan)
            }
        }
    }
}

fn esmc<const D: usize, S: ShearState<D> + Send + Sync>(
    mix: &DiscreteMixture<D>,
    shear: S,
    config: EsmcConfig,
    plan: &RunPlan,
) -> Result<PointOutcome>
where
    Dim<D>: Dimension,
{
    let report =
        Esmc::<D, SmoothInelastic, S>::run_replicas(mix, shear, SmoothInelastic, config, plan)?;
    Ok((!report.stopped).then_some((report.rheology, Some(report.counters))))
}

fn md<const D: usize, S: ShearState<D>>(
    mix: &DiscreteMixture<D>,
    shear: S,
    config: EdmdConfig,
    plan: &RunPlan,
) -> Result<PointOutcome>
where
    Dim<D>: Dimension,
{
    let report = Edmd::<D, SmoothInelastic, S>::new(mix, shear, config)?.run(plan, &mut ())?;
    Ok((!report.stopped).then_some((report.rheology, Some(report.counters))))
}

/// The two output files of a sweep or shard.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepFiles {
    /// The JSON-lines file (the reference for resume and merge).
    pub jsonl: PathBuf,
    /// The CSV file.
    pub csv: PathBuf,
}

impl SweepFiles {
    /// `DIR/STEM.jsonl` and `DIR/STEM.csv`.
    pub fn in_dir(dir: impl AsRef<Path>, stem: &str) -> Self {
        let dir = dir.as_ref();
        Self {
            jsonl: dir.join(format!("{stem}.jsonl")),
            csv: dir.join(format!("{stem}.csv")),
        }
    }
    /// The files of shard `k` of `n`: `DIR/STEM-shard-K-of-N.jsonl` and `.csv`.
    pub fn shard(dir: impl AsRef<Path>, stem: &str, k: usize, n: usize) -> Self {
        Self::in_dir(dir, &format!("{stem}-shard-{k}-of-{n}"))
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

/// The open output files.
struct Sink {
    jsonl: File,
    csv: File,
    paths: SweepFiles,
}

impl Sink {
    fn open(files: &SweepFiles) -> Result<Self> {
        let open = |p: &Path| {
            OpenOptions::new()
                .append(true)
                .create(true)
                .open(p)
                .map_err(|e| io_error(p, e))
        };
        Ok(Self {
            jsonl: open(&files.jsonl)?,
            csv: open(&files.csv)?,
            paths: files.clone(),
        })
    }
    /// Appends the record to the JSON lines, then to the CSV, flushing both.
    fn append(&mut self, record: &SweepRecord) -> Result<()> {
        let line = format!("{}\n", record.to_json());
        self.jsonl
            .write_all(line.as_bytes())
            .and_then(|_| self.jsonl.flush())
            .map_err(|e| io_error(&self.paths.jsonl, e))?;
        let row = format!("{}\n", record.csv_row());
        self.csv
            .write_all(row.as_bytes())
            .and_then(|_| self.csv.flush())
            .map_err(|e| io_error(&self.paths.csv, e))
    }
}

fn io_error(path: &Path, e: std::io::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Reads the records of a sweep's JSON-lines file, checks their fingerprint, drops an
/// unterminated last line (an interrupted write) and rewrites the CSV from the records.
fn open_for_append(files: &SweepFiles, fingerprint: &str) -> Result<Vec<SweepRecord>> {
    for dir in [files.jsonl.parent(), files.csv.parent()]
        .into_iter()
        .flatten()
    {
        if !dir.as_os_str().is_empty() {
            fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        }
    }
    let (records, valid_len, total_len) = if files.jsonl.exists() {
        read_jsonl(&files.jsonl)?
    } else {
        (Vec::new(), 0, 0)
    };
    let path = files.jsonl.display().to_string();
    if let Some(r) = records.iter().find(|r| r.fingerprint != fingerprint) {
        return Err(Error::SweepMismatch {
            path,
            expected: fingerprint.to_string(),
            found: r.fingerprint.clone(),
        });
    }
    if valid_len < total_len {
        let file = OpenOptions::new()
            .write(true)
            .open(&files.jsonl)
            .map_err(|e| io_error(&files.jsonl, e))?;
        file.set_len(valid_len)
            .map_err(|e| io_error(&files.jsonl, e))?;
    }
    write_csv(&files.csv, &records)?;
    Ok(records)
}

/// Reads a JSON-lines file: the records, the length in bytes of the complete lines, and the
/// file's length. An unterminated last line that does not parse is left out; any other bad
/// line is an error.
fn read_jsonl(path: &Path) -> Result<(Vec<SweepRecord>, u64, u64)> {
    let mut file = File::open(path).map_err(|e| io_error(path, e))?;
    let total = file
        .seek(std::io::SeekFrom::End(0))
        .map_err(|e| io_error(path, e))?;
    file.rewind().map_err(|e| io_error(path, e))?;
    let mut reader = BufReader::new(file);
    let name = path.display().to_string();
    let mut records = Vec::new();
    let mut valid = 0u64;
    let mut line = String::new();
    let mut number = 0;
    loop {
        line.clear();
        let read = reader.read_line(&mut line).map_err(|e| io_error(path, e))?;
        if read == 0 {
            break;
        }
        number += 1;
        let complete = line.ends_with('\n');
        let text = line.trim();
        if text.is_empty() {
            if complete {
                valid += read as u64;
            }
            continue;
        }
        if !complete {
            // An unterminated last line was cut short by an interruption: its point runs
            // again.
            break;
        }
        records.push(SweepRecord::from_json(text, &name, number)?);
        valid += read as u64;
    }
    Ok((records, valid, total))
}

/// Writes the CSV header and one row per record, replacing the file.
fn write_csv(path: &Path, records: &[SweepRecord]) -> Result<()> {
    let mut text = SweepRecord::csv_header();
    text.push('\n');
    for r in records {
        text.push_str(&r.csv_row());
        text.push('\n');
    }
    fs::write(path, text).map_err(|e| io_error(path, e))
}

/// Reads every record of a sweep's JSON-lines file (all complete lines; an interrupted last
/// line is left out).
pub fn read_records(path: impl AsRef<Path>) -> Result<Vec<SweepRecord>> {
    read_jsonl(path.as_ref()).map(|(r, _, _)| r)
}

/// What [`merge`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeSummary {
    /// The common fingerprint (empty when every input was empty).
    pub fingerprint: String,
    /// Records written.
    pub records: usize,
    /// Records left out because another input already held their key.
    pub duplicates: usize,
}

/// Joins the JSON-lines files of several shards (or several runs) of one sweep into `output`,
/// sorted by index, one record per key (the first found), and writes the matching CSV.
///
/// Refuses, with [`Error::SweepMismatch`], inputs whose records carry different fingerprints.
/// The output may be one of the inputs: everything is read before anything is written, and
/// each output file is replaced at once. Use [`Sweep::pending`] on the result to see what is
/// still missing.
pub fn merge(inputs: &[impl AsRef<Path>], output: &SweepFiles) -> Result<MergeSummary> {
    if inputs.is_empty() {
        return Err(Error::InvalidSweep {
            reason: "merge needs at least one input file".into(),
        });
    }
    let mut fingerprint: Option<(String, String)> = None;
    let mut keys = HashSet::new();
    let mut merged = Vec::new();
    let mut duplicates = 0;
    for input in inputs {
        let path = input.as_ref();
        for r in read_records(path)? {
            match &fingerprint {
                None => fingerprint = Some((r.fingerprint.clone(), path.display().to_string())),
                Some((expected, _)) if *expected != r.fingerprint => {
                    return Err(Error::SweepMismatch {
                        path: path.display().to_string(),
                        expected: expected.clone(),
                        found: r.fingerprint,
                    });
                }
                Some(_) => {}
            }
            if keys.insert(r.key.clone()) {
                merged.push(r);
            } else {
                duplicates += 1;
            }
        }
    }
    merged.sort_by_key(|r| r.index);
    let mut text = String::new();
    for r in &merged {
        text.push_str(&r.to_json());
        text.push('\n');
    }
    for dir in [output.jsonl.parent(), output.csv.parent()]
        .into_iter()
        .flatten()
    {
        if !dir.as_os_str().is_empty() {
            fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        }
    }
    replace_file(&output.jsonl, text.as_bytes())?;
    let mut csv = SweepRecord::csv_header();
    csv.push('\n');
    for r in &merged {
        csv.push_str(&r.csv_row());
        csv.push('\n');
    }
    replace_file(&output.csv, csv.as_bytes())?;
    Ok(MergeSummary {
        fingerprint: fingerprint.map(|f| f.0).unwrap_or_default(),
        records: merged.len(),
        duplicates,
    })
}

/// Writes `bytes` to a temporary file next to `path`, then renames it over `path`.
fn replace_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, bytes).map_err(|e| io_error(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| io_error(path, e))
}

/// 128-bit FNV-1a.
fn fnv1a_128(bytes: &[u8]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ b as u128).wrapping_mul(PRIME))
}

/// The splitmix64 finaliser: spreads a 64-bit value over all bits.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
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
