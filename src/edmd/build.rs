//! The initial state: N_i particles of each species in a square (cubic) box at the
//! mixture's packing fraction, placed by random sequential insertion (largest first) up to
//! φ = 0.5 in 2D and 0.36 in 3D, or on a shuffled lattice above, with Maxwellian peculiar
//! velocities at the initial temperature on top of the imposed flow. A lattice start is
//! melted by elastic collisions before fresh velocities are drawn, so that no trace of the
//! lattice enters the measurements. Construction also sizes the cells and the Lees–Edwards
//! window, predicts the first events, and picks the defaults for neighbour lists (dense
//! unsheared boxes) and storage renumbering (large boxes).

use std::sync::OnceLock;

use rand::SeedableRng;
use rand_pcg::Pcg64;

use super::cells::Grid;
use super::events::Target;
use super::init;
use super::lees_edwards::LeesEdwards;
use super::measure::{ProfileAccumulator, WindowAccumulator};
use super::storage::State;
use super::{Edmd, EdmdConfig, EventCounts, EventQueue, QueueSelect};

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result, check};
use crate::mixture::Mixture;
use crate::observe::ReducedUnits;
use crate::shear::ShearState;

/// Default neighbour-list skin, in units of the largest contact distance.
const DEFAULT_SKIN: f64 = 0.6;

/// Packing fractions from which neighbour lists are the default without shear (2D, 3D):
/// below, list renewals cost more than the cell scans they save (measured at N ≈ 10⁴).
const LIST_PACKING: [f64; 2] = [0.7, 0.45];

/// Particles from which the storage is renumbered by position by default, and the
/// collisions per particle between renumberings: below, the particle data fit in the cache.
const REORDER_PARTICLES: usize = 30_000;
const REORDER_INTERVAL: f64 = 50.0;

/// The volume (area) and side of the square (cubic) box holding `counts` particles of each
/// species, of diameters `diameters`, at packing fraction `phi`.
fn box_volume_and_side<const D: usize>(counts: &[usize], diameters: &[f64], phi: f64) -> (f64, f64)
where
    Dim<D>: Dimension,
{
    let solid: f64 = counts
        .iter()
        .zip(diameters)
        .map(|(&c, d)| c as f64 * Dim::<D>::VOLUME_FACTOR * d.powi(D as i32))
        .sum();
    let volume = solid / phi;
    (volume, volume.powf(1.0 / D as f64))
}

impl<const D: usize> Edmd<D>
where
    Dim<D>: Dimension,
{
    /// The box lengths and the particles per species of a solver of `particles` particles of
    /// `mixture`, without building one: where the positions of
    /// [`crate::EdmdBuilder::initial_state`] must lie, [0, L_a) along each axis a, and how
    /// many of each species they hold, one species after another. The same as
    /// [`Edmd::box_lengths`] and [`Edmd::species_counts`] of a built solver.
    ///
    /// Errors: [`Error::OutOfRange`] for fewer than 2 particles or a species left without
    /// one, and the errors of [`Mixture::pair_table`].
    pub fn box_for<M: Mixture<D> + ?Sized>(
        mixture: &M,
        particles: usize,
    ) -> Result<(VecD<D>, Vec<usize>)> {
        EdmdConfig {
            particles,
            ..EdmdConfig::default()
        }
        .validate()?;
        let pairs = mixture.pair_table()?;
        let counts = init::composition(pairs.mole_fractions(), particles);
        if counts.contains(&0) {
            return Err(Error::OutOfRange {
                name: "particles",
                value: particles as f64,
                expected: "enough particles that every species has at least 1 (N >= 1/x_min)",
            });
        }
        let phi = mixture.packing_fraction();
        let (_, side) = box_volume_and_side::<D>(&counts, pairs.diameters(), phi);
        Ok((VecD::<D>::from_fn(|_| side), counts))
    }
}

