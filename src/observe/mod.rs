//! Observables shared by every route: pressure tensor, partial temperatures, cooling rate and
//! the paper's reduced rheology.
//!
//! The pressure tensor is P = P^k + P^c (Eq. (6)) with the kinetic part of Eq. (7), estimated
//! by Eq. (11), and the collisional transfer of Eq. (8), estimated from the momentum
//! transferred at contact (Eq. (12)). Partial temperatures follow Eq. (9) and T = Σ x_i T_i;
//! the cooling rate ζ of Eq. (10) is the energy dissipated per unit volume and time over
//! (d/2) n T. The reduced quantities are the paper's Eqs. (13)-(15), in units of species 1
//! (index 0): μ = |P_xy|/(ϱ_1σ_1²a²), θ = T/(m_1σ_1²a²), Π = p/(ϱ_1σ_1²a²), p = tr P/d.
//!
//! Solvers fill one [`WindowSample`] per measurement window. [`Rheology::from_samples`] turns
//! independent windows (replicas, or blocks longer than the correlation time) into estimates,
//! forming every ratio as a ratio of averages with a jackknife error.

mod estimate;
mod spin;

pub use estimate::{
    Autocorrelation, BlockAverager, BlockLevel, Calibration, Estimate, calibration, gamma_method,
    jackknife, jackknife_series,
};

pub use spin::SpinMoments;
pub(crate) use spin::{SpinIntegrals, antisymmetric_part};

use crate::dim::{Dim, Dimension, Tensor, VecD};
use crate::error::{Error, Result};
use crate::mixture::Mixture;

/// Kinetic and collisional parts of the pressure tensor, Eq. (6).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PressureTensor<const D: usize> {
    /// P^k, Eq. (7).
    pub kinetic: Tensor<D>,
    /// P^c, Eq. (8).
    pub collisional: Tensor<D>,
}

impl<const D: usize> PressureTensor<D> {
    /// P = P^k + P^c.
    pub fn total(&self) -> Tensor<D> {
        self.kinetic + self.collisional
    }
    /// Hydrostatic pressure p = tr P/d.
    pub fn pressure(&self) -> f64 {
        self.total().trace() / D as f64
    }
    /// Shear stress P_xy.
    pub fn shear_stress(&self) -> f64 {
        self.total().get(0, 1)
    }
    /// Both parts multiplied by `factor` (for example 1/(nT) for reduced units).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            kinetic: self.kinetic.scaled(factor),
            collisional: self.collisional.scaled(factor),
        }
    }
}

/// The units of the paper's reduced quantities: species 1's mass m_1, diameter σ_1 and
/// material density ϱ_1, and the mixture's number density n and dimension.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReducedUnits {
    /// m_1.
    pub mass: f64,
    /// σ_1.
    pub diameter: f64,
    /// ϱ_1 = m_1/(v_d σ_1^d).
    pub material_density: f64,
    /// Dimension d.
    pub dimension: usize,
}

impl ReducedUnits {
    /// The units of a mixture: its species 1 (index 0).
    pub fn of<const D: usize, M: Mixture<D> + ?Sized>(mixture: &M) -> Self
    where
        Dim<D>: Dimension,
    {
        Self {
            mass: mixture.mass(0),
            diameter: mixture.diameter(0),
            material_density: mixture.material_density(0),
            dimension: D,
        }
    }
}

/// Window averages a solver measured over one stretch of time, in physical units.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WindowSample<const D: usize> {
    /// Length of the window (its weight when windows are combined).
    pub duration: f64,
    /// Mean shear rate a over the window (it floats in constant-temperature runs).
    pub shear_rate: f64,
    /// Number density n.
    pub number_density: f64,
    /// Mole fractions of the simulated population, N_i/N.
    pub mole_fractions: Vec<f64>,
    /// Time-averaged pressure tensor.
    pub pressure: PressureTensor<D>,
    /// Time-averaged partial temperatures T_i, Eq. (9).
    pub partial_temperatures: Vec<f64>,
    /// Energy dissipated in collisions per unit volume and unit time.
    pub cooling_power: f64,
    /// Per species, the averages ⟨V²⟩ and ⟨V⁴⟩ over the window's snapshots (for a_2).
    pub speed_moments: Vec<[f64; 2]>,
    /// Collisions per particle per unit time.
    pub collision_frequency: f64,
    /// Per species, the mean spin and the rotational temperature (`None` for a rule without
    /// spins).
    pub spin: Option<SpinMoments>,
}

