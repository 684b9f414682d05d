//! Event queues for event-driven dynamics (notes Part B.6).
//!
//! Every event carries the collision counters ("stamps") of the particles it was predicted
//! for; the solver discards an event whose stamps no longer match (per-particle
//! invalidation). Two interchangeable implementations sit behind [`EventQueue`]:
//!
//! - [`HeapQueue`]: every prediction goes into one binary heap (Rapaport 1980), stale entries
//!   are dropped when popped and purged when the heap grows beyond a multiple of N. Simple and
//!   the reference implementation.
//! - [`SingleEventQueue`]: each particle keeps only its earliest predicted collision and its
//!   next cell crossing, and a complete binary tournament tree over the particles yields the
//!   global minimum (Marín, Risso & Cordero, J. Comput. Phys. 109, 306 (1993); the
//!   "single event" scheme of Smallenburg, EPJE 45, 22 (2022)). When a popped collision is
//!   stale the owner is predicted again. No allocation after construction.
//!
//! Both pop events in increasing time with deterministic tie-breaking.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Flag in [`Event::other`] marking a cell-crossing event; the low bits hold the face.
const CROSSING: u32 = 1 << 31;

/// One predicted event: a collision of `owner` with `other`, or a cell crossing of `owner`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Absolute time of the event.
    pub time: f64,
    /// The particle that predicted the event.
    pub owner: u32,
    /// The collision partner, or the crossing flag with the face `2 axis + (direction > 0)`.
    pub other: u32,
    /// Collision counter of `owner` when the event was predicted.
    pub owner_stamp: u64,
    /// Collision counter of the partner when the event was predicted (0 for crossings).
    pub other_stamp: u64,
}

impl Event {
    /// The empty event at infinite time.
    pub const NONE: Event = Event {
        time: f64::INFINITY,
        owner: u32::MAX,
        other: u32::MAX,
        owner_stamp: 0,
        other_stamp: 0,
    };

    /// A collision of `owner` with `partner` at `time`.
    pub fn collision(
        time: f64,
        owner: usize,
        partner: usize,
        owner_stamp: u64,
        partner_stamp: u64,
    ) -> Self {
        Self {
            time,
            owner: owner as u32,
            other: partner as u32,
            owner_stamp,
            other_stamp: partner_stamp,
        }
    }

    /// A crossing of `owner` through the face `2 axis + (direction > 0)` of its cell.
    pub fn crossing(time: f64, owner: usize, face: u32, owner_stamp: u64) -> Self {
        Self {
            time,
            owner: owner as u32,
            other: CROSSING | face,
            owner_stamp,
            other_stamp: 0,
        }
    }

    /// True for cell crossings.
    #[inline]
    pub fn is_crossing(&self) -> bool {
        self.other & CROSSING != 0 && self.other != u32::MAX
    }

    /// The collision partner, `None` for crossings.
    #[inline]
    pub fn partner(&self) -> Option<usize> {
        (!self.is_crossing()).then_some(self.other as usize)
    }

    /// The crossed face as (axis, positive direction), `None` for collisions.
    #[inline]
    pub fn face(&self) -> Option<(usize, bool)> {
        self.is_crossing().then_some((
            ((self.other & !CROSSING) >> 1) as usize,
            self.other & 1 == 1,
        ))
    }

    /// Total order: time, then owner, then partner or face.
    #[inline]
    fn order(&self, other: &Self) -> Ordering {
        self.time
            .total_cmp(&other.time)
            .then(self.owner.cmp(&other.owner))
            .then(self.other.cmp(&other.other))
    }
}

