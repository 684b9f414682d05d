//! One finished point of a sweep, its JSON line and its CSV row.

use std::fmt::Write as _;

use super::json::{self, Json};
use super::{Method, StatePoint};
use crate::error::{Error, Result};
use crate::observe::{Estimate, Rheology};
use crate::run::RunCounters;

/// One finished point: what was run, with which seed, and what came out.
///
/// A point whose run failed (a mixture outside the builder's range, a theory that does not
/// converge, a run that is not steady) is finished too: `rheology` is `None` and `error` holds
/// the message, so a resumed sweep does not retry it. Delete its line to run it again.
#[derive(Debug, Clone, PartialEq)]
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
    /// The state point.
    pub point: StatePoint,
    /// The seed the point ran with (ignored by the theory methods).
    pub seed: u64,
    /// The rheology, `None` when the run failed.
    pub rheology: Option<Rheology>,
    /// The error message of a failed run.
    pub error: Option<String>,
    /// Work counters of a simulation (`None` for theory). Wall-clock seconds differ between
    /// runs of the same point; everything else is reproducible.
    pub cost: Option<RunCounters>,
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
        let mut s = String::with_capacity(2048);
        s.push_str("{\"fingerprint\": ");
        json::write_str(&mut s, &self.fingerprint);
        let _ = write!(s, ", \"index\": {}, \"key\": ", self.index);
        json::write_str(&mut s, &self.key);
        s.push_str(", \"label\": ");
        json::write_str(&mut s, &self.label);
        s.push_str(", \"method\": ");
        json::write_str(&mut s, self.method.name());
        let _ = write!(s, ", \"seed\": {}, \"point\": ", self.seed);
        write_point(&mut s, &self.point);
        s.push_str(", \"rheology\": ");
        match &self.rheology {
            Some(r) => write_rheology(&mut s, r),
            None => s.push_str("null"),
        }
        s.push_str(", \"error\": ");
        match &self.error {
            Some(e) => json::write_str(&mut s, e),
            None => s.push_str("null"),
        }
        s.push_str(", \"cost\": ");
        match &self.cost {
            Some(c) => {
                let _ = write!(
                    s,
                    "{{\"candidates\": {}, \"collisions\": {}, \"majorant_raises\": {}, \"warm_up_seconds\": ",
                    c.candidates, c.collisions, c.majorant_raises
                );
                json::write_f64(&mut s, c.warm_up_seconds);
                s.push_str(", \"measure_seconds\": ");
                json::write_f64(&mut s, c.measure_seconds);
                s.push('}');
            }
            None => s.push_str("null"),
        }
        s.push_str(", \"version\": ");
        json::write_str(&mut s, &self.version);
        s.push('}');
        s
    }

    /// Parses a line written by [`SweepRecord::to_json`]; `path` and `line` name it in errors.
    pub fn from_json(text: &str, path: &str, line: usize) -> Result<Self> {
        let bad = |message: String| Error::Io {
            path: path.to_string(),
            message: format!("line {line}: {message}"),
        };
        let v = json::parse(text).map_err(&bad)?;
        let missing = |name: &str| bad(format!("missing or malformed field '{name}'"));
        let str_field = |v: &Json, name: &str| {
            v.get(name)
                .and_then(Json::as_str)
                .map(str::to_string)
                .ok_or_else(|| missing(name))
        };
        let u64_field = |v: &Json, name: &str| {
            v.get(name)
                .and_then(Json::as_u64)
                .ok_or_else(|| missing(name))
        };
        let f64_field = |v: &Json, name: &str| {
            v.get(name)
                .and_then(Json::as_f64)
                .ok_or_else(|| missing(name))
        };
        let method_name = str_field(&v, "method")?;
        let method = Method::from_name(&method_name)
            .ok_or_else(|| bad(format!("unknown method '{method_name}'")))?;
        let p = v.get("point").ok_or_else(|| missing("point"))?;
        let point = StatePoint {
            dimension: u64_field(p, "dim")? as usize,
            packing_fraction: f64_field(p, "phi")?,
            restitution: [
                f64_field(p, "alpha11")?,
                f64_field(p, "alpha22")?,
                f64_field(p, "alpha12")?,
            ],
            mass_ratio: f64_field(p, "mass_ratio")?,
            size_ratio: f64_field(p, "size_ratio")?,
            mole_fraction: f64_field(p, "x1")?,
            shear_rate: f64_field(p, "shear_rate")?,
            boltzmann: p
                .get("boltzmann")
                .and_then(Json::as_bool)
                .ok_or_else(|| missing("boltzmann"))?,
        };
        let rheology = match v.get("rheology") {
            None => return Err(missing("rheology")),
            Some(r) if r.is_null() => None,
            Some(r) => Some(read_rheology(r).ok_or_else(|| missing("rheology"))?),
        };
        let error = match v.get("error") {
            None => return Err(missing("error")),
            Some(e) if e.is_null() => None,
            Some(e) => Some(e.as_str().ok_or_else(|| missing("error"))?.to_string()),
        };
        let cost = match v.get("cost") {
            None => return Err(missing("cost")),
            Some(c) if c.is_null() => None,
            Some(c) => Some(RunCounters {
                candidates: u64_field(c, "candidates")?,
                collisions: u64_field(c, "collisions")?,
                majorant_raises: u64_field(c, "majorant_raises")?,
                warm_up_seconds: f64_field(c, "warm_up_seconds")?,
                measure_seconds: f64_field(c, "measure_seconds")?,
            }),
        };
        Ok(Self {
            fingerprint: str_field(&v, "fingerprint")?,
            index: u64_field(&v, "index")? as usize,
            key: str_field(&v, "key")?,
            label: str_field(&v, "label")?,
            method,
            point,
            seed: u64_field(&v, "seed")?,
            rheology,
            error,
            cost,
            version: str_field(&v, "version")?,
        })
    }

    /// The CSV header matching [`SweepRecord::csv_row`] (without the newline).
    pub fn csv_header() -> String {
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
        cols.join(",")
    }

    /// The record as one CSV row (without the newline): empty cells for values that do not
    /// apply (μ, θ, Π in the cooling state, a_2 where not sampled, everything after a failure).
    pub fn csv_row(&self) -> String {
        let f = |x: f64| format!("{x:?}");
        let p = &self.point;
        let mut cells = vec![
            self.index.to_string(),
            self.method.name().to_string(),
            csv_text(&self.label),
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
        cells.push(self.error.as_deref().map_or(String::new(), csv_text));
        cells.push(csv_text(&self.key));
        cells.push(self.fingerprint.clone());
        cells.join(",")
    }
}