impl<const D: usize> WindowSample<D> {
    /// Mixture temperature T = Σ x_i T_i.
    pub fn temperature(&self) -> f64 {
        self.mole_fractions
            .iter()
            .zip(&self.partial_temperatures)
            .map(|(x, t)| x * t)
            .sum()
    }

    /// Cooling rate ζ = (energy dissipated per volume and time)/((d/2) n T), Eq. (10), with T
    /// the translational temperature. For rough particles the dissipation is translational
    /// and rotational together; in their cooling state every temperature then falls at the
    /// common rate ζ (d/2) n T / E, E the translational plus rotational energy density
    /// ([`SpinMoments::rotational_temperature`]), which is what the rough cooling-state
    /// theory calls ζ. Kept in translational units so that β = −1, where spins do not
    /// couple, gives the smooth rule's ζ.
    pub fn cooling_rate(&self) -> f64 {
        self.cooling_power / (0.5 * D as f64 * self.number_density * self.temperature())
    }

    /// The window as it would be at mixture temperature `temperature`, by the similarity of
    /// hard-particle dynamics without shear: speeding every velocity up by λ = √(T′/T) runs
    /// the same collisions λ times faster, so stresses and temperatures scale by λ², the
    /// energy dissipated per volume and time by λ³, the collision frequency by λ, ⟨V²⟩ and
    /// ⟨V⁴⟩ by λ² and λ⁴, and the window lasts 1/λ as long.
    ///
    /// A freely cooling state is not stationary: over a run its temperature falls by
    /// orders of magnitude, and a ratio of averages over its raw windows (as of the cooling
    /// power and T^(3/2) for ζ*) is dominated by its first windows. Its windows, all scaled to
    /// one temperature, form the stationary series of the scaled cooling state, up to the
    /// decay within each window: ln T falls linearly in the collisions there, and a fall K
    /// across a window biases ζ* by cosh(K/4) − 1 (+0.3 % where T falls by a quarter, +3 %
    /// where it falls by 60 %). Meaningless under shear, whose rate sets a time scale of its
    /// own; a window at zero temperature is returned unchanged.
    pub fn scaled_to_temperature(&self, temperature: f64) -> WindowSample<D> {
        let own = self.temperature();
        if own <= 0.0 || own == temperature {
            return self.clone();
        }
        let l2 = temperature / own;
        let l = l2.sqrt();
        WindowSample {
            duration: self.duration / l,
            shear_rate: self.shear_rate * l,
            number_density: self.number_density,
            mole_fractions: self.mole_fractions.clone(),
            pressure: PressureTensor {
                kinetic: self.pressure.kinetic.scaled(l2),
                collisional: self.pressure.collisional.scaled(l2),
            },
            partial_temperatures: self.partial_temperatures.iter().map(|t| t * l2).collect(),
            cooling_power: self.cooling_power * l2 * l,
            speed_moments: self
                .speed_moments
                .iter()
                .map(|m| [m[0] * l2, m[1] * l2 * l2])
                .collect(),
            collision_frequency: self.collision_frequency * l,
            spin: self.spin.as_ref().map(|spin| spin.scaled(l)),
        }
    }

    /// The weighted average of several windows, weights normalised to sum 1.
    pub fn weighted_average(samples: &[(f64, &WindowSample<D>)]) -> WindowSample<D> {
        let first = samples[0].1;
        let s = first.partial_temperatures.len();
        let total: f64 = samples.iter().map(|(w, _)| w).sum();
        let mut out =
            WindowSample {
                duration: 0.0,
                shear_rate: 0.0,
                number_density: 0.0,
                mole_fractions: vec![0.0; s],
                pressure: PressureTensor::default(),
                partial_temperatures: vec![0.0; s],
                cooling_power: 0.0,
                speed_moments: vec![[0.0; 2]; first.speed_moments.len()],
                collision_frequency: 0.0,
                spin: first.spin.as_ref().map(|_| {
                    SpinMoments::weighted_average(samples.iter().filter_map(|(w, sample)| {
                        sample.spin.as_ref().map(|spin| (w / total, spin))
                    }))
                }),
            };
        for (w, sample) in samples {
            let w = w / total;
            out.duration += sample.duration;
            out.shear_rate += w * sample.shear_rate;
            out.number_density += w * sample.number_density;
            for i in 0..s {
                out.mole_fractions[i] += w * sample.mole_fractions[i];
                out.partial_temperatures[i] += w * sample.partial_temperatures[i];
            }
            for (acc, m) in out.speed_moments.iter_mut().zip(&sample.speed_moments) {
                acc[0] += w * m[0];
                acc[1] += w * m[1];
            }
            out.pressure.kinetic += sample.pressure.kinetic.scaled(w);
            out.pressure.collisional += sample.pressure.collisional.scaled(w);
            out.cooling_power += w * sample.cooling_power;
            out.collision_frequency += w * sample.collision_frequency;
        }
        out
    }
}