/// A priority queue of predicted events with per-particle invalidation.
pub trait EventQueue: Send + core::fmt::Debug {
    /// Empties the queue and sizes it for `particles` particles.
    fn reset(&mut self, particles: usize);
    /// Schedules a collision predicted by `event.owner`.
    fn push_collision(&mut self, event: Event);
    /// Schedules the next cell crossing of `event.owner`, replacing a pending one.
    fn push_crossing(&mut self, event: Event);
    /// Drops the events owned by `particle` where the queue can; the others are recognised
    /// as stale by their stamps when popped.
    fn invalidate(&mut self, particle: usize);
    /// Collisions of `particle` at or after this time need not be pushed.
    fn horizon(&self, particle: usize) -> f64;
    /// Replaces everything owned by `particle` by one collision and one crossing (either may
    /// be [`Event::NONE`]): the same as [`EventQueue::invalidate`] followed by both pushes.
    fn replace(&mut self, particle: usize, collision: Event, crossing: Event) {
        self.invalidate(particle);
        if crossing.time < f64::INFINITY {
            self.push_crossing(crossing);
        }
        if collision.time < f64::INFINITY {
            self.push_collision(collision);
        }
    }
    /// Time of the earliest stored event, infinity when empty.
    fn peek_time(&self) -> f64;
    /// Removes and returns the earliest event.
    fn pop(&mut self) -> Option<Event>;
    /// Number of stored events.
    fn len(&self) -> usize;
    /// True when nothing is stored.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// True when every pushed event is kept. False when only each owner's earliest collision
    /// is kept: the solver then predicts the owner again when its collision turns out stale.
    fn keeps_every_event(&self) -> bool;
    /// Keeps only the events for which `keep` returns true (a purge of stale events).
    fn retain(&mut self, keep: &mut dyn FnMut(&Event) -> bool);
}

/// Which event queue [`crate::edmd::EdmdConfig`] selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QueueKind {
    /// [`HeapQueue`]: every prediction in one binary heap (the reference).
    BinaryHeap,
    /// [`SingleEventQueue`]: one collision and one crossing per particle in a tournament
    /// tree (the fast default).
    #[default]
    SingleEvent,
}

#[derive(Debug, Clone, Copy)]
struct HeapEntry(Event);

impl PartialEq for HeapEntry {
    fn eq(&self, other: &Self) -> bool {
        self.0.order(&other.0) == Ordering::Equal
    }
}
impl Eq for HeapEntry {}
impl PartialOrd for HeapEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for HeapEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: reverse for the earliest event on top.
        other.0.order(&self.0)
    }
}

/// Every predicted event in one binary heap; stale events are skipped when popped.
#[derive(Debug, Clone, Default)]
pub struct HeapQueue {
    heap: BinaryHeap<HeapEntry>,
}

impl HeapQueue {
    /// An empty heap.
    pub fn new() -> Self {
        Self::default()
    }
}

impl EventQueue for HeapQueue {
    fn reset(&mut self, particles: usize) {
        self.heap.clear();
        self.heap.reserve(8 * particles);
    }
    #[inline]
    fn push_collision(&mut self, event: Event) {
        self.heap.push(HeapEntry(event));
    }
    #[inline]
    fn push_crossing(&mut self, event: Event) {
        self.heap.push(HeapEntry(event));
    }
    #[inline]
    fn invalidate(&mut self, _particle: usize) {}
    #[inline]
    fn horizon(&self, _particle: usize) -> f64 {
        f64::INFINITY
    }
    #[inline]
    fn peek_time(&self) -> f64 {
        self.heap.peek().map_or(f64::INFINITY, |e| e.0.time)
    }
    #[inline]
    fn pop(&mut self) -> Option<Event> {
        self.heap.pop().map(|e| e.0)
    }
    fn len(&self) -> usize {
        self.heap.len()
    }
    fn keeps_every_event(&self) -> bool {
        true
    }
    fn retain(&mut self, keep: &mut dyn FnMut(&Event) -> bool) {
        self.heap.retain(|e| keep(&e.0));
    }
}

