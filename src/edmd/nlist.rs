//! Verlet neighbour lists with a skin for pair prediction (unsheared boxes).
//!
//! Each particle k owns a list centre c_k, its position when its list was last built, and
//! is confined to the ball of radius δ = skin/2 around it: an expiry event is scheduled for
//! the instant it leaves the ball, and the list is then rebuilt around its new position. Two
//! particles can only touch while |c_k − c_l| ≤ σ_kl + 2δ, so the lists hold exactly those
//! pairs, symmetrically: when k renews its list it leaves the lists of its old partners and
//! joins those of its new ones. The cells of the grid then hold list centres, which do not
//! move between renewals, so no cell crossings are needed.

use crate::dim::{Dim, Dimension, VecD, Vector};

/// Entries of slack given to every list when the arena is compacted.
const SLACK: u32 = 2;
/// Entries of slack given to a list that overflows and moves to the free tail.
const GROW: u32 = 4;
/// Free entries per particle left at the tail of the arena when it is compacted.
const HEADROOM: usize = 1;

/// Where one list lies in the arena.
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Span {
    start: u32,
    len: u16,
    cap: u16,
}

/// Per-particle neighbour lists in one arena, each with its own capacity. A list that
/// overflows moves to the free tail of the arena with a few entries of slack; when the tail
/// is used up, the arena is compacted (lists in particle order, each with `SLACK` entries of
/// slack, plus `HEADROOM` free entries per particle).
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct NeighbourLists<const D: usize>
where
    Dim<D>: Dimension,
{
    /// The skin in units of the largest contact distance, as set.
    pub relative: f64,
    /// The radius δ of the ball each particle stays in.
    pub half: f64,
    /// Distance between list centres within which pairs are listed: σ_max + skin, with a
    /// round-off margin.
    pub reach: f64,
    /// List centres, inside the box.
    pub centre: Vec<VecD<D>>,
    span: Vec<Span>,
    list: Vec<u32>,
    /// Start of the free tail of `list`.
    tail: usize,
}

