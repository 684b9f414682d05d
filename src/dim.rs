//! Spatial dimension: disks (`D = 2`) and spheres (`D = 3`) from one source.
//!
//! Every model in the crate is generic over `const D: usize` and carries the bound
//! `Dim<D>: Dimension`. The two `impl Dimension` blocks below are the only place where
//! per-dimension constants live: the solid angle S_d, the particle volume factor v_d, the
//! total cross-section factor, the contact-value coefficients of the paper's Eqs. (16)-(17),
//! and the exact uniform samplers of the unit circle and sphere.
//!
//! For a concrete dimension [`VecD<2>`] *is* [`glam::DVec2`] and [`VecD<3>`] *is*
//! [`glam::DVec3`], so users keep the whole glam API.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign};

use glam::{DVec2, DVec3};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::esmc::sampling::Samplers;

/// Zero-sized marker for the spatial dimension `D`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Dim<const D: usize>;

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Dim<2> {}
    impl Sealed for super::Dim<3> {}
}

/// The vector operations the algorithms need, implemented by `DVec2` and `DVec3`.
///
/// Grows only when an algorithm needs a method; for anything else use glam directly on a
/// concrete dimension.
pub trait Vector:
    Copy
    + Debug
    + Default
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
    + Index<usize, Output = f64>
    + IndexMut<usize>
{
    /// Number of components.
    const DIM: usize;
    /// The zero vector.
    const ZERO: Self;
    /// The unit vector along x, the flow direction of uniform shear flow.
    const UNIT_X: Self;
    /// The unit vector along y, the velocity-gradient direction.
    const UNIT_Y: Self;

    /// Builds a vector from its components.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Scalar product.
    fn dot(self, other: Self) -> f64;
    /// Squared Euclidean length.
    fn length_squared(self) -> f64;
    /// Euclidean length.
    fn length(self) -> f64 {
        self.length_squared().sqrt()
    }
    /// Component along the flow direction x.
    fn x(self) -> f64 {
        self[0]
    }
    /// Component along the gradient direction y.
    fn y(self) -> f64 {
        self[1]
    }
    /// True when every component is finite.
    fn is_finite(self) -> bool;
}

impl Vector for DVec2 {
    const DIM: usize = 2;
    const ZERO: Self = DVec2::ZERO;
    const UNIT_X: Self = DVec2::X;
    const UNIT_Y: Self = DVec2::Y;

    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        DVec2::new(f(0), f(1))
    }
    #[inline]
    fn dot(self, other: Self) -> f64 {
        DVec2::dot(self, other)
    }
    #[inline]
    fn length_squared(self) -> f64 {
        DVec2::length_squared(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        DVec2::is_finite(self)
    }
}

impl Vector for DVec3 {
    const DIM: usize = 3;
    const ZERO: Self = DVec3::ZERO;
    const UNIT_X: Self = DVec3::X;
    const UNIT_Y: Self = DVec3::Y;

    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        DVec3::new(f(0), f(1), f(2))
    }
    #[inline]
    fn dot(self, other: Self) -> f64 {
        DVec3::dot(self, other)
    }
    #[inline]
    fn length_squared(self) -> f64 {
        DVec3::length_squared(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        DVec3::is_finite(self)
    }
}

