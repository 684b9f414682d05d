//! Partial temperatures of three or more species.
//!
//! One or two species keep the scan of [`log_ratio_root`](super::log_ratio_root) in
//! s = ln(T_1/T_2), which counts the roots. With more species a scan is out of reach, so the
//! s − 1 unknowns y_i = ln(T_i/T_s), i < s, are solved by damped Newton from a start
//! (equipartition, or the state a related theory gives), with the temperatures normalised
//! to Σ x_i T_i = 1. The residuals are scaled to [−1, 1], F_i = (u_i − v_i)/(|u_i| + |v_i|),
//! as in the binary solve, so that one tolerance fits every state.
//!
//! Where Newton stalls from the start, the physical dynamics are relaxed in pseudo-time
//! first, dy_i/dt = ∓F_i (the sign of [`Drift`]), which flows towards the attracting steady
//! state, and Newton restarts from there. The equations are per particle, so a tracer
//! species (x_i = 0) is an unknown like any other: it only drops out of the normalisation.

use super::numerics::solve_linear;
use crate::error::{Error, Result};

/// |y_i| beyond which a temperature ratio is taken as outside the solution's range, the
/// same e^±40 the binary scan covers.
const LOG_RATIO_LIMIT: f64 = 40.0;
/// Newton iterations from one start.
const NEWTON_ITERATIONS: usize = 100;
/// The largest change of any y_i in one Newton step, so that a poor Jacobian far from the
/// root cannot throw the iterate out of range.
const MAX_STEP: f64 = 2.0;
/// max|F| accepted where no step lowers the residual any more: above the ~1e−15 rounding
/// floor of the scaled residuals, and small enough to fix y to ~1e−10 wherever
/// |∂F/∂y| ≳ 1e−2.
const FLOOR: f64 = 1e-12;
/// max|F| accepted at a root where the Newton step is already below resolution. Steep
/// residuals (near-elastic tracers) lose digits to cancellation, so |F| at a true root can
/// be far above [`FLOOR`] while the root is fixed to ~1e−14 in y.
const STEEP_ROOT: f64 = 1e-6;
/// The largest change of F across a finite-difference step of the Jacobian.
const LINEAR_RANGE: f64 = 1e-4;
/// max|F| at which the pseudo-time relaxation hands over to Newton.
const HANDOVER: f64 = 1e-3;
/// Pseudo-time steps before the relaxation gives up.
const RELAXATION_STEPS: usize = 5000;

/// The sign of the physical drift of ln(T_i/T_s) where the scaled residual F_i is positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Drift {
    /// F_i > 0 makes y_i fall: F_i compares loss rates, as ζ_i − ζ_s in free cooling.
    Falls,
    /// F_i > 0 makes y_i rise: F_i compares heating to loss, as the per-species energy
    /// balance of steady shear.
    Rises,
}

/// F = (u − v)/(|u| + |v|), the scaled difference the temperature residuals use; 0 where
/// both vanish, since equal rates are a root whatever their size.
pub(crate) fn scaled_difference(u: f64, v: f64) -> f64 {
    if u == v {
        0.0
    } else {
        (u - v) / (u.abs() + v.abs())
    }
}

/// T_i with Σ x_i T_i = 1 from y_i = ln(T_i/T_s), i < s.
pub(crate) fn temperatures_of(x: &[f64], y: &[f64]) -> Vec<f64> {
    let s = x.len();
    let sum: f64 = (0..s - 1).map(|i| x[i] * y[i].exp()).sum::<f64>() + x[s - 1];
    let last = 1.0 / sum;
    y.iter()
        .map(|v| v.exp() * last)
        .chain(core::iter::once(last))
        .collect()
}

/// One iterate: the unknowns and the residual there.
struct Point {
    y: Vec<f64>,
    f: Vec<f64>,
    norm: f64,
}

/// The residual as a function of the unknowns, `None` outside the range, where the
/// equations are singular or where any F_i is not finite.
struct Equations<'a> {
    x: &'a [f64],
    residual: &'a mut dyn FnMut(&[f64]) -> Option<Vec<f64>>,
}

impl Equations<'_> {
    fn at(&mut self, y: Vec<f64>) -> Option<Point> {
        if y.iter().any(|v| v.is_nan() || v.abs() > LOG_RATIO_LIMIT) {
            return None;
        }
        let temps = temperatures_of(self.x, &y);
        if temps.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
            return None;
        }
        let f = (self.residual)(&temps)?;
        if f.len() != y.len() || f.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let norm = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        Some(Point { y, f, norm })
    }
}

/// Why a Newton run ended without a root.
struct Stall {
    /// The last iterate, if any residual was finite.
    at: Option<(Vec<f64>, f64)>,
    why: &'static str,
}

