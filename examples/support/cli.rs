//! The flags of the `rheology` driver (clap derive): help text with units, defaults and
//! ranges, and value parsers that name the flag and its range when they refuse a value.

use clap::{Parser, ValueEnum};
use granular_rheology::point::{
    MethodSettings, MixtureSpec, PairValue, PointRequest, PointSpec, RoughSpec, Species, Warning,
    WarningCode,
};
use granular_rheology::theory::Closure;
use granular_rheology::{Majorant, Method, Observables, Preset, RunLength, Scheme};

/// Checks that a number lies in a range; clap prefixes the flag's name.
fn number_in(text: &str, ok: impl Fn(f64) -> bool, range: &str) -> Result<f64, String> {
    let x: f64 = text
        .parse()
        .map_err(|_| format!("'{text}' is not a number; expected {range}"))?;
    if x.is_finite() && ok(x) {
        Ok(x)
    } else {
        Err(format!("{text} is outside {range}"))
    }
}
pub fn unit(t: &str) -> Result<f64, String> {
    number_in(t, |x| (0.0..=1.0).contains(&x), "[0, 1]")
}
pub fn positive(t: &str) -> Result<f64, String> {
    number_in(t, |x| x > 0.0, "(0, inf)")
}
pub fn non_negative(t: &str) -> Result<f64, String> {
    number_in(t, |x| x >= 0.0, "[0, inf)")
}
pub fn packing(t: &str) -> Result<f64, String> {
    number_in(
        t,
        |x| x > 0.0 && x < 1.0,
        "(0, 1); hard disks jam near 0.82, spheres near 0.64",
    )
}
pub fn fraction(t: &str) -> Result<f64, String> {
    number_in(
        t,
        |x| x > 0.0 && x <= 1.0,
        "(0, 1]; 1 is a one-species fluid",
    )
}
pub fn beta(t: &str) -> Result<f64, String> {
    number_in(
        t,
        |x| (-1.0..=1.0).contains(&x),
        "[-1, 1] (-1 smooth, 1 perfectly rough)",
    )
}
pub fn inertia(t: &str) -> Result<f64, String> {
    number_in(
        t,
        |x| x > 0.0 && x <= 2.0 / 3.0,
        "(0, 2/3] (2/5 uniform spheres, 1/2 disks)",
    )
}
pub fn shear(t: &str) -> Result<f64, String> {
    number_in(
        t,
        |x| x >= 0.0,
        "[0, inf); 0 is the homogeneous cooling state",
    )
}
/// A whole number of at least `min`, also in exponent form (`1e5`).
fn count_from(t: &str, min: usize) -> Result<usize, String> {
    let x: f64 = t
        .parse()
        .map_err(|_| format!("'{t}' is not a whole number"))?;
    if x.fract() != 0.0 || x < min as f64 || x > 1e15 {
        return Err(format!("{t} is not a whole number in [{min}, 1e15]"));
    }
    Ok(x as usize)
}
pub fn count(t: &str) -> Result<usize, String> {
    count_from(t, 1)
}
pub fn windows(t: &str) -> Result<usize, String> {
    count_from(t, 2)
}
pub fn species(t: &str) -> Result<Species, String> {
    Species::parse(t).map_err(|e| e.to_string())
}
pub fn pair(t: &str) -> Result<PairValue, String> {
    PairValue::parse(t, "pair").map_err(|e| e.to_string())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Enskog simulation Monte Carlo.
    Esmc,
    /// Event-driven molecular dynamics, Lees–Edwards boundaries.
    Md,
    /// Grad's solution of the Boltzmann equation (dilute).
    Grad,
    /// Chapman–Enskog Navier–Stokes solution of the Enskog equation.
    NavierStokes,
    /// Grad's solution of the Enskog equation (dense, non-Newtonian).
    EnskogGrad,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClosureArg {
    /// Maxwellians at the partial temperatures.
    Maxwellian,
    /// First-Sonine cooling state: fourth cumulants a_i (cooling state, navier-stokes).
    Sonine,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PresetArg {
    /// A first look: seconds.
    Quick,
    /// The defaults.
    Standard,
    /// Error bars for a paper: minutes.
    Publication,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeArg {
    /// Time-continuous, no time-step error.
    Exact,
    /// Bird's time-stepped scheme (--dt).
    Stepped,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MajorantArg {
    /// Per-particle speed bounds.
    #[value(alias = "classes")]
    Bounds,
    /// One species maximum.
    Maximum,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObserveArg {
    /// Every observable.
    All,
    /// The kinetic tensor sampled, no a2 (faster).
    Rheology,
}

/// The rheology of one state point of a granular mixture by one method.
///
/// Reduced units: species 1 has m1 = sigma1 = 1. Errors are one standard error. A flag that
/// the chosen method does not use is ignored with a warning. Ctrl-C stops a simulation at
/// the next window and prints what was measured ("stopped": true); a second Ctrl-C exits at
/// once. Every flag is explained in docs/cli.md.
#[derive(Debug, Clone, Parser)]
#[command(name = "rheology", version, allow_negative_numbers = true)]
pub struct Cli {
    /// Route to the answer.
    #[arg(long, value_enum, default_value = "esmc")]
    pub method: MethodArg,
    /// Dimension: 2 (disks) or 3 (spheres).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dim: u8,
    /// Packing fraction phi, in (0, 1).
    #[arg(long, default_value_t = 0.2, value_parser = packing)]
    pub phi: f64,
    /// Normal restitution alpha of every pair, in [0, 1].
    #[arg(long, default_value_t = 0.9, value_parser = unit)]
    pub alpha: f64,
    /// alpha of the 1-1 pair, over --alpha, in [0, 1].
    #[arg(long, value_parser = unit)]
    pub alpha11: Option<f64>,
    /// alpha of the 2-2 pair, over --alpha, in [0, 1].
    #[arg(long, value_parser = unit)]
    pub alpha22: Option<f64>,
    /// alpha of the 1-2 pair, over --alpha, in [0, 1].
    #[arg(long, value_parser = unit)]
    pub alpha12: Option<f64>,
    /// alpha of one pair I:J:VALUE (species from 1), repeatable, over --alpha.
    #[arg(long = "alpha-pair", value_parser = pair, value_name = "I:J:VALUE")]
    pub alpha_pairs: Vec<PairValue>,
    /// Binary mixture: m1/m2, in (0, inf).
    #[arg(long, default_value_t = 4.0, value_parser = positive)]
    pub mass_ratio: f64,
    /// Binary mixture: sigma1/sigma2, in (0, inf).
    #[arg(long, default_value_t = 1.0, value_parser = positive)]
    pub size_ratio: f64,
    /// Binary mixture: mole fraction x1 of species 1, in (0, 1].
    #[arg(long, default_value_t = 0.5, value_parser = fraction)]
    pub x1: f64,
    /// A species MASS:DIAMETER:FRACTION, repeatable, instead of the binary flags.
    #[arg(long = "species", value_parser = species, value_name = "M:SIGMA:X",
          conflicts_with_all = ["mass_ratio", "size_ratio", "x1", "mixture"])]
    pub species: Vec<Species>,
    /// A TOML mixture file: species, alpha, alpha_pairs, packing_fraction, boltzmann.
    #[arg(long, value_name = "FILE.toml",
          conflicts_with_all = ["mass_ratio", "size_ratio", "x1", "phi", "alpha", "boltzmann"])]
    pub mixture: Option<std::path::PathBuf>,
    /// Shear rate a, in [0, inf); 0 gives the homogeneous cooling state.
    #[arg(long, default_value_t = 1.0, value_parser = shear)]
    pub shear_rate: f64,
    /// The Boltzmann limit: chi_ij = 1, no collisional transfer (not MD).
    #[arg(long)]
    pub boltzmann: bool,
    /// Closure of the theory routes [default: sonine for the cooling state where it exists,
    /// maxwellian under shear]; grad and enskog-grad under shear take maxwellian only.
    #[arg(long, value_enum)]
    pub closure: Option<ClosureArg>,
    /// Run lengths and sizes of the method's own preset; flags given override it.
    #[arg(long, value_enum, default_value = "standard")]
    pub preset: PresetArg,
    /// Particles N (per replica) [standard preset: ESMC 20000, MD 2000], also 1e5.
    #[arg(long, value_parser = count)]
    pub particles: Option<usize>,
    /// Independent replicas run in parallel, in [1, 1024] [standard preset: ESMC 4, MD 1]; MD
    /// runs one box per replica, each of --particles.
    #[arg(long, value_parser = count)]
    pub replicas: Option<usize>,
    /// Measured collisions per particle [standard preset: ESMC 400, MD 500].
    #[arg(long = "collisions-per-particle", value_parser = positive)]
    pub collisions: Option<f64>,
    /// Warm-up collisions per particle before measuring [standard preset: 100].
    #[arg(long, value_parser = non_negative)]
    pub warmup: Option<f64>,
    /// Measurement windows behind the error bars, in [2, 100000] [standard preset: ESMC 40, MD 20].
    #[arg(long, value_parser = windows)]
    pub windows: Option<usize>,
    /// ESMC time scheme.
    #[arg(long, value_enum, default_value = "exact")]
    pub scheme: SchemeArg,
    /// ESMC majorant of the exact scheme.
    #[arg(long, value_enum, default_value = "bounds")]
    pub majorant: MajorantArg,
    /// ESMC stepped scheme: time step, in mean free times, (0, inf).
    #[arg(long, default_value_t = 0.05, value_parser = positive)]
    pub dt: f64,
    /// ESMC exact scheme: epoch length, in mean free times, (0, inf).
    #[arg(long, default_value_t = 1.0, value_parser = positive)]
    pub epoch: f64,
    /// What ESMC observes.
    #[arg(long, value_enum, default_value = "all")]
    pub observe: ObserveArg,
    /// MD collapse guard: contact duration t_c (TC model), in (0, inf) [off].
    #[arg(long, value_parser = positive)]
    pub tc: Option<f64>,
    /// Random seed.
    #[arg(long, default_value_t = 2006)]
    pub seed: u64,
    /// Rough particles: tangential restitution of every pair, in [-1, 1].
    #[arg(long, value_parser = beta)]
    pub beta: Option<f64>,
    /// beta of the 1-1 pair, in [-1, 1].
    #[arg(long, value_parser = beta)]
    pub beta11: Option<f64>,
    /// beta of the 2-2 pair, in [-1, 1].
    #[arg(long, value_parser = beta)]
    pub beta22: Option<f64>,
    /// beta of the 1-2 pair, in [-1, 1].
    #[arg(long, value_parser = beta)]
    pub beta12: Option<f64>,
    /// beta of one pair I:J:VALUE (species from 1), repeatable.
    #[arg(long = "beta-pair", value_parser = pair, value_name = "I:J:VALUE")]
    pub beta_pairs: Vec<PairValue>,
    /// Rough particles: reduced moment of inertia q = I/(m (sigma/2)^2), in (0, 2/3]
    /// [2/5 spheres, 1/2 disks].
    #[arg(long, value_parser = inertia)]
    pub inertia: Option<f64>,
    /// Save the run at every window to PATH, and continue from PATH if it exists.
    #[arg(long, value_name = "PATH")]
    pub checkpoint: Option<std::path::PathBuf>,
    /// Print one JSON object (inputs, results, diagnostics, warnings).
    #[arg(long)]
    pub json: bool,
    /// No progress line and no warnings on standard error.
    #[arg(long)]
    pub quiet: bool,
}

/// The flags that only the simulations use, and those only ESMC uses.
const SIMULATION: [&str; 8] = [
    "replicas",
    "particles",
    "collisions",
    "warmup",
    "windows",
    "tc",
    "seed",
    "preset",
];
const ESMC_ONLY: [&str; 5] = ["scheme", "majorant", "dt", "epoch", "observe"];

impl Cli {
    /// Warnings for the flags given that the chosen method or scheme does not use: reported, not
    /// refused, so that a script may pass one set of flags to every method.
    pub fn ignored(&self, given: &[String]) -> Vec<Warning> {
        let c = self;
        let theory = matches!(
            c.method,
            MethodArg::Grad | MethodArg::NavierStokes | MethodArg::EnskogGrad
        );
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
                    _ if !theory && id == "closure" => {
                        "applies to the theories (grad, navier-stokes, enskog-grad) only"
                    }
                    MethodArg::Md if ESMC_ONLY.contains(&id) => "applies to esmc only",
                    MethodArg::Esmc if id == "tc" => "applies to md only (its collapse guard)",
                    MethodArg::Esmc if id == "dt" && !stepped => "applies to --scheme stepped only",
                    MethodArg::Esmc if matches!(id, "epoch" | "majorant") && stepped => {
                        "applies to the exact scheme only"
                    }
                    _ if id == "beta"
                        && [c.beta11, c.beta22, c.beta12].iter().all(Option::is_some) =>
                    {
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

    /// The state point of the flags: `--mixture FILE`, `--species`, or the binary shorthand.
    pub fn point_spec(&self) -> Result<PointSpec, String> {
        let c = self;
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
    pub fn request(&self) -> Result<PointRequest, String> {
        let c = self;
        let (method, md) = match c.method {
            MethodArg::Esmc => (Method::Esmc, false),
            MethodArg::Md => (Method::Md, true),
            MethodArg::Grad => (Method::Grad, false),
            MethodArg::NavierStokes => (Method::NavierStokes, false),
            MethodArg::EnskogGrad => (Method::EnskogGrad, false),
        };
        if md && c.boltzmann {
            return Err(
                "--boltzmann: MD moves real hard particles and has no Boltzmann limit; use \
                    --method esmc, grad, navier-stokes or enskog-grad"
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
                s.config.replicas = c.replicas.unwrap_or(s.config.replicas);
                Some(&mut s.run)
            }
            MethodSettings::Grad | MethodSettings::NavierStokes | MethodSettings::EnskogGrad => {
                None
            }
        };
        if let Some(run) = run {
            let collisions =
                |given: Option<f64>, preset| given.map_or(preset, RunLength::CollisionsPerParticle);
            run.warm_up = collisions(c.warmup, run.warm_up);
            run.measure = collisions(c.collisions, run.measure);
            run.windows = c.windows.unwrap_or(run.windows);
        }
        Ok(PointRequest {
            point: c.point_spec()?,
            method: settings,
            seed: c.seed,
            closure: c.closure.map(|k| match k {
                ClosureArg::Maxwellian => Closure::Maxwellian,
                ClosureArg::Sonine => Closure::Sonine,
            }),
        })
    }
}

/// The flags behind a library parameter that an error names, so that the message points at
/// what the user typed; `None` where the error names no parameter of the flags.
pub fn flags_of(e: &granular_rheology::Error) -> Option<&'static str> {
    use granular_rheology::Error;
    let name = match e {
        Error::OutOfRange { name, .. } | Error::TooLarge { name, .. } => *name,
        Error::Composition { .. } => "mole_fraction",
        Error::InfeasiblePacking { .. } => "packing_fraction",
        _ => return None,
    };
    Some(match name {
        "packing_fraction" => "--phi (or packing_fraction of --mixture)",
        "alpha" | "restitution alpha_ij" => "--alpha, --alpha11/22/12 or --alpha-pair",
        "mass" | "mass_ratio" => "--mass-ratio or --species",
        "diameter" | "size_ratio" | "sigma" => "--size-ratio or --species",
        "mole_fraction" => "--x1 or --species",
        "alpha_pairs species" => "--alpha-pair",
        "beta_pairs species" => "--beta-pair",
        "beta" => "--beta, --beta11/22/12 or --beta-pair",
        "inertia" | "inertia_i" => "--inertia",
        "particles" => "--particles",
        "replicas" => "--replicas",
        "windows" => "--windows",
        "measure" => "--collisions-per-particle",
        "dt" => "--dt",
        "epoch" => "--epoch",
        "collapse_guard" => "--tc",
        "shear_rate" => "--shear-rate",
        "dimension" => "--dim",
        _ => return None,
    })
}