/// An estimator of a function of a window from a set of windows.
type WindowEstimator<'a, const D: usize> =
    dyn Fn(&dyn Fn(&WindowSample<D>) -> f64) -> Estimate + 'a;

/// The paper's rheology of one state, every field an [`Estimate`].
///
/// Fields that need a shear rate are `None` in the homogeneous cooling state.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rheology {
    /// Mean shear rate a.
    #[cfg_attr(feature = "serde", serde(with = "crate::float_text"))]
    pub shear_rate: f64,
    /// μ = |P_xy|/(ϱ_1σ_1²a²), Eq. (13).
    #[cfg_attr(feature = "serde", serde(rename = "mu"))]
    pub reduced_viscosity: Option<Estimate>,
    /// θ = T/(m_1σ_1²a²), Eq. (14).
    #[cfg_attr(feature = "serde", serde(rename = "theta"))]
    pub reduced_temperature: Option<Estimate>,
    /// Π = p/(ϱ_1σ_1²a²), Eq. (15).
    #[cfg_attr(feature = "serde", serde(rename = "pi"))]
    pub reduced_pressure: Option<Estimate>,
    /// a* = a/(n σ_1^(d−1) √(T/m_1)): the shear rate in units of a collision frequency.
    pub reduced_shear_rate: Estimate,
    /// T_1/T_2 (1 for one species).
    #[cfg_attr(feature = "serde", serde(rename = "t1_t2"))]
    pub temperature_ratio: Estimate,
    /// T_i/T per species.
    #[cfg_attr(feature = "serde", serde(rename = "t_fractions", alias = "t_over_t"))]
    pub temperature_fractions: Vec<Estimate>,
    /// p/(nT).
    #[cfg_attr(feature = "serde", serde(rename = "p_over_nt"))]
    pub compressibility: Estimate,
    /// ζ/(n σ_1^(d−1) √(T/m_1)).
    #[cfg_attr(feature = "serde", serde(rename = "zeta_reduced"))]
    pub reduced_cooling_rate: Estimate,
    /// (P_xx − P_yy)/p.
    #[cfg_attr(feature = "serde", serde(rename = "normal_stress_1"))]
    pub first_normal_stress_difference: Estimate,
    /// (P_yy − P_zz)/p, spheres only.
    #[cfg_attr(feature = "serde", serde(rename = "normal_stress_2"))]
    pub second_normal_stress_difference: Option<Estimate>,
    /// Velocity cumulant a_2 = d⟨V⁴⟩/((d+2)⟨V²⟩²) − 1 per species (`None` if not sampled).
    #[cfg_attr(feature = "serde", serde(rename = "a2"))]
    pub kurtosis: Vec<Option<Estimate>>,
    /// Steady-state energy balance −a P_xy / ((d/2) n T ζ), 1 in steady USF (Eq. (2)). For
    /// rough particles −a P_yx over the translational and rotational dissipation, P_yx
    /// being the component that does the work (`docs/model.md`).
    pub energy_balance: Option<Estimate>,
    /// T_rot,i/T_i per species for rough particles; empty for a rule without spins.
    #[cfg_attr(
        feature = "serde",
        serde(
            rename = "trot_over_ttr",
            default,
            skip_serializing_if = "Vec::is_empty"
        )
    )]
    pub rotational_temperature_ratios: Vec<Estimate>,
    /// The mean spin ⟨ω_z⟩_i per species for rough particles, about the vorticity axis ẑ
    /// (uniform shear u = a y x̂ has vorticity −a ẑ, whose half is −a/2); empty for a rule
    /// without spins.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "mean_spin", default, skip_serializing_if = "Vec::is_empty")
    )]
    pub mean_spins: Vec<Estimate>,
}