/// Compares two records bit for bit in their floats (so NaN equals NaN).
fn same_bits(a: &SweepRecord, b: &SweepRecord) -> bool {
    a.to_json() == b.to_json()
}

/// Quotes a CSV cell when it holds a separator, a quote or a line break.
fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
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

fn write_point(s: &mut String, p: &StatePoint) {
    let _ = write!(s, "{{\"dim\": {}", p.dimension);
    for (name, value) in [
        ("phi", p.packing_fraction),
        ("alpha11", p.restitution[0]),
        ("alpha22", p.restitution[1]),
        ("alpha12", p.restitution[2]),
        ("mass_ratio", p.mass_ratio),
        ("size_ratio", p.size_ratio),
        ("x1", p.mole_fraction),
        ("shear_rate", p.shear_rate),
    ] {
        let _ = write!(s, ", \"{name}\": ");
        json::write_f64(s, value);
    }
    let _ = write!(s, ", \"boltzmann\": {}}}", p.boltzmann);
}

fn write_estimate(s: &mut String, e: &Estimate) {
    s.push_str("{\"mean\": ");
    json::write_f64(s, e.mean);
    s.push_str(", \"stderr\": ");
    json::write_f64(s, e.std_error);
    let _ = write!(s, ", \"samples\": {}}}", e.samples);
}

fn write_optional(s: &mut String, e: &Option<Estimate>) {
    match e {
        Some(e) => write_estimate(s, e),
        None => s.push_str("null"),
    }
}

