//! Presets: three measured points on each solver's cost-against-accuracy curve.
//!
//! A preset fixes the knobs a user would otherwise have to tune (particles, replicas, warm-up
//! and measurement lengths, windows) to one of three levels. Their cost and error at the
//! paper's 2D state (φ = 0.2, α = 0.9, m1/m2 = 4, x1 = 1/2, equal sizes, a = 1) are measured
//! by `examples/tradeoff.rs` and published in `docs/speed-accuracy.md`; the tables on
//! [`crate::EsmcConfig`] and [`crate::EdmdConfig`] quote them. Every preset keeps the exact
//! time scheme and the per-particle-bound majorant of ESMC, which have no time-step error and the
//! lowest cost per collision.
//!
//! ```
//! use granular_rheology::prelude::*;
//! use granular_rheology::preset::Preset;
//!
//! let mix = DiscreteMixture::<2>::binary().mass_ratio(4.0).restitution(0.9).build()?;
//! let (config, plan) = Preset::Quick.esmc();
//! let report = Esmc::<2>::run_replicas(&mix, UniformShear::new(1.0)?, SmoothInelastic, config, &plan)?;
//! assert!(report.rheology.reduced_viscosity.unwrap().mean > 0.0);
//! # Ok::<(), granular_rheology::Error>(())
//! ```

use crate::edmd::EdmdConfig;
use crate::esmc::EsmcConfig;
use crate::run::RunPlan;

/// A level of effort, from a first look to numbers for a paper. The errors quoted are the
/// largest of μ, θ, Π and T1/T2 measured at the paper's 2D state (`docs/speed-accuracy.md`);
/// the costs are CPU-seconds there and grow with N and the run length elsewhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Preset {
    /// A first look: 0.6–1.8 % (ESMC) and 3.4–4.7 % (MD) in a tenth of a CPU-second.
    Quick,
    /// The defaults: 0.08–0.25 % (ESMC) in about 3.5 CPU-seconds, 1.3–1.6 % (MD) in one.
    Standard,
    /// 0.015–0.035 % (ESMC) in about a CPU-minute; 0.2–0.25 % (MD, finite size included)
    /// in about 17 CPU-seconds.
    Publication,
}

impl Preset {
    /// All presets, cheapest first.
    pub const ALL: [Preset; 3] = [Preset::Quick, Preset::Standard, Preset::Publication];

    /// The preset's name as the command-line drivers spell it.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Quick => "quick",
            Preset::Standard => "standard",
            Preset::Publication => "publication",
        }
    }

    /// Parses [`Preset::name`]; `None` for any other string.
    pub fn from_name(name: &str) -> Option<Self> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The ESMC configuration of this preset (exact scheme, per-particle-bound majorant).
    pub fn esmc_config(self) -> EsmcConfig {
        let (particles, replicas) = match self {
            Preset::Quick => (2_000, 2),
            Preset::Standard => (20_000, 4),
            Preset::Publication => (50_000, 8),
        };
        EsmcConfig {
            particles,
            replicas,
            ..EsmcConfig::default()
        }
    }

    /// The ESMC run plan of this preset, in collisions per particle.
    pub fn esmc_plan(self) -> RunPlan {
        let (warm_up, measure, windows) = match self {
            Preset::Quick => (50.0, 200.0, 10),
            Preset::Standard => (100.0, 400.0, 40),
            Preset::Publication => (200.0, 1500.0, 50),
        };
        plan(warm_up, measure, windows)
    }

    /// The ESMC configuration and plan together.
    pub fn esmc(self) -> (EsmcConfig, RunPlan) {
        (self.esmc_config(), self.esmc_plan())
    }

    /// The event-driven MD configuration of this preset.
    pub fn md_config(self) -> EdmdConfig {
        let particles = match self {
            Preset::Quick => 500,
            Preset::Standard => 2_000,
            Preset::Publication => 8_000,
        };
        EdmdConfig {
            particles,
            ..EdmdConfig::default()
        }
    }

    /// The event-driven MD run plan of this preset, in collisions per particle.
    pub fn md_plan(self) -> RunPlan {
        let (warm_up, measure, windows) = match self {
            Preset::Quick => (100.0, 200.0, 10),
            Preset::Standard => (100.0, 500.0, 20),
            Preset::Publication => (200.0, 2000.0, 40),
        };
        plan(warm_up, measure, windows)
    }

    /// The MD configuration and plan together.
    pub fn md(self) -> (EdmdConfig, RunPlan) {
        (self.md_config(), self.md_plan())
    }
}

/// A steady-state plan of the given lengths in collisions per particle.
fn plan(warm_up: f64, measure: f64, windows: usize) -> RunPlan {
    RunPlan::steady_state()
        .warm_up(warm_up)
        .measure(measure)
        .windows(windows)
}

impl core::fmt::Display for Preset {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}
