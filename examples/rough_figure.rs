//! Rough disks under shear: T_rot,i/T_i, T1/T2 and θ against the tangential restitution β,
//! by ESMC and event-driven MD, at the reference paper's 2D state (φ = 0.2, α = 0.9,
//! m1/m2 = 4, x1 = 1/2, σ1 = σ2).
//!
//! ```text
//! cargo run --release --example rough_figure                    # into docs/figures/
//! cargo run --release --example rough_figure -- --out DIR --quick
//! ```
//!
//! Writes `rough-beta.svg` and `rough-beta.csv` (one row per route and β, every quantity
//! with its standard error). β = −1 is the smooth model: its spins never change, so its
//! T_rot is the start's and is left out.

use std::path::PathBuf;

use granular_rheology::collision::RoughInelastic;
use granular_rheology::plot::{Figure, Marker, Panel, Series};
use granular_rheology::prelude::*;
use granular_rheology::start::start_temperature;

const BETAS: [f64; 6] = [-0.5, 0.0, 0.25, 0.5, 0.75, 1.0];

/// One route's rheology at one β.
fn run(mix: &DiscreteMixture<2>, beta: f64, md: bool, quick: bool) -> Result<Rheology> {
    let rule = RoughInelastic::new(mix).beta(beta)?;
    let (warm_up, measure) = if quick { (30.0, 60.0) } else { (150.0, 600.0) };
    let plan = RunPlan::steady_state()
        .warm_up(warm_up)
        .measure(measure)
        .windows(20);
    let report = if md {
        let temperature = start_temperature(mix, 1.0, 1.0)?.0;
        let config = EdmdConfig {
            particles: if quick { 500 } else { 2000 },
            temperature,
            ..EdmdConfig::default()
        };
        let mut solver = Edmd::builder(mix).rule(rule).config(config).build()?;
        solver.run(&plan, &mut ())?
    } else {
        let config = EsmcConfig {
            particles: if quick { 4000 } else { 20_000 },
            replicas: 4,
            ..EsmcConfig::default()
        };
        Esmc::builder(mix)
            .rule(rule)
            .config(config)
            .run_replicas(&plan)?
    };
    Ok(report.rheology)
}

/// The four plotted quantities of a rheology.
fn quantities(r: &Rheology) -> [Estimate; 4] {
    [
        r.rotational_temperature_ratios[0],
        r.rotational_temperature_ratios[1],
        r.temperature_ratio,
        r.reduced_temperature.expect("sheared"),
    ]
}

fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let out = match args.iter().position(|a| a == "--out") {
        Some(k) => PathBuf::from(args.get(k + 1).ok_or("--out needs a directory")?),
        None => PathBuf::from("docs/figures"),
    };
    std::fs::create_dir_all(&out)?;
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()?;
    let mut csv = csv::Writer::from_path(out.join("rough-beta.csv"))?;
    csv.write_record([
        "route", "beta", "trot1_t1", "se", "trot2_t2", "se", "t1_t2", "se", "theta", "se",
    ])?;
    let names = ["T_rot,1/T_1", "T_rot,2/T_2", "T1/T2", "θ"];
    let mut panels: [Panel; 4] = Default::default();
    for (panel, name) in panels.iter_mut().zip(names) {
        panel.y_label = name.to_string();
    }
    for (md, label, marker) in [
        (false, "ESMC", Marker::Circle),
        (true, "MD", Marker::Triangle),
    ] {
        let mut points = [(); 4].map(|_| Vec::new());
        for beta in BETAS {
            eprintln!("{label}, beta = {beta}");
            let q = quantities(&run(&mix, beta, md, quick)?);
            let mut row = vec![label.to_string(), beta.to_string()];
            for (k, e) in q.iter().enumerate() {
                points[k].push((beta, e.mean, e.std_error));
                row.extend([e.mean.to_string(), e.std_error.to_string()]);
            }
            csv.write_record(&row)?;
        }
        for (panel, points) in panels.iter_mut().zip(points) {
            panel.series.push(Series {
                label: label.to_string(),
                marker,
                points,
            });
        }
    }
    csv.flush()?;
    let figure = Figure {
        title: "Rough disks, φ = 0.2, α = 0.9, m1/m2 = 4, x1 = 1/2".to_string(),
        x_label: "β".to_string(),
        panels,
    };
    figure.save(&out.join("rough-beta.svg"))?;
    println!("wrote {}", out.join("rough-beta.{svg,csv}").display());
    Ok(())
}
