//! What each speed-against-accuracy knob buys: regenerates `docs/speed-accuracy.md` and its
//! figures.
//!
//! ```text
//! cargo run --release -p granular-rheology-tools --bin tradeoff                # the published page (about 25 min on 2 cores)
//! cargo run --release -p granular-rheology-tools --bin tradeoff -- --quick     # a smoke run into target/tradeoff-quick
//! cargo run --release -p granular-rheology-tools --bin tradeoff -- --out DIR --seeds 3 --fresh
//! ```
//!
//! Everything is measured at the reference paper's 2D state (φ = 0.2, α = 0.9, m1/m2 = 4,
//! x1 = 1/2, σ1 = σ2, a = 1). Each case runs `--seeds` times [2] with different seeds; its
//! cost is the process CPU time of the run (all threads together, so core-seconds, which
//! depend little on the machine's load or the thread count) and its error, per quantity, the
//! root mean square over the seeds of the relative deviation from a reference:
//!
//! - ESMC: one long exact-scheme run with many particles and replicas;
//! - MD: the 1/N extrapolation x(N) = x∞ + b/N of the particle-number scan, since MD at
//!   finite N is biased by its finite size.
//!
//! Every finished run is appended to `OUT/speed-accuracy/runs.csv`; a later call reuses the
//! rows whose case and seed match (an interrupted run resumes; `--fresh` starts over). The
//! page is `OUT/speed-accuracy.md`, the figures `OUT/speed-accuracy/*.svg`.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use granular_rheology::plot::{Figure, Marker, Panel, Series};
use granular_rheology::prelude::*;

/// The four reduced quantities of the paper's figures, in this order.
const QUANTITIES: [&str; 4] = ["mu", "theta", "Pi", "T1/T2"];

struct Options {
    quick: bool,
    out: PathBuf,
    seeds: u64,
    fresh: bool,
    quiet: bool,
}

const USAGE: &str = "usage: tradeoff [--quick] [--out DIR] [--seeds K] [--fresh] [--quiet]";

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        quick: false,
        out: PathBuf::from("docs"),
        seeds: 2,
        fresh: false,
        quiet: false,
    };
    let mut out_given = false;
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--quick" => o.quick = true,
            "--fresh" => o.fresh = true,
            "--quiet" => o.quiet = true,
            "--out" => {
                o.out = PathBuf::from(it.next().ok_or("--out needs a directory")?);
                out_given = true;
            }
            "--seeds" => {
                let text = it.next().ok_or("--seeds needs a value")?;
                o.seeds = text
                    .parse()
                    .ok()
                    .filter(|&k| k >= 1)
                    .ok_or(format!("--seeds: '{text}' is not a count >= 1"))?;
            }
            "--help" | "-h" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown flag '{other}'\n{USAGE}")),
        }
    }
    if o.quick && !out_given {
        o.out = PathBuf::from("target/tradeoff-quick");
    }
    Ok(o)
}

use granular_rheology::point::{
    EsmcSettings, MdSettings, MethodSettings, MixtureSpec, PointControl, PointRequest, PointSpec,
    run_point,
};
use granular_rheology_tools::cpu_time;

/// CPU seconds used by this process so far, all threads together.
fn cpu_seconds() -> f64 {
    cpu_time::process_seconds().unwrap_or_else(|| {
        // Elsewhere wall time stands in: exact on an idle machine only.
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        START.get_or_init(Instant::now).elapsed().as_secs_f64()
    })
}

/// One finished run.
#[derive(Debug, Clone, Copy)]
struct Run {
    cpu: f64,
    wall: f64,
    collisions: u64,
    mean: [f64; 4],
    stderr: [f64; 4],
    /// MD only: the clustering index and the density deviation of the y-profile (NaN for
    /// ESMC, which is homogeneous by construction).
    clustering: f64,
    density_deviation: f64,
}

impl Run {
    fn of(r: &Rheology, cpu: f64, wall: f64, collisions: u64) -> Self {
        let all = [
            r.reduced_viscosity,
            r.reduced_temperature,
            r.reduced_pressure,
            Some(r.temperature_ratio),
        ];
        let mut run = Run {
            cpu,
            wall,
            collisions,
            mean: [f64::NAN; 4],
            stderr: [f64::NAN; 4],
            clustering: f64::NAN,
            density_deviation: f64::NAN,
        };
        for (q, e) in all.into_iter().enumerate() {
            if let Some(e) = e {
                run.mean[q] = e.mean;
                run.stderr[q] = e.std_error;
            }
        }
        run
    }

    fn row(&self, key: &str, seed: u64) -> Row {
        Row {
            case: key.to_string(),
            seed,
            cpu_seconds: self.cpu,
            wall_seconds: self.wall,
            collisions: self.collisions,
            mu: self.mean[0],
            mu_err: self.stderr[0],
            theta: self.mean[1],
            theta_err: self.stderr[1],
            pi: self.mean[2],
            pi_err: self.stderr[2],
            t1_t2: self.mean[3],
            t1_t2_err: self.stderr[3],
            clustering_index: self.clustering,
            density_deviation: self.density_deviation,
        }
    }

    fn from_row(r: &Row) -> Self {
        Run {
            cpu: r.cpu_seconds,
            wall: r.wall_seconds,
            collisions: r.collisions,
            mean: [r.mu, r.theta, r.pi, r.t1_t2],
            stderr: [r.mu_err, r.theta_err, r.pi_err, r.t1_t2_err],
            clustering: r.clustering_index,
            density_deviation: r.density_deviation,
        }
    }
}

/// One line of `runs.csv`.
#[derive(serde::Serialize, serde::Deserialize)]
struct Row {
    case: String,
    seed: u64,
    cpu_seconds: f64,
    wall_seconds: f64,
    collisions: u64,
    mu: f64,
    mu_err: f64,
    theta: f64,
    theta_err: f64,
    pi: f64,
    pi_err: f64,
    t1_t2: f64,
    t1_t2_err: f64,
    clustering_index: f64,
    density_deviation: f64,
}

/// A solver set-up, described by a unique key.
#[derive(Clone)]
enum Setup {
    Esmc {
        config: EsmcConfig,
        plan: RunPlan,
        boltzmann: bool,
    },
    Md {
        config: EdmdConfig,
        plan: RunPlan,
    },
}

fn collisions_of(length: RunLength) -> f64 {
    match length {
        RunLength::CollisionsPerParticle(c) => c,
        RunLength::Time(t) => t,
    }
}

impl Setup {
    fn esmc(particles: usize, replicas: usize, warm_up: f64, measure: f64, windows: usize) -> Self {
        Setup::Esmc {
            config: EsmcConfig {
                particles,
                replicas,
                ..EsmcConfig::default()
            },
            plan: RunPlan::steady_state()
                .warm_up(warm_up)
                .measure(measure)
                .windows(windows),
            boltzmann: false,
        }
    }

    fn md(particles: usize, warm_up: f64, measure: f64, windows: usize) -> Self {
        Setup::Md {
            config: EdmdConfig {
                particles,
                ..EdmdConfig::default()
            },
            plan: RunPlan::steady_state()
                .warm_up(warm_up)
                .measure(measure)
                .windows(windows),
        }
    }

