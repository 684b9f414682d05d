//! Event-driven estimators (notes B.7) and homogeneity diagnostics.
//!
//! Kinetic tensor, Eq. (7), in the peculiar frame: between events the peculiar velocity of a
//! free particle is V(t₀ + s) = V₀ − a v_y s x̂, so
//! ∫₀^τ V⊗V ds = τ V₀⊗V₀ − a (x̂⊗B + B⊗x̂) + a² C x̂⊗x̂ with B = v_y τ²/2 V₀ and
//! C = v_y² τ³/3. The solver adds m τ V₀⊗V₀, m B and m C per species whenever it brings a
//! particle to the current time, so the window average is exact. Collisional tensor, Eq. (8):
//! Σ r_kl ⊗ Δp_k/(V τ) over collisions, r_kl the contact vector across the Lees–Edwards
//! boundary and Δp_k the impulse on k. Cooling power: Σ energy lost/(V τ), Eq. (10).
//!
//! Homogeneity: profiles across y of the density, the mean x-velocity (the flow profile) and
//! the temperature about the measured local mean, accumulated over snapshots, with a fitted
//! shear rate, the rms deviation of the bin densities relative to binomial noise, and an index
//! of dispersion of coarse-cell occupancies (the clustering indicator).

use crate::dim::{Dim, Dimension, Tensor, VecD, Vector};

/// Running integrals of one measurement window.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct WindowAccumulator<const D: usize>
where
    Dim<D>: Dimension,
{
    pub start: f64,
    pub kinetic: Vec<Tensor<D>>,
    pub drift: Vec<VecD<D>>,
    pub curvature: Vec<f64>,
    pub collisional: Tensor<D>,
    pub loss: f64,
    pub collisions: u64,
    /// Spin integrals, kept only for a rule with spins (empty otherwise).
    pub spin: crate::observe::SpinIntegrals,
    /// The collisional transfer of the impulses perpendicular to σ̂ (rules with spins).
    pub tangential: Tensor<D>,
}

impl<const D: usize> WindowAccumulator<D>
where
    Dim<D>: Dimension,
{
    pub fn new(species: usize) -> Self {
        Self {
            start: 0.0,
            kinetic: vec![Tensor::ZERO; species],
            drift: vec![VecD::<D>::ZERO; species],
            curvature: vec![0.0; species],
            collisional: Tensor::ZERO,
            loss: 0.0,
            collisions: 0,
            spin: Default::default(),
            tangential: Tensor::ZERO,
        }
    }

    pub fn clear(&mut self, start: f64) {
        self.start = start;
        self.kinetic.iter_mut().for_each(|t| *t = Tensor::ZERO);
        self.drift.iter_mut().for_each(|b| *b = VecD::<D>::ZERO);
        self.curvature.iter_mut().for_each(|c| *c = 0.0);
        self.collisional = Tensor::ZERO;
        self.tangential = Tensor::ZERO;
        self.loss = 0.0;
        self.collisions = 0;
    }

    /// Adds the flight of a particle of mass `m` and species `i` with peculiar velocity `v0`
    /// at its start, lab y-velocity `vy`, for a time `dt`.
    #[inline]
    pub fn flight(&mut self, i: usize, m: f64, v0: VecD<D>, vy: f64, dt: f64, sheared: bool) {
        self.kinetic[i].add_outer(m * dt, v0, v0);
        if sheared {
            let w = m * vy * dt * dt;
            self.drift[i] += v0 * (0.5 * w);
            self.curvature[i] += w * vy * dt / 3.0;
        }
    }

    /// ∫ Σ m V⊗V dt of species i over the window.
    pub fn kinetic_integral(&self, i: usize, rate: f64) -> Tensor<D> {
        let mut t = self.kinetic[i];
        let b = self.drift[i];
        for k in 0..D {
            t.0[0][k] -= rate * b[k];
            t.0[k][0] -= rate * b[k];
        }
        t.0[0][0] += rate * rate * self.curvature[i];
        t
    }
}

