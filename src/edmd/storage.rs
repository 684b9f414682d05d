//! Particle storage. Each particle keeps a delayed state, its position and lab velocity at
//! the time of its last event, and is brought to the current time only when it takes part
//! in one, its free flight then added exactly to the window integrals. The storage is
//! renumbered by position from time to time so that neighbours in space are neighbours in
//! memory (the numbers seen outside stay fixed), and without shear Verlet neighbour lists
//! can replace the cells for pair prediction in dense boxes.

use super::cells::{Grid, NIL, Visit};
use super::nlist::NeighbourLists;
use super::{Edmd, EventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result, check};
use crate::shear::ShearState;
use crate::solver::EventKind;

/// Largest twice-expected list length for which lists are used: a list holds at most
/// `u16::MAX` partners.
const MAX_LIST_CAPACITY: usize = 16_384;
/// Partners one list renewal gathers in an array before listing them (more go to a vector).
const GATHER: usize = 256;

/// Position, lab velocity and the time they refer to (the delayed state), with the species,
/// so that a pair test reads one cache line per partner.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct State<const D: usize>
where
    Dim<D>: Dimension,
{
    pub(super) r: VecD<D>,
    pub(super) v: VecD<D>,
    pub(super) t: f64,
    pub(super) species: u32,
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// Renumbers the particle storage by position (along a Z-order curve through the cells,
    /// within each species) every `interval` collisions per particle, or never when `None`,
    /// so that neighbours in space are neighbours in memory. The particle numbers seen
    /// outside (events, collision records, snapshots, errors) do not change, and neither
    /// does the dynamics: only the tie-breaking of events at exactly equal times. The
    /// default is `Some(50.0)` from 30 000 particles, where the particle data outgrow the
    /// cache, and `None` below. The first renumbering is done at once.
    ///
    /// Errors: [`Error::OutOfRange`] for an interval that is not positive and finite.
    pub fn set_reorder_interval(&mut self, interval: Option<f64>) -> Result<()> {
        if let Some(c) = interval {
            check(
                "reorder_interval",
                c,
                c > 0.0 && c.is_finite(),
                "collisions per particle > 0",
            )?;
            self.reorder_interval = interval;
            self.reorder();
        } else {
            self.reorder_interval = None;
            self.next_reorder = u64::MAX;
        }
        Ok(())
    }

    /// The collisions per particle between renumberings of the storage, `None` when never.
    pub fn reorder_interval(&self) -> Option<f64> {
        self.reorder_interval
    }

    /// Uses Verlet neighbour lists with skin `skin` (in units of the largest contact
    /// distance, 0 < skin < 1) for pair prediction, or cells when `None`. Lists are used
    /// only without shear. The default is `Some(0.6)` without shear at packing fractions
    /// φ ≥ 0.45 (3D) or φ ≥ 0.7 (2D), where they are faster, and `None` otherwise. The
    /// collision sequence is the same either way (to round-off in near-ties).
    ///
    /// Errors: [`Error::OutOfRange`] for a skin outside (0, 1) or under shear,
    /// [`Error::InfeasiblePacking`] when the box holds fewer than 3 list cells per axis, or
    /// when a list would hold several thousand partners (the solver then keeps the cells it
    /// had).
    pub fn set_neighbour_skin(&mut self, skin: Option<f64>) -> Result<()> {
        self.sync_all();
        let n = self.state.len();
        let Some(skin) = skin else {
            if self.lists.is_none() {
                return Ok(());
            }
            self.wrap_all();
            let grid = Grid::<D>::new(self.length, self.cell_width, n, [3; D])
                .expect("the cells fitted at construction");
            self.install_grid(grid);
            self.lists = None;
            self.rebuild_queue();
            return Ok(());
        };
        if S::SHEARED {
            return Err(Error::OutOfRange {
                name: "neighbour_skin",
                value: skin,
                expected: "no neighbour lists under shear (cells are used)",
            });
        }
        check(
            "neighbour_skin",
            skin,
            skin > 0.0 && skin < 1.0,
            "a skin in (0, 1) contact distances",
        )?;
        let sigma_max = self.cell_width / self.config.cell_size_factor / (1.0 + 1e-9);
        let skin_abs = skin * sigma_max;
        let width = (sigma_max + skin_abs) * (1.0 + 1e-9);
        let Some(grid) = Grid::<D>::new(self.length, width, n, [3; D]) else {
            return Err(Error::InfeasiblePacking {
                particles: n,
                packing_fraction: self.number_density(),
                reason: "the box holds fewer than 3 neighbour-list cells per axis: use cells",
            });
        };
        // Expected partners: the density times the ball of radius σ_max + skin, doubled.
        let ball = Dim::<D>::VOLUME_FACTOR * (2.0 * (sigma_max + skin_abs)).powi(D as i32);
        let capacity = (2.0 * self.number_density() * ball).ceil() as usize + 4;
        if capacity > MAX_LIST_CAPACITY {
            return Err(Error::InfeasiblePacking {
                particles: n,
                packing_fraction: self.number_density(),
                reason: "too many partners per neighbour list (extreme size ratio): use cells",
            });
        }
        self.wrap_all();
        self.install_grid(grid);
        let mut lists = NeighbourLists::<D>::new(n, skin_abs, capacity);
        lists.reach = (sigma_max + skin_abs) * (1.0 + 1e-9);
        lists.relative = skin;
        for k in 0..n {
            lists.centre[k] = self.state[k].r;
        }
        self.lists = Some(lists);
        for k in 0..n {
            self.build_list(k, true);
        }
        if let Some(lists) = self.lists.as_mut() {
            lists.compact();
        }
        self.rebuild_queue();
        Ok(())
    }

    /// The neighbour-list skin in units of the largest contact distance, `None` when cells
    /// are used for pair prediction.
    pub fn neighbour_skin(&self) -> Option<f64> {
        self.lists.as_ref().map(|l| l.relative)
    }

    #[inline]
    pub(super) fn mass_of(&self, k: usize) -> f64 {
        self.masses[self.state[k].species as usize]
    }

    #[inline]
    pub(super) fn pair_sigma2(&self, k: usize, l: usize) -> f64 {
        let s = self.pairs.species();
        self.sigma2[self.state[k].species as usize * s + self.state[l].species as usize]
    }

    #[inline]
    pub(super) fn flow(&self, r: VecD<D>) -> VecD<D> {
        self.shear
            .flow_velocity(r - VecD::<D>::UNIT_Y * (0.5 * self.length[1]))
    }

    #[inline]
    pub(super) fn position_now(&self, k: usize) -> VecD<D> {
        let s = &self.state[k];
        s.r + s.v * (self.time - s.t)
    }

    /// Position folded into the box (for diagnostics).
    pub(super) fn wrapped(&self, k: usize) -> VecD<D> {
        let r = self.position_now(k);
        VecD::<D>::from_fn(|a| {
            let x = r[a].rem_euclid(self.length[a]);
            if x >= self.length[a] { 0.0 } else { x }
        })
    }

    #[inline]
    pub(super) fn peculiar_now(&self, k: usize) -> VecD<D> {
        let r = self.position_now(k);
        self.shear.peculiar(
            r - VecD::<D>::UNIT_Y * (0.5 * self.length[1]),
            self.state[k].v,
        )
    }

    /// Brings particle k to the current time, adding its flight to the window integrals.
    #[inline]
    pub(super) fn advance(&mut self, k: usize) {
        let now = self.time;
        let s = self.state[k];
        let dt = now - s.t;
        if dt == 0.0 {
            return;
        }
        if self.measuring {
            let i = self.state[k].species as usize;
            let v0 = self
                .shear
                .peculiar(s.r - VecD::<D>::UNIT_Y * (0.5 * self.length[1]), s.v);
            self.window
                .flight(i, self.masses[i], v0, s.v[1], dt, S::SHEARED);
        }
        let st = &mut self.state[k];
        st.r = s.r + s.v * dt;
        st.t = now;
    }

    /// Brings every particle to the current time.
    pub(super) fn sync_all(&mut self) {
        for k in 0..self.state.len() {
            self.advance(k);
        }
        self.snapshot.take();
    }

    /// Folds every stored position into the box (unsheared boxes only).
    fn wrap_all(&mut self) {
        debug_assert!(!S::SHEARED);
        for st in &mut self.state {
            for a in 0..D {
                let x = st.r[a].rem_euclid(self.length[a]);
                st.r[a] = if x >= self.length[a] { 0.0 } else { x };
            }
        }
    }

    /// Replaces the cell grid and files every particle by its stored position.
    fn install_grid(&mut self, grid: Grid<D>) {
        self.grid = grid;
        for k in 0..self.state.len() {
            let idx = self.grid.index(self.grid.locate(self.state[k].r));
            self.grid.insert(k, idx);
        }
    }

    /// Adds to k's list (and symmetrically) every particle whose list centre lies within
    /// σ_max + skin of k's (a superset of the pairs within σ_kl + skin); only partners l > k
    /// when `initial`.
    fn build_list(&mut self, k: usize, initial: bool) {
        let Some(lists) = self.lists.as_mut() else {
            return;
        };
        let reach = lists.reach * lists.reach;
        let coords = self.grid.coords_of(k);
        let grid = &self.grid;
        // The partners are gathered first and listed after: the gathering loop then only
        // reads, and keeps the centres and the cell links in registers. Only extreme size
        // ratios find more than the array holds; the rest go to a vector, in walk order.
        let mut found = [0u32; GATHER];
        let mut gathered = 0usize;
        let mut more = Vec::new();
        let mut gather = |ck: VecD<D>, head: u32| {
            let centre = &lists.centre;
            grid.for_each_from(head, |l| {
                let near = (ck - centre[l]).length_squared() < reach;
                if near && l != k && !(initial && l < k) {
                    if gathered < GATHER {
                        found[gathered] = l as u32;
                        gathered += 1;
                    } else {
                        more.push(l as u32);
                    }
                }
            });
        };
        let ck = lists.centre[k];
        if grid.is_interior(coords) {
            let mut heads = [NIL; 27];
            let count = grid.occupied_interior(coords, Visit::All, &mut heads);
            for &head in &heads[..count] {
                gather(ck, head);
            }
        } else {
            // Centres lie in the box and in their cells, so the image shifts of the cells
            // are exact.
            let mut occupied = [(NIL, VecD::<D>::ZERO); 27];
            let count = grid.occupied_unsheared(coords, Visit::All, &mut occupied);
            for &(head, shift) in &occupied[..count] {
                gather(ck - shift, head);
            }
        }
        for &l in found[..gathered].iter().chain(&more) {
            lists.push(k, l as usize);
            lists.push(l as usize, k);
        }
    }

    /// Renews k's neighbour list around its current position (its expiry event).
    pub(super) fn renew_list(&mut self, k: usize) {
        self.advance(k);
        let mut r = self.state[k].r;
        for a in 0..D {
            // Since its last renewal the particle moved by less than the skin, so it is at
            // most one period out: one addition puts it back, as `rem_euclid` would (exactly
            // so above the box, by Sterbenz's lemma), without its division.
            let length = self.length[a];
            let x = if r[a] >= length {
                r[a] - length
            } else if r[a] < 0.0 {
                r[a] + length
            } else {
                r[a]
            };
            let x = if (0.0..length).contains(&x) {
                x
            } else {
                x.rem_euclid(length)
            };
            r[a] = if x >= length { 0.0 } else { x };
        }
        self.state[k].r = r;
        let Some(lists) = self.lists.as_mut() else {
            return;
        };
        for i in 0..lists.partners(k).len() {
            let l = lists.partners(k)[i] as usize;
            lists.remove(l, k);
        }
        lists.clear(k);
        lists.centre[k] = r;
        let idx = self.grid.index(self.grid.locate(r));
        if idx != self.grid.cell_of[k] as usize {
            self.grid.relocate(k, idx);
        }
        self.build_list(k, false);
        // k's velocity is unchanged: the predictions of others that involve k stay valid.
        self.predict_all(k);
        self.counts.list_renewals += 1;
    }

    /// Renumbers the storage slots along a Z-order curve through the cells (within each
    /// species' range) and predicts every event again.
    pub(super) fn reorder(&mut self) {
        let Some(interval) = self.reorder_interval else {
            return;
        };
        let n = self.state.len();
        let every = ((interval * n as f64 / 2.0).round() as u64).max(1);
        self.next_reorder = self.counts.collisions.saturating_add(every);
        // order[new slot] = old slot.
        let mut order: Vec<u32> = (0..n as u32).collect();
        let keys: Vec<u64> = (0..n).map(|p| self.grid.z_order(p)).collect();
        for w in self.offsets.windows(2) {
            order[w[0]..w[1]].sort_unstable_by_key(|&p| (keys[p as usize], p));
        }
        let mut new_of = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_of[old as usize] = new as u32;
        }
        fn permuted<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
            order.iter().map(|&o| v[o as usize]).collect()
        }
        self.state = permuted(&self.state, &order);
        self.stamps = permuted(&self.stamps, &order);
        if !self.spins.is_empty() {
            self.spins = permuted(&self.spins, &order);
        }
        if !self.last_collision.is_empty() {
            self.last_collision = permuted(&self.last_collision, &order);
        }
        self.id_of = permuted(&self.id_of, &order);
        let cells = permuted(&self.grid.cell_of, &order);
        self.grid.refile(&cells);
        if let Some(lists) = self.lists.as_mut() {
            lists.permute(&order, &new_of);
        }
        self.snapshot.take();
        self.rebuild_queue();
    }

    /// The particle number seen outside of storage slot `k`.
    #[inline]
    pub(super) fn id(&self, k: usize) -> usize {
        self.id_of[k] as usize
    }

    /// An event kind with storage slots replaced by particle numbers.
    pub(super) fn exported(&self, kind: EventKind) -> EventKind {
        match kind {
            EventKind::Collision { k, l } => EventKind::Collision {
                k: self.id(k),
                l: self.id(l),
            },
            EventKind::CellCrossing { k } => EventKind::CellCrossing { k: self.id(k) },
            EventKind::BoundaryCrossing { k } => EventKind::BoundaryCrossing { k: self.id(k) },
            other => other,
        }
    }
}
