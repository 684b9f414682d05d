//! How a point is run, as data: the method, its configuration and the run's lengths
//! (warm-up, measurement, windows), without the callbacks of a [`RunPlan`]. Each method has
//! its own defaults, from its [`Preset`]: MD's are MD's, not ESMC's.

use crate::edmd::EdmdConfig;
use crate::esmc::EsmcConfig;
use crate::preset::Preset;
use crate::run::{RunLength, RunPlan, StopFlag};

/// Warm-up, measurement and windows of a simulation, as in [`RunPlan`] without its callbacks.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunSettings {
    /// Unmeasured warm-up.
    pub warm_up: RunLength,
    /// Measurement.
    pub measure: RunLength,
    /// Measurement windows (at least 2).
    pub windows: usize,
    /// Whether a sheared run that is not steady is an error.
    pub require_steady: bool,
    /// The tolerance of the steady-state checks ([`RunPlan::steady_tolerance`]).
    pub steady_tolerance: f64,
}

impl Default for RunSettings {
    /// [`RunPlan::steady_state`]: 100 collisions per particle of warm-up, 400 measured in 40
    /// windows, steadiness required.
    fn default() -> Self {
        let p = RunPlan::steady_state();
        Self {
            warm_up: p.warm_up,
            measure: p.measure,
            windows: p.windows,
            require_steady: p.require_steady,
            steady_tolerance: p.steady_tolerance,
        }
    }
}

impl RunSettings {
    /// Warm-up and measurement in collisions per particle, and the window count.
    pub fn collisions(warm_up: f64, measure: f64, windows: usize) -> Self {
        Self {
            warm_up: RunLength::CollisionsPerParticle(warm_up),
            measure: RunLength::CollisionsPerParticle(measure),
            windows,
            require_steady: true,
            steady_tolerance: RunPlan::steady_state().steady_tolerance,
        }
    }
    /// The plan of a run, ending early when `stop` is set.
    pub fn plan(&self, stop: StopFlag) -> RunPlan {
        RunPlan {
            warm_up: self.warm_up,
            measure: self.measure,
            windows: self.windows,
            require_steady: self.require_steady,
            steady_tolerance: self.steady_tolerance,
            progress: None,
            stop,
        }
    }
}

/// ESMC settings of a sweep. The config's `seed` is replaced by each point's seed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EsmcSettings {
    /// Particles, replicas, scheme, majorant, temperature control.
    pub config: EsmcConfig,
    /// Run length.
    pub run: RunSettings,
}

impl EsmcSettings {
    /// A quick look (seconds per point): 2000 particles, 4 replicas, 50 collisions per
    /// particle of warm-up and 100 measured in 10 windows. Error bars of a few per cent.
    pub fn quick() -> Self {
        Self {
            config: EsmcConfig {
                particles: 2000,
                replicas: 4,
                ..EsmcConfig::default()
            },
            run: RunSettings::collisions(50.0, 100.0, 10),
        }
    }
}

impl EsmcSettings {
    /// The settings of a [`Preset`]: its configuration and run length.
    pub fn preset(preset: Preset) -> Self {
        Self {
            config: preset.esmc_config(),
            run: RunSettings::from(&preset.esmc_plan()),
        }
    }
}

impl MdSettings {
    /// The settings of a [`Preset`]: its configuration and run length.
    pub fn preset(preset: Preset) -> Self {
        Self {
            config: preset.md_config(),
            run: RunSettings::from(&preset.md_plan()),
            steady_start: true,
        }
    }
}

impl From<&RunPlan> for RunSettings {
    /// The lengths of a plan, without its callback and stop flag.
    fn from(plan: &RunPlan) -> Self {
        Self {
            warm_up: plan.warm_up,
            measure: plan.measure,
            windows: plan.windows,
            require_steady: plan.require_steady,
            steady_tolerance: plan.steady_tolerance,
        }
    }
}

/// Event-driven MD settings of a sweep. The config's `seed` is replaced by each point's seed,
/// and, with `steady_start`, its temperature by the point's start temperature.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MdSettings {
    /// Particles, queue, collapse guard.
    pub config: EdmdConfig,
    /// Run length.
    pub run: RunSettings,
    /// Start each sheared point at [`crate::start::start_temperature`], as the `rheology`
    /// driver does, instead of at `config.temperature` (default: true). Off, weak
    /// dissipation spends much of its warm-up heating from T = 1.
    pub steady_start: bool,
}