impl Rheology {
    /// Estimates from independent window samples (replicas, or blocks longer than the
    /// correlation time), each ratio a ratio of duration-weighted averages with a jackknife
    /// error. Windows of zero duration carry no weight and are left out.
    pub fn from_samples<const D: usize>(
        units: &ReducedUnits,
        samples: &[WindowSample<D>],
    ) -> Result<Self>
    where
        Dim<D>: Dimension,
    {
        let samples: Vec<&WindowSample<D>> = samples.iter().filter(|s| s.duration != 0.0).collect();
        if samples.is_empty() {
            return Err(Error::TooFewSamples {
                what: "rheology",
                needed: 1,
                found: 0,
            });
        }
        let weighted: Vec<(f64, WindowSample<D>)> =
            samples.iter().map(|s| (s.duration, (*s).clone())).collect();
        let est = |f: &dyn Fn(&WindowSample<D>) -> f64| {
            jackknife(&weighted, WindowSample::weighted_average, f)
        };
        Self::with_estimator(units, &samples, &est)
    }

    /// Estimates from consecutive windows of one or more independent runs (`series`, one
    /// per replica): each ratio a ratio of duration-weighted averages, its error from the
    /// autocorrelation of its linearised window series by the Γ-method ([`jackknife_series`]).
    /// Windows need not be longer than the correlation time, and need not be blocked.
    /// Windows of zero duration carry no weight and are left out.
    pub fn from_series<const D: usize>(
        units: &ReducedUnits,
        series: &[&[WindowSample<D>]],
    ) -> Result<Self>
    where
        Dim<D>: Dimension,
    {
        let timed = |w: &&WindowSample<D>| w.duration != 0.0;
        let all: Vec<&WindowSample<D>> =
            series.iter().flat_map(|s| s.iter()).filter(timed).collect();
        if all.is_empty() {
            return Err(Error::TooFewSamples {
                what: "rheology",
                needed: 1,
                found: 0,
            });
        }
        let weighted: Vec<Vec<(f64, WindowSample<D>)>> = series
            .iter()
            .map(|s| {
                s.iter()
                    .filter(timed)
                    .map(|w| (w.duration, w.clone()))
                    .collect()
            })
            .collect();
        let views: Vec<&[(f64, WindowSample<D>)]> = weighted.iter().map(Vec::as_slice).collect();
        let est = |f: &dyn Fn(&WindowSample<D>) -> f64| {
            jackknife_series(&views, WindowSample::weighted_average, f)
        };
        Self::with_estimator(units, &all, &est)
    }

