//! The exact scheme's candidate loop with per-particle speed bounds.
//!
//! Pairs are proposed at a rate ∝ b_k + b_ℓ and thinned by |g|/(b_k + b_ℓ). Per pair type the
//! proposal categories are the velocity parts, which draw the first particle by its bound from
//! species i or from species j, and under Enskog shear the shift part, which draws both
//! uniformly. The frozen part's candidates, whose rates are fixed for the epoch, are drawn ahead
//! of the one being tested and their memory requested from the cache; the excess part runs
//! beside them as a second Poisson process whose rate changes at collisions. The loop reads a
//! candidate's particles without bounds checks: every pick the frozen part can draw is checked
//! once per epoch to resolve in range, and the excess part checks its own pairs.

use rand::{Rng, RngExt};

use super::bounds::{FrozenSampler, Pick};
use super::flight::flight_bound2;
use super::sampling::Samplers;
use super::{Esmc, larger, smaller};
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::observe::Observer;
use crate::prefetch;
use crate::shear::ShearState;
use crate::solver::StepStats;

/// One proposal category of the bound majorant, with what [`Esmc::draw_frozen`] and
/// [`Esmc::resolve`] need to select a pair from it without further look-ups.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct Category {
    /// The velocity part's rate over the weight W = Σ c_k of `species`.
    coefficient: f64,
    /// The species drawn first: by bound in the velocity parts, uniformly in the
    /// shift part.
    species: usize,
    /// First storage index and particle count of `species` and of the other species, whose
    /// particle is drawn uniformly.
    offset: usize,
    count: usize,
    partner_offset: usize,
    partner_count: usize,
    /// Both particles are of one species (the partner is drawn among the others).
    same: bool,
    /// The first particle drawn is the pair's second (species j): the velocity part with
    /// the weighted particle from species j and the partner uniform in i.
    swapped: bool,
    ty: usize,
    /// A velocity part (the first particle by its bound, thinned by |g|/(b_k + b_ℓ)), or
    /// else the shift part (both uniform, σ̂ from the shift's law).
    velocity_part: bool,
}

impl Category {
    /// Whether the category is one that [`Esmc::build_categories`] makes for its pair type
    /// among `types`, with the species stored at `offsets`, as far as the particles it draws
    /// go (a restored checkpoint is checked). The types' species must be below
    /// `offsets.len() - 1`.
    #[cfg(feature = "serde")]
    pub(super) fn fits(&self, types: &[super::PairType], offsets: &[usize]) -> bool {
        let Some(&super::PairType { i, j, .. }) = types.get(self.ty) else {
            return false;
        };
        let range = |s: usize| (offsets[s], offsets[s + 1] - offsets[s]);
        let (first, partner) = if self.swapped { (j, i) } else { (i, j) };
        self.species == first
            && self.same == (i == j)
            && (self.offset, self.count) == range(first)
            && (self.partner_offset, self.partner_count) == range(partner)
    }

    /// Whether every candidate drawn from `pick` of this category has its particles and its
    /// pair type in range: the pick's member positions lie in the category's species, whose
    /// range and the partners' lie among the `particles`, a partner other than the first
    /// exists, and the type is one of `types`. Members are storage indices of their own
    /// species (see [`EpochBounds::rebuild`]), so a member less the offset is below `count`.
    ///
    /// [`EpochBounds::rebuild`]: super::bounds::EpochBounds::rebuild
    fn resolves_in_range(&self, pick: &Pick, particles: usize, types: usize) -> bool {
        let (start, end) = (
            pick.start as usize,
            pick.start as usize + pick.count as usize,
        );
        pick.count > 0
            && self.offset <= start
            && end <= self.offset + self.count
            && self.offset + self.count <= particles
            && self.partner_count > usize::from(self.same)
            && self.partner_offset + self.partner_count <= particles
            && self.ty < types
    }

