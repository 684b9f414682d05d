//! Per-particle speed bounds of one epoch, split into a frozen part and an excess part.
//!
//! The pair majorant |g| ≤ b_k + b_ℓ, with b_k at least the largest speed particle k reaches
//! over the rest of the epoch, accepts about E|g|/E(b_k + b_ℓ) of the candidates (≈ 1/√2 near
//! a Maxwellian) instead of E|g|/(B_i + B_j) with B the largest speed of each species (≈ 0.2).
//!
//! At the epoch start every particle gets its *frozen* bound F_k: the largest speed c_k of
//! its free flight over the epoch, rounded up to a fine grid of levels (ℓ + 1)Δ, Δ = max c/L.
//! A species' particles are grouped by level (a counting sort), so one with probability
//! F_k/Σ F is a level drawn by its weight (count × value) and a member drawn uniformly in it.
//! The level draw is one alias table (Walker 1977, built as in Vose 1991) over the cells
//! (category, level) of all categories, so a single random word and one look-up select the
//! category and the level together. The rounding costs about max c/(2 L mean c) of the
//! acceptance (a few tenths of a per cent at L = 1024), and the grouping is two streaming
//! passes, where an alias table over the particles themselves needs a chain of dependent
//! loads per particle.
//!
//! The frozen part of the majorant, ∝ F_k + F_ℓ, does not change during the epoch, so its
//! candidates can be drawn ahead of time. A collision that leaves a particle faster than its
//! frozen bound raises its bound to b_k = F_k + E_k; the *excess* E_k is proposed by a second,
//! small process with its own list of particles, drawn by rejection against the largest
//! excess. A particle stays in the list until the epoch ends, at zero excess once a later
//! collision slows it again. A slower particle keeps F_k (b_k = F_k) until the next epoch.
//! Both parts thin with the same |g|/(b_k + b_ℓ), so together they propose every pair at
//! rate ∝ b_k + b_ℓ.
//!
//! References: A. J. Walker, "An efficient method for generating discrete random variables
//! with general distributions", ACM Trans. Math. Softw. 3, 253 (1977); M. D. Vose, "A linear
//! algorithm for generating random numbers with a given distribution", IEEE Trans. Softw.
//! Eng. 17, 972 (1991).

use super::{larger, smaller};
use crate::dim::Vector;

/// The bounds are raised by this factor, so that the rounding of the square root, of the
/// streamed speeds and of |V_k − V_ℓ| cannot leave a relative speed a few ulps above
/// b_k + b_ℓ. A collision bounds the new velocity from its value at the collision, which
/// differs from the stored one streamed forward again by the rounding of two streams (a
/// few ulps of the speed, with strains below one), so the margin is twice what the other
/// sources need.
const ROUNDING_MARGIN: f64 = 1.0 + 16.0 * f64::EPSILON;

/// A level's value (ℓ + 1)Δ is raised by this factor, so that the rounding of c_k/Δ and of
/// the product cannot put a bound above the value of its level.
const LEVEL_MARGIN: f64 = 1.0 + 16.0 * f64::EPSILON;

/// The excess-list position of a particle that is not in it: entry 0 of every list is a
/// sentinel, which absorbs the excess that [`EpochBounds::set_unchecked`] writes for a
/// non-member.
const ABSENT: u32 = 0;

/// The most levels of one species' grid.
const MAX_LEVELS: usize = 1024;

/// A species of n particles gets n / `PARTICLES_PER_LEVEL` levels (at least one, at most
/// [`MAX_LEVELS`]): finer grids round less but make the epoch's alias table longer.
const PARTICLES_PER_LEVEL: usize = 16;

/// The bounds of one particle, aligned so that one never straddles two cache lines, with
/// its place in the excess list beside them: a collision that updates them finds all of it
/// in the line the candidate's test has already read.
#[derive(Debug, Clone, Copy)]
#[repr(align(16))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Bound {
    /// b_k = max(F_k, current bound): what the thinning uses.
    pub(crate) total: f64,
    /// The level of F_k, set at the epoch start: F_k is its value.
    level: u32,
    /// Position in the species' excess list, or [`ABSENT`].
    slot: u32,
}

impl Default for Bound {
    fn default() -> Self {
        Self {
            total: 0.0,
            level: 0,
            slot: ABSENT,
        }
    }
}

