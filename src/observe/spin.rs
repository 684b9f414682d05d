//! Spin moments of rough particles: the mean spin ⟨ω⟩_i and the rotational temperature
//! T_rot,i = I_i⟨(ω − ⟨ω⟩_i)²⟩/d_rot of each species (d_rot = 1 for disks, 3 for spheres),
//! as exact time averages over a window.
//!
//! Spins do not stream: between collisions every ω is constant, so the time integral of a
//! species' Σω and Σ|ω|² is a sum of constant pieces, kept exact by integrating up to each
//! change ([`SpinIntegrals::change`]). Only solvers whose rule has
//! [`crate::collision::EnskogCollision::SPIN`] keep these sums.

use crate::collision::Spin;

/// The spin moments of one window, per species.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SpinMoments {
    /// Time- and particle-averaged spin ⟨ω⟩_i (disks: along ẑ only).
    pub mean_spin: Vec<Spin>,
    /// Time- and particle-averaged ⟨|ω|²⟩_i.
    pub mean_square: Vec<f64>,
    /// Moment of inertia I_i.
    pub inertia: Vec<f64>,
    /// Rotational degrees of freedom d_rot: 1 for disks, 3 for spheres.
    pub rotational_dof: usize,
    /// The antisymmetric part A = (P − Pᵀ)/2 of the pressure tensor as the axial vector
    /// (A_yz, A_zx, A_xy) (disks: A_xy only), from the impulses perpendicular to σ̂. The
    /// collisions change the spin angular momentum density S at the rate dS/dt = −2 A
    /// (`docs/model.md`), so A vanishes on average in a steady state. Included in the
    /// window's pressure tensor.
    pub antisymmetric_stress: Spin,
}

impl SpinMoments {
    /// T_rot,i = I_i (⟨|ω|²⟩_i − |⟨ω⟩_i|²)/d_rot.
    pub fn rotational_temperature(&self, species: usize) -> f64 {
        let mean = self.mean_spin[species];
        self.inertia[species] * (self.mean_square[species] - mean.length_squared())
            / self.rotational_dof as f64
    }

    /// The moments as they are after every speed, spins included, is multiplied by `speed`.
    pub fn scaled(&self, speed: f64) -> Self {
        Self {
            mean_spin: self.mean_spin.iter().map(|w| *w * speed).collect(),
            mean_square: self.mean_square.iter().map(|w| w * speed * speed).collect(),
            inertia: self.inertia.clone(),
            rotational_dof: self.rotational_dof,
            antisymmetric_stress: self.antisymmetric_stress * (speed * speed),
        }
    }

    /// The weighted average (weights summing to 1) of the moments of several windows.
    pub fn weighted_average<'a>(samples: impl IntoIterator<Item = (f64, &'a SpinMoments)>) -> Self {
        let mut samples = samples.into_iter().peekable();
        let first = samples.peek().expect("at least one window").1;
        let s = first.mean_spin.len();
        let mut out = SpinMoments {
            mean_spin: vec![Spin::ZERO; s],
            mean_square: vec![0.0; s],
            inertia: first.inertia.clone(),
            rotational_dof: first.rotational_dof,
            antisymmetric_stress: Spin::ZERO,
        };
        for (w, sample) in samples {
            out.antisymmetric_stress += sample.antisymmetric_stress * w;
            for i in 0..s {
                out.mean_spin[i] += sample.mean_spin[i] * w;
                out.mean_square[i] += sample.mean_square[i] * w;
            }
        }
        out
    }
}

/// Running time integrals of each species' Σω and Σ|ω|² over an open window.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct SpinIntegrals {
    start: f64,
    last: f64,
    sum: Vec<Spin>,
    square: Vec<f64>,
    integral_sum: Vec<Spin>,
    integral_square: Vec<f64>,
}

impl SpinIntegrals {
    /// Opens a window at time `t` over `spins` stored by species: those of species i are
    /// `spins[offsets[i]..offsets[i + 1]]`, as both solvers keep them.
    pub(crate) fn open_grouped(spins: &[Spin], offsets: &[usize], t: f64) -> Self {
        let species = offsets.len() - 1;
        let tagged = (0..species).flat_map(|i| {
            spins[offsets[i]..offsets[i + 1]]
                .iter()
                .map(move |w| (i, *w))
        });
        Self::open(species, tagged, t)
    }

