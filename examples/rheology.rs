//! Command-line driver: the rheology of one state point by one method.
//!
//! ```text
//! cargo run --release --example rheology -- --method esmc --dim 2 --phi 0.2 --alpha 0.9 \
//!     --mass-ratio 4 --size-ratio 1 --x1 0.5
//! ```
//!
//! Flags (defaults in brackets):
//! `--method esmc|md|grad|navier-stokes` · `--dim 2|3` [2] · `--phi F` [0.2] · `--alpha F` [0.9] ·
//! `--alpha11/--alpha22/--alpha12 F` · `--mass-ratio F` [4] · `--size-ratio F` [1] ·
//! `--x1 F` [0.5] · `--shear-rate A` [1; 0 gives the homogeneous cooling state] ·
//! `--boltzmann` · `--particles N` [20000] · `--replicas R` [4] ·
//! `--collisions-per-particle C` [400] · `--warmup C` [100] · `--windows W` [40] ·
//! `--scheme exact|stepped` [exact] · `--majorant bounds|maximum` [bounds; `classes` is its former name] · `--dt F` [0.05, mean free times, stepped scheme] ·
//! `--epoch F` [1, mean free times, exact scheme] · `--tc T` [off; MD collapse guard, TC model] · `--seed S` [2006] · `--json` · `--quiet` ·
//! `--preset quick|standard|publication` [standard's lengths; see `granular_rheology::Preset`] ·
//! `--observe all|rheology` [all; `rheology` samples the kinetic tensor and skips a2, ESMC] ·
//! `--checkpoint PATH` [off; ESMC and MD] ·
//! `--beta F` [off; −1 smooth … 1 perfectly rough] · `--beta11/--beta22/--beta12 F` ·
//! `--inertia Q` [2/5 spheres, 1/2 disks].
//!
//! Rough particles: any of `--beta`, `--beta11`, `--beta22`, `--beta12` and `--inertia`
//! runs ESMC or MD with `RoughInelastic` instead of smooth particles: the tangential
//! restitution β_ij ∈ [−1, 1] (`--beta` for every pair, a pair's own flag over it, −1 for a
//! pair given neither) and the reduced moment of inertia q ∈ (0, 2/3] of both species,
//! I = q m (σ/2)². The table then adds T_rot/T_tr and the mean spin ⟨ω_z⟩ of each species, the
//! JSON `beta` (the matrix `[[β11, β12], [β12, β22]]`), `inertia`, `trot_over_ttr` and
//! `mean_spin` (lists per species, estimates as below) and `pressure_tensor.total`, since the
//! collisional part then holds the antisymmetric stress. Without these flags the run and its
//! output are the smooth ones. `grad` and `navier-stokes` refuse them: the driver has no
//! rough-particle theory yet.
//!
//! With `--checkpoint PATH` the driver saves the solvers' states and the run's progress to
//! PATH at every measurement window's end, atomically (a temporary file, then a rename).
//! Started again with the same flags and an existing PATH, it continues from there: a run
//! killed at any moment and restarted prints the JSON of the uninterrupted run, timing fields
//! aside (`tools/checkpoint-kill.sh` checks this). A PATH written with other flags is refused.
//!
//! `--particles`, `--warmup`, `--collisions-per-particle` and `--windows` apply to ESMC and MD;
//! `--replicas`, `--scheme`, `--majorant`, `--dt`, `--epoch` and `--observe` to ESMC only
//! (`--dt` to its stepped scheme, `--epoch` and `--majorant` to its exact one), `--tc` to MD
//! only. A flag that the chosen method or scheme does not use is ignored with a note on
//! standard error (unless `--quiet`), so that one set of flags can be passed to every method.
//! `--boltzmann` with `--method md` is an error: MD cannot impose the Boltzmann limit.
//! A `--preset` sets particles, replicas, warm-up, measurement and windows for the chosen
//! method; flags given explicitly override it, wherever they stand. The counts `--particles`,
//! `--replicas` and `--windows` also take exponent notation (`--particles 1e5`).
//!
//! The output is stable for scripts: with `--json` one JSON object with `mu`, `theta`, `pi`
//! (under shear), `t1_t2`, `p_over_nt`, `zeta_reduced`, `a2` (a list), each
//! `{"mean": .., "stderr": .., "samples": ..}` (`samples`: the independent samples behind the
//! error, replicas or effective samples of the windows, 0 for theory); `pressure_tensor`
//! `{"kinetic": [[..]], "collisional": [[..]]}` in units of nT; `collisions`, `wall_seconds`,
//! `collisions_per_second`, `acceptance_ratio`.
//!
//! Without `--json`, a single run (MD, or ESMC with `--replicas 1`) whose error of μ, θ, Π or
//! T1/T2 rests on fewer than 8 effective samples gets a note under its table: such errors
//! are uncertain by a quarter or more, and too small in runs short against the slowest
//! relaxation (`docs/validation.md`, "Calibration of the error bars"). An MD cooling run
//! (`--shear-rate 0`) gets a note where the fall of the temperature across a window biases
//! ζ* by more than 0.3 % (`docs/model.md`, "Error bars"). Every MD table ends with the box's
//! clustering and flow indices (`Homogeneity`), and a note where either exceeds 3. With `--tc`,
//! MD prints the fraction of collisions that its collapse guard made elastic (JSON
//! `guarded_fraction`), and a note above 1 %, where the guard starts to bias the result.

