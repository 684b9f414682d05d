//! Per-particle speed bounds of one epoch, split into a frozen part and an excess part.
//!
//! The pair majorant |g| ≤ b_k + b_ℓ, with b_k at least the largest speed particle k reaches
//! over the rest of the epoch, accepts about E|g|/E(b_k + b_ℓ) of the candidates (≈ 1/√2 near
//! a Maxwellian) instead of E|g|/(B_i + B_j) with B the largest speed of each species (≈ 0.2).
//!
//! At the epoch start every particle gets its *frozen* bound F_k, the largest speed of its
//! free flight over the epoch, and each species an alias table (Walker 1977, built as in
//! Vose 1991) that draws k with probability F_k/Σ F in one random word and one look-up. The
//! frozen part of the majorant, ∝ F_k + F_ℓ, does not change during the epoch, so its
//! candidates can be drawn ahead of time. A collision that leaves a particle faster than its
//! frozen bound raises its bound to b_k = F_k + E_k; the *excess* E_k is proposed by a second,
//! small process with its own list of particles, drawn by rejection against the largest
//! excess. A slower particle keeps F_k (b_k = F_k) until the next epoch. Both parts thin with
//! the same |g|/(b_k + b_ℓ), so together they propose every pair at rate ∝ b_k + b_ℓ.
//!
//! References: A. J. Walker, "An efficient method for generating discrete random variables
//! with general distributions", ACM Trans. Math. Softw. 3, 253 (1977); M. D. Vose, "A linear
//! algorithm for generating random numbers with a given distribution", IEEE Trans. Softw.
//! Eng. 17, 972 (1991).

use crate::dim::Vector;

/// The bounds are raised by this factor, so that the rounding of the square root, of the
/// streamed speeds and of |V_k − V_ℓ| cannot leave a relative speed a few ulps above
/// b_k + b_ℓ.
const ROUNDING_MARGIN: f64 = 1.0 + 8.0 * f64::EPSILON;

/// Marks a particle that is not in its species' excess list.
const ABSENT: u32 = u32::MAX;

/// Each species' alias table is built as this many independent tables over consecutive
/// chunks of its particles, a chunk drawn by its weight first: the construction is a chain
/// of dependent loads and comparisons, and interleaving independent chains lets them
/// overlap.
const CHUNKS: usize = 4;

/// The bounds of one particle, aligned so that one never straddles two cache lines.
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(16))]
pub(crate) struct Bound {
    /// b_k = max(F_k, current bound): what the thinning uses.
    pub(crate) total: f64,
    /// F_k, set at the epoch start.
    frozen: f64,
}

/// One cell of an alias table: keep the drawn index with probability `keep`/2^32 (always
/// when `keep` is `u32::MAX`), else take `alias`. While the table is built, a cell holds
/// its entry's scaled weight instead (the bits of an f64), so the construction needs no
/// scratch memory of its own.
#[derive(Debug, Clone, Copy, Default)]
struct AliasCell {
    keep: u32,
    alias: u32,
}

impl AliasCell {
    /// The index that the drawn `index` and the 32 random bits `coin` select.
    #[inline(always)]
    fn resolve(self, index: usize, coin: u32) -> usize {
        let keep = coin < self.keep || self.keep == u32::MAX;
        // A select rather than a branch: the outcome is a coin toss.
        let alias = self.alias as usize;
        if keep { index } else { alias }
    }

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

/// An alias table over a handful of weights (the majorant's categories), rebuilt each epoch.
#[derive(Debug, Clone, Default)]
pub(crate) struct SmallAlias {
    cells: Vec<AliasCell>,
    /// The construction's index stacks.
    work: Vec<u32>,
}

impl SmallAlias {
    /// Rebuilds the table for `weights` (non-negative; all zero gives a table that is never
    /// drawn from).
    pub(crate) fn rebuild(&mut self, weights: impl ExactSizeIterator<Item = f64>) {
        let weights: Vec<f64> = weights.collect();
        let n = weights.len();
        self.cells.resize(n, AliasCell::default());
        self.work.resize(n, 0);
        let total: f64 = weights.iter().sum();
        build_alias(
            |k| weights[k],
            &mut self.cells,
            &mut self.work,
            &[0, n],
            &[total],
        );
    }

