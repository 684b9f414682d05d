//! Per-particle speed bounds grouped in classes, for weighted candidate selection.
//!
//! The pair majorant |g| ≤ c_k + c_ℓ with c_k ≥ |V_k| over the epoch accepts about
//! E|g|/E(c_k + c_ℓ) of the candidates (≈ 0.7/1.1 near a Maxwellian) instead of
//! E|g|/(B_i + B_j) with B the largest speed of each species (≈ 0.2). Sampling a particle
//! with probability ∝ c_k in O(1) with O(1) updates uses composition: the bounds are rounded
//! up to a grid B·2^(−g/4), particles are kept in one list per grid class, a class is chosen
//! with probability ∝ (members × class bound) by a short scan from the heaviest class (the
//! order of the last rebuild), and a member uniformly within it. Speeds above the grid's top B (raised by a collision during
//! the epoch) go to an overflow class whose bound is raised to cover them, and each raise is
//! counted.

use crate::dim::Vector;

/// Number of classes below the top bound, spaced by 2^(1/4) in speed (√2 in speed²), down
/// to 2^(−95/4) of the top; slower particles share the last class.
const CLASSES: usize = 96;
/// The bounds are raised by this factor so the rounding of 2^(−g/4) and of speed²/top²
/// cannot leave a speed a few ulps above its class bound.
const ROUNDING_MARGIN: f64 = 1.0 + 8.0 * f64::EPSILON;
/// Index of the overflow class.
const OVERFLOW: usize = CLASSES;
/// Length of the per-class tables: every u8 class index is in range, so the hot paths,
/// which index them with a particle's stored u8 class, need no bounds checks.
const TABLE: usize = 256;

/// What [`SpeedClasses::update`] did.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Update {
    /// A class's membership or the overflow bound changed (so did the weight).
    pub(crate) changed: bool,
    /// The overflow bound was raised.
    pub(crate) raised: bool,
}

/// Speed classes of one species.
#[derive(Debug, Clone)]
pub(crate) struct SpeedClasses {
    /// Square of the top bound B² (class 0 holds speeds² in (B²/2, B²]).
    top2: f64,
    /// 1/B², so a class is found with a multiplication.
    inv_top2: f64,
    /// Number of members of each class.
    counts: [u32; TABLE],
    /// Speed bound of each class; `bounds[OVERFLOW]` is the largest overflow speed.
    bounds: [f64; TABLE],
    /// Weight of each class, members × bound.
    class_weights: [f64; TABLE],
    /// The grid classes by decreasing weight at the last rebuild: the selection scan visits
    /// them in this order, so it usually stops after a few.
    order: [u8; CLASSES],
    /// Members of each class, as indices local to the species.
    members: Vec<Vec<u32>>,
    /// Class of each particle.
    class_of: Vec<u8>,
    /// Position of each particle in its class list.
    position: Vec<u32>,
    /// Σ_k c_k = Σ_g |members_g| bounds_g.
    weight: f64,
}

impl SpeedClasses {
    pub(crate) fn new(count: usize) -> Self {
        Self {
            top2: 0.0,
            inv_top2: 0.0,
            counts: [0; TABLE],
            bounds: [0.0; TABLE],
            class_weights: [0.0; TABLE],
            order: core::array::from_fn(|g| g as u8),
            members: vec![Vec::new(); CLASSES + 1],
            class_of: vec![0; count],
            position: vec![0; count],
            weight: 0.0,
        }
    }