use std::path::Path;
use std::process::ExitCode;

use granular_rheology::collision::RoughInelastic;
use granular_rheology::prelude::*;
use granular_rheology::solver::{RunProgress, run_with_checkpoints};
use granular_rheology::{Edmd, EdmdConfig, RunCounters, Tensor, theory};
use serde::Serialize;
use serde::de::DeserializeOwned;

#[path = "support/checkpoint.rs"]
mod checkpoint;
#[path = "support/output.rs"]
mod output;

use output::{print_json, print_table};

#[derive(Debug, Clone)]
struct Options {
    method: String,
    dim: usize,
    phi: f64,
    alpha: f64,
    alpha11: Option<f64>,
    alpha22: Option<f64>,
    alpha12: Option<f64>,
    mass_ratio: f64,
    size_ratio: f64,
    x1: f64,
    shear_rate: f64,
    boltzmann: bool,
    particles: usize,
    replicas: usize,
    collisions: f64,
    warmup: f64,
    windows: usize,
    scheme: String,
    majorant: String,
    dt: f64,
    epoch: f64,
    tc: Option<f64>,
    seed: u64,
    json: bool,
    quiet: bool,
    observe_all: bool,
    checkpoint: Option<String>,
    beta: Option<f64>,
    beta11: Option<f64>,
    beta22: Option<f64>,
    beta12: Option<f64>,
    inertia: Option<f64>,
    /// The settings that decide the run (all but `--checkpoint`, `--json` and `--quiet`), in
    /// one canonical text: a checkpoint holds it, so that another run does not continue it.
    run_flags: String,
    /// The flags given on the command line, in order, for the notes on those that do not
    /// apply to the chosen method or scheme.
    given: Vec<String>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            method: "esmc".into(),
            dim: 2,
            phi: 0.2,
            alpha: 0.9,
            alpha11: None,
            alpha22: None,
            alpha12: None,
            mass_ratio: 4.0,
            size_ratio: 1.0,
            x1: 0.5,
            shear_rate: 1.0,
            boltzmann: false,
            particles: 20_000,
            replicas: 4,
            collisions: 400.0,
            warmup: 100.0,
            windows: 40,
            scheme: "exact".into(),
            majorant: "bounds".into(),
            dt: 0.05,
            epoch: 1.0,
            tc: None,
            seed: 2006,
            json: false,
            quiet: false,
            observe_all: true,
            checkpoint: None,
            beta: None,
            beta11: None,
            beta22: None,
            beta12: None,
            inertia: None,
            run_flags: String::new(),
            given: Vec::new(),
        }
    }
}

const USAGE: &str = "usage: rheology --method esmc|md|grad|navier-stokes [--dim 2|3] [--phi F] [--alpha F] \
[--alpha11 F] [--alpha22 F] [--alpha12 F] [--mass-ratio F] [--size-ratio F] [--x1 F] \
[--shear-rate A] [--boltzmann] [--particles N] [--replicas R] [--collisions-per-particle C] \
[--warmup C] [--windows W] [--scheme exact|stepped] [--majorant bounds|maximum] [--dt F] [--epoch F] [--tc T] [--seed S] [--json] [--quiet] \
[--preset quick|standard|publication] [--observe all|rheology] [--checkpoint PATH] \
[--beta F] [--beta11 F] [--beta22 F] [--beta12 F] [--inertia Q]";

/// The flags that select rough particles.
const ROUGH_FLAGS: [&str; 5] = ["--beta", "--beta11", "--beta22", "--beta12", "--inertia"];

/// The rough rule's parameters of the flags.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Roughness {
    /// β_ij of the two species, symmetric.
    beta: [[f64; 2]; 2],
    /// q of both species.
    inertia: f64,
}

impl Roughness {
    /// The rule for `mix` (the flags' ranges were checked by `parse`).
    fn rule<const D: usize>(&self, mix: &DiscreteMixture<D>) -> Result<RoughInelastic>
    where
        Dim<D>: Dimension,
    {
        RoughInelastic::new(mix)
            .beta_pair(0, 0, self.beta[0][0])?
            .beta_pair(1, 1, self.beta[1][1])?
            .beta_pair(0, 1, self.beta[0][1])?
            .inertia(self.inertia)
    }
}