/// One collision and one crossing per particle, and a tournament tree over the particles.
#[derive(Debug, Clone, Default)]
pub struct SingleEventQueue {
    /// Each particle's two events, side by side in one cache line: the pop and the tree
    /// update read both, and in large systems each read of a particle's events misses the
    /// cache (two separate arrays missed twice).
    events: Vec<EventPair>,
    /// The tree: node 1 is the root, the leaf of particle p is `leaves + p`.
    nodes: Vec<Node>,
    leaves: usize,
    stored: usize,
}

/// One particle's earliest collision and its next crossing (or list renewal).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct EventPair {
    collision: Event,
    crossing: Event,
}

impl EventPair {
    const NONE: Self = Self {
        collision: Event::NONE,
        crossing: Event::NONE,
    };
}

/// A node of the tournament tree: the winning particle of its subtree and the winner's key
/// (its earliest event time). Packed into 12 bytes so that a node is one load and a pair of
/// siblings usually one cache line: in large systems the walk up the tree misses the cache
/// at every level, and key and winner in separate arrays missed twice.
#[derive(Debug, Clone, Copy)]
#[repr(C, packed)]
struct Node {
    key: f64,
    winner: u32,
}

impl SingleEventQueue {
    /// An empty queue; [`EventQueue::reset`] sizes it.
    pub fn new() -> Self {
        Self::default()
    }

    /// Recomputes the winners on the path from `particle`'s leaf to the root, stopping where
    /// a subtree's winner is unchanged and is another particle.
    #[inline]
    fn update(&mut self, particle: usize) {
        let mut node = self.leaves + particle;
        let pair = &self.events[particle];
        let time = pair.collision.time.min(pair.crossing.time);
        self.nodes[node].key = time;
        // The walk compares (time, particle) as one integer: event times are never negative,
        // so their bit patterns order like the times, and ties go to the lower particle
        // number whatever the tree's shape. The outcome at each level is a coin flip, so it
        // is selected without a branch, in integer registers (a floating-point select
        // would become a branch).
        let mut key = ordering_key(time, particle as u32);
        while node > 1 {
            let sibling = node ^ 1;
            let Node {
                key: sk,
                winner: sw,
            } = self.nodes[sibling];
            let other = ordering_key(sk, sw);
            key = core::hint::select_unpredictable(other < key, other, key);
            node >>= 1;
            let win = key as u32;
            let parent_winner = self.nodes[node].winner;
            if win == parent_winner && win != particle as u32 {
                return;
            }
            self.nodes[node] = Node {
                key: f64::from_bits((key >> 32) as u64),
                winner: win,
            };
        }
    }
}

/// (time, particle) as one integer that orders like the pair, for times ≥ 0 (infinity
/// included).
#[inline(always)]
fn ordering_key(time: f64, particle: u32) -> u128 {
    debug_assert!(time >= 0.0, "event time {time} is negative");
    (u128::from(time.to_bits()) << 32) | u128::from(particle)
}

impl EventQueue for SingleEventQueue {
    fn reset(&mut self, particles: usize) {
        // Any number of leaves works: with leaves at `leaves..2 leaves` and node i the
        // parent of 2i and 2i + 1, every leaf's path ends at the root, so node 1 still holds
        // the earliest event. Not rounding up to a power of two saves up to 24 bytes per
        // particle.
        let leaves = particles.max(2);
        self.leaves = leaves;
        self.events = vec![EventPair::NONE; particles];
        let empty = Node {
            key: f64::INFINITY,
            winner: 0,
        };
        self.nodes = vec![empty; 2 * leaves];
        for p in 0..leaves {
            self.nodes[leaves + p].winner = p as u32;
        }
        // Every key is infinite: the lower particle number of each pair wins.
        for node in (1..leaves).rev() {
            let (left, right) = (self.nodes[2 * node].winner, self.nodes[2 * node + 1].winner);
            self.nodes[node].winner = left.min(right);
        }
        self.stored = 0;
    }