    /// An index drawn with probability ∝ its weight, from 64 random bits.
    #[inline(always)]
    pub(crate) fn sample(&self, x: u64) -> usize {
        let (index, low) = split(x, self.cells.len());
        self.cells[index].resolve(index, (low >> 32) as u32)
    }
}

/// The per-species sums and the excess list.
#[derive(Debug, Clone, Default)]
struct SpeciesTotals {
    offset: usize,
    count: usize,
    /// First index (within the species) of each alias chunk, and the end.
    chunk_starts: [usize; CHUNKS + 1],
    /// A chunk is drawn by comparing 32 random bits with these: chunk c ≥ 1 when they are
    /// at least `chunk_thresholds[c - 1]` = ⌊2^32 Σ_(c′<c) W_c′ / W⌋.
    chunk_thresholds: [u64; CHUNKS - 1],
    /// Σ F_k.
    frozen_weight: f64,
    /// Σ E_k over the excess list (exactly zero when the list is empty).
    excess_weight: f64,
    /// An upper bound of every E_k of the epoch so far.
    excess_envelope: f64,
    /// Storage indices of the particles with E_k > 0.
    excess_members: Vec<u32>,
}

/// The epoch's bounds of all particles (storage order) and their samplers.
#[derive(Debug, Clone)]
pub(crate) struct EpochBounds {
    bounds: Vec<Bound>,
    alias: Vec<AliasCell>,
    /// Position of each particle in its excess list, or [`ABSENT`]. Also the alias
    /// construction's work list.
    slot: Vec<u32>,
    species: Vec<SpeciesTotals>,
}

/// An index below `n` and 32 further uniform bits from 64 random bits: the high word of x·n
/// is uniform below n, and the low word is uniform on a grid of spacing n/2^64 given it.
#[inline(always)]
fn split(x: u64, n: usize) -> (usize, u64) {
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
                let size = count.div_ceil(CHUNKS);
                let s = SpeciesTotals {
                    offset,
                    count,
                    // Up to every particle of the species can gain an excess in one epoch;
                    // reserved once, so a push never reallocates.
                    excess_members: Vec::with_capacity(count),
                    chunk_starts: core::array::from_fn(|c| (c * size).min(count)),
                    ..SpeciesTotals::default()
                };
                offset += count;
                s
            })
            .collect();
        Self {
            bounds: vec![Bound::default(); total],
            alias: vec![AliasCell::default(); total],
            slot: vec![ABSENT; total],
            species,
        }
    }

    /// Heap bytes held: bounds, alias tables, list positions and the excess lists.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.bounds.capacity() * core::mem::size_of::<Bound>()
            + self.alias.capacity() * core::mem::size_of::<AliasCell>()
            + self.slot.capacity() * 4
            + self
                .species
                .iter()
                .map(|s| s.excess_members.capacity() * 4)
                .sum::<usize>()
    }

    /// Σ F_k of species `species`.
    #[inline(always)]
    pub(crate) fn frozen_weight(&self, species: usize) -> f64 {
        self.species[species].frozen_weight
    }

    /// Σ E_k of species `species`.
    #[inline(always)]
    pub(crate) fn excess_weight(&self, species: usize) -> f64 {
        self.species[species].excess_weight
    }

    /// The bounds of particle `k` (storage index).
    #[inline(always)]
    pub(crate) fn get(&self, k: usize) -> &Bound {
        &self.bounds[k]
    }

    /// Sets the frozen bounds of species `species` from the squared speed bounds `bound2(v)`
    /// of its velocities, builds its alias table and empties its excess list.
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
        let mut chunk_weights = [0.0; CHUNKS];
        for (c, chunk_weight) in chunk_weights.iter_mut().enumerate() {
            let chunk = s.chunk_starts[c]..s.chunk_starts[c + 1];
            for (b, v) in bounds[chunk.clone()].iter_mut().zip(&velocities[chunk]) {
                let c = bound2(*v).sqrt() * ROUNDING_MARGIN;
                *b = Bound {
                    total: c,
                    frozen: c,
                };
                *chunk_weight += c;
            }
        }
        let weight: f64 = chunk_weights.iter().sum();
        s.frozen_weight = weight;
        s.excess_weight = 0.0;
        s.excess_envelope = 0.0;
        s.excess_members.clear();
        let alias = &mut self.alias[range.clone()];
        let work = &mut self.slot[range];
        build_alias(
            |k| bounds[k].frozen,
            alias,
            work,
            &s.chunk_starts,
            &chunk_weights,
        );
        let mut below = 0.0;
        for (c, threshold) in s.chunk_thresholds.iter_mut().enumerate() {
            below += chunk_weights[c];
            // Only trailing chunks can be empty (fewer particles than chunks); the bits never
            // reach 2^32, so they are never drawn, whatever the rounding of the sums.
            *threshold = if s.chunk_starts[c + 1] == s.count {
                1 << 32
            } else if weight > 0.0 {
                ((below / weight) * 4_294_967_296.0) as u64
            } else {
                0
            };
        }
        work.fill(ABSENT);
    }

    /// The first half of drawing a particle of species `species` with probability
    /// F_k/Σ F from 96 random bits (`x` and the high half of `y`): a chunk by weight, a
    /// uniform index within it and the coin that [`Self::resolve_frozen`] tosses against its
    /// alias cell (whose memory is returned, for a prefetch).
    #[inline(always)]
    pub(crate) fn draw_frozen(&self, species: usize, x: u64, y: u64) -> (usize, u32, &impl Sized) {
        let s = &self.species[species];
        let bits = y >> 32;
        let chunk = s.chunk_thresholds.iter().filter(|&&t| bits >= t).count();
        let start = s.chunk_starts[chunk];
        let (within, low) = split(x, s.chunk_starts[chunk + 1] - start);
        let index = start + within;
        (index, (low >> 32) as u32, &self.alias[s.offset + index])
    }

    /// The second half: the particle (index within the species) that the uniform `index` and
    /// `coin` of [`Self::draw_frozen`] select.
    #[inline(always)]
    pub(crate) fn resolve_frozen(&self, species: usize, index: usize, coin: u32) -> usize {
        self.alias[self.species[species].offset + index].resolve(index, coin)
    }

    /// A particle of species `species` drawn with probability F_k/Σ F from 64 random bits;
    /// returns its index within the species. The species' frozen weight must be positive.
    #[cfg(test)]
    fn sample_frozen(&self, species: usize, x: u64, y: u64) -> usize {
        let (index, coin, _) = self.draw_frozen(species, x, y);
        self.resolve_frozen(species, index, coin)
    }

    /// A particle of species `species` drawn with probability E_k/Σ E, by rejection against
    /// the largest excess; `next` supplies 64 random bits per try. The species' excess weight
    /// must be positive. Returns its storage index.
    #[inline]
    pub(crate) fn sample_excess(&self, species: usize, mut next: impl FnMut() -> u64) -> usize {
        let s = &self.species[species];
        let envelope = s.excess_envelope;
        loop {
            let (m, low) = split(next(), s.excess_members.len());
            let k = s.excess_members[m] as usize;
            let b = self.bounds[k];
            let u = (low >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            if u * envelope < b.total - b.frozen {
                return k;
            }
        }
    }

    /// Sets the current squared speed bound of particle `k` (storage index) of species
    /// `species` after a collision; says whether its bound rose above the frozen one (so the
    /// excess grew).
    #[inline(always)]
    pub(crate) fn set(&mut self, species: usize, k: usize, bound2: f64) -> bool {
        let c = bound2.sqrt() * ROUNDING_MARGIN;
        let b = &mut self.bounds[k];
        let old_excess = b.total - b.frozen;
        let total = c.max(b.frozen);
        let excess = total - b.frozen;
        b.total = total;
        if excess == old_excess {
            return false;
        }
        let s = &mut self.species[species];
        s.excess_weight += excess - old_excess;
        s.excess_envelope = s.excess_envelope.max(excess);
        let position = self.slot[k];
        if excess > 0.0 && position == ABSENT {
            self.slot[k] = s.excess_members.len() as u32;
            s.excess_members.push(k as u32);
        } else if excess == 0.0 && position != ABSENT {
            s.excess_members.swap_remove(position as usize);
            if let Some(&moved) = s.excess_members.get(position as usize) {
                self.slot[moved as usize] = position;
            }
            self.slot[k] = ABSENT;
        }
        if s.excess_members.is_empty() {
            // Clears the rounding of the running sum, so an empty list has no rate.
            s.excess_weight = 0.0;
        }
        excess > old_excess
    }
}