    /// Pushes `pick` of this category with `weight` to `sampler`, asserting first that a
    /// pick the sampler keeps (a positive weight) [resolves in range](Self::resolves_in_range)
    /// of `(particles, types)`.
    fn push_checked(
        &self,
        sampler: &mut FrozenSampler,
        pick: Pick,
        weight: f64,
        (particles, types): (usize, usize),
    ) {
        if weight > 0.0 {
            assert!(self.resolves_in_range(&pick, particles, types));
        }
        sampler.push(pick, weight);
    }
}

/// A candidate of the bound majorant: its time, pair type and particles, and whether it
/// is of a velocity part (thinned by |g|/(b_k + b_ℓ)) or of the shift part.
///
/// Drawn from a pick that [`Category::resolves_in_range`], or from the excess part (which
/// checks its pair), its `k` and `l` are below the number of particles and its `ty` below
/// that of pair types: the candidate loop reads them without bounds checks.
#[derive(Debug, Clone, Copy, Default)]
struct Candidate {
    time: f64,
    ty: u32,
    k: u32,
    l: u32,
    velocity_part: bool,
}

/// A frozen-part candidate drawn but not yet resolved to its particles: the category, the
/// member position in the level groups, and the partner's random bits.
#[derive(Debug, Clone, Copy, Default)]
struct Drawn {
    time: f64,
    category: u32,
    position: u32,
    partner: u64,
}

/// How many frozen-part candidates are drawn ahead of the one being tested. A candidate is
/// drawn (and its member position requested from the cache) [`LOOKAHEAD`] candidates before its
/// test, resolved to its particles (and their velocities and bounds requested)
/// [`RESOLVE_AHEAD`] before it: two dependent cache misses, both off the critical path.
const LOOKAHEAD: usize = 8;
/// See [`LOOKAHEAD`].
const RESOLVE_AHEAD: usize = 4;

/// The state of one epoch's candidate loop of the bound majorant (`Esmc::bounds_step`).
struct BoundsLoop {
    /// The work counters at the epoch start.
    start: [u64; 3],
    /// The epoch's end.
    end: f64,
    /// The mean time between frozen candidates.
    mean_gap: f64,
    /// Frozen candidates drawn ahead, in a ring from `head`: the next [`RESOLVE_AHEAD`]
    /// are resolved to their pairs in `resolved`.
    drawn: [Drawn; LOOKAHEAD],
    resolved: [Candidate; LOOKAHEAD],
    /// The time of the last frozen candidate drawn.
    last: f64,
    head: usize,
    /// The excess part's clock: its rate, the time it last changed, and what is left of
    /// the standard exponential that ends its current waiting time, in units of the
    /// integrated rate. The next frozen candidate comes first unless the rate over the
    /// time to it uses that up: a product and a comparison, where a deadline in time would
    /// need a division after every collision, at the end of its chain of dependent
    /// operations.
    excess_rate: f64,
    excess_since: f64,
    excess_left: f64,
}

/// ⌊x n / 2^64⌋: an index below `n` from 64 random bits (Lemire's multiply; the bias is
/// below n/2^64).
#[inline(always)]
fn below(x: u64, n: usize) -> usize {
    ((u128::from(x) * n as u128) >> 64) as usize
}

/// A partner index uniform over the `n` particles of its species, from the uniform bits `x`:
/// for a pair of one species (`same`), uniform over the n − 1 others than `p`.
#[inline(always)]
fn uniform_partner(x: u64, p: usize, same: bool, n: usize) -> usize {
    // Without a branch: whether the pair is of one species changes from one candidate to
    // the next at random.
    let same = usize::from(same);
    let q = below(x, n - same);
    q + (same & usize::from(q >= p))
}

