//! Cell lists in a periodic box with Lees–Edwards (sliding-brick) boundaries (notes B.4-B.5).
//!
//! The box [0, L_x) × [0, L_y) (× [0, L_z)) is cut into cells at least as wide as the
//! largest contact distance, so that particles in contact sit in neighbouring cells. Under
//! shear the image box above (below) is displaced by +δ (−δ) along x and moves at +aL_y
//! (−aL_y): the top row of cells neighbours a shifted row of the bottom row's images. With
//! δ/ℓ_x = q + f (q integer, 0 ≤ f < 1) the reachable image columns of top-row column i_x are
//! J ∈ {i_x − q − 2, …, i_x − q + 1} and those of bottom-row column i_x are
//! J ∈ {i_x + q − 1, …, i_x + q + 2}, unwrapped: column J mod n_x, x-image floor(J/n_x). The
//! solver keeps q as an integer that changes only at scheduled shift events, at which the one
//! column entering each window is predicted against.
//!
//! With sliding rows (sheared runs with enough columns) every row of cells moves along x at
//! the flow velocity of its centre, so the flow no longer carries particles across cells.
//! Row j sits at offset s_j(t) = (2j − n_y + 1) Δ(t)/2 with Δ(t) = a ℓ_y t, adjacent rows
//! differ by Δ, and the image of row 0 above the top row is exactly row n_y (its offset is
//! s_0 + δ with δ = aL_y t = n_y Δ). So every pair of adjacent rows, the sheared boundary
//! included, is one four-column window with the same q = ⌊Δ/ℓ_x⌋ mod n_x, and one global
//! shift event every ℓ_x/(|a| ℓ_y) advances all of them. Column indices are then relative to
//! the row, and separations along x are folded per pair.
//!
//! Particles of a cell form a doubly linked list, so moves cost O(1) and nothing allocates.

use crate::dim::{Dim, Dimension, VecD, Vector};

/// End of a cell's list.
pub(crate) const NIL: u32 = u32::MAX;

/// Calls `$grid.$walk::<X0, X1, Y0, Y1, Z0, Z1>($args)` with the constant offset spans of a
/// full or layer visit, so that each visit gets its own unrolled copy of the walk; any
/// other visit panics (the walks of an unsheared box never see one).
macro_rules! with_constant_spans {
    ($visit:expr, $grid:ident . $walk:ident ( $($arg:expr),* )) => {
        match $visit {
            Visit::Layer(0, -1) => $grid.$walk::<-1, -1, -1, 1, -1, 1>($($arg),*),
            Visit::Layer(0, 1) => $grid.$walk::<1, 1, -1, 1, -1, 1>($($arg),*),
            Visit::Layer(1, -1) => $grid.$walk::<-1, 1, -1, -1, -1, 1>($($arg),*),
            Visit::Layer(1, 1) => $grid.$walk::<-1, 1, 1, 1, -1, 1>($($arg),*),
            Visit::Layer(2, -1) if D == 3 => $grid.$walk::<-1, 1, -1, 1, -1, -1>($($arg),*),
            Visit::Layer(2, 1) if D == 3 => $grid.$walk::<-1, 1, -1, 1, 1, 1>($($arg),*),
            Visit::All => $grid.$walk::<-1, 1, -1, 1, -1, 1>($($arg),*),
            visit => panic!("{visit:?} is not a walk of an unsheared box"),
        }
    };
}

/// The instantaneous state of the sliding images.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slide {
    /// True under shear.
    pub sheared: bool,
    /// The current offset δ(t) of the image box above.
    pub offset: f64,
    /// The window index q (of the sheared boundary, or of every row pair with sliding rows).
    pub q: i64,
    /// Velocity a L_y of the image box above.
    pub velocity: f64,
}

impl Slide {
    /// No shear: no offset and no relative velocity of the images.
    pub const UNSHEARED: Slide = Slide {
        sheared: false,
        offset: 0.0,
        q: 0,
        velocity: 0.0,
    };
}

/// A cell grid with linked lists of particles.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Grid<const D: usize>
where
    Dim<D>: Dimension,
{
    pub length: VecD<D>,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays::array"))]
    pub n: [usize; D],
    pub width: VecD<D>,
    pub inv_width: VecD<D>,
    pub head: Vec<u32>,
    pub next: Vec<u32>,
    pub prev: Vec<u32>,
    pub cell_of: Vec<u32>,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays::array_vec"))]
    pub coords_of: Vec<[u32; D]>,
    /// Rows of cells slide along x with the flow (sheared runs): every pair of adjacent rows
    /// is seen through a four-column window.
    pub sliding: bool,
}

