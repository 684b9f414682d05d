//! The Enskog collisional moments of one species pair with Grad's trial function and the
//! contact shift kept to all orders in the shear rate (`docs/theory.md`, §§ E.2–E.4).
//!
//! For species i colliding with species j, with V the peculiar velocities and
//! g = V_1 − V_2 + s the relative velocity at contact, where s = −a σ_ij σ̂_y x̂ is the jump of
//! the flow across the contact, the three moments
//!
//! * kinetic: ∫dσ̂ E[Θ(σ̂·g)(σ̂·g) Δ(V_1V_1)],  Δ(V_1V_1) = −β q (σ̂V_1 + V_1σ̂) + β² q² σ̂σ̂,
//! * transfer: ∫dσ̂ σ̂σ̂ E[Θ(σ̂·g)(σ̂·g)²],
//! * dissipation: ∫dσ̂ E[Θ(σ̂·g)(σ̂·g)³],
//!
//! with q = σ̂·g and β = μ_ji(1+α_ij), are averages over V_1 ~ f_i, V_2 ~ f_j with
//! f_i ∝ f_M,i (1 + A_i:V V). Kept linear in the A's (Grad's closure), each is a Maxwellian
//! part plus one linear map per basis element of a traceless A_i (the species' own
//! distortion) and of A_j (the partner's).
//!
//! The velocity integrals are done exactly. With w_i = T_i/m_i, w_h = w_i + w_j,
//! λ = w_i/w_h and λ′ = w_j/w_h, the Gaussians split into independent parts,
//! V_1 = X + λu σ̂ and V_2 = Y − λ′u σ̂ with u = σ̂·(V_1 − V_2) ~ N(0, w_h) and X, Y Gaussian
//! vectors independent of u. The averages over X and Y are second moments; what remains are the
//! one-dimensional half-line moments K(k, n) = E[Θ(q) q^k u^n], q = u + c, c = σ̂·s, which
//! follow from M_m = E[Θ(q) q^m] by the binomial theorem, and M_m from erfc, exp and the
//! recurrence M_(m+1) = c M_m + m w_h M_(m−1). Only the integral over σ̂ is numerical
//! ([`super::sphere`]).

use super::sphere::Node;

/// A symmetric tensor in the four components uniform shear flow leaves nonzero (zz unused
/// for disks).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Sym {
    pub xx: f64,
    pub yy: f64,
    pub zz: f64,
    pub xy: f64,
}

impl Sym {
    /// σ̂σ̂.
    fn dyad(s: &[f64; 3]) -> Self {
        Self {
            xx: s[0] * s[0],
            yy: s[1] * s[1],
            zz: s[2] * s[2],
            xy: s[0] * s[1],
        }
    }
    /// σ̂b + bσ̂.
    fn symmetric_outer(s: &[f64; 3], b: &[f64; 3]) -> Self {
        Self {
            xx: 2.0 * s[0] * b[0],
            yy: 2.0 * s[1] * b[1],
            zz: 2.0 * s[2] * b[2],
            xy: s[0] * b[1] + b[0] * s[1],
        }
    }
    /// self += w · other.
    pub fn add_scaled(&mut self, w: f64, other: &Sym) {
        self.xx += w * other.xx;
        self.yy += w * other.yy;
        self.zz += w * other.zz;
        self.xy += w * other.xy;
    }
    /// The trace in `d` dimensions.
    pub fn trace(&self, d: usize) -> f64 {
        if d == 2 {
            self.xx + self.yy
        } else {
            self.xx + self.yy + self.zz
        }
    }
}

/// Number of independent components of a traceless tensor with the symmetry of uniform shear
/// flow: (xx, xy) for disks, (xx, yy, xy) for spheres.
pub(crate) fn basis_len(d: usize) -> usize {
    if d == 2 { 2 } else { 3 }
}

