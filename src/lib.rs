//! # granular-rheology
//!
//! Rheology of granular mixtures: smooth inelastic hard disks (`D = 2`) and spheres
//! (`D = 3`), any number of species, under uniform shear flow (USF) and in the homogeneous
//! cooling state.
//!
//! One [`Mixture`] and one [`ShearState`] feed three routes to the same observables: the
//! Enskog equation solved by Monte Carlo ([`EsmcSolver`]), event-driven molecular dynamics
//! under Lees–Edwards boundaries ([`EventDrivenSolver`]), and kinetic theory. Both
//! simulations keep one contract, [`Solver`], and run under one driver
//! ([`solver::run`]); collision rules plug in through [`EnskogCollision`]. All report a
//! [`Rheology`]: the kinetic and collisional pressure tensor, partial temperatures, cooling
//! rate and the reduced shear viscosity, temperature and pressure of Montanero, Garzó, Alam
//! and Luding, *Rheology of two- and three-dimensional granular mixtures under uniform shear
//! flow: Enskog kinetic theory versus molecular dynamics simulations*, Granular Matter
//! (2006). Equation numbers in this documentation are that paper's printed ones:
//! (1) the flow u = a y x̂, (2) the steady energy balance, (3)-(4) the Enskog equation and its
//! collision operator, (5) the collision rule, (6)-(12) fluxes and their estimators,
//! (13)-(15) reduced quantities, (16)-(17) contact values.
//!
//! ```
//! use granular_rheology::prelude::*;
//!
//! // The paper's 2D state: φ = 0.2, m1/m2 = 4, α = 0.9, x1 = 1/2, equal sizes.
//! let mix = DiscreteMixture::<2>::binary()
//!     .mass_ratio(4.0)
//!     .size_ratio(1.0)
//!     .mole_fraction(0.5)
//!     .restitution(0.9)
//!     .packing_fraction(0.2)
//!     .build()?;
//! // Equal sizes: every χ_ij is Henderson's (1 − 7φ/16)/(1 − φ)².
//! let henderson = (1.0 - 7.0 * 0.2 / 16.0) / (0.8f64 * 0.8);
//! assert!((mix.contact_value(0, 1) - henderson).abs() < 1e-12);
//! # Ok::<(), granular_rheology::Error>(())
//! ```
//!
//! Generic code carries the bound `Dim<D>: Dimension`, which admits only 2 and 3:
//!
//! ```compile_fail
//! use granular_rheology::prelude::*;
//! let mix = DiscreteMixture::<4>::binary().build();
//! ```
//!
//! ## Features
//! - `rayon` (default): ESMC replicas and sweep points in parallel.
//! - `serde`: `Serialize`/`Deserialize` for [`Esmc`] and [`Edmd`] (checkpoints: a restored
//!   solver continues bit for bit), the configurations, rules, states, point requests and
//!   reports (`docs/checkpoints.md`).
//! - `checkpoint`: checkpoint files of a state point's run (`point::checkpoint`).
//! - `sweep`: resumable, shardable sweeps (`sweep`), written as JSON lines and CSV.
//! - `progress`: a terminal progress bar for sweeps (implies `sweep`).
//! - `plot`: four-panel SVG figures (`plot`).
//! - `proptest`: the `testing` module, property checks for user collision rules.

#![warn(missing_docs)]
#![warn(clippy::undocumented_unsafe_blocks)]

pub mod collision;
pub mod dim;
pub mod edmd;
pub mod error;
pub mod esmc;
#[cfg(feature = "serde")]
mod float_text;
mod huge_pages;
pub mod mixture;
pub mod observe;
#[cfg(feature = "plot")]
pub mod plot;
pub mod point;
mod prefetch;
pub mod preset;
pub mod replicas;
pub mod run;
#[cfg(feature = "serde")]
mod serde_arrays;
pub mod shear;
pub mod solver;
pub mod start;
#[cfg(feature = "sweep")]
pub mod sweep;
#[cfg(feature = "proptest")]
pub mod testing;
pub mod theory;
mod user_state;

pub use collision::{
    CollisionOutcome, Elastic, EnskogCollision, SmoothInelastic, Spin, Viscoelastic,
};
pub use dim::{Dim, Dimension, Tensor, VecD, Vector};
pub use edmd::{Edmd, EdmdBuilder, EdmdConfig};
pub use error::{Error, Result};
pub use esmc::{Esmc, EsmcBuilder, EsmcConfig, Majorant, Observables, Scheme, TemperatureControl};
pub use mixture::{
    BinaryMixtureBuilder, ContactModel, DiscreteMixture, Mixture, MixtureBuilder, PairParams,
    PairTable,
};
pub use observe::{
    Autocorrelation, BlockAverager, CollisionRecord, Estimate, Observer, PressureTensor,
    ReducedUnits, Rheology, Snapshot, WindowSample,
};
pub use point::{
    EsmcSettings, MdSettings, Method, MethodSettings, PointReport, PointRequest, RunSettings,
    run_point,
};
pub use preset::Preset;
pub use run::{Progress, RunCounters, RunLength, RunPlan, RunReport, Stage, StopFlag};
pub use shear::{HomogeneousCooling, ShearState, UniformShear};
pub use solver::{
    EsmcSolver, EventDrivenSolver, EventKind, EventRecord, Mark, Solver, StepStats, Target,
};
#[cfg(feature = "sweep")]
pub use sweep::{
    MethodSpec, StatePoint, Sweep, SweepFiles, SweepRecord, SweepRunner, SweepSummary, merge,
};

/// Everything a driver usually needs, in one `use`.
pub mod prelude {
    pub use crate::collision::{
        CollisionOutcome, Elastic, EnskogCollision, SmoothInelastic, Viscoelastic,
    };
    pub use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};
    pub use crate::edmd::{Edmd, EdmdConfig};
    pub use crate::error::{Error, Result};
    pub use crate::esmc::{Esmc, EsmcConfig, Majorant, Observables, Scheme, TemperatureControl};
    pub use crate::mixture::{ContactModel, DiscreteMixture, Mixture, PairParams, PairTable};
    pub use crate::observe::{
        CollisionRecord, Estimate, Observer, PressureTensor, ReducedUnits, Rheology, Snapshot,
        WindowSample,
    };
    pub use crate::preset::Preset;
    pub use crate::run::{RunLength, RunPlan, RunReport, StopFlag};
    pub use crate::shear::{HomogeneousCooling, ShearState, UniformShear};
    pub use crate::solver::{EsmcSolver, EventDrivenSolver, EventKind, EventRecord, Solver};
}

/// The README's driver, compiled and run as a doctest so it cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The checkpoint example of `docs/checkpoints.md`, compiled and run as a doctest.
#[cfg(all(doctest, feature = "serde"))]
#[doc = include_str!("../docs/checkpoints.md")]
pub struct CheckpointDoctests;