impl<const D: usize> Grid<D>
where
    Dim<D>: Dimension,
{
    /// A grid of cells at least `min_width` wide; `None` when an axis has fewer than
    /// `min_cells[k]` cells.
    pub fn new(
        length: VecD<D>,
        min_width: f64,
        particles: usize,
        min_cells: [usize; D],
    ) -> Option<Self> {
        let mut n = [0usize; D];
        for k in 0..D {
            let cells = (length[k] / min_width).floor();
            if cells.is_nan() || cells < min_cells[k] as f64 {
                return None;
            }
            n[k] = (cells as usize).min(1 << 20);
        }
        let total: usize = n.iter().product();
        if total >= u32::MAX as usize {
            return None;
        }
        let width = VecD::<D>::from_fn(|k| length[k] / n[k] as f64);
        let inv_width = VecD::<D>::from_fn(|k| n[k] as f64 / length[k]);
        Some(Self {
            length,
            n,
            width,
            inv_width,
            head: vec![NIL; total],
            next: vec![NIL; particles],
            prev: vec![NIL; particles],
            cell_of: vec![0; particles],
            coords_of: vec![[0; D]; particles],
            sliding: false,
        })
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.head.len()
    }

    /// Cell coordinates of a linear index.
    #[inline]
    pub fn coords(&self, cell: usize) -> [usize; D] {
        let mut c = [0usize; D];
        let mut rest = cell;
        for k in 0..D {
            c[k] = rest % self.n[k];
            rest /= self.n[k];
        }
        c
    }

    /// Linear index of cell coordinates.
    #[inline]
    pub fn index(&self, c: [usize; D]) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            idx = idx * self.n[k] + c[k];
        }
        idx
    }

    /// The cell holding position `r` (clamped into the grid).
    #[inline]
    pub fn locate(&self, r: VecD<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            let x = (r[k] * self.inv_width[k]).floor();
            c[k] = if x <= 0.0 {
                0
            } else {
                (x as usize).min(self.n[k] - 1)
            };
        }
        c
    }

    /// Puts particle `p` into `cell`.
    #[inline]
    pub fn insert(&mut self, p: usize, cell: usize) {
        let old = self.head[cell];
        self.next[p] = old;
        self.prev[p] = NIL;
        if old != NIL {
            self.prev[old as usize] = p as u32;
        }
        self.head[cell] = p as u32;
        self.cell_of[p] = cell as u32;
        let c = self.coords(cell);
        self.coords_of[p] = core::array::from_fn(|k| c[k] as u32);
    }

    /// Empties every cell and files particle p into `cells[p]`, each cell's list in
    /// increasing p.
    pub fn refile(&mut self, cells: &[u32]) {
        self.head.iter_mut().for_each(|h| *h = NIL);
        for p in (0..cells.len()).rev() {
            self.insert(p, cells[p] as usize);
        }
    }

    /// A key along a Z-order curve through the cells: particles sorted by it lie close in
    /// memory when they lie close in space.
    pub fn z_order(&self, p: usize) -> u64 {
        // Spreads the low 21 bits of x to every third bit.
        fn spread(x: u32) -> u64 {
            let mut x = u64::from(x) & 0x1f_ffff;
            x = (x | x << 32) & 0x1f_0000_0000_ffff;
            x = (x | x << 16) & 0x1f_0000_ff00_00ff;
            x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
            x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
            (x | x << 2) & 0x1249_2492_4924_9249
        }
        let c = &self.coords_of[p];
        (0..D).fold(0, |key, a| key | spread(c[a]) << a)
    }

    /// Cell coordinates of particle `p`.
    #[inline]
    pub fn coords_of(&self, p: usize) -> [usize; D] {
        let c = &self.coords_of[p];
        core::array::from_fn(|k| c[k] as usize)
    }

    /// Takes particle `p` out of its cell.
    #[inline]
    pub fn remove(&mut self, p: usize) {
        let (prev, next) = (self.prev[p], self.next[p]);
        if prev == NIL {
            self.head[self.cell_of[p] as usize] = next;
        } else {
            self.next[prev as usize] = next;
        }
        if next != NIL {
            self.prev[next as usize] = prev;
        }
    }

    /// Moves particle `p` to `cell`.
    #[inline]
    pub fn relocate(&mut self, p: usize, cell: usize) {
        self.remove(p);
        self.insert(p, cell);
    }

    /// Calls `f(cell, image_shift, image_velocity_x)` for the neighbour cells of `c` (itself
    /// included) selected by `visit`, each with the displacement of the image to use and the
    /// x-velocity of that image relative to the original. With sliding rows the x-shift holds
    /// only the Lees–Edwards offset: the caller folds separations along x.
    #[inline]
    pub fn neighbours<F: FnMut(usize, VecD<D>, f64)>(
        &self,
        c: [usize; D],
        slide: &Slide,
        visit: Visit,
        mut f: F,
    ) {
        let nx = self.n[0] as i64;
        let ny = self.n[1] as i64;
        let cx = c[0] as i64;
        let cy = c[1] as i64;
        let (lx, ly) = (self.length[0], self.length[1]);
        let z_range = if D == 3 { -1i64..=1 } else { 0i64..=0 };
        let q = slide.q;
        for dy in -1i64..=1 {
            match visit {
                Visit::Layer(1, dir) if dy != dir => continue,
                Visit::ShiftColumn { .. } if dy != 1 => continue,
                _ => {}
            }
            let mut row = cy + dy;
            let mut y_shift = 0.0;
            let mut x_offset = 0.0;
            let mut v_shift = 0.0;
            let mut wrapped = false;
            if row < 0 {
                row += ny;
                y_shift = -ly;
                wrapped = true;
                if slide.sheared {
                    x_offset = -slide.offset;
                    v_shift = -slide.velocity;
                }
            } else if row >= ny {
                row -= ny;
                y_shift = ly;
                wrapped = true;
                if slide.sheared {
                    x_offset = slide.offset;
                    v_shift = slide.velocity;
                }
            }
            let windowed = if self.sliding {
                dy != 0
            } else {
                wrapped && slide.sheared
            };
            let (mut j_lo, mut j_hi) = if windowed {
                let lo = if dy > 0 { cx - q - 2 } else { cx + q - 1 };
                (lo, lo + 3)
            } else {
                (cx - 1, cx + 1)
            };
            match visit {
                Visit::Layer(0, dir) => {
                    if dir > 0 {
                        j_lo = j_hi;
                    } else {
                        j_hi = j_lo;
                    }
                }
                Visit::ShiftColumn { low_end } => {
                    if low_end {
                        j_hi = j_lo;
                    } else {
                        j_lo = j_hi;
                    }
                }
                _ => {}
            }
            // Column and x-image of j_lo, then stepped without divisions.
            let col_lo = j_lo.rem_euclid(nx);
            let image_lo = j_lo.div_euclid(nx);
            for dz in z_range.clone() {
                if let Visit::Layer(2, dir) = visit
                    && dz != dir
                {
                    continue;
                }
                // Cells of one (row, z) strip are contiguous along x.
                let (strip, z_shift) = if D == 3 {
                    let nz = self.n[D - 1] as i64;
                    let z = c[D - 1] as i64 + dz;
                    let (zc, zi) = if z < 0 {
                        (z + nz, -1.0)
                    } else if z >= nz {
                        (z - nz, 1.0)
                    } else {
                        (z, 0.0)
                    };
                    (nx * (row + ny * zc), zi * self.length[D - 1])
                } else {
                    (nx * row, 0.0)
                };
                let (mut col, mut image) = (col_lo, image_lo);
                for j in j_lo..=j_hi {
                    if j > j_lo {
                        col += 1;
                        if col == nx {
                            col = 0;
                            image += 1;
                        }
                    }
                    if let Visit::RowChange { dir, old_col } = visit {
                        // Skip the columns the old cell already saw in the same row.
                        if dy == -dir {
                            let d = (j - old_col).rem_euclid(nx);
                            if d <= 1 || d == nx - 1 {
                                continue;
                            }
                        } else if dy == 0 {
                            let lo = if dir > 0 {
                                old_col - q - 2
                            } else {
                                old_col + q - 1
                            };
                            if (j - lo).rem_euclid(nx) <= 3 {
                                continue;
                            }
                        }
                    }
                    let mut shift = VecD::<D>::ZERO;
                    shift[0] = if self.sliding {
                        x_offset
                    } else {
                        image as f64 * lx + x_offset
                    };
                    shift[1] = y_shift;
                    if D == 3 {
                        shift[D - 1] = z_shift;
                    }
                    f((col + strip) as usize, shift, v_shift);
                }
            }
        }
    }
}

