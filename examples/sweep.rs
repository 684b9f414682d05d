//! A resumable, shardable sweep: the paper's Fig. 1, μ, θ, Π and T1/T2 against m1/m2 for an
//! equimolar mixture of equal-sized disks at φ = 0.05 and α = 0.9, by Grad's dilute theory
//! and a quick ESMC (2000 particles, 4 replicas, 50 + 100 collisions per particle).
//!
//! ```text
//! cargo run --release --example sweep                        # all of it, into sweep-out/
//! cargo run --release --example sweep -- --out results       # into results/fig1.{jsonl,csv}
//! cargo run --release --example sweep -- --shard 0/4 --out results   # shard 0 of 4
//! cargo run --release --example sweep -- --out results --merge results/fig1-shard-*-of-4.jsonl
//! ```
//!
//! Flags: `--out DIR` [sweep-out] · `--shard K/N` (run only the tasks with index % N == K, into
//! `DIR/fig1-shard-K-of-N.{jsonl,csv}`) · `--threads T` [all cores] · `--quiet` (no progress
//! bar) · `--merge FILES...` (join shard files into `DIR/fig1.{jsonl,csv}` instead of running;
//! must come last) · `--help`.
//!
//! Interrupt it at any time (Ctrl-C, a job's time limit) and run the same command again: the
//! points already written are skipped. A SLURM job array runs one shard per array task:
//! `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`.

use std::path::PathBuf;
use std::process::ExitCode;

use granular_rheology::sweep::{
    EsmcSettings, MethodSpec, StatePoint, Sweep, SweepFiles, merge, parse_shard, read_records,
};

/// The demo sweep: Fig. 1's mass ratios by Grad's theory and a quick ESMC.
fn fig1() -> Sweep {
    let base = StatePoint::new(2)
        .packing_fraction(0.05)
        .restitution(0.9)
        .mole_fraction(0.5)
        .size_ratio(1.0);
    Sweep::new(2006)
        .points([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0].map(|m| base.mass_ratio(m)))
        .method(MethodSpec::grad())
        .method(MethodSpec::esmc(EsmcSettings::quick()))
}

const USAGE: &str =
    "usage: sweep [--out DIR] [--shard K/N] [--threads T] [--quiet] [--merge FILES...]";

struct Options {
    out: PathBuf,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    quiet: bool,
    merge: Option<Vec<PathBuf>>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        out: PathBuf::from("sweep-out"),
        shard: None,
        threads: None,
        quiet: false,
        merge: None,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--out" => o.out = PathBuf::from(value()?),
            "--shard" => {
                o.shard = Some(parse_shard(value()?).map_err(|e| format!("--shard: {e}"))?);
            }
            "--threads" => {
                let text = value()?;
                o.threads = Some(
                    text.parse()
                        .map_err(|_| format!("--threads: '{text}' is not a count"))?,
                );
            }
            "--quiet" => o.quiet = true,
            "--merge" => {
                o.merge = Some(it.by_ref().map(PathBuf::from).collect());
            }
            "--help" | "-h" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown flag '{other}'\n{USAGE}")),
        }
    }
    if o.merge.as_ref().is_some_and(Vec::is_empty) {
        return Err("--merge needs at least one file".into());
    }
    Ok(o)
}

fn run(o: &Options) -> granular_rheology::Result<()> {
    let sweep = fig1();
    if let Some(inputs) = &o.merge {
        let files = SweepFiles::in_dir(&o.out, "fig1");
        let summary = merge(inputs, &files)?;
        let records = read_records(&files.jsonl)?;
        let pending = sweep.pending(&records);
        println!(
            "merged {} records ({} duplicates left out) into {} and {}; {} of {} tasks missing",
            summary.records,
            summary.duplicates,
            files.jsonl.display(),
            files.csv.display(),
            pending.len(),
            sweep.len()
        );
        if !summary.fingerprint.is_empty() && summary.fingerprint != sweep.fingerprint() {
            eprintln!("note: these files are not from this example's sweep");
        }
        return Ok(());
    }
    let (files, runner) = match o.shard {
        Some((k, n)) => (
            SweepFiles::shard(&o.out, "fig1", k, n),
            sweep.runner().shard(k, n),
        ),
        None => (SweepFiles::in_dir(&o.out, "fig1"), sweep.runner()),
    };
    let mut runner = runner.progress_bar(!o.quiet);
    if let Some(t) = o.threads {
        runner = runner.threads(t);
    }
    let summary = runner.run(&files)?;
    println!("{summary}");
    println!("{}\n{}", files.jsonl.display(), files.csv.display());
    let mut records = read_records(&files.jsonl)?;
    records.sort_by(|a, b| {
        (a.point.mass_ratio, &a.label)
            .partial_cmp(&(b.point.mass_ratio, &b.label))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    println!(
        "{:>6} {:>6} {:>18} {:>18} {:>18} {:>18}",
        "m1/m2", "method", "Pi", "mu", "theta", "T1/T2"
    );
    for r in &records {
        let cell =
            |e: Option<granular_rheology::Estimate>| e.map_or("-".to_string(), |e| format!("{e}"));
        match &r.rheology {
            Some(h) => println!(
                "{:>6} {:>6} {:>18} {:>18} {:>18} {:>18}",
                r.point.mass_ratio,
                r.label,
                cell(h.reduced_pressure),
                cell(h.reduced_viscosity),
                cell(h.reduced_temperature),
                cell(Some(h.temperature_ratio))
            ),
            None => println!(
                "{:>6} {:>6} failed: {}",
                r.point.mass_ratio,
                r.label,
                r.error.as_deref().unwrap_or("")
            ),
        }
    }
    Ok(())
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
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