    /// Heap bytes held: the class of each particle, its position and the member lists.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.class_of.capacity()
            + 4 * self.position.capacity()
            + self.members.iter().map(|m| 4 * m.capacity()).sum::<usize>()
    }

    /// Σ_k c_k.
    #[inline]
    pub(crate) fn weight(&self) -> f64 {
        self.weight
    }

    /// The bound c_k of local particle `p`.
    #[inline]
    pub(crate) fn bound(&self, p: usize) -> f64 {
        self.bounds[self.class_of[p] as usize]
    }

    #[inline]
    fn class_for(&self, speed2: f64) -> usize {
        if speed2 > self.top2 {
            return OVERFLOW;
        }
        if speed2 <= 0.0 {
            return CLASSES - 1;
        }
        // r = speed²/top² ∈ [2^(−E−1), 2^(−E)) for E = −1 − (binary exponent of r) (E = −1
        // at speed = top). The upper half of that octave, mantissa ≥ √2, r ≥ 2^(−E−1/2), is
        // class 2E with bound² top² 2^(−E); the lower half is class 2E + 1 with bound²
        // top² 2^(−E−1/2). (No f64 lies in [√2, SQRT_2), so the comparison is exact.)
        const MANTISSA: u64 = (1 << 52) - 1;
        let ratio = speed2 * self.inv_top2;
        let bits = ratio.to_bits();
        let octave = 1023 - ((bits >> 52) & 0x7ff) as i64 - 1;
        let mantissa = f64::from_bits((bits & MANTISSA) | 1f64.to_bits());
        let class = 2 * octave + i64::from(mantissa < core::f64::consts::SQRT_2);
        class.clamp(0, CLASSES as i64 - 1) as usize
    }

    /// Rebuilds every class from the speeds, each multiplied by `growth`, with the top bound
    /// at the largest of them.
    pub(crate) fn rebuild<V: Vector>(&mut self, velocities: &[V], growth: f64) {
        let g2 = growth * growth;
        self.top2 = velocities
            .iter()
            .map(|v| v.length_squared() * g2)
            .fold(0.0f64, f64::max);
        self.inv_top2 = if self.top2 > 0.0 {
            1.0 / self.top2
        } else {
            0.0
        };
        let top = self.top2.sqrt();
        for (g, bound) in self.bounds.iter_mut().take(CLASSES).enumerate() {
            *bound = top * (-(g as f64) / 4.0).exp2() * ROUNDING_MARGIN;
        }
        self.bounds[OVERFLOW] = top * ROUNDING_MARGIN;
        self.members.iter_mut().for_each(Vec::clear);
        self.counts = [0; TABLE];
        let mut weight = 0.0;
        for (p, v) in velocities.iter().enumerate() {
            let class = self.class_for(v.length_squared() * g2);
            self.class_of[p] = class as u8;
            self.position[p] = self.members[class].len() as u32;
            self.members[class].push(p as u32);
            self.counts[class] += 1;
            weight += self.bounds[class];
        }
        self.weight = weight;
        for g in 0..=CLASSES {
            self.class_weights[g] = self.counts[g] as f64 * self.bounds[g];
        }
        let weights = &self.class_weights;
        self.order
            .sort_by(|&a, &b| weights[b as usize].total_cmp(&weights[a as usize]));
    }

    /// Moves local particle `p` to the class of its new speed² × growth²; says whether the
    /// classes changed and whether the overflow bound had to be raised.
    #[inline]
    pub(crate) fn update(&mut self, p: usize, speed2: f64, growth: f64) -> Update {
        let old = self.class_of[p] as usize;
        let new = self.class_for(speed2 * growth * growth);
        let mut raised = false;
        if new == OVERFLOW {
            let speed = (speed2 * growth * growth).sqrt();
            if speed > self.bounds[OVERFLOW] {
                let overflow = self.counts[OVERFLOW] as f64;
                self.weight += overflow * (speed - self.bounds[OVERFLOW]);
                self.bounds[OVERFLOW] = speed;
                raised = true;
            }
        }
        if new != old {
            let pos = self.position[p] as usize;
            let list = &mut self.members[old];
            list.swap_remove(pos);
            if let Some(&moved) = list.get(pos) {
                self.position[moved as usize] = pos as u32;
            }
            self.position[p] = self.members[new].len() as u32;
            self.members[new].push(p as u32);
            self.class_of[p] = new as u8;
            self.counts[old] -= 1;
            self.counts[new] += 1;
            self.weight += self.bounds[new] - self.bounds[old];
            self.class_weights[old] = self.counts[old] as f64 * self.bounds[old];
            self.class_weights[new] = self.counts[new] as f64 * self.bounds[new];
        }
        if raised {
            self.class_weights[OVERFLOW] = self.counts[OVERFLOW] as f64 * self.bounds[OVERFLOW];
        }
        Update {
            changed: raised || new != old,
            raised,
        }
    }

    /// A local particle drawn with probability c_k/Σc from two uniforms in [0, 1), with its
    /// bound c_k.
    #[inline]
    pub(crate) fn sample(&self, u_class: f64, u_member: f64) -> (usize, f64) {
        let mut target = u_class * self.weight;
        let mut chosen = OVERFLOW;
        let overflow = self.class_weights[OVERFLOW];
        if target >= overflow || self.counts[OVERFLOW] == 0 {
            target -= overflow;
            // Rounding can leave the target just past the last class: the last non-empty
            // class scanned is then taken, an O(ε) distortion that stays inside the majorant.
            for &class in &self.order {
                let w = self.class_weights[class as usize];
                if w > 0.0 {
                    chosen = class as usize;
                    if target < w {
                        break;
                    }
                    target -= w;
                }
            }
        }
        let list = &self.members[chosen];
        let index = ((u_member * list.len() as f64) as usize).min(list.len() - 1);
        (list[index] as usize, self.bounds[chosen])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn bounds_cover_speeds_and_weights_add_up() {
        let velocities: Vec<DVec2> = (0..1000)
            .map(|k| DVec2::new((k as f64 * 0.37).sin() * 3.0, (k as f64 * 0.11).cos()))
            .collect();
        let mut classes = SpeedClasses::new(velocities.len());
        classes.rebuild(&velocities, 1.1);
        let mut total = 0.0;
        for (p, v) in velocities.iter().enumerate() {
            let c = classes.bound(p);
            // The bound covers the grown speed with no tolerance, and is at most one grid
            // step 2^(1/4) above it.
            assert!(c * c >= v.length_squared() * (1.1 * 1.1));
            assert!(c <= v.length() * 1.1 * 2f64.powf(0.25) * (1.0 + 1e-12) || v.length() < 1e-6);
            total += c;
        }
        assert!((total - classes.weight()).abs() < 1e-9 * total);
        // A faster particle goes to the overflow class and raises its bound.
        assert!(classes.update(3, 100.0, 1.0).raised);
        assert!(classes.bound(3) >= 10.0);
        classes.update(3, 0.01, 1.0);
        let recomputed: f64 = (0..velocities.len()).map(|p| classes.bound(p)).sum();
        assert!((recomputed - classes.weight()).abs() < 1e-9 * recomputed);
    }

    #[test]
    fn sampling_is_proportional_to_bounds() {
        let velocities = vec![
            DVec2::new(1.0, 0.0),
            DVec2::new(0.25, 0.0),
            DVec2::new(0.5, 0.0),
        ];
        let mut classes = SpeedClasses::new(3);
        classes.rebuild(&velocities, 1.0);
        let mut counts = [0usize; 3];
        let n = 200_000;
        let mut state: u64 = 1;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..n {
            counts[classes.sample(uniform(), uniform()).0] += 1;
        }
        let total: f64 = (0..3).map(|p| classes.bound(p)).sum();
        for (p, &count) in counts.iter().enumerate() {
            let expected = classes.bound(p) / total;
            let got = count as f64 / n as f64;
            assert!((got - expected).abs() < 0.005, "{p}: {got} vs {expected}");
        }
    }
}