impl<const D: usize> Grid<D>
where
    Dim<D>: Dimension,
{
    /// [`Grid::neighbours`] for an unsheared box and a full or layer visit: calls
    /// `f(cell, image_shift)`. The wrap of each axis is worked out once per call instead of
    /// once per cell, about a fifth of the instructions of a walk through mostly empty
    /// cells.
    #[inline]
    pub fn neighbours_unsheared<F: FnMut(usize, VecD<D>)>(
        &self,
        c: [usize; D],
        visit: Visit,
        f: F,
    ) {
        // As in `occupied_interior`, each visit has its own copy of the walk with constant
        // spans, so that the compiler unrolls it (`benches/edmd_counts.sh`).
        with_constant_spans!(visit, self.unsheared_block(c, f))
    }

    /// [`Grid::neighbours_unsheared`] for the block of offsets [X0, X1] × [Y0, Y1] (×
    /// [Z0, Z1] in 3D) around cell `c`, z slowest and x fastest.
    #[inline(always)]
    fn unsheared_block<
        const X0: i64,
        const X1: i64,
        const Y0: i64,
        const Y1: i64,
        const Z0: i64,
        const Z1: i64,
    >(
        &self,
        c: [usize; D],
        mut f: impl FnMut(usize, VecD<D>),
    ) {
        // Per axis: the neighbour coordinates' contributions to the cell index, with the
        // image shift of each.
        let mut index = [[0usize; 3]; D];
        let mut shift = [[0.0f64; 3]; D];
        let spans = [(X0, X1), (Y0, Y1), (Z0, Z1)];
        let mut stride = 1usize;
        for k in 0..D {
            let (lo, hi) = spans[k];
            let n = self.n[k] as i64;
            for (slot, d) in (lo..=hi).enumerate() {
                let x = wrap_coordinate(c[k] as i64 + d, n);
                index[k][slot] = x.0 as usize * stride;
                shift[k][slot] = x.1 * self.length[k];
            }
            stride *= self.n[k];
        }
        let (zs, z_count) = if D == 3 {
            (index[D - 1], (Z1 - Z0 + 1) as usize)
        } else {
            ([0; 3], 1)
        };
        for iz in 0..z_count {
            for iy in 0..(Y1 - Y0 + 1) as usize {
                let base = zs[iz] + index[1][iy];
                let mut s = VecD::<D>::ZERO;
                s[1] = shift[1][iy];
                if D == 3 {
                    s[D - 1] = shift[D - 1][iz];
                }
                for ix in 0..(X1 - X0 + 1) as usize {
                    s[0] = shift[0][ix];
                    f(base + index[0][ix], s);
                }
            }
        }
    }
}