/// The traceless tensor Σ_k c_k E_k: disks E = (diag(1, −1), x̂ŷ + ŷx̂); spheres
/// E = (diag(1, 0, −1), diag(0, 1, −1), x̂ŷ + ŷx̂).
pub(crate) fn traceless(d: usize, c: &[f64]) -> Sym {
    if d == 2 {
        Sym {
            xx: c[0],
            yy: -c[0],
            zz: 0.0,
            xy: c[1],
        }
    } else {
        Sym {
            xx: c[0],
            yy: c[1],
            zz: -c[0] - c[1],
            xy: c[2],
        }
    }
}

/// E_k σ̂ and σ̂·E_k σ̂ for the basis of [`traceless`].
fn basis_action(d: usize, k: usize, s: &[f64; 3]) -> ([f64; 3], f64) {
    let [x, y, z] = *s;
    let b = match (d, k) {
        (2, 0) => [x, -y, 0.0],
        (2, _) => [y, x, 0.0],
        (_, 0) => [x, 0.0, -z],
        (_, 1) => [0.0, y, -z],
        _ => [y, x, 0.0],
    };
    let normal = b[0] * x + b[1] * y + b[2] * z;
    (b, normal)
}

/// The moments of one pair, integrated over σ̂, per unit n_i n_j χ_ij σ_ij^(d−1) and per unit
/// m_i (kinetic) or as bare averages (transfer, dissipation). The `own` and `partner` entries
/// are the coefficients of the components c_k of A_i and of A_j in the basis of
/// [`traceless`].
#[derive(Debug, Clone, Default)]
pub(crate) struct PairMoments {
    pub kinetic: Sym,
    /// The two parts of the change of V_1² in a collision, β²q² and −2βq σ̂·V_1, averaged
    /// apart and added in absolute value: the scale of the energy a species exchanges in
    /// collisions, against which the energy-balance residual is measured.
    pub exchange: f64,
    pub kinetic_own: [Sym; 3],
    pub kinetic_partner: [Sym; 3],
    pub transfer: Sym,
    pub transfer_own: [Sym; 3],
    pub transfer_partner: [Sym; 3],
    pub dissipation: f64,
    pub dissipation_own: [f64; 3],
    pub dissipation_partner: [f64; 3],
}

/// Standard normal tail Φ(t) = ½ erfc(−t/√2).
fn normal_cdf(t: f64) -> f64 {
    0.5 * libm::erfc(-t * core::f64::consts::FRAC_1_SQRT_2)
}