/// ∂F/∂y_k at `it` by central differences, one-sided where a side leaves the range.
///
/// The step shrinks until F changes by at most [`LINEAR_RANGE`] across it. Near the elastic
/// limit the residuals are stiff: a temperature difference between two similar species
/// relaxes by collisions ~1/(1 − α) faster than the loss terms the scaled residuals compare,
/// so F varies on scales of ~1e−5 in y in that direction while it is gentle along the others,
/// and a step of 1e−7 would bury the small eigenvalues of the Jacobian under the curvature of
/// the large one.
fn derivative(eq: &mut Equations, it: &Point, k: usize) -> Option<Vec<f64>> {
    let scale = 1.0 + it.y[k].abs();
    let mut h = 1e-7 * scale;
    loop {
        let mut at = |dy: f64| {
            let mut y = it.y.clone();
            y[k] += dy;
            eq.at(y)
        };
        let column: Vec<f64> = match (at(h), at(-h)) {
            (Some(p), Some(m)) => {
                p.f.iter()
                    .zip(&m.f)
                    .map(|(p, m)| (p - m) / (2.0 * h))
                    .collect()
            }
            (Some(p), None) => p.f.iter().zip(&it.f).map(|(p, f)| (p - f) / h).collect(),
            (None, Some(m)) => it.f.iter().zip(&m.f).map(|(f, m)| (f - m) / h).collect(),
            (None, None) => return None,
        };
        let change = h * column.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if change <= LINEAR_RANGE || h <= 1e-12 * scale {
            return Some(column);
        }
        h *= 0.1;
    }
}

