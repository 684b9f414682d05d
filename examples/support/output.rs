//! The output of the rheology driver: its table and its JSON object.

use granular_rheology::Tensor;
use granular_rheology::prelude::*;

use super::{Options, Outcome};

fn json_estimate(e: &Estimate) -> String {
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:e}")
        } else {
            "null".to_string()
        }
    };
    format!(
        "{{\"mean\": {}, \"stderr\": {}, \"samples\": {}}}",
        num(e.mean),
        num(e.std_error),
        e.samples
    )
}

fn json_tensor<const D: usize>(t: &Tensor<D>) -> String {
    let rows: Vec<String> = t
        .to_rows()
        .iter()
        .map(|r| {
            let cells: Vec<String> = r.iter().map(|c| format!("{c:e}")).collect();
            format!("[{}]", cells.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

pub fn print_json<const D: usize>(o: &Options, out: &Outcome<D>) -> String {
    let r = &out.rheology;
    let mut fields = vec![
        format!("\"method\": \"{}\"", o.method),
        format!("\"dim\": {D}"),
    ];
    let rough = o.roughness();
    if let Some(rough) = rough {
        let [[b11, b12], [_, b22]] = rough.beta;
        fields.push(format!(
            "\"beta\": [[{b11:e}, {b12:e}], [{b12:e}, {b22:e}]]"
        ));
        fields.push(format!("\"inertia\": {:e}", rough.inertia));
    }
    for (name, value) in [
        ("mu", &r.reduced_viscosity),
        ("theta", &r.reduced_temperature),
        ("pi", &r.reduced_pressure),
    ] {
        if let Some(e) = value {
            fields.push(format!("\"{name}\": {}", json_estimate(e)));
        }
    }
    fields.push(format!(
        "\"t1_t2\": {}",
        json_estimate(&r.temperature_ratio)
    ));
    fields.push(format!(
        "\"p_over_nt\": {}",
        json_estimate(&r.compressibility)
    ));
    fields.push(format!(
        "\"zeta_reduced\": {}",
        json_estimate(&r.reduced_cooling_rate)
    ));
    fields.push(format!(
        "\"reduced_shear_rate\": {}",
        json_estimate(&r.reduced_shear_rate)
    ));
    let a2: Vec<String> = r
        .kurtosis
        .iter()
        .map(|k| k.as_ref().map_or("null".to_string(), json_estimate))
        .collect();
    fields.push(format!("\"a2\": [{}]", a2.join(", ")));
    let spin_lists = [
        ("trot_over_ttr", &r.rotational_temperature_ratios),
        ("mean_spin", &r.mean_spins),
    ];
    for (name, list) in spin_lists.into_iter().filter(|_| rough.is_some()) {
        let list: Vec<String> = list.iter().map(json_estimate).collect();
        fields.push(format!("\"{name}\": [{}]", list.join(", ")));
    }
    if let Some(e) = &r.energy_balance {
        fields.push(format!("\"energy_balance\": {}", json_estimate(e)));
    }
    // A rough run's collisional part holds the antisymmetric stress: its total too.
    let total = rough.map_or(String::new(), |_| {
        format!(", \"total\": {}", json_tensor(&out.pressure.total()))
    });
    fields.push(format!(
        "\"pressure_tensor\": {{\"kinetic\": {}, \"collisional\": {}{total}}}",
        json_tensor(&out.pressure.kinetic),
        json_tensor(&out.pressure.collisional)
    ));
    if let Some(c) = &out.counters {
        fields.push(format!("\"collisions\": {}", c.collisions));
        fields.push(format!(
            "\"wall_seconds\": {:e}",
            c.warm_up_seconds + c.measure_seconds
        ));
        fields.push(format!(
            "\"collisions_per_second\": {:e}",
            c.collisions_per_second()
        ));
        fields.push(format!("\"acceptance_ratio\": {:e}", c.acceptance_ratio()));
        fields.push(format!(
            "\"events_per_collision\": {:e}",
            c.candidates as f64 / c.collisions.max(1) as f64
        ));
        fields.push(format!("\"majorant_raises\": {}", c.majorant_raises));
    }
    if let Some(f) = out.guarded_fraction {
        fields.push(format!("\"guarded_fraction\": {f:e}"));
    }
    fields.push(format!("\"stopped\": {}", out.stopped));
    format!("{{{}}}", fields.join(", "))
}

pub fn print_table<const D: usize>(o: &Options, out: &Outcome<D>) -> String {
    let r = &out.rheology;
    let mut lines = vec![format!(
        "{} d = {D}, phi = {}, alpha = {}, m1/m2 = {}, sigma1/sigma2 = {}, x1 = {}, a = {}",
        o.method, o.phi, o.alpha, o.mass_ratio, o.size_ratio, o.x1, o.shear_rate
    )];
    if let Some(rough) = o.roughness() {
        let [[b11, b12], [_, b22]] = rough.beta;
        lines.push(format!(
            "  rough: beta11 = {b11}, beta22 = {b22}, beta12 = {b12}, q = {}",
            rough.inertia
        ));
    }
    let mut line = |name: &str, e: &Estimate| lines.push(format!("  {name:<28} {e}"));
    if let Some(e) = &r.reduced_viscosity {
        line("mu (reduced viscosity)", e);
    }
    if let Some(e) = &r.reduced_temperature {
        line("theta (reduced temperature)", e);
    }
    if let Some(e) = &r.reduced_pressure {
        line("Pi (reduced pressure)", e);
    }
    line("p/(nT)", &r.compressibility);
    line("T1/T2", &r.temperature_ratio);
    line("zeta/(n s1^(d-1) sqrt(T/m1))", &r.reduced_cooling_rate);
    line("a/(n s1^(d-1) sqrt(T/m1))", &r.reduced_shear_rate);
    for (i, k) in r.kurtosis.iter().enumerate() {
        if let Some(k) = k {
            line(&format!("a2 species {}", i + 1), k);
        }
    }
    if let Some(e) = &r.energy_balance {
        line("-a Pxy / ((d/2) n T zeta)", e);
    }
    for (i, e) in r.rotational_temperature_ratios.iter().enumerate() {
        line(&format!("T_rot/T_tr species {}", i + 1), e);
    }
    for (i, e) in r.mean_spins.iter().enumerate() {
        line(&format!("mean spin <w_z> species {}", i + 1), e);
    }
    if !r.mean_spins.is_empty() && o.shear_rate != 0.0 {
        lines.push(format!(
            "  (u = a y x has vorticity -a z: theory expects spins near -a/2 = {} where the \
             contact's flow shift couples spin and flow)",
            -0.5 * o.shear_rate
        ));
    }
    lines.push(format!(
        "  pressure tensor / (nT): kinetic {:?}",
        out.pressure.kinetic.0
    ));
    lines.push(format!(
        "                          collisional {:?}",
        out.pressure.collisional.0
    ));
    if o.roughness().is_some() {
        lines.push(format!(
            "                          total {:?} (antisymmetric part from the spins)",
            out.pressure.total().0
        ));
    }
    if let Some(c) = &out.counters {
        let wall = c.warm_up_seconds + c.measure_seconds;
        if o.method == "md" {
            lines.push(format!(
                "  cost: {:.2} s wall, {} collisions, {:.3e} collisions/s, {:.2} events per collision",
                wall,
                c.collisions,
                c.collisions_per_second(),
                c.candidates as f64 / c.collisions.max(1) as f64
            ));
        } else {
            lines.push(format!(
                "  cost: {:.2} s wall, {} collisions, {:.3e} collisions/s, acceptance {:.3}, majorant raises {}",
                wall,
                c.collisions,
                c.collisions_per_second(),
                c.acceptance_ratio(),
                c.majorant_raises
            ));
        }
    }
    if let (Some(f), Some(tc)) = (out.guarded_fraction, o.tc) {
        lines.push(format!(
            "  collapse guard: {:.3} % of the collisions made elastic (t_c = {tc:e})",
            100.0 * f
        ));
        if f > GUARD_INTRUSIVE {
            lines.push(format!(
                "  note: above about {:.0} % the guard biases the result (T1/T2 first); a smaller \
                 --tc makes fewer collisions elastic (docs/validation.md, \"The collapse guard\")",
                100.0 * GUARD_INTRUSIVE
            ));
        }
    }
    if out.stopped {
        lines.push("  (stopped early: partial measurement)".to_string());
    }
    if let Some(note) = few_samples_note(o, r) {
        lines.push(note);
    }
    if let Some((clustering, flow)) = out.homogeneity {
        lines.push(format!(
            "  homogeneity: clustering index {clustering:.2}, flow index {flow:.2} (about 1 when homogeneous)"
        ));
        if clustering > INHOMOGENEOUS || flow > INHOMOGENEOUS {
            lines.push(format!(
                "  note: the box is not homogeneous (an index above {INHOMOGENEOUS}): it holds clusters or \
                 a collective flow, and its averages are not those of the homogeneous state; \
                 use a smaller box"
            ));
        }
    }
    if let Some(decay) = out.window_decay {
        // In the scaled cooling state ln T falls linearly in collisions, and the window
        // averages then bias ζ* by ⟨T^(3/2)⟩/⟨T⟩^(3/2) = cosh(K/4) for a fall K of ln T.
        let bias = (0.25 * decay).cosh() - 1.0;
        if bias > 0.003 {
            lines.push(format!(
                "  note: T falls by {:.0} % across each window, which biases zeta* by about \
                 +{:.1} % (docs/model.md, \"Error bars\"); more --windows shorten them",
                100.0 * (1.0 - (-decay).exp()),
                100.0 * bias
            ));
        }
    }
    lines.join("\n")
}

/// Below this effective number of samples n = N/(2τ_int), a single run's error bar is itself
/// uncertain by a quarter or more (about 1/√(2n)), and in runs short against the slowest
/// relaxation it is mostly too small (`docs/validation.md`, "Calibration of the error
/// bars"). Runs of the calibrated default length fall below it only now and then.
const FEW_SAMPLES: usize = 8;

/// A note for a single run (MD, or ESMC with one replica) whose error bars rest on few
/// effective samples; replicas carry their own check, their scatter.
fn few_samples_note(o: &Options, r: &Rheology) -> Option<String> {
    if o.method != "md" && !(o.method == "esmc" && o.replicas == 1) {
        return None;
    }
    let named = [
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
    let remedy = if o.method == "md" {
        "lengthen the run or compare independent --seed runs"
    } else {
        "lengthen the run or use --replicas 4"
    };
    Some(format!(
        "  note: the errors of {} rest on fewer than {FEW_SAMPLES} effective samples: they are \
         uncertain by a quarter or more, and too small where the run is short against the \
         slowest relaxation; {remedy}",
        few.join(", ")
    ))
}

/// Above this fraction of collisions made elastic, the collapse guard is taken as
/// intrusive: in the 3D heavy-species state of `docs/validation.md` ("The collapse guard"),
/// 0.2–0.5 % left T1/T2 unchanged, 1 % lowered it by about 1.5 % and 2.5 % by 4 %.
const GUARD_INTRUSIVE: f64 = 0.01;

/// Above this clustering or flow index (`Homogeneity`), an MD box is taken as inhomogeneous.
/// Both are about 1 in a homogeneous fluid at rest; steady shear's velocity correlations
/// give flow indices of 1.5–2 in the paper's states, the vortices of a cooling box 2.5 to 8
/// (`docs/validation.md`, MD section 7).
const INHOMOGENEOUS: f64 = 3.0;
