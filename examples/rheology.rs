//! Command-line driver: the rheology of one state point by one method, through the library's
//! one-point call `point::run_point`. Every flag is explained in `docs/cli.md`; `--help`
//! lists them with units, defaults and ranges.
//!
//! ```text
//! cargo run --release --example rheology -- --method esmc --dim 2 --phi 0.2 --alpha 0.9 \
//!     --mass-ratio 4 --size-ratio 1 --x1 0.5
//! cargo run --release --example rheology -- --method md --species 1:1:0.3 --species 0.5:1:0.3 \
//!     --species 0.25:1:0.4 --alpha-pair 1:3:0.8 --json
//! ```

use std::io::Write as _;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{CommandFactory, FromArgMatches, parser::ValueSource};
use granular_rheology::point::{
    MethodSettings, MixtureSpec, PairValue, PointControl, PointRequest, PointSpec, RoughSpec,
    Warning, WarningCode, run_point,
};
use granular_rheology::{Error, Majorant, Method, Observables, Preset, RunLength, Scheme};

#[path = "support/cli.rs"]
mod cli;
#[path = "support/output.rs"]
mod output;

use cli::{Cli, MajorantArg, MethodArg, ObserveArg, PresetArg, SchemeArg};

/// The flags that only the simulations use, and those only ESMC uses.
const SIMULATION: [&str; 7] = [
    "particles",
    "collisions",
    "warmup",
    "windows",
    "tc",
    "seed",
    "preset",
];
const ESMC_ONLY: [&str; 6] = ["replicas", "scheme", "majorant", "dt", "epoch", "observe"];

/// The state point of the flags: `--mixture FILE`, `--species`, or the binary shorthand.
fn point_spec(c: &Cli) -> Result<PointSpec, String> {
    let mut mixture = if let Some(path) = &c.mixture {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("--mixture: cannot read {}: {e}", path.display()))?;
        toml::from_str::<MixtureSpec>(&text)
            .map_err(|e| format!("--mixture: {} is not a mixture file: {e}", path.display()))?
    } else if !c.species.is_empty() {
        MixtureSpec {
            species: c.species.clone(),
            alpha: c.alpha,
            alpha_pairs: Vec::new(),
            packing_fraction: c.phi,
            boltzmann: c.boltzmann,
        }
    } else if c.x1 == 1.0 {
        let mut one = MixtureSpec::binary(1.0, 1.0, 1.0, c.alpha, c.phi);
        one.species.truncate(1);
        one.boltzmann = c.boltzmann;
        one
    } else {
        let mut two = MixtureSpec::binary(c.mass_ratio, c.size_ratio, c.x1, c.alpha, c.phi);
        two.boltzmann = c.boltzmann;
        two
    };
    let pair = |i, j, value: Option<f64>| value.map(|value| PairValue { i, j, value });
    let binary = [
        pair(1, 1, c.alpha11),
        pair(2, 2, c.alpha22),
        pair(1, 2, c.alpha12),
    ];
    mixture.alpha_pairs.extend(binary.into_iter().flatten());
    mixture.alpha_pairs.extend(c.alpha_pairs.iter().copied());
    let rough_given = [c.beta, c.beta11, c.beta22, c.beta12, c.inertia]
        .iter()
        .any(Option::is_some)
        || !c.beta_pairs.is_empty();
    let rough = rough_given.then(|| {
        let binary = [
            pair(1, 1, c.beta11),
            pair(2, 2, c.beta22),
            pair(1, 2, c.beta12),
        ];
        RoughSpec {
            beta: c.beta.unwrap_or(-1.0),
            beta_pairs: binary
                .into_iter()
                .flatten()
                .chain(c.beta_pairs.iter().copied())
                .collect(),
            inertia: c.inertia,
        }
    });
    Ok(PointSpec {
        dimension: c.dim as usize,
        mixture,
        shear_rate: c.shear_rate,
        rough,
    })
}