impl<const D: usize> Grid<D>
where
    Dim<D>: Dimension,
{
    // Most cells of a neighbourhood are empty or hold one particle, so whether a cell's list
    // goes on is a coin flip per cell. The walks below first gather the heads of the
    // occupied cells without a branch (`count += head != NIL`); each list is then walked
    // from its first particle.

    /// True when cell `c` lies a cell or more away from every face, so that its neighbours
    /// are fixed offsets from its own index with no image shift (77 % of a 24³ grid).
    #[inline(always)]
    pub fn is_interior(&self, c: [usize; D]) -> bool {
        (0..D).all(|k| c[k] >= 1 && c[k] + 1 < self.n[k])
    }

    /// [`Grid::occupied_unsheared`] for an interior cell ([`Grid::is_interior`]): only the
    /// first particles, the image shifts being zero. The cells are visited in the order of
    /// the general walk, so that predictions, ties included, do not depend on the walk.
    #[inline(always)]
    pub fn occupied_interior(&self, c: [usize; D], visit: Visit, heads: &mut [u32; 27]) -> usize {
        debug_assert!(self.is_interior(c));
        let centre = self.index(c);
        // Each visit gets its own copy of the walk with constant spans, which the compiler
        // unrolls into straight loads: about 7 instructions a cell instead of 16 for loops
        // over spans known only at run time (`benches/edmd_counts.sh`).
        with_constant_spans!(visit, self.heads_in_block(centre, heads))
    }

    /// The first particles of the occupied cells of the block [X0, X1] × [Y0, Y1] (×
    /// [Z0, Z1] in 3D) of offsets around the interior cell `centre`, x fastest, written to
    /// the front of `heads`; returns how many.
    #[inline(always)]
    fn heads_in_block<
        const X0: i64,
        const X1: i64,
        const Y0: i64,
        const Y1: i64,
        const Z0: i64,
        const Z1: i64,
    >(
        &self,
        centre: usize,
        heads: &mut [u32; 27],
    ) -> usize {
        let row = self.n[0] as i64;
        let (layer, z0, z1) = if D == 3 {
            (row * self.n[1] as i64, Z0, Z1)
        } else {
            (0, 0, 0)
        };
        let centre = centre as i64;
        // The whole block in one slice: one bounds check instead of one per cell.
        let low = centre + z0 * layer + Y0 * row + X0;
        let high = centre + z1 * layer + Y1 * row + X1;
        let block = &self.head[low as usize..=high as usize];
        let mut count = 0;
        for dz in z0..=z1 {
            for dy in Y0..=Y1 {
                for dx in X0..=X1 {
                    let at = (centre + dz * layer + dy * row + dx - low) as usize;
                    debug_assert!(at < block.len() && count < heads.len());
                    // SAFETY: `at` lies between 0 (the block's first cell) and
                    // high − low (its last), and `count` counts at most the block's cells,
                    // at most 3^D ≤ 27.
                    unsafe {
                        let head = *block.get_unchecked(at);
                        *heads.get_unchecked_mut(count) = head;
                        count += usize::from(head != NIL);
                    }
                }
            }
        }
        count
    }

    /// The occupied cells among [`Grid::neighbours_unsheared`]: the first particle of each
    /// and its image shift, written to the front of `occupied`; returns how many.
    #[inline(always)]
    pub fn occupied_unsheared(
        &self,
        c: [usize; D],
        visit: Visit,
        occupied: &mut [(u32, VecD<D>); 27],
    ) -> usize {
        let mut count = 0;
        self.neighbours_unsheared(c, visit, |cell, shift| {
            let head = self.head[cell];
            occupied[count] = (head, shift);
            count += usize::from(head != NIL);
        });
        count
    }

    /// The occupied cells among [`Grid::neighbours`]: the first particle of each, its image
    /// shift and the image's x-velocity, written to the front of `occupied` (at most 3 rows,
    /// × 3 layers in 3D, of at most 4 columns); returns how many.
    #[inline(always)]
    pub fn occupied(
        &self,
        c: [usize; D],
        slide: &Slide,
        visit: Visit,
        occupied: &mut [(u32, VecD<D>, f64); 36],
    ) -> usize {
        let mut count = 0;
        self.neighbours(c, slide, visit, |cell, shift, vshift| {
            let head = self.head[cell];
            occupied[count] = (head, shift, vshift);
            count += usize::from(head != NIL);
        });
        count
    }

    /// Calls `f` for every particle of the cell list that starts at `head` (not [`NIL`]).
    #[inline(always)]
    pub fn for_each_from<F: FnMut(usize)>(&self, head: u32, mut f: F) {
        let mut l = head;
        loop {
            let p = l as usize;
            l = self.next[p];
            f(p);
            if l == NIL {
                break;
            }
        }
    }
}