    /// Opens a window at time `t` over `spins`, each with its species.
    pub(crate) fn open(
        species: usize,
        spins: impl IntoIterator<Item = (usize, Spin)>,
        t: f64,
    ) -> Self {
        let mut out = Self {
            start: t,
            last: t,
            sum: vec![Spin::ZERO; species],
            square: vec![0.0; species],
            integral_sum: vec![Spin::ZERO; species],
            integral_square: vec![0.0; species],
        };
        for (i, w) in spins {
            out.sum[i] += w;
            out.square[i] += w.length_squared();
        }
        out
    }

    /// Integrates up to `t`.
    fn advance(&mut self, t: f64) {
        let dt = t - self.last;
        if dt != 0.0 {
            for i in 0..self.sum.len() {
                self.integral_sum[i] += self.sum[i] * dt;
                self.integral_square[i] += self.square[i] * dt;
            }
            self.last = t;
        }
    }

    /// A particle of `species` changed its spin from `old` to `new` at time `t`.
    #[inline]
    pub(crate) fn change(&mut self, species: usize, old: Spin, new: Spin, t: f64) {
        self.advance(t);
        self.sum[species] += new - old;
        self.square[species] += new.length_squared() - old.length_squared();
    }

    /// Every spin was multiplied by `factor` at time `t` (a rescaling of the temperature).
    pub(crate) fn rescale(&mut self, factor: f64, t: f64) {
        self.advance(t);
        self.sum.iter_mut().for_each(|w| *w *= factor);
        self.square.iter_mut().for_each(|w| *w *= factor * factor);
    }

    /// Closes the window at `t`: the averages over its duration and the `counts` particles of
    /// each species.
    pub(crate) fn close(
        &mut self,
        t: f64,
        counts: &[usize],
        inertia: Vec<f64>,
        rotational_dof: usize,
    ) -> SpinMoments {
        self.advance(t);
        let duration = t - self.start;
        let per = |i: usize| 1.0 / (counts[i].max(1) as f64 * duration);
        let s = self.sum.len();
        if duration <= 0.0 {
            return SpinMoments {
                mean_spin: vec![Spin::ZERO; s],
                mean_square: vec![0.0; s],
                inertia,
                rotational_dof,
                antisymmetric_stress: Spin::ZERO,
            };
        }
        SpinMoments {
            mean_spin: (0..s).map(|i| self.integral_sum[i] * per(i)).collect(),
            mean_square: (0..s).map(|i| self.integral_square[i] * per(i)).collect(),
            inertia,
            rotational_dof,
            antisymmetric_stress: Spin::ZERO,
        }
    }
}

/// The axial vector (A_yz, A_zx, A_xy) of the antisymmetric part of `tensor` (disks: A_xy).
pub(crate) fn antisymmetric_part<const D: usize>(tensor: &crate::dim::Tensor<D>) -> Spin {
    let a = |k: usize, l: usize| 0.5 * (tensor.get(k, l) - tensor.get(l, k));
    if D == 2 {
        Spin::new(0.0, 0.0, a(0, 1))
    } else {
        Spin::new(a(1, 2), a(2, 0), a(0, 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spin that jumps halfway through the window averages to the mean of its two values.
    #[test]
    fn piecewise_constant_spins_average_exactly() {
        let mut acc = SpinIntegrals::open(1, [(0, Spin::Z), (0, Spin::ZERO)], 0.0);
        acc.change(0, Spin::ZERO, Spin::Z * 3.0, 1.0);
        let m = acc.close(2.0, &[2], vec![0.5], 3);
        // Σω: 1 over [0, 1], 4 over [1, 2] -> mean per particle (1 + 4)/(2·2).
        assert_eq!(m.mean_spin[0], Spin::Z * 1.25);
        // Σ|ω|²: 1 then 10 -> 11/4.
        assert_eq!(m.mean_square[0], 2.75);
        let t = 0.5 * (2.75 - 1.25 * 1.25) / 3.0;
        assert!((m.rotational_temperature(0) - t).abs() < 1e-15);
    }
}