    fn from_preset(preset: Preset, md: bool) -> Self {
        if md {
            let (config, plan) = preset.md();
            Setup::Md { config, plan }
        } else {
            let (config, plan) = preset.esmc();
            Setup::Esmc {
                config,
                plan,
                boltzmann: false,
            }
        }
    }

    fn with_esmc(mut self, change: impl FnOnce(&mut EsmcConfig)) -> Self {
        if let Setup::Esmc { config, .. } = &mut self {
            change(config);
        }
        self
    }

    fn boltzmann(mut self) -> Self {
        if let Setup::Esmc { boltzmann, .. } = &mut self {
            *boltzmann = true;
        }
        self
    }

    /// A key naming every setting that changes the result or the cost.
    fn key(&self) -> String {
        match self {
            Setup::Esmc {
                config,
                plan,
                boltzmann,
            } => {
                let scheme = match config.scheme {
                    Scheme::Exact => "exact".to_string(),
                    Scheme::Stepped { dt } => format!("stepped{dt}"),
                };
                let majorant = match config.majorant {
                    Majorant::ParticleBounds => "bounds",
                    Majorant::SpeciesMaximum => "maximum",
                };
                let observed = if config.observables == Observables::ALL {
                    "all"
                } else {
                    "rheology"
                };
                format!(
                    "esmc N{} R{} W{} M{} B{} {scheme} {majorant} {observed}{}",
                    config.particles,
                    config.replicas,
                    collisions_of(plan.warm_up),
                    collisions_of(plan.measure),
                    plan.windows,
                    if *boltzmann { " boltzmann" } else { "" }
                )
            }
            Setup::Md { config, plan } => format!(
                "md N{} W{} M{} B{}",
                config.particles,
                collisions_of(plan.warm_up),
                collisions_of(plan.measure),
                plan.windows
            ),
        }
    }

    /// One run through the library's one-point call. MD starts at T = 1, as the published
    /// page was measured (`steady_start: false`).
    fn run(&self, point: &PointSpec, seed: u64) -> Result<Run> {
        let mut point = point.clone();
        let method = match self {
            Setup::Esmc {
                config,
                plan,
                boltzmann,
            } => {
                point.mixture.boltzmann = *boltzmann;
                MethodSettings::Esmc(EsmcSettings {
                    config: *config,
                    run: plan.into(),
                })
            }
            Setup::Md { config, plan } => MethodSettings::Md(MdSettings {
                config: config.clone(),
                run: plan.into(),
                steady_start: false,
            }),
        };
        let (cpu, wall) = (cpu_seconds(), Instant::now());
        let request = PointRequest {
            point,
            method,
            seed,
            closure: None,
        };
        let report = run_point(&request, &PointControl::default())?;
        let collisions = report.counters.map_or(0, |c| c.collisions);
        let mut run = Run::of(
            &report.rheology,
            cpu_seconds() - cpu,
            wall.elapsed().as_secs_f64(),
            collisions,
        );
        if let (Some(c), Some(d)) = (
            report.diagnostics.clustering_index,
            report.diagnostics.density_deviation,
        ) {
            run.clustering = c;
            run.density_deviation = d;
        }
        Ok(run)
    }
}

/// The reference paper's 2D state: φ = 0.2, α = 0.9, m1/m2 = 4, x1 = 1/2, σ1 = σ2, a = 1.
fn paper_state() -> PointSpec {
    PointSpec {
        dimension: 2,
        mixture: MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2),
        shear_rate: 1.0,
        rough: None,
    }
}

/// Runs and remembers: results by case key and seed, backed by the CSV file.
struct Store {
    point: PointSpec,
    done: HashMap<(String, u64), Run>,
    file: csv::Writer<std::fs::File>,
    quiet: bool,
}

impl Store {
    fn open(path: &Path, fresh: bool, quiet: bool) -> std::io::Result<Self> {
        let mut done = HashMap::new();
        if fresh {
            let _ = std::fs::remove_file(path);
        } else if let Ok(mut reader) = csv::Reader::from_path(path) {
            // A row cut short by an interruption does not parse and is run again.
            for row in reader.deserialize::<Row>().filter_map(|r| r.ok()) {
                done.insert((row.case.clone(), row.seed), Run::from_row(&row));
            }
        }
        let new = !path.exists();
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)?;
        let file = csv::WriterBuilder::new().has_headers(new).from_writer(file);
        Ok(Self {
            point: paper_state(),
            done,
            file,
            quiet,
        })
    }

    fn get(&mut self, setup: &Setup, seed: u64) -> Result<Run> {
        let key = setup.key();
        if let Some(run) = self.done.get(&(key.clone(), seed)) {
            return Ok(*run);
        }
        if !self.quiet {
            eprint!("{key} seed {seed} ... ");
        }
        let run = setup.run(&self.point, seed)?;
        if !self.quiet {
            eprintln!("{:.2} CPU s", run.cpu);
        }
        let io = |e: &dyn std::fmt::Display| Error::Io {
            path: "runs.csv".into(),
            message: e.to_string(),
        };
        self.file
            .serialize(run.row(&key, seed))
            .map_err(|e| io(&e))?;
        self.file.flush().map_err(|e| io(&e))?;
        self.done.insert((key, seed), run);
        Ok(run)
    }

    /// The runs of `setup` for seeds 1..=k.
    fn runs(&mut self, setup: &Setup, seeds: u64) -> Result<Vec<Run>> {
        (1..=seeds).map(|s| self.get(setup, s)).collect()
    }
}

/// A case as reported: its runs and their error against a reference.
struct Case {
    group: &'static str,
    label: String,
    /// The knob's setting as a number (N, R, collisions, dt), NaN where it has none.
    value: f64,
    runs: Vec<Run>,
}