impl Options {
    /// The rough rule's parameters where a rough flag was given, else `None` (smooth).
    fn roughness(&self) -> Option<Roughness> {
        let given = [
            self.beta,
            self.beta11,
            self.beta22,
            self.beta12,
            self.inertia,
        ];
        given.iter().any(Option::is_some).then(|| {
            let b = |pair: Option<f64>| pair.or(self.beta).unwrap_or(-1.0);
            let (b11, b22, b12) = (b(self.beta11), b(self.beta22), b(self.beta12));
            Roughness {
                beta: [[b11, b12], [b12, b22]],
                inertia: self
                    .inertia
                    .unwrap_or(if self.dim == 2 { 0.5 } else { 0.4 }),
            }
        })
    }
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options::default();
    // A preset only sets defaults: apply it first, then let every explicit flag win.
    let flag_value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    if let Some(name) = flag_value("--preset") {
        let preset = Preset::from_name(name).ok_or_else(|| {
            format!("--preset: '{name}' is not a preset; expected quick, standard or publication")
        })?;
        let md = flag_value("--method").is_some_and(|m| m == "md");
        let (particles, replicas, plan) = if md {
            (preset.md_config().particles, 1, preset.md_plan())
        } else {
            let c = preset.esmc_config();
            (c.particles, c.replicas, preset.esmc_plan())
        };
        let length = |l: RunLength| match l {
            RunLength::CollisionsPerParticle(c) => c,
            RunLength::Time(_) => unreachable!("presets are in collisions per particle"),
        };
        o.particles = particles;
        o.replicas = replicas;
        o.warmup = length(plan.warm_up);
        o.collisions = length(plan.measure);
        o.windows = plan.windows;
    }
    let mut it = args.iter();
    fn value<'a>(
        flag: &str,
        it: &mut impl Iterator<Item = &'a String>,
    ) -> Result<&'a String, String> {
        it.next().ok_or_else(|| format!("{flag} needs a value"))
    }
    fn number<T: std::str::FromStr>(flag: &str, text: &str) -> Result<T, String> {
        text.parse()
            .map_err(|_| format!("{flag}: '{text}' is not a valid number"))
    }
    // Counts also in exponent notation (`--particles 1e5`), when that is a whole number.
    fn count(flag: &str, text: &str) -> Result<usize, String> {
        text.parse().or_else(|_| {
            let x: f64 = number(flag, text)?;
            if x.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&x) {
                Ok(x as usize)
            } else {
                Err(format!("{flag}: '{text}' is not a whole number"))
            }
        })
    }
    while let Some(flag) = it.next() {
        if flag.starts_with("--") && !o.given.contains(flag) {
            o.given.push(flag.clone());
        }
        match flag.as_str() {
            "--method" => o.method = value(flag, &mut it)?.clone(),
            "--dim" => o.dim = number(flag, value(flag, &mut it)?)?,
            "--phi" => o.phi = number(flag, value(flag, &mut it)?)?,
            "--alpha" => o.alpha = number(flag, value(flag, &mut it)?)?,
            "--alpha11" => o.alpha11 = Some(number(flag, value(flag, &mut it)?)?),
            "--alpha22" => o.alpha22 = Some(number(flag, value(flag, &mut it)?)?),
            "--alpha12" => o.alpha12 = Some(number(flag, value(flag, &mut it)?)?),
            "--mass-ratio" => o.mass_ratio = number(flag, value(flag, &mut it)?)?,
            "--size-ratio" => o.size_ratio = number(flag, value(flag, &mut it)?)?,
            "--x1" => o.x1 = number(flag, value(flag, &mut it)?)?,
            "--shear-rate" => o.shear_rate = number(flag, value(flag, &mut it)?)?,
            "--boltzmann" => o.boltzmann = true,
            "--particles" => o.particles = count(flag, value(flag, &mut it)?)?,
            "--replicas" => o.replicas = count(flag, value(flag, &mut it)?)?,
            "--collisions-per-particle" => o.collisions = number(flag, value(flag, &mut it)?)?,
            "--warmup" => o.warmup = number(flag, value(flag, &mut it)?)?,
            "--windows" => o.windows = count(flag, value(flag, &mut it)?)?,
            "--scheme" => o.scheme = value(flag, &mut it)?.clone(),
            "--majorant" => o.majorant = value(flag, &mut it)?.clone(),
            "--dt" => o.dt = number(flag, value(flag, &mut it)?)?,
            "--epoch" => o.epoch = number(flag, value(flag, &mut it)?)?,
            "--tc" => o.tc = Some(number(flag, value(flag, &mut it)?)?),
            "--seed" => o.seed = number(flag, value(flag, &mut it)?)?,
            "--preset" => {
                value(flag, &mut it)?;
            }
            "--observe" => {
                o.observe_all = match value(flag, &mut it)?.as_str() {
                    "all" => true,
                    "rheology" => false,
                    other => {
                        return Err(format!(
                            "--observe: '{other}' is not a choice; expected all or rheology"
                        ));
                    }
                }
            }
            "--checkpoint" => o.checkpoint = Some(value(flag, &mut it)?.clone()),
            "--beta" => o.beta = Some(number(flag, value(flag, &mut it)?)?),
            "--beta11" => o.beta11 = Some(number(flag, value(flag, &mut it)?)?),
            "--beta22" => o.beta22 = Some(number(flag, value(flag, &mut it)?)?),
            "--beta12" => o.beta12 = Some(number(flag, value(flag, &mut it)?)?),
            "--inertia" => o.inertia = Some(number(flag, value(flag, &mut it)?)?),
            "--json" => o.json = true,
            "--quiet" => o.quiet = true,
            "--help" | "-h" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown flag '{other}'\n{USAGE}")),
        }
    }
    // The settings that decide the run, after the preset and the defaults, whatever the
    // order of the flags.
    let mut decisive = o.clone();
    decisive.json = false;
    decisive.quiet = false;
    decisive.checkpoint = None;
    decisive.given.clear();
    o.run_flags = format!("{decisive:?}");
    if !matches!(o.method.as_str(), "esmc" | "md" | "grad" | "navier-stokes") {
        return Err(format!(
            "--method: '{}' is not a method; expected esmc, md, grad or navier-stokes",
            o.method
        ));
    }
    if !matches!(o.scheme.as_str(), "exact" | "stepped") {
        return Err(format!(
            "--scheme: '{}' is not a scheme; expected exact or stepped",
            o.scheme
        ));
    }
    if !matches!(o.majorant.as_str(), "bounds" | "classes" | "maximum") {
        return Err(format!(
            "--majorant: '{}' is not a majorant policy; expected bounds or maximum",
            o.majorant
        ));
    }
    if o.dim != 2 && o.dim != 3 {
        return Err(format!(
            "--dim: {} is not supported; expected 2 or 3",
            o.dim
        ));
    }
    for (flag, beta) in [
        ("--beta", o.beta),
        ("--beta11", o.beta11),
        ("--beta22", o.beta22),
        ("--beta12", o.beta12),
    ] {
        if let Some(b) = beta.filter(|b| !(-1.0..=1.0).contains(b)) {
            return Err(format!(
                "{flag}: {b} is outside [-1, 1]; the tangential restitution runs from -1 \
                 (smooth) to 1 (perfectly rough)"
            ));
        }
    }
    if let Some(q) = o.inertia.filter(|&q| !(q > 0.0 && q <= 2.0 / 3.0)) {
        return Err(format!(
            "--inertia: {q} is outside (0, 2/3]; the reduced moment of inertia I/(m (sigma/2)^2) \
             is 2/5 for uniform spheres, 1/2 for uniform disks and at most 2/3 (a thin shell)"
        ));
    }
    let rough: Vec<&str> = ROUGH_FLAGS
        .into_iter()
        .filter(|f| o.given.iter().any(|g| g == f))
        .collect();
    if !rough.is_empty()
        && matches!(o.method.as_str(), "grad" | "navier-stokes")
        && o.shear_rate != 0.0
    {
        return Err(format!(
            "{}: --method {} has a rough-particle theory only for the cooling state \
             (--shear-rate 0, the Maxwellian theory::rough_cooling_state); use --method esmc \
             or md for rough particles under shear",
            rough.join(", "),
            o.method
        ));
    }
    Ok(o)
}

