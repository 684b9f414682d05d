//! Prediction of events. A pair's contact time is computed free of cancellation, and a pair
//! found overlapping while approaching is made to collide at once rather than pushed apart
//! (the rule of Bannerman et al., B.2). A particle's scan tests the partners in its
//! neighbour cells (or its neighbour list) and keeps the earliest collision, or gives every
//! one to a queue that keeps them all; its next cell crossing, or the expiry of its list,
//! completes its predictions.

use super::cells::{NIL, Slide, Visit, fold};
use super::storage::State;
use super::{Edmd, Event, EventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::prefetch;
use crate::shear::ShearState;

/// Face code of a neighbour-list expiry event (an axis beyond any dimension).
const EXPIRY_FACE: u32 = 2 * 8;

/// Time until an approaching pair at separation `dr` with relative velocity `dv` reaches the
/// squared contact distance `sigma_sq`: whether it can do so within `window` (approaching,
/// on course to touch, and not excluded by the bound t ≥ c/(−2b); the caller still compares
/// the time with its horizon), the time (of no meaning when not), and whether the pair
/// already overlaps while approaching (time 0, resolved at once instead of being pushed
/// apart).
#[inline(always)]
fn contact_time<V: Vector>(dr: V, dv: V, sigma_sq: f64, window: f64) -> (bool, f64, bool) {
    contact_time_within_reach(dr, dv, sigma_sq, -2.0 * window)
}

/// [`contact_time`] with the window given as `reach` = −2·window, which a scan computes
/// once per horizon instead of once per pair. The early reject c < (−2b)·window reads
/// c < b·reach: doubling is exact in binary, so both products round the same number and
/// the outcome is bit for bit the same.
#[inline(always)]
fn contact_time_within_reach<V: Vector>(
    dr: V,
    dv: V,
    sigma_sq: f64,
    reach: f64,
) -> (bool, f64, bool) {
    let b = dr.dot(dv);
    let c = dr.length_squared() - sigma_sq;
    let disc = b * b - dv.length_squared() * c;
    // Approaching, on course to touch, and (the root being at least c/(−2b)) able to beat
    // the window. Overlapping approaching pairs pass all three (disc ≥ b², c ≤ 0 < −2b·w).
    // The tests are combined without short-circuits: each alone is close to a coin flip,
    // and one rarely taken branch costs less than three mispredicted ones.
    let hit = (b < 0.0) & (disc >= 0.0) & (c < b * reach);
    // Computed whether or not it is needed: cheaper than a branch that is a coin flip.
    let t = c.max(0.0) / (disc.max(0.0).sqrt() - b);
    (hit, t, (c <= 0.0) & hit)
}

/// One particle's collision prediction against candidate partners: the state every pair
/// test needs, and the earliest collision found so far.
struct PairScan<'a, const D: usize, Q>
where
    Dim<D>: Dimension,
{
    state: &'a [State<D>],
    /// Squared contact distances of k's species with each species.
    sigma2: &'a [f64],
    stamps: &'a [u64],
    queue: &'a mut Q,
    k: usize,
    /// k's position and velocity at `now`.
    rk: VecD<D>,
    vk: VecD<D>,
    now: f64,
    stamp: u64,
    keep_all: bool,
    /// Collisions at or after this time are of no use.
    horizon: f64,
    best: Event,
    overlaps: u64,
}

impl<const D: usize, Q: EventQueue> PairScan<'_, D, Q>
where
    Dim<D>: Dimension,
{
    /// Separation r_k − r_l at `now`, with l's image displaced by `shift`.
    #[inline(always)]
    fn separation(&self, l: usize, shift: VecD<D>) -> VecD<D> {
        let sl = &self.state[l];
        self.rk - (sl.r + sl.v * (self.now - sl.t) + shift)
    }

    /// Tests the pair (k, l) at separation `dr`, l's image moving at `vshift` along x
    /// relative to l: keeps or pushes its collision when it comes before the horizon.
    #[inline(always)]
    fn test(&mut self, l: usize, dr: VecD<D>, vshift: f64) {
        let sl = &self.state[l];
        let mut dv = self.vk - sl.v;
        dv[0] -= vshift;
        let sigma_sq = self.sigma2[sl.species as usize];
        let (hit, dt, overlapping) = contact_time(dr, dv, sigma_sq, self.horizon - self.now);
        self.overlaps += u64::from(overlapping);
        let t = self.now + dt;
        if hit & (t < self.horizon) {
            let e = Event::collision(t, self.k, l, self.stamp, self.stamps[l]);
            if self.keep_all {
                self.queue.push_collision(e);
            } else {
                self.best = e;
                self.horizon = t;
            }
        }
    }
}

impl<const D: usize, Q: EventQueue> PairScan<'_, D, Q>
where
    Dim<D>: Dimension,
{
    /// [`Self::test`] for every particle of the cell lists starting at `heads` (cells with
    /// no image shift, no sliding), keeping only the earliest collision: the same tests in
    /// the same order, with the running minimum in registers and the event built once at
    /// the end (1.3 % of the instructions of a collision of elastic spheres at φ = 0.4,
    /// `docs/performance.md`).
    #[inline(always)]
    fn earliest_in_cells(&mut self, heads: &[u32], next: &[u32]) {
        debug_assert!(!self.keep_all);
        let (state, sigma2, k) = (self.state, self.sigma2, self.k);
        let (rk, vk, now) = (self.rk, self.vk, self.now);
        let mut horizon = self.horizon;
        let mut reach = -2.0 * (horizon - now);
        let mut best = usize::MAX;
        let mut overlaps = 0u64;
        // Equal lengths let the one bounds check of `state[p]` cover `next[p]` too.
        let next = &next[..state.len()];
        for &head in heads {
            let mut l = head;
            loop {
                let p = l as usize;
                let sl = &state[p];
                l = next[p];
                if p != k {
                    let dr = rk - (sl.r + sl.v * (now - sl.t));
                    let dv = vk - sl.v;
                    let sigma_sq = sigma2[sl.species as usize];
                    let (hit, dt, overlapping) = contact_time_within_reach(dr, dv, sigma_sq, reach);
                    overlaps += u64::from(overlapping);
                    let t = now + dt;
                    if hit & (t < horizon) {
                        best = p;
                        horizon = t;
                        reach = -2.0 * (horizon - now);
                    }
                }
                if l == NIL {
                    break;
                }
            }
        }
        self.overlaps += overlaps;
        if best != usize::MAX {
            self.best = Event::collision(horizon, k, best, self.stamp, self.stamps[best]);
            self.horizon = horizon;
        }
    }
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    pub(super) fn rebuild_queue(&mut self) {
        self.queue.reset(self.state.len());
        for k in 0..self.state.len() {
            self.predict_all(k);
        }
        self.watch_events = self.counts.processed;
        self.watch_time = self.time;
    }

    /// The next cell crossing of particle k, from its stored state.
    #[inline]
    fn crossing_event(&self, k: usize) -> Event {
        let s = self.state[k];
        if let Some(lists) = &self.lists {
            // Leaves the ball of radius δ around its list centre: |d + v t|² = δ².
            let d = s.r + s.v * (self.time - s.t) - lists.centre[k];
            let a = s.v.length_squared();
            if a == 0.0 {
                return Event::NONE;
            }
            let b = d.dot(s.v);
            let c = d.length_squared() - lists.half * lists.half;
            let dt = if c >= 0.0 {
                0.0
            } else {
                let q = (b * b - a * c).sqrt();
                if b > 0.0 { -c / (b + q) } else { (q - b) / a }
            };
            return Event::crossing(self.time + dt, k, EXPIRY_FACE, self.stamps[k]);
        }
        let c = self.grid.coords_of(k);
        let mut best = f64::INFINITY;
        let mut face = 0u32;
        for a in 0..D {
            let w = self.grid.width[a];
            if a == 0 && self.grid.sliding {
                // Relative to the row, from the cell centre, at the current time (the stored
                // state may be far behind).
                let v = s.v[0] - self.row_velocity[c[1]];
                let lag = self.time - s.t;
                let xi = s.r[0] + s.v[0] * lag - self.row_offset(c[1], self.time);
                let d = fold(
                    xi - (c[0] as f64 + 0.5) * w,
                    self.length[0],
                    self.inv_length[0],
                );
                if v > 0.0 {
                    best = lag + (0.5 * w - d) / v;
                    face = 1;
                } else if v < 0.0 {
                    best = lag + (-0.5 * w - d) / v;
                    face = 0;
                }
                continue;
            }
            // The sign of v and the earliest axis are coin flips: both are selected without
            // a branch.
            let v = s.v[a];
            let up = v > 0.0;
            let edge = (c[a] as f64 + f64::from(u8::from(up))) * w;
            let t = if v != 0.0 {
                (edge - s.r[a]) / v
            } else {
                f64::INFINITY
            };
            face = core::hint::select_unpredictable(t < best, 2 * a as u32 + u32::from(up), face);
            best = t.min(best);
        }
        if best == f64::INFINITY {
            return Event::NONE;
        }
        let time = (s.t + best).max(self.time);
        Event::crossing(time, k, face, self.stamps[k])
    }

    /// Schedules the next cell crossing of particle k.
    #[inline]
    pub(super) fn schedule_crossing(&mut self, k: usize) {
        let e = self.crossing_event(k);
        self.queue.push_crossing(e);
    }

    /// Predicts collisions of particle k with the particles of the neighbour cells selected
    /// by `visit`. A queue that keeps every event receives each prediction; otherwise the
    /// earliest one before `horizon` is returned and nothing is pushed.
    #[inline]
    fn scan(&mut self, k: usize, visit: Visit, horizon: f64) -> Event {
        let now = self.time;
        let sk = self.state[k];
        let s = self.pairs.species();
        let keep_all = self.queue.keeps_every_event();
        // Only sheared walks need the images' offset.
        let slide = if S::SHEARED {
            self.slide()
        } else {
            Slide::UNSHEARED
        };
        let mut pairs = PairScan {
            state: &self.state,
            sigma2: &self.sigma2[sk.species as usize * s..][..s],
            stamps: &self.stamps,
            queue: &mut self.queue,
            k,
            rk: sk.r + sk.v * (now - sk.t),
            vk: sk.v,
            now,
            stamp: self.stamps[k],
            keep_all,
            horizon,
            best: Event::NONE,
            overlaps: 0,
        };
        if let Some(lists) = &self.lists {
            debug_assert_eq!(visit, Visit::All);
            let (length, inv_length) = (self.length, self.inv_length);
            let partners = lists.partners(k);
            // The partner states are scattered in memory: request them all before the first
            // is needed, so that their loads overlap.
            for &l in partners {
                prefetch::line(&pairs.state[l as usize]);
            }
            for &l in partners {
                let li = l as usize;
                let mut dr = pairs.separation(li, VecD::<D>::ZERO);
                for a in 0..D {
                    dr[a] = fold(dr[a], length[a], inv_length[a]);
                }
                pairs.test(li, dr, 0.0);
            }
        } else {
            let grid = &self.grid;
            let coords = grid.coords_of(k);
            // A queue that keeps every event takes the general walk below, which gives
            // interior cells the same zero shifts in the same order.
            if !S::SHEARED
                && !keep_all
                && matches!(visit, Visit::All | Visit::Layer(..))
                && grid.is_interior(coords)
            {
                // No image shifts: the heads alone, and a separation without the shift.
                let mut heads = [NIL; 27];
                let count = grid.occupied_interior(coords, visit, &mut heads);
                for &head in &heads[..count] {
                    prefetch::element(pairs.state, head as usize);
                }
                pairs.earliest_in_cells(&heads[..count], &grid.next);
            } else if !S::SHEARED && matches!(visit, Visit::All | Visit::Layer(..)) {
                let mut occupied = [(NIL, VecD::<D>::ZERO); 27];
                let count = grid.occupied_unsheared(coords, visit, &mut occupied);
                // The first particles' states are scattered: request them all before the
                // first is needed.
                for &(head, _) in &occupied[..count] {
                    prefetch::line(&pairs.state[head as usize]);
                }
                for &(head, shift) in &occupied[..count] {
                    grid.for_each_from(head, |l| {
                        if l != k {
                            let dr = pairs.separation(l, shift);
                            pairs.test(l, dr, 0.0);
                        }
                    });
                }
            } else {
                let sliding = grid.sliding;
                let (lx, inv_lx) = (self.length[0], self.inv_length[0]);
                let mut occupied = [(NIL, VecD::<D>::ZERO, 0.0); 36];
                let count = grid.occupied(coords, &slide, visit, &mut occupied);
                for &(head, _, _) in &occupied[..count] {
                    prefetch::line(&pairs.state[head as usize]);
                }
                for &(head, shift, vshift) in &occupied[..count] {
                    grid.for_each_from(head, |l| {
                        if l != k {
                            let mut dr = pairs.separation(l, shift);
                            if sliding {
                                dr[0] = fold(dr[0], lx, inv_lx);
                            }
                            pairs.test(l, dr, vshift);
                        }
                    });
                }
            }
        }
        let (best, overlaps) = (pairs.best, pairs.overlaps);
        self.counts.overlaps_resolved += overlaps;
        best
    }

    /// Scans part of k's neighbourhood and keeps the earliest collision in the queue.
    #[inline]
    pub(super) fn scan_into_queue(&mut self, k: usize, visit: Visit) {
        let horizon = self.queue.horizon(k);
        let best = self.scan(k, visit, horizon);
        if best.time < f64::INFINITY {
            self.queue.push_collision(best);
        }
    }

    /// Invalidates and predicts everything for particle k.
    #[inline]
    pub(super) fn predict_all(&mut self, k: usize) {
        let crossing = self.crossing_event(k);
        if self.queue.keeps_every_event() {
            self.queue.push_crossing(crossing);
            self.scan(k, Visit::All, f64::INFINITY);
        } else {
            let best = self.scan(k, Visit::All, f64::INFINITY);
            self.queue.replace(k, best, crossing);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::contact_time;
    use glam::DVec2;

    #[test]
    fn contact_time_of_approaching_receding_grazing_and_overlapping_pairs() {
        let approach = DVec2::new(-1.0, 0.0);
        // Head-on from distance 3 at closing speed 1 with σ = 1: contact after 2.
        let (hit, t, overlapping) = contact_time(DVec2::new(3.0, 0.0), approach, 1.0, 10.0);
        assert!(hit && !overlapping);
        assert!((t - 2.0).abs() < 1e-15, "t = {t}");
        // An infinite window accepts it. The window test is the early reject t ≥ c/(−2b)
        // = 8/6: below that it fails; above, the caller compares t with its horizon.
        assert!(contact_time(DVec2::new(3.0, 0.0), approach, 1.0, f64::INFINITY).0);
        assert!(!contact_time(DVec2::new(3.0, 0.0), approach, 1.0, 1.3).0);
        let (hit, t, _) = contact_time(DVec2::new(3.0, 0.0), approach, 1.0, 1.9);
        assert!(hit && t > 1.9);
        // Receding, or passing by with impact parameter 1.5 > σ: never.
        assert!(!contact_time(DVec2::new(3.0, 0.0), -approach, 1.0, f64::INFINITY).0);
        assert!(!contact_time(DVec2::new(3.0, 1.5), approach, 1.0, f64::INFINITY).0);
        // Impact parameter 0.6: contact when the x-separation is 0.8.
        let (hit, t, _) = contact_time(DVec2::new(3.0, 0.6), approach, 1.0, 10.0);
        assert!(hit && (t - 2.2).abs() < 1e-14, "t = {t}");
        // Overlapping and approaching: at once, flagged. Overlapping and receding: left
        // alone.
        assert_eq!(
            contact_time(DVec2::new(0.9, 0.0), approach, 1.0, 5.0),
            (true, 0.0, true)
        );
        assert!(!contact_time(DVec2::new(0.9, 0.0), -approach, 1.0, 5.0).0);
        // At rest relative to each other: never, even with an infinite window.
        assert!(!contact_time(DVec2::new(3.0, 0.0), DVec2::ZERO, 1.0, f64::INFINITY).0);
    }
}