impl Default for MdSettings {
    fn default() -> Self {
        Self {
            config: EdmdConfig::default(),
            run: RunSettings::default(),
            steady_start: true,
        }
    }
}

/// The four routes to a [`Rheology`].
///
/// [`Rheology`]: crate::observe::Rheology
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Method {
    /// Enskog simulation Monte Carlo ([`Esmc::run_replicas`]).
    ///
    /// [`Esmc::run_replicas`]: crate::esmc::Esmc::run_replicas
    Esmc,
    /// Event-driven molecular dynamics ([`Edmd`]).
    ///
    /// [`Edmd`]: crate::edmd::Edmd
    Md,
    /// Grad's solution of the Boltzmann equation ([`theory::dilute_grad`]); at zero shear the
    /// dilute cooling state.
    ///
    /// [`theory::dilute_grad`]: crate::theory::dilute_grad
    Grad,
    /// The Navier–Stokes Chapman–Enskog solution ([`theory::navier_stokes_usf`]); at zero
    /// shear the Enskog cooling state.
    ///
    /// [`theory::navier_stokes_usf`]: crate::theory::navier_stokes_usf
    NavierStokes,
    /// Grad's solution of the Enskog equation for steady shear, the contact shift to all
    /// orders ([`theory::enskog_grad_usf`]); at zero shear the Enskog cooling state.
    ///
    /// [`theory::enskog_grad_usf`]: crate::theory::enskog_grad_usf
    EnskogGrad,
}

impl Method {
    /// `esmc`, `md`, `grad`, `navier-stokes` or `enskog-grad`, as the `rheology` example
    /// spells them.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Esmc => "esmc",
            Method::Md => "md",
            Method::Grad => "grad",
            Method::NavierStokes => "navier-stokes",
            Method::EnskogGrad => "enskog-grad",
        }
    }
    /// The inverse of [`Method::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Method::Esmc,
            Method::Md,
            Method::Grad,
            Method::NavierStokes,
            Method::EnskogGrad,
        ]
        .into_iter()
        .find(|m| m.name() == name)
    }
}

/// A method with its settings.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "method", content = "settings", rename_all = "kebab-case")
)]
pub enum MethodSettings {
    /// ESMC.
    Esmc(EsmcSettings),
    /// Event-driven MD.
    Md(MdSettings),
    /// Grad's dilute theory.
    Grad,
    /// Navier–Stokes Enskog theory.
    NavierStokes,
    /// Grad's solution of the Enskog equation.
    EnskogGrad,
}

impl MethodSettings {
    /// The settings of `preset` for `method`: each simulation its own preset (MD's particles
    /// and run lengths for MD, ESMC's for ESMC); the theories have none.
    ///
    /// ```
    /// use granular_rheology::point::{Method, MethodSettings};
    /// use granular_rheology::Preset;
    /// let MethodSettings::Md(md) = MethodSettings::preset(Method::Md, Preset::Standard) else {
    ///     unreachable!()
    /// };
    /// assert_eq!(md.config.particles, Preset::Standard.md_config().particles);
    /// ```
    pub fn preset(method: Method, preset: Preset) -> Self {
        match method {
            Method::Esmc => MethodSettings::Esmc(EsmcSettings::preset(preset)),
            Method::Md => MethodSettings::Md(MdSettings::preset(preset)),
            Method::Grad => MethodSettings::Grad,
            Method::NavierStokes => MethodSettings::NavierStokes,
            Method::EnskogGrad => MethodSettings::EnskogGrad,
        }
    }

    /// Whether this is one of the kinetic theories (no seed, no run length, no error bars).
    pub fn is_theory(&self) -> bool {
        matches!(
            self,
            MethodSettings::Grad | MethodSettings::NavierStokes | MethodSettings::EnskogGrad
        )
    }

    /// The method.
    pub fn method(&self) -> Method {
        match self {
            MethodSettings::Esmc(_) => Method::Esmc,
            MethodSettings::Md(_) => Method::Md,
            MethodSettings::Grad => Method::Grad,
            MethodSettings::NavierStokes => Method::NavierStokes,
            MethodSettings::EnskogGrad => Method::EnskogGrad,
        }
    }
}