    /// The fields from `samples` (not empty), each estimated by `est` from its function of
    /// a window.
    fn with_estimator<const D: usize>(
        units: &ReducedUnits,
        samples: &[&WindowSample<D>],
        est: &WindowEstimator<'_, D>,
    ) -> Result<Self>
    where
        Dim<D>: Dimension,
    {
        let weighted: Vec<(f64, &WindowSample<D>)> =
            samples.iter().map(|s| (s.duration, *s)).collect();
        let d = D as f64;
        let m1 = units.mass;
        let s1 = units.diameter;
        let rho1 = units.material_density;
        let frequency_unit = move |w: &WindowSample<D>| {
            w.number_density * s1.powi(D as i32 - 1) * (w.temperature() / m1).sqrt()
        };
        let mean_rate = WindowSample::weighted_average(&weighted).shear_rate;
        let sheared = mean_rate != 0.0;
        let s = samples[0].partial_temperatures.len();
        let pressure = |w: &WindowSample<D>| w.pressure.pressure();
        let reduced =
            |f: &dyn Fn(&WindowSample<D>) -> f64| -> Option<Estimate> { sheared.then(|| est(f)) };
        let spinning = samples.iter().all(|w| w.spin.is_some());
        let spin = |w: &WindowSample<D>| w.spin.clone().expect("every window has spins");
        let has_moments = samples
            .iter()
            .all(|w| w.speed_moments.len() == s && w.speed_moments.iter().all(|m| m[0] > 0.0));
        Ok(Self {
            shear_rate: mean_rate,
            reduced_viscosity: reduced(&|w| {
                w.pressure.shear_stress().abs() / (rho1 * s1 * s1 * w.shear_rate.powi(2))
            }),
            reduced_temperature: reduced(&|w| {
                w.temperature() / (m1 * s1 * s1 * w.shear_rate.powi(2))
            }),
            reduced_pressure: reduced(&|w| pressure(w) / (rho1 * s1 * s1 * w.shear_rate.powi(2))),
            reduced_shear_rate: est(&|w| w.shear_rate / frequency_unit(w)),
            temperature_ratio: if s >= 2 {
                est(&|w| w.partial_temperatures[0] / w.partial_temperatures[1])
            } else {
                Estimate::exact(1.0)
            },
            temperature_fractions: (0..s)
                .map(|i| est(&|w| w.partial_temperatures[i] / w.temperature()))
                .collect(),
            compressibility: est(&|w| pressure(w) / (w.number_density * w.temperature())),
            reduced_cooling_rate: est(&|w| w.cooling_rate() / frequency_unit(w)),
            first_normal_stress_difference: est(&|w| {
                let p = w.pressure.total();
                (p.get(0, 0) - p.get(1, 1)) / pressure(w)
            }),
            second_normal_stress_difference: (D == 3).then(|| {
                est(&|w| {
                    let p = w.pressure.total();
                    (p.get(1, 1) - p.get(2, 2)) / pressure(w)
                })
            }),
            kurtosis: (0..s)
                .map(|i| {
                    has_moments.then(|| {
                        est(&|w| {
                            let [v2, v4] = w.speed_moments[i];
                            d * v4 / ((d + 2.0) * v2 * v2) - 1.0
                        })
                    })
                })
                .collect(),
            energy_balance: reduced(&|w| {
                // Rough particles: P_yx does the work (P_ab = Σ σ σ̂_a P_b, P the impulse
                // particle 2 receives; docs/model.md); smooth ones have P symmetric.
                let work = match &w.spin {
                    // P_yx = P_xy − 2 A_xy, A from the tangential impulses alone (zero for
                    // β = −1, where this is the smooth expression bit for bit).
                    Some(spin) => w.pressure.shear_stress() - 2.0 * spin.antisymmetric_stress.z,
                    None => w.pressure.shear_stress(),
                };
                -w.shear_rate * work
                    / (0.5 * d * w.number_density * w.temperature() * w.cooling_rate())
            }),
            rotational_temperature_ratios: if spinning {
                (0..s)
                    .map(|i| {
                        est(&|w| spin(w).rotational_temperature(i) / w.partial_temperatures[i])
                    })
                    .collect()
            } else {
                Vec::new()
            },
            mean_spins: if spinning {
                (0..s).map(|i| est(&|w| spin(w).mean_spin[i].z)).collect()
            } else {
                Vec::new()
            },
        })
    }
}

impl Rheology {
    /// The same means with, field by field, the larger of the two standard errors.
    pub fn with_larger_errors(&self, other: &Rheology) -> Rheology {
        fn pick(a: Estimate, b: &Estimate) -> Estimate {
            if b.std_error > a.std_error {
                Estimate {
                    std_error: b.std_error,
                    samples: b.samples,
                    ..a
                }
            } else {
                a
            }
        }
        fn pick_opt(a: Option<Estimate>, b: &Option<Estimate>) -> Option<Estimate> {
            match (a, b) {
                (Some(a), Some(b)) => Some(pick(a, b)),
                (a, _) => a,
            }
        }
        Rheology {
            shear_rate: self.shear_rate,
            reduced_viscosity: pick_opt(self.reduced_viscosity, &other.reduced_viscosity),
            reduced_temperature: pick_opt(self.reduced_temperature, &other.reduced_temperature),
            reduced_pressure: pick_opt(self.reduced_pressure, &other.reduced_pressure),
            reduced_shear_rate: pick(self.reduced_shear_rate, &other.reduced_shear_rate),
            temperature_ratio: pick(self.temperature_ratio, &other.temperature_ratio),
            temperature_fractions: self
                .temperature_fractions
                .iter()
                .zip(&other.temperature_fractions)
                .map(|(a, b)| pick(*a, b))
                .collect(),
            compressibility: pick(self.compressibility, &other.compressibility),
            reduced_cooling_rate: pick(self.reduced_cooling_rate, &other.reduced_cooling_rate),
            first_normal_stress_difference: pick(
                self.first_normal_stress_difference,
                &other.first_normal_stress_difference,
            ),
            second_normal_stress_difference: pick_opt(
                self.second_normal_stress_difference,
                &other.second_normal_stress_difference,
            ),
            kurtosis: self
                .kurtosis
                .iter()
                .zip(&other.kurtosis)
                .map(|(a, b)| pick_opt(*a, b))
                .collect(),
            energy_balance: pick_opt(self.energy_balance, &other.energy_balance),
            rotational_temperature_ratios: self
                .rotational_temperature_ratios
                .iter()
                .zip(&other.rotational_temperature_ratios)
                .map(|(a, b)| pick(*a, b))
                .collect(),
            mean_spins: self
                .mean_spins
                .iter()
                .zip(&other.mean_spins)
                .map(|(a, b)| pick(*a, b))
                .collect(),
        }
    }
}

