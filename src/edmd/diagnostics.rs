//! Checks and diagnostics of the state: that every position and velocity is finite, every
//! particle lies in its cell and no two particles overlap beyond round-off (the checks of
//! `check_state`, and an O(N²) scan with the Lees–Edwards minimum image to cross-check
//! them); the profiles across y of density, flow and temperature that tell whether the
//! box stayed homogeneous; and the solver's memory footprint.

use super::cells::{NIL, Visit, fold};
use super::storage::State;
use super::{Edmd, Event, EventQueue, Homogeneity, SingleEventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result};
use crate::shear::ShearState;

#[cfg(doc)]
use crate::solver::EventDrivenSolver;

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// Approximate heap memory of the solver in bytes (particle data, cells and queue).
    pub fn memory_bytes(&self) -> usize {
        let n = self.state.len();
        let per_particle = core::mem::size_of::<State<D>>()
            + 8 // stamp
            + 3 * 4 // cell links
            + 4 * D // cell coordinates
            + 4; // particle number of the slot
        let queue = if self.queue.keeps_every_event() {
            self.queue.len().max(n) * core::mem::size_of::<Event>()
        } else {
            n * 2 * core::mem::size_of::<Event>() + SingleEventQueue::tree_bytes(n)
        };
        let lists = self.lists.as_ref().map_or(0, |l| l.memory_bytes());
        let guard = self.last_collision.len() * 8;
        let spins = self.spins.capacity() * core::mem::size_of::<crate::collision::Spin>();
        n * per_particle
            + self.grid.cells() * 4
            + self.row_base.len() * 16
            + queue
            + lists
            + guard
            + spins
    }

    /// The homogeneity diagnostics accumulated since the last
    /// [`Edmd::reset_homogeneity`] (by [`crate::Solver::run`] at every measurement window
    /// end, or by [`Edmd::record_homogeneity`]).
    pub fn homogeneity(&self) -> Homogeneity {
        self.profiles.result::<D>(self.length, self.volume)
    }
    /// Clears the homogeneity diagnostics.
    pub fn reset_homogeneity(&mut self) {
        self.profiles.clear();
    }
    /// Adds the current state to the homogeneity diagnostics.
    pub fn record_homogeneity(&mut self) {
        self.sync_all();
        let r: Vec<VecD<D>> = (0..self.state.len()).map(|k| self.wrapped(k)).collect();
        let v: Vec<VecD<D>> = self.state.iter().map(|s| s.v).collect();
        let state = &self.state;
        let masses = &self.masses;
        let rate = if S::SHEARED {
            self.shear.shear_rate()
        } else {
            0.0
        };
        self.profiles.record::<D>(
            self.length,
            &r,
            &v,
            |k| masses[state[k].species as usize],
            rate,
        );
    }

    /// The largest overlap among all pairs by an O(N²) scan with the Lees–Edwards minimum
    /// image, as `(k, l, depth)`; `None` when no pair overlaps by more than `tolerance` times
    /// its contact distance.
    pub fn max_overlap_brute(&self, tolerance: f64) -> Option<(usize, usize, f64)> {
        let n = self.state.len();
        let pos: Vec<VecD<D>> = (0..n).map(|k| self.position_now(k)).collect();
        let mut worst: Option<(usize, usize, f64)> = None;
        for k in 0..n {
            for l in k + 1..n {
                let (dr, _) = self.minimum_image(pos[k] - pos[l], self.time);
                let s2 = self.pair_sigma2(k, l);
                let d = dr.length();
                let depth = s2.sqrt() - d;
                if depth > tolerance * s2.sqrt() && worst.is_none_or(|w| depth > w.2) {
                    worst = Some((k, l, depth));
                }
            }
        }
        worst.map(|(k, l, depth)| (self.id(k), self.id(l), depth))
    }

    /// Checks that every particle lies in its cell (to round-off).
    fn check_cells(&self) -> Result<()> {
        if let Some(lists) = &self.lists {
            for k in 0..self.state.len() {
                let d = (self.position_now(k) - lists.centre[k]).length();
                let c = lists.centre[k];
                let in_box = (0..D).all(|a| (0.0..self.length[a]).contains(&c[a]));
                let cell = self.grid.index(self.grid.locate(c));
                if d > lists.half * (1.0 + 1e-9) + 1e-12 * self.length[0]
                    || !in_box
                    || cell != self.grid.cell_of[k] as usize
                {
                    return Err(Error::Overlap {
                        k: self.id(k),
                        l: self.id(k),
                        depth: d - lists.half,
                        time: self.time,
                    });
                }
            }
            return Ok(());
        }
        for k in 0..self.state.len() {
            let r = self.position_now(k);
            let c = self.grid.coords_of(k);
            for a in 0..D {
                let w = self.grid.width[a];
                let centre = (c[a] as f64 + 0.5) * w;
                let x = if a == 0 && self.grid.sliding {
                    r[0] - self.row_offset(c[1], self.time)
                } else {
                    r[a]
                };
                let d = fold(x - centre, self.length[a], self.inv_length[a]);
                if d.abs() > 0.5 * w * (1.0 + 1e-9) + 1e-9 * self.length[a] {
                    return Err(Error::Overlap {
                        k: self.id(k),
                        l: self.id(k),
                        depth: d.abs() - 0.5 * w,
                        time: self.time,
                    });
                }
            }
        }
        Ok(())
    }

    /// The checks behind [`EventDrivenSolver::check_state`]: finite states, every particle
    /// in its cell (or within its list radius), and no pair of candidate partners overlapping
    /// beyond round-off.
    pub(super) fn check_consistency(&self) -> Result<()> {
        let now = self.time;
        for (k, s) in self.state.iter().enumerate() {
            if !(s.r.is_finite() && s.v.is_finite() && s.t.is_finite()) {
                return Err(Error::NonFinite {
                    quantity: if s.v.is_finite() {
                        "position"
                    } else {
                        "velocity"
                    },
                    time: now,
                });
            }
            let _ = k;
        }
        self.check_cells()?;
        let s = self.pairs.species();
        if let Some(lists) = &self.lists {
            for k in 0..self.state.len() {
                let rk = self.position_now(k);
                let row = self.state[k].species as usize * s;
                for &l in lists.partners(k) {
                    let li = l as usize;
                    let mut dr = rk - self.position_now(li);
                    for a in 0..D {
                        dr[a] = fold(dr[a], self.length[a], self.inv_length[a]);
                    }
                    let sigma = self.sigma2[row + self.state[li].species as usize].sqrt();
                    let depth = sigma - dr.length();
                    if depth > 1e-9 * sigma {
                        return Err(Error::Overlap {
                            k: self.id(k),
                            l: self.id(li),
                            depth,
                            time: now,
                        });
                    }
                }
            }
            return Ok(());
        }
        let slide = self.slide();
        for k in 0..self.state.len() {
            let rk = self.position_now(k);
            let coords = self.grid.coords_of(k);
            let row = self.state[k].species as usize * s;
            let mut found: Option<Error> = None;
            self.grid
                .neighbours(coords, &slide, Visit::All, |cell, shift, _| {
                    let mut l = self.grid.head[cell];
                    while l != NIL {
                        let li = l as usize;
                        l = self.grid.next[li];
                        if li <= k || found.is_some() {
                            continue;
                        }
                        let mut dr = rk - self.position_now(li) - shift;
                        if self.grid.sliding {
                            dr[0] = fold(dr[0], self.length[0], self.inv_length[0]);
                        }
                        let sigma = self.sigma2[row + self.state[li].species as usize].sqrt();
                        let depth = sigma - dr.length();
                        if depth > 1e-9 * sigma {
                            found = Some(Error::Overlap {
                                k: self.id(k),
                                l: self.id(li),
                                depth,
                                time: now,
                            });
                        }
                    }
                });
            if let Some(e) = found {
                return Err(e);
            }
        }
        Ok(())
    }
}
