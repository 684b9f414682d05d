//! What one state point returns: the inputs after defaults, the rheology, the pressure
//! tensor, the work counters, the diagnostics of the run and the warnings drawn from them.
//!
//! The thresholds of the warnings live here, with the measurements behind them, so that
//! every driver (the command line, sweeps, a user's script) judges a run alike.

use super::{Method, MethodSettings, PointRequest};
use crate::observe::{Estimate, Rheology};
use crate::run::RunCounters;

/// The pressure tensor in units of nT, as rows (d × d), whatever the dimension.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PressureRows {
    /// The kinetic part P^k/(nT), Eq. (7).
    pub kinetic: Vec<Vec<f64>>,
    /// The collisional part P^c/(nT), Eq. (8); for rough particles it holds the
    /// antisymmetric stress.
    pub collisional: Vec<Vec<f64>>,
    /// P^k + P^c, given for rough particles, whose total is not symmetric.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub total: Option<Vec<Vec<f64>>>,
}

/// Measured properties of a run that say how far its numbers can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Diagnostics {
    /// The temperature MD started at (the steady estimate under shear).
    pub start_temperature: Option<f64>,
    /// MD in free cooling: the mean fall of ln T across a window.
    pub window_decay: Option<f64>,
    /// MD: the clustering index of the box (about 1 when homogeneous).
    pub clustering_index: Option<f64>,
    /// MD: the flow index of the box (about 1 at rest, 1.5–2 in steady shear).
    pub flow_index: Option<f64>,
    /// MD: the relative standard deviation of the density profile across y.
    pub density_deviation: Option<f64>,
    /// MD with the collapse guard: the share of collisions it made elastic.
    pub guarded_fraction: Option<f64>,
    /// MD with the collapse guard: the share of collisions that a guard of a tenth of the
    /// contact duration would still have made elastic.
    pub guarded_fraction_at_tenth: Option<f64>,
}

/// What a warning is about, as a stable code for scripts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum WarningCode {
    /// A single run's error bars rest on fewer than [`FEW_SAMPLES`] effective samples.
    FewSamples,
    /// The MD box holds clusters or a collective flow.
    Inhomogeneous,
    /// The fall of T across a free-cooling window biases ζ*.
    CoolingBias,
    /// The collapse guard made more than [`GUARD_INTRUSIVE`] of the collisions elastic; a
    /// shorter contact duration may make fewer so, unless the state is beyond the guard.
    GuardIntrusive,
    /// The collapse guard made more than [`GUARD_INTRUSIVE`] of the collisions elastic, and
    /// more than that share came within a tenth of the contact duration: the state
    /// collapses, and no contact duration brings the share down.
    BeyondGuard,
    /// The run was stopped early; the numbers are of the windows finished.
    Stopped,
    /// The theory has no estimate of the steady temperature; MD started at the fallback.
    StartTemperature,
    /// An input was given that the method does not use, and was ignored.
    IgnoredInput,
}

/// A warning: a code and a message that says what to do.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Warning {
    /// The stable code.
    pub code: WarningCode,
    /// What was seen and what to do about it.
    pub message: String,
}

impl Warning {
    /// A warning with `code` and `message`.
    pub fn new(code: WarningCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
        }
    }
}

/// One state point's answer.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PointReport {
    /// The inputs, after every default.
    pub request: PointRequest,
    /// The rheology with error bars (zero for theory).
    pub rheology: Rheology,
    /// The pressure tensor in units of nT.
    pub pressure_tensor: PressureRows,
    /// Work counters of a simulation; `None` for theory.
    pub counters: Option<RunCounters>,
    /// True when the stop flag ended the run; the numbers are those of the finished windows.
    pub stopped: bool,
    /// The diagnostics of the run.
    pub diagnostics: Diagnostics,
    /// Warnings drawn from the diagnostics, in a stable order.
    pub warnings: Vec<Warning>,
}

impl PointReport {
    /// The method that produced the report.
    pub fn method(&self) -> Method {
        self.request.method.method()
    }
}

/// Below this effective number of samples n = N/(2τ_int), a single run's error bar is itself
/// uncertain by a quarter or more (about 1/√(2n)), and in runs short against the slowest
/// relaxation it is mostly too small (`docs/validation.md`, "Calibration of the error
/// bars").
pub const FEW_SAMPLES: usize = 8;

/// Above this share of collisions made elastic the collapse guard is intrusive: in the 3D
/// heavy-species state of `docs/validation.md` ("The collapse guard"), 0.2–0.5 % left T1/T2
/// unchanged, 1 % lowered it by about 1.5 % and 2.5 % by 4 %.
pub const GUARD_INTRUSIVE: f64 = 0.01;

/// Above this clustering or flow index an MD box is inhomogeneous: both are about 1 in a
/// homogeneous fluid at rest; steady shear's velocity correlations give flow indices of
/// 1.5–2 in the paper's states, the vortices of a cooling box 2.5 to 8 (`docs/validation.md`).
pub const INHOMOGENEOUS: f64 = 3.0;