/// Fills `alias` with one alias table per chunk `starts[c]..starts[c + 1]` (at most
/// [`CHUNKS`] of them) of the weights `weight(k)`, whose sums per chunk are `weights`. `work`
/// holds each chunk's two index stacks (small from the chunk's front, large from its back)
/// and the cells the scaled weights. The chunks' constructions advance in lockstep, so that
/// their independent chains of loads overlap. A chunk of weight zero keeps every index.
#[inline(never)]
fn build_alias(
    weight: impl Fn(usize) -> f64,
    alias: &mut [AliasCell],
    work: &mut [u32],
    starts: &[usize],
    weights: &[f64],
) {
    debug_assert!(weights.len() <= CHUNKS && starts.len() == weights.len() + 1);
    // Fewer chunks are padded with empty ones, so that every loop below has the constant
    // trip count the compiler unrolls.
    let end = starts[weights.len()];
    let starts: [usize; CHUNKS + 1] =
        core::array::from_fn(|c| starts.get(c).copied().unwrap_or(end));
    let weights: [f64; CHUNKS] = core::array::from_fn(|c| weights.get(c).copied().unwrap_or(0.0));
    let mut small = [0usize; CHUNKS];
    let mut large = [0usize; CHUNKS];
    for c in 0..CHUNKS {
        let (start, end) = (starts[c], starts[c + 1]);
        // A chunk of weight zero is never drawn; its entries all keep their index.
        let scale = if weights[c] > 0.0 {
            (end - start) as f64 / weights[c]
        } else {
            f64::INFINITY
        };
        // The comparisons' outcomes are as good as random, so both stacks are written every
        // time and only the counters move: [small, large) is free space, so the write that
        // does not count lands in it and is overwritten later.
        let (mut s, mut l) = (start, end);
        for (k, cell) in (start..end).zip(&mut alias[start..end]) {
            let p = if scale.is_finite() {
                weight(k) * scale
            } else {
                1.0
            };
            *cell = AliasCell::holding(p);
            let index = k as u32;
            work[s] = index;
            work[l - 1] = index;
            let is_small = p < 1.0;
            s += usize::from(is_small);
            l -= usize::from(!is_small);
        }
        small[c] = s;
        large[c] = l;
    }
    loop {
        let mut busy = false;
        for c in 0..CHUNKS {
            if small[c] == starts[c] || large[c] == starts[c + 1] {
                continue;
            }
            busy = true;
            small[c] -= 1;
            let s = work[small[c]] as usize;
            let l = work[large[c]] as usize;
            let p = alias[s].held();
            // p < 1, so p·2^32 fits; u32::MAX is reserved for "always keep".
            alias[s] = AliasCell {
                keep: ((p * 4_294_967_296.0) as u32).min(u32::MAX - 1),
                alias: l as u32,
            };
            let rest = alias[l].held() + (p - 1.0);
            alias[l] = AliasCell::holding(rest);
            // A large entry that fell below 1 moves to the small stack, into the slot just
            // freed.
            let moves = rest < 1.0;
            work[small[c]] = l as u32;
            small[c] += usize::from(moves);
            large[c] += usize::from(moves);
        }
        if !busy {
            break;
        }
    }
    // What is left has scaled weight 1 up to rounding.
    for c in 0..CHUNKS {
        let (start, end) = (starts[c], starts[c + 1]);
        for &k in work[start..small[c]].iter().chain(&work[large[c]..end]) {
            alias[k as usize] = AliasCell {
                keep: u32::MAX,
                alias: k,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn lcg(state: &mut u64) -> u64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *state ^ (*state >> 29)
    }

    #[test]
    fn bounds_cover_speeds_and_excess_follows_collisions() {
        let velocities: Vec<DVec2> = (0..1003)
            .map(|k| DVec2::new((k as f64 * 0.37).sin() * 3.0, (k as f64 * 0.11).cos()))
            .collect();
        let mut bounds = EpochBounds::new(&[5, 1003]);
        bounds.rebuild(1, &velocities, |v| v.length_squared() * 1.21);
        let mut total = 0.0;
        for (p, v) in velocities.iter().enumerate() {
            let c = bounds.get(5 + p).total;
            assert!(c * c >= v.length_squared() * 1.21);
            assert!(c <= v.length() * 1.1 * (1.0 + 1e-12));
            total += c;
        }
        assert!((total - bounds.frozen_weight(1)).abs() < 1e-12 * total);
        assert_eq!(bounds.excess_weight(1), 0.0);
        // A faster particle gets an excess; a slower one keeps its frozen bound.
        let frozen = bounds.get(8).total;
        assert!(bounds.set(1, 8, 1e4));
        assert!((bounds.get(8).total - 100.0).abs() < 1e-9);
        assert!((bounds.excess_weight(1) - (100.0 - frozen)).abs() < 1e-9);
        assert!(!bounds.set(1, 9, 0.0));
        assert_eq!(bounds.get(9).total, bounds.get(9).frozen);
        // Slowing down again removes the excess.
        assert!(!bounds.set(1, 8, 0.0));
        assert_eq!(bounds.excess_weight(1), 0.0);
        assert_eq!(bounds.get(8).total, frozen);
    }

    #[test]
    fn frozen_sampling_is_proportional_to_bounds() {
        // A particle at rest, a dominant one and a spread of others, after another species.
        let speeds = [1.0, 0.25, 0.0, 0.5, 6.0, 0.1, 0.3, 0.7, 1.5, 0.2, 0.9];
        let velocities: Vec<DVec2> = speeds.iter().map(|&x| DVec2::new(x, 0.0)).collect();
        let mut bounds = EpochBounds::new(&[2, speeds.len()]);
        bounds.rebuild(1, &velocities, |v| v.length_squared());
        let mut counts = [0usize; 11];
        let n = 400_000;
        let mut state = 1;
        for _ in 0..n {
            let (x, y) = (lcg(&mut state), lcg(&mut state));
            counts[bounds.sample_frozen(1, x, y)] += 1;
        }
        // A species of two, fewer than the chunks: only its own two particles come out.
        bounds.rebuild(0, &[DVec2::new(3.0, 0.0), DVec2::new(1.0, 0.0)], |v| {
            v.length_squared()
        });
        let mut pair = [0usize; 2];
        for _ in 0..40_000 {
            let (x, y) = (lcg(&mut state), lcg(&mut state));
            pair[bounds.sample_frozen(0, x, y)] += 1;
        }
        let share = pair[0] as f64 / 40_000.0;
        assert!((share - 0.75).abs() < 0.011, "{share}");
        let total = bounds.frozen_weight(1);
        assert_eq!(counts[2], 0, "a particle at rest is never drawn");
        for (p, &count) in counts.iter().enumerate() {
            let expected = bounds.get(2 + p).total / total;
            let got = count as f64 / n as f64;
            let sigma = (expected * (1.0 - expected) / n as f64).sqrt();
            assert!(
                (got - expected).abs() < 5.0 * sigma + 1e-12,
                "{p}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn small_alias_draws_by_weight() {
        let weights = [0.5, 0.0, 3.0, 1.25, 0.25];
        let mut table = SmallAlias::default();
        table.rebuild(weights.iter().copied());
        let mut counts = [0usize; 5];
        let n = 200_000;
        let mut state = 3;
        for _ in 0..n {
            counts[table.sample(lcg(&mut state))] += 1;
        }
        assert_eq!(counts[1], 0, "a zero weight is never drawn");
        for (k, w) in weights.iter().enumerate() {
            let p = w / 5.0;
            let got = counts[k] as f64 / n as f64;
            let sigma = (p * (1.0 - p) / n as f64).sqrt();
            assert!((got - p).abs() < 5.0 * sigma + 1e-12, "{k}: {got} vs {p}");
        }
    }

    #[test]
    fn excess_sampling_is_proportional_to_excess() {
        let velocities = vec![DVec2::new(1.0, 0.0); 6];
        let mut bounds = EpochBounds::new(&[6]);
        bounds.rebuild(0, &velocities, |v| v.length_squared());
        // Excesses 1, 3 and 0.5 (particle 4 gets one and loses it again).
        bounds.set(0, 1, 4.0);
        bounds.set(0, 4, 9.0);
        bounds.set(0, 3, 16.0);
        bounds.set(0, 5, 2.25);
        bounds.set(0, 4, 0.25);
        let mut counts = [0usize; 6];
        let n = 200_000;
        let mut state = 7;
        for _ in 0..n {
            counts[bounds.sample_excess(0, || lcg(&mut state))] += 1;
        }
        assert!((bounds.excess_weight(0) - 4.5).abs() < 1e-12);
        for (k, expected) in [0.0, 1.0, 0.0, 3.0, 0.0, 0.5].iter().enumerate() {
            let p = expected / 4.5;
            let got = counts[k] as f64 / n as f64;
            let sigma = (p * (1.0 - p) / n as f64).sqrt();
            assert!((got - p).abs() < 5.0 * sigma + 1e-12, "{k}: {got} vs {p}");
        }
    }
}
