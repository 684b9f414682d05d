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
//! Flags (`--help`): `--out DIR` [sweep-out] · `--shard K/N` (run only the tasks with index %
//! N == K, into `DIR/fig1-shard-K-of-N.{jsonl,csv}`) · `--threads T` [all cores] · `--quiet`
//! (no progress bar) · `--merge FILES...` (join this sweep's shard files into
//! `DIR/fig1.{jsonl,csv}` instead of running; files of another sweep are refused).
//!
//! Interrupt it at any time (Ctrl-C, a job's time limit) and run the same command again: the
//! points already written are skipped. A SLURM job array runs one shard per array task:
//! `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT` (`docs/cluster.md`).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use granular_rheology::sweep::{
    EsmcSettings, MethodSpec, StatePoint, Sweep, SweepFiles, parse_shard, read_records,
};

/// The demo sweep: Fig. 1's mass ratios by Grad's theory and a quick ESMC.
fn fig1() -> Sweep {
    // x1 = 1/2 and equal sizes are the defaults.
    let base = StatePoint::new(2).packing_fraction(0.05).restitution(0.9);
    Sweep::new(2006)
        .points([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0].map(|m| base.mass_ratio(m)))
        .method(MethodSpec::grad())
        .method(MethodSpec::esmc(EsmcSettings::quick()))
}

/// A resumable, shardable sweep: the reference paper's Fig. 1 by Grad's theory and ESMC.
#[derive(Parser)]
struct Cli {
    /// Output folder of fig1.{jsonl,csv} (or of the shard's files).
    #[arg(long, default_value = "sweep-out")]
    out: PathBuf,
    /// Run only shard K of N: the tasks with index % N == K, into fig1-shard-K-of-N.*.
    #[arg(long, value_name = "K/N", value_parser = |t: &str| parse_shard(t).map_err(|e| e.to_string()))]
    shard: Option<(usize, usize)>,
    /// Threads [all cores].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Join these shard files of this sweep into OUT/fig1.{jsonl,csv} instead of running.
    #[arg(long, num_args = 1.., value_name = "FILES")]
    merge: Option<Vec<PathBuf>>,
}

fn run(o: &Cli) -> granular_rheology::Result<String> {
    let sweep = fig1();
    let mut text = String::new();
    if let Some(inputs) = &o.merge {
        let files = SweepFiles::in_dir(&o.out, "fig1");
        let summary = sweep.merge(inputs, &files)?;
        let pending = sweep.pending(&read_records(&files.jsonl)?);
        let _ = write!(
            text,
            "merged {} records ({} duplicates left out) into {}; {} of {} tasks missing",
            summary.records,
            summary.duplicates,
            files.jsonl.display(),
            pending.len(),
            sweep.len()
        );
        return Ok(text);
    }
    let (files, mut runner) = match o.shard {
        Some((k, n)) => (
            SweepFiles::shard(&o.out, "fig1", k, n),
            sweep.runner().shard(k, n),
        ),
        None => (SweepFiles::in_dir(&o.out, "fig1"), sweep.runner()),
    };
    runner = runner.progress_bar(!o.quiet);
    if let Some(t) = o.threads {
        runner = runner.threads(usize::from(t));
    }
    let summary = runner.run(&files)?;
    let (jsonl, csv) = (files.jsonl.display(), files.csv.display());
    let _ = writeln!(text, "{summary}\n{jsonl}\n{csv}");
    let mut records = read_records(&files.jsonl)?;
    records.sort_by(|a, b| {
        a.point
            .mass_ratio
            .total_cmp(&b.point.mass_ratio)
            .then(a.label.cmp(&b.label))
    });
    let _ = write!(
        text,
        "{:>6} {:>6} {:>16} {:>16} {:>16} {:>16}",
        "m1/m2", "method", "Pi", "mu", "theta", "T1/T2"
    );
    for r in &records {
        let cell = |e: Option<granular_rheology::Estimate>| e.map_or("-".into(), |e| e.to_string());
        let _ = match &r.rheology {
            Some(h) => write!(
                text,
                "\n{:>6} {:>6} {:>16} {:>16} {:>16} {:>16}",
                r.point.mass_ratio,
                r.label,
                cell(h.reduced_pressure),
                cell(h.reduced_viscosity),
                cell(h.reduced_temperature),
                cell(Some(h.temperature_ratio))
            ),
            None => write!(
                text,
                "\n{:>6} {:>6} failed: {}",
                r.point.mass_ratio,
                r.label,
                r.error.as_deref().unwrap_or("")
            ),
        };
    }
    Ok(text)
}

fn main() -> ExitCode {
    match run(&Cli::parse()) {
        Ok(text) => {
            // A reader that closed the pipe early (`| head`) ends the output quietly.
            let mut out = std::io::stdout().lock();
            match writeln!(out, "{text}").and_then(|()| out.flush()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    eprintln!("error: cannot write the result: {e}");
                    ExitCode::FAILURE
                }
                _ => ExitCode::SUCCESS,
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