/// Cell coordinate `x` (one cell outside the grid at most) wrapped into `0..n`, and the
/// periodic image (−1, 0 or +1) it came from.
#[inline(always)]
fn wrap_coordinate(x: i64, n: i64) -> (i64, f64) {
    if x < 0 {
        (x + n, -1.0)
    } else if x >= n {
        (x - n, 1.0)
    } else {
        (x, 0.0)
    }
}

/// Which part of a cell's neighbourhood [`Grid::neighbours`] visits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Visit {
    /// Every neighbour cell.
    All,
    /// The cells newly adjacent after entering the cell by a crossing along `axis` in
    /// direction `dir` (the far layer).
    Layer(usize, i64),
    /// The row above only, one column: the low end of its window (`true`) or the high end.
    /// This is the column that enters the window at a shift event.
    ShiftColumn { low_end: bool },
    /// Sliding rows: the cells newly adjacent after entering the row from the row `−dir`
    /// away, where the particle was in column `old_col`.
    RowChange { dir: i64, old_col: i64 },
}

/// Folds a separation along x into [−L/2, L/2] (one period of images).
#[inline(always)]
pub(crate) fn fold(x: f64, length: f64, inv_length: f64) -> f64 {
    let s = x * inv_length;
    if s.abs() <= 0.5 {
        return x;
    }
    let k = (s + if s >= 0.0 { 0.5 } else { -0.5 }) as i64;
    x - k as f64 * length
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn index_and_coords_are_inverse() {
        let g = Grid::<3>::new(DVec3::new(10.0, 8.0, 6.0), 1.0, 1, [3, 3, 3]).unwrap();
        for cell in 0..g.cells() {
            assert_eq!(g.index(g.coords(cell)), cell);
        }
    }

    #[test]
    fn neighbourhood_sizes() {
        let g = Grid::<3>::new(DVec3::new(10.0, 8.0, 6.0), 1.0, 1, [3, 3, 3]).unwrap();
        let slide = Slide {
            sheared: true,
            offset: 2.5,
            q: 2,
            velocity: 8.0,
        };
        let count = |c: [usize; 3], visit| {
            let mut k = 0;
            g.neighbours(c, &slide, visit, |_, _, _| k += 1);
            k
        };
        assert_eq!(count([4, 3, 2], Visit::All), 27);
        // Top row: 9 ordinary cells in the two rows below and 4 × 3 image cells above.
        assert_eq!(count([4, 7, 2], Visit::All), 18 + 12);
        assert_eq!(count([4, 7, 2], Visit::Layer(0, 1)), 3 + 3 + 3);
        assert_eq!(count([4, 7, 2], Visit::Layer(1, 1)), 12);
    }

    #[test]
    fn sliding_neighbourhood_sizes() {
        let mut g = Grid::<3>::new(DVec3::new(10.0, 8.0, 6.0), 1.0, 1, [3, 3, 3]).unwrap();
        g.sliding = true;
        let slide = Slide {
            sheared: true,
            offset: 2.5,
            q: 2,
            velocity: 8.0,
        };
        let count = |c: [usize; 3], visit| {
            let mut k = 0;
            g.neighbours(c, &slide, visit, |_, _, _| k += 1);
            k
        };
        // Every row pair is a four-column window: (3 + 4 + 4) columns × 3 layers.
        assert_eq!(count([4, 3, 2], Visit::All), 33);
        assert_eq!(count([4, 7, 2], Visit::All), 33);
        assert_eq!(count([4, 3, 2], Visit::ShiftColumn { low_end: true }), 3);
        // Entering row 3 from below out of column i = 7: the new column is i' = i − q − 1
        // or i − q. The far row's window and one column of the row left are new.
        for new_col in [4, 5] {
            let visit = Visit::RowChange { dir: 1, old_col: 7 };
            assert_eq!(count([new_col, 3, 2], visit), (4 + 1) * 3);
        }
    }

    /// The interior walk finds the same occupied cells, in the same order, as the general
    /// walk, for every interior cell of a 2D and a 3D grid and every visit.
    #[test]
    fn interior_walk_matches_the_general_walk() {
        fn check<const D: usize>(length: VecD<D>, particles: usize)
        where
            Dim<D>: Dimension,
        {
            let mut g = Grid::<D>::new(length, 1.0, particles, [3; D]).unwrap();
            // A deterministic scatter that leaves about half of the cells empty.
            let mut state = 0x9e37_79b9_7f4a_7c15u64;
            for p in 0..particles {
                let r = VecD::<D>::from_fn(|k| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 11) as f64 / (1u64 << 53) as f64 * length[k]
                });
                let cell = g.index(g.locate(r));
                g.insert(p, cell);
            }
            let mut visits = vec![Visit::All];
            for axis in 0..D {
                visits.push(Visit::Layer(axis, -1));
                visits.push(Visit::Layer(axis, 1));
            }
            let mut interior = 0;
            for cell in 0..g.cells() {
                let c = g.coords(cell);
                if !g.is_interior(c) {
                    continue;
                }
                interior += 1;
                for &visit in &visits {
                    let mut general = [(NIL, VecD::<D>::ZERO); 27];
                    let n = g.occupied_unsheared(c, visit, &mut general);
                    let mut heads = [NIL; 27];
                    let m = g.occupied_interior(c, visit, &mut heads);
                    assert_eq!(m, n, "cell {c:?}, {visit:?}");
                    for i in 0..n {
                        assert_eq!(heads[i], general[i].0, "cell {c:?}, {visit:?}");
                        assert_eq!(general[i].1, VecD::<D>::ZERO);
                    }
                }
            }
            assert!(interior > 0);
        }
        check::<3>(DVec3::new(7.0, 6.0, 5.0), 100);
        check::<2>(glam::DVec2::new(9.0, 7.0), 30);
    }
}