/// One cell of an alias table under construction: keep the drawn index with probability
/// `keep`/2^32 (always when `keep` is `u32::MAX`), else take `alias`. While the table is
/// built, a cell holds its entry's scaled weight instead (the bits of an f64).
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct AliasCell {
    keep: u32,
    alias: u32,
}

impl AliasCell {
    #[inline(always)]
    fn holding(weight: f64) -> Self {
        let bits = weight.to_bits();
        Self {
            keep: bits as u32,
            alias: (bits >> 32) as u32,
        }
    }

    #[inline(always)]
    fn held(self) -> f64 {
        f64::from_bits(u64::from(self.keep) | (u64::from(self.alias) << 32))
    }
}

/// One member of a species' excess list: its excess E_k beside its storage index, so that a
/// rejection try reads one entry of the short list and not the particle's bound.
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct ExcessEntry {
    excess: f64,
    particle: u32,
}

/// What one cell of the frozen sampler selects: a category, and the range of positions
/// (in the level-ordered member list, or in the species for a uniform draw) of which one is
/// taken uniformly.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Pick {
    /// The category's index.
    pub(crate) category: u32,
    /// The first position of the range.
    pub(crate) start: u32,
    /// The range's length (positive).
    pub(crate) count: u32,
}

/// One alias cell with both outcomes written out, so that a draw needs one look-up.
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(32))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct SamplerCell {
    /// Keep `kept` when 32 random bits are below this (always at 2^32), else take `other`.
    keep: u64,
    kept: Pick,
    other: Pick,
}

/// Draws a [`Pick`] with probability ∝ its weight from one random word: the epoch's frozen
/// categories and levels together.
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct FrozenSampler {
    picks: Vec<Pick>,
    weights: Vec<f64>,
    total: f64,
    cells: Vec<SamplerCell>,
    scratch: Vec<AliasCell>,
    work: Vec<u32>,
}

impl FrozenSampler {
    /// Forgets every pick.
    pub(crate) fn clear(&mut self) {
        self.picks.clear();
        self.weights.clear();
        self.total = 0.0;
    }

    /// Adds `pick` with weight `weight`; a weight that is not positive is left out, so that
    /// no empty range is ever drawn.
    pub(crate) fn push(&mut self, pick: Pick, weight: f64) {
        if weight > 0.0 {
            debug_assert!(pick.count > 0);
            self.picks.push(pick);
            self.weights.push(weight);
            self.total += weight;
        }
    }

    /// The sum of the weights.
    pub(crate) fn total(&self) -> f64 {
        self.total
    }

    /// Builds the table of the picks pushed since [`Self::clear`].
    pub(crate) fn build(&mut self) {
        let n = self.picks.len();
        self.scratch.resize(n, AliasCell::default());
        self.work.resize(n, 0);
        build_alias(&self.weights, self.total, &mut self.scratch, &mut self.work);
        self.cells.clear();
        self.cells
            .extend(self.scratch.iter().enumerate().map(|(i, c)| SamplerCell {
                keep: if c.keep == u32::MAX {
                    1 << 32
                } else {
                    u64::from(c.keep)
                },
                kept: self.picks[i],
                other: self.picks[c.alias as usize],
            }));
    }

    /// A pick drawn with probability ∝ its weight from 64 random bits.
    ///
    /// # Safety
    ///
    /// The table must hold a pick: [`Self::build`] ran after a push of positive weight
    /// (equivalently, [`Self::total`] is positive).
    #[inline(always)]
    pub(crate) unsafe fn sample(&self, x: u64) -> Pick {
        let (index, low) = split(x, self.cells.len());
        // SAFETY: `split` gives index < len, and len > 0 by the precondition.
        let cell = unsafe { self.cells.get_unchecked(index) };
        if (low >> 32) < cell.keep {
            cell.kept
        } else {
            cell.other
        }
    }
}

