//! The reference paper's Figs. 1-6: Π, μ, θ and T1/T2 by ESMC (circles), event-driven MD
//! (triangles) and kinetic theory (lines).
//!
//! ```text
//! cargo run --release -p granular-rheology-tools --bin paper_figures -- --quick          # all six in a few minutes
//! cargo run --release -p granular-rheology-tools --bin paper_figures                     # small error bars
//! cargo run --release -p granular-rheology-tools --bin paper_figures -- --figures 1,6 --out figures --threads 2
//! ```
//!
//! Figs. 1-5: hard disks, x1 = 1/2, σ1 = σ2, against m1/m2 from 1 to 10, with the Boltzmann
//! (Grad) solution at the same packing: Fig. 1 φ = 0.05, α = 0.9; Fig. 2 φ = 0.05, α = 0.75;
//! Fig. 3 φ = 0.1, α = 0.9; Fig. 4 φ = 0.2, α = 0.9; Fig. 5 φ = 0.2, α = 0.75. Fig. 6: hard
//! spheres, φ = 0.1, m1/m2 = 4, against α from 0.5 to 0.95, with the Chapman–Enskog
//! Navier–Stokes solution (α = 1 has no steady shear state). Figs. 3-6 also carry the
//! Enskog–Grad solution at the figure's packing (`OUT/figN-enskog-grad.csv`).
//!
//! Each figure is a sweep (`granular_rheology::sweep`): its points are appended to
//! `OUT/figN.jsonl` and `OUT/figN.csv` as they finish, so an interrupted run resumes; the
//! theory lines go to `OUT/figN-theory.csv` and the figure to `OUT/figN.svg`. The quick and
//! default presets are different sweeps and keep separate files (`figN-quick.*`).
//!
//! On a cluster, run `--shard K/N` as the K-th job of an array (e.g. SLURM
//! `--array=0-7` with `--shard $SLURM_ARRAY_TASK_ID/8`, or
//! `parallel paper_figures --shard {}/8 ::: $(seq 0 7)`): each job writes only its shard files;
//! a final run without `--shard` merges them, runs whatever is missing and draws the figures. With all six
//! figures it prints the comparisons the paper quotes in its text, as a markdown table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use granular_rheology::plot::{Figure, Marker, Panel, Series};
use granular_rheology::prelude::*;
use granular_rheology::sweep::{
    EsmcSettings, MdSettings, Method, MethodSpec, RunSettings, StatePoint, Sweep, SweepFiles,
    parse_shard, read_records,
};
use granular_rheology::theory;

struct Options {
    quick: bool,
    out: PathBuf,
    figures: Vec<usize>,
    threads: Option<usize>,
    quiet: bool,
    shard: Option<(usize, usize)>,
}

const USAGE: &str = "usage: paper_figures [--quick] [--out DIR] [--figures 1,2,..,6] [--threads T] [--shard K/N] [--quiet]";

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        quick: false,
        out: PathBuf::from("figures"),
        figures: (1..=6).collect(),
        threads: None,
        quiet: false,
        shard: None,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--quick" => o.quick = true,
            "--quiet" => o.quiet = true,
            "--shard" => {
                o.shard = Some(parse_shard(value()?).map_err(|e| format!("--shard: {e}"))?);
            }
            "--out" => o.out = PathBuf::from(value()?),
            "--threads" => {
                let text = value()?;
                o.threads = Some(
                    text.parse()
                        .map_err(|_| format!("--threads: '{text}' is not a count"))?,
                );
            }
            "--figures" => {
                let text = value()?;
                let list: Option<Vec<usize>> = text
                    .split(',')
                    .map(|f| f.trim().parse().ok().filter(|n| (1..=6).contains(n)))
                    .collect();
                o.figures =
                    list.ok_or_else(|| format!("--figures: '{text}' is not a list of 1..6"))?;
            }
            "--help" | "-h" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown flag '{other}'\n{USAGE}")),
        }
    }
    Ok(o)
}

/// The state of a figure and its swept parameter.
struct Spec {
    number: usize,
    dimension: usize,
    phi: f64,
    /// Fixed α (Figs. 1-5) or fixed m1/m2 (Fig. 6).
    fixed: f64,
}