/// Density, flow and temperature profiles across the gradient direction y, and a clustering
/// indicator, averaged over the snapshots recorded so far.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Homogeneity {
    /// Bin centres, measured from the box centre y = L_y/2.
    pub bin_centres: Vec<f64>,
    /// Number density in each bin.
    pub density: Vec<f64>,
    /// Mass-weighted mean lab x-velocity in each bin: the measured flow profile.
    pub velocity: Vec<f64>,
    /// Temperature in each bin about the bin's own mean velocity (the local-profile
    /// temperature).
    pub temperature: Vec<f64>,
    /// Least-squares slope of `velocity` against `bin_centres`: the realised shear rate.
    pub fitted_shear_rate: f64,
    /// Root-mean-square deviation of the bin counts from N/bins, over its binomial value
    /// √(N p (1 − p)); of order 1 (below 1 in dense fluids) when homogeneous.
    pub density_deviation: f64,
    /// Variance over mean of the particle counts in coarse cells (index of dispersion): about
    /// S(0) ≤ 1 in a homogeneous fluid, well above 1 when particles cluster.
    pub clustering_index: f64,
    /// Kinetic energy of the coarse cells' mean peculiar velocities (the imposed shear profile
    /// removed), Σ_c |P_c|²/M_c, over its value d T per occupied cell for velocities without
    /// collective motion (for any masses, ⟨|Σ m V|²⟩ = d T Σ m): about 1 in a homogeneous
    /// fluid, well above 1 where a flow field (the vortices of a cooling state) has grown,
    /// which the clustering index does not see while the density stays uniform.
    pub flow_index: f64,
    /// Number of snapshots behind the averages.
    pub snapshots: usize,
}

/// Accumulates [`Homogeneity`].
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct ProfileAccumulator {
    pub bins: usize,
    pub count: Vec<f64>,
    pub mass: Vec<f64>,
    pub momentum: Vec<[f64; 3]>,
    pub energy: Vec<f64>,
    pub squared_deviation: f64,
    pub dispersion: f64,
    pub flow: f64,
    pub snapshots: usize,
    pub coarse: Vec<u32>,
    pub coarse_mass: Vec<f64>,
    pub coarse_momentum: Vec<[f64; 3]>,
    pub bin_count: Vec<u32>,
}

impl ProfileAccumulator {
    pub fn new(bins: usize) -> Self {
        Self {
            bins,
            count: vec![0.0; bins],
            mass: vec![0.0; bins],
            momentum: vec![[0.0; 3]; bins],
            energy: vec![0.0; bins],
            squared_deviation: 0.0,
            dispersion: 0.0,
            flow: 0.0,
            snapshots: 0,
            coarse: Vec::new(),
            coarse_mass: Vec::new(),
            coarse_momentum: Vec::new(),
            bin_count: vec![0; bins],
        }
    }

    pub fn clear(&mut self) {
        *self = Self::new(self.bins);
    }