/// The per-species grid, sums and excess list.
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct SpeciesTotals {
    offset: usize,
    count: usize,
    /// Δ raised by [`LEVEL_MARGIN`]: level ℓ's frozen bound is (ℓ + 1) times it.
    level_step: f64,
    /// The first member position of each level, and the end (`levels + 1` entries).
    level_starts: Vec<u32>,
    /// Σ F_k.
    frozen_weight: f64,
    /// Σ E_k over the excess list (exactly zero when the list is empty).
    excess_weight: f64,
    /// An upper bound of every E_k of the epoch so far.
    excess_envelope: f64,
    /// The excess part's rate per unit of Σ E_k of this species.
    excess_coefficient: f64,
    /// The particles that held an excess this epoch, from entry 1 on (entry 0 is the sentinel
    /// of [`ABSENT`]), each with its current excess, zero where it has gone.
    excess_members: Vec<ExcessEntry>,
}

impl SpeciesTotals {
    fn levels(&self) -> usize {
        self.level_starts.len() - 1
    }

    /// The frozen bound (ℓ + 1)Δ of level ℓ.
    #[inline(always)]
    fn level_value(&self, level: u32) -> f64 {
        level_value(level, self.level_step)
    }

    /// The level width Δ of the epoch.
    #[cfg(test)]
    fn level_width(&self) -> f64 {
        self.level_step / LEVEL_MARGIN
    }
}

/// The epoch's bounds of all particles (storage order) and their level groups.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct EpochBounds {
    bounds: Vec<Bound>,
    /// Storage indices of each species' particles, in order of level.
    members: Vec<u32>,
    /// The sort's running insertion point per level.
    cursor: Vec<u32>,
    species: Vec<SpeciesTotals>,
}

/// The frozen bound (ℓ + 1)Δ of level ℓ on a grid of raised width `step`; levels are below
/// [`MAX_LEVELS`], so they convert exactly (and cheaply) through i32.
#[inline(always)]
fn level_value(level: u32, step: f64) -> f64 {
    f64::from(level as i32 + 1) * step
}

/// An index below `n` and 64 further bits from 64 random bits: the high word of x·n is
/// uniform below n, and the low word runs, given it, over an arithmetic progression of step
/// n through [0, 2^64), so a further index below m drawn from it is off uniform by at most
/// n m/2^64.
#[inline(always)]
pub(crate) fn split(x: u64, n: usize) -> (usize, u64) {
    let wide = u128::from(x) * n as u128;
    ((wide >> 64) as usize, wide as u64)
}

impl EpochBounds {
    /// Bounds for species of `counts` particles stored one after the other, all zero until
    /// [`Self::rebuild`].
    pub(crate) fn new(counts: &[usize]) -> Self {
        let total: usize = counts.iter().sum();
        let mut offset = 0;
        let species = counts
            .iter()
            .map(|&count| {
                let levels = (count / PARTICLES_PER_LEVEL).clamp(1, MAX_LEVELS);
                let s = SpeciesTotals {
                    offset,
                    count,
                    // Late in an epoch up to about a fifth of the particles hold an excess;
                    // the list starts at an eighth, grows where more do, and keeps its
                    // capacity from epoch to epoch.
                    excess_members: {
                        let mut list = Vec::with_capacity(count / 8 + 1);
                        list.push(ExcessEntry::default());
                        list
                    },
                    level_starts: vec![offset as u32; levels + 1],
                    ..SpeciesTotals::default()
                };
                offset += count;
                s
            })
            .collect();
        Self {
            bounds: crate::huge_pages::filled(total, Bound::default()),
            members: {
                let mut members = Vec::with_capacity(total);
                crate::huge_pages::advise(&mut members);
                members.extend(0..total as u32);
                members
            },
            cursor: Vec::with_capacity(MAX_LEVELS),
            species,
        }
    }

    /// Whether the sizes fit the species stored at `offsets` (N = the last offset): what the
    /// unchecked reads of the candidate loop rely on besides what every epoch rebuilds. A
    /// restored checkpoint is checked with it.
    #[cfg(feature = "serde")]
    pub(crate) fn fits(&self, offsets: &[usize]) -> bool {
        let n = offsets.last().copied().unwrap_or(0);
        self.bounds.len() == n
            && self.members.len() == n
            && self.members.iter().all(|&m| (m as usize) < n)
            && self.species.len() + 1 == offsets.len()
            && self.species.iter().zip(offsets.windows(2)).all(|(s, w)| {
                s.offset == w[0]
                    && s.count == w[1] - w[0]
                    && (2..=MAX_LEVELS + 1).contains(&s.level_starts.len())
                    && s.level_starts.iter().all(|&p| p as usize <= n)
                    && !s.excess_members.is_empty()
                    && s.excess_members.iter().all(|e| (e.particle as usize) < n)
                    && self.bounds[w[0]..w[1]].iter().all(|b| {
                        (b.level as usize) < s.levels()
                            && (b.slot as usize) < s.excess_members.len()
                    })
            })
    }