impl<const D: usize> NeighbourLists<D>
where
    Dim<D>: Dimension,
{
    /// Empty lists for `particles` particles with skin `skin`, each with room for
    /// `capacity` partners (call [`Self::compact`] once they are built).
    pub fn new(particles: usize, skin: f64, capacity: usize) -> Self {
        let cap = capacity.clamp(4, u16::MAX as usize);
        let span = (0..particles)
            .map(|k| Span {
                start: u32::try_from(k * cap).expect("neighbour-list arena over 2^32 entries"),
                len: 0,
                cap: cap as u16,
            })
            .collect();
        Self {
            relative: 0.0,
            half: 0.5 * skin,
            reach: 0.0,
            centre: vec![VecD::<D>::ZERO; particles],
            span,
            list: vec![0; particles * cap],
            tail: particles * cap,
        }
    }

    /// The partners of k.
    #[inline]
    pub fn partners(&self, k: usize) -> &[u32] {
        let s = self.span[k];
        let start = s.start as usize;
        &self.list[start..start + s.len as usize]
    }

    /// Adds l to k's list.
    #[inline]
    pub fn push(&mut self, k: usize, l: usize) {
        if self.span[k].len == self.span[k].cap {
            self.relocate(k);
        }
        let s = &mut self.span[k];
        self.list[s.start as usize + s.len as usize] = l as u32;
        s.len += 1;
    }

    /// Removes l from k's list (order is not kept).
    #[inline]
    pub fn remove(&mut self, k: usize, l: usize) {
        let s = self.span[k];
        let start = s.start as usize;
        let n = s.len as usize;
        let slice = &mut self.list[start..start + n];
        if let Some(i) = slice.iter().position(|&x| x as usize == l) {
            slice[i] = slice[n - 1];
            self.span[k].len -= 1;
        }
    }

    /// Empties k's list.
    #[inline]
    pub fn clear(&mut self, k: usize) {
        self.span[k].len = 0;
    }

    /// Renumbers the particles: the new particle s is the old `order[s]`, and the old p is
    /// the new `new_of[p]`. Each list comes out sorted, so that a scan reads its partners in
    /// increasing memory order, and the arena is compacted in the new order.
    pub fn permute(&mut self, order: &[u32], new_of: &[u32]) {
        let span: Vec<Span> = order.iter().map(|&old| self.span[old as usize]).collect();
        self.centre = order.iter().map(|&old| self.centre[old as usize]).collect();
        self.span = span;
        self.rebuild(None);
        for s in &self.span {
            let start = s.start as usize;
            let dst = &mut self.list[start..start + s.len as usize];
            for d in dst.iter_mut() {
                *d = new_of[*d as usize];
            }
            dst.sort_unstable();
        }
    }

    /// Rewrites the arena with every list in particle order and `SLACK` entries of slack
    /// each, and `HEADROOM` free entries per particle at the tail.
    pub fn compact(&mut self) {
        self.rebuild(None);
    }

    /// Total number of list entries (twice the number of listed pairs).
    #[cfg(test)]
    pub fn entries(&self) -> usize {
        self.span.iter().map(|s| s.len as usize).sum()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.list.capacity() * 4
            + self.span.capacity() * core::mem::size_of::<Span>()
            + self.centre.capacity() * core::mem::size_of::<VecD<D>>()
    }

    /// Moves k's full list to the free tail with `GROW` entries of slack, compacting the
    /// arena when the tail is too short.
    #[cold]
    #[inline(never)]
    fn relocate(&mut self, k: usize) {
        let s = self.span[k];
        let cap = (s.len as u32 + GROW.max(s.len as u32 / 4)).min(u16::MAX as u32);
        assert!(
            cap > s.len as u32,
            "a neighbour list holds more than {} partners",
            u16::MAX
        );
        if self.tail + cap as usize > self.list.len() {
            self.rebuild(Some((k, cap as u16)));
            return;
        }
        let (from, to) = (s.start as usize, self.tail);
        self.list.copy_within(from..from + s.len as usize, to);
        self.span[k] = Span {
            start: u32::try_from(to).expect("neighbour-list arena over 2^32 entries"),
            len: s.len,
            cap: cap as u16,
        };
        self.tail += cap as usize;
    }

    /// Copies the lists into a fresh arena in particle order, each with `SLACK` entries of
    /// slack (`grown.1` entries of capacity for the list `grown.0`).
    fn rebuild(&mut self, grown: Option<(usize, u16)>) {
        let cap_of = |k: usize, s: &Span| match grown {
            Some((g, cap)) if g == k => cap,
            _ => (s.len as u32 + SLACK).min(u16::MAX as u32) as u16,
        };
        let used: usize = self
            .span
            .iter()
            .enumerate()
            .map(|(k, s)| cap_of(k, s) as usize)
            .sum();
        let total = used + HEADROOM * self.span.len();
        u32::try_from(total).expect("neighbour-list arena over 2^32 entries");
        let mut list = vec![0u32; total];
        let mut at = 0;
        for k in 0..self.span.len() {
            let s = self.span[k];
            let (from, n) = (s.start as usize, s.len as usize);
            list[at..at + n].copy_from_slice(&self.list[from..from + n]);
            let cap = cap_of(k, &s);
            self.span[k] = Span {
                start: at as u32,
                len: s.len,
                cap,
            };
            at += cap as usize;
        }
        self.list = list;
        self.tail = at;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_remove_and_grow() {
        let mut nl = NeighbourLists::<2>::new(3, 0.2, 4);
        for l in 0..9 {
            nl.push(1, l);
        }
        nl.push(0, 2);
        assert_eq!(nl.partners(1).len(), 9);
        assert_eq!(nl.partners(0), &[2]);
        nl.remove(1, 0);
        nl.remove(1, 5);
        let mut p: Vec<u32> = nl.partners(1).to_vec();
        p.sort();
        assert_eq!(p, vec![1, 2, 3, 4, 6, 7, 8]);
        assert_eq!(nl.entries(), 8);
        nl.compact();
        let mut q: Vec<u32> = nl.partners(1).to_vec();
        q.sort();
        assert_eq!(q, p);
        assert_eq!(nl.partners(0), &[2]);
        for l in 10..40 {
            nl.push(2, l);
        }
        assert_eq!(nl.partners(2), (10..40).collect::<Vec<u32>>().as_slice());
        q = nl.partners(1).to_vec();
        q.sort();
        assert_eq!(q, p);
        assert_eq!(nl.entries(), 38);
        nl.clear(1);
        assert!(nl.partners(1).is_empty());
    }
}