impl<const D: usize, S> Edmd<D, SmoothInelastic, S, QueueSelect>
where
    Dim<D>: Dimension,
    S: ShearState<D>,
{
    /// Builds the initial state of `config.particles` particles of `mixture` at its packing
    /// fraction, in the imposed state `shear`, with the smooth inelastic rule and the queue
    /// `config.queue`.
    ///
    /// Errors: [`Error::OutOfRange`] for a bad config or an infinite mass,
    /// [`Error::InfeasiblePacking`] when the box is too small for the cell lists or no
    /// non-overlapping configuration is found, [`Error::NotModelled`] for a mixture in the
    /// Boltzmann limit.
    pub fn new<M: Mixture<D> + ?Sized>(mixture: &M, shear: S, config: EdmdConfig) -> Result<Self> {
        Self::with_rule(mixture, shear, SmoothInelastic, config)
    }
}

impl<const D: usize, K, S> Edmd<D, K, S, QueueSelect>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
{
    /// As [`Edmd::new`] with another collision rule; the arguments in the order of
    /// [`crate::Esmc::with_rule`] and of the builders.
    pub fn with_rule<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EdmdConfig,
    ) -> Result<Self> {
        let queue = QueueSelect::new(config.queue);
        Self::with_queue(mixture, shear, rule, config, queue)
    }
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    /// As [`Edmd::with_rule`] with a queue of any [`EventQueue`] type (`config.queue` is then
    /// ignored).
    pub fn with_queue<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EdmdConfig,
        queue: Q,
    ) -> Result<Self> {
        Self::construct(mixture, shear, rule, config, queue, None)
    }

    /// [`Edmd::with_queue`], starting from the positions and peculiar velocities `initial`
    /// (in species order, checked) where given, else from a random or lattice start.
    pub(super) fn construct<M: Mixture<D> + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EdmdConfig,
        queue: Q,
        initial: Option<(Vec<VecD<D>>, Vec<VecD<D>>)>,
    ) -> Result<Self> {
        config.validate()?;
        if mixture.is_dilute() {
            return Err(Error::NotModelled {
                solver: "event-driven MD",
                what: "the Boltzmann limit (chi_ij = 1, no collisional transfer)",
                fix: "use ESMC or the theory module for it, or MD at a low packing fraction",
            });
        }
        let pairs = mixture.pair_table()?;
        let s = pairs.species();
        for &m in pairs.masses() {
            check(
                "mass",
                m,
                m > 0.0,
                "a finite mass (event-driven MD has no walls)",
            )?;
        }
        let n = config.particles;
        let phi = mixture.packing_fraction();
        // An absent species has no temperature: its T_i/T would be reported as 0.
        crate::mixture::require_every_species(pairs.mole_fractions())?;
        let counts = init::composition(pairs.mole_fractions(), n);
        if counts.contains(&0) {
            return Err(Error::OutOfRange {
                name: "particles",
                value: n as f64,
                expected: "enough particles that every species has at least 1 (N >= 1/x_min)",
            });
        }
        let mut offsets = vec![0usize; s + 1];
        for i in 0..s {
            offsets[i + 1] = offsets[i] + counts[i];
        }
        let species: Vec<u32> = (0..s)
            .flat_map(|i| core::iter::repeat_n(i as u32, counts[i]))
            .collect();
        let diam = pairs.diameters().to_vec();
        let (volume, side) = box_volume_and_side::<D>(&counts, &diam, phi);
        let length = VecD::<D>::from_fn(|_| side);
        let mut sigma2 = vec![0.0; s * s];
        let mut sigma_max: f64 = 0.0;
        for i in 0..s {
            for j in 0..s {
                let sig = pairs.pair(i, j).sigma;
                sigma2[i * s + j] = sig * sig;
                if counts[i] > 0 && counts[j] > 0 {
                    sigma_max = sigma_max.max(sig);
                }
            }
        }
        let infeasible = |reason| Error::InfeasiblePacking {
            particles: n,
            packing_fraction: phi,
            reason,
        };
        let mut min_cells = [3usize; D];
        if S::SHEARED {
            min_cells[0] = 4;
        }
        let width = sigma_max * config.cell_size_factor * (1.0 + 1e-9);
        let mut grid = Grid::<D>::new(length, width, n, min_cells).ok_or_else(|| {
            infeasible("the box holds fewer than 3 (4 along x under shear) cells per axis: use more particles or a smaller cell size factor")
        })?;
        grid.sliding = S::SHEARED && config.sliding_cells && grid.n[0] >= 7;
        let rate = shear.shear_rate();
        let le_velocity = rate * length[1];
        let interval = if S::SHEARED && rate != 0.0 {
            if grid.sliding {
                grid.width[0] / (rate * grid.width[1]).abs()
            } else {
                grid.width[0] / le_velocity.abs()
            }
        } else {
            f64::INFINITY
        };
        // δ starts at 0; for a < 0 it decreases from L_x, in window n_x − 1.
        let (base, q) = if S::SHEARED && rate < 0.0 {
            if grid.sliding {
                (0.0, grid.n[0] as i64 - 1)
            } else {
                (length[0], grid.n[0] as i64 - 1)
            }
        } else {
            (0.0, 0)
        };
        let ny = grid.n[1];
        let row_velocity: Vec<f64> = if grid.sliding {
            (0..ny)
                .map(|j| (2 * j as i64 - ny as i64 + 1) as f64 * 0.5 * rate * grid.width[1])
                .collect()
        } else {
            Vec::new()
        };
        let row_base = vec![0.0; row_velocity.len()];
        let le = LeesEdwards {
            velocity: le_velocity,
            base,
            t_ref: 0.0,
            q,
            interval,
            col: 0,
            shifts: 0,
            next: interval,
        };

        // Positions.
        let mut rng = Pcg64::seed_from_u64(config.seed);
        let particle_diam: Vec<f64> = species.iter().map(|&i| diam[i as usize]).collect();
        let rsa_limit = if D == 2 { 0.5 } else { 0.36 };
        let masses = pairs.masses().to_vec();
        let particle_mass: Vec<f64> = species.iter().map(|&i| masses[i as usize]).collect();
        // A user's state brings its own temperature.
        let mut temperature = config.temperature;
        if let Some((positions, velocities)) = &initial {
            let state = (positions.as_slice(), velocities.as_slice());
            temperature = init::check_user_state::<D>(state, &counts, &offsets, &masses, length)?;
        }
        let user_state = initial.is_some();
        let mut positions = None;
        let mut lattice_start = false;
        if !user_state && phi <= rsa_limit {
            // Insert the largest particles first.
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| particle_diam[b].total_cmp(&particle_diam[a]));
            let sorted: Vec<f64> = order.iter().map(|&k| particle_diam[k]).collect();
            if let Some(p) =
                init::random_insertion::<D, _>(length, &sorted, sigma_max, 5000, &mut rng)
            {
                let mut placed = vec![VecD::<D>::ZERO; n];
                for (slot, &k) in order.iter().enumerate() {
                    placed[k] = p[slot];
                }
                positions = Some(placed);
            }
        }
        let (positions, peculiar) = match (initial, positions) {
            (Some(state), _) => state,
            (None, Some(p)) => {
                let v = init::maxwellian::<D, _>(&particle_mass, config.temperature, &mut rng);
                (p, v)
            }
            (None, None) => {
                lattice_start = true;
                let (mut sites, gap) = init::lattice::<D>(length, n);
                if gap < sigma_max * (1.0 + 1e-9) {
                    return Err(infeasible(
                        "no lattice with the required spacing fits in the box: lower the packing fraction or use more particles",
                    ));
                }
                init::shuffle(&mut sites, &mut rng);
                sites.truncate(n);
                let v = init::maxwellian::<D, _>(&particle_mass, config.temperature, &mut rng);
                (sites, v)
            }
        };
        let centre = 0.5 * length[1];
        let state: Vec<State<D>> = positions
            .iter()
            .zip(&peculiar)
            .zip(&species)
            .map(|((&r, &v), &species)| State {
                r,
                v: v + shear.flow_velocity(r - VecD::<D>::UNIT_Y * centre),
                t: 0.0,
                species,
            })
            .collect();

        let lambda = mixture.mean_free_path().min(mixture.diameter(0));
        let time_scale = lambda / (temperature / masses[0]).sqrt();
        rule.check_mixture(&pairs)?;
        let spins = if K::SPIN {
            let mut stream = Pcg64::seed_from_u64(crate::collision::spin_seed(config.seed));
            let species = species.iter().map(|&i| i as usize);
            crate::collision::equipartition_spins::<D, _, _>(
                &rule,
                species,
                temperature,
                &mut stream,
            )
        } else {
            Vec::new()
        };
        let mut md = Self {
            rule,
            shear,
            queue,
            units: ReducedUnits::of(mixture),
            pairs,
            length,
            inv_length: VecD::<D>::from_fn(|k| 1.0 / length[k]),
            volume,
            grid,
            cell_width: width,
            lists: None,
            row_base,
            row_velocity,
            state,
            stamps: vec![0; n],
            last_collision: if config.collapse_guard.is_some() {
                vec![f64::NEG_INFINITY; n]
            } else {
                Vec::new()
            },
            spins,
            offsets,
            masses,
            sigma2,
            le,
            time: 0.0,
            counts: EventCounts::default(),
            pair_counts: vec![0; s * s],
            watch_events: 0,
            watch_time: 0.0,
            time_scale,
            force_elastic: false,
            elastic: false,
            measuring: false,
            window: WindowAccumulator::new(s),
            profiles: ProfileAccumulator::new(config.profile_bins),
            snapshot: OnceLock::new(),
            compact_limit: 8 * n + 1024,
            id_of: (0..n as u32).collect(),
            reorder_interval: None,
            next_reorder: u64::MAX,
            config,
        };
        for k in 0..n {
            let mut c = md.grid.locate(md.state[k].r);
            if md.grid.sliding {
                c[0] = md.column_in_row(md.state[k].r[0], c[1], md.time);
            }
            let idx = md.grid.index(c);
            md.grid.insert(k, idx);
        }
        md.elastic = crate::collision::is_elastic_for(&md.rule, &md.pairs);
        if user_state {
            md.check_consistency().map_err(init::refused_overlap)?;
        }
        md.rebuild_queue();
        if lattice_start && md.config.melt_collisions > 0.0 {
            md.force_elastic = true;
            let target = md.counts.collisions + (md.config.melt_collisions * n as f64 / 2.0) as u64;
            md.advance_until(Target::Collisions(target), None, &mut ())?;
            md.force_elastic = false;
            md.sync_all();
            // Fresh Maxwellian velocities on the melted structure.
            let peculiar =
                init::maxwellian::<D, _>(&particle_mass, md.config.temperature, &mut rng);
            for k in 0..n {
                let r = md.state[k].r;
                md.state[k].v = peculiar[k] + md.flow(r);
                md.stamps[k] += 1;
            }
            md.counts = EventCounts::default();
            md.pair_counts.iter_mut().for_each(|c| *c = 0);
            md.last_collision
                .iter_mut()
                .for_each(|t| *t = f64::NEG_INFINITY);
            md.rebuild_queue();
        }
        if !S::SHEARED && phi >= LIST_PACKING[(D == 3) as usize] {
            // Falls back to cells when the box is too small for lists.
            let _ = md.set_neighbour_skin(Some(DEFAULT_SKIN));
        }
        if n >= REORDER_PARTICLES {
            md.set_reorder_interval(Some(REORDER_INTERVAL))?;
        }
        Ok(md)
    }
}