impl Spec {
    fn of(number: usize) -> Self {
        let (dimension, phi, fixed) = match number {
            1 => (2, 0.05, 0.9),
            2 => (2, 0.05, 0.75),
            3 => (2, 0.1, 0.9),
            4 => (2, 0.2, 0.9),
            5 => (2, 0.2, 0.75),
            _ => (3, 0.1, 4.0),
        };
        Self {
            number,
            dimension,
            phi,
            fixed,
        }
    }

    fn against_alpha(&self) -> bool {
        self.number == 6
    }

    fn x_label(&self) -> &'static str {
        if self.against_alpha() {
            "alpha"
        } else {
            "m1/m2"
        }
    }

    fn title(&self) -> String {
        if self.against_alpha() {
            format!(
                "Fig. 6: spheres, phi = {}, m1/m2 = {}, x1 = 1/2",
                self.phi, self.fixed
            )
        } else {
            format!(
                "Fig. {}: disks, phi = {}, alpha = {}, x1 = 1/2, sigma1 = sigma2",
                self.number, self.phi, self.fixed
            )
        }
    }

    fn point(&self, x: f64) -> StatePoint {
        let base = StatePoint::new(self.dimension)
            .packing_fraction(self.phi)
            .mole_fraction(0.5)
            .size_ratio(1.0);
        if self.against_alpha() {
            base.mass_ratio(self.fixed).restitution(x)
        } else {
            base.mass_ratio(x).restitution(self.fixed)
        }
    }

    fn x_of(&self, p: &StatePoint) -> f64 {
        if self.against_alpha() {
            p.restitution[0]
        } else {
            p.mass_ratio
        }
    }

    fn sweep_values(&self, quick: bool) -> Vec<f64> {
        match (self.against_alpha(), quick) {
            (true, true) => vec![0.5, 0.6, 0.7, 0.8, 0.9],
            (true, false) => vec![0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95],
            (false, true) => vec![1.0, 2.0, 4.0, 7.0, 10.0],
            (false, false) => (1..=10).map(f64::from).collect(),
        }
    }

    fn theory_values(&self) -> Vec<f64> {
        if self.against_alpha() {
            (0..=45).map(|k| 0.5 + 0.01 * k as f64).collect()
        } else {
            (0..=45).map(|k| 1.0 + 0.2 * k as f64).collect()
        }
    }

    fn sweep(&self, quick: bool) -> Sweep {
        let (esmc, md) = if quick {
            (
                EsmcSettings {
                    config: EsmcConfig {
                        particles: 2000,
                        replicas: 2,
                        ..EsmcConfig::default()
                    },
                    run: RunSettings::collisions(80.0, 80.0, 8),
                },
                MdSettings {
                    config: EdmdConfig {
                        particles: 500,
                        ..EdmdConfig::default()
                    },
                    run: RunSettings::collisions(100.0, 300.0, 10),
                    steady_start: true,
                },
            )
        } else {
            (
                EsmcSettings {
                    config: EsmcConfig {
                        particles: 20_000,
                        replicas: 4,
                        ..EsmcConfig::default()
                    },
                    run: RunSettings::collisions(150.0, 300.0, 20),
                },
                MdSettings {
                    config: EdmdConfig {
                        particles: 1000,
                        ..EdmdConfig::default()
                    },
                    run: RunSettings::collisions(200.0, 1500.0, 20),
                    steady_start: true,
                },
            )
        };
        Sweep::new(2006 + self.number as u64)
            .points(self.sweep_values(quick).into_iter().map(|x| self.point(x)))
            .method(MethodSpec::esmc(esmc))
            .method(MethodSpec::md(md))
    }

    /// The theory line: Grad in the Boltzmann limit at the same packing (Figs. 1-5) or
    /// Navier–Stokes (Fig. 6), as (x, Rheology).
    fn theory(&self) -> Vec<(f64, Rheology)> {
        self.theory_values()
            .into_iter()
            .filter_map(|x| {
                let p = self.point(x);
                let r = if self.dimension == 2 {
                    let mix = p.mixture::<2>().ok()?;
                    theory::dilute_grad::<2>(&mix.to_dilute()).ok()?.rheology()
                } else {
                    let mix = p.mixture::<3>().ok()?;
                    theory::navier_stokes_usf::<3>(&mix).ok()?.rheology()
                };
                Some((x, r))
            })
            .collect()
    }

    /// The Enskog–Grad line of the dense figures (3-6), as (x, Rheology); none for the
    /// φ = 0.05 figures, where it lies on the Boltzmann line.
    fn enskog_grad(&self) -> Vec<(f64, Rheology)> {
        if self.number < 3 {
            return Vec::new();
        }
        self.theory_values()
            .into_iter()
            .filter_map(|x| {
                let p = self.point(x);
                let r = if self.dimension == 2 {
                    theory::enskog_grad_usf::<2>(&p.mixture::<2>().ok()?)
                        .ok()?
                        .rheology()
                } else {
                    theory::enskog_grad_usf::<3>(&p.mixture::<3>().ok()?)
                        .ok()?
                        .rheology()
                };
                Some((x, r))
            })
            .collect()
    }

    fn theory_label(&self) -> &'static str {
        if self.against_alpha() {
            "Navier-Stokes"
        } else {
            "Boltzmann (Grad)"
        }
    }
}