    /// Heap bytes held: bounds, level groups and the excess lists.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.bounds.capacity() * core::mem::size_of::<Bound>()
            + self.members.capacity() * 4
            + self.cursor.capacity() * 4
            + self
                .species
                .iter()
                .map(|s| {
                    s.excess_members.capacity() * core::mem::size_of::<ExcessEntry>()
                        + s.level_starts.capacity() * 4
                })
                .sum::<usize>()
    }

    /// F_k of particle `k` (storage index) of species `species`.
    #[cfg(test)]
    fn frozen(&self, species: usize, k: usize) -> f64 {
        self.species[species].level_value(self.bounds[k].level)
    }

    /// Σ F_k of species `species`.
    #[cfg(test)]
    fn frozen_weight(&self, species: usize) -> f64 {
        self.species[species].frozen_weight
    }

    /// Sets the excess part's rate per unit of Σ E_k of each species.
    pub(crate) fn set_excess_coefficients(&mut self, coefficients: &[f64]) {
        for (s, &c) in self.species.iter_mut().zip(coefficients) {
            s.excess_coefficient = c;
        }
    }

    /// The excess part's rate Σ_i coefficient_i Σ_(k∈i) E_k, summed afresh. The candidate
    /// loop keeps its own running sum from the changes [`Self::set_unchecked`] returns.
    #[cfg(test)]
    fn excess_rate(&self) -> f64 {
        self.species
            .iter()
            .map(|s| s.excess_coefficient * s.excess_weight)
            .sum()
    }

    /// Σ E_k of species `species`.
    #[inline(always)]
    pub(crate) fn excess_weight(&self, species: usize) -> f64 {
        self.species[species].excess_weight
    }

    /// The bounds of particle `k` (storage index).
    #[cfg(test)]
    fn get(&self, k: usize) -> &Bound {
        &self.bounds[k]
    }

    /// The bounds of particle `k` (storage index), without a bounds check: the candidate
    /// loop reads two per candidate.
    ///
    /// # Safety
    ///
    /// `k` must be below the number of particles.
    #[inline(always)]
    pub(crate) unsafe fn get_unchecked(&self, k: usize) -> &Bound {
        // SAFETY: the caller's precondition.
        unsafe { self.bounds.get_unchecked(k) }
    }

    /// The storage index at member position `position`.
    #[cfg(test)]
    fn member(&self, position: usize) -> usize {
        self.members[position] as usize
    }

    /// The storage index at member position `position`, without a bounds check. Members
    /// are storage indices of the species' own range, set by [`Self::rebuild`].
    ///
    /// # Safety
    ///
    /// `position` must be below the number of particles.
    #[inline(always)]
    pub(crate) unsafe fn member_unchecked(&self, position: usize) -> usize {
        // SAFETY: the caller's precondition; `members` has one entry per particle.
        unsafe { *self.members.get_unchecked(position) as usize }
    }

    /// The memory of member position `position`, for a prefetch.
    ///
    /// # Safety
    ///
    /// `position` must be below the number of particles.
    #[inline(always)]
    pub(crate) unsafe fn member_slot_unchecked(&self, position: usize) -> &u32 {
        // SAFETY: the caller's precondition.
        unsafe { self.members.get_unchecked(position) }
    }

    /// The non-empty levels of species `species`: the first member position, the number
    /// of members and their summed frozen bound.
    pub(crate) fn levels(&self, species: usize) -> impl Iterator<Item = (u32, u32, f64)> + '_ {
        let s = &self.species[species];
        s.level_starts
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[1] > w[0])
            .map(|(level, w)| {
                (
                    w[0],
                    w[1] - w[0],
                    f64::from(w[1] - w[0]) * s.level_value(level as u32),
                )
            })
    }

    /// Sets the frozen bounds of species `species` from the squared speed bounds `bound2(v)`
    /// of its velocities, groups its particles by level and empties its excess list.
    pub(crate) fn rebuild<V: Vector>(
        &mut self,
        species: usize,
        velocities: &[V],
        bound2: impl Fn(V) -> f64,
    ) {
        let s = &mut self.species[species];
        let range = s.offset..s.offset + s.count;
        debug_assert_eq!(velocities.len(), s.count);
        let bounds = &mut self.bounds[range.clone()];
        let mut largest = 0.0f64;
        for (b, v) in bounds.iter_mut().zip(velocities) {
            let c = bound2(*v).sqrt() * ROUNDING_MARGIN;
            b.total = c;
            largest = larger(largest, c);
        }
        let levels = s.levels();
        // All at rest: every bound is zero, in level 0 of width 0.
        let (width, inverse) = if largest > 0.0 {
            (largest / levels as f64, levels as f64 / largest)
        } else {
            (0.0, 0.0)
        };
        let step = width * LEVEL_MARGIN;
        s.level_step = step;
        let starts = &mut s.level_starts;
        starts.fill(0);
        let top = (levels - 1) as f64;
        for b in bounds.iter_mut() {
            // Clamped in floating point, so that the conversion is a single one to i32; a NaN
            // bound falls in the top level, and the epoch's finiteness check reports it.
            let level = smaller(b.total * inverse, top) as i32 as u32;
            let value = level_value(level, step);
            debug_assert!(
                value >= b.total || b.total.is_nan(),
                "{value} < {}",
                b.total
            );
            *b = Bound {
                total: value,
                level,
                slot: ABSENT,
            };
            starts[level as usize + 1] += 1;
        }
        starts[0] = s.offset as u32;
        let mut weight = 0.0;
        for level in 0..levels {
            let count = starts[level + 1];
            weight += f64::from(count) * level_value(level as u32, step);
            starts[level + 1] += starts[level];
        }
        s.frozen_weight = weight;
        s.excess_weight = 0.0;
        s.excess_envelope = 0.0;
        s.excess_members.truncate(1);
        self.cursor.clear();
        self.cursor.extend_from_slice(&starts[..levels]);
        for (k, b) in range.zip(bounds.iter()) {
            let cursor = &mut self.cursor[b.level as usize];
            self.members[*cursor as usize] = k as u32;
            *cursor += 1;
        }
    }

    /// A particle of species `species` drawn with probability E_k/Σ E, by rejection against
    /// the largest excess; `next` supplies 64 random bits per try. Returns its storage index,
    /// or `None` where no member holds an excess: the species' running sum Σ E is then only
    /// rounding, and a candidate of it has no pair to propose.
    #[inline]
    pub(crate) fn sample_excess(
        &self,
        species: usize,
        mut next: impl FnMut() -> u64,
    ) -> Option<usize> {
        let s = &self.species[species];
        let envelope = s.excess_envelope;
        let members = &s.excess_members[1..];
        if members.is_empty() {
            return None;
        }
        // A draw takes about eight tries; after many more, the list is checked once for a
        // positive excess, which decides whether the loop can end.
        let mut tries = 0u32;
        loop {
            let (m, low) = split(next(), members.len());
            let entry = members[m];
            let u = (low >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            if u * envelope < entry.excess {
                return Some(entry.particle as usize);
            }
            tries += 1;
            if tries == 1024 && !members.iter().any(|e| e.excess > 0.0) {
                return None;
            }
        }
    }

    /// [`Self::set_unchecked`] with its indices checked.
    #[cfg(test)]
    fn set(&mut self, species: usize, k: usize, bound2: f64) -> bool {
        assert!(species < self.species.len() && k < self.bounds.len());
        // SAFETY: just checked.
        unsafe { self.set_unchecked(species, k, bound2) }.0
    }

    /// Sets the current squared speed bound of particle `k` (storage index) of species
    /// `species` after a collision. Returns whether its excess grew, and the change of the
    /// excess part's rate, coefficient × ΔE_k, which the candidate loop adds to a running
    /// sum of its own: a sum kept here would be read and written through memory twice per
    /// collision. Twice per collision, so without bounds checks.
    ///
    /// # Safety
    ///
    /// `species` must be below the number of species and `k` below that of particles.
    #[inline(always)]
    pub(crate) unsafe fn set_unchecked(
        &mut self,
        species: usize,
        k: usize,
        bound2: f64,
    ) -> (bool, f64) {
        // SAFETY: the caller's precondition.
        let (s, b) = unsafe {
            (
                self.species.get_unchecked_mut(species),
                self.bounds.get_unchecked_mut(k),
            )
        };
        let frozen = s.level_value(b.level);
        let old_total = b.total;
        // Whether a collision leaves a particle above its frozen bound is close to a coin
        // toss (a third of the updates join the list), and a branch on it would be
        // mispredicted about as often, so nothing below branches on it: the bound is the
        // larger of the two, and the excess is positive exactly where the flight's is.
        let total = larger(bound2.sqrt() * ROUNDING_MARGIN, frozen);
        let excess = total - frozen;
        let above = excess > 0.0;
        b.total = total;
        // The sums take the change unconditionally (adding zero changes nothing).
        s.excess_weight += total - old_total;
        s.excess_envelope = larger(s.excess_envelope, excess);
        // A particle keeps its entry until the epoch ends, with an excess of zero while it has
        // none, so that an entry is never removed: joining, staying and the sentinel's write
        // are one store at a slot chosen without a branch. The entries left at zero (about
        // one in seven) only cost the rejection sampling a few tries.
        let len = s.excess_members.len();
        if len == s.excess_members.capacity() {
            grow_excess_list(&mut s.excess_members);
        }
        let joins = above & (b.slot == ABSENT);
        let slot = if joins { len as u32 } else { b.slot };
        // SAFETY: `slot` is the sentinel (entry 0, which `rebuild` keeps), the particle's own
        // entry (below `len`), or `len` itself when it joins, within the capacity just
        // reserved; the length then covers the entry written.
        unsafe {
            s.excess_members
                .as_mut_ptr()
                .add(slot as usize)
                .write(ExcessEntry {
                    excess,
                    particle: k as u32,
                });
            s.excess_members.set_len(len + usize::from(joins));
        }
        b.slot = slot;
        (
            total > old_total,
            s.excess_coefficient * (total - old_total),
        )
    }
}