/// A supported spatial dimension: implemented for `Dim<2>` (disks) and `Dim<3>` (spheres)
/// only.
///
/// The direction laws of the collisions in ESMC are those of its supertrait [`Samplers`].
#[diagnostic::on_unimplemented(
    message = "`{Self}` is not a supported dimension: use 2 (disks) or 3 (spheres)",
    label = "only `Dim<2>` and `Dim<3>` implement `Dimension`"
)]
pub trait Dimension: sealed::Sealed + Samplers + Copy + Debug + Send + Sync + 'static {
    /// The dimension d.
    const D: usize;
    /// Area of the unit sphere S_d = ∫ dσ̂: 2π for the circle, 4π for the sphere.
    const SOLID_ANGLE: f64;
    /// Particle volume v_d σ^d of a particle of diameter σ: π/4 for disks, π/6 for spheres.
    const VOLUME_FACTOR: f64;
    /// Total cross-section σ̃ = factor · σ^(d−1) used in the mean free path: 2σ for disks,
    /// πσ² for spheres (the paper's note under Eq. (11)).
    const CROSS_SECTION_FACTOR: f64;
    /// Coefficient of the linear term of the contact value, Eq. (16) for disks (9/16) and
    /// Eq. (17) for spheres (3/2).
    const CONTACT_LINEAR: f64;
    /// Coefficient of the quadratic term of the contact value: 0 for disks, 1/2 for spheres.
    const CONTACT_QUADRATIC: f64;
    /// Random close packing of equal particles, the largest packing fraction for which the
    /// fluid contact values are accepted: 0.82 for disks, 0.64 for spheres.
    const RANDOM_CLOSE_PACKING: f64;
    /// Human-readable name of the particle shape.
    const PARTICLE: &'static str;
    /// The vector type: `DVec2` or `DVec3`.
    #[cfg(not(feature = "serde"))]
    type Vector: Vector;
    /// The vector type: `DVec2` or `DVec3`, serialised by glam as a tuple of its components.
    #[cfg(feature = "serde")]
    type Vector: Vector + serde::Serialize + serde::de::DeserializeOwned;

    /// A unit vector uniformly distributed on the circle or sphere (exact, no bias).
    fn random_unit<R: Rng + ?Sized>(rng: &mut R) -> Self::Vector;

    /// ∫ dσ̂ (σ̂_x σ̂_y)⁺, the shear-plane moment of the uniform-shear contact shift: 1 for
    /// the circle, 4/3 for the sphere. The shift −a σ σ̂_x σ̂_y of the approach speed is
    /// bounded by |a| σ (−sgn(a) σ̂_x σ̂_y)⁺, whose integral over directions is |a| σ times it.
    const SHEAR_MOMENT: f64;

    /// A vector of independent standard normal components.
    fn random_gaussian<R: Rng + ?Sized>(rng: &mut R) -> Self::Vector {
        Self::Vector::from_fn(|_| rng.sample(StandardNormal))
    }

    /// Angular moment ∫ dσ̂ Θ(σ̂·ĝ) (σ̂·ĝ)^k = π^((d−1)/2) Γ((k+1)/2) / Γ((k+d)/2).
    fn hemisphere_moment(k: u32) -> f64;
}

/// Uniform in [-1, 1).
#[inline]
pub(crate) fn symmetric_unit<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    2.0 * rng.random::<f64>() - 1.0
}

impl Dimension for Dim<2> {
    const D: usize = 2;
    const SOLID_ANGLE: f64 = 2.0 * core::f64::consts::PI;
    const VOLUME_FACTOR: f64 = core::f64::consts::FRAC_PI_4;
    const CROSS_SECTION_FACTOR: f64 = 2.0;
    const CONTACT_LINEAR: f64 = 9.0 / 16.0;
    const CONTACT_QUADRATIC: f64 = 0.0;
    const RANDOM_CLOSE_PACKING: f64 = 0.82;
    const PARTICLE: &'static str = "disks";
    type Vector = DVec2;

    /// Rejection from the square: for (u, v) uniform in the unit disk the vector
    /// ((u² − v²)/s, 2uv/s), s = u² + v², has twice the angle of (u, v) and so is uniform on
    /// the circle without trigonometry.
    #[inline]
    fn random_unit<R: Rng + ?Sized>(rng: &mut R) -> DVec2 {
        loop {
            let u = symmetric_unit(rng);
            let v = symmetric_unit(rng);
            let s = u * u + v * v;
            if s < 1.0 && s > 1e-300 {
                let inverse = 1.0 / s;
                return DVec2::new((u * u - v * v) * inverse, 2.0 * u * v * inverse);
            }
        }
    }

