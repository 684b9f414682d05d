//! One finished point of a sweep, its JSON line and its CSV row.
//!
//! The JSON goes through serde: the field names are those of the files written since the
//! first version (`t_fractions` was `t_over_t`, read under both), so every sweep file still
//! resumes and merges. Non-finite floats are the strings `"inf"`, `"-inf"` and `"NaN"`.

use serde::{Deserialize, Serialize};

use super::{Method, StatePoint};
use crate::error::{Error, Result};
use crate::observe::{Estimate, Rheology};
use crate::point::Warning;
use crate::run::RunCounters;

/// One finished point: what was run, with which seed, and what came out.
///
/// A point whose run failed (a mixture outside the builder's range, a theory that does not
/// converge, a run that is not steady) is finished too: `rheology` is `None` and `error` holds
/// the message, so a resumed sweep does not retry it. Delete its line to run it again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    /// Fingerprint of the sweep that produced the record ([`super::Sweep::fingerprint`]).
    pub fingerprint: String,
    /// The point's index in the sweep ([`super::Sweep::tasks`]).
    pub index: usize,
    /// The point's key: method label and state point, independent of the index.
    pub key: String,
    /// The method's label in the sweep.
    pub label: String,
    /// The method.
    pub method: Method,
    /// The seed the point ran with (ignored by the theory methods).
    pub seed: u64,
    /// The state point.
    pub point: StatePoint,
    /// The rheology, `None` when the run failed.
    pub rheology: Option<Rheology>,
    /// The error message of a failed run.
    pub error: Option<String>,
    /// Work counters of a simulation (`None` for theory). Wall-clock seconds differ between
    /// runs of the same point; everything else is reproducible.
    pub cost: Option<RunCounters>,
    /// The warnings of the run ([`crate::point::run_point`]); absent when there were none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<Warning>,
    /// The crate version that produced the record.
    pub version: String,
}

impl SweepRecord {
    /// True when both records hold the same point and the same numbers, ignoring wall-clock
    /// times and the crate version.
    pub fn same_result(&self, other: &SweepRecord) -> bool {
        let timeless = |r: &SweepRecord| {
            let mut r = r.clone();
            if let Some(c) = &mut r.cost {
                c.warm_up_seconds = 0.0;
                c.measure_seconds = 0.0;
            }
            r.version.clear();
            r
        };
        same_bits(&timeless(self), &timeless(other))
    }

    /// The record as one line of JSON (without the newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a record always serialises")
    }

    /// Parses a line written by [`SweepRecord::to_json`] (or by any earlier version); `path`
    /// and `line` name it in errors.
    pub fn from_json(text: &str, path: &str, line: usize) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Io {
            path: path.to_string(),
            message: format!("line {line}: not a sweep record ({e})"),
        })
    }

    /// The CSV header matching [`SweepRecord::csv_row`].
    pub fn csv_header() -> Vec<String> {
        let mut cols: Vec<String> = [
            "index",
            "method",
            "label",
            "dim",
            "phi",
            "alpha11",
            "alpha22",
            "alpha12",
            "mass_ratio",
            "size_ratio",
            "x1",
            "shear_rate",
            "boltzmann",
            "seed",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for name in ESTIMATE_COLUMNS {
            cols.push(name.to_string());
            cols.push(format!("{name}_err"));
        }
        for c in [
            "mean_shear_rate",
            "candidates",
            "collisions",
            "majorant_raises",
            "warm_up_seconds",
            "measure_seconds",
            "error",
            "key",
            "fingerprint",
        ] {
            cols.push(c.to_string());
        }
        cols
    }

    /// The record as one CSV row: empty cells for values that do not apply (μ, θ, Π in the
    /// cooling state, a_2 where not sampled, everything after a failure).
    pub fn csv_row(&self) -> Vec<String> {
        let f = |x: f64| format!("{x:?}");
        let p = &self.point;
        let mut cells = vec![
            self.index.to_string(),
            self.method.name().to_string(),
            self.label.clone(),
            p.dimension.to_string(),
            f(p.packing_fraction),
            f(p.restitution[0]),
            f(p.restitution[1]),
            f(p.restitution[2]),
            f(p.mass_ratio),
            f(p.size_ratio),
            f(p.mole_fraction),
            f(p.shear_rate),
            p.boltzmann.to_string(),
            self.seed.to_string(),
        ];
        let estimates = self
            .rheology
            .as_ref()
            .map(estimate_columns)
            .unwrap_or_else(|| vec![None; ESTIMATE_COLUMNS.len()]);
        for e in estimates {
            match e {
                Some(e) => {
                    cells.push(f(e.mean));
                    cells.push(f(e.std_error));
                }
                None => {
                    cells.push(String::new());
                    cells.push(String::new());
                }
            }
        }
        cells.push(
            self.rheology
                .as_ref()
                .map_or(String::new(), |r| f(r.shear_rate)),
        );
        match &self.cost {
            Some(c) => {
                cells.push(c.candidates.to_string());
                cells.push(c.collisions.to_string());
                cells.push(c.majorant_raises.to_string());
                cells.push(f(c.warm_up_seconds));
                cells.push(f(c.measure_seconds));
            }
            None => cells.extend(std::iter::repeat_n(String::new(), 5)),
        }
        cells.push(self.error.clone().unwrap_or_default());
        cells.push(self.key.clone());
        cells.push(self.fingerprint.clone());
        cells
    }
}

/// Compares two records bit for bit in their floats (so NaN equals NaN).
fn same_bits(a: &SweepRecord, b: &SweepRecord) -> bool {
    a.to_json() == b.to_json()
}

/// The CSV's estimate columns, in order (each followed by `_err`).
const ESTIMATE_COLUMNS: [&str; 14] = [
    "mu",
    "theta",
    "pi",
    "t1_t2",
    "t1_over_t",
    "t2_over_t",
    "p_over_nt",
    "zeta_reduced",
    "reduced_shear_rate",
    "normal_stress_1",
    "normal_stress_2",
    "a2_1",
    "a2_2",
    "energy_balance",
];

fn estimate_columns(r: &Rheology) -> Vec<Option<Estimate>> {
    let species = |v: &[Estimate], i: usize| v.get(i).copied();
    let kurtosis = |i: usize| r.kurtosis.get(i).copied().flatten();
    vec![
        r.reduced_viscosity,
        r.reduced_temperature,
        r.reduced_pressure,
        Some(r.temperature_ratio),
        species(&r.temperature_fractions, 0),
        species(&r.temperature_fractions, 1),
        Some(r.compressibility),
        Some(r.reduced_cooling_rate),
        Some(r.reduced_shear_rate),
        Some(r.first_normal_stress_difference),
        r.second_normal_stress_difference,
        kurtosis(0),
        kurtosis(1),
        r.energy_balance,
    ]
}
