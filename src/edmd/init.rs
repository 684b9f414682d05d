//! Initial states: composition, non-overlapping placement and Maxwellian velocities.
//!
//! N_i follow the mole fractions by largest remainders. Positions come from random
//! sequential insertion at low packing, and otherwise from a lattice (simple cubic/square or
//! face-centred/staggered, whichever leaves the largest gap) with vacancies chosen at random;
//! the solver then melts the lattice with elastic collisions (notes B.8). Peculiar velocities
//! are Maxwellian at the requested temperature with the total peculiar momentum removed and
//! the temperature restored exactly; lab velocities add the imposed profile u = a (y − L_y/2) x̂
//! of Eq. (1).

use rand::{Rng, RngExt};

use super::cells::{Grid, NIL, Slide, Visit};
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result};
use crate::user_state::{check_count, check_finite, check_momentum};

/// N_i from the mole fractions by largest remainders, summing to `total`.
pub(crate) fn composition(mole_fractions: &[f64], total: usize) -> Vec<usize> {
    let exact: Vec<f64> = mole_fractions.iter().map(|x| x * total as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let mut rest = total.saturating_sub(counts.iter().sum());
    let mut order: Vec<usize> = (0..counts.len()).collect();
    order.sort_by(|&a, &b| {
        let fa = exact[a] - exact[a].floor();
        let fb = exact[b] - exact[b].floor();
        fb.total_cmp(&fa).then(a.cmp(&b))
    });
    for &i in order.iter().cycle() {
        if rest == 0 {
            break;
        }
        counts[i] += 1;
        rest -= 1;
    }
    counts
}

/// Random sequential insertion. `diameters[k]` is particle k's diameter; returns `None` when
/// `max_attempts` tries per particle do not suffice.
pub(crate) fn random_insertion<const D: usize, R: Rng + ?Sized>(
    length: VecD<D>,
    diameters: &[f64],
    max_diameter: f64,
    max_attempts: usize,
    rng: &mut R,
) -> Option<Vec<VecD<D>>>
where
    Dim<D>: Dimension,
{
    let n = diameters.len();
    let mut grid = Grid::<D>::new(length, max_diameter, n, [3; D])?;
    let slide = Slide::UNSHEARED;
    let mut positions: Vec<VecD<D>> = Vec::with_capacity(n);
    for k in 0..n {
        let mut placed = false;
        for _ in 0..max_attempts {
            let r = VecD::<D>::from_fn(|a| rng.random::<f64>() * length[a]);
            let cell = grid.locate(r);
            let mut free = true;
            grid.neighbours(cell, &slide, Visit::All, |c, shift, _| {
                let mut j = grid.head[c];
                while free && j != NIL {
                    let s = 0.5 * (diameters[k] + diameters[j as usize]);
                    if (r - positions[j as usize] - shift).length_squared() < s * s {
                        free = false;
                    }
                    j = grid.next[j as usize];
                }
            });
            if free {
                let idx = grid.index(cell);
                positions.push(r);
                grid.insert(k, idx);
                placed = true;
                break;
            }
        }
        if !placed {
            return None;
        }
    }
    Some(positions)
}

/// Lattice sites in a box: the candidate with the largest nearest-neighbour distance among a
/// simple lattice and a centred/staggered one with at least `n` sites. Returns the sites and
/// that distance.
pub(crate) fn lattice<const D: usize>(length: VecD<D>, n: usize) -> (Vec<VecD<D>>, f64)
where
    Dim<D>: Dimension,
{
    let l = length[0];
    let mut best: (Vec<VecD<D>>, f64) = (Vec::new(), 0.0);
    // Simple lattice: m^d sites.
    let m = (n as f64).powf(1.0 / D as f64).ceil().max(1.0) as usize;
    let m = if m.pow(D as u32) < n { m + 1 } else { m };
    let gap = l / m as f64;
    if gap > best.1 {
        let mut sites = Vec::with_capacity(m.pow(D as u32));
        let mut idx = [0usize; D];
        loop {
            sites.push(VecD::<D>::from_fn(|a| {
                (idx[a] as f64 + 0.5) * length[a] / m as f64
            }));
            if !increment(&mut idx, m) {
                break;
            }
        }
        best = (sites, gap);
    }
    if D == 3 {
        // Face-centred cubic: 4 m^3 sites.
        let mut m = ((n as f64) / 4.0).cbrt().ceil().max(1.0) as usize;
        if 4 * m * m * m < n {
            m += 1;
        }
        let gap = l / (m as f64 * core::f64::consts::SQRT_2);
        if gap > best.1 {
            let basis = [
                [0.0, 0.0, 0.0],
                [0.5, 0.5, 0.0],
                [0.5, 0.0, 0.5],
                [0.0, 0.5, 0.5],
            ];
            let mut sites = Vec::with_capacity(4 * m * m * m);
            let mut idx = [0usize; D];
            loop {
                for b in &basis {
                    sites.push(VecD::<D>::from_fn(|a| {
                        (idx[a] as f64 + b[a] + 0.25) * length[a] / m as f64
                    }));
                }
                if !increment(&mut idx, m) {
                    break;
                }
            }
            best = (sites, gap);
        }
    } else {
        // Staggered rows (triangular-like): mx columns, my rows (even), odd rows shifted.
        let gap_of = |mx: usize| {
            let my = n.div_ceil(mx).next_multiple_of(2);
            let (dx, dy) = (length[0] / mx as f64, length[1] / my as f64);
            (
                my,
                dx,
                dy,
                dx.min((0.25 * dx * dx + dy * dy).sqrt()).min(2.0 * dy),
            )
        };
        let mut best_mx = 0;
        let mut best_gap = 0.0;
        let mut mx = 1;
        while mx <= n && mx * mx <= 4 * n {
            let gap = gap_of(mx).3;
            if gap > best_gap {
                best_gap = gap;
                best_mx = mx;
            }
            mx += 1;
        }
        if best_gap > best.1 {
            let (my, dx, dy, gap) = gap_of(best_mx);
            let mut sites = Vec::with_capacity(best_mx * my);
            for row in 0..my {
                for col in 0..best_mx {
                    let shift = if row % 2 == 1 { 0.5 } else { 0.0 };
                    let mut r = VecD::<D>::ZERO;
                    r[0] = (col as f64 + 0.25 + shift) * dx;
                    r[1] = (row as f64 + 0.5) * dy;
                    sites.push(r);
                }
            }
            best = (sites, gap);
        }
    }
    best
}

fn increment<const D: usize>(idx: &mut [usize; D], m: usize) -> bool {
    for a in 0..D {
        idx[a] += 1;
        if idx[a] < m {
            return true;
        }
        idx[a] = 0;
    }
    false
}

/// Fisher–Yates shuffle.
pub(crate) fn shuffle<T, R: Rng + ?Sized>(items: &mut [T], rng: &mut R) {
    for k in (1..items.len()).rev() {
        let j = (rng.random::<f64>() * (k + 1) as f64) as usize;
        items.swap(k, j.min(k));
    }
}

/// Checks a user's initial state ([`crate::EdmdBuilder::initial_state`]): one position and
/// one peculiar velocity per particle of the species `counts` (stored at `offsets`, of masses
/// `masses`), finite, the positions inside the box [0, L_a) of lengths `length`, no total
/// momentum and a positive temperature, which it returns. Overlaps are checked once the
/// particles are in their cells ([`refused_overlap`]).
pub(crate) fn check_user_state<const D: usize>(
    (positions, velocities): (&[VecD<D>], &[VecD<D>]),
    counts: &[usize],
    offsets: &[usize],
    masses: &[f64],
    length: VecD<D>,
) -> Result<f64>
where
    Dim<D>: Dimension,
{
    check_count("positions", positions.len(), counts)?;
    check_count("velocities", velocities.len(), counts)?;
    check_finite::<D>("positions", positions)?;
    check_finite::<D>("velocities", velocities)?;
    if let Some(k) = positions
        .iter()
        .position(|r| (0..D).any(|a| !(0.0..length[a]).contains(&r[a])))
    {
        return Err(Error::InitialState {
            name: "positions",
            problem: format!(
                "particle {k} at {:?} lies outside the box [0, L) with L = {length:?}",
                positions[k]
            ),
            fix: "fold positions into the box (x mod L along each axis; the box lengths are                   those of Edmd::box_for or of a built solver's box_lengths())",
        });
    }
    check_momentum::<D>(velocities, offsets, masses)?;
    let mut energy = 0.0;
    for (i, &m) in masses.iter().enumerate() {
        for v in &velocities[offsets[i]..offsets[i + 1]] {
            energy += m * v.length_squared();
        }
    }
    let temperature = energy / (D as f64 * velocities.len() as f64);
    if !(temperature > 0.0 && temperature.is_finite()) {
        return Err(Error::InitialState {
            name: "velocities",
            problem: format!("their temperature is {temperature:e}"),
            fix: "give peculiar velocities of a finite, positive temperature (not all at rest)",
        });
    }
    Ok(temperature)
}

/// The refusal of a user's state that the overlap check of `check_consistency` found
/// overlapping; other errors pass through.
pub(crate) fn refused_overlap(error: Error) -> Error {
    match error {
        Error::Overlap { k, l, depth, .. } => Error::InitialState {
            name: "positions",
            problem: format!(
                "particles {k} and {l} overlap by {depth:e}, more than 1e-9 of their contact \
                 distance"
            ),
            fix: "move them apart: no two particles closer than their contact distance \
                  (sigma_i + sigma_j)/2, the periodic images included",
        },
        other => other,
    }
}

/// Maxwellian peculiar velocities at temperature `temperature`, zero total momentum, the
/// temperature restored exactly.
pub(crate) fn maxwellian<const D: usize, R: Rng + ?Sized>(
    masses: &[f64],
    temperature: f64,
    rng: &mut R,
) -> Vec<VecD<D>>
where
    Dim<D>: Dimension,
{
    let mut v: Vec<VecD<D>> = masses
        .iter()
        .map(|&m| Dim::<D>::random_gaussian(rng) * (temperature / m).sqrt())
        .collect();
    let total_mass: f64 = masses.iter().sum();
    let mut momentum = VecD::<D>::ZERO;
    for (vk, &m) in v.iter().zip(masses) {
        momentum += *vk * m;
    }
    let drift = momentum / total_mass;
    let mut energy = 0.0;
    for (vk, &m) in v.iter_mut().zip(masses) {
        *vk -= drift;
        energy += m * vk.length_squared();
    }
    let measured = energy / (D as f64 * masses.len() as f64);
    if measured > 0.0 {
        let scale = (temperature / measured).sqrt();
        for vk in &mut v {
            *vk *= scale;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};
    use rand::SeedableRng;

    #[test]
    fn composition_sums_and_rounds() {
        assert_eq!(composition(&[0.5, 0.5], 101).iter().sum::<usize>(), 101);
        assert_eq!(composition(&[0.25, 0.75], 100), vec![25, 75]);
        assert_eq!(composition(&[1.0 / 3.0; 3], 10).iter().sum::<usize>(), 10);
        assert_eq!(composition(&[0.0, 1.0], 7), vec![0, 7]);
    }

    #[test]
    fn lattices_are_large_enough() {
        let (sites, gap) = lattice::<3>(DVec3::splat(10.0), 1000);
        assert!(sites.len() >= 1000);
        assert!(gap >= 1.0 - 1e-12);
        let (sites, gap) = lattice::<2>(DVec2::splat(12.0), 150);
        assert!(sites.len() >= 150 && gap > 0.9);
    }

    #[test]
    fn maxwellian_has_zero_momentum_and_exact_temperature() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let masses = vec![1.0, 0.25, 1.0, 0.25, 2.0];
        let v = maxwellian::<3, _>(&masses, 2.0, &mut rng);
        let p: DVec3 = v.iter().zip(&masses).map(|(v, m)| *v * *m).sum();
        assert!(p.length() < 1e-12);
        let e: f64 = v
            .iter()
            .zip(&masses)
            .map(|(v, m)| m * v.length_squared())
            .sum();
        assert!((e / 15.0 - 2.0).abs() < 1e-12);
    }
}
