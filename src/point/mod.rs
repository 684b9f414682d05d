//! One state point by one method, with its diagnostics: the call behind the `rheology`
//! command line, every sweep point and the documentation generators, so that one point and
//! one seed give one answer wherever they are run.
//!
//! A [`PointRequest`] is data: the state point ([`PointSpec`]: dimension, mixture of any
//! number of species, shear rate, roughness), the method with its settings
//! ([`MethodSettings`]) and the seed. [`run_point`] returns a [`PointReport`]: the request
//! after defaults, the rheology with error bars, the pressure tensor, the work counters, the
//! run's [`Diagnostics`] and the [`Warning`]s drawn from them (homogeneity of an MD box, few
//! effective samples, the cooling bias of free-cooling windows, the collapse guard). Each
//! method takes its own defaults from its [`Preset`]: MD runs MD's standard
//! preset, not ESMC's particle count.
//!
//! ```
//! use granular_rheology::point::{run_point, Method, MixtureSpec, PointControl, PointRequest, PointSpec};
//! use granular_rheology::Preset;
//! // The paper's 3D state by the Navier–Stokes theory and by a quick ESMC.
//! let point = PointSpec {
//!     dimension: 3,
//!     mixture: MixtureSpec::binary(4.0, 1.0, 0.5, 0.7, 0.1),
//!     shear_rate: 1.0,
//!     rough: None,
//! };
//! let theory = run_point(&PointRequest::new(point.clone(), Method::NavierStokes, Preset::Quick, 1),
//!     &PointControl::default())?;
//! let esmc = run_point(&PointRequest::new(point, Method::Esmc, Preset::Quick, 1),
//!     &PointControl::default())?;
//! let (t, e) = (theory.rheology.reduced_temperature.unwrap(), esmc.rheology.reduced_temperature.unwrap());
//! // Navier–Stokes is far outside its range at α = 0.7: its θ lies some 70 % above ESMC's.
//! assert!((0.5..0.9).contains(&(t.mean / e.mean - 1.0)));
//! # Ok::<(), granular_rheology::Error>(())
//! ```

#[cfg(feature = "checkpoint")]
pub mod checkpoint;
pub mod memory;
mod report;
mod run;
mod settings;
mod spec;

pub use report::{
    COOLING_BIAS, Diagnostics, FEW_SAMPLES, GUARD_INTRUSIVE, INHOMOGENEOUS, PointReport,
    PressureRows, Warning, WarningCode,
};
pub use run::{PointControl, run_point};
pub use settings::{EsmcSettings, MdSettings, Method, MethodSettings, RunSettings};
pub use spec::{MixtureSpec, PairValue, PointSpec, RoughSpec, Species};

use crate::preset::Preset;
use crate::theory::Closure;

/// One state point by one method with one seed: everything that decides the answer.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PointRequest {
    /// The state point.
    pub point: PointSpec,
    /// The method and its settings; the configs' own seeds are replaced by `seed`.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub method: MethodSettings,
    /// The seed of the simulation (ignored by theory).
    pub seed: u64,
    /// The closure of the theory routes; `None` takes each route's own: the first-Sonine
    /// cooling state where it exists (else the Maxwellian one), Maxwellian temperatures for
    /// Navier–Stokes under shear, Grad's trial functions for the Grad theories. The simulations
    /// ignore it.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub closure: Option<Closure>,
}

impl PointRequest {
    /// `point` by `method` at the settings of `preset` (each method its own), with `seed`.
    pub fn new(point: PointSpec, method: Method, preset: Preset, seed: u64) -> Self {
        Self {
            point,
            method: MethodSettings::preset(method, preset),
            seed,
            closure: None,
        }
    }

    /// The request with the configs' seeds set to [`PointRequest::seed`], so that what is
    /// echoed is what ran.
    pub fn normalized(&self) -> Self {
        let mut out = self.clone();
        match &mut out.method {
            MethodSettings::Esmc(s) => s.config.seed = self.seed,
            MethodSettings::Md(s) => s.config.seed = self.seed,
            MethodSettings::Grad | MethodSettings::NavierStokes | MethodSettings::EnskogGrad => {}
        }
        out
    }
}
