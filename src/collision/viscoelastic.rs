//! Viscoelastic spheres: a normal restitution that falls with the impact speed.
//!
//! Hertzian contact with a viscous damping of the deformation rate gives, to leading order in
//! the impact speed, e(g_n) = 1 − c g_n^(1/5) (Brilliantov, Spahn, Hertzsch and Pöschel,
//! Phys. Rev. E 53, 5382 (1996); Schwager and Pöschel, Phys. Rev. E 57, 650 (1998), who give
//! the higher orders). The coefficient c ∝ (damping) × (stiffness/reduced mass)^(2/5) carries
//! the material; this rule takes it as given, per pair of species, in units of
//! (speed)^(−1/5). The leading order turns negative at g_n = c^(−5), so e is clipped to
//! [`Viscoelastic::floor`], 0 by default (a perfectly plastic impact).
//!
//! Slow collisions are nearly elastic: a cooling gas of viscoelastic particles cools ever
//! more slowly, T(t) ∝ t^(−5/3) instead of Haff's t^(−2), and a sheared one has a steady
//! state where the heating balances a cooling that grows with T.

use crate::collision::{CollisionOutcome, EnskogCollision, normal_collision};
use crate::dim::{Dim, Dimension, VecD};
use crate::error::{Error, Result, check};
use crate::mixture::PairParams;

/// Normal restitution e(g_n) = max(floor, 1 − c_ij g_n^(1/5)), independent of the mixture's
/// α_ij.
///
/// ```
/// use granular_rheology::prelude::*;
/// use granular_rheology::collision::Viscoelastic;
/// let rule = Viscoelastic::new(0.1)?;
/// let pair = PairParams::new(1.0, 1.0, 1.0, 1.0, 1.0)?;
/// // At unit impact speed e = 1 − c.
/// assert!((rule.restitution(&pair, 1.0) - 0.9).abs() < 1e-15);
/// // 32^(1/5) = 2.
/// assert!((rule.restitution(&pair, 32.0) - 0.8).abs() < 1e-15);
/// assert!(!rule.is_elastic(&pair));
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "ViscoelasticFields")
)]
pub struct Viscoelastic {
    /// c for pairs without an entry of their own.
    coefficient: f64,
    /// (i, j, c_ij) with i ≤ j.
    pairs: Vec<(usize, usize, f64)>,
    floor: f64,
}

/// What a serialised [`Viscoelastic`] holds, checked by its constructors when read (which
/// rebuild the pair entries in their order).
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct ViscoelasticFields {
    coefficient: f64,
    pairs: Vec<(usize, usize, f64)>,
    floor: f64,
}

#[cfg(feature = "serde")]
impl TryFrom<ViscoelasticFields> for Viscoelastic {
    type Error = Error;
    fn try_from(fields: ViscoelasticFields) -> Result<Self> {
        let mut rule = Self::new(fields.coefficient)?;
        for (i, j, c) in fields.pairs {
            rule = rule.with_pair(i, j, c)?;
        }
        rule.floor(fields.floor)
    }
}

impl Viscoelastic {
    /// The same coefficient c ≥ 0 for every pair; c = 0 is elastic.
    pub fn new(coefficient: f64) -> Result<Self> {
        check(
            "coefficient",
            coefficient,
            coefficient >= 0.0,
            "a finite viscoelastic coefficient c >= 0, in (speed)^(-1/5)",
        )?;
        Ok(Self {
            coefficient,
            pairs: Vec::new(),
            floor: 0.0,
        })
    }

    /// Gives the pair of species (i, j) a coefficient of its own.
    pub fn with_pair(mut self, i: usize, j: usize, coefficient: f64) -> Result<Self> {
        check(
            "coefficient",
            coefficient,
            coefficient >= 0.0,
            "a finite viscoelastic coefficient c >= 0, in (speed)^(-1/5)",
        )?;
        let (i, j) = (i.min(j), i.max(j));
        self.pairs.retain(|&(a, b, _)| (a, b) != (i, j));
        self.pairs.push((i, j, coefficient));
        Ok(self)
    }

    /// Sets the smallest restitution, in [0, 1) (default 0).
    pub fn floor(mut self, floor: f64) -> Result<Self> {
        if !(0.0..1.0).contains(&floor) {
            return Err(Error::OutOfRange {
                name: "floor",
                value: floor,
                expected: "a smallest restitution in [0, 1)",
            });
        }
        self.floor = floor;
        Ok(self)
    }

    /// The coefficient c_ij of a pair.
    pub fn coefficient(&self, pair: &PairParams) -> f64 {
        let (i, j) = (pair.i.min(pair.j), pair.i.max(pair.j));
        self.pairs
            .iter()
            .find(|&&(a, b, _)| (a, b) == (i, j))
            .map_or(self.coefficient, |&(_, _, c)| c)
    }
}

impl EnskogCollision for Viscoelastic {
    #[inline]
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        normal_collision(pair, self.restitution(pair, gn), v1, v2, n, gn)
    }

    #[inline]
    fn restitution(&self, pair: &PairParams, gn: f64) -> f64 {
        (1.0 - self.coefficient(pair) * gn.powf(0.2)).clamp(self.floor, 1.0)
    }

    fn is_elastic(&self, pair: &PairParams) -> bool {
        self.coefficient(pair) == 0.0
    }
}
