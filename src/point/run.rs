//! Running one state point by one method: the mixture and rule built from the data, the
//! solver run (or the theory solved), the diagnostics measured and judged.

use super::report::{Diagnostics, PointReport, PressureRows, Warning, WarningCode, warnings};
use super::{MethodSettings, PointRequest, memory};
use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, Tensor};
use crate::edmd::{Edmd, EdmdConfig};
use crate::error::{Error, Result};
use crate::esmc::{Esmc, EsmcConfig};
use crate::mixture::DiscreteMixture;
use crate::observe::{PressureTensor, Rheology};
use crate::run::{ProgressCallback, RunPlan, RunReport, StopFlag};
use crate::shear::{HomogeneousCooling, ShearState, UniformShear};
use crate::solver::Solver as _;
use crate::theory::{self, Closure};

/// What steers a run without being part of its result: the stop flag, a progress callback
/// and, with the `checkpoint` feature, a checkpoint file.
#[derive(Clone, Default)]
pub struct PointControl {
    /// Ends a simulation at the next window's end, keeping what was measured.
    pub stop: StopFlag,
    /// Called at every window's end.
    pub progress: Option<ProgressCallback>,
    /// Saves the run's state at every window's end and continues from it when the file
    /// exists (`checkpoint` feature, module `point::checkpoint`).
    pub checkpoint: Option<std::path::PathBuf>,
}

/// Runs one state point: the request's method on its mixture and shear state, with the
/// request's seed. Sizes beyond the machine are refused before anything is allocated
/// ([`memory::check`]).
///
/// ```
/// use granular_rheology::point::{run_point, Method, MixtureSpec, PointControl, PointRequest, PointSpec};
/// use granular_rheology::Preset;
/// let point = PointSpec {
///     dimension: 2,
///     mixture: MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2),
///     shear_rate: 1.0,
///     rough: None,
/// };
/// let request = PointRequest::new(point, Method::NavierStokes, Preset::Standard, 1);
/// let report = run_point(&request, &PointControl::default())?;
/// let theta = report.rheology.reduced_temperature.unwrap().mean;
/// assert!(theta > 0.0 && report.warnings.is_empty());
/// # Ok::<(), granular_rheology::Error>(())
/// ```
pub fn run_point(request: &PointRequest, control: &PointControl) -> Result<PointReport> {
    request.point.check_dimension()?;
    memory::check(request)?;
    let request = request.normalized();
    let mut report = match request.point.dimension {
        2 => solve::<2>(&request, control)?,
        _ => solve::<3>(&request, control)?,
    };
    let mut all = warnings(&request, &report);
    all.append(&mut report.warnings);
    report.warnings = all;
    Ok(report)
}

/// A solver's part of the report, before the request and the warnings are added.
struct Outcome<const D: usize>
where
    Dim<D>: Dimension,
{
    rheology: Rheology,
    pressure: PressureTensor<D>,
    counters: Option<crate::run::RunCounters>,
    stopped: bool,
    diagnostics: Diagnostics,
    notes: Vec<Warning>,
}

impl<const D: usize> Outcome<D>
where
    Dim<D>: Dimension,
{
    fn from_run(report: RunReport<D>, free_cooling: bool) -> Self {
        // ln T falls by ζ Δt across a window; the product is the same for the scaled windows.
        let window_decay = (free_cooling && !report.windows.is_empty()).then(|| {
            report
                .windows
                .iter()
                .map(|w| w.cooling_rate() * w.duration)
                .sum::<f64>()
                / report.windows.len() as f64
        });
        Self {
            rheology: report.rheology,
            pressure: report.reduced_pressure_tensor,
            counters: Some(report.counters),
            stopped: report.stopped,
            diagnostics: Diagnostics {
                window_decay,
                ..Diagnostics::default()
            },
            notes: Vec::new(),
        }
    }
}

