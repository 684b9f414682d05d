//! Lees–Edwards boundaries, Eq. (1) imposed by sliding bricks: the image box above moves at
//! aL_y along x, so its offset is δ(t) = base + aL_y (t − t_ref). This holds the offset,
//! the minimum image of a separation across the sheared boundary (with the x-velocity of
//! the partner's image), and the cells that see across it: with a fixed grid the top and
//! bottom rows face a window of image columns that moves by one column at scheduled shift
//! events (B.5); with sliding rows every row of cells moves with the local flow, so the
//! flow carries no particle across cells, and all rows shift together.

use super::cells::{NIL, Slide, Visit};
use super::{Edmd, EventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD};
use crate::shear::ShearState;

/// Lees–Edwards bookkeeping: δ(t) = base + aL_y (t − t_ref) inside the current window.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct LeesEdwards {
    /// Velocity aL_y of the image box above.
    pub(super) velocity: f64,
    /// δ at `t_ref`.
    pub(super) base: f64,
    pub(super) t_ref: f64,
    /// Window index q.
    pub(super) q: i64,
    /// Time between window shifts: ℓ_x/(|a| L_y) with a fixed grid, ℓ_x/(|a| ℓ_y) with
    /// sliding rows; infinite without shear.
    pub(super) interval: f64,
    /// Sliding rows: Δ(t_ref)/ℓ_x mod 2n_x, where Δ(t) = a ℓ_y t is the offset between
    /// adjacent rows.
    pub(super) col: i64,
    pub(super) shifts: u64,
    pub(super) next: f64,
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    #[inline]
    pub(super) fn offset_at(&self, t: f64) -> f64 {
        if S::SHEARED {
            self.le.base + self.le.velocity * (t - self.le.t_ref)
        } else {
            0.0
        }
    }

    #[inline]
    pub(super) fn slide(&self) -> Slide {
        Slide {
            sheared: S::SHEARED,
            offset: self.offset_at(self.time),
            q: self.le.q,
            velocity: self.le.velocity,
        }
    }

    /// Sliding rows: the x-offset of row `row` at time t (mod L_x).
    #[inline]
    pub(super) fn row_offset(&self, row: usize, t: f64) -> f64 {
        self.row_base[row] + self.row_velocity[row] * (t - self.le.t_ref)
    }

    /// Sliding rows: the column of lab abscissa x in row `row` at time t.
    pub(super) fn column_in_row(&self, x: f64, row: usize, t: f64) -> usize {
        let xi = (x - self.row_offset(row, t)).rem_euclid(self.length[0]);
        let c = xi * self.grid.inv_width[0];
        if c <= 0.0 {
            0
        } else {
            (c as usize).min(self.grid.n[0] - 1)
        }
    }

    /// Sliding rows: the row offsets at `le.t_ref`, from the window column `le.col`.
    fn update_rows(&mut self) {
        let ny = self.grid.n[1] as i64;
        let two_nx = 2 * self.grid.n[0] as i64;
        let half = 0.5 * self.grid.width[0];
        for j in 0..self.row_base.len() {
            let m = 2 * j as i64 - ny + 1;
            self.row_base[j] = (m * self.le.col).rem_euclid(two_nx) as f64 * half;
        }
    }

    /// Minimum image of a separation r_k − r_l at time t, and the x-velocity of l's image.
    #[inline]
    pub(super) fn minimum_image(&self, mut dr: VecD<D>, t: f64) -> (VecD<D>, f64) {
        let mut w = 0.0;
        let mut first = 0;
        if S::SHEARED {
            let ny = (dr[1] / self.length[1]).round();
            dr[1] -= ny * self.length[1];
            dr[0] -= ny * self.offset_at(t);
            w = ny * self.le.velocity;
            dr[0] -= self.length[0] * (dr[0] / self.length[0]).round();
            first = 2;
        }
        for a in first..D {
            dr[a] -= self.length[a] * (dr[a] / self.length[a]).round();
        }
        (dr, w)
    }

    /// Moves the sliding rows' windows by one column at the scheduled time.
    fn shift_rows(&mut self) {
        let nx = self.grid.n[0] as i64;
        let ny = self.grid.n[1] as i64;
        let width = self.grid.width[0];
        let le = &mut self.le;
        le.shifts += 1;
        let up = le.velocity > 0.0;
        // Row offsets are odd multiples of Δ/2, so the column count runs modulo 2 n_x.
        if up {
            le.col = (le.col + 1).rem_euclid(2 * nx);
            le.q = le.col.rem_euclid(nx);
        } else {
            le.col = (le.col - 1).rem_euclid(2 * nx);
            le.q = (le.col - 1).rem_euclid(nx);
        }
        // δ = n_y Δ, pinned to a multiple of ℓ_x at the event.
        le.base = (ny * le.col).rem_euclid(nx) as f64 * width;
        le.t_ref = le.shifts as f64 * le.interval;
        le.next = (le.shifts + 1) as f64 * le.interval;
        self.counts.shifts += 1;
        self.update_rows();
        // Every particle meets the column that entered the window of the row above; the new
        // column of the row below holds the same pairs.
        for k in 0..self.state.len() {
            self.scan_into_queue(k, Visit::ShiftColumn { low_end: up });
        }
        self.purge_if_needed();
    }

    /// Moves the Lees–Edwards window by one column at the scheduled time.
    pub(super) fn shift_window(&mut self) {
        if self.grid.sliding {
            self.shift_rows();
            return;
        }
        let le = &mut self.le;
        le.shifts += 1;
        let t_event = le.shifts as f64 * le.interval;
        let nx = self.grid.n[0] as i64;
        let width = self.grid.width[0];
        if le.velocity > 0.0 {
            le.q = (le.q + 1).rem_euclid(nx);
            // δ advanced incrementally by one cell width and wrapped into [0, L_x), snapped to
            // the exact multiple so that it cannot drift.
            let advanced =
                self.shear
                    .advance_offset(le.base, le.interval, self.length[1], self.length[0]);
            le.base = (advanced / width).round().rem_euclid(nx as f64) * width;
            debug_assert_eq!(le.base, le.q as f64 * width);
        } else {
            le.q -= 1;
            if le.q < 0 {
                le.q += nx;
            }
            le.base = (le.q + 1) as f64 * width;
        }
        le.t_ref = t_event;
        le.next = (le.shifts + 1) as f64 * le.interval;
        self.counts.shifts += 1;
        // Predict the top row against the image column that entered its window; the bottom
        // row's new column holds the same pairs.
        let ny = self.grid.n[1];
        let nz = if D == 3 { self.grid.n[D - 1] } else { 1 };
        let up = self.le.velocity > 0.0;
        for z in 0..nz {
            for x in 0..self.grid.n[0] {
                let mut c = [0usize; D];
                c[0] = x;
                c[1] = ny - 1;
                if D == 3 {
                    c[D - 1] = z;
                }
                let cell = self.grid.index(c);
                let mut p = self.grid.head[cell];
                while p != NIL {
                    let k = p as usize;
                    p = self.grid.next[k];
                    self.scan_into_queue(k, Visit::ShiftColumn { low_end: up });
                }
            }
        }
        self.purge_if_needed();
    }
}
