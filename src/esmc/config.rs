//! Configuration of the ESMC solver: every speed-against-accuracy knob in one place.

use crate::error::{Error, Result, check};

/// Time integration of the Enskog Monte Carlo process.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Scheme {
    /// Time-continuous jump process with a majorant (thinning): no time-step error, lazy
    /// exact streaming of each particle, exact time integrals of the kinetic tensor.
    Exact,
    /// The classic operator-split scheme of the paper: half a streaming step, the collisions
    /// of one step, half a streaming step (Strang splitting, splitting error O(Δt²)).
    Stepped {
        /// Time step in mean free times (the inverse Maxwellian collision frequency per
        /// particle at the current temperature).
        dt: f64,
    },
}

/// How the exact scheme bounds the candidate rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Majorant {
    /// |g| ≤ b_k + b_ℓ with per-particle bounds: b_k is the largest speed of particle k's
    /// own free flight over the epoch (rounded up to a fine grid of levels), raised when a
    /// collision makes it faster (see `docs/esmc.md`). Accepts several times more
    /// candidates (the default).
    ParticleBounds,
    /// |g| ≤ B_i + B_j with B the largest speed of each species: the classic DSMC bound,
    /// cheaper per candidate but rejecting most. The stepped scheme always uses it.
    SpeciesMaximum,
}

/// How the temperature is treated during a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TemperatureControl {
    /// Rescale under shear never, in the cooling state always (the default).
    Auto,
    /// Fixed shear rate; the temperature evolves freely (the paper's set-up).
    Free,
    /// Constant temperature: at every epoch or step boundary the velocities are rescaled
    /// to the reference temperature and the shear rate by the same factor, which leaves the
    /// reduced dynamics invariant. In the cooling state this measures the scaled
    /// (self-similar) state.
    Rescale,
}

/// Which measurements an [`super::Esmc`] run pays for. Quantities switched off are not
/// accumulated; the rheology reports them as missing (`None`) or, for the kinetic tensor,
/// from a cheaper estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Observables {
    /// Exact time integrals of the kinetic tensor over every free flight (default true).
    /// When false, the kinetic tensor and the partial temperatures are sampled from the
    /// population at the start of every epoch or step, weighted by its length: unbiased in
    /// a steady or rescaled state and a little noisier, and it saves the two flights'
    /// corrections of every accepted collision. In a freely cooling run (no rescaling) the samples lag the
    /// decaying temperature by half an epoch, a relative bias of about ζ h / 2.
    pub exact_kinetic_integrals: bool,
    /// Second and fourth speed moments of every species at every epoch start, for the
    /// cumulant a_2 (default true).
    pub velocity_moments: bool,
}

impl Default for Observables {
    fn default() -> Self {
        Self::ALL
    }
}

impl Observables {
    /// Everything the rheology reports, with exact kinetic integrals.
    pub const ALL: Self = Self {
        exact_kinetic_integrals: true,
        velocity_moments: true,
    };
    /// The cheapest set that still gives μ, θ, Π, T_1/T_2, p/(nT) and ζ: sampled kinetic
    /// tensor, no velocity moments (a_2 is then missing).
    pub const RHEOLOGY_ONLY: Self = Self {
        exact_kinetic_integrals: false,
        velocity_moments: false,
    };
}

/// Parameters of an [`super::Esmc`] run. Costs and errors of each choice are tabulated in
/// `docs/speed-accuracy.md`, `docs/performance.md` and `docs/validation.md`.
///
/// [`crate::Preset`] picks three measured points (`Preset::esmc` returns the configuration
/// with its [`crate::RunPlan`]). At the paper's 2D state (φ = 0.2, α = 0.9, m1/m2 = 4,
/// `cargo run --release -p granular-rheology-tools --bin tradeoff`), errors relative to a long reference run:
///
/// | preset | N × replicas | warm-up + measured collisions per particle | CPU s | error μ | error T1/T2 |
/// |---|---|---|---|---|---|
/// | `Quick` | 2000 × 2 | 50 + 200 | 0.085 | 1.8 % | 0.6 % |
/// | `Standard` (the default) | 20 000 × 4 | 100 + 400 | 3.5 | 0.25 % | 0.08 % |
/// | `Publication` | 50 000 × 8 | 200 + 1500 | 54 | 0.035 % | 0.015 % |
///
/// (CPU-seconds on the 2-core AMD EPYC named on that page.)
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EsmcConfig {
    /// Simulated particles N per replica (all species). The finite-N bias is O(1/N).
    pub particles: usize,
    /// Independent replicas run by [`super::Esmc::run_replicas`]; their scatter gives the error
    /// bars.
    pub replicas: usize,
    /// Time scheme.
    pub scheme: Scheme,
    /// Exact scheme: length of a majorant epoch, in mean free times. Longer epochs rebuild
    /// the frozen bounds less often but loosen them: each bounds a longer flight, and a
    /// particle that a collision slowed keeps its frozen bound to the epoch's end. Between
    /// 0.8 and 1.25 the bench states run equally fast (`docs/performance.md`).
    pub epoch: f64,
    /// Majorant policy of the exact scheme.
    pub majorant: Majorant,
    /// Temperature treatment.
    pub temperature_control: TemperatureControl,
    /// Initial (and, when rescaling, reference) temperature; `None` picks, under shear, the
    /// temperature at which a rough Navier–Stokes estimate is steady at the given shear
    /// rate, and 1 otherwise.
    pub initial_temperature: Option<f64>,
    /// Seed of the random streams; replica r uses stream r.
    pub seed: u64,
    /// Which measurements are accumulated.
    pub observables: Observables,
}

impl Default for EsmcConfig {
    fn default() -> Self {
        Self {
            particles: 20_000,
            replicas: 4,
            scheme: Scheme::Exact,
            epoch: 1.0,
            majorant: Majorant::ParticleBounds,
            temperature_control: TemperatureControl::Auto,
            initial_temperature: None,
            seed: 2006,
            observables: Observables::ALL,
        }
    }
}

impl EsmcConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.particles < 2 {
            return Err(Error::OutOfRange {
                name: "particles",
                value: self.particles as f64,
                expected: "at least 2 particles",
            });
        }
        if self.particles > u32::MAX as usize {
            return Err(Error::OutOfRange {
                name: "particles",
                value: self.particles as f64,
                expected: "at most 2^32 - 1 particles per replica",
            });
        }
        if self.replicas == 0 {
            return Err(Error::OutOfRange {
                name: "replicas",
                value: 0.0,
                expected: "at least 1 replica",
            });
        }
        if let Scheme::Stepped { dt } = self.scheme {
            check(
                "dt",
                dt,
                dt > 0.0 && dt <= 1.0,
                "0 < dt <= 1 mean free time",
            )?;
        }
        check(
            "epoch",
            self.epoch,
            self.epoch > 0.0,
            "an epoch > 0 mean free times",
        )?;
        if let Some(t) = self.initial_temperature {
            check(
                "initial_temperature",
                t,
                t > 0.0,
                "a finite temperature > 0",
            )?;
        }
        Ok(())
    }
}