/// Above this bias of ζ* from the fall of T across a free-cooling window, it is reported.
pub const COOLING_BIAS: f64 = 0.003;

/// The warnings of a run, in the order: stopped, start temperature, few samples,
/// inhomogeneity, cooling bias, collapse guard.
pub(crate) fn warnings(request: &PointRequest, report: &PointReport) -> Vec<Warning> {
    let mut out = Vec::new();
    let d = &report.diagnostics;
    if report.stopped {
        out.push(Warning::new(
            WarningCode::Stopped,
            "stopped early: the numbers are those of the measurement windows finished",
        ));
    }
    let single_run = match &request.method {
        MethodSettings::Md(_) => true,
        MethodSettings::Esmc(s) => s.config.replicas == 1,
        _ => false,
    };
    if single_run && let Some(w) = few_samples(&report.rheology, &request.method) {
        out.push(w);
    }
    if let (Some(c), Some(f)) = (d.clustering_index, d.flow_index)
        && (c > INHOMOGENEOUS || f > INHOMOGENEOUS)
    {
        out.push(Warning::new(
            WarningCode::Inhomogeneous,
            format!(
                "the box is not homogeneous (clustering index {c:.2}, flow index {f:.2}; \
                 above {INHOMOGENEOUS} it holds clusters or a collective flow): its averages \
                 are not those of the homogeneous state; use fewer particles (a smaller box)"
            ),
        ));
    }
    if let Some(decay) = d.window_decay {
        // In the scaled cooling state ln T falls linearly in collisions, and the window
        // averages then bias ζ* by ⟨T^(3/2)⟩/⟨T⟩^(3/2) = cosh(K/4) for a fall K of ln T.
        let bias = (0.25 * decay).cosh() - 1.0;
        if bias > COOLING_BIAS {
            out.push(Warning::new(
                WarningCode::CoolingBias,
                format!(
                    "T falls by {:.0} % across each window, which biases zeta* by about \
                     +{:.1} % (docs/model.md, \"Error bars\"); more windows shorten them",
                    100.0 * (1.0 - (-decay).exp()),
                    100.0 * bias
                ),
            ));
        }
    }
    if let Some(w) = guard_warning(d) {
        out.push(w);
    }
    out
}

/// The collapse guard's verdict: intrusive (a shorter t_c helps) or beyond the guard (it
/// does not, because the elastic collisions come in ever faster sequences).
fn guard_warning(d: &Diagnostics) -> Option<Warning> {
    let share = d.guarded_fraction?;
    if share <= GUARD_INTRUSIVE {
        return None;
    }
    let tenth = d.guarded_fraction_at_tenth.unwrap_or(0.0);
    Some(if tenth > GUARD_INTRUSIVE {
        Warning::new(
            WarningCode::BeyondGuard,
            format!(
                "the state is beyond the collapse guard (inelastic collapse): {:.1} % of the \
                 collisions were made elastic, and {:.1} % came within a tenth of t_c of the \
                 last one, so no t_c brings the share below {:.0} %; its numbers are those of \
                 a partly elastic system. Raise alpha, or dilute the state \
                 (docs/validation.md, \"The collapse guard\")",
                100.0 * share,
                100.0 * tenth,
                100.0 * GUARD_INTRUSIVE
            ),
        )
    } else {
        Warning::new(
            WarningCode::GuardIntrusive,
            format!(
                "the collapse guard made {:.1} % of the collisions elastic, above the {:.0} % \
                 where it starts to bias the result (T1/T2 first). Rerun with a tenth of t_c: \
                 if the share stays above {:.0} %, the state is beyond the guard (inelastic \
                 collapse; in the paper's 2D state for alpha <= 0.3, docs/validation.md, \
                 \"The collapse guard\"), and no t_c helps",
                100.0 * share,
                100.0 * GUARD_INTRUSIVE,
                100.0 * GUARD_INTRUSIVE
            ),
        )
    })
}

/// A warning for a single run whose errors of μ, θ, Π or T1/T2 rest on few samples.
fn few_samples(r: &Rheology, method: &MethodSettings) -> Option<Warning> {
    let named: [(&str, Option<Estimate>); 4] = [
        ("mu", r.reduced_viscosity),
        ("theta", r.reduced_temperature),
        ("Pi", r.reduced_pressure),
        ("T1/T2", Some(r.temperature_ratio)),
    ];
    let few: Vec<String> = named
        .iter()
        .filter_map(|(name, e)| {
            e.filter(|e| e.samples > 0 && e.samples < FEW_SAMPLES)
                .map(|e| format!("{name} ({})", e.samples))
        })
        .collect();
    if few.is_empty() {
        return None;
    }
    let remedy = if matches!(method, MethodSettings::Md(_)) {
        "lengthen the run, or run replicas (independent seeds)"
    } else {
        "lengthen the run or use 4 replicas"
    };
    Some(Warning::new(
        WarningCode::FewSamples,
        format!(
            "the errors of {} rest on fewer than {FEW_SAMPLES} effective samples: they are \
             uncertain by a quarter or more, and too small where the run is short against the \
             slowest relaxation; {remedy}",
            few.join(", ")
        ),
    ))
}