fn write_rheology(s: &mut String, r: &Rheology) {
    // Destructured so that a new field of `Rheology` fails to compile here until it is written.
    let Rheology {
        shear_rate,
        reduced_viscosity,
        reduced_temperature,
        reduced_pressure,
        reduced_shear_rate,
        temperature_ratio,
        temperature_fractions,
        compressibility,
        reduced_cooling_rate,
        first_normal_stress_difference,
        second_normal_stress_difference,
        kurtosis,
        energy_balance,
        rotational_temperature_ratios,
        mean_spins,
    } = r;
    s.push_str("{\"shear_rate\": ");
    json::write_f64(s, *shear_rate);
    for (name, e) in [
        ("mu", reduced_viscosity),
        ("theta", reduced_temperature),
        ("pi", reduced_pressure),
    ] {
        let _ = write!(s, ", \"{name}\": ");
        write_optional(s, e);
    }
    for (name, e) in [
        ("reduced_shear_rate", reduced_shear_rate),
        ("t1_t2", temperature_ratio),
    ] {
        let _ = write!(s, ", \"{name}\": ");
        write_estimate(s, e);
    }
    s.push_str(", \"t_over_t\": [");
    for (i, e) in temperature_fractions.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        write_estimate(s, e);
    }
    s.push(']');
    for (name, e) in [
        ("p_over_nt", compressibility),
        ("zeta_reduced", reduced_cooling_rate),
        ("normal_stress_1", first_normal_stress_difference),
    ] {
        let _ = write!(s, ", \"{name}\": ");
        write_estimate(s, e);
    }
    s.push_str(", \"normal_stress_2\": ");
    write_optional(s, second_normal_stress_difference);
    s.push_str(", \"a2\": [");
    for (i, e) in kurtosis.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        write_optional(s, e);
    }
    s.push_str("], \"energy_balance\": ");
    write_optional(s, energy_balance);
    // Written only for rough particles, so records of smooth ones stay as they were.
    for (name, list) in [
        ("trot_over_ttr", rotational_temperature_ratios),
        ("mean_spin", mean_spins),
    ] {
        if list.is_empty() {
            continue;
        }
        let _ = write!(s, ", \"{name}\": [");
        for (i, e) in list.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            write_estimate(s, e);
        }
        s.push(']');
    }
    s.push('}');
}

fn read_estimate(v: &Json) -> Option<Estimate> {
    Some(Estimate {
        mean: v.get("mean")?.as_f64()?,
        std_error: v.get("stderr")?.as_f64()?,
        samples: v.get("samples")?.as_u64()? as usize,
    })
}

fn read_optional(v: &Json, name: &str) -> Option<Option<Estimate>> {
    let e = v.get(name)?;
    if e.is_null() {
        Some(None)
    } else {
        read_estimate(e).map(Some)
    }
}

fn read_rheology(v: &Json) -> Option<Rheology> {
    Some(Rheology {
        shear_rate: v.get("shear_rate")?.as_f64()?,
        reduced_viscosity: read_optional(v, "mu")?,
        reduced_temperature: read_optional(v, "theta")?,
        reduced_pressure: read_optional(v, "pi")?,
        reduced_shear_rate: read_estimate(v.get("reduced_shear_rate")?)?,
        temperature_ratio: read_estimate(v.get("t1_t2")?)?,
        temperature_fractions: v
            .get("t_over_t")?
            .as_array()?
            .iter()
            .map(read_estimate)
            .collect::<Option<_>>()?,
        compressibility: read_estimate(v.get("p_over_nt")?)?,
        reduced_cooling_rate: read_estimate(v.get("zeta_reduced")?)?,
        first_normal_stress_difference: read_estimate(v.get("normal_stress_1")?)?,
        second_normal_stress_difference: read_optional(v, "normal_stress_2")?,
        kurtosis: v
            .get("a2")?
            .as_array()?
            .iter()
            .map(|e| {
                if e.is_null() {
                    Some(None)
                } else {
                    read_estimate(e).map(Some)
                }
            })
            .collect::<Option<_>>()?,
        energy_balance: read_optional(v, "energy_balance")?,
        rotational_temperature_ratios: read_list(v, "trot_over_ttr")?,
        mean_spins: read_list(v, "mean_spin")?,
    })
}

/// A list of estimates that records of smooth particles leave out: empty when absent.
fn read_list(v: &Json, name: &str) -> Option<Vec<Estimate>> {
    match v.get(name) {
        None => Some(Vec::new()),
        Some(list) => list.as_array()?.iter().map(read_estimate).collect(),
    }
}