    #[inline]
    fn push_collision(&mut self, event: Event) {
        let k = event.owner as usize;
        let slot = &mut self.events[k].collision;
        if event.order(slot) == Ordering::Less {
            if slot.time == f64::INFINITY {
                self.stored += 1;
            }
            *slot = event;
            self.update(k);
        }
    }

    #[inline]
    fn push_crossing(&mut self, event: Event) {
        let k = event.owner as usize;
        let slot = &mut self.events[k].crossing;
        if slot.time == f64::INFINITY {
            self.stored += 1;
        }
        if event.time == f64::INFINITY {
            self.stored -= 1;
        }
        *slot = event;
        self.update(k);
    }

    #[inline]
    fn invalidate(&mut self, particle: usize) {
        self.replace(particle, Event::NONE, Event::NONE);
    }

    #[inline]
    fn horizon(&self, particle: usize) -> f64 {
        self.events[particle].collision.time
    }

    #[inline]
    fn replace(&mut self, particle: usize, collision: Event, crossing: Event) {
        let pair = &mut self.events[particle];
        let before = (pair.collision.time < f64::INFINITY) as usize
            + (pair.crossing.time < f64::INFINITY) as usize;
        let after =
            (collision.time < f64::INFINITY) as usize + (crossing.time < f64::INFINITY) as usize;
        self.stored = self.stored + after - before;
        *pair = EventPair {
            collision,
            crossing,
        };
        self.update(particle);
    }

    #[inline]
    fn peek_time(&self) -> f64 {
        if self.leaves == 0 {
            return f64::INFINITY;
        }
        self.nodes[1].key
    }

    #[inline]
    fn pop(&mut self) -> Option<Event> {
        if self.leaves == 0 || self.nodes[1].key == f64::INFINITY {
            return None;
        }
        let k = self.nodes[1].winner as usize;
        let pair = &mut self.events[k];
        let event = if pair.collision.time <= pair.crossing.time {
            core::mem::replace(&mut pair.collision, Event::NONE)
        } else {
            core::mem::replace(&mut pair.crossing, Event::NONE)
        };
        self.stored -= 1;
        self.update(k);
        Some(event)
    }

    fn len(&self) -> usize {
        self.stored
    }

    fn keeps_every_event(&self) -> bool {
        false
    }

    fn retain(&mut self, keep: &mut dyn FnMut(&Event) -> bool) {
        for k in 0..self.events.len() {
            let mut changed = false;
            let pair = &mut self.events[k];
            for slot in [&mut pair.collision, &mut pair.crossing] {
                if slot.time != f64::INFINITY && !keep(slot) {
                    *slot = Event::NONE;
                    self.stored -= 1;
                    changed = true;
                }
            }
            if changed {
                self.update(k);
            }
        }
    }
}

/// The queue chosen at run time by [`QueueKind`]: static dispatch through one `match`.
#[derive(Debug, Clone)]
pub enum QueueSelect {
    /// A [`HeapQueue`].
    BinaryHeap(HeapQueue),
    /// A [`SingleEventQueue`].
    SingleEvent(SingleEventQueue),
}

