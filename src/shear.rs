//! The imposed macroscopic state: uniform shear flow or the homogeneous cooling state.
//!
//! Uniform shear flow (USF) has the flow u = a y x̂ of the paper's Eq. (1). In the Lagrangian
//! frame of peculiar velocities V = v − u(r) the distribution is uniform, and a free flight
//! streams velocities exactly as V_x → V_x − a V_y t (the left side of Eq. (3), with the sign
//! corrected: see `docs/model.md`). A collision partner at contact sits at
//! r + σ_ij σ̂, so its flow velocity differs by a σ_ij σ̂_y x̂: the Enskog contact shift of
//! Eq. (4). In a periodic box of height L_y the images above move by a L_y in x: the
//! Lees–Edwards offset.
//!
//! [`HomogeneousCooling`] is the zero-shear state as a zero-sized type whose methods return
//! their input unchanged, so a cooling simulation pays nothing for the shear machinery.
//!
//! [`ShearState`] is sealed: only these two types implement it. The solvers do not stream
//! through the trait alone: ESMC integrates the kinetic pressure tensor over each free flight
//! and bounds the speeds it reaches in closed form, and MD slides its cells and its
//! Lees–Edwards images, both for the flow u = a y x̂ and nothing else. A state with another
//! flow would run with these closed forms unchanged and report wrong stresses without a
//! word, so it cannot be written outside the crate:
//!
//! ```compile_fail
//! use granular_rheology::prelude::*;
//! #[derive(Debug, Clone, Copy)]
//! struct Elongation;
//! impl ShearState<3> for Elongation {
//!     const SHEARED: bool = true;
//!     fn shear_rate(&self) -> f64 { 1.0 }
//!     fn stream(&self, v: VecD<3>, _dt: f64) -> VecD<3> { v }
//!     fn flow_velocity(&self, r: VecD<3>) -> VecD<3> { r }
//!     fn advance_offset(&self, o: f64, _dt: f64, _h: f64, _l: f64) -> f64 { o }
//!     fn scaled(&self, _f: f64) -> Self { *self }
//! }
//! ```

use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Result, check};

mod sealed {
    /// Keeps [`super::ShearState`] to the flows the solvers integrate exactly.
    pub trait Sealed {}
    impl Sealed for super::UniformShear {}
    impl Sealed for super::HomogeneousCooling {}
}

/// The imposed state a solver runs in: [`UniformShear`] or [`HomogeneousCooling`].
///
/// Sealed (see the module notes): every method here is one the solvers call, and they rely
/// on the flow being u = a y x̂ beyond what the methods say.
pub trait ShearState<const D: usize>:
    sealed::Sealed + Copy + Send + Sync + core::fmt::Debug
where
    Dim<D>: Dimension,
{
    /// False for the homogeneous cooling state, so solvers can drop shear work at compile
    /// time.
    const SHEARED: bool;

    /// The shear rate a of u = a y x̂ (0 in the cooling state).
    fn shear_rate(&self) -> f64;

    /// Exact free streaming of a peculiar velocity over a time `dt`:
    /// V_x → V_x − a V_y dt, other components unchanged.
    fn stream(&self, v: VecD<D>, dt: f64) -> VecD<D>;

    /// The flow velocity u(r) = a y x̂.
    fn flow_velocity(&self, r: VecD<D>) -> VecD<D>;

    /// The peculiar velocity V = v − u(r).
    fn peculiar(&self, r: VecD<D>, v: VecD<D>) -> VecD<D> {
        v - self.flow_velocity(r)
    }

    /// Advances a Lees–Edwards offset by `dt` in a box of height `height` and length
    /// `length` along x, and wraps it into [0, length). Offsets are advanced
    /// incrementally and wrapped every time so they do not lose precision over long runs.
    fn advance_offset(&self, offset: f64, dt: f64, height: f64, length: f64) -> f64;

    /// The same state with the shear rate multiplied by `factor`: the velocity rescaling
    /// V → λV, a → λa that leaves the hard-sphere dynamics invariant up to a change of time
    /// unit.
    fn scaled(&self, factor: f64) -> Self;
}

/// Uniform shear flow at rate a, u = a y x̂ (Eq. (1)).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "UniformShearFields")
)]
pub struct UniformShear {
    rate: f64,
}

/// What a serialised [`UniformShear`] holds, checked by [`UniformShear::new`] when read.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct UniformShearFields {
    rate: f64,
}