    /// ∫ dφ (cos φ sin φ)⁺ = ½ ∫ (sin 2φ)⁺ dφ = 1.
    const SHEAR_MOMENT: f64 = 1.0;

    fn hemisphere_moment(k: u32) -> f64 {
        // I_k = ∫ cos^k over a half circle obeys I_k = (k − 1)/k · I_(k−2), I_0 = π, I_1 = 2.
        let mut moment = if k.is_multiple_of(2) {
            core::f64::consts::PI
        } else {
            2.0
        };
        let mut j = 2 + k % 2;
        while j <= k {
            moment *= (j as f64 - 1.0) / j as f64;
            j += 2;
        }
        moment
    }
}

impl Dimension for Dim<3> {
    const D: usize = 3;
    const SOLID_ANGLE: f64 = 4.0 * core::f64::consts::PI;
    const VOLUME_FACTOR: f64 = core::f64::consts::PI / 6.0;
    const CROSS_SECTION_FACTOR: f64 = core::f64::consts::PI;
    const CONTACT_LINEAR: f64 = 1.5;
    const CONTACT_QUADRATIC: f64 = 0.5;
    const RANDOM_CLOSE_PACKING: f64 = 0.64;
    const PARTICLE: &'static str = "spheres";
    type Vector = DVec3;

    /// Marsaglia (Ann. Math. Stat. 43, 645, 1972): (u, v) uniform in the unit disk gives
    /// (2u√(1−s), 2v√(1−s), 1 − 2s), uniform on the sphere.
    #[inline]
    fn random_unit<R: Rng + ?Sized>(rng: &mut R) -> DVec3 {
        loop {
            let u = symmetric_unit(rng);
            let v = symmetric_unit(rng);
            let s = u * u + v * v;
            if s < 1.0 {
                let root = 2.0 * (1.0 - s).sqrt();
                return DVec3::new(u * root, v * root, 1.0 - 2.0 * s);
            }
        }
    }

    /// ∫ dΩ (σ̂_x σ̂_y)⁺ = ∫ sin³θ dθ · ½ ∫ (sin 2φ)⁺ dφ = 4/3 · 1.
    const SHEAR_MOMENT: f64 = 4.0 / 3.0;

    fn hemisphere_moment(k: u32) -> f64 {
        // π^(1) Γ((k+1)/2)/Γ((k+3)/2) = π · 2/(k+1).
        core::f64::consts::PI * 2.0 / (k as f64 + 1.0)
    }
}

/// The vector type of dimension `D`: `DVec2` or `DVec3`.
pub type VecD<const D: usize> = <Dim<D> as Dimension>::Vector;

/// A D×D tensor: pressure tensors and outer products.
///
/// With the `serde` feature it serialises as a tuple of D rows, each a tuple of D components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tensor<const D: usize>(pub [[f64; D]; D]);

#[cfg(feature = "serde")]
impl<const D: usize> serde::Serialize for Tensor<D> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut rows = serializer.serialize_tuple(D)?;
        for row in &self.0 {
            rows.serialize_element(&crate::serde_arrays::Ref(row))?;
        }
        rows.end()
    }
}

#[cfg(feature = "serde")]
impl<'de, const D: usize> serde::Deserialize<'de> for Tensor<D> {
    fn deserialize<De: serde::Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        use crate::serde_arrays::Owned;
        let Owned(rows) = Owned::<Owned<f64, D>, D>::deserialize(deserializer)?;
        Ok(Tensor(rows.map(|row| row.0)))
    }
}

impl<const D: usize> Default for Tensor<D> {
    fn default() -> Self {
        Self::ZERO
    }
}

impl<const D: usize> Tensor<D> {
    /// The zero tensor.
    pub const ZERO: Self = Tensor([[0.0; D]; D]);

    /// The identity tensor.
    pub fn identity() -> Self {
        let mut t = Self::ZERO;
        for k in 0..D {
            t.0[k][k] = 1.0;
        }
        t
    }

    /// Component (k, l).
    #[inline]
    pub fn get(&self, k: usize, l: usize) -> f64 {
        self.0[k][l]
    }