impl QueueSelect {
    /// An empty queue of the given kind.
    pub fn new(kind: QueueKind) -> Self {
        match kind {
            QueueKind::BinaryHeap => Self::BinaryHeap(HeapQueue::new()),
            QueueKind::SingleEvent => Self::SingleEvent(SingleEventQueue::new()),
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $q:ident => $e:expr) => {
        match $self {
            QueueSelect::BinaryHeap($q) => $e,
            QueueSelect::SingleEvent($q) => $e,
        }
    };
}

impl EventQueue for QueueSelect {
    fn reset(&mut self, particles: usize) {
        dispatch!(self, q => q.reset(particles))
    }
    #[inline]
    fn push_collision(&mut self, event: Event) {
        dispatch!(self, q => q.push_collision(event))
    }
    #[inline]
    fn push_crossing(&mut self, event: Event) {
        dispatch!(self, q => q.push_crossing(event))
    }
    #[inline]
    fn invalidate(&mut self, particle: usize) {
        dispatch!(self, q => q.invalidate(particle))
    }
    #[inline]
    fn replace(&mut self, particle: usize, collision: Event, crossing: Event) {
        dispatch!(self, q => q.replace(particle, collision, crossing))
    }
    #[inline]
    fn horizon(&self, particle: usize) -> f64 {
        dispatch!(self, q => q.horizon(particle))
    }
    #[inline]
    fn peek_time(&self) -> f64 {
        dispatch!(self, q => q.peek_time())
    }
    #[inline]
    fn pop(&mut self) -> Option<Event> {
        dispatch!(self, q => q.pop())
    }
    fn len(&self) -> usize {
        dispatch!(self, q => q.len())
    }
    fn keeps_every_event(&self) -> bool {
        dispatch!(self, q => q.keeps_every_event())
    }
    fn retain(&mut self, keep: &mut dyn FnMut(&Event) -> bool) {
        dispatch!(self, q => q.retain(keep))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_faces_round_trip() {
        let e = Event::crossing(1.0, 7, 2 * 2 + 1, 3);
        assert!(e.is_crossing());
        assert_eq!(e.face(), Some((2, true)));
        assert_eq!(e.partner(), None);
        let c = Event::collision(1.0, 7, 9, 1, 2);
        assert_eq!(c.partner(), Some(9));
        assert!(!Event::NONE.is_crossing());
    }

    #[test]
    fn tournament_tree_keeps_the_minimum() {
        let mut q = SingleEventQueue::new();
        q.reset(5);
        q.push_collision(Event::collision(3.0, 0, 1, 0, 0));
        q.push_collision(Event::collision(2.0, 3, 1, 0, 0));
        q.push_crossing(Event::crossing(2.5, 4, 0, 0));
        q.push_collision(Event::collision(4.0, 3, 2, 0, 0)); // later: ignored
        assert_eq!(q.len(), 3);
        assert_eq!(q.peek_time(), 2.0);
        assert_eq!(q.pop().unwrap().owner, 3);
        assert_eq!(q.pop().unwrap().owner, 4);
        q.invalidate(0);
        assert!(q.pop().is_none());
        assert!(q.is_empty());
    }

    #[test]
    fn tournament_tree_pops_in_time_then_particle_order() {
        use rand::{RngExt, SeedableRng};
        // Times on a coarse grid, so that ties between particles are frequent; leaf counts
        // that are and are not powers of two.
        for particles in [2usize, 3, 7, 16, 37] {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(particles as u64);
            let mut q = SingleEventQueue::new();
            q.reset(particles);
            let mut now = 0.0;
            for _ in 0..2000 {
                let k = rng.random_range(0..particles);
                let t = now + f64::from(rng.random_range(0u32..8)) * 0.25;
                if rng.random::<bool>() {
                    let other = (k + 1) % particles;
                    q.replace(
                        k,
                        Event::collision(t, k, other, 0, 0),
                        Event::crossing(t + 0.5, k, 0, 0),
                    );
                } else {
                    q.push_crossing(Event::crossing(t, k, 1, 0));
                }
                if rng.random_range(0..3) == 0 {
                    // The earliest stored event by (time, owner), found by brute force.
                    let expected = (0..particles)
                        .flat_map(|p| [q.events[p].collision, q.events[p].crossing])
                        .filter(|e| e.time < f64::INFINITY)
                        .map(|e| (e.time, e.owner))
                        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    assert_eq!(q.peek_time(), expected.map_or(f64::INFINITY, |e| e.0));
                    let popped = q.pop().map(|e| (e.time, e.owner));
                    assert_eq!(popped, expected, "{particles} particles");
                    if let Some((t, _)) = popped {
                        now = t;
                    }
                }
            }
        }
    }
}
