//! The fingerprint of a sweep: every setting of the description as text, hashed, so that
//! records of one description neither resume into nor merge with another. The same hash
//! gives each task its seed.

use std::collections::HashSet;

use super::{MethodSettings, MethodSpec, RunSettings, Sweep, SweepRecord, SweepTask};
use crate::edmd::{EdmdConfig, QueueKind};
use crate::esmc::{EsmcConfig, Majorant, Observables, Scheme, TemperatureControl};
use crate::run::{RunLength, RunPlan};

impl MethodSpec {
    /// Every setting as text, for the fingerprint. Written out field by field (destructured,
    /// so a new config field fails to compile here until it is included).
    fn canonical(&self) -> String {
        fn length(l: &RunLength) -> String {
            match l {
                RunLength::CollisionsPerParticle(c) => format!("collisions:{c:?}"),
                RunLength::Time(t) => format!("time:{t:?}"),
            }
        }
        fn run(r: &RunSettings) -> String {
            // The tolerance is written by each method where its fingerprint always had it.
            let RunSettings {
                warm_up,
                measure,
                windows,
                require_steady,
                steady_tolerance: _,
            } = r;
            format!(
                "warm_up={} measure={} windows={windows} require_steady={require_steady}",
                length(warm_up),
                length(measure)
            )
        }
        let settings = match &self.settings {
            MethodSettings::Esmc(s) => {
                let EsmcConfig {
                    particles,
                    replicas,
                    scheme,
                    epoch,
                    majorant,
                    temperature_control,
                    initial_temperature,
                    seed: _,
                    observables,
                } = s.config;
                // The exact scheme's label changes with its random stream, so that files of
                // an earlier stream neither merge nor resume with new ones.
                let scheme = match scheme {
                    Scheme::Exact => "exact-kept-excess-entries".to_string(),
                    Scheme::Stepped { dt } => format!("stepped:{dt:?}"),
                };
                let majorant = match majorant {
                    Majorant::ParticleBounds => "particle-level-bounds",
                    Majorant::SpeciesMaximum => "species-maximum",
                };
                let steady_tolerance = s.run.steady_tolerance;
                let control = match temperature_control {
                    TemperatureControl::Auto => "auto",
                    TemperatureControl::Free => "free",
                    TemperatureControl::Rescale => "rescale",
                };
                format!(
                    "esmc particles={particles} replicas={replicas} scheme={scheme} epoch={epoch:?} \
                     majorant={majorant} temperature_control={control} initial_temperature={initial_temperature:?} \
                     steady_tolerance={steady_tolerance:?}{} {}",
                    // Absent when everything is observed, so fingerprints of sweeps made
                    // before the setting existed stay valid.
                    if observables == Observables::ALL {
                        String::new()
                    } else {
                        format!(
                            " exact_kinetic_integrals={} velocity_moments={}",
                            observables.exact_kinetic_integrals, observables.velocity_moments
                        )
                    },
                    run(&s.run)
                )
            }
            MethodSettings::Md(s) => {
                let EdmdConfig {
                    particles,
                    seed: _,
                    queue,
                    collapse_guard,
                    cell_size_factor,
                    profile_bins,
                    temperature,
                    melt_collisions,
                    sliding_cells,
                    replicas,
                } = &s.config;
                let queue = match queue {
                    QueueKind::BinaryHeap => "binary-heap",
                    QueueKind::SingleEvent => "single-event",
                };
                // MD's tolerance was fixed at the default before it became a setting: written
                // only when it differs, so earlier fingerprints stay valid.
                let tolerance = s.run.steady_tolerance;
                let tolerance = if tolerance == RunPlan::steady_state().steady_tolerance {
                    String::new()
                } else {
                    format!(" steady_tolerance={tolerance:?}")
                };
                // Written only when on, so fingerprints of sweeps that started at
                // `temperature` (all of them before the setting existed) stay valid.
                let start = if s.steady_start {
                    " start=steady-estimate"
                } else {
                    ""
                };
                // Written only for several boxes, so one-box fingerprints stay valid.
                let boxes = if *replicas == 1 {
                    String::new()
                } else {
                    format!(" replicas={replicas}")
                };
                format!(
                    "md particles={particles} queue={queue} collapse_guard={collapse_guard:?} \
                     cell_size_factor={cell_size_factor:?} profile_bins={profile_bins} \
                     temperature={temperature:?} melt_collisions={melt_collisions:?} \
                     sliding_cells={sliding_cells}{tolerance}{start}{boxes} {}",
                    run(&s.run)
                )
            }
            MethodSettings::Grad => "grad".to_string(),
            MethodSettings::NavierStokes => "navier-stokes".to_string(),
            MethodSettings::EnskogGrad => "enskog-grad".to_string(),
        };
        format!("{}: {settings}", self.label)
    }
}

impl Sweep {
    /// Whether some task cools freely: MD, or ESMC without the constant-temperature
    /// rescaling, at a point of zero shear rate.
    fn has_free_cooling_task(&self) -> bool {
        let cooling = self.points.iter().any(|p| p.shear_rate == 0.0);
        cooling
            && self.methods.iter().any(|m| match &m.settings {
                MethodSettings::Md(_) => true,
                MethodSettings::Esmc(s) => s.config.temperature_control == TemperatureControl::Free,
                MethodSettings::Grad
                | MethodSettings::NavierStokes
                | MethodSettings::EnskogGrad => false,
            })
    }

    /// The fingerprint: 32 hex digits of a 128-bit FNV-1a hash of the description (seed, every
    /// method with every setting, every point, in order). Stable across platforms and
    /// releases of this crate's format version 1.
    pub fn fingerprint(&self) -> String {
        let mut text = format!("granular-rheology sweep v1\nseed={}\n", self.seed);
        for m in &self.methods {
            text.push_str("method ");
            text.push_str(&m.canonical());
            text.push('\n');
        }
        for p in &self.points {
            text.push_str("point ");
            text.push_str(&p.key());
            text.push('\n');
        }
        // Freely cooling tasks are estimated from windows scaled to one temperature; before,
        // from raw windows, whose reduced cooling rate was biased by large factors. Only a
        // sweep that holds such a task says so, so files of the old estimates neither resume
        // nor merge with it, while sheared and rescaled sweeps keep their fingerprints.
        if self.has_free_cooling_task() {
            text.push_str("free-cooling=scaled-windows\n");
        }
        format!("{:032x}", fnv1a_128(text.as_bytes()))
    }

    /// The tasks without a record among `records` (for example after a [`merge`]).
    ///
    /// [`merge`]: super::merge
    pub fn pending(&self, records: &[SweepRecord]) -> Vec<SweepTask> {
        let fingerprint = self.fingerprint();
        let done: HashSet<&str> = records
            .iter()
            .filter(|r| r.fingerprint == fingerprint)
            .map(|r| r.key.as_str())
            .collect();
        self.tasks()
            .into_iter()
            .filter(|t| !done.contains(t.key.as_str()))
            .collect()
    }
}

/// 128-bit FNV-1a.
pub(super) fn fnv1a_128(bytes: &[u8]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ b as u128).wrapping_mul(PRIME))
}

/// The splitmix64 finaliser: spreads a 64-bit value over all bits.
pub(super) fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}