/// The moments of one pair: `wi`, `wj` the variances T/m of the two species, `beta` =
/// μ_ji(1+α_ij), `shift` = a σ_ij (0 in the Boltzmann limit), over the σ̂ rule `nodes` for
/// dimension `d`.
pub(crate) fn pair_moments(
    d: usize,
    wi: f64,
    wj: f64,
    beta: f64,
    shift: f64,
    nodes: &[Node],
) -> PairMoments {
    let wh = wi + wj;
    let lam = wi / wh;
    let lam_p = wj / wh;
    let sd = wh.sqrt();
    let density = 1.0 / (2.0 * core::f64::consts::PI * wh).sqrt();
    let nb = basis_len(d);
    let mut out = PairMoments::default();
    for node in nodes {
        let s = &node.dir;
        let w = node.weight;
        let c = -shift * s[0] * s[1];
        // Half-line moments M_0..M_5 of q ~ N(c, w_h).
        let mut m = [0.0; 6];
        m[0] = normal_cdf(c / sd);
        m[1] = c * m[0] + wh * density * (-0.5 * c * c / wh).exp();
        for k in 1..5 {
            m[k + 1] = c * m[k] + k as f64 * wh * m[k - 1];
        }
        let c2 = c * c;
        let k20 = m[2];
        // K21 = 2 w_h M_1 > 0 by the recurrence.
        let k21 = m[3] - c * m[2];
        let k22 = m[4] - 2.0 * c * m[3] + c2 * m[2];
        let k23 = m[5] - 3.0 * c * m[4] + 3.0 * c2 * m[3] - c2 * c * m[2];
        let k30 = m[3];
        let k32 = m[5] - 2.0 * c * m[4] + c2 * m[3];
        let dyad = Sym::dyad(s);
        out.kinetic
            .add_scaled(w * (beta * beta * k30 - 2.0 * beta * lam * k21), &dyad);
        out.exchange += w * (beta * beta * k30 + 2.0 * beta * lam * k21);
        out.transfer.add_scaled(w * k20, &dyad);
        out.dissipation += w * k30;
        let cubic = k23 - 3.0 * wh * k21;
        let square = k32 - wh * k30;
        let own_normal = -2.0 * beta * lam * lam * lam * cubic + beta * beta * lam * lam * square;
        let partner_normal =
            -2.0 * beta * lam * lam_p * lam_p * cubic + beta * beta * lam_p * lam_p * square;
        let transfer_shape = k22 - wh * k20;
        for k in 0..nb {
            let (b, an) = basis_action(d, k, s);
            let outer = Sym::symmetric_outer(s, &b);
            out.kinetic_own[k].add_scaled(w * (-2.0 * beta * lam * wi * k21), &outer);
            out.kinetic_own[k].add_scaled(w * an * own_normal, &dyad);
            out.kinetic_partner[k].add_scaled(w * an * partner_normal, &dyad);
            out.transfer_own[k].add_scaled(w * an * lam * lam * transfer_shape, &dyad);
            out.transfer_partner[k].add_scaled(w * an * lam_p * lam_p * transfer_shape, &dyad);
            out.dissipation_own[k] += w * an * lam * lam * square;
            out.dissipation_partner[k] += w * an * lam_p * lam_p * square;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    //! The closed forms against a direct Monte Carlo average of the same integrals.
    use super::super::sphere::nodes;
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    use rand_pcg::Pcg64;

    /// Samples V_1, V_2 from Maxwellians and σ̂ uniformly; returns, for one basis element k,
    /// the kinetic xx and xy moments with weight 1, with weight E_k:V_1V_1 and with weight
    /// E_k:V_2V_2, and the transfer xy and dissipation the same way, each with its standard
    /// error.
    fn sampled(d: usize, wi: f64, wj: f64, beta: f64, shift: f64, k: usize) -> Vec<(f64, f64)> {
        let mut rng = Pcg64::seed_from_u64(11);
        let solid = if d == 2 { 2.0 } else { 4.0 } * core::f64::consts::PI;
        let samples = 2_000_000;
        let mut sums = vec![(0.0, 0.0); 15];
        let gauss = |rng: &mut Pcg64, sd: f64| -> [f64; 3] {
            let mut v = [0.0; 3];
            for c in v.iter_mut().take(d) {
                let z: f64 = StandardNormal.sample(rng);
                *c = sd * z;
            }
            v
        };
        for _ in 0..samples {
            let v1 = gauss(&mut rng, wi.sqrt());
            let v2 = gauss(&mut rng, wj.sqrt());
            let mut s = gauss(&mut rng, 1.0);
            let norm = s.iter().map(|x| x * x).sum::<f64>().sqrt();
            s.iter_mut().for_each(|x| *x /= norm);
            let g = [v1[0] - v2[0] - shift * s[1], v1[1] - v2[1], v1[2] - v2[2]];
            let q = g[0] * s[0] + g[1] * s[1] + g[2] * s[2];
            if q <= 0.0 {
                continue;
            }
            let weight_of = |v: &[f64; 3]| {
                let e = traceless(
                    d,
                    &[
                        if k == 0 { 1.0 } else { 0.0 },
                        if k == 1 { 1.0 } else { 0.0 },
                        if k == 2 { 1.0 } else { 0.0 },
                    ],
                );
                e.xx * v[0] * v[0]
                    + e.yy * v[1] * v[1]
                    + e.zz * v[2] * v[2]
                    + 2.0 * e.xy * v[0] * v[1]
            };
            let (wo, wp) = (weight_of(&v1), weight_of(&v2));
            let v1p: Vec<f64> = (0..3).map(|a| v1[a] - beta * q * s[a]).collect();
            let dxx = v1p[0] * v1p[0] - v1[0] * v1[0];
            let dxy = v1p[0] * v1p[1] - v1[0] * v1[1];
            let values = [
                q * dxx,
                q * dxy,
                q * dxx * wo,
                q * dxy * wo,
                q * dxx * wp,
                q * dxy * wp,
                q * q * s[0] * s[1],
                q * q * s[0] * s[1] * wo,
                q * q * s[0] * s[1] * wp,
                q * q * q,
                q * q * q * wo,
                q * q * q * wp,
                q * q * s[0] * s[0],
                q * q * s[0] * s[0] * wo,
                q * q * s[0] * s[0] * wp,
            ];
            for (acc, v) in sums.iter_mut().zip(values) {
                acc.0 += v;
                acc.1 += v * v;
            }
        }
        let n = samples as f64;
        sums.iter()
            .map(|(s, s2)| {
                let mean = s / n;
                (solid * mean, solid * ((s2 / n - mean * mean) / n).sqrt())
            })
            .collect()
    }

    fn check(d: usize) {
        let (wi, wj, beta, shift) = (1.3, 0.6, 0.7, 1.1);
        let exact = pair_moments(d, wi, wj, beta, shift, &nodes(d, 2));
        for k in 0..basis_len(d) {
            let mc = sampled(d, wi, wj, beta, shift, k);
            let closed = [
                exact.kinetic.xx,
                exact.kinetic.xy,
                exact.kinetic_own[k].xx,
                exact.kinetic_own[k].xy,
                exact.kinetic_partner[k].xx,
                exact.kinetic_partner[k].xy,
                exact.transfer.xy,
                exact.transfer_own[k].xy,
                exact.transfer_partner[k].xy,
                exact.dissipation,
                exact.dissipation_own[k],
                exact.dissipation_partner[k],
                exact.transfer.xx,
                exact.transfer_own[k].xx,
                exact.transfer_partner[k].xx,
            ];
            for (idx, ((mean, se), exact)) in mc.iter().zip(closed).enumerate() {
                // Five standard errors: 15 × 3 comparisons per dimension.
                assert!(
                    (mean - exact).abs() < 5.0 * se + 1e-12,
                    "d = {d}, basis {k}, moment {idx}: sampled {mean} ± {se}, closed form {exact}"
                );
            }
        }
    }

    #[test]
    fn pair_moments_match_monte_carlo_disks() {
        check(2);
    }

    #[test]
    fn pair_moments_match_monte_carlo_spheres() {
        check(3);
    }

    #[test]
    fn cubature_converges_to_one_part_in_a_million() {
        // A strong shift, a σ/√w_h ≈ 2.8, beyond the densest states solved.
        for d in [2, 3] {
            let coarse = pair_moments(d, 0.4, 0.1, 0.9, 2.0, &nodes(d, 1));
            let fine = pair_moments(d, 0.4, 0.1, 0.9, 2.0, &nodes(d, 4));
            let pairs = [
                (coarse.kinetic.xy, fine.kinetic.xy, fine.kinetic.xx),
                (coarse.kinetic.xx, fine.kinetic.xx, fine.kinetic.xx),
                (coarse.transfer.xy, fine.transfer.xy, fine.transfer.xx),
                (
                    coarse.kinetic_own[0].xx,
                    fine.kinetic_own[0].xx,
                    fine.kinetic_own[0].xx,
                ),
                (
                    coarse.kinetic_own[basis_len(d) - 1].xy,
                    fine.kinetic_own[basis_len(d) - 1].xy,
                    fine.kinetic_own[basis_len(d) - 1].xy,
                ),
                (coarse.dissipation, fine.dissipation, fine.dissipation),
            ];
            for (c, f, scale) in pairs {
                assert!(
                    (c - f).abs() < 1e-6 * scale.abs(),
                    "d = {d}: level 1 {c}, level 4 {f}"
                );
            }
        }
    }
}
