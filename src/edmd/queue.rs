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
//!   next cell crossing, and a four-way tournament tree over the particles yields the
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    /// Finishes any work a [`EventQueue::pop`] put off, so that [`EventQueue::peek_time`]
    /// reads the queue's order directly. The solver calls it before every peek; a queue
    /// that puts nothing off keeps this default, which does nothing.
    fn settle(&mut self) {}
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum QueueKind {
    /// [`HeapQueue`]: every prediction in one binary heap (the reference).
    BinaryHeap,
    /// [`SingleEventQueue`]: one collision and one crossing per particle in a tournament
    /// tree (the fast default).
    #[default]
    SingleEvent,
}

#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SingleEventQueue {
    /// Each particle's two events, side by side in one cache line: the pop and the tree
    /// update read both, and in large systems each read of a particle's events misses the
    /// cache (two separate arrays missed twice).
    events: Vec<EventPair>,
    /// The tournament tree, four children per node, as groups of four siblings (one cache
    /// line each): see [`SingleEventQueue::reset`] for the layout.
    groups: Vec<Siblings>,
    /// Slot of particle 0's leaf; particle p's leaf is slot `first_leaf + p`.
    first_leaf: usize,
    stored: usize,
    /// The owner of the last popped event while its leaf still holds that event's time.
    /// The solver replaces the owner's events next, which walks the same path to the root:
    /// putting off the pop's own walk saves one walk of the tree per event (see
    /// [`SingleEventQueue::update`] for why the order stays exact meanwhile).
    #[cfg_attr(feature = "serde", serde(default))]
    pending: Option<u32>,
}

/// One particle's earliest collision and its next crossing (or list renewal).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
/// (its earliest event time), stored as the one integer the walk compares
/// ([`ordering_key`]), so that no level has to assemble it.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Node(u128);

impl Node {
    #[inline(always)]
    fn new(time: f64, winner: u32) -> Self {
        Self(ordering_key(time, winner))
    }

    /// The winner's earliest event time.
    #[inline(always)]
    fn key(self) -> f64 {
        f64::from_bits((self.0 >> 32) as u64)
    }

    #[inline(always)]
    fn winner(self) -> u32 {
        self.0 as u32
    }
}

/// Four sibling nodes in one cache line. In large systems the walk up the tree misses the
/// cache at most levels; four children per node halve the levels of a binary tree, and each
/// level is one line.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Siblings([Node; 4]);

/// The slot of the root: the last of group 0, so that the four children of the node in
/// slot q fill group q − 2 (see [`SingleEventQueue::reset`]).
const ROOT: usize = 3;

impl SingleEventQueue {
    /// An empty queue; [`EventQueue::reset`] sizes it.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline(always)]
    fn node(&self, slot: usize) -> Node {
        self.groups[slot / 4].0[slot % 4]
    }

    #[inline(always)]
    fn node_mut(&mut self, slot: usize) -> &mut Node {
        &mut self.groups[slot / 4].0[slot % 4]
    }

    /// Recomputes the winners on the path from `particle`'s leaf to the root, stopping where
    /// a subtree's winner is unchanged and is another particle.
    ///
    /// While a popped owner is pending, its leaf holds a time earlier than its true key, and
    /// walks of other particles may let it win where it should not. Every node off its path
    /// is still exact, and its own walk, which stops only at a node it did not win,
    /// recomputes every node it did win: after that walk the tree is the one an eager update
    /// would have left.
    #[inline]
    fn update(&mut self, particle: usize) {
        if self.pending == Some(particle as u32) {
            self.pending = None;
        }
        let mut slot = self.first_leaf + particle;
        let pair = &self.events[particle];
        let time = pair.collision.time.min(pair.crossing.time);
        *self.node_mut(slot) = Node::new(time, particle as u32);
        // The walk compares (time, particle) as one integer: event times are never negative,
        // so their bit patterns order like the times, and ties go to the lower particle
        // number whatever the tree's shape. The outcomes are coin flips, so they are
        // selected without a branch, in integer registers (a floating-point select would
        // become a branch).
        while slot > ROOT {
            let group = slot / 4;
            let [a, b, c, d] = self.groups[group].0.map(|n| n.0);
            let ab = core::hint::select_unpredictable(b < a, b, a);
            let cd = core::hint::select_unpredictable(d < c, d, c);
            let key = core::hint::select_unpredictable(cd < ab, cd, ab);
            // The children of the node in slot q fill group q − 2, so group g's parent is
            // in slot g + 2.
            slot = group + 2;
            let win = key as u32;
            let parent = self.node_mut(slot);
            if win == parent.winner() && win != particle as u32 {
                return;
            }
            *parent = Node(key);
        }
    }

    /// The walk a pop put off, if any.
    #[inline]
    fn settle_pending(&mut self) {
        if let Some(k) = self.pending {
            self.update(k as usize);
        }
    }