/// Damped Newton with a finite-difference Jacobian and backtracking on max|F|.
fn newton(eq: &mut Equations, start: Point) -> core::result::Result<Vec<f64>, Stall> {
    let n = start.y.len();
    let mut it = start;
    let stall = |it: &Point, why| Stall {
        at: Some((it.y.clone(), it.norm)),
        why,
    };
    for _ in 0..NEWTON_ITERATIONS {
        if it.norm == 0.0 {
            return Ok(it.y);
        }
        let mut jac = vec![0.0; n * n];
        for k in 0..n {
            let Some(column) = derivative(eq, &it, k) else {
                return Err(stall(&it, "the Jacobian reaches a singular point"));
            };
            for i in 0..n {
                jac[i * n + k] = column[i];
            }
        }
        let Some(mut step) = solve_linear(jac, it.f.iter().map(|v| -v).collect()) else {
            return Err(stall(&it, "the Jacobian is singular"));
        };
        let largest = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let scale = 1.0 + it.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if largest <= 1e-14 * scale && it.norm <= STEEP_ROOT {
            return Ok(it.y);
        }
        if largest > MAX_STEP {
            step.iter_mut().for_each(|v| *v *= MAX_STEP / largest);
        }
        let mut t = 1.0;
        let mut next = None;
        for _ in 0..40 {
            let y = it.y.iter().zip(&step).map(|(y, d)| y + t * d).collect();
            if let Some(trial) = eq.at(y)
                && trial.norm < it.norm
            {
                next = Some(trial);
                break;
            }
            t *= 0.5;
        }
        match next {
            Some(trial) => it = trial,
            None if it.norm <= FLOOR || (it.norm <= STEEP_ROOT && largest <= 1e-9 * scale) => {
                return Ok(it.y);
            }
            None => return Err(stall(&it, "no step along the Newton direction lowers |F|")),
        }
    }
    Err(stall(&it, "Newton's iterations ran out"))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// Relaxes dy/dt = ∓F in pseudo-time from `start` until max|F| ≤ [`HANDOVER`]; the step
/// adapts, shrinking where it overshoots or the equations turn singular.
fn relax(eq: &mut Equations, start: Point, drift: Drift) -> core::result::Result<Point, Stall> {
    let sign = match drift {
        Drift::Falls => -1.0,
        Drift::Rises => 1.0,
    };
    let mut it = start;
    let mut dt = 0.5;
    for _ in 0..RELAXATION_STEPS {
        if it.norm <= HANDOVER {
            return Ok(it);
        }
        let y =
            it.y.iter()
                .zip(&it.f)
                .map(|(y, f)| y + (sign * dt * f).clamp(-0.5, 0.5))
                .collect();
        match eq.at(y) {
            // The residual turned round: the step overshot the state it relaxes to. Along
            // the flow itself |F| may well grow, past a local minimum of |F| off the root.
            Some(trial) if dot(&trial.f, &it.f) < 0.0 => {
                dt *= 0.5;
                if trial.norm < it.norm {
                    it = trial;
                }
            }
            Some(trial) => {
                dt = (1.5 * dt).min(4.0);
                it = trial;
            }
            None => dt *= 0.5,
        }
        if dt < 1e-8 {
            break;
        }
    }
    Err(Stall {
        at: Some((it.y.clone(), it.norm)),
        why: "the pseudo-time relaxation did not settle",
    })
}

fn describe(stall: &Stall) -> String {
    match &stall.at {
        Some((y, norm)) => format!("{} (max|F| = {norm:e} at ln(T_i/T_s) = {y:?})", stall.why),
        None => stall.why.to_string(),
    }
}

/// The partial temperatures (Σ x_i T_i = 1) of s ≥ 2 species at which every scaled
/// residual F_i, i < s, vanishes, by damped Newton in y_i = ln(T_i/T_s) from `start` (any
/// positive temperatures; only their ratios matter), then, if that stalls, from the state
/// the pseudo-time relaxation dy/dt = ∓F reaches from equipartition.
///
/// `residual` maps temperatures to the s − 1 scaled residuals, each in [−1, 1], or `None`
/// where its equations are singular. Errors: [`Error::NoConvergence`] naming `what`, with
/// where each attempt ended.
pub(crate) fn solve_temperatures(
    what: &'static str,
    x: &[f64],
    start: &[f64],
    drift: Drift,
    residual: &mut dyn FnMut(&[f64]) -> Option<Vec<f64>>,
) -> Result<Vec<f64>> {
    let s = x.len();
    let mut eq = Equations { x, residual };
    let log_ratios = |t: &[f64]| (0..s - 1).map(|i| (t[i] / t[s - 1]).ln()).collect();
    let first = match eq.at(log_ratios(start)) {
        Some(p) => newton(&mut eq, p),
        None => Err(Stall {
            at: None,
            why: "the equations are singular at the start",
        }),
    };
    let first = match first {
        Ok(y) => return Ok(temperatures_of(x, &y)),
        Err(stall) => stall,
    };
    let second = match eq.at(vec![0.0; s - 1]) {
        Some(p) => relax(&mut eq, p, drift).and_then(|p| newton(&mut eq, p)),
        None => Err(Stall {
            at: None,
            why: "the equations are singular at equipartition",
        }),
    };
    match second {
        Ok(y) => Ok(temperatures_of(x, &y)),
        Err(stall) => Err(Error::NoConvergence {
            what,
            detail: format!(
                "damped Newton from the start: {}; after pseudo-time relaxation from \
                 equipartition: {}",
                describe(&first),
                describe(&stall)
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solve(
        start: &[f64],
        drift: Drift,
        f: &mut dyn FnMut(&[f64]) -> Option<Vec<f64>>,
    ) -> Result<Vec<f64>> {
        solve_temperatures("test", &[0.3, 0.3, 0.4], start, drift, f)
    }

    #[test]
    fn newton_finds_given_ratios() {
        // Root at T_1/T_3 = 2, T_2/T_3 = 1/2.
        let mut f = |t: &[f64]| {
            Some(vec![
                scaled_difference(t[0], 2.0 * t[2]),
                scaled_difference(2.0 * t[1], t[2]),
            ])
        };
        let t = solve(&[1.0; 3], Drift::Falls, &mut f).unwrap();
        assert!((t[0] / t[2] - 2.0).abs() < 1e-14 && (t[1] / t[2] - 0.5).abs() < 1e-14);
        let sum: f64 = [0.3, 0.3, 0.4].iter().zip(&t).map(|(x, t)| x * t).sum();
        assert!((sum - 1.0).abs() < 1e-15);
    }

    #[test]
    fn relaxation_rescues_a_newton_stall() {
        // F_1 = g(y)(3 − y)/(1 + |g(y)(3 − y)|) with g = (y − 1/2)² + 1/10: |F_1| has a
        // local minimum off the root near y = 1/2, where Newton from y = 0 stalls; F_1 > 0
        // below the root, so the rising drift carries y up to it.
        let mut f = |t: &[f64]| {
            let y = (t[0] / t[2]).ln();
            let g = ((y - 0.5).powi(2) + 0.1) * (3.0 - y);
            Some(vec![g / (1.0 + g.abs()), scaled_difference(t[1], t[2])])
        };
        let t = solve(&[1.0; 3], Drift::Rises, &mut f).unwrap();
        assert!(((t[0] / t[2]).ln() - 3.0).abs() < 1e-13, "{t:?}");
        let err = solve(&[1.0; 3], Drift::Falls, &mut f).unwrap_err();
        assert!(matches!(err, Error::NoConvergence { .. }));
    }

    #[test]
    fn failures_name_where_they_end() {
        let mut none = |_: &[f64]| None;
        let Err(Error::NoConvergence { what, detail }) = solve(&[1.0; 3], Drift::Falls, &mut none)
        else {
            panic!("expected NoConvergence");
        };
        assert_eq!(what, "test");
        assert!(detail.contains("singular at the start"), "{detail}");
        // No root: F_1 = 1/2 everywhere.
        let mut flat = |t: &[f64]| Some(vec![0.5, scaled_difference(t[1], t[2])]);
        let Err(Error::NoConvergence { detail, .. }) = solve(&[1.0; 3], Drift::Falls, &mut flat)
        else {
            panic!("expected NoConvergence");
        };
        assert!(detail.contains("max|F| = 5e-1"), "{detail}");
    }

    #[test]
    fn a_tracer_only_drops_out_of_the_normalisation() {
        let t = temperatures_of(&[0.0, 0.5, 0.5], &[3.0, 0.0]);
        assert_eq!(t[1], 1.0);
        assert_eq!(t[2], 1.0);
        assert!((t[0] - 3f64.exp()).abs() < 1e-13);
    }
}