impl Case {
    fn cpu(&self) -> f64 {
        median(self.runs.iter().map(|r| r.cpu).collect())
    }
    fn collisions(&self) -> f64 {
        self.runs.iter().map(|r| r.collisions as f64).sum::<f64>() / self.runs.len() as f64
    }
    /// A case outside the tables (a baseline).
    fn unlabelled(runs: Vec<Run>) -> Self {
        Case {
            group: "",
            label: String::new(),
            value: f64::NAN,
            runs,
        }
    }
    /// Mean of quantity `q` over the seeds and its standard error, from the runs' own.
    fn average(&self, q: usize) -> (f64, f64) {
        let k = self.runs.len() as f64;
        let mean = self.runs.iter().map(|run| run.mean[q]).sum::<f64>() / k;
        let var = self
            .runs
            .iter()
            .map(|run| run.stderr[q].powi(2))
            .sum::<f64>()
            / (k * k);
        (mean, var.sqrt())
    }
    /// Mean over the seeds of any per-run number.
    fn mean_of(&self, f: impl Fn(&Run) -> f64) -> f64 {
        self.runs.iter().map(f).sum::<f64>() / self.runs.len() as f64
    }
    /// Accuracy per second: 1/(mean square error × cost).
    fn efficiency(&self, reference: &Reference) -> f64 {
        1.0 / (overall(&self.error(reference)) * self.cpu())
    }
    /// RMS relative deviation from the reference per quantity, over the seeds: the raw
    /// measured error, noisy with few seeds.
    fn deviation(&self, reference: &Reference) -> [f64; 4] {
        std::array::from_fn(|q| {
            let k = self.runs.len() as f64;
            let r = reference.mean[q];
            (self
                .runs
                .iter()
                .map(|run| ((run.mean[q] - r) / r).powi(2))
                .sum::<f64>()
                / k)
                .sqrt()
        })
    }
    /// Mean relative deviation from the reference and its standard error (the runs' own
    /// error bars and the reference's).
    fn bias(&self, reference: &Reference) -> [(f64, f64); 4] {
        std::array::from_fn(|q| {
            let r = reference.mean[q];
            let (mean, err) = self.average(q);
            let var = err * err + reference.stderr[q].powi(2);
            ((mean - r) / r, var.sqrt() / r)
        })
    }
    /// The runs' own relative standard errors, root mean square over the seeds.
    fn reported(&self, reference: &Reference) -> [f64; 4] {
        std::array::from_fn(|q| {
            let k = self.runs.len() as f64;
            (self
                .runs
                .iter()
                .map(|run| run.stderr[q].powi(2))
                .sum::<f64>()
                / k)
                .sqrt()
                / reference.mean[q]
        })
    }
    /// Expected relative error of one run, √(s² + β²): s its own standard error and β² the
    /// squared bias less its sampling noise (zero when the bias is not significant). Far
    /// steadier with few seeds than [`Case::deviation`], which checks it.
    fn error(&self, reference: &Reference) -> [f64; 4] {
        let s = self.reported(reference);
        let b = self.bias(reference);
        std::array::from_fn(|q| {
            let excess = (b[q].0 * b[q].0 - b[q].1 * b[q].1).max(0.0);
            (s[q] * s[q] + excess).sqrt()
        })
    }
}

