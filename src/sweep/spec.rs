//! What a sweep is: the state points, the methods with their settings, and the tasks they
//! make together, each with its index, key and seed.

use std::collections::HashSet;

use super::fingerprint::{fnv1a_128, splitmix64};
use crate::dim::{Dim, Dimension};
use crate::error::{Error, Result};
use crate::mixture::DiscreteMixture;
pub use crate::point::{EsmcSettings, MdSettings, Method, MethodSettings, RunSettings};
use crate::point::{MixtureSpec, PairValue, PointSpec};

/// One state point of a binary mixture under uniform shear flow (or, at zero shear rate, in
/// the homogeneous cooling state). Species 1 (index 0) sets the reduced units.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "PointFields", from = "PointFields")]
pub struct StatePoint {
    /// Dimension d: 2 (disks) or 3 (spheres).
    pub dimension: usize,
    /// Packing fraction φ.
    pub packing_fraction: f64,
    /// Restitution coefficients [α_11, α_22, α_12].
    pub restitution: [f64; 3],
    /// m_1/m_2.
    pub mass_ratio: f64,
    /// σ_1/σ_2.
    pub size_ratio: f64,
    /// Mole fraction x_1.
    pub mole_fraction: f64,
    /// Shear rate a; 0 gives the homogeneous cooling state.
    pub shear_rate: f64,
    /// The Boltzmann (dilute) limit: χ_ij = 1, no collisional transfer.
    pub boltzmann: bool,
}

/// A [`StatePoint`] as the sweep files spell it: flat, with one field per α_ij.
#[derive(serde::Serialize, serde::Deserialize)]
struct PointFields {
    dim: usize,
    phi: f64,
    alpha11: f64,
    alpha22: f64,
    alpha12: f64,
    mass_ratio: f64,
    size_ratio: f64,
    x1: f64,
    shear_rate: f64,
    boltzmann: bool,
}

impl From<StatePoint> for PointFields {
    fn from(p: StatePoint) -> Self {
        let [alpha11, alpha22, alpha12] = p.restitution;
        Self {
            dim: p.dimension,
            phi: p.packing_fraction,
            alpha11,
            alpha22,
            alpha12,
            mass_ratio: p.mass_ratio,
            size_ratio: p.size_ratio,
            x1: p.mole_fraction,
            shear_rate: p.shear_rate,
            boltzmann: p.boltzmann,
        }
    }
}

impl From<PointFields> for StatePoint {
    fn from(p: PointFields) -> Self {
        Self {
            dimension: p.dim,
            packing_fraction: p.phi,
            restitution: [p.alpha11, p.alpha22, p.alpha12],
            mass_ratio: p.mass_ratio,
            size_ratio: p.size_ratio,
            mole_fraction: p.x1,
            shear_rate: p.shear_rate,
            boltzmann: p.boltzmann,
        }
    }
}

impl StatePoint {
    /// The paper's defaults in `dimension` d: φ = 0.1, α = 0.9, m_1/m_2 = 1, σ_1/σ_2 = 1,
    /// x_1 = 1/2, a = 1, Enskog contact values.
    pub fn new(dimension: usize) -> Self {
        Self {
            dimension,
            packing_fraction: 0.1,
            restitution: [0.9; 3],
            mass_ratio: 1.0,
            size_ratio: 1.0,
            mole_fraction: 0.5,
            shear_rate: 1.0,
            boltzmann: false,
        }
    }
    /// Sets φ.
    pub fn packing_fraction(mut self, phi: f64) -> Self {
        self.packing_fraction = phi;
        self
    }
    /// Sets every α_ij to `alpha`.
    pub fn restitution(mut self, alpha: f64) -> Self {
        self.restitution = [alpha; 3];
        self
    }
    /// Sets α_11, α_22 and α_12.
    pub fn pair_restitution(mut self, alpha_11: f64, alpha_22: f64, alpha_12: f64) -> Self {
        self.restitution = [alpha_11, alpha_22, alpha_12];
        self
    }
    /// Sets m_1/m_2.
    pub fn mass_ratio(mut self, ratio: f64) -> Self {
        self.mass_ratio = ratio;
        self
    }
    /// Sets σ_1/σ_2.
    pub fn size_ratio(mut self, ratio: f64) -> Self {
        self.size_ratio = ratio;
        self
    }
    /// Sets x_1.
    pub fn mole_fraction(mut self, x1: f64) -> Self {
        self.mole_fraction = x1;
        self
    }
    /// Sets the shear rate (0: homogeneous cooling state).
    pub fn shear_rate(mut self, a: f64) -> Self {
        self.shear_rate = a;
        self
    }
    /// Sets the Boltzmann flag.
    pub fn boltzmann(mut self, dilute: bool) -> Self {
        self.boltzmann = dilute;
        self
    }