/// Doubles the capacity of a full excess list. Out of line and cold: it runs a few times per
/// epoch, and inlined its call would cost the update's straight path register saves at
/// every collision.
#[cold]
#[inline(never)]
fn grow_excess_list(members: &mut Vec<ExcessEntry>) {
    members.reserve(members.len());
}

/// Fills `alias` with an alias table of `weights` (non-negative, summing to `total` > 0):
/// `work` holds the two index stacks, small from the front and large from the back, and the
/// cells the scaled weights while they are paired off.
fn build_alias(weights: &[f64], total: f64, alias: &mut [AliasCell], work: &mut [u32]) {
    let n = weights.len();
    if n == 0 {
        return;
    }
    let scale = n as f64 / total;
    // Both stacks are written every time and only the counters move: [small, large) is free
    // space, so the write that does not count lands in it and is overwritten later.
    let (mut small, mut large) = (0, n);
    for (k, (cell, &w)) in alias.iter_mut().zip(weights).enumerate() {
        let p = w * scale;
        *cell = AliasCell::holding(p);
        work[small] = k as u32;
        work[large - 1] = k as u32;
        let is_small = p < 1.0;
        small += usize::from(is_small);
        large -= usize::from(!is_small);
    }
    while small > 0 && large < n {
        small -= 1;
        let s = work[small] as usize;
        let l = work[large] as usize;
        let p = alias[s].held();
        // p < 1, so p·2^32 fits; u32::MAX is reserved for "always keep".
        alias[s] = AliasCell {
            keep: ((p * 4_294_967_296.0) as u32).min(u32::MAX - 1),
            alias: l as u32,
        };
        let rest = alias[l].held() + (p - 1.0);
        alias[l] = AliasCell::holding(rest);
        // A large entry that fell below 1 moves to the small stack, into the slot just freed.
        let moves = rest < 1.0;
        work[small] = l as u32;
        small += usize::from(moves);
        large += usize::from(moves);
    }
    // What is left has scaled weight 1 up to rounding.
    for &k in work[..small].iter().chain(&work[large..n]) {
        alias[k as usize] = AliasCell {
            keep: u32::MAX,
            alias: k,
        };
    }
}

#[cfg(test)]
mod tests;