    /// Adds one snapshot: lab velocities `v`, positions `r` in the box, masses per particle
    /// from `mass_of`, and the imposed shear rate (the lab flow is a (y − L_y/2) x̂).
    pub fn record<const D: usize>(
        &mut self,
        length: VecD<D>,
        r: &[VecD<D>],
        v: &[VecD<D>],
        mass_of: impl Fn(usize) -> f64,
        shear_rate: f64,
    ) where
        Dim<D>: Dimension,
    {
        let n = r.len();
        let bins = self.bins;
        let g = ((n as f64 / 8.0).powf(1.0 / D as f64).floor() as usize).clamp(1, bins.max(1));
        let cells = g.pow(D as u32);
        self.coarse.clear();
        self.coarse.resize(cells, 0);
        self.coarse_mass.clear();
        self.coarse_mass.resize(cells, 0.0);
        self.coarse_momentum.clear();
        self.coarse_momentum.resize(cells, [0.0; 3]);
        let mut energy = 0.0;
        self.bin_count.iter_mut().for_each(|c| *c = 0);
        for k in 0..n {
            let y = r[k][1] / length[1];
            let b = ((y * bins as f64).floor().max(0.0) as usize).min(bins - 1);
            let m = mass_of(k);
            self.bin_count[b] += 1;
            self.count[b] += 1.0;
            self.mass[b] += m;
            for a in 0..D {
                self.momentum[b][a] += m * v[k][a];
            }
            self.energy[b] += m * v[k].length_squared();
            let mut idx = 0;
            for a in (0..D).rev() {
                let c = ((r[k][a] / length[a] * g as f64).floor().max(0.0) as usize).min(g - 1);
                idx = idx * g + c;
            }
            self.coarse[idx] += 1;
            self.coarse_mass[idx] += m;
            let mut peculiar = v[k];
            peculiar[0] -= shear_rate * (r[k][1] - 0.5 * length[1]);
            for a in 0..D {
                self.coarse_momentum[idx][a] += m * peculiar[a];
            }
            energy += m * peculiar.length_squared();
        }
        let expected = n as f64 / bins as f64;
        let p = 1.0 / bins as f64;
        let binomial = n as f64 * p * (1.0 - p);
        if binomial > 0.0 {
            let sq: f64 = self
                .bin_count
                .iter()
                .map(|&c| (c as f64 - expected).powi(2))
                .sum::<f64>()
                / bins as f64;
            self.squared_deviation += sq / binomial;
        }
        let mean = n as f64 / cells as f64;
        let var = self
            .coarse
            .iter()
            .map(|&c| (c as f64 - mean).powi(2))
            .sum::<f64>()
            / cells as f64;
        self.dispersion += if mean > 0.0 { var / mean } else { 0.0 };
        let (mut flow, mut occupied) = (0.0, 0usize);
        for (p, &m) in self.coarse_momentum.iter().zip(&self.coarse_mass) {
            if m > 0.0 {
                flow += p.iter().map(|x| x * x).sum::<f64>() / m;
                occupied += 1;
            }
        }
        // d T per occupied cell, T from the same peculiar velocities.
        let thermal = occupied as f64 * energy / n.max(1) as f64;
        self.flow += if thermal > 0.0 { flow / thermal } else { 0.0 };
        self.snapshots += 1;
    }

    pub fn result<const D: usize>(&self, length: VecD<D>, volume: f64) -> Homogeneity
    where
        Dim<D>: Dimension,
    {
        let bins = self.bins;
        let snaps = self.snapshots.max(1) as f64;
        let h = length[1] / bins as f64;
        let bin_volume = volume / bins as f64;
        let bin_centres: Vec<f64> = (0..bins)
            .map(|b| (b as f64 + 0.5) * h - 0.5 * length[1])
            .collect();
        let density = self
            .count
            .iter()
            .map(|c| c / (snaps * bin_volume))
            .collect();
        let mut velocity = vec![0.0; bins];
        let mut temperature = vec![0.0; bins];
        for b in 0..bins {
            if self.mass[b] > 0.0 {
                velocity[b] = self.momentum[b][0] / self.mass[b];
                let p2: f64 = self.momentum[b].iter().map(|p| p * p).sum();
                temperature[b] = (self.energy[b] - p2 / self.mass[b]) / (D as f64 * self.count[b]);
            }
        }
        // Weighted least squares of u against y.
        let (mut sw, mut sy, mut su, mut syy, mut syu) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for b in 0..bins {
            let w = self.count[b];
            let y = bin_centres[b];
            sw += w;
            sy += w * y;
            su += w * velocity[b];
            syy += w * y * y;
            syu += w * y * velocity[b];
        }
        let denom = sw * syy - sy * sy;
        let fitted_shear_rate = if denom > 0.0 {
            (sw * syu - sy * su) / denom
        } else {
            0.0
        };
        Homogeneity {
            bin_centres,
            density,
            velocity,
            temperature,
            fitted_shear_rate,
            density_deviation: (self.squared_deviation / snaps).sqrt(),
            clustering_index: self.dispersion / snaps,
            flow_index: self.flow / snaps,
            snapshots: self.snapshots,
        }
    }
}