    /// The point's key, e.g. `d=2|phi=0.05|alpha=0.9/0.9/0.9|m1/m2=4.0|s1/s2=1.0|x1=0.5|a=1.0|enskog`.
    /// Floats are in shortest round-trip form, so different points have different keys.
    pub fn key(&self) -> String {
        let [a11, a22, a12] = self.restitution;
        format!(
            "d={}|phi={:?}|alpha={a11:?}/{a22:?}/{a12:?}|m1/m2={:?}|s1/s2={:?}|x1={:?}|a={:?}|{}",
            self.dimension,
            self.packing_fraction,
            self.mass_ratio,
            self.size_ratio,
            self.mole_fraction,
            self.shear_rate,
            if self.boltzmann {
                "boltzmann"
            } else {
                "enskog"
            }
        )
    }

    /// The point as a [`PointSpec`] of the one-point call: species 1 with m_1 = σ_1 = 1.
    pub fn spec(&self) -> PointSpec {
        let [a11, a22, a12] = self.restitution;
        let mut mixture = MixtureSpec::binary(
            self.mass_ratio,
            self.size_ratio,
            self.mole_fraction,
            a11,
            self.packing_fraction,
        );
        mixture.alpha_pairs = vec![
            PairValue {
                i: 2,
                j: 2,
                value: a22,
            },
            PairValue {
                i: 1,
                j: 2,
                value: a12,
            },
        ];
        mixture.boltzmann = self.boltzmann;
        PointSpec {
            dimension: self.dimension,
            mixture,
            shear_rate: self.shear_rate,
            rough: None,
        }
    }

    /// The mixture of this point (dimension `D` must equal [`StatePoint::dimension`]), with
    /// m_1 = σ_1 = 1.
    pub fn mixture<const D: usize>(&self) -> Result<DiscreteMixture<D>>
    where
        Dim<D>: Dimension,
    {
        let [a11, a22, a12] = self.restitution;
        let mut b = DiscreteMixture::<D>::binary()
            .mass_ratio(self.mass_ratio)
            .size_ratio(self.size_ratio)
            .mole_fraction(self.mole_fraction)
            .restitution_11(a11)
            .restitution_22(a22)
            .restitution_12(a12)
            .packing_fraction(self.packing_fraction);
        if self.boltzmann {
            b = b.boltzmann();
        }
        b.build()
    }
}

/// A method of a sweep: a label (unique in the sweep, part of every key) and its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSpec {
    /// The label; by default the method's name. Give two runs of one method (say ESMC at two
    /// particle numbers) different labels.
    pub label: String,
    /// The method and its settings.
    pub settings: MethodSettings,
}

impl MethodSpec {
    /// ESMC with `settings`, labelled `esmc`.
    pub fn esmc(settings: EsmcSettings) -> Self {
        Self::from(MethodSettings::Esmc(settings))
    }
    /// Event-driven MD with `settings`, labelled `md`.
    pub fn md(settings: MdSettings) -> Self {
        Self::from(MethodSettings::Md(settings))
    }
    /// Grad's dilute theory, labelled `grad`.
    pub fn grad() -> Self {
        Self::from(MethodSettings::Grad)
    }
    /// Navier–Stokes Enskog theory, labelled `navier-stokes`.
    pub fn navier_stokes() -> Self {
        Self::from(MethodSettings::NavierStokes)
    }
    /// Grad's solution of the Enskog equation, labelled `enskog-grad`.
    pub fn enskog_grad() -> Self {
        Self::from(MethodSettings::EnskogGrad)
    }
    /// Replaces the label.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
}

