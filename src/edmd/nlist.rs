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

/// Per-particle neighbour lists in one flat array with a common capacity.
#[derive(Debug, Clone)]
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
    cap: usize,
    len: Vec<u32>,
    list: Vec<u32>,
}

impl<const D: usize> NeighbourLists<D>
where
    Dim<D>: Dimension,
{
    /// Empty lists for `particles` particles with skin `skin`.
    pub fn new(particles: usize, skin: f64, capacity: usize) -> Self {
        let cap = capacity.max(4);
        Self {
            relative: 0.0,
            half: 0.5 * skin,
            reach: 0.0,
            centre: vec![VecD::<D>::ZERO; particles],
            cap,
            len: vec![0; particles],
            list: vec![0; particles * cap],
        }
    }

    /// The partners of k.
    #[inline]
    pub fn partners(&self, k: usize) -> &[u32] {
        let start = k * self.cap;
        &self.list[start..start + self.len[k] as usize]
    }

    /// Adds l to k's list.
    #[inline]
    pub fn push(&mut self, k: usize, l: usize) {
        if self.len[k] as usize == self.cap {
            self.grow();
        }
        let at = k * self.cap + self.len[k] as usize;
        self.list[at] = l as u32;
        self.len[k] += 1;
    }

    /// Removes l from k's list (order is not kept).
    #[inline]
    pub fn remove(&mut self, k: usize, l: usize) {
        let start = k * self.cap;
        let n = self.len[k] as usize;
        let slice = &mut self.list[start..start + n];
        if let Some(i) = slice.iter().position(|&x| x as usize == l) {
            slice[i] = slice[n - 1];
            self.len[k] -= 1;
        }
    }

    /// Empties k's list.
    #[inline]
    pub fn clear(&mut self, k: usize) {
        self.len[k] = 0;
    }

    /// Renumbers the particles: the new particle s is the old `order[s]`, and the old p is
    /// the new `new_of[p]`. Each list comes out sorted, so that a scan reads its partners in
    /// increasing memory order.
    pub fn permute(&mut self, order: &[u32], new_of: &[u32]) {
        let cap = self.cap;
        let mut list = vec![0u32; self.list.len()];
        let mut len = vec![0u32; self.len.len()];
        let mut centre = vec![VecD::<D>::ZERO; self.centre.len()];
        for (s, &old) in order.iter().enumerate() {
            let old = old as usize;
            let m = self.len[old] as usize;
            let dst = &mut list[s * cap..s * cap + m];
            for (d, &l) in dst.iter_mut().zip(&self.list[old * cap..old * cap + m]) {
                *d = new_of[l as usize];
            }
            dst.sort_unstable();
            len[s] = m as u32;
            centre[s] = self.centre[old];
        }
        self.list = list;
        self.len = len;
        self.centre = centre;
    }

    /// Total number of list entries (twice the number of listed pairs).
    #[cfg(test)]
    pub fn entries(&self) -> usize {
        self.len.iter().map(|&n| n as usize).sum()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.list.len() * 4
            + self.len.len() * 4
            + self.centre.len() * core::mem::size_of::<VecD<D>>()
    }

    fn grow(&mut self) {
        let new_cap = 2 * self.cap;
        let n = self.len.len();
        let mut list = vec![0u32; n * new_cap];
        for k in 0..n {
            let m = self.len[k] as usize;
            list[k * new_cap..k * new_cap + m]
                .copy_from_slice(&self.list[k * self.cap..k * self.cap + m]);
        }
        self.list = list;
        self.cap = new_cap;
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
        nl.clear(1);
        assert!(nl.partners(1).is_empty());
    }
}