type Pick = fn(&Rheology) -> Option<Estimate>;

const QUANTITIES: [(&str, Pick); 4] = [
    ("Pi", |r| r.reduced_pressure),
    ("mu", |r| r.reduced_viscosity),
    ("theta", |r| r.reduced_temperature),
    ("T1/T2", |r| Some(r.temperature_ratio)),
];

fn make_figure(
    spec: &Spec,
    quick: bool,
    out: &Path,
    threads: Option<usize>,
    quiet: bool,
    shard: Option<(usize, usize)>,
) -> Result<()> {
    let sweep = spec.sweep(quick);
    let stem = if quick {
        format!("fig{}-quick", spec.number)
    } else {
        format!("fig{}", spec.number)
    };
    let files = SweepFiles::in_dir(out, &stem);
    let mut runner = sweep.runner().progress_bar(!quiet);
    if let Some(t) = threads {
        runner = runner.threads(t);
    }
    if let Some((k, n)) = shard {
        // A job of an array: run this shard into its own files; plotting waits for the merge.
        let summary = runner
            .shard(k, n)
            .run(&SweepFiles::shard(out, &stem, k, n))?;
        println!("Fig. {} shard {k}/{n}: {summary}", spec.number);
        return Ok(());
    }
    // Shard files left by a job array are merged in first (the merge refuses other sweeps).
    let shards: Vec<PathBuf> = std::fs::read_dir(out)
        .map_err(|e| Error::Io {
            path: out.display().to_string(),
            message: e.to_string(),
        })?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&format!("{stem}-shard-")) && n.ends_with(".jsonl"))
        })
        .collect();
    if !shards.is_empty() {
        let mut inputs = shards.clone();
        if files.jsonl.exists() {
            inputs.push(files.jsonl.clone());
        }
        sweep.merge(&inputs, &files)?;
    }
    let summary = runner.run(&files)?;
    let mut records = read_records(&files.jsonl)?;
    records.sort_by(|a, b| spec.x_of(&a.point).total_cmp(&spec.x_of(&b.point)));
    let theory = spec.theory();

    let enskog_grad = spec.enskog_grad();
    write_line(&out.join(format!("{stem}-theory.csv")), spec, &theory)?;
    if !enskog_grad.is_empty() {
        write_line(
            &out.join(format!("{stem}-enskog-grad.csv")),
            spec,
            &enskog_grad,
        )?;
    }

    let panels = QUANTITIES.map(|(name, pick)| {
        let line = |label: &str, values: &[(f64, Rheology)]| Series {
            label: label.to_string(),
            marker: Marker::Line,
            points: values
                .iter()
                .filter_map(|(x, r)| pick(r).map(|e| (*x, e.mean, 0.0)))
                .collect(),
        };
        let mut series = vec![line(spec.theory_label(), &theory)];
        if !enskog_grad.is_empty() {
            series.push(line("Enskog-Grad", &enskog_grad));
        }
        for (method, label, marker) in [
            (Method::Esmc, "ESMC", Marker::Circle),
            (Method::Md, "MD", Marker::Triangle),
        ] {
            series.push(Series {
                label: label.to_string(),
                marker,
                points: records
                    .iter()
                    .filter(|r| r.method == method)
                    .filter_map(|r| {
                        let e = pick(r.rheology.as_ref()?)?;
                        let se = if e.std_error.is_finite() {
                            e.std_error
                        } else {
                            0.0
                        };
                        Some((spec.x_of(&r.point), e.mean, se))
                    })
                    .collect(),
            });
        }
        Panel {
            y_label: name.to_string(),
            series,
        }
    });
    let figure = Figure {
        title: spec.title(),
        x_label: spec.x_label().to_string(),
        panels,
    };
    let svg = out.join(format!("{stem}.svg"));
    figure.save(&svg)?;
    let failed: Vec<String> = records
        .iter()
        .filter_map(|r| {
            r.error
                .as_ref()
                .map(|e| format!("{} {}: {e}", r.label, r.key))
        })
        .collect();
    println!(
        "Fig. {}: {} ({} run, {} already done, {} failed) -> {}",
        spec.number,
        spec.title(),
        summary.written,
        summary.skipped,
        failed.len(),
        svg.display()
    );
    for f in failed {
        println!("  failed: {f}");
    }
    Ok(())
}

