//! How far each kinetic theory of steady shear lies from the Enskog equation solved by ESMC:
//! the Enskog–Grad solution, the Navier–Stokes solution and the Boltzmann–Grad solution at the
//! same packing (the paper's Figs. 1-5 lines), over φ = 0.05–0.4 and α = 0.5–0.95 in both
//! dimensions (m1/m2 = 4, x1 = 1/2, σ1 = σ2).
//!
//! ```text
//! cargo run --release -p granular-rheology-tools --bin theory_accuracy -- --out docs/theory-accuracy
//! ```
//!
//! The ESMC points are a resumable sweep (`OUT/esmc.jsonl`, `OUT/esmc.csv`); the table of
//! relative errors goes to `OUT/errors.csv` and, as markdown, to standard output, followed by
//! the states where each theory stays within 5 % in all of μ, θ, Π and T1/T2.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use granular_rheology::prelude::*;
use granular_rheology::sweep::{
    EsmcSettings, MethodSpec, RunSettings, StatePoint, Sweep, SweepFiles, SweepRecord, read_records,
};
use granular_rheology::theory;

/// Theory against ESMC over packing and restitution.
#[derive(Parser)]
struct Cli {
    /// Directory of the sweep files and the error table.
    #[arg(long, default_value = "docs/theory-accuracy")]
    out: PathBuf,
    /// Worker threads of the sweep [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

const PACKINGS: [f64; 5] = [0.05, 0.1, 0.2, 0.3, 0.4];
const RESTITUTIONS: [f64; 4] = [0.5, 0.7, 0.9, 0.95];
const THEORIES: [&str; 3] = ["Enskog-Grad", "Navier-Stokes", "Boltzmann-Grad"];
const QUANTITIES: [&str; 4] = ["mu", "theta", "Pi", "T1/T2"];

fn sweep() -> Sweep {
    let points = [2, 3].into_iter().flat_map(|d| {
        PACKINGS.into_iter().flat_map(move |phi| {
            RESTITUTIONS.into_iter().map(move |alpha| {
                StatePoint::new(d)
                    .packing_fraction(phi)
                    .restitution(alpha)
                    .mass_ratio(4.0)
                    .mole_fraction(0.5)
                    .size_ratio(1.0)
            })
        })
    });
    let esmc = EsmcSettings {
        config: EsmcConfig {
            particles: 20_000,
            replicas: 4,
            ..EsmcConfig::default()
        },
        run: RunSettings::collisions(150.0, 300.0, 20),
    };
    Sweep::new(2022)
        .points(points)
        .method(MethodSpec::esmc(esmc))
}

/// μ, θ, Π and T1/T2 of a rheology.
fn quantities(r: &Rheology) -> Option<[f64; 4]> {
    Some([
        r.reduced_viscosity?.mean,
        r.reduced_temperature?.mean,
        r.reduced_pressure?.mean,
        r.temperature_ratio.mean,
    ])
}

/// The three theories at a point, in the order of [`THEORIES`].
fn theories<const D: usize>(point: &StatePoint) -> Result<[Option<[f64; 4]>; 3]>
where
    granular_rheology::dim::Dim<D>: granular_rheology::dim::Dimension,
{
    let mix = point.mixture::<D>()?;
    Ok([
        theory::enskog_grad_usf::<D>(&mix)
            .ok()
            .and_then(|s| quantities(&s.rheology())),
        theory::navier_stokes_usf::<D>(&mix)
            .ok()
            .and_then(|s| quantities(&s.rheology())),
        theory::dilute_grad::<D>(&mix.to_dilute())
            .ok()
            .and_then(|s| quantities(&s.rheology())),
    ])
}

/// One row of the error table: the state, ESMC with its errors, and each theory's relative
/// deviation from ESMC.
struct Row {
    point: StatePoint,
    esmc: [f64; 4],
    esmc_error: [f64; 4],
    deviation: [Option<[f64; 4]>; 3],
}

fn rows(records: &[SweepRecord]) -> Result<Vec<Row>> {
    let mut out = Vec::new();
    for r in records {
        let Some(rheology) = &r.rheology else {
            continue;
        };
        let Some(esmc) = quantities(rheology) else {
            continue;
        };
        let errors = [
            rheology.reduced_viscosity.map_or(f64::NAN, |e| e.std_error),
            rheology
                .reduced_temperature
                .map_or(f64::NAN, |e| e.std_error),
            rheology.reduced_pressure.map_or(f64::NAN, |e| e.std_error),
            rheology.temperature_ratio.std_error,
        ];
        let lines = if r.point.dimension == 2 {
            theories::<2>(&r.point)?
        } else {
            theories::<3>(&r.point)?
        };
        let deviation =
            lines.map(|line| line.map(|t| core::array::from_fn(|q| t[q] / esmc[q] - 1.0)));
        out.push(Row {
            point: r.point,
            esmc,
            esmc_error: errors,
            deviation,
        });
    }
    out.sort_by(|a, b| {
        (
            a.point.dimension,
            a.point.packing_fraction,
            a.point.restitution[0],
        )
            .partial_cmp(&(
                b.point.dimension,
                b.point.packing_fraction,
                b.point.restitution[0],
            ))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(out)
}

fn write_csv(path: &std::path::Path, rows: &[Row]) -> Result<()> {
    let io = |e: &dyn std::fmt::Display| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut csv = csv::Writer::from_path(path).map_err(|e| io(&e))?;
    let mut header = vec!["dim".to_string(), "phi".into(), "alpha".into()];
    for q in QUANTITIES {
        header.push(format!("esmc_{q}"));
        header.push(format!("esmc_{q}_err"));
    }
    for t in THEORIES {
        for q in QUANTITIES {
            header.push(format!("{t}_{q}_deviation"));
        }
    }
    csv.write_record(&header).map_err(|e| io(&e))?;
    for r in rows {
        let mut cells = vec![
            r.point.dimension.to_string(),
            r.point.packing_fraction.to_string(),
            r.point.restitution[0].to_string(),
        ];
        for q in 0..4 {
            cells.push(r.esmc[q].to_string());
            cells.push(r.esmc_error[q].to_string());
        }
        for line in &r.deviation {
            for q in 0..4 {
                cells.push(line.map_or(f64::NAN, |d| d[q]).to_string());
            }
        }
        csv.write_record(&cells).map_err(|e| io(&e))?;
    }
    csv.flush().map_err(|e| io(&e))
}

/// The markdown table: per state, each theory's deviations in μ, θ, Π, T1/T2 (%).
fn markdown(rows: &[Row]) -> String {
    let mut text = String::from(
        "| d | φ | α | ESMC μ | Enskog–Grad μ, θ, Π, T1/T2 (%) | Navier–Stokes (%) | \
         Boltzmann–Grad (%) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let cells: Vec<String> = r
            .deviation
            .iter()
            .map(|line| match line {
                Some(d) => d
                    .iter()
                    .map(|x| format!("{:+.1}", 100.0 * x))
                    .collect::<Vec<_>>()
                    .join(", "),
                None => "no solution".to_string(),
            })
            .collect();
        let _ = writeln!(
            text,
            "| {} | {} | {} | {:.4} ± {:.1e} | {} |",
            r.point.dimension,
            r.point.packing_fraction,
            r.point.restitution[0],
            r.esmc[0],
            r.esmc_error[0],
            cells.join(" | ")
        );
    }
    text.push_str("\nWithin 5 % of ESMC in all of μ, θ, Π and T1/T2:\n\n");
    for (t, name) in THEORIES.iter().enumerate() {
        for d in [2, 3] {
            let within: Vec<String> = rows
                .iter()
                .filter(|r| r.point.dimension == d)
                .filter(|r| r.deviation[t].is_some_and(|dev| dev.iter().all(|x| x.abs() <= 0.05)))
                .map(|r| format!("({}, {})", r.point.packing_fraction, r.point.restitution[0]))
                .collect();
            let total = rows.iter().filter(|r| r.point.dimension == d).count();
            let _ = writeln!(
                text,
                "- {name}, {d}D: {} of {total} states (φ, α): {}",
                within.len(),
                if within.is_empty() {
                    "none".to_string()
                } else {
                    within.join(" ")
                }
            );
        }
    }
    text
}

fn run(cli: &Cli) -> Result<()> {
    std::fs::create_dir_all(&cli.out).map_err(|e| Error::Io {
        path: cli.out.display().to_string(),
        message: e.to_string(),
    })?;
    let sweep = sweep();
    let files = SweepFiles::in_dir(&cli.out, "esmc");
    let mut runner = sweep.runner().progress_bar(!cli.quiet);
    if let Some(t) = cli.threads {
        runner = runner.threads(t);
    }
    let summary = runner.run(&files)?;
    eprintln!("ESMC sweep: {summary}");
    let rows = rows(&read_records(&files.jsonl)?)?;
    write_csv(&cli.out.join("errors.csv"), &rows)?;
    print!("{}", markdown(&rows));
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("theory_accuracy: {e}");
            ExitCode::FAILURE
        }
    }
}
