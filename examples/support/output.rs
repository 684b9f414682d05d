//! The output of the rheology driver: a table for people, one JSON object for scripts.
//!
//! The JSON holds `inputs` (the request after every default), the estimates under the names
//! of `Rheology`'s serde form (`mu`, `theta`, `pi` under shear, `t_fractions`, `t1_t2` for two
//! species, `p_over_nt`, `zeta_reduced`, `a2`, ...), `mole_fractions`, `pressure_tensor`,
//! the cost, `diagnostics`, `warnings` ({code, message}) and `stopped`. Non-finite numbers are
//! the strings "inf", "-inf" and "NaN".

use granular_rheology::point::{MethodSettings, PointReport};
use serde_json::{Value, json};

pub fn json(r: &PointReport) -> String {
    let mut out = serde_json::Map::new();
    out.insert("method".into(), json!(r.method()));
    out.insert("dim".into(), json!(r.request.point.dimension));
    out.insert("inputs".into(), json!(r.request));
    let species = &r.request.point.mixture.species;
    let fractions: Vec<f64> = species.iter().map(|s| s.fraction).collect();
    out.insert("mole_fractions".into(), json!(fractions));
    if let Value::Object(rheology) = json!(r.rheology) {
        for (k, v) in rheology {
            let pointless = (k == "t1_t2" && species.len() != 2) || v.is_null();
            if !pointless {
                out.insert(k, v);
            }
        }
    }
    out.insert("pressure_tensor".into(), json!(r.pressure_tensor));
    if let Some(c) = &r.counters {
        out.insert("collisions".into(), json!(c.collisions));
        out.insert(
            "wall_seconds".into(),
            json!(c.warm_up_seconds + c.measure_seconds),
        );
        out.insert(
            "collisions_per_second".into(),
            json!(c.collisions_per_second()),
        );
        out.insert("acceptance_ratio".into(), json!(c.acceptance_ratio()));
        let per = c.candidates as f64 / c.collisions.max(1) as f64;
        out.insert("events_per_collision".into(), json!(per));
        out.insert("majorant_raises".into(), json!(c.majorant_raises));
    }
    if let Some(f) = r.diagnostics.guarded_fraction {
        out.insert("guarded_fraction".into(), json!(f));
    }
    out.insert("diagnostics".into(), json!(r.diagnostics));
    out.insert("warnings".into(), json!(r.warnings));
    out.insert("stopped".into(), json!(r.stopped));
    Value::Object(out).to_string()
}

pub fn table(r: &PointReport) -> String {
    let p = &r.request.point;
    let m = &p.mixture;
    let species: Vec<String> = m
        .species
        .iter()
        .map(|s| format!("{}:{}:{}", s.mass, s.diameter, s.fraction))
        .collect();
    let mut lines = vec![format!(
        "{} d = {}, phi = {}, alpha = {}, species (m:sigma:x) {}, a = {}",
        r.method().name(),
        p.dimension,
        m.packing_fraction,
        m.alpha,
        species.join(" "),
        p.shear_rate
    )];
    for a in &m.alpha_pairs {
        lines.push(format!("  alpha{}{} = {}", a.i, a.j, a.value));
    }
    if let Some(rough) = &p.rough {
        lines.push(format!(
            "  rough: beta = {:?}, q = {}",
            rough.beta_matrix(m.species.len()),
            rough.inertia.map_or("default".into(), |q| q.to_string())
        ));
    }
    let q = &r.rheology;
    let mut line =
        |name: &str, e: &granular_rheology::Estimate| lines.push(format!("  {name:<28} {e}"));
    let named = [
        ("mu (reduced viscosity)", q.reduced_viscosity),
        ("theta (reduced temperature)", q.reduced_temperature),
        ("Pi (reduced pressure)", q.reduced_pressure),
    ];
    for (name, e) in named {
        if let Some(e) = e {
            line(name, &e);
        }
    }
    line("p/(nT)", &q.compressibility);
    if m.species.len() == 2 {
        line("T1/T2", &q.temperature_ratio);
    }
    for (i, e) in q.temperature_fractions.iter().enumerate() {
        line(&format!("T{}/T", i + 1), e);
    }
    line("zeta/(n s1^(d-1) sqrt(T/m1))", &q.reduced_cooling_rate);
    line("a/(n s1^(d-1) sqrt(T/m1))", &q.reduced_shear_rate);
    for (i, k) in q.kurtosis.iter().enumerate() {
        if let Some(k) = k {
            line(&format!("a2 species {}", i + 1), k);
        }
    }
    if let Some(e) = &q.energy_balance {
        line("-a Pxy / ((d/2) n T zeta)", e);
    }
    for (i, e) in q.rotational_temperature_ratios.iter().enumerate() {
        line(&format!("T_rot/T_tr species {}", i + 1), e);
    }
    for (i, e) in q.mean_spins.iter().enumerate() {
        line(&format!("mean spin <w_z> species {}", i + 1), e);
    }
    let rows = |t: &[Vec<f64>]| {
        let cells: Vec<String> = t
            .iter()
            .map(|row| {
                let c: Vec<String> = row.iter().map(|x| format!("{x:.4}")).collect();
                format!("[{}]", c.join(", "))
            })
            .collect();
        cells.join(" ")
    };
    let pt = &r.pressure_tensor;
    lines.push(format!(
        "  pressure tensor / (nT): kinetic {}",
        rows(&pt.kinetic)
    ));
    lines.push(format!(
        "                          collisional {}",
        rows(&pt.collisional)
    ));
    if let Some(total) = &pt.total {
        lines.push(format!("                          total {}", rows(total)));
    }
    if let Some(c) = &r.counters {
        let wall = c.warm_up_seconds + c.measure_seconds;
        let extra = match &r.request.method {
            MethodSettings::Md(_) => format!(
                "{:.2} events per collision",
                c.candidates as f64 / c.collisions.max(1) as f64
            ),
            _ => format!("acceptance {:.3}", c.acceptance_ratio()),
        };
        lines.push(format!(
            "  cost: {wall:.2} s wall, {} collisions, {:.3e} collisions/s, {extra}",
            c.collisions,
            c.collisions_per_second()
        ));
    }
    let d = &r.diagnostics;
    if let (Some(c), Some(f)) = (d.clustering_index, d.flow_index) {
        lines.push(format!(
            "  homogeneity: clustering index {c:.2}, flow index {f:.2} (about 1 when homogeneous)"
        ));
    }
    if let Some(f) = d.guarded_fraction {
        lines.push(format!(
            "  collapse guard: {:.3} % of the collisions made elastic",
            100.0 * f
        ));
    }
    if r.stopped {
        lines.push("  (stopped early: partial measurement)".into());
    }
    lines.join("\n")
}