/// Writes one theory line as CSV: x, Π, μ, θ, T1/T2.
fn write_line(path: &Path, spec: &Spec, values: &[(f64, Rheology)]) -> Result<()> {
    let csv_error = |e: &dyn std::fmt::Display| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut csv = csv::Writer::from_path(path).map_err(|e| csv_error(&e))?;
    let mut header = vec![spec.x_label().to_string()];
    header.extend(["Pi", "mu", "theta", "T1_T2"].map(String::from));
    csv.write_record(&header).map_err(|e| csv_error(&e))?;
    for (x, r) in values {
        let mut row = vec![x.to_string()];
        row.extend(QUANTITIES.map(|(_, pick)| pick(r).map_or(f64::NAN, |e| e.mean).to_string()));
        csv.write_record(&row).map_err(|e| csv_error(&e))?;
    }
    csv.flush().map_err(|e| csv_error(&e))
}

/// The relative difference (a − b)/b of two estimates with its standard error.
fn relative(a: Estimate, b: Estimate) -> String {
    let d = a.mean / b.mean - 1.0;
    let e = ((a.std_error / b.mean).powi(2) + (a.mean * b.std_error / (b.mean * b.mean)).powi(2))
        .sqrt();
    format!("{:+.1} ± {:.1} %", 100.0 * d, 100.0 * e)
}