/// The flags given that the chosen method or scheme does not use, each with the reason.
/// They are reported, not rejected, so that a script may pass one set of flags to every
/// method.
fn ignored_flags(o: &Options) -> Vec<(&str, &'static str)> {
    const SIMULATION: [&str; 12] = [
        "--particles",
        "--replicas",
        "--collisions-per-particle",
        "--warmup",
        "--windows",
        "--scheme",
        "--majorant",
        "--dt",
        "--epoch",
        "--tc",
        "--seed",
        "--observe",
    ];
    let stepped = o.scheme == "stepped";
    o.given
        .iter()
        .map(String::as_str)
        .filter_map(|flag| {
            let reason = match o.method.as_str() {
                "grad" | "navier-stokes" if SIMULATION.contains(&flag) || flag == "--preset" => {
                    "applies to the simulations (esmc, md) only"
                }
                "grad" if flag == "--boltzmann" => "is implied by grad, a dilute theory",
                "md" if matches!(
                    flag,
                    "--replicas" | "--scheme" | "--majorant" | "--dt" | "--epoch" | "--observe"
                ) =>
                {
                    "applies to esmc only"
                }
                "esmc" if flag == "--tc" => "applies to md only (its collapse guard)",
                "esmc" if flag == "--dt" && !stepped => {
                    "applies to the stepped scheme only (--scheme stepped)"
                }
                "esmc" if matches!(flag, "--epoch" | "--majorant") && stepped => {
                    "applies to the exact scheme only"
                }
                "esmc" | "md"
                    if flag == "--beta"
                        && [o.beta11, o.beta22, o.beta12].iter().all(Option::is_some) =>
                {
                    "is overridden by --beta11, --beta22 and --beta12"
                }
                _ => return None,
            };
            Some((flag, reason))
        })
        .collect()
}

/// What every method reports.
struct Outcome<const D: usize> {
    rheology: Rheology,
    pressure: PressureTensor<D>,
    counters: Option<RunCounters>,
    stopped: bool,
    /// For free cooling (MD at zero shear), the mean fall of ln T across a window.
    window_decay: Option<f64>,
    /// For MD, the clustering and flow indices of the measurement's snapshots.
    homogeneity: Option<(f64, f64)>,
    /// For MD with the collapse guard, the fraction of its collisions (melting, warm-up and
    /// measurement) that the guard made elastic.
    guarded_fraction: Option<f64>,
}

fn mixture<const D: usize>(o: &Options) -> Result<DiscreteMixture<D>>
where
    Dim<D>: Dimension,
{
    let mut b = DiscreteMixture::<D>::binary()
        .mass_ratio(o.mass_ratio)
        .size_ratio(o.size_ratio)
        .mole_fraction(o.x1)
        .restitution(o.alpha)
        .packing_fraction(o.phi);
    if let Some(a) = o.alpha11 {
        b = b.restitution_11(a);
    }
    if let Some(a) = o.alpha22 {
        b = b.restitution_22(a);
    }
    if let Some(a) = o.alpha12 {
        b = b.restitution_12(a);
    }
    if o.boltzmann {
        b = b.boltzmann();
    }
    b.build()
}