/// What errors are measured against: values and their standard errors.
#[derive(Debug, Clone, Copy)]
struct Reference {
    mean: [f64; 4],
    stderr: [f64; 4],
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Mean square of the four relative errors: one number to rank cases by.
fn overall(e: &[f64; 4]) -> f64 {
    e.iter().map(|x| x * x).sum::<f64>() / 4.0
}

fn pct(x: f64) -> String {
    if !x.is_finite() {
        "—".into()
    } else if x.abs() >= 0.1 {
        format!("{:.2}", 100.0 * x)
    } else {
        format!("{:.3}", 100.0 * x)
    }
}

/// The error-against-cost figure of a list of cases, one series per group.
fn error_figure(title: &str, cases: &[&Case], reference: &Reference) -> Figure {
    let mut groups: Vec<&'static str> = Vec::new();
    for c in cases {
        if !groups.contains(&c.group) {
            groups.push(c.group);
        }
    }
    let markers = [Marker::Circle, Marker::Triangle, Marker::Square];
    let panels = std::array::from_fn(|q| Panel {
        y_label: format!("log10 relative error of {}", QUANTITIES[q]),
        series: groups
            .iter()
            .enumerate()
            .map(|(g, group)| {
                let mut points: Vec<(f64, f64, f64)> = cases
                    .iter()
                    .filter(|c| c.group == *group)
                    .map(|c| (c.cpu().log10(), c.error(reference)[q].log10(), 0.0))
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Series {
                    label: group.to_string(),
                    marker: markers[g % markers.len()],
                    points,
                }
            })
            .collect(),
    });
    Figure {
        title: title.into(),
        x_label: "log10 CPU seconds".into(),
        panels,
    }
}

/// Weighted least squares y = a + b u: (a, σ_a, b, σ_b, χ²/dof).
fn linear_fit(points: &[(f64, f64, f64)]) -> (f64, f64, f64, f64, f64) {
    let (mut s, mut su, mut suu, mut sy, mut suy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(u, y, e) in points {
        let w = 1.0 / (e * e);
        s += w;
        su += w * u;
        suu += w * u * u;
        sy += w * y;
        suy += w * u * y;
    }
    let delta = s * suu - su * su;
    let a = (suu * sy - su * suy) / delta;
    let b = (s * suy - su * sy) / delta;
    let chi2: f64 = points
        .iter()
        .map(|&(u, y, e)| ((y - a - b * u) / e).powi(2))
        .sum();
    let dof = (points.len() as f64 - 2.0).max(1.0);
    (a, (suu / delta).sqrt(), b, (s / delta).sqrt(), chi2 / dof)
}

/// The plan of measurements, scaled down by `--quick`.
struct Plan {
    reference: Setup,
    baseline: Setup,
    particles: Vec<usize>,
    replicas: Vec<usize>,
    lengths: Vec<f64>,
    steps: Vec<f64>,
    presets: Vec<Preset>,
    md_particles: Vec<usize>,
    md_lengths: Vec<f64>,
    md_baseline: (usize, f64, f64, usize),
    throughput: Throughput,
}

/// Sizes of the pay-for-what-you-model runs.
#[derive(Clone, Copy)]
struct Throughput {
    /// ESMC particles and replicas.
    particles: usize,
    replicas: usize,
    /// MD particles.
    md_particles: usize,
    /// Warm-up and measurement in collisions per particle, ESMC and MD (a short MD run, so
    /// that the cooling gas has no time to cluster).
    warm_up: f64,
    measure: f64,
    md_measure: f64,
    windows: usize,
    /// Pairs of runs (full model, scene) per scene.
    rounds: u64,
}

/// One timed run: particles, replicas, warm-up, measurement, windows.
type RunSize = (usize, usize, f64, f64, usize);

impl Plan {
    fn new(quick: bool) -> Self {
        if quick {
            Plan {
                reference: Setup::esmc(5_000, 4, 50.0, 1000.0, 20),
                baseline: Setup::esmc(2_000, 4, 50.0, 200.0, 20),
                particles: vec![500, 2_000, 5_000],
                replicas: vec![1, 2, 4],
                lengths: vec![50.0, 100.0, 200.0],
                steps: vec![0.5, 0.1],
                presets: vec![Preset::Quick],
                md_particles: vec![250, 500, 1_000],
                md_lengths: vec![100.0, 200.0],
                md_baseline: (500, 50.0, 200.0, 10),
                throughput: Throughput {
                    particles: 5_000,
                    replicas: 2,
                    md_particles: 500,
                    warm_up: 10.0,
                    measure: 50.0,
                    md_measure: 50.0,
                    windows: 5,
                    rounds: 3,
                },
            }
        } else {
            Plan {
                reference: Setup::esmc(50_000, 16, 200.0, 3000.0, 50),
                baseline: Setup::from_preset(Preset::Standard, false),
                particles: vec![500, 2_000, 5_000, 20_000, 100_000],
                replicas: vec![1, 2, 4, 8, 16],
                lengths: vec![50.0, 100.0, 200.0, 400.0, 1600.0],
                steps: vec![0.5, 0.2, 0.1, 0.05, 0.02],
                presets: Preset::ALL.to_vec(),
                md_particles: vec![250, 500, 1_000, 2_000, 4_000, 8_000],
                md_lengths: vec![100.0, 200.0, 500.0, 1000.0, 2000.0],
                md_baseline: (2_000, 100.0, 500.0, 20),
                throughput: Throughput {
                    particles: 20_000,
                    replicas: 2,
                    md_particles: 2_000,
                    warm_up: 20.0,
                    measure: 100.0,
                    md_measure: 100.0,
                    windows: 10,
                    rounds: 25,
                },
            }
        }
    }
}

fn esmc_cases(store: &mut Store, plan: &Plan, seeds: u64) -> Result<Vec<Case>> {
    let (n0, r0, w0, m0, b0) = match &plan.baseline {
        Setup::Esmc { config, plan, .. } => (
            config.particles,
            config.replicas,
            collisions_of(plan.warm_up),
            collisions_of(plan.measure),
            plan.windows,
        ),
        Setup::Md { .. } => unreachable!("the ESMC baseline is an ESMC set-up"),
    };
    let mut cases = Vec::new();
    let mut add = |store: &mut Store, group, label: String, value, setup: Setup| -> Result<()> {
        let runs = store.runs(&setup, seeds)?;
        cases.push(Case {
            group,
            label,
            value,
            runs,
        });
        Ok(())
    };
    for &n in &plan.particles {
        add(
            store,
            "particles",
            format!("N = {n}"),
            n as f64,
            Setup::esmc(n, r0, w0, m0, b0),
        )?;
    }
    for &r in &plan.replicas {
        add(
            store,
            "replicas",
            format!("R = {r}"),
            r as f64,
            Setup::esmc(n0, r, w0, m0, b0),
        )?;
    }
    for &c in &plan.lengths {
        add(
            store,
            "run length",
            format!("{c} collisions/particle"),
            c,
            Setup::esmc(n0, r0, w0, c, b0),
        )?;
    }
    for &dt in &plan.steps {
        add(
            store,
            "stepped scheme",
            format!("dt = {dt}"),
            dt,
            plan.baseline
                .clone()
                .with_esmc(|c| c.scheme = Scheme::Stepped { dt }),
        )?;
    }
    add(
        store,
        "majorant",
        "species maximum".into(),
        f64::NAN,
        plan.baseline
            .clone()
            .with_esmc(|c| c.majorant = Majorant::SpeciesMaximum),
    )?;
    add(
        store,
        "observables",
        "rheology only".into(),
        f64::NAN,
        plan.baseline
            .clone()
            .with_esmc(|c| c.observables = Observables::RHEOLOGY_ONLY),
    )?;
    add(
        store,
        "Boltzmann",
        "Boltzmann limit".into(),
        f64::NAN,
        plan.baseline.clone().boltzmann(),
    )?;
    for &p in &plan.presets {
        add(
            store,
            "presets",
            format!("{p}"),
            f64::NAN,
            Setup::from_preset(p, false),
        )?;
    }
    Ok(cases)
}

fn md_cases(store: &mut Store, plan: &Plan, seeds: u64) -> Result<Vec<Case>> {
    let (n0, w0, m0, b0) = plan.md_baseline;
    let mut cases = Vec::new();
    for &n in &plan.md_particles {
        let runs = store.runs(&Setup::md(n, w0, m0, b0), seeds)?;
        cases.push(Case {
            group: "particles",
            label: format!("N = {n}"),
            value: n as f64,
            runs,
        });
    }
    for &c in &plan.md_lengths {
        let runs = store.runs(&Setup::md(n0, w0, c, b0), seeds)?;
        cases.push(Case {
            group: "run length",
            label: format!("{c} collisions/particle"),
            value: c,
            runs,
        });
    }
    for &p in &plan.presets {
        let runs = store.runs(&Setup::from_preset(p, true), seeds)?;
        cases.push(Case {
            group: "presets",
            label: format!("{p}"),
            value: f64::NAN,
            runs,
        });
    }
    Ok(cases)
}

/// Collisions per CPU-second of one run of a scene (the MD start-up is not counted), and the
/// work per collision: candidates (ESMC) or events (MD).
fn throughput<const D: usize, S: ShearState<D> + Send + Sync>(
    mix: &DiscreteMixture<D>,
    shear: S,
    md: bool,
    config: RunSize,
    observables: Observables,
    seed: u64,
) -> Result<(f64, f64)>
where
    Dim<D>: Dimension,
{
    throughput_of(mix, SmoothInelastic, shear, md, config, observables, seed)
}

/// [`throughput`] with the collision rule `rule`.
#[allow(clippy::too_many_arguments)]
fn throughput_of<const D: usize, K: EnskogCollision + Clone, S: ShearState<D> + Send + Sync>(
    mix: &DiscreteMixture<D>,
    rule: K,
    shear: S,
    md: bool,
    config: RunSize,
    observables: Observables,
    seed: u64,
) -> Result<(f64, f64)>
where
    Dim<D>: Dimension,
{
    let (particles, replicas, warm_up, measure, windows) = config;
    let plan = RunPlan::steady_state()
        .warm_up(warm_up)
        .measure(measure)
        .windows(windows)
        .require_steady(false);
    if md {
        let config = EdmdConfig {
            particles,
            seed,
            ..EdmdConfig::default()
        };
        let mut solver = Edmd::builder(mix)
            .rule(rule)
            .shear(shear)
            .config(config)
            .build()?;
        let cpu = cpu_seconds();
        let counters = solver.run(&plan, &mut ())?.counters;
        let collisions = counters.collisions as f64;
        Ok((
            collisions / (cpu_seconds() - cpu),
            counters.candidates as f64 / collisions,
        ))
    } else {
        let config = EsmcConfig {
            particles,
            replicas,
            seed,
            observables,
            ..EsmcConfig::default()
        };
        let cpu = cpu_seconds();
        let counters = Esmc::builder(mix)
            .rule(rule)
            .shear(shear)
            .config(config)
            .run_replicas(&plan)?
            .counters;
        let collisions = counters.collisions as f64;
        Ok((
            collisions / (cpu_seconds() - cpu),
            counters.candidates as f64 / collisions,
        ))
    }
}

/// The processor the costs were measured on, as the platform names it: costs differ by
/// several times between machines, so a page states its own.
fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find_map(|l| l.strip_prefix("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, name)| name.trim().to_string());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    match model {
        Some(name) => format!("{name}, {cores} cores"),
        None => format!(
            "an unnamed processor ({} on {}), {cores} cores",
            std::env::consts::ARCH,
            std::env::consts::OS
        ),
    }
}

/// How much of the case table was measured by this call.
fn reuse_note(seconds: f64) -> String {
    if seconds < 1.0 {
        "every case reused from `speed-accuracy/runs.csv`; the pay-for-what-you-model table is \
         measured afresh"
            .to_string()
    } else {
        format!(
            "{seconds:.0} s of wall time for the cases not reused from `speed-accuracy/runs.csv`"
        )
    }
}

/// One-sided sign test: the probability of at least `wins` wins in `rounds` fair coin tosses.
fn sign_test(wins: usize, rounds: usize) -> f64 {
    let mut binomial = 1.0; // C(rounds, k), built up from k = 0
    let mut tail = 0.0;
    for k in 0..=rounds {
        if k >= wins {
            tail += binomial;
        }
        binomial *= (rounds - k) as f64 / (k + 1) as f64;
    }
    tail / 2f64.powi(rounds as i32)
}

/// A scene of the pay-for-what-you-model table: a label and one timed run per seed.
type Scene<'a> = (&'static str, Box<dyn Fn(u64) -> Result<(f64, f64)> + 'a>);

fn pay_for_what_you_model(plan: &Plan, page: &mut String, quiet: bool) -> Result<()> {
    let binary = |boltzmann: bool| {
        let b = DiscreteMixture::<2>::binary()
            .mass_ratio(4.0)
            .restitution(0.9)
            .packing_fraction(0.2);
        if boltzmann { b.boltzmann() } else { b }.build()
    };
    let one = |boltzmann: bool| {
        let b = DiscreteMixture::<2>::builder()
            .species(1.0, 1.0, 1.0)
            .restitution(0.9)
            .packing_fraction(0.2);
        if boltzmann { b.boltzmann() } else { b }.build()
    };
    let (enskog, dilute, single, single_dilute) =
        (binary(false)?, binary(true)?, one(false)?, one(true)?);
    // The full model made rough: what spins cost.
    let rough = granular_rheology::collision::RoughInelastic::new(&enskog).beta(0.5)?;
    let shear = UniformShear::new(1.0)?;
    let size = plan.throughput;
    let t = (
        size.particles,
        size.replicas,
        size.warm_up,
        size.measure,
        size.windows,
    );
    let tm = (
        size.md_particles,
        1,
        size.warm_up,
        size.md_measure,
        size.windows,
    );
    let all = Observables::ALL;
    let no_moments = Observables {
        velocity_moments: false,
        ..all
    };
    let only = Observables::RHEOLOGY_ONLY;
    let esmc: Vec<Scene> = vec![
        (
            "full model: 2 species, Enskog, shear, all observables",
            Box::new(|s| throughput(&enskog, shear, false, t, all, s)),
        ),
        (
            "zero shear (homogeneous cooling, rescaled)",
            Box::new(|s| throughput(&enskog, HomogeneousCooling, false, t, all, s)),
        ),
        (
            "Boltzmann limit",
            Box::new(|s| throughput(&dilute, shear, false, t, all, s)),
        ),
        (
            "one species",
            Box::new(|s| throughput(&single, shear, false, t, all, s)),
        ),
        (
            "no velocity moments (a2 unobserved)",
            Box::new(|s| throughput(&enskog, shear, false, t, no_moments, s)),
        ),
        (
            "rheology only (sampled kinetic tensor, no a2)",
            Box::new(|s| throughput(&enskog, shear, false, t, only, s)),
        ),
        (
            "all four: one species, Boltzmann, zero shear, rheology only",
            Box::new(|s| throughput(&single_dilute, HomogeneousCooling, false, t, only, s)),
        ),
        (
            "rough particles added (β = 0.5): spins stored, turned and observed",
            Box::new(|s| throughput_of(&enskog, rough.clone(), shear, false, t, all, s)),
        ),
    ];
    let md: Vec<Scene> = vec![
        (
            "full model: 2 species, shear",
            Box::new(|s| throughput(&enskog, shear, true, tm, all, s)),
        ),
        (
            "zero shear (homogeneous cooling)",
            Box::new(|s| throughput(&enskog, HomogeneousCooling, true, tm, all, s)),
        ),
        (
            "one species, shear",
            Box::new(|s| throughput(&single, shear, true, tm, all, s)),
        ),
        (
            "rough particles added (β = 0.5): spins stored, turned and observed",
            Box::new(|s| throughput_of(&enskog, rough.clone(), shear, true, tm, all, s)),
        ),
    ];
    let repeats = size.rounds;
    writeln!(
        page,
        "## A scene pays only for what it models\n\n\
         Collisions per CPU-second (warm-up and measurement together) of the same 2D state with \
         one ingredient removed at a time. ESMC: N = {}, {} replicas, {} + {} collisions per \
         particle; MD: N = {}, {} + {} collisions per particle (short, so that the cooling gas \
         does not cluster), its start-up not counted. Short runs are paired more tightly in \
         time, which matters more here than the length of each. The one-species scene has m = σ = 1 at \
         the same φ and α. Each scene runs {repeats} times, each time right before or right \
         after (in turn) a run of the full model with the same seed, so that a change of the \
         machine's load hits both alike, and its ratio to the full model is taken within each \
         such pair. A scene counts as measurably cheaper when a one-sided sign test over the \
         pairs gives p < 0.01: the chance that a scene no faster than the full model wins that \
         many pairs or more.\n",
        size.particles,
        size.replicas,
        size.warm_up,
        size.measure,
        size.md_particles,
        size.warm_up,
        size.md_measure,
    )
    .unwrap();
    // Per solver: each scene's median ratio to the full model, its work per collision, and
    // whether it was measurably cheaper.
    let mut summary: Vec<(Vec<f64>, Vec<f64>, Vec<bool>)> = Vec::new();
    for (name, scenes) in [("ESMC", &esmc), ("Event-driven MD", &md)] {
        // rates[k]: the scene's rates; paired[k]: the full model's rate beside each of them.
        let mut rates = vec![Vec::new(); scenes.len()];
        let mut paired = vec![Vec::new(); scenes.len()];
        let mut work = vec![0.0; scenes.len()];
        let (_, full) = &scenes[0];
        for (k, (label, scene)) in scenes.iter().enumerate().skip(1) {
            for seed in 1..=repeats {
                let ((rate, per_collision), (full_rate, full_work)) = if seed % 2 == 0 {
                    let f = full(seed)?;
                    (scene(seed)?, f)
                } else {
                    let r = scene(seed)?;
                    (r, full(seed)?)
                };
                if !quiet {
                    eprintln!(
                        "{name}: {label}: {rate:.3e} collisions per CPU-second, full model \
                         {full_rate:.3e}"
                    );
                }
                rates[k].push(rate);
                paired[k].push(full_rate);
                rates[0].push(full_rate);
                work[k] += per_collision / repeats as f64;
                work[0] += full_work / (repeats as f64 * (scenes.len() - 1) as f64);
            }
        }
        let unit = if name == "ESMC" {
            "candidates"
        } else {
            "events"
        };
        writeln!(
            page,
            "| {name} scene | collisions per CPU-second | relative to the full model | range over pairs | pairs won | sign test p | measurably cheaper | {unit} per collision |\n\
             |---|---|---|---|---|---|---|---|"
        )
        .unwrap();
        let (label, _) = &scenes[0];
        writeln!(
            page,
            "| {label} | {:.3e} | ×1 | | | | | {:.3} |",
            median(rates[0].clone()),
            work[0]
        )
        .unwrap();
        let mut relative = vec![1.0];
        let mut cheaper = vec![false];
        for ((((label, _), scene_rates), full_rates), per_collision) in
            scenes.iter().zip(&rates).zip(&paired).zip(&work).skip(1)
        {
            let ratios: Vec<f64> = scene_rates
                .iter()
                .zip(full_rates)
                .map(|(s, f)| s / f)
                .collect();
            relative.push(median(ratios.clone()));
            let faster = ratios.iter().filter(|&&x| x > 1.0).count();
            let p = sign_test(faster, ratios.len());
            cheaper.push(p < 0.01);
            let (low, high) = ratios
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
            writeln!(
                page,
                "| {label} | {:.3e} | ×{:.2} | {low:.2}–{high:.2} | {faster}/{repeats} | {p:.1e} | {} | {per_collision:.3} |",
                median(scene_rates.clone()),
                median(ratios),
                if p < 0.01 { "yes" } else { "no" }
            )
            .unwrap();
        }
        page.push('\n');
        summary.push((relative, work, cheaper));
    }
    // The scenes that save little or nothing, and why: MD's work per event does not depend
    // on the species, and a2 is one pass over the particles per epoch.
    let (esmc_relative, _, esmc_cheaper) = &summary[0];
    let (md_relative, md_work, _) = &summary[1];
    let a2_verdict = if esmc_cheaper[4] {
        "measurable here, but small"
    } else {
        "not measurable"
    };
    writeln!(
        page,
        "Why two scenes save little or nothing:\n\n\
         - MD with one species: the species enter the event loop only through a table lookup \
         of σ_ij per predicted pair, of the pair's masses and α_ij per collision and of the \
         mass in each flight integral, so a second species costs nothing measurable. Per \
         event the one-species scene runs at ×{:.2} the full model; it is ×{:.2} per \
         collision because the one-component gas makes {:.3} events per collision (mostly \
         cell crossings) against {:.3}: a property of its dynamics, not an overhead.\n\
         - ESMC without a2 alone (×{:.2}, {a2_verdict}): the velocity moments are one pass \
         over the particles at each epoch start, and an epoch (at most one mean free time) \
         holds up to about N/2 collisions. Dropping them together with the exact kinetic \
         integrals (rheology only) is what pays.\n",
        md_relative[2] * md_work[2] / md_work[0],
        md_relative[2],
        md_work[2],
        md_work[0],
        esmc_relative[4],
    )
    .unwrap();
    // The last row of each table adds an ingredient instead of removing one.
    writeln!(
        page,
        "What spin costs: the rough rows add an ingredient. Rough particles (`RoughInelastic`) \
         store a spin per particle, evaluate the contact point's slip and turn both spins in \
         every collision, and integrate the spin moments over the window: ×{:.2} the smooth \
         full model in ESMC and ×{:.2} in MD. A smooth run carries none of it: the solvers \
         branch on the rule's `SPIN` constant at compile time and allocate no spin, and with \
         β = −1 the rough rule gives the smooth run's numbers bit for bit \
         (`tests/rough.rs`).\n",
        esmc_relative[esmc_relative.len() - 1],
        md_relative[md_relative.len() - 1],
    )
    .unwrap();
    Ok(())
}

fn write_case_table(page: &mut String, cases: &[&Case], reference: &Reference, baseline: f64) {
    writeln!(
        page,
        "| knob | setting | CPU s | collisions | error μ % | error θ % | error Π % | error T1/T2 % | \
         RMS deviation μ, T1/T2 % | bias μ % | bias T1/T2 % | accuracy per second |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    .unwrap();
    for c in cases {
        let e = c.error(reference);
        let d = c.deviation(reference);
        let b = c.bias(reference);
        writeln!(
            page,
            "| {} | {} | {:.3} | {:.3e} | {} | {} | {} | {} | {}, {} | {} ± {} | {} ± {} | ×{:.2} |",
            c.group,
            c.label,
            c.cpu(),
            c.collisions(),
            pct(e[0]),
            pct(e[1]),
            pct(e[2]),
            pct(e[3]),
            pct(d[0]),
            pct(d[3]),
            pct(b[0].0),
            pct(b[0].1),
            pct(b[3].0),
            pct(b[3].1),
            c.efficiency(reference) / baseline
        )
        .unwrap();
    }
    page.push('\n');
}

fn run(o: &Options) -> Result<()> {
    let dir = o.out.join("speed-accuracy");
    let io = |e: std::io::Error| Error::Io {
        path: dir.display().to_string(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(&dir).map_err(io)?;
    let mut store = Store::open(&dir.join("runs.csv"), o.fresh, o.quiet).map_err(io)?;
    let plan = Plan::new(o.quick);
    let started = Instant::now();

    // ESMC against its long reference.
    let reference = store.get(&plan.reference, 1000)?;
    let esmc_ref = Reference {
        mean: reference.mean,
        stderr: reference.stderr,
    };
    let esmc = esmc_cases(&mut store, &plan, o.seeds)?;
    let baseline_key = plan.baseline.key();
    let esmc_baseline =
        Case::unlabelled(store.runs(&plan.baseline, o.seeds)?).efficiency(&esmc_ref);

    // MD against its 1/N extrapolation.
    // MD is cheap and its block errors are shorter-ranged: twice the seeds.
    let md_seeds = 2 * o.seeds;
    let md = md_cases(&mut store, &plan, md_seeds)?;
    let scan: Vec<&Case> = md.iter().filter(|c| c.group == "particles").collect();
    // (1/N, mean, standard error) of each quantity along the particle scan.
    let scan_points: [Vec<(f64, f64, f64)>; 4] = std::array::from_fn(|q| {
        scan.iter()
            .zip(&plan.md_particles)
            .map(|(c, &n)| {
                let (mean, err) = c.average(q);
                (1.0 / n as f64, mean, err)
            })
            .collect()
    });
    let fits: Vec<(f64, f64, f64, f64, f64)> = scan_points.iter().map(|p| linear_fit(p)).collect();
    let md_reference = Reference {
        mean: std::array::from_fn(|q| fits[q].0),
        stderr: std::array::from_fn(|q| fits[q].1),
    };
    let md_baseline_setup = {
        let (n, w, m, b) = plan.md_baseline;
        Setup::md(n, w, m, b)
    };
    let md_baseline =
        Case::unlabelled(store.runs(&md_baseline_setup, md_seeds)?).efficiency(&md_reference);

    // Figures.
    let esmc_refs: Vec<&Case> = esmc.iter().collect();
    error_figure(
        "ESMC: error against cost (2D, phi = 0.2, alpha = 0.9, m1/m2 = 4)",
        &esmc_refs,
        &esmc_ref,
    )
    .save(&dir.join("esmc.svg"))?;
    let md_refs: Vec<&Case> = md.iter().collect();
    error_figure(
        "Event-driven MD: error against cost (2D, phi = 0.2, alpha = 0.9, m1/m2 = 4)",
        &md_refs,
        &md_reference,
    )
    .save(&dir.join("md.svg"))?;
    let finite_size = Figure {
        title: "Event-driven MD: finite-size effect and 1/N extrapolation".into(),
        x_label: "1/N".into(),
        panels: std::array::from_fn(|q| {
            let (a, _, b, _, _) = fits[q];
            let points = scan_points[q].clone();
            let u_max = points.iter().map(|p| p.0).fold(0.0, f64::max);
            Panel {
                y_label: QUANTITIES[q].into(),
                series: vec![
                    Series {
                        label: "MD".into(),
                        marker: Marker::Triangle,
                        points,
                    },
                    Series {
                        label: "fit x + b/N".into(),
                        marker: Marker::Line,
                        points: vec![(0.0, a, 0.0), (u_max, a + b * u_max, 0.0)],
                    },
                    Series {
                        label: "ESMC reference".into(),
                        marker: Marker::Square,
                        points: vec![(0.0, reference.mean[q], reference.stderr[q])],
                    },
                ],
            }
        }),
    };
    finite_size.save(&dir.join("md-finite-size.svg"))?;

    // The page.
    let cases_seconds = started.elapsed().as_secs_f64();
    let mut page = String::new();
    let command = if o.quick {
        "cargo run --release -p granular-rheology-tools --bin tradeoff -- --quick"
    } else {
        "cargo run --release -p granular-rheology-tools --bin tradeoff"
    };
    writeln!(
        page,
        "# Speed against accuracy\n\n\
         Generated by `{command}` (seeds per case: {} for ESMC, twice that for MD; {}; \
         costs measured on {}). Every number below is measured at the \
         reference paper's 2D state: hard disks, φ = 0.2, α = 0.9, m1/m2 = 4, x1 = 1/2, \
         σ1 = σ2, a = 1.\n\n\
         **Cost** is the process CPU time of a run (all threads; core-seconds), the median over \
         the seeds. **Error** is, per quantity, the expected relative error of one run, \
         √(s² + β²): s is the run's own standard error (root mean square over the seeds) and \
         β² the squared mean deviation from a reference less its sampling variance, counted \
         only where positive, so a bias enters once it is resolved. The measured root mean \
         square deviation over the seeds is listed beside it as a check: with few seeds it \
         scatters by a factor of about two around the error. The ESMC reference is one long \
         run (`{}`); its own relative standard errors are {} % (μ), {} % (θ), {} % (Π) and \
         {} % (T1/T2), and biases below about twice these are not resolved. The MD reference \
         is the 1/N extrapolation below. \"Accuracy per second\" is 1/(mean square error × \
         cost), the mean over the four quantities, relative to the standard preset (higher is \
         better); for a purely statistical error it does not depend on the run length.\n",
        o.seeds,
        reuse_note(cases_seconds),
        machine(),
        plan.reference.key(),
        pct(reference.stderr[0] / reference.mean[0]),
        pct(reference.stderr[1] / reference.mean[1]),
        pct(reference.stderr[2] / reference.mean[2]),
        pct(reference.stderr[3] / reference.mean[3]),
    )
    .unwrap();

    writeln!(page, "## Presets\n").unwrap();
    writeln!(
        page,
        "`granular_rheology::Preset` (also `--preset` of the `rheology` example). Errors against \
         the references as above.\n\n\
         | solver | preset | settings | CPU s | error μ % | error θ % | error Π % | error T1/T2 % |\n\
         |---|---|---|---|---|---|---|---|"
    )
    .unwrap();
    for (solver, cases, r, md) in [
        ("ESMC", &esmc, &esmc_ref, false),
        ("MD", &md, &md_reference, true),
    ] {
        for c in cases.iter().filter(|c| c.group == "presets") {
            let preset = Preset::from_name(&c.label).expect("preset label");
            let e = c.error(r);
            writeln!(
                page,
                "| {solver} | {} | `{}` | {:.3} | {} | {} | {} | {} |",
                c.label,
                Setup::from_preset(preset, md).key(),
                c.cpu(),
                pct(e[0]),
                pct(e[1]),
                pct(e[2]),
                pct(e[3])
            )
            .unwrap();
        }
    }
    page.push('\n');

    writeln!(
        page,
        "## ESMC\n\n\
         One knob at a time away from the standard preset (`{}`). ![ESMC error against cost](speed-accuracy/esmc.svg)\n\n\
         Reference values: μ = {:.5} ± {:.1e}, θ = {:.4} ± {:.1e}, Π = {:.4} ± {:.1e}, \
         T1/T2 = {:.5} ± {:.1e}.\n",
        baseline_key,
        reference.mean[0],
        reference.stderr[0],
        reference.mean[1],
        reference.stderr[1],
        reference.mean[2],
        reference.stderr[2],
        reference.mean[3],
        reference.stderr[3],
    )
    .unwrap();
    write_case_table(&mut page, &esmc_refs, &esmc_ref, esmc_baseline);

    writeln!(
        page,
        "## Event-driven MD\n\n\
         ### Finite-size effect\n\n\
         Weighted fit x(N) = x∞ + b/N to the particle scan ({} + {} collisions per particle). \
         The last columns give the finite-size shift b/N relative to x∞ at the smallest and \
         largest N. The ESMC column is the Enskog reference: the difference is the Enskog \
         equation's own error at this density, which no MD N removes (the paper finds 5–7 %).\n\n\
         ![MD finite size](speed-accuracy/md-finite-size.svg)\n\n\
         | quantity | x∞ | b | χ²/dof | b/N at N = {} % | b/N at N = {} % | ESMC | (MD x∞ − ESMC)/ESMC % |\n\
         |---|---|---|---|---|---|---|---|",
        plan.md_baseline.1,
        plan.md_baseline.2,
        plan.md_particles[0],
        plan.md_particles[plan.md_particles.len() - 1],
    )
    .unwrap();
    let (n_min, n_max) = (
        plan.md_particles[0] as f64,
        plan.md_particles[plan.md_particles.len() - 1] as f64,
    );
    for q in 0..4 {
        let (a, sa, b, sb, chi) = fits[q];
        writeln!(
            page,
            "| {} | {:.5} ± {:.1e} | {:.3} ± {:.1e} | {:.2} | {} | {} | {:.5} | {} |",
            QUANTITIES[q],
            a,
            sa,
            b,
            sb,
            chi,
            pct(b / (n_min * a)),
            pct(b / (n_max * a)),
            reference.mean[q],
            pct((a - reference.mean[q]) / reference.mean[q]),
        )
        .unwrap();
    }
    writeln!(
        page,
        "\nPer N (mean over the seeds; the clustering index is the variance over mean of the \
         particle counts in coarse cells, about 1 or below in a homogeneous fluid; the density \
         deviation is that of the y-profile over its binomial value):\n\n\
         | N | μ | θ | Π | T1/T2 | clustering index | density deviation |\n\
         |---|---|---|---|---|---|---|"
    )
    .unwrap();
    for (c, n) in scan.iter().zip(&plan.md_particles) {
        write!(page, "| {n} |").unwrap();
        for q in 0..4 {
            let (mean, err) = c.average(q);
            write!(page, " {mean:.4} ± {err:.1e} |").unwrap();
        }
        writeln!(
            page,
            " {:.2} | {:.2} |",
            c.mean_of(|r| r.clustering),
            c.mean_of(|r| r.density_deviation)
        )
        .unwrap();
    }
    page.push('\n');
    writeln!(
        page,
        "\n### Error against cost\n\n\
         Error against x∞. ![MD error against cost](speed-accuracy/md.svg)\n"
    )
    .unwrap();
    write_case_table(&mut page, &md_refs, &md_reference, md_baseline);

    pay_for_what_you_model(&plan, &mut page, o.quiet)?;
    page.push_str(&advice(
        &esmc,
        &esmc_ref,
        esmc_baseline,
        &md,
        &md_reference,
        md_baseline,
    ));

    let path = o.out.join("speed-accuracy.md");
    std::fs::write(&path, page).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    if !o.quiet {
        eprintln!(
            "wrote {} and {} in {:.0} s",
            path.display(),
            dir.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// The largest of the four errors of a case.
fn worst(c: &Case, r: &Reference) -> f64 {
    c.error(r).into_iter().fold(0.0, f64::max)
}

/// The closing advice. Every claim in it is computed from the measurements above, so it
/// stays true when the page is regenerated.
fn advice(
    esmc: &[Case],
    reference: &Reference,
    esmc_baseline: f64,
    md: &[Case],
    md_reference: &Reference,
    md_baseline: f64,
) -> String {
    let mut text = String::from(
        "## What to turn first\n\n\
         Cheapest measured set-up whose largest error (of μ, θ, Π and T1/T2) is below a \
         target; MD errors are against its own 1/N extrapolation, so they include the finite \
         size but not the Enskog–MD difference.\n\n\
         | target | ESMC set-up | CPU s | MD set-up | CPU s |\n|---|---|---|---|---|\n",
    );
    let cheapest = |cases: &[Case], r: &Reference, target: f64| {
        cases
            .iter()
            .filter(|c| worst(c, r) < target)
            .min_by(|a, b| a.cpu().total_cmp(&b.cpu()))
            .map(|c| {
                (
                    format!("{}: {}", c.group, c.label),
                    format!("{:.3}", c.cpu()),
                )
            })
            .unwrap_or(("none measured".into(), "—".into()))
    };
    for target in [0.03, 0.01, 0.003, 0.001, 0.0003] {
        let (e, ec) = cheapest(esmc, reference, target);
        let (m, mc) = cheapest(md, md_reference, target);
        writeln!(text, "| {} % | {e} | {ec} | {m} | {mc} |", 100.0 * target).unwrap();
    }
    text.push_str("\nBest accuracy per second of each knob, relative to the standard preset:\n\n");
    for (solver, cases, r, base) in [
        ("ESMC", esmc, reference, esmc_baseline),
        ("MD", md, md_reference, md_baseline),
    ] {
        let mut groups: Vec<&str> = Vec::new();
        for c in cases {
            if !groups.contains(&c.group) {
                groups.push(c.group);
            }
        }
        let mut best: Vec<(f64, &str, &str)> = groups
            .iter()
            .map(|g| {
                cases
                    .iter()
                    .filter(|c| c.group == *g)
                    .map(|c| (c.efficiency(r) / base, c.group, c.label.as_str()))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .expect("a group has cases")
            })
            .collect();
        best.sort_by(|a, b| b.0.total_cmp(&a.0));
        let list: Vec<String> = best
            .iter()
            .map(|(e, g, l)| format!("{g} ({l}: ×{e:.2})"))
            .collect();
        writeln!(text, "- {solver}: {}.", list.join(", ")).unwrap();
    }
    text.push_str(
        "\nParticles, replicas and run length only change how much is sampled: their accuracy \
         per second would be equal if the error were purely statistical, so their spread \
         (within a factor of about two here) is the noise of error bars from few seeds and \
         the fixed cost of each run's warm-up. What is not noise:\n\n",
    );
    // The stepped scheme's first-order bias in T1/T2, fitted through the origin.
    let stepped: Vec<&Case> = esmc
        .iter()
        .filter(|c| c.group == "stepped scheme")
        .collect();
    if !stepped.is_empty() {
        let (mut num, mut den) = (0.0, 0.0);
        for c in &stepped {
            num += c.bias(reference)[3].0 * c.value;
            den += c.value * c.value;
        }
        let slope = num / den;
        let finest = stepped
            .iter()
            .min_by(|a, b| a.value.total_cmp(&b.value))
            .expect("non-empty");
        let cost_ratio = finest.cpu() / esmc_baseline_cost(esmc);
        writeln!(
            text,
            "- The stepped scheme biases T1/T2 by about {:.1} % × dt (dt in mean free times, a \
             least-squares slope through the origin over dt = {}), and at dt = {} it costs \
             ×{:.1} the exact scheme for the same collisions. The exact scheme has no time \
             step: keep it.",
            100.0 * slope,
            stepped
                .iter()
                .map(|c| format!("{}", c.value))
                .collect::<Vec<_>>()
                .join(", "),
            finest.value,
            cost_ratio
        )
        .unwrap();
    }
    if let Some(b) = esmc.iter().find(|c| c.group == "Boltzmann") {
        let d = b.bias(reference);
        writeln!(
            text,
            "- The Boltzmann limit is a different model at φ = 0.2: μ {} %, θ {} %, Π {} %, \
             T1/T2 {} % off the Enskog values, for ×{:.2} the cost. Use it only where \
             φ → 0 is meant.",
            pct(d[0].0),
            pct(d[1].0),
            pct(d[2].0),
            pct(d[3].0),
            b.cpu() / esmc_baseline_cost(esmc)
        )
        .unwrap();
    }
    let scan: Vec<&Case> = md.iter().filter(|c| c.group == "particles").collect();
    if let (Some(small), Some(large)) = (scan.first(), scan.last()) {
        let d = small.bias(md_reference);
        writeln!(
            text,
            "- MD at {} lies {} % (μ) and {} % (T1/T2) below the extrapolation; the clustering \
             index grows from {:.2} there to {:.2} at {}, so the largest boxes begin to lose \
             homogeneity and a 1/N extrapolation mixes the finite size with that onset. Take \
             MD N from the middle of the scan and read the clustering index of every run.",
            small.label,
            pct(-d[0].0),
            pct(-d[3].0),
            small.mean_of(|r| r.clustering),
            large.mean_of(|r| r.clustering),
            large.label,
        )
        .unwrap();
    }
    text
}

/// CPU seconds of the standard ESMC preset.
fn esmc_baseline_cost(esmc: &[Case]) -> f64 {
    esmc.iter()
        .find(|c| c.group == "presets" && c.label == "standard")
        .map(|c| c.cpu())
        .unwrap_or(f64::NAN)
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
    match run(&options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tradeoff: {e}");
            ExitCode::FAILURE
        }
    }
}