/// The request of the flags: the method's own preset, then every flag given over it.
fn request(c: &Cli) -> Result<PointRequest, String> {
    let (method, md) = match c.method {
        MethodArg::Esmc => (Method::Esmc, false),
        MethodArg::Md => (Method::Md, true),
        MethodArg::Grad => (Method::Grad, false),
        MethodArg::NavierStokes => (Method::NavierStokes, false),
    };
    if md && c.boltzmann {
        return Err(
            "--boltzmann: MD moves real hard particles and has no Boltzmann limit; use \
                    --method esmc, grad or navier-stokes"
                .into(),
        );
    }
    let preset = match c.preset {
        PresetArg::Quick => Preset::Quick,
        PresetArg::Standard => Preset::Standard,
        PresetArg::Publication => Preset::Publication,
    };
    let mut settings = MethodSettings::preset(method, preset);
    let run = match &mut settings {
        MethodSettings::Esmc(s) => {
            s.config.particles = c.particles.unwrap_or(s.config.particles);
            s.config.replicas = c.replicas.unwrap_or(s.config.replicas);
            s.config.scheme = match c.scheme {
                SchemeArg::Exact => Scheme::Exact,
                SchemeArg::Stepped => Scheme::Stepped { dt: c.dt },
            };
            s.config.epoch = c.epoch;
            s.config.majorant = match c.majorant {
                MajorantArg::Bounds => Majorant::ParticleBounds,
                MajorantArg::Maximum => Majorant::SpeciesMaximum,
            };
            if c.observe == ObserveArg::Rheology {
                s.config.observables = Observables::RHEOLOGY_ONLY;
            }
            Some(&mut s.run)
        }
        MethodSettings::Md(s) => {
            s.config.particles = c.particles.unwrap_or(s.config.particles);
            s.config.collapse_guard = c.tc;
            Some(&mut s.run)
        }
        MethodSettings::Grad | MethodSettings::NavierStokes => None,
    };
    if let Some(run) = run {
        let collisions =
            |given: Option<f64>, preset| given.map_or(preset, RunLength::CollisionsPerParticle);
        run.warm_up = collisions(c.warmup, run.warm_up);
        run.measure = collisions(c.collisions, run.measure);
        run.windows = c.windows.unwrap_or(run.windows);
    }
    Ok(PointRequest {
        point: point_spec(c)?,
        method: settings,
        seed: c.seed,
    })
}

/// Warnings for the flags given that the chosen method or scheme does not use: reported, not
/// refused, so that a script may pass one set of flags to every method.
fn ignored(c: &Cli, given: &[String]) -> Vec<Warning> {
    let theory = matches!(c.method, MethodArg::Grad | MethodArg::NavierStokes);
    let stepped = c.scheme == SchemeArg::Stepped;
    given
        .iter()
        .filter_map(|id| {
            let id = id.as_str();
            let reason = match c.method {
                _ if theory && (SIMULATION.contains(&id) || ESMC_ONLY.contains(&id)) => {
                    "applies to the simulations (esmc, md) only"
                }
                MethodArg::Grad if id == "boltzmann" => "is implied by grad, a dilute theory",
                MethodArg::Md if ESMC_ONLY.contains(&id) => "applies to esmc only",
                MethodArg::Esmc if id == "tc" => "applies to md only (its collapse guard)",
                MethodArg::Esmc if id == "dt" && !stepped => "applies to --scheme stepped only",
                MethodArg::Esmc if matches!(id, "epoch" | "majorant") && stepped => {
                    "applies to the exact scheme only"
                }
                _ if id == "beta" && [c.beta11, c.beta22, c.beta12].iter().all(Option::is_some) => {
                    "is overridden by --beta11, --beta22 and --beta12"
                }
                _ => return None,
            };
            let flag = format!("--{}", id.replace('_', "-"));
            Some(Warning::new(
                WarningCode::IgnoredInput,
                format!("{flag} {reason}; ignored"),
            ))
        })
        .collect()
}