/// The warm-up, measurement and windows of the flags, with a progress line on stderr unless
/// the output is JSON or `--quiet`.
fn run_plan(o: &Options) -> RunPlan {
    let plan = RunPlan::steady_state()
        .warm_up(o.warmup)
        .measure(o.collisions)
        .windows(o.windows);
    if o.quiet || o.json {
        plan
    } else {
        plan.progress(|p| eprint!("\r{p}   "))
    }
}

impl<const D: usize> Outcome<D>
where
    Dim<D>: Dimension,
{
    /// A simulation's report as the output, ending the progress line.
    fn from_report(o: &Options, report: RunReport<D>) -> Self {
        if !(o.quiet || o.json) {
            eprintln!();
        }
        // ln T falls by ζ Δt across a window; the product is the same for the scaled windows.
        let free_cooling = o.method == "md" && o.shear_rate == 0.0;
        let window_decay = (free_cooling && !report.windows.is_empty()).then(|| {
            report
                .windows
                .iter()
                .map(|w| w.cooling_rate() * w.duration)
                .sum::<f64>()
                / report.windows.len() as f64
        });
        Self {
            rheology: report.rheology,
            pressure: report.reduced_pressure_tensor,
            counters: Some(report.counters),
            stopped: report.stopped,
            window_decay,
            homogeneity: None,
            guarded_fraction: None,
        }
    }
}

/// The collision rules the driver runs, smooth or rough, checkpoints included.
trait Rule: EnskogCollision + Clone + Send + Sync + Serialize + DeserializeOwned {}
impl<K: EnskogCollision + Clone + Send + Sync + Serialize + DeserializeOwned> Rule for K {}

fn run_esmc<const D: usize, K: Rule, S: ShearState<D> + Send + Sync>(
    o: &Options,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
    Esmc<D, K, S>: Serialize + DeserializeOwned,
{
    let config = EsmcConfig {
        particles: o.particles,
        replicas: o.replicas,
        scheme: if o.scheme == "stepped" {
            Scheme::Stepped { dt: o.dt }
        } else {
            Scheme::Exact
        },
        epoch: o.epoch,
        majorant: if o.majorant == "maximum" {
            Majorant::SpeciesMaximum
        } else {
            Majorant::ParticleBounds
        },
        seed: o.seed,
        observables: if o.observe_all {
            Observables::ALL
        } else {
            Observables::RHEOLOGY_ONLY
        },
        ..EsmcConfig::default()
    };
    let plan = run_plan(o);
    let report = match &o.checkpoint {
        None => Esmc::run_replicas(mix, shear, rule, config, &plan)?,
        Some(path) => esmc_with_checkpoints(o, Path::new(path), mix, shear, rule, config, &plan)?,
    };
    Ok(Outcome::from_report(o, report))
}

/// Says on standard error (unless `--quiet`) how far each replica of the checkpointed run
/// had come.
fn resuming_note<const D: usize>(o: &Options, path: &Path, progress: &[Option<&RunProgress<D>>])
where
    Dim<D>: Dimension,
{
    if !o.quiet {
        let done: Vec<String> = progress
            .iter()
            .map(|p| p.map_or(0, |p| p.windows_done).to_string())
            .collect();
        eprintln!(
            "note: continuing from {} after {} of {} windows",
            path.display(),
            done.join(", "),
            o.windows
        );
    }
}

/// The replicas of [`Esmc::run_replicas`], each on its own thread, with one checkpoint file
/// holding every replica's latest state and progress.
fn esmc_with_checkpoints<const D: usize, K: Rule, S: ShearState<D> + Send + Sync>(
    o: &Options,
    path: &Path,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
    config: EsmcConfig,
    plan: &RunPlan,
) -> Result<RunReport<D>>
where
    Dim<D>: Dimension,
    Esmc<D, K, S>: Serialize + DeserializeOwned,
{
    type Saved<const D: usize, K, S> = Vec<Option<(Esmc<D, K, S>, RunProgress<D>)>>;
    let saved: Saved<D, K, S> = checkpoint::read(path, &o.run_flags)?.unwrap_or_default();
    if !saved.is_empty() {
        let progress: Vec<_> = saved.iter().map(|s| s.as_ref().map(|(_, p)| p)).collect();
        resuming_note(o, path, &progress);
    }
    let slots = std::sync::Mutex::new(saved);
    slots.lock().unwrap().resize_with(config.replicas, || None);
    let run_one = |r: usize| -> Result<RunReport<D>> {
        let resumed = slots.lock().unwrap()[r].take();
        let (mut solver, progress) = match resumed {
            Some((solver, progress)) => (solver, Some(progress)),
            None => (
                Esmc::builder(mix)
                    .rule(rule.clone())
                    .shear(shear)
                    .config(config)
                    .replica(r as u64)
                    .build()?,
                None,
            ),
        };
        run_with_checkpoints(&mut solver, plan, &mut (), progress, &mut |s, p| {
            let mut slots = slots.lock().unwrap();
            slots[r] = Some((s.clone(), p.clone()));
            checkpoint::write(path, &o.run_flags, &*slots)
        })
    };
    let reports = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..config.replicas)
            .map(|r| scope.spawn(move || run_one(r)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a replica thread panicked"))
            .collect::<Result<Vec<_>>>()
    })?;
    granular_rheology::esmc::combine_replicas(&ReducedUnits::of(mix), reports)
}