#[cfg(feature = "serde")]
impl TryFrom<UniformShearFields> for UniformShear {
    type Error = crate::error::Error;
    fn try_from(fields: UniformShearFields) -> Result<Self> {
        Self::new(fields.rate)
    }
}

impl UniformShear {
    /// Unit shear rate, a = 1: the time unit of the paper's reduced quantities.
    pub const UNIT: Self = Self { rate: 1.0 };

    /// Uniform shear at rate `rate`; any finite value, 0 included (for the cooling state
    /// without cost use [`HomogeneousCooling`]).
    pub fn new(rate: f64) -> Result<Self> {
        check("shear_rate", rate, true, "a finite shear rate")?;
        Ok(Self { rate })
    }
}

impl<const D: usize> ShearState<D> for UniformShear
where
    Dim<D>: Dimension,
{
    const SHEARED: bool = true;

    #[inline]
    fn shear_rate(&self) -> f64 {
        self.rate
    }
    #[inline]
    fn stream(&self, mut v: VecD<D>, dt: f64) -> VecD<D> {
        v[0] -= self.rate * v[1] * dt;
        v
    }
    #[inline]
    fn flow_velocity(&self, r: VecD<D>) -> VecD<D> {
        VecD::<D>::UNIT_X * (self.rate * r.y())
    }
    #[inline]
    fn advance_offset(&self, offset: f64, dt: f64, height: f64, length: f64) -> f64 {
        (offset + self.rate * height * dt).rem_euclid(length)
    }
    #[inline]
    fn scaled(&self, factor: f64) -> Self {
        Self {
            rate: self.rate * factor,
        }
    }
}

/// The homogeneous cooling state: no shear, and no cost for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HomogeneousCooling;

impl<const D: usize> ShearState<D> for HomogeneousCooling
where
    Dim<D>: Dimension,
{
    const SHEARED: bool = false;

    #[inline]
    fn shear_rate(&self) -> f64 {
        0.0
    }
    #[inline]
    fn stream(&self, v: VecD<D>, _dt: f64) -> VecD<D> {
        v
    }
    #[inline]
    fn flow_velocity(&self, _r: VecD<D>) -> VecD<D> {
        VecD::<D>::ZERO
    }
    #[inline]
    fn peculiar(&self, _r: VecD<D>, v: VecD<D>) -> VecD<D> {
        v
    }
    #[inline]
    fn advance_offset(&self, offset: f64, _dt: f64, _height: f64, _length: f64) -> f64 {
        offset
    }
    #[inline]
    fn scaled(&self, _factor: f64) -> Self {
        *self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn streaming_is_exact_and_composes() {
        let shear = UniformShear::new(0.7).unwrap();
        let v = DVec3::new(0.3, -1.2, 0.5);
        let once = ShearState::<3>::stream(&shear, v, 2.5);
        let twice = ShearState::<3>::stream(&shear, ShearState::<3>::stream(&shear, v, 1.0), 1.5);
        assert_eq!(once, DVec3::new(0.3 + 0.7 * 1.2 * 2.5, -1.2, 0.5));
        assert!((once - twice).length() < 1e-15);
    }

    #[test]
    fn offset_wraps_without_drift() {
        let shear = UniformShear::new(1.0).unwrap();
        let (height, length) = (10.0, 7.0);
        let mut offset = 0.0;
        let dt = 0.001;
        let steps = 1_000_000;
        for _ in 0..steps {
            offset = ShearState::<2>::advance_offset(&shear, offset, dt, height, length);
            assert!((0.0..length).contains(&offset));
        }
        let exact = (height * dt * steps as f64).rem_euclid(length);
        assert!((offset - exact).abs() < 1e-8, "{offset} vs {exact}");
    }

    #[test]
    fn cooling_state_is_inert() {
        let v = DVec3::new(1.0, 2.0, 3.0);
        assert_eq!(ShearState::<3>::stream(&HomogeneousCooling, v, 5.0), v);
        assert_eq!(
            ShearState::<3>::flow_velocity(&HomogeneousCooling, DVec3::Y),
            DVec3::ZERO
        );
        assert_eq!(core::mem::size_of::<HomogeneousCooling>(), 0);
    }

    #[test]
    fn non_finite_rate_is_rejected() {
        assert!(UniformShear::new(f64::NAN).is_err());
        assert!(UniformShear::new(f64::INFINITY).is_err());
    }
}