impl<const D: usize, K: EnskogCollision + Clone, S: ShearState<D>> Esmc<D, K, S>
where
    Dim<D>: Dimension,
{
    /// [`Self::current_velocity`] without a bounds check, for the candidate loop.
    ///
    /// # Safety
    ///
    /// `k` must be below the number of particles.
    #[inline(always)]
    unsafe fn current_velocity_unchecked<const SHEARED: bool>(
        &self,
        k: usize,
        lag: f64,
    ) -> VecD<D> {
        // SAFETY: the caller's precondition.
        let v = unsafe { *self.velocities.get_unchecked(k) };
        self.streamed::<SHEARED>(v, lag)
    }

    /// The proposal categories of the bound majorant, built once: for each pair type the
    /// velocity part with the weighted particle drawn from species i, from species j (i ≠ j
    /// only), and under Enskog shear the shift part.
    fn build_categories(&mut self) {
        let b1 = Dim::<D>::hemisphere_moment(1);
        let shifted = S::SHEARED && !self.dilute;
        self.categories.clear();
        for (ty, pt) in self.species_of_type.iter().enumerate() {
            let (oi, oj) = (self.offsets[pt.i], self.offsets[pt.j]);
            let (ni, nj) = (self.offsets[pt.i + 1] - oi, self.offsets[pt.j + 1] - oj);
            let same = pt.i == pt.j;
            // Σ_pairs (c_k + c_ℓ) = N_j W_i + N_i W_j, or (N_i − 1) W_i for i = j.
            let (side_i, side_j) = if same {
                (ni as f64 - 1.0, 0.0)
            } else {
                (nj as f64, ni as f64)
            };
            let from_i = Category {
                coefficient: pt.kernel * b1 * side_i,
                species: pt.i,
                offset: oi,
                count: ni,
                partner_offset: oj,
                partner_count: nj,
                same,
                swapped: false,
                ty,
                velocity_part: true,
            };
            self.categories.push(from_i);
            if !same {
                self.categories.push(Category {
                    coefficient: pt.kernel * b1 * side_j,
                    species: pt.j,
                    offset: oj,
                    count: nj,
                    partner_offset: oi,
                    partner_count: ni,
                    swapped: true,
                    velocity_part: true,
                    ..from_i
                });
            }
            if shifted {
                self.categories.push(Category {
                    coefficient: 0.0,
                    velocity_part: false,
                    ..from_i
                });
            }
        }
        // Per species, the sum of the coefficients of the velocity parts that draw it by
        // weight: the excess rate is Σ_i coefficient_i Σ_(k∈i) E_k.
        let mut coefficients = vec![0.0; self.table.species()];
        for c in self.categories.iter().filter(|c| c.velocity_part) {
            coefficients[c.species] += c.coefficient;
        }
        self.bounds.set_excess_coefficients(&coefficients);
    }

    /// The frozen part's sampler and total rate for the epoch. A velocity part has rate
    /// kernel · B_1 · (N_j W_i or N_i W_j), W_i = Σ_(k∈i) F_k, split over the levels of
    /// species i by their weights; the shift part has rate M_ij · kernel · Q_d |a| σ_ij (set
    /// at the epoch start by [`Self::refresh_shift_bounds`]) over uniform first particles.
    ///
    /// Every pick it lets the sampler draw is checked to resolve to particles in range
    /// ([`Category::resolves_in_range`]): the candidate loop reads them without bounds
    /// checks.
    #[inline]
    fn refresh_category_rates(&mut self) {
        self.sampler.clear();
        let range = (self.velocities.len(), self.species_of_type.len());
        for (c, cat) in self.categories.iter().enumerate() {
            let category = c as u32;
            if cat.velocity_part {
                for (start, count, weight) in self.bounds.levels(cat.species) {
                    let pick = Pick {
                        category,
                        start,
                        count,
                    };
                    cat.push_checked(&mut self.sampler, pick, cat.coefficient * weight, range);
                }
            } else {
                let ty = &self.species_of_type[cat.ty];
                // The member list is a permutation of the species, so a uniform member
                // of all of it is a uniform particle, drawn the same way as a level's.
                let pick = Pick {
                    category,
                    start: cat.offset as u32,
                    count: cat.count as u32,
                };
                let weight = ty.pairs * ty.kernel * ty.shift_bound;
                cat.push_checked(&mut self.sampler, pick, weight, range);
            }
        }
        self.sampler.build();
        self.total_rate = self.sampler.total();
    }

    /// The pair (k, ℓ) of category `cat` whose first particle, of `cat.species`, has index
    /// `p` in its species, and whose partner comes from the random bits `x`.
    #[inline(always)]
    fn pair_of(cat: &Category, p: usize, x: u64, time: f64) -> Candidate {
        let q = uniform_partner(x, p, cat.same, cat.partner_count);
        let (first, second) = (cat.offset + p, cat.partner_offset + q);
        let (k, l) = if cat.swapped {
            (second, first)
        } else {
            (first, second)
        };
        Candidate {
            time,
            ty: cat.ty as u32,
            k: k as u32,
            l: l as u32,
            velocity_part: cat.velocity_part,
        }
    }

    /// Draws a candidate of the frozen part at `time`: a category and level by their
    /// frozen rate, then a member of the level uniformly (for the shift part a member of the
    /// whole species) and its partner uniformly. It depends on nothing a collision
    /// changes. The member is read when the candidate is resolved ([`Self::resolve`]); its
    /// memory is requested from the cache now.
    #[inline(always)]
    ///
    /// Only called while the frozen part's rate is positive, so the sampler holds a pick.
    fn draw_frozen(&mut self, time: f64) -> Drawn {
        // SAFETY: the frozen rate is the sampler's total, positive by the precondition.
        let pick = unsafe { self.sampler.sample(self.rng.next_u64()) };
        // SAFETY: a pick holds the index of the category it was pushed for, and the
        // categories do not change once built.
        let cat = unsafe { self.categories.get_unchecked(pick.category as usize) };
        let partner = self.rng.next_u64();
        // The partner's index takes the high word of its bits times the partner count; the
        // low word is uniform given it, and draws the member.
        let choices = cat.partner_count - usize::from(cat.same);
        let spare = (u128::from(partner) * choices as u128) as u64;
        let position = pick.start as usize + below(spare, pick.count as usize);
        // SAFETY: the pick resolves in range, and the position is below its end.
        prefetch::line(unsafe { self.bounds.member_slot_unchecked(position) });
        Drawn {
            time,
            category: pick.category,
            position: position as u32,
            partner,
        }
    }

    /// The candidate pair of a drawn frozen-part candidate, with its memory requested from
    /// the cache.
    #[inline(always)]
    fn resolve(&self, drawn: &Drawn) -> Candidate {
        // SAFETY: as in `draw_frozen`, which drew the category and the position.
        let cat = unsafe { self.categories.get_unchecked(drawn.category as usize) };
        // SAFETY: `draw_frozen` drew the position below the end of a pick that resolves in
        // range, so it is below the number of particles.
        let p = unsafe { self.bounds.member_unchecked(drawn.position as usize) } - cat.offset;
        let candidate = Self::pair_of(cat, p, drawn.partner, drawn.time);
        self.prefetch(&candidate);
        candidate
    }

    /// A candidate of the excess part at `time`, whose rate `rate` must be positive: a
    /// velocity category by its excess rate, one particle with probability ∝ E_k and its
    /// partner uniformly. `None` where the rate is only the rounding of its running sums
    /// (every excess of the epoch gone again): such a candidate proposes no pair.
    #[inline]
    fn excess_candidate(&mut self, time: f64, rate: f64) -> Option<Candidate> {
        let mut target = self.rng.random::<f64>() * rate;
        let mut chosen = None;
        for (c, cat) in self.categories.iter().enumerate() {
            if !cat.velocity_part {
                continue;
            }
            let w = cat.coefficient * self.bounds.excess_weight(cat.species);
            if w > 0.0 {
                chosen = Some(c);
                if target < w {
                    break;
                }
                target -= w;
            }
        }
        let cat = self.categories[chosen?];
        let rng = &mut self.rng;
        let k = self.bounds.sample_excess(cat.species, || rng.next_u64())?;
        let candidate = Self::pair_of(&cat, k - cat.offset, self.rng.next_u64(), time);
        // The loop reads the pair without bounds checks (see `Candidate`); this part is
        // rare enough to check it.
        let n = self.velocities.len() as u32;
        assert!(candidate.k < n && candidate.l < n);
        assert!((candidate.ty as usize) < self.species_of_type.len());
        Some(candidate)
    }

    /// Hints the cache to load what testing `candidate` reads.
    #[inline(always)]
    fn prefetch(&self, candidate: &Candidate) {
        let (k, l) = (candidate.k as usize, candidate.l as usize);
        // SAFETY: a candidate's particles are in range (see `Candidate`).
        unsafe {
            prefetch::object(self.velocities.get_unchecked(k));
            prefetch::object(self.velocities.get_unchecked(l));
            // A bound (16 bytes, aligned to 16) never straddles two cache lines, so its
            // first byte's line is all of it.
            prefetch::line(self.bounds.get_unchecked(k));
            prefetch::line(self.bounds.get_unchecked(l));
        }
    }

    /// Starts an epoch of the exact scheme with per-particle bounds, ending at `end`: the
    /// frozen bounds, level groups and alias table, and the first candidates drawn ahead.
    fn begin_bounds_epoch<const SHEARED: bool>(&mut self, end: f64) -> BoundsLoop {
        let start = self.work_counters();
        // Each particle's frozen bound is the largest speed of its own free flight over the
        // epoch, from the stored velocity at the reference time: the first and the last
        // candidate times bracket every lag.
        let lags = (self.time - self.reference_time, end - self.reference_time);
        for i in 0..self.table.species() {
            let range = self.offsets[i]..self.offsets[i + 1];
            let shear = self.shear;
            self.bounds.rebuild(i, &self.velocities[range], |v| {
                flight_bound2::<D, SHEARED, S>(&shear, v, lags)
            });
        }
        self.refresh_shift_bounds();
        if self.categories.is_empty() {
            self.build_categories();
        }
        self.refresh_category_rates();
        let mean_gap = 1.0 / self.total_rate;
        let mut drawn = [Drawn::default(); LOOKAHEAD];
        let mut resolved = [Candidate::default(); LOOKAHEAD];
        let mut last = self.time;
        if self.total_rate > 0.0 {
            for slot in &mut drawn {
                last += self.exponential() * mean_gap;
                *slot = self.draw_frozen(last);
            }
            for a in 0..RESOLVE_AHEAD {
                resolved[a] = self.resolve(&drawn[a]);
            }
        } else {
            // No frozen candidates (every particle at rest): only the excess part proposes.
            resolved[0].time = f64::INFINITY;
        }
        BoundsLoop {
            start,
            end,
            mean_gap,
            drawn,
            resolved,
            last,
            head: 0,
            excess_rate: 0.0,
            excess_since: self.time,
            excess_left: self.exponential(),
        }
    }

    /// One arrival of the epoch's candidate loop ([`Self::begin_bounds_epoch`]): a frozen or
    /// excess candidate, tested and, if accepted, collided. False once the epoch's end is
    /// reached.
    #[inline(always)]
    fn bounds_step<const SHEARED: bool, const SHIFT: bool, O: Observer<D> + ?Sized>(
        &mut self,
        st: &mut BoundsLoop,
        observer: &mut O,
    ) -> bool {
        let end = st.end;
        let mean_gap = st.mean_gap;
        let frozen_next = st.resolved[st.head].time;
        // Without frozen candidates the time is infinite, and 0 × ∞ is NaN: no arrival.
        let from_excess = st.excess_rate * (frozen_next - st.excess_since) >= st.excess_left;
        let candidate = if from_excess {
            // The arrival time, which rounding could put a few ulps after the frozen
            // candidate's.
            let arrival = smaller(
                st.excess_since + larger(st.excess_left, 0.0) / st.excess_rate,
                frozen_next,
            );
            if arrival >= end {
                return false;
            }
            // The waiting time is used up; the next one is a fresh exponential.
            st.excess_since = arrival;
            st.excess_left = self.exponential();
            let Some(candidate) = self.excess_candidate(arrival, st.excess_rate) else {
                return true;
            };
            candidate
        } else {
            let candidate = st.resolved[st.head];
            if candidate.time >= end {
                return false;
            }
            let later = (st.head + RESOLVE_AHEAD) % LOOKAHEAD;
            st.resolved[later] = self.resolve(&st.drawn[later]);
            st.last += self.exponential() * mean_gap;
            st.drawn[st.head] = self.draw_frozen(st.last);
            st.head = (st.head + 1) % LOOKAHEAD;
            candidate
        };
        let next = candidate.time;
        self.time = next;
        self.candidates += 1;
        let (ty, k, l) = (
            candidate.ty as usize,
            candidate.k as usize,
            candidate.l as usize,
        );
        // SAFETY: a candidate's type and particles are in range (see `Candidate`).
        let pt = unsafe { *self.species_of_type.get_unchecked(ty) };
        let lag = next - self.reference_time;
        // SAFETY: `k` and `l` are a candidate's particles, below the number of particles
        // (see `Candidate`).
        let (vk, vl) = unsafe {
            (
                self.current_velocity_unchecked::<SHEARED>(k, lag),
                self.current_velocity_unchecked::<SHEARED>(l, lag),
            )
        };
        let g = vk - vl;
        let (n, s) = if !SHIFT || candidate.velocity_part {
            // SAFETY: `k` and `l` are a candidate's particles, in range (see `Candidate`).
            let bound =
                unsafe { self.bounds.get_unchecked(k).total + self.bounds.get_unchecked(l).total };
            let g2 = g.length_squared();
            debug_assert!(
                g2.sqrt() <= bound * (1.0 + 1e-9),
                "bound majorant violated: |g| = {} > {bound}",
                g2.sqrt()
            );
            // u b < |g| compared squared: the test need not wait for the square root,
            // which only an accepted candidate needs.
            let threshold = self.rng.random::<f64>() * bound;
            if threshold * threshold >= g2 {
                return true;
            }
            // σ̂ = w/|w|, with w = A/|w| the approach speed's velocity part and
            // B/|w|² its shift. The shift's thinning of `thin_shifted`, multiplied
            // through by |w|², needs no division: s|w|² = A|w| + B > 0 and
            // u (A⁺|w| + B⁺) < A|w| + B.
            let (w, length, length2) =
                Dim::<D>::random_cosine_weighted_unnormalised(g, g2.sqrt(), g2, &mut self.rng);
            let a = w.dot(g);
            let b = if SHIFT {
                -pt.shift_scale * w[0] * w[1]
            } else {
                0.0
            };
            let scaled = a * length + b;
            // A NaN comes from a non-finite velocity, which the epoch reports.
            if scaled.is_nan() || scaled <= 0.0 {
                return true;
            }
            if SHIFT
                && self.rng.random::<f64>() * (larger(a, 0.0) * length + larger(b, 0.0)) >= scaled
            {
                return true;
            }
            // 1/|w|² runs beside the square root, not after it: the collision and the
            // bounds after it form one long chain of dependent operations.
            let inverse2 = 1.0 / length2;
            (w * (length * inverse2), scaled * inverse2)
        } else {
            let n = Dim::<D>::random_shear_weighted(-pt.shift_scale, &mut self.rng);
            let Some(s) = self.thin_shifted(pt.shift_scale, n, n.dot(g)) else {
                return true;
            };
            (n, s)
        };
        let lags = (lag, end - next);
        let (new_k, new_l) =
            self.perform_collision::<SHIFT, O>(ty, (k, vk), (l, vl), n, s, lags, observer);
        // The new velocities only need to be bounded for the rest of the epoch. They are
        // bounded from their values now, not from the stored ones streamed back: the
        // bound ends a long chain of dependent operations, and the two differ only by
        // the rounding of two streams, within the bounds' margin.
        let rest = (0.0, end - next);
        let (bk, bl) = (
            flight_bound2::<D, SHEARED, S>(&self.shear, new_k, rest),
            flight_bound2::<D, SHEARED, S>(&self.shear, new_l, rest),
        );
        // SAFETY: the species of a pair type, and a candidate's particles (see
        // `Candidate`), are in range.
        let ((raised_k, change_k), (raised_l, change_l)) = unsafe {
            (
                self.bounds.set_unchecked(pt.i, k, bk),
                self.bounds.set_unchecked(pt.j, l, bl),
            )
        };
        self.majorant_raises += u64::from(raised_k | raised_l);
        // The clock spends what the old rate used up to now; the rest waits at the new
        // rate (exact for a Poisson process with piecewise-constant rate). The rate is
        // a running sum in the loop's own variable.
        st.excess_left -= st.excess_rate * (next - st.excess_since);
        st.excess_since = next;
        st.excess_rate += change_k + change_l;
        true
    }

    /// Ends the epoch begun by [`Self::begin_bounds_epoch`]: the closing pass at its end.
    fn finish_bounds_epoch(&mut self, st: &BoundsLoop) -> StepStats {
        self.synchronise_with_sums(st.end);
        self.time = st.end;
        self.stats_since(st.start)
    }

    /// The exact scheme with per-particle speed bounds: a candidate pair is proposed with
    /// rate ∝ b_k + b_ℓ and thinned by |g|/(b_k + b_ℓ); directions follow the cosine law, and
    /// under Enskog shear a part with directions ∝ (−a σ̂_x σ̂_y)⁺ bounds the contact shift.
    ///
    /// The frozen part (and the shift part), whose rates are fixed for the epoch, is drawn
    /// [`LOOKAHEAD`] candidates ahead, their particles prefetched; the excess part runs as a
    /// second Poisson process whose rate changes at collisions. Its clock holds what is left
    /// of a standard exponential in units of the integrated rate, which each collision
    /// spends at the old rate: exact for a Poisson process with piecewise-constant rate.
    ///
    /// The loop is a function of its own: kept out of the epoch's driver, it compiles to
    /// faster code in 3D (bit-identical results; `docs/performance.md`).
    #[inline(never)]
    pub(super) fn exact_bounds_until<
        const SHEARED: bool,
        const SHIFT: bool,
        O: Observer<D> + ?Sized,
    >(
        &mut self,
        end: f64,
        observer: &mut O,
    ) -> StepStats {
        let mut st = self.begin_bounds_epoch::<SHEARED>(end);
        while self.bounds_step::<SHEARED, SHIFT, O>(&mut st, observer) {}
        self.finish_bounds_epoch(&st)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The once-per-epoch check that lets the candidate loop skip its bounds checks refuses
    /// every pick that could resolve outside the particles or the pair types.
    #[test]
    fn a_pick_resolves_in_range_only_within_its_species() {
        // Species 0 holds particles 0..4, species 1 the one particle 4.
        let cat = Category {
            coefficient: 1.0,
            species: 0,
            offset: 0,
            count: 4,
            partner_offset: 4,
            partner_count: 1,
            same: false,
            swapped: false,
            ty: 1,
            velocity_part: true,
        };
        let pick = |start, count| Pick {
            category: 0,
            start,
            count,
        };
        assert!(cat.resolves_in_range(&pick(0, 4), 5, 3));
        assert!(cat.resolves_in_range(&pick(2, 1), 5, 3));
        // Beyond the species, empty, beyond the particles, or an unknown type.
        assert!(!cat.resolves_in_range(&pick(3, 2), 5, 3));
        assert!(!cat.resolves_in_range(&pick(1, 0), 5, 3));
        assert!(!cat.resolves_in_range(&pick(0, 4), 4, 3));
        assert!(!cat.resolves_in_range(&pick(0, 4), 5, 1));
        // A pair within a species of one particle has no partner.
        let alone = Category {
            species: 1,
            offset: 4,
            count: 1,
            partner_offset: 4,
            partner_count: 1,
            same: true,
            ..cat
        };
        assert!(!alone.resolves_in_range(&pick(4, 1), 5, 3));
    }
}