fn run_md<const D: usize, K: Rule, S: ShearState<D>>(
    o: &Options,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
    Edmd<D, K, S>: Serialize + DeserializeOwned,
{
    let mut config = EdmdConfig {
        particles: o.particles,
        seed: o.seed,
        collapse_guard: o.tc,
        ..EdmdConfig::default()
    };
    if S::SHEARED {
        // Start near the steady temperature, as the sweeps do, so weak dissipation does not
        // spend the warm-up heating.
        let (t, note) =
            granular_rheology::start::start_temperature(mix, o.shear_rate, config.temperature)?;
        if let Some(note) = note {
            eprintln!("note: MD {note}");
        }
        config.temperature = t;
    }
    let plan = run_plan(o);
    let (md, report) = match &o.checkpoint {
        None => {
            let mut md = Edmd::with_rule(mix, shear, rule, config)?;
            let report = md.run(&plan, &mut ())?;
            (md, report)
        }
        Some(path) => {
            let path = Path::new(path);
            let saved = checkpoint::read::<(Edmd<D, K, S>, RunProgress<D>)>(path, &o.run_flags)?;
            let (mut md, progress) = match saved {
                Some((md, progress)) => {
                    resuming_note(o, path, &[Some(&progress)]);
                    (md, Some(progress))
                }
                None => (Edmd::with_rule(mix, shear, rule, config)?, None),
            };
            let report = run_with_checkpoints(&mut md, &plan, &mut (), progress, &mut |s, p| {
                checkpoint::write(path, &o.run_flags, &(s, p))
            })?;
            (md, report)
        }
    };
    let h = md.homogeneity();
    let mut out = Outcome::from_report(o, report);
    out.homogeneity = Some((h.clustering_index, h.flow_index));
    if o.tc.is_some() {
        out.guarded_fraction = Some(md.event_counts().guarded_fraction());
    }
    Ok(out)
}

/// Kinetic theory: Grad's dilute solution or the Navier–Stokes Enskog solution under shear;
/// the cooling-state theory (Boltzmann or Enskog contact values) at zero shear.
fn run_theory<const D: usize>(o: &Options, mix: &DiscreteMixture<D>) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    let dilute = o.method == "grad" || o.boltzmann;
    let mix = if dilute { mix.to_dilute() } else { mix.clone() };
    let (rheology, pressure) = if let (Some(rough), 0.0) = (o.roughness(), o.shear_rate) {
        // The Maxwellian cooling state of rough particles.
        let rheology = theory::rough_cooling_state::<D>(&mix, &rough.rule(&mix)?)?.rheology();
        let kinetic = Tensor::<D>::identity();
        let z = rheology.compressibility.mean;
        (
            rheology,
            PressureTensor {
                kinetic,
                collisional: kinetic.scaled(z - 1.0),
            },
        )
    } else if o.shear_rate == 0.0 {
        let state = theory::cooling_state::<D>(&mix)?;
        let rheology = state.sonine_rheology().unwrap_or_else(|| state.rheology());
        let z = rheology.compressibility.mean;
        let kinetic = Tensor::<D>::identity();
        (
            rheology,
            PressureTensor {
                kinetic,
                collisional: kinetic.scaled(z - 1.0),
            },
        )
    } else if o.method == "grad" {
        let solution = theory::dilute_grad::<D>(&mix)?;
        let kinetic = solution.pressure();
        (
            solution.rheology(),
            PressureTensor {
                kinetic,
                collisional: Tensor::ZERO,
            },
        )
    } else {
        let solution = theory::navier_stokes_usf::<D>(&mix)?;
        // Navier–Stokes order at T = 1, in units of nT: P^k = nT I − η^k a (x̂ŷ + ŷx̂) and
        // P^c = (p − nT) I − η^c a (x̂ŷ + ŷx̂).
        let n = solution.number_density;
        let a = solution.shear_rate;
        let shear = |eta: f64, diagonal: f64| {
            let mut t = Tensor::<D>::identity().scaled(diagonal);
            t.0[0][1] = -eta * a / n;
            t.0[1][0] = -eta * a / n;
            t
        };
        let eta_k: f64 = solution.kinetic_viscosities.iter().sum();
        let pressure = PressureTensor {
            kinetic: shear(eta_k, 1.0),
            collisional: shear(
                solution.collisional_viscosity,
                solution.compressibility - 1.0,
            ),
        };
        (solution.rheology(), pressure)
    };
    Ok(Outcome {
        rheology,
        pressure,
        counters: None,
        stopped: false,
        window_decay: None,
        homogeneity: None,
        guarded_fraction: None,
    })
}

fn solve<const D: usize>(o: &Options) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    let mix = mixture::<D>(o)?;
    if matches!(o.method.as_str(), "grad" | "navier-stokes") {
        return run_theory(o, &mix);
    }
    match o.roughness() {
        None => simulate(o, &mix, SmoothInelastic),
        Some(r) => simulate(o, &mix, r.rule(&mix)?),
    }
}

