//! Cubature over the unit vector σ̂ of a collision, for integrands that are smooth on the
//! circle (d = 2) or the sphere (d = 3) and even under the reflections that uniform shear flow
//! leaves invariant.
//!
//! The contact moments of [`super::moments`] depend on σ̂ through polynomials in its
//! components and through the shift c = −a σ_ij σ̂_x σ̂_y of the relative velocity at contact,
//! inside erfc and exp: analytic in σ̂, so a product rule converges exponentially. Uniform shear
//! flow is symmetric under z → −z and under (x, y) → −(x, y), and every moment needed here
//! (the xx, yy, zz and xy components of even tensors) is too, so the rule covers a quarter of
//! the sphere (cos ϑ ∈ [0, 1] by Gauss–Legendre, φ ∈ [0, π) by the trapezoidal rule) and half
//! of the circle (φ ∈ [0, π), trapezoidal), with weights summing to the full solid angle S_d.

use core::f64::consts::PI;

/// One node: the unit vector (z = 0 for disks) and its weight.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub dir: [f64; 3],
    pub weight: f64,
}

/// The nodes for dimension `d` at resolution `level` (≥ 1): 24·level trapezoidal nodes on the
/// half circle; 6·level Gauss–Legendre nodes in cos ϑ times 12·level trapezoidal nodes in φ on
/// the quarter sphere.
pub(crate) fn nodes(d: usize, level: usize) -> Vec<Node> {
    let level = level.max(1);
    if d == 2 {
        let n = 24 * level;
        let weight = 2.0 * PI / n as f64;
        (0..n)
            .map(|k| {
                let phi = PI * (k as f64 + 0.5) / n as f64;
                Node {
                    dir: [phi.cos(), phi.sin(), 0.0],
                    weight,
                }
            })
            .collect()
    } else {
        let (nt, np) = (6 * level, 12 * level);
        let (x, w) = gauss_legendre(nt);
        let mut out = Vec::with_capacity(nt * np);
        for (xi, wi) in x.iter().zip(&w) {
            // cos ϑ on [0, 1]: the rule on [−1, 1] mapped, weights halved.
            let cos_t = 0.5 * (xi + 1.0);
            let sin_t = (1.0 - cos_t * cos_t).sqrt();
            for k in 0..np {
                let phi = PI * (k as f64 + 0.5) / np as f64;
                out.push(Node {
                    dir: [sin_t * phi.cos(), sin_t * phi.sin(), cos_t],
                    // ∫dσ̂ = ∫ d cos ϑ dφ over the full sphere is 4 times the quarter.
                    weight: 4.0 * 0.5 * wi * PI / np as f64,
                });
            }
        }
        out
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton's method on P_n from the
/// asymptotic first guess; converged to rounding for the n used here.
pub(crate) fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pnm1 = if n == 0 { 0.0 } else { p0 };
            derivative = n as f64 * (z * pn - pnm1) / (z * z - 1.0);
            let step = pn / derivative;
            z -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * derivative * derivative);
    }
    (x, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_the_solid_angle_and_integrate_moments() {
        for (d, solid) in [(2, 2.0 * PI), (3, 4.0 * PI)] {
            let nodes = nodes(d, 1);
            let sum: f64 = nodes.iter().map(|n| n.weight).sum();
            assert!((sum - solid).abs() < 1e-13 * solid, "d = {d}: {sum}");
            // ∫ σ̂_x² dσ̂ = S_d/d and ∫ σ̂_x²σ̂_y² dσ̂ = S_d/(d(d+2)).
            let xx: f64 = nodes.iter().map(|n| n.weight * n.dir[0].powi(2)).sum();
            let xxyy: f64 = nodes
                .iter()
                .map(|n| n.weight * (n.dir[0] * n.dir[1]).powi(2))
                .sum();
            let df = d as f64;
            assert!((xx - solid / df).abs() < 1e-13);
            assert!((xxyy - solid / (df * (df + 2.0))).abs() < 1e-13);
        }
    }

    #[test]
    fn legendre_rule_is_exact_to_degree_2n_minus_1() {
        let (x, w) = gauss_legendre(6);
        for degree in 0..12 {
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(degree)).sum();
            let exact = if degree % 2 == 0 {
                2.0 / (degree as f64 + 1.0)
            } else {
                0.0
            };
            assert!((got - exact).abs() < 1e-14, "degree {degree}: {got}");
        }
    }
}