impl From<MethodSettings> for MethodSpec {
    fn from(settings: MethodSettings) -> Self {
        Self {
            label: settings.method().name().to_string(),
            settings,
        }
    }
}

/// One task of a sweep: a state point by one method.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepTask {
    /// Index in the sweep: `method * points + point`.
    pub index: usize,
    /// Index of the state point.
    pub point_index: usize,
    /// Index of the method.
    pub method_index: usize,
    /// The task's key ([`Sweep::task_key`]).
    pub key: String,
    /// The task's seed ([`Sweep::task_seed`]).
    pub seed: u64,
}

/// A sweep description: state points times methods, and one seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The sweep seed every task seed derives from.
    pub seed: u64,
    /// The state points.
    pub points: Vec<StatePoint>,
    /// The methods.
    pub methods: Vec<MethodSpec>,
}

impl Sweep {
    /// An empty sweep with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            points: Vec::new(),
            methods: Vec::new(),
        }
    }
    /// Adds a state point.
    pub fn point(mut self, point: StatePoint) -> Self {
        self.points.push(point);
        self
    }
    /// Adds state points.
    pub fn points(mut self, points: impl IntoIterator<Item = StatePoint>) -> Self {
        self.points.extend(points);
        self
    }
    /// Adds a method.
    pub fn method(mut self, method: impl Into<MethodSpec>) -> Self {
        self.methods.push(method.into());
        self
    }

    /// Number of tasks, points × methods.
    pub fn len(&self) -> usize {
        self.points.len() * self.methods.len()
    }
    /// True when there is nothing to run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks the description: at least one point and one method, dimensions 2 or 3, no
    /// repeated point, no repeated method label.
    pub fn validate(&self) -> Result<()> {
        if self.is_empty() {
            return Err(Error::InvalidSweep {
                reason: "a sweep needs at least one state point and one method".into(),
            });
        }
        let mut keys = HashSet::new();
        for (i, p) in self.points.iter().enumerate() {
            if p.dimension != 2 && p.dimension != 3 {
                return Err(Error::OutOfRange {
                    name: "dimension",
                    value: p.dimension as f64,
                    expected: "2 (disks) or 3 (spheres)",
                });
            }
            if !keys.insert(p.key()) {
                return Err(Error::InvalidSweep {
                    reason: format!("state point {i} ({}) appears twice", p.key()),
                });
            }
        }
        let mut labels = HashSet::new();
        for m in &self.methods {
            if m.label.is_empty() || m.label.contains('|') {
                return Err(Error::InvalidSweep {
                    reason: format!("method label '{}' is empty or contains '|'", m.label),
                });
            }
            if !labels.insert(&m.label) {
                return Err(Error::InvalidSweep {
                    reason: format!(
                        "method label '{}' appears twice; give each method its own label",
                        m.label
                    ),
                });
            }
        }
        Ok(())
    }

    /// The key of a task: `LABEL|` followed by the point's [`StatePoint::key`].
    pub fn task_key(&self, point_index: usize, method_index: usize) -> String {
        format!(
            "{}|{}",
            self.methods[method_index].label,
            self.points[point_index].key()
        )
    }

    /// The seed of the task with `key`: the sweep seed and the key, hashed. It depends on
    /// nothing else, so a point keeps its seed when the sweep around it changes.
    pub fn task_seed(&self, key: &str) -> u64 {
        let h = fnv1a_128(format!("{}|{key}", self.seed).as_bytes());
        splitmix64((h as u64) ^ ((h >> 64) as u64))
    }

    /// The task with `index` (method-major), or `None` past the end.
    pub fn task(&self, index: usize) -> Option<SweepTask> {
        if index >= self.len() {
            return None;
        }
        let point_index = index % self.points.len();
        let method_index = index / self.points.len();
        let key = self.task_key(point_index, method_index);
        Some(SweepTask {
            index,
            point_index,
            method_index,
            seed: self.task_seed(&key),
            key,
        })
    }

    /// Every task, in index order.
    pub fn tasks(&self) -> Vec<SweepTask> {
        (0..self.len()).filter_map(|i| self.task(i)).collect()
    }
}