fn solve<const D: usize>(request: &PointRequest, control: &PointControl) -> Result<PointReport>
where
    Dim<D>: Dimension,
{
    let mix = request.point.mixture.mixture::<D>()?;
    let out = match (&request.method, &request.point.rough) {
        (MethodSettings::Grad | MethodSettings::NavierStokes | MethodSettings::EnskogGrad, _) => {
            theory_point(request, &mix)?
        }
        (_, None) => simulate(request, control, &mix, SmoothInelastic)?,
        (_, Some(rough)) => simulate(request, control, &mix, rough.rule(&mix)?)?,
    };
    let rough = request.point.rough.is_some();
    Ok(PointReport {
        request: request.clone(),
        rheology: out.rheology,
        pressure_tensor: PressureRows {
            kinetic: out.pressure.kinetic.to_rows(),
            collisional: out.pressure.collisional.to_rows(),
            total: rough.then(|| out.pressure.total().to_rows()),
        },
        counters: out.counters,
        stopped: out.stopped,
        diagnostics: out.diagnostics,
        warnings: out.notes,
    })
}

/// The collision rules a point runs, smooth or rough (checkpoints need them serialisable).
#[cfg(feature = "checkpoint")]
pub(crate) trait PointRule:
    EnskogCollision + Clone + Send + Sync + serde::Serialize + serde::de::DeserializeOwned
{
}
#[cfg(feature = "checkpoint")]
impl<K> PointRule for K where
    K: EnskogCollision + Clone + Send + Sync + serde::Serialize + serde::de::DeserializeOwned
{
}
/// The collision rules a point runs, smooth or rough.
#[cfg(not(feature = "checkpoint"))]
pub(crate) trait PointRule: EnskogCollision + Clone + Send + Sync {}
#[cfg(not(feature = "checkpoint"))]
impl<K: EnskogCollision + Clone + Send + Sync> PointRule for K {}

/// The shear states a point runs: uniform shear or the cooling state.
#[cfg(feature = "checkpoint")]
pub(crate) trait PointShear<const D: usize>:
    ShearState<D> + Send + Sync + serde::Serialize + serde::de::DeserializeOwned
where
    Dim<D>: Dimension,
{
}
#[cfg(feature = "checkpoint")]
impl<const D: usize, S> PointShear<D> for S
where
    Dim<D>: Dimension,
    S: ShearState<D> + Send + Sync + serde::Serialize + serde::de::DeserializeOwned,
{
}
/// The shear states a point runs: uniform shear or the cooling state.
#[cfg(not(feature = "checkpoint"))]
pub(crate) trait PointShear<const D: usize>: ShearState<D> + Send + Sync
where
    Dim<D>: Dimension,
{
}
#[cfg(not(feature = "checkpoint"))]
impl<const D: usize, S: ShearState<D> + Send + Sync> PointShear<D> for S where Dim<D>: Dimension {}

fn simulate<const D: usize, K: PointRule>(
    request: &PointRequest,
    control: &PointControl,
    mix: &DiscreteMixture<D>,
    rule: K,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    let a = request.point.shear_rate;
    match (&request.method, a == 0.0) {
        (MethodSettings::Md(_), true) => md(request, control, mix, HomogeneousCooling, rule),
        (MethodSettings::Md(_), false) => md(request, control, mix, UniformShear::new(a)?, rule),
        (_, true) => esmc(request, control, mix, HomogeneousCooling, rule),
        (_, false) => esmc(request, control, mix, UniformShear::new(a)?, rule),
    }
}

fn plan(settings: &crate::point::RunSettings, control: &PointControl) -> RunPlan {
    let mut plan = settings.plan(control.stop.clone());
    plan.progress = control.progress.clone();
    plan
}

fn esmc<const D: usize, K: PointRule, S: PointShear<D>>(
    request: &PointRequest,
    control: &PointControl,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    let MethodSettings::Esmc(s) = &request.method else {
        unreachable!("esmc() runs ESMC requests only")
    };
    let config = EsmcConfig {
        seed: request.seed,
        ..s.config
    };
    let plan = plan(&s.run, control);
    let report = match &control.checkpoint {
        None => Esmc::run_replicas(mix, shear, rule, config, &plan)?,
        Some(path) => checkpointed_esmc(request, path, mix, shear, rule, config, &plan)?,
    };
    Ok(Outcome::from_run(report, false))
}