/// Writes to standard output; a reader that closed the pipe early (`| head`) ends it quietly.
fn emit(text: &str) -> ExitCode {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write the result: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let c = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let given: Vec<String> = matches
        .ids()
        .filter(|id| matches.value_source(id.as_str()) == Some(ValueSource::CommandLine))
        .map(|id| id.to_string())
        .collect();
    let request = match request(&c) {
        Ok(r) => r,
        Err(message) => {
            eprintln!("error: {message}");
            return ExitCode::from(2);
        }
    };
    // The first Ctrl-C stops at the next window and keeps what was measured; a second exits.
    let control = PointControl {
        checkpoint: c.checkpoint.clone(),
        progress: (!c.quiet && !c.json).then(|| Arc::new(|p: &_| eprint!("\r{p}   ")) as _),
        ..PointControl::default()
    };
    let (stop, presses) = (control.stop.clone(), Arc::new(AtomicUsize::new(0)));
    let _ = ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) > 0 {
            std::process::exit(130);
        }
        stop.stop();
    });
    let result = run_point(&request, &control);
    if control.progress.is_some() {
        eprintln!();
    }
    match result {
        Ok(mut report) => {
            report.warnings.extend(ignored(&c, &given));
            if !c.quiet && !c.json {
                report
                    .warnings
                    .iter()
                    .for_each(|w| eprintln!("warning: {}", w.message));
            }
            emit(&if c.json {
                output::json(&report)
            } else {
                output::table(&report)
            })
        }
        Err(_) if control.stop.is_stopped() => {
            eprintln!("stopped during the warm-up: nothing was measured");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("error: {e}");
            if matches!(e, Error::InelasticCollapse { .. }) {
                eprintln!(
                    "hint: MD's guard is --tc T, a contact duration in the units of this \
                           driver (for example --tc 1e-4); see docs/validation.md, \"The collapse guard\""
                );
            }
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn cli(args: &[&str]) -> Cli {
        Cli::try_parse_from(std::iter::once("rheology").chain(args.iter().copied()))
            .expect("valid flags")
    }
    fn refused(args: &[&str]) -> String {
        Cli::try_parse_from(std::iter::once("rheology").chain(args.iter().copied()))
            .expect_err("must be refused")
            .to_string()
    }

    #[test]
    fn the_flags_are_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn bad_values_name_the_flag_and_its_range() {
        for (args, flag, range) in [
            (&["--x1", "1.5"][..], "--x1", "(0, 1]"),
            (&["--x1", "0"], "--x1", "(0, 1]"),
            (&["--particles", "-5"], "--particles", "[1, 1e15]"),
            (&["--particles", "0"], "--particles", "[1, 1e15]"),
            (&["--particles", "2.5"], "--particles", "whole number"),
            (&["--shear-rate", "-5"], "--shear-rate", "[0, inf)"),
            (&["--alpha", "1.1"], "--alpha", "[0, 1]"),
            (&["--phi", "x"], "--phi", "not a number"),
            (&["--beta12", "2"], "--beta12", "[-1, 1]"),
            (&["--inertia", "0.7"], "--inertia", "(0, 2/3]"),
            (&["--windows", "1"], "--windows", "[2, 1e15]"),
            (&["--dim", "4"], "--dim", "2..=3"),
            (&["--species", "1:1"], "--species", "MASS:DIAMETER:FRACTION"),
            (&["--alpha-pair", "1:2"], "--alpha-pair", "I:J:VALUE"),
        ] {
            let message = refused(args);
            assert!(
                message.contains(flag) && message.contains(range),
                "{args:?}: {message}"
            );
        }
        assert!(refused(&["--species", "1:1:1", "--mass-ratio", "2"]).contains("cannot be used"));
        assert!(refused(&["--bogus"]).contains("--bogus"));
    }

    #[test]
    fn each_method_takes_its_own_preset_and_flags_override_it() {
        let md = request(&cli(&["--method", "md"])).unwrap();
        let MethodSettings::Md(s) = &md.method else {
            panic!()
        };
        assert_eq!(s.config.particles, Preset::Standard.md_config().particles);
        let md = request(&cli(&[
            "--method",
            "md",
            "--particles",
            "5e2",
            "--windows",
            "8",
        ]))
        .unwrap();
        let MethodSettings::Md(s) = &md.method else {
            panic!()
        };
        assert_eq!((s.config.particles, s.run.windows), (500, 8));
        assert!(
            request(&cli(&["--method", "md", "--boltzmann"]))
                .unwrap_err()
                .starts_with("--boltzmann")
        );
    }

    #[test]
    fn species_come_from_flags_files_or_the_binary_shorthand() {
        let flags = cli(&[
            "--species",
            "1:1:0.5",
            "--species",
            "0.25:1:0.5",
            "--alpha-pair",
            "1:2:0.8",
        ]);
        let from_flags = point_spec(&flags).unwrap();
        let binary = point_spec(&cli(&["--alpha12", "0.8"])).unwrap();
        assert_eq!(
            from_flags.mixture.mixture::<2>().unwrap(),
            binary.mixture.mixture::<2>().unwrap()
        );
        let path =
            std::env::temp_dir().join(format!("rheology-mixture-{}.toml", std::process::id()));
        std::fs::write(
            &path,
            "alpha = 0.9\npacking_fraction = 0.2\nalpha_pairs = [{ i = 1, j = 2, value = 0.8 }]\n\
             species = [{ mass = 1, diameter = 1, fraction = 0.5 }, { mass = 0.25, diameter = 1, fraction = 0.5 }]\n",
        )
        .unwrap();
        let file = point_spec(&cli(&["--mixture", path.to_str().unwrap()])).unwrap();
        assert_eq!(file.mixture, from_flags.mixture);
        std::fs::write(&path, "alpha = 0.9\nphi = 0.2\n").unwrap();
        let bad = point_spec(&cli(&["--mixture", path.to_str().unwrap()])).unwrap_err();
        assert!(bad.starts_with("--mixture:"), "{bad}");
        std::fs::remove_file(&path).unwrap();
        assert_eq!(
            point_spec(&cli(&["--x1", "1"]))
                .unwrap()
                .mixture
                .species
                .len(),
            1
        );
    }

    #[test]
    fn rough_flags_select_the_rough_rule() {
        assert!(point_spec(&cli(&[])).unwrap().rough.is_none());
        let rough = point_spec(&cli(&["--beta", "0.1", "--beta12", "0.2"]))
            .unwrap()
            .rough
            .unwrap();
        assert_eq!(rough.beta_matrix(2), vec![vec![0.1, 0.2], vec![0.2, 0.1]]);
        assert!(
            point_spec(&cli(&["--inertia", "0.3"]))
                .unwrap()
                .rough
                .is_some()
        );
    }

    #[test]
    fn flags_a_method_does_not_use_are_named() {
        let named = |args: &[&str], given: &[&str]| -> Vec<String> {
            let given: Vec<String> = given.iter().map(|g| g.to_string()).collect();
            ignored(&cli(args), &given)
                .into_iter()
                .map(|w| w.message)
                .collect()
        };
        assert!(
            named(&["--dt", "0.02"], &["dt"])[0].starts_with("--dt applies to --scheme stepped")
        );
        assert!(
            named(
                &["--method", "md", "--replicas", "4"],
                &["method", "replicas"]
            )[0]
            .starts_with("--replicas applies to esmc only")
        );
        assert!(
            named(&["--method", "grad", "--seed", "3"], &["method", "seed"])[0]
                .starts_with("--seed")
        );
        assert!(named(&["--method", "md", "--tc", "1e-4"], &["method", "tc"]).is_empty());
    }

    #[test]
    fn json_echoes_the_inputs_and_carries_the_warnings() {
        let c = cli(&[
            "--method",
            "md",
            "--particles",
            "200",
            "--warmup",
            "20",
            "--collisions-per-particle",
            "20",
            "--windows",
            "3",
            "--alpha",
            "0.8",
        ]);
        let report = run_point(&request(&c).unwrap(), &PointControl::default()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&output::json(&report)).unwrap();
        assert_eq!(v["inputs"]["point"]["mixture"]["alpha"], 0.8);
        assert_eq!(v["inputs"]["settings"]["config"]["particles"], 200);
        assert_eq!(v["inputs"]["method"], "md");
        assert_eq!(v["mole_fractions"], serde_json::json!([0.5, 0.5]));
        assert_eq!(v["t_fractions"].as_array().unwrap().len(), 2);
        assert!(v["t1_t2"]["mean"].is_number());
        let codes: Vec<&str> = v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w["code"].as_str().unwrap())
            .collect();
        assert!(codes.contains(&"few_samples"), "{codes:?}");
        assert_eq!(v["stopped"], false);
    }
}
