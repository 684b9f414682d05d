//! Calibration of the reported standard errors: many independent single-replica runs of one
//! state, and for each observable the scatter of their means against the root mean square of
//! the errors they reported (`observe::calibration`). A calibrated error gives a ratio of 1
//! within ±1/√(2(R − 1)) for R runs, and about 4.6 % of the runs more than two of their
//! errors from the mean of all.
//!
//! ```text
//! cargo run --release -p granular-rheology-tools --bin error_calibration -- [esmc|md] [runs] [particles] [windows] [state] [measure] [warm-up]
//! ```
//!
//! Defaults: ESMC, 100 runs (seeds 1 to R), 20 000 particles (2 000 for MD), 40 windows of a
//! measurement of 400 collisions per particle after 100 of warm-up, as `rheology`'s defaults.
//! States: `2d`, the paper's (φ = 0.2, α = 0.9, m1/m2 = 4, a = 1, the default); `3d`, the
//! 3D bench state (spheres, φ = 0.1, α = 0.7, m1/m2 = 4, a = 1); `3d-cooling`, its
//! homogeneous cooling state (constant-temperature formulation); `2d-heavy`, the paper's 2D
//! state at m1/m2 = 100, whose heavy species relaxes over tens of collisions per particle. `measure` is the measured
//! collisions per particle [400], `warm-up` those before the measurement [100]. Runs are spread over the cores.

use granular_rheology::observe::calibration;
use granular_rheology::prelude::*;
use granular_rheology::{Edmd, EdmdConfig};

/// One run's report, reduced to the observables checked.
type Observed = Vec<(&'static str, Estimate)>;

fn observed(r: &Rheology) -> Observed {
    let mut out = Vec::new();
    for (name, e) in [
        ("mu", r.reduced_viscosity),
        ("theta", r.reduced_temperature),
        ("pi", r.reduced_pressure),
        ("energy_balance", r.energy_balance),
    ] {
        if let Some(e) = e {
            out.push((name, e));
        }
    }
    out.push(("t1_t2", r.temperature_ratio));
    out.push(("p_over_nt", r.compressibility));
    out.push(("zeta_reduced", r.reduced_cooling_rate));
    if r.reduced_viscosity.is_some() {
        out.push(("a_star", r.reduced_shear_rate));
    }
    out
}

/// The states the calibration runs.
#[derive(Clone, Copy, PartialEq)]
enum State {
    Paper2d,
    Heavy2d,
    Sheared3d,
    Cooling3d,
}

impl State {
    fn parse(name: &str) -> Option<Self> {
        match name {
            "2d" => Some(State::Paper2d),
            "2d-heavy" => Some(State::Heavy2d),
            "3d" => Some(State::Sheared3d),
            "3d-cooling" => Some(State::Cooling3d),
            _ => None,
        }
    }
}

fn run_in<const D: usize, S: ShearState<D> + Send + Sync>(
    method: &str,
    mix: &DiscreteMixture<D>,
    shear: S,
    seed: u64,
    (particles, windows, measure, warm_up): Size,
) -> Result<Observed>
where
    Dim<D>: Dimension,
{
    let plan = RunPlan::steady_state()
        .warm_up(warm_up as f64)
        .measure(measure as f64)
        .windows(windows);
    let report = if method == "md" {
        let mut config = EdmdConfig {
            particles,
            seed,
            ..EdmdConfig::default()
        };
        if S::SHEARED {
            let start = granular_rheology::start::steady_temperature(mix, 1.0)?;
            config.temperature = start.or(config.temperature);
        }
        Edmd::<D, SmoothInelastic, S>::new(mix, shear, config)?.run(&plan, &mut ())?
    } else {
        let config = EsmcConfig {
            particles,
            replicas: 1,
            seed,
            ..EsmcConfig::default()
        };
        Esmc::<D, SmoothInelastic, S>::run_replicas(mix, shear, SmoothInelastic, config, &plan)?
    };
    Ok(observed(&report.rheology))
}

/// Particles, windows, and measured and warm-up collisions per particle of every run.
type Size = (usize, usize, usize, usize);

fn run(method: &str, state: State, seed: u64, size: Size) -> Result<Observed> {
    if state == State::Paper2d || state == State::Heavy2d {
        let mass_ratio = if state == State::Heavy2d { 100.0 } else { 4.0 };
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(mass_ratio)
            .restitution(0.9)
            .packing_fraction(0.2)
            .build()?;
        return run_in(method, &mix, UniformShear::new(1.0)?, seed, size);
    }
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.7)
        .packing_fraction(0.1)
        .build()?;
    if state == State::Cooling3d {
        run_in(method, &mix, HomogeneousCooling, seed, size)
    } else {
        run_in(method, &mix, UniformShear::new(1.0)?, seed, size)
    }
}

fn all_runs(method: &str, state: State, runs: u64, size: Size) -> Result<Vec<Observed>> {
    use rayon::prelude::*;
    (1..=runs)
        .into_par_iter()
        .map(|seed| run(method, state, seed, size))
        .collect()
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let method = args.first().map_or("esmc", String::as_str);
    if method != "esmc" && method != "md" {
        eprintln!("error_calibration: the method must be esmc or md, not {method}");
        std::process::exit(2);
    }
    let number = |i: usize, default: usize| -> usize {
        args.get(i).map_or(default, |s| {
            s.parse().unwrap_or_else(|_| {
                eprintln!(
                    "error_calibration: argument {} must be a positive integer",
                    i + 1
                );
                std::process::exit(2)
            })
        })
    };
    let runs = number(1, 100).max(2) as u64;
    let particles = number(2, if method == "md" { 2000 } else { 20_000 });
    let windows = number(3, 40);
    let state_name = args.get(4).map_or("2d", String::as_str);
    let Some(state) = State::parse(state_name) else {
        eprintln!(
            "error_calibration: the state must be 2d, 2d-heavy, 3d or 3d-cooling, not {state_name}"
        );
        std::process::exit(2);
    };
    let measure = number(5, 400);
    let warm_up = number(6, 100);
    let reports = all_runs(method, state, runs, (particles, windows, measure, warm_up))?;
    println!(
        "{method}, {state_name}: {runs} runs of N = {particles}, {warm_up} + {measure} \
         collisions per particle in {windows} windows; calibrated: ratio 1 ± {:.3}, 4.6 % \
         beyond 2 errors",
        1.0 / (2.0 * (runs as f64 - 1.0)).sqrt()
    );
    println!(
        "{:>15} {:>12} {:>12} {:>7} {:>10} {:>8}",
        "observable", "scatter", "rms error", "ratio", "beyond 2", "max |z|"
    );
    for (index, (name, _)) in reports[0].iter().enumerate() {
        let estimates: Vec<Estimate> = reports.iter().map(|r| r[index].1).collect();
        let Some(c) = calibration(&estimates) else {
            continue;
        };
        println!(
            "{name:>15} {:>12.3e} {:>12.3e} {:>7.3} {:>9.1}% {:>8.2}",
            c.scatter,
            c.rms_error,
            c.ratio,
            100.0 * c.beyond_two,
            c.largest_deviation
        );
    }
    Ok(())
}