/// One accepted collision, as observers see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionRecord<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Time of the collision.
    pub time: f64,
    /// First particle and its species.
    pub k: usize,
    /// Second particle.
    pub l: usize,
    /// Species of k.
    pub species_k: usize,
    /// Species of l.
    pub species_l: usize,
    /// Unit vector from k to l at contact.
    pub normal: VecD<D>,
    /// Normal approach speed at contact.
    pub normal_speed: f64,
    /// Impulse magnitude along the normal.
    pub impulse: f64,
    /// Energy dissipated.
    pub energy_loss: f64,
}

/// A view of a solver's particles, without copying.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a, const D: usize>
where
    Dim<D>: Dimension,
{
    /// Simulation time.
    pub time: f64,
    /// Current shear rate.
    pub shear_rate: f64,
    /// Peculiar velocities, grouped by species.
    pub velocities: &'a [VecD<D>],
    /// Particles of species i are `species_offsets[i]..species_offsets[i + 1]`.
    pub species_offsets: &'a [usize],
    /// Positions, for solvers that have them (event-driven MD).
    pub positions: Option<&'a [VecD<D>]>,
    /// Spins in the order of `velocities`, for a rule with
    /// [`crate::collision::EnskogCollision::SPIN`] (rough particles); `None` otherwise.
    pub spins: Option<&'a [crate::collision::Spin]>,
}

impl<const D: usize> Snapshot<'_, D>
where
    Dim<D>: Dimension,
{
    /// Number of species.
    pub fn species(&self) -> usize {
        self.species_offsets.len() - 1
    }
    /// Velocities of species i.
    pub fn species_velocities(&self, i: usize) -> &[VecD<D>] {
        &self.velocities[self.species_offsets[i]..self.species_offsets[i + 1]]
    }
}

/// Hooks a driver can attach to a run. All have no-op defaults, so an observer implements
/// only what it needs and `()` observes nothing at no cost.
pub trait Observer<const D: usize>
where
    Dim<D>: Dimension,
{
    /// Called for every accepted collision during measurement.
    fn collision(&mut self, _record: &CollisionRecord<D>) {}
    /// Called at every sampling point during measurement: the end of each measurement
    /// window, with the population as it stands there.
    fn sample(&mut self, _snapshot: &Snapshot<'_, D>) {}
    /// Called with each closed measurement window, after [`Observer::sample`]: the averages
    /// the run's estimates are formed from, as the solver measured them (before a freely
    /// cooling run scales them to one temperature).
    fn window(&mut self, _window: &WindowSample<D>) {}
    /// True when the observer uses [`Observer::collision`]; solvers skip building records
    /// otherwise. Asked once per measurement window.
    fn wants_collisions(&self) -> bool {
        false
    }
}

impl<const D: usize> Observer<D> for () where Dim<D>: Dimension {}

impl<const D: usize, O: Observer<D> + ?Sized> Observer<D> for &mut O
where
    Dim<D>: Dimension,
{
    fn collision(&mut self, record: &CollisionRecord<D>) {
        (**self).collision(record)
    }
    fn sample(&mut self, snapshot: &Snapshot<'_, D>) {
        (**self).sample(snapshot)
    }
    fn window(&mut self, window: &WindowSample<D>) {
        (**self).window(window)
    }
    fn wants_collisions(&self) -> bool {
        (**self).wants_collisions()
    }
}

impl<const D: usize, A: Observer<D>, B: Observer<D>> Observer<D> for (A, B)
where
    Dim<D>: Dimension,
{
    fn collision(&mut self, record: &CollisionRecord<D>) {
        self.0.collision(record);
        self.1.collision(record);
    }
    fn sample(&mut self, snapshot: &Snapshot<'_, D>) {
        self.0.sample(snapshot);
        self.1.sample(snapshot);
    }
    fn window(&mut self, window: &WindowSample<D>) {
        self.0.window(window);
        self.1.window(window);
    }
    fn wants_collisions(&self) -> bool {
        self.0.wants_collisions() || self.1.wants_collisions()
    }
}