    /// The earliest time while `pending`'s leaf is out of date, without writing: the
    /// pending particle's true key against the siblings along its path, whose subtrees do
    /// not contain it and so are exact.
    fn earliest_with_pending(&self, pending: usize) -> f64 {
        let pair = &self.events[pending];
        let mut best = ordering_key(pair.collision.time.min(pair.crossing.time), pending as u32);
        let mut slot = self.first_leaf + pending;
        while slot > ROOT {
            let group = slot / 4;
            for (i, n) in self.groups[group].0.iter().enumerate() {
                if 4 * group + i != slot {
                    best = best.min(n.0);
                }
            }
            slot = group + 2;
        }
        f64::from_bits((best >> 32) as u64)
    }

    /// Bytes of the tree for `particles` leaves.
    pub(crate) fn tree_bytes(particles: usize) -> usize {
        Self::layout(particles).1.div_ceil(4) * core::mem::size_of::<Siblings>()
    }

    /// (first leaf slot, slots in all) of the tree for `particles` leaves.
    fn layout(particles: usize) -> (usize, usize) {
        // Every internal node has exactly four children when the leaf count L satisfies
        // L ≡ 1 (mod 3): then there are (L − 1)/3 internal nodes. Up to two empty leaves
        // pad it.
        let mut leaves = particles.max(1);
        while leaves % 3 != 1 {
            leaves += 1;
        }
        let internal = (leaves - 1) / 3;
        (ROOT + internal, ROOT + internal + leaves)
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
        // A 4-ary heap: node i (root 0) has children 4i + 1 ..= 4i + 4, its leaves are the
        // last nodes, and node i lives in slot i + 3. The children of slot q are then slots
        // 4(q − 2) ..= 4(q − 2) + 3, exactly group q − 2, and the root is slot 3. Leaves
        // need not all be at one depth: every leaf's path still ends at the root, and the
        // ordering key breaks ties by particle number whatever the shape.
        let (first_leaf, slots) = Self::layout(particles);
        self.first_leaf = first_leaf;
        self.events = vec![EventPair::NONE; particles];
        let empty = Node::new(f64::INFINITY, u32::MAX);
        self.groups = vec![Siblings([empty; 4]); slots.div_ceil(4)];
        for p in 0..particles {
            *self.node_mut(first_leaf + p) = Node::new(f64::INFINITY, p as u32);
        }
        // Every key is infinite: the lowest particle number of each subtree wins (padding
        // leaves carry u32::MAX and never win over a particle).
        for slot in (ROOT..first_leaf).rev() {
            let children = self.groups[slot - 2].0;
            let winner = children
                .iter()
                .map(|n| n.winner())
                .min()
                .unwrap_or(u32::MAX);
            *self.node_mut(slot) = Node::new(f64::INFINITY, winner);
        }
        self.stored = 0;
        self.pending = None;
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
        if self.groups.is_empty() {
            return f64::INFINITY;
        }
        match self.pending {
            None => self.node(ROOT).key(),
            Some(k) => self.earliest_with_pending(k as usize),
        }
    }

    #[inline]
    fn settle(&mut self) {
        self.settle_pending();
    }

    #[inline]
    fn pop(&mut self) -> Option<Event> {
        self.settle_pending();
        if self.groups.is_empty() || self.node(ROOT).key() == f64::INFINITY {
            return None;
        }
        let k = self.node(ROOT).winner() as usize;
        let pair = &mut self.events[k];
        let event = if pair.collision.time <= pair.crossing.time {
            core::mem::replace(&mut pair.collision, Event::NONE)
        } else {
            core::mem::replace(&mut pair.crossing, Event::NONE)
        };
        self.stored -= 1;
        self.pending = Some(k as u32);
        Some(event)
    }

    fn len(&self) -> usize {
        self.stored
    }

    fn keeps_every_event(&self) -> bool {
        false
    }

    fn retain(&mut self, keep: &mut dyn FnMut(&Event) -> bool) {
        self.settle_pending();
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    #[inline]
    fn settle(&mut self) {
        dispatch!(self, q => q.settle())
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
        // that do and do not fill the tree.
        for particles in [1usize, 2, 3, 4, 5, 6, 7, 16, 37, 64, 65] {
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
                // The earliest stored event by (time, owner), found by brute force.
                let earliest = |q: &SingleEventQueue| {
                    (0..particles)
                        .flat_map(|p| [q.events[p].collision, q.events[p].crossing])
                        .filter(|e| e.time < f64::INFINITY)
                        .map(|e| (e.time, e.owner))
                        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                };
                // Checked after every operation: pops put their walk off, and the next
                // operation may concern another particle, or be another pop or a peek.
                let expected = earliest(&q);
                assert_eq!(q.peek_time(), expected.map_or(f64::INFINITY, |e| e.0));
                for _ in 0..rng.random_range(0..3) {
                    let expected = earliest(&q);
                    assert_eq!(q.peek_time(), expected.map_or(f64::INFINITY, |e| e.0));
                    let popped = q.pop().map(|e| (e.time, e.owner));
                    assert_eq!(popped, expected, "{particles} particles");
                    if let Some((t, _)) = popped {
                        now = t;
                    }
                    if rng.random::<bool>() {
                        q.settle();
                    }
                }
            }
        }
    }
}