    /// Trace.
    pub fn trace(&self) -> f64 {
        (0..D).map(|k| self.0[k][k]).sum()
    }

    /// Every component multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let mut t = *self;
        t.0.iter_mut().flatten().for_each(|c| *c *= factor);
        t
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        let mut t = Self::ZERO;
        for k in 0..D {
            for l in 0..D {
                t.0[k][l] = self.0[l][k];
            }
        }
        t
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|c| c.is_finite())
    }

    /// Components as nested `Vec`s, for serialisation.
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        self.0.iter().map(|row| row.to_vec()).collect()
    }
}

impl<const D: usize> Tensor<D>
where
    Dim<D>: Dimension,
{
    /// Outer product a ⊗ b.
    #[inline]
    pub fn outer(a: VecD<D>, b: VecD<D>) -> Self {
        let mut t = Self::ZERO;
        for k in 0..D {
            for l in 0..D {
                t.0[k][l] = a[k] * b[l];
            }
        }
        t
    }

    /// Adds `weight · a ⊗ b` in place, the accumulation step of every tensor estimator.
    #[inline]
    pub fn add_outer(&mut self, weight: f64, a: VecD<D>, b: VecD<D>) {
        for k in 0..D {
            let wa = weight * a[k];
            for l in 0..D {
                self.0[k][l] += wa * b[l];
            }
        }
    }
}

impl<const D: usize> Add for Tensor<D> {
    type Output = Self;
    fn add(mut self, rhs: Self) -> Self {
        self += rhs;
        self
    }
}

impl<const D: usize> AddAssign for Tensor<D> {
    fn add_assign(&mut self, rhs: Self) {
        for k in 0..D {
            for l in 0..D {
                self.0[k][l] += rhs.0[k][l];
            }
        }
    }
}

impl<const D: usize> Sub for Tensor<D> {
    type Output = Self;
    fn sub(mut self, rhs: Self) -> Self {
        for k in 0..D {
            for l in 0..D {
                self.0[k][l] -= rhs.0[k][l];
            }
        }
        self
    }
}

impl<const D: usize> Mul<f64> for Tensor<D> {
    type Output = Self;
    fn mul(self, rhs: f64) -> Self {
        self.scaled(rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hemisphere_moments_match_closed_forms() {
        use core::f64::consts::PI;
        // B_1 and B_3 from the notes: B_2d = 2, C_2d = 4/3, B_3d = π, C_3d = π/2.
        assert_relative_eq!(Dim::<2>::hemisphere_moment(1), 2.0, epsilon = 1e-14);
        assert_relative_eq!(Dim::<2>::hemisphere_moment(3), 4.0 / 3.0, epsilon = 1e-14);
        assert_relative_eq!(Dim::<3>::hemisphere_moment(1), PI, epsilon = 1e-14);
        assert_relative_eq!(Dim::<3>::hemisphere_moment(3), PI / 2.0, epsilon = 1e-14);
        // k = 0 is half the solid angle, k = 2 is S_d/(2d).
        assert_relative_eq!(Dim::<2>::hemisphere_moment(0), PI, epsilon = 1e-14);
        assert_relative_eq!(Dim::<3>::hemisphere_moment(0), 2.0 * PI, epsilon = 1e-14);
        assert_relative_eq!(Dim::<2>::hemisphere_moment(2), PI / 2.0, epsilon = 1e-14);
        assert_relative_eq!(
            Dim::<3>::hemisphere_moment(2),
            2.0 * PI / 3.0,
            epsilon = 1e-14
        );
    }

    #[test]
    fn outer_product_and_trace() {
        let t = Tensor::<3>::outer(DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0));
        assert_eq!(t.get(0, 1), 5.0);
        assert_eq!(t.get(2, 0), 12.0);
        assert_eq!(t.trace(), 4.0 + 10.0 + 18.0);
        assert_eq!(t.transpose().get(1, 0), 5.0);
    }
}