/// The comparisons the paper quotes in its text, from the finished sweeps (markdown), and
/// where Π and μ are smallest along each mass-ratio sweep.
fn quoted_points(out: &Path, quick: bool) -> Result<String> {
    let stem = |n: usize| {
        if quick {
            format!("fig{n}-quick")
        } else {
            format!("fig{n}")
        }
    };
    let load = |n: usize| read_records(&SweepFiles::in_dir(out, &stem(n)).jsonl);
    let find =
        |records: &[granular_rheology::sweep::SweepRecord], method: Method, x: f64, spec: &Spec| {
            records
                .iter()
                .find(|r| r.method == method && (spec.x_of(&r.point) - x).abs() < 1e-9)
                .and_then(|r| r.rheology.clone())
        };
    let mut text = String::from(
        "| state | comparison | Π | μ | T1/T2 | θ | paper |\n|---|---|---|---|---|---|---|\n",
    );
    for (n, paper) in [(4, "5, 7, 7, 5 %"), (5, "9, 6, 11, 10 %")] {
        let spec = Spec::of(n);
        let records = load(n)?;
        if let (Some(md), Some(esmc)) = (
            find(&records, Method::Md, 4.0, &spec),
            find(&records, Method::Esmc, 4.0, &spec),
        ) {
            let cells: Vec<String> = [0, 1, 3, 2]
                .iter()
                .filter_map(|&q| Some(relative(QUANTITIES[q].1(&md)?, QUANTITIES[q].1(&esmc)?)))
                .collect();
            let _ = writeln!(
                text,
                "| 2D, φ = {}, m1/m2 = 4, α = {} | (MD − ESMC)/ESMC | {} | {paper} |",
                spec.phi,
                spec.fixed,
                cells.join(" | ")
            );
        }
    }
    let spec = Spec::of(6);
    let records = load(6)?;
    if let (Some(md), Some(esmc)) = (
        find(&records, Method::Md, 0.7, &spec),
        find(&records, Method::Esmc, 0.7, &spec),
    ) {
        let ns = theory::navier_stokes_usf::<3>(&spec.point(0.7).mixture::<3>()?)?.rheology();
        let order = [0, 1, 3, 2];
        let ns_cells: Vec<String> = order
            .iter()
            .filter_map(|&q| {
                let (m, t) = (QUANTITIES[q].1(&md)?, QUANTITIES[q].1(&ns)?.mean);
                Some(format!(
                    "{:.1} ± {:.1} %",
                    100.0 * (t - m.mean).abs() / t,
                    100.0 * m.std_error / t
                ))
            })
            .collect();
        let _ = writeln!(
            text,
            "| 3D, φ = 0.1, m1/m2 = 4, α = 0.7 | abs(NS − MD)/NS | {} | 30, 43, 10, 32 % |",
            ns_cells.join(" | ")
        );
        let cells: Vec<String> = order
            .iter()
            .filter_map(|&q| Some(relative(QUANTITIES[q].1(&esmc)?, QUANTITIES[q].1(&md)?)))
            .collect();
        let _ = writeln!(
            text,
            "| 3D, φ = 0.1, m1/m2 = 4, α = 0.7 | (ESMC − MD)/MD | {} | about 10 % |",
            cells.join(" | ")
        );
    }
    text.push_str(
        "\nSmallest Π and μ along the mass-ratio sweeps (value at m1/m2 = 10 in brackets):\n\n",
    );
    text.push_str("| figure | route | Π smallest at | μ smallest at |\n|---|---|---|---|\n");
    for n in 1..=5 {
        let spec = Spec::of(n);
        let records = load(n)?;
        for (method, name) in [(Method::Esmc, "ESMC"), (Method::Md, "MD")] {
            let mut series: Vec<(f64, f64, f64)> = records
                .iter()
                .filter(|r| r.method == method)
                .filter_map(|r| {
                    let rh = r.rheology.as_ref()?;
                    Some((
                        spec.x_of(&r.point),
                        rh.reduced_pressure?.mean,
                        rh.reduced_viscosity?.mean,
                    ))
                })
                .collect();
            series.sort_by(|a, b| a.0.total_cmp(&b.0));
            let Some(last) = series.last().copied() else {
                continue;
            };
            let pi = series
                .iter()
                .copied()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let mu = series
                .iter()
                .copied()
                .min_by(|a, b| a.2.total_cmp(&b.2))
                .unwrap();
            let _ = writeln!(
                text,
                "| {n} | {name} | m1/m2 = {}: {:.4} ({:.4}) | m1/m2 = {}: {:.4} ({:.4}) |",
                pi.0, pi.1, last.1, mu.0, mu.2, last.2
            );
        }
    }
    Ok(text)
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
    if let Err(e) = std::fs::create_dir_all(&options.out) {
        eprintln!("error: cannot create {}: {e}", options.out.display());
        return ExitCode::FAILURE;
    }
    for &number in &options.figures {
        let spec = Spec::of(number);
        if let Err(e) = make_figure(
            &spec,
            options.quick,
            &options.out,
            options.threads,
            options.quiet,
            options.shard,
        ) {
            eprintln!("error in Fig. {number}: {e}");
            return ExitCode::FAILURE;
        }
    }
    if options.figures.len() == 6 && options.shard.is_none() {
        match quoted_points(&options.out, options.quick) {
            Ok(table) => println!("\n{table}"),
            Err(e) => eprintln!("cannot compare at the quoted points: {e}"),
        }
    }
    ExitCode::SUCCESS
}