/// ESMC or MD with the collision rule `rule`.
fn simulate<const D: usize, K: Rule>(
    o: &Options,
    mix: &DiscreteMixture<D>,
    rule: K,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    match o.method.as_str() {
        "md" if o.shear_rate == 0.0 => run_md(o, mix, HomogeneousCooling, rule),
        "md" => run_md(o, mix, UniformShear::new(o.shear_rate)?, rule),
        _ if o.shear_rate == 0.0 => run_esmc(o, mix, HomogeneousCooling, rule),
        _ => run_esmc(o, mix, UniformShear::new(o.shear_rate)?, rule),
    }
}

/// Writes the result to standard output. A reader that closed the pipe early (`| head`)
/// ends the output quietly instead of with a panic.
fn emit(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = match parse(&args) {
        Ok(o) => o,
        Err(message) => {
            eprintln!("{message}");
            return ExitCode::from(2);
        }
    };
    if !options.quiet {
        for (flag, reason) in ignored_flags(&options) {
            eprintln!("note: {flag} {reason}; ignored");
        }
    }
    let result = if options.dim == 2 {
        solve::<2>(&options).map(|out| {
            if options.json {
                print_json(&options, &out)
            } else {
                print_table(&options, &out)
            }
        })
    } else {
        solve::<3>(&options).map(|out| {
            if options.json {
                print_json(&options, &out)
            } else {
                print_table(&options, &out)
            }
        })
    };
    match result {
        Ok(text) => match emit(&text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: cannot write the result: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("error: {e}");
            if matches!(e, Error::InelasticCollapse { .. }) {
                eprintln!(
                    "hint: here the guard is --tc T, a time in the units of this driver (for example --tc 1e-4); \
                     keep the share of collisions it makes elastic, which the table prints, below 1 %"
                );
            }
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(args: &[&str]) -> Options {
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        parse(&args).expect("valid flags")
    }

    fn ignored(args: &[&str]) -> Vec<String> {
        ignored_flags(&options(args))
            .into_iter()
            .map(|(flag, _)| flag.to_string())
            .collect()
    }

    #[test]
    fn flags_a_method_does_not_use_are_named() {
        assert!(ignored(&["--method", "esmc", "--particles", "1e4"]).is_empty());
        assert_eq!(ignored(&["--dt", "0.02"]), ["--dt"]);
        assert!(ignored(&["--scheme", "stepped", "--dt", "0.02"]).is_empty());
        assert_eq!(
            ignored(&[
                "--scheme",
                "stepped",
                "--epoch",
                "2",
                "--majorant",
                "maximum"
            ]),
            ["--epoch", "--majorant"]
        );
        assert_eq!(ignored(&["--tc", "1e-4"]), ["--tc"]);
        assert!(ignored(&["--method", "md", "--tc", "1e-4", "--windows", "10"]).is_empty());
        assert_eq!(
            ignored(&["--method", "md", "--replicas", "4", "--observe", "rheology"]),
            ["--replicas", "--observe"]
        );
        assert_eq!(
            ignored(&[
                "--method",
                "grad",
                "--seed",
                "3",
                "--boltzmann",
                "--phi",
                "0.1"
            ]),
            ["--seed", "--boltzmann"]
        );
        assert_eq!(
            ignored(&["--method", "navier-stokes", "--preset", "quick"]),
            ["--preset"]
        );
    }

    #[test]
    fn checkpoints_belong_to_the_settings_not_the_order_of_the_flags() {
        let a = options(&["--method", "md", "--seed", "3", "--particles", "500"]);
        let b = options(&[
            "--particles",
            "500",
            "--json",
            "--method",
            "md",
            "--seed",
            "3",
        ]);
        let c = options(&["--method", "md", "--seed", "4", "--particles", "500"]);
        let d = options(&[
            "--checkpoint",
            "x",
            "--method",
            "md",
            "--seed",
            "3",
            "--particles",
            "5e2",
        ]);
        assert_eq!(a.run_flags, b.run_flags);
        assert_eq!(a.run_flags, d.run_flags);
        assert_ne!(a.run_flags, c.run_flags);
    }

    #[test]
    fn bad_flags_are_refused_with_their_name() {
        let refused = |args: &[&str]| {
            let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
            parse(&args).expect_err("must be refused")
        };
        assert!(refused(&["--bogus"]).contains("unknown flag '--bogus'"));
        assert!(refused(&["--phi", "x"]).starts_with("--phi:"));
        assert!(refused(&["--particles", "2.5e0"]).contains("not a whole number"));
        assert!(refused(&["--scheme", "rk4"]).starts_with("--scheme:"));
        assert!(refused(&["--dim", "4"]).starts_with("--dim:"));
        assert!(refused(&["--seed"]).contains("needs a value"));
    }

    #[test]
    fn rough_flags_select_the_rough_rule() {
        assert_eq!(options(&["--alpha", "0.8"]).roughness(), None);
        let r = |args: &[&str]| options(args).roughness().expect("rough");
        assert_eq!(
            r(&["--beta", "0.5"]),
            Roughness {
                beta: [[0.5; 2]; 2],
                inertia: 0.5
            }
        );
        let mixed = r(&["--dim", "3", "--beta12", "0.2", "--beta", "0.1"]);
        assert_eq!(mixed.beta, [[0.1, 0.2], [0.2, 0.1]]);
        assert_eq!(mixed.inertia, 0.4);
        assert_eq!(r(&["--beta22", "1"]).beta, [[-1.0, -1.0], [-1.0, 1.0]]);
        assert_eq!(
            r(&["--inertia", "0.3"]),
            Roughness {
                beta: [[-1.0; 2]; 2],
                inertia: 0.3
            }
        );
        assert_ne!(
            options(&["--method", "md"]).run_flags,
            options(&["--method", "md", "--beta", "-1"]).run_flags
        );
        assert_eq!(
            ignored(&[
                "--beta", "0", "--beta11", "0", "--beta22", "0", "--beta12", "0"
            ]),
            ["--beta"]
        );
        assert!(ignored(&["--method", "md", "--beta", "0", "--beta12", "0.5"]).is_empty());
    }

    #[test]
    fn bad_rough_flags_are_refused_with_their_name() {
        let refused = |args: &[&str]| {
            let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
            parse(&args).expect_err("must be refused")
        };
        for flag in ["--beta", "--beta11", "--beta22", "--beta12"] {
            for bad in ["1.5", "-1.01", "NaN"] {
                let message = refused(&[flag, bad]);
                assert!(message.starts_with(&format!("{flag}: ")), "{message}");
                assert!(message.contains("outside [-1, 1]"), "{message}");
            }
        }
        for bad in ["0", "0.7", "-0.4"] {
            assert!(refused(&["--inertia", bad]).starts_with("--inertia: "));
        }
        assert!(refused(&["--beta12", "rough"]).starts_with("--beta12:"));
        let theory = refused(&["--method", "grad", "--beta", "0.5", "--beta12", "0"]);
        assert!(
            theory.starts_with("--beta, --beta12: ")
                && theory.contains("only for the cooling state"),
            "{theory}"
        );
        // The cooling state has the rough theory.
        let cooling = [
            "--method",
            "navier-stokes",
            "--shear-rate",
            "0",
            "--beta12",
            "0",
        ];
        let args: Vec<String> = cooling.iter().map(|a| a.to_string()).collect();
        let o = parse(&args).unwrap();
        let out = solve::<2>(&o).unwrap();
        assert_eq!(out.rheology.rotational_temperature_ratios.len(), 2);

        // One species of spheres: the closed form of the Maxwellian theory's T_rot/T_tr.
        let one = [
            "--method",
            "grad",
            "--dim",
            "3",
            "--shear-rate",
            "0",
            "--x1",
            "1",
            "--mass-ratio",
            "1",
            "--beta",
            "0.5",
            "--inertia",
            "0.4",
        ];
        let args: Vec<String> = one.iter().map(|a| a.to_string()).collect();
        let r = solve::<3>(&parse(&args).unwrap()).unwrap().rheology;
        assert!((r.rotational_temperature_ratios[0].mean - 0.8670773812622).abs() < 1e-12);
    }

    /// A tiny run of `args` as the driver's JSON, timing fields aside.
    fn json_of(args: &[&str]) -> String {
        let mut all = vec!["--alpha", "0.7", "--particles", "300", "--warmup", "30"];
        all.extend(["--collisions-per-particle", "10", "--windows", "3"]);
        all.extend(args);
        all.push("--quiet");
        let o = options(&all);
        let json = print_json(&o, &solve::<2>(&o).expect("a run"));
        let timing =
            |f: &str| f.starts_with("\"wall_seconds\"") || f.starts_with("\"collisions_per");
        json.split(", ")
            .filter(|f| !timing(f))
            .collect::<Vec<_>>()
            .join(", ")
    }

    #[test]
    fn rough_runs_report_spins_and_smooth_runs_do_not() {
        let rough_keys = [
            "\"beta\"",
            "\"inertia\"",
            "\"trot_over_ttr\"",
            "\"mean_spin\"",
            "\"total\"",
        ];
        for method in ["esmc", "md"] {
            let smooth = json_of(&["--method", method]);
            assert!(rough_keys.iter().all(|k| !smooth.contains(k)), "{smooth}");
            let rough = json_of(&["--method", method, "--beta", "0.5"]);
            assert!(rough_keys.iter().all(|k| rough.contains(k)), "{rough}");
            assert!(rough.contains("\"beta\": [[5e-1, 5e-1], [5e-1, 5e-1]], \"inertia\": 5e-1"));
            for key in ["trot_over_ttr", "mean_spin"] {
                let list = rough.split(&format!("\"{key}\": [")).nth(1).unwrap();
                let list = &list[..list.find(']').unwrap()];
                assert_eq!(list.matches("\"mean\"").count(), 2, "{key}: {list}");
            }
        }
    }

    #[test]
    fn rough_runs_continue_from_their_checkpoints() {
        for method in ["esmc", "md"] {
            let path = std::env::temp_dir().join(format!(
                "rheology-rough-{method}-{}.ckpt",
                std::process::id()
            ));
            let path_text = path.to_str().unwrap();
            let _ = std::fs::remove_file(&path);
            let args = ["--method", method, "--beta12", "0.3", "--inertia", "0.4"];
            let plain = json_of(&args);
            let mut with = args.to_vec();
            with.extend(["--checkpoint", path_text]);
            assert_eq!(json_of(&with), plain);
            assert!(path.exists());
            // From the finished run's checkpoint: the same report again.
            assert_eq!(json_of(&with), plain);
            std::fs::remove_file(&path).unwrap();
        }
    }
}