fn md<const D: usize, K: PointRule, S: PointShear<D>>(
    request: &PointRequest,
    control: &PointControl,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    let MethodSettings::Md(s) = &request.method else {
        unreachable!("md() runs MD requests only")
    };
    let mut config = EdmdConfig {
        seed: request.seed,
        ..s.config.clone()
    };
    let mut notes = Vec::new();
    if S::SHEARED && s.steady_start {
        // Start near the steady temperature, so that weak dissipation does not spend the
        // warm-up heating from T = 1.
        let (t, note) =
            crate::start::start_temperature(mix, request.point.shear_rate, config.temperature)?;
        if let Some(note) = note {
            notes.push(Warning::new(
                WarningCode::StartTemperature,
                format!("MD {note}"),
            ));
        }
        config.temperature = t;
    }
    let guard = config.collapse_guard.is_some();
    let start_temperature = config.temperature;
    let plan = plan(&s.run, control);
    let inspect = |md: &Edmd<D, K, S>| (md.homogeneity(), md.event_counts());
    let (report, boxes) = match &control.checkpoint {
        None if config.replicas > 1 => {
            Edmd::run_replicas_inspected(mix, shear, rule, config, &plan, inspect)?
        }
        None => {
            let mut md = Edmd::with_rule(mix, shear, rule, config)?;
            let report = md.run(&plan, &mut ())?;
            (report, vec![inspect(&md)])
        }
        Some(_) if config.replicas > 1 => {
            return Err(Error::NotModelled {
                solver: "a checkpointed MD point",
                what: "several boxes (replicas > 1)",
                fix: "checkpoint one box per point, or run the boxes as a sweep over seeds",
            });
        }
        Some(path) => {
            let (md, report) = checkpointed_md(request, path, mix, shear, rule, config, &plan)?;
            (report, vec![inspect(&md)])
        }
    };
    // The least homogeneous box speaks for the point; the guard's counts add up.
    let worst = |f: fn(&crate::edmd::Homogeneity) -> f64| {
        boxes
            .iter()
            .map(|(h, _)| f(h))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut counts = crate::edmd::EventCounts::default();
    for (_, c) in &boxes {
        counts.collisions += c.collisions;
        counts.guarded += c.guarded;
        counts.guarded_at_tenth += c.guarded_at_tenth;
    }
    let mut out = Outcome::from_run(report, !S::SHEARED);
    out.diagnostics.start_temperature = Some(start_temperature);
    out.diagnostics.clustering_index = Some(worst(|h| h.clustering_index));
    out.diagnostics.flow_index = Some(worst(|h| h.flow_index));
    out.diagnostics.density_deviation = Some(worst(|h| h.density_deviation));
    if guard {
        out.diagnostics.guarded_fraction = Some(counts.guarded_fraction());
        out.diagnostics.guarded_fraction_at_tenth =
            Some(counts.guarded_at_tenth as f64 / counts.collisions.max(1) as f64);
    }
    out.notes = notes;
    Ok(out)
}

#[cfg(feature = "checkpoint")]
use super::checkpoint::{checkpointed_esmc, checkpointed_md};

#[cfg(not(feature = "checkpoint"))]
fn checkpointed_esmc<const D: usize, K, S>(
    _: &PointRequest,
    _: &std::path::Path,
    _: &DiscreteMixture<D>,
    _: S,
    _: K,
    _: EsmcConfig,
    _: &RunPlan,
) -> Result<RunReport<D>>
where
    Dim<D>: Dimension,
{
    Err(no_checkpoints())
}

#[cfg(not(feature = "checkpoint"))]
fn checkpointed_md<const D: usize, K: PointRule, S: PointShear<D>>(
    _: &PointRequest,
    _: &std::path::Path,
    _: &DiscreteMixture<D>,
    _: S,
    _: K,
    _: EdmdConfig,
    _: &RunPlan,
) -> Result<(Edmd<D, K, S>, RunReport<D>)>
where
    Dim<D>: Dimension,
{
    Err(no_checkpoints())
}

#[cfg(not(feature = "checkpoint"))]
fn no_checkpoints() -> Error {
    Error::NotModelled {
        solver: "this build",
        what: "checkpoints",
        fix: "enable the crate's `checkpoint` feature",
    }
}

/// Kinetic theory: Grad's dilute solution, the Enskog–Grad solution or the Navier–Stokes
/// Enskog solution under shear; the cooling-state theory (Boltzmann or Enskog contact values,
/// rough particles' Maxwellian one) at zero shear, in the request's closure.
fn theory_point<const D: usize>(
    request: &PointRequest,
    mix: &DiscreteMixture<D>,
) -> Result<Outcome<D>>
where
    Dim<D>: Dimension,
{
    let grad = matches!(request.method, MethodSettings::Grad);
    let mix = if grad || request.point.mixture.boltzmann {
        mix.to_dilute()
    } else {
        mix.clone()
    };
    let sheared = request.point.shear_rate != 0.0;
    let sonine = request.closure == Some(Closure::Sonine);
    let isotropic = |rheology: Rheology| {
        let kinetic = Tensor::<D>::identity();
        let z = rheology.compressibility.mean;
        let collisional = kinetic.scaled(z - 1.0);
        (
            rheology,
            PressureTensor {
                kinetic,
                collisional,
            },
        )
    };
    let grad_sonine = Error::NotModelled {
        solver: "the Grad theories",
        what: "a first-Sonine closure under shear (--closure sonine)",
        fix: "use --closure maxwellian: Grad's trial functions are built on the Maxwellian; or \
              --method navier-stokes, which takes the Sonine cooling-state temperatures",
    };
    let (rheology, pressure) = match (&request.point.rough, sheared) {
        (Some(_), true) => {
            return Err(Error::NotModelled {
                solver: "the theory route",
                what: "rough particles under shear",
                fix: "use the cooling state (shear rate 0) for the rough theory, or ESMC or MD \
                      for rough particles under shear",
            });
        }
        (Some(_), false) if sonine => {
            return Err(Error::NotModelled {
                solver: "the rough cooling-state theory",
                what: "a first-Sonine closure (--closure sonine)",
                fix: "use --closure maxwellian",
            });
        }
        (Some(rough), false) => {
            isotropic(theory::rough_cooling_state::<D>(&mix, &rough.rule(&mix)?)?.rheology())
        }
        (None, false) => {
            let state = theory::cooling_state::<D>(&mix)?;
            isotropic(match request.closure {
                None => state.sonine_rheology().unwrap_or_else(|| state.rheology()),
                Some(Closure::Maxwellian) => state.rheology(),
                Some(Closure::Sonine) => {
                    state
                        .sonine_rheology()
                        .ok_or_else(|| Error::NoConvergence {
                            what: "first-Sonine cooling state (--closure sonine)",
                            detail: "its linearised equations have no root here, or give a \
                                 cumulant |a_i| >= 1; use --closure maxwellian"
                                .to_string(),
                        })?
                }
            })
        }
        (None, true) if grad => {
            if sonine {
                return Err(grad_sonine);
            }
            let solution = theory::dilute_grad::<D>(&mix)?;
            let kinetic = solution.pressure();
            (
                solution.rheology(),
                PressureTensor {
                    kinetic,
                    collisional: Tensor::ZERO,
                },
            )
        }
        (None, true) if matches!(request.method, MethodSettings::EnskogGrad) => {
            if sonine {
                return Err(grad_sonine);
            }
            let solution = theory::enskog_grad_usf::<D>(&mix)?;
            (solution.rheology(), solution.reduced_pressure_tensor())
        }
        (None, true) => {
            let solution = theory::navier_stokes_usf_closure::<D>(
                &mix,
                theory::ChapmanEnskogReference::HomogeneousCooling,
                request.closure.unwrap_or(Closure::Maxwellian),
            )?;
            (solution.rheology(), solution.reduced_pressure_tensor())
        }
    };
    Ok(Outcome {
        rheology,
        pressure,
        counters: None,
        stopped: false,
        diagnostics: Diagnostics::default(),
        notes: Vec::new(),
    })
}
