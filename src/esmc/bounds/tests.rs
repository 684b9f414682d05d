//! Checks of the epoch's speed bounds: they cover every flight, also after a collision, and
//! the frozen part, its alias table and the excess part draw in proportion to their weights.

use super::*;
use glam::DVec2;

fn lcg(state: &mut u64) -> u64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    *state ^ (*state >> 29)
}

#[test]
fn a_bound_from_the_velocity_at_a_collision_covers_the_stored_flight() {
    use super::super::flight::flight_bound2;
    use crate::shear::{ShearState, UniformShear};
    use glam::DVec3;
    // A collision bounds the new velocity v from its value at the collision, lag after
    // the epoch start; later candidates read the stored S(−lag) v streamed forward by
    // their own lag. With the margin, the first must cover the second over the rest of
    // the epoch (strain at most 1/2), also where the stream cancels v_x.
    let mut state = 17u64;
    let mut uniform = move || (lcg(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
    let mut worst = 0.0f64;
    for case in 0..200_000 {
        let a = (2.0 * uniform() - 1.0) * 10f64.powf(4.0 * uniform() - 2.0);
        let shear = UniformShear::new(a).unwrap();
        let epoch = 0.5 / a.abs();
        let lag = uniform() * epoch;
        let rest = uniform() * (epoch - lag);
        let scale = 10f64.powf(6.0 * uniform() - 3.0);
        let vy = (2.0 * uniform() - 1.0) * scale;
        let vz = (2.0 * uniform() - 1.0) * scale * uniform();
        // Half the cases put v_x where the stream back cancels it, or the one forward.
        let vx = match case % 4 {
            0 => -a * lag * vy * (1.0 + 1e-9 * (uniform() - 0.5)),
            1 => a * rest * vy * (1.0 + 1e-9 * (uniform() - 0.5)),
            _ => (2.0 * uniform() - 1.0) * scale,
        };
        let v = DVec3::new(vx, vy, vz);
        let stored = ShearState::<3>::stream(&shear, v, -lag);
        let bound =
            flight_bound2::<3, true, UniformShear>(&shear, v, (0.0, rest)).sqrt() * ROUNDING_MARGIN;
        for f in [0.0, 0.5, 1.0] {
            let later = ShearState::<3>::stream(&shear, stored, lag + f * rest);
            let speed = later.length();
            assert!(
                speed <= bound,
                "case {case}: {speed} > {bound} (a {a}, lag {lag}, rest {rest}, v {v})"
            );
            worst = worst.max(speed / bound);
        }
    }
    // The margin is used, but not nearly exhausted.
    assert!(worst < 1.0 && worst > 1.0 - 1e-12, "{worst}");
}

#[test]
fn bounds_cover_speeds_and_excess_follows_collisions() {
    let velocities: Vec<DVec2> = (0..1003)
        .map(|k| DVec2::new((k as f64 * 0.37).sin() * 3.0, (k as f64 * 0.11).cos()))
        .collect();
    let mut bounds = EpochBounds::new(&[5, 1003]);
    bounds.rebuild(1, &velocities, |v| v.length_squared() * 1.21);
    let mut total = 0.0;
    // The bounds are rounded up to the level grid, by at most one level width.
    let width = bounds.species[1].level_width();
    assert_eq!(bounds.species[1].levels(), 1003 / PARTICLES_PER_LEVEL);
    for (p, v) in velocities.iter().enumerate() {
        let c = bounds.get(5 + p).total;
        assert!(c * c >= v.length_squared() * 1.21);
        assert!(c <= v.length() * 1.1 + width * (1.0 + 1e-12));
        total += c;
    }
    assert!((total - bounds.frozen_weight(1)).abs() < 1e-12 * total);
    assert_eq!(bounds.excess_weight(1), 0.0);
    // A faster particle gets an excess; a slower one keeps its frozen bound. The rate
    // changes returned add up to the excess rate, here 2 Σ E_k.
    bounds.set_excess_coefficients(&[0.0, 2.0]);
    let mut rate = 0.0;
    let mut set = |bounds: &mut EpochBounds, k, bound2| {
        // SAFETY: species 1 and its particles 5..1008 exist.
        let (raised, change) = unsafe { bounds.set_unchecked(1, k, bound2) };
        rate += change;
        (raised, rate)
    };
    let frozen = bounds.get(8).total;
    let (raised, rate_now) = set(&mut bounds, 8, 1e4);
    assert!(raised);
    assert!((bounds.get(8).total - 100.0).abs() < 1e-9);
    assert!((bounds.excess_weight(1) - (100.0 - frozen)).abs() < 1e-9);
    assert_eq!(rate_now, bounds.excess_rate());
    assert!((rate_now - 2.0 * (100.0 - frozen)).abs() < 1e-9);
    assert!(!set(&mut bounds, 9, 0.0).0);
    assert_eq!(bounds.get(9).total, bounds.frozen(1, 9));
    // Slowing down again removes the excess.
    let (raised, rate_now) = set(&mut bounds, 8, 0.0);
    assert!(!raised);
    assert_eq!(bounds.excess_weight(1), 0.0);
    assert_eq!(rate_now, 0.0);
    assert_eq!(bounds.get(8).total, frozen);
}

/// A sampler over the levels of `species`, as one category.
fn level_sampler(bounds: &EpochBounds, species: usize) -> FrozenSampler {
    let mut sampler = FrozenSampler::default();
    for (start, count, weight) in bounds.levels(species) {
        let pick = Pick {
            category: 0,
            start,
            count,
        };
        sampler.push(pick, weight);
    }
    sampler.build();
    sampler
}

/// A particle (storage index) drawn by level and then uniformly within it.
fn draw(bounds: &EpochBounds, sampler: &FrozenSampler, state: &mut u64) -> usize {
    // SAFETY: the sampler holds picks of positive weight.
    let pick = unsafe { sampler.sample(lcg(state)) };
    let (within, _) = split(lcg(state), pick.count as usize);
    bounds.member(pick.start as usize + within)
}

#[test]
fn frozen_sampling_is_proportional_to_bounds() {
    // A particle at rest, a dominant one and a spread of others, after another species;
    // enough particles for several levels.
    let speeds: Vec<f64> = (0..200)
        .map(|k| match k {
            2 => 0.0,
            4 => 6.0,
            _ => ((k * 37) % 101) as f64 / 60.0,
        })
        .collect();
    let velocities: Vec<DVec2> = speeds.iter().map(|&x| DVec2::new(x, 0.0)).collect();
    let mut bounds = EpochBounds::new(&[2, speeds.len()]);
    bounds.rebuild(1, &velocities, |v| v.length_squared());
    assert!(bounds.species[1].levels() > 5);
    let sampler = level_sampler(&bounds, 1);
    assert!((sampler.total() - bounds.frozen_weight(1)).abs() < 1e-12 * sampler.total());
    let mut counts = vec![0usize; 2 + speeds.len()];
    let n = 2_000_000;
    let mut state = 1;
    for _ in 0..n {
        counts[draw(&bounds, &sampler, &mut state)] += 1;
    }
    // Every particle of the species is in exactly one level.
    let mut members: Vec<usize> = (0..speeds.len()).map(|p| bounds.member(2 + p)).collect();
    members.sort_unstable();
    assert_eq!(members, (2..2 + speeds.len()).collect::<Vec<_>>());
    let total = bounds.frozen_weight(1);
    // A particle at rest is rounded up to the first level.
    let width = bounds.species[1].level_width();
    assert!(bounds.get(2 + 2).total <= width * (1.0 + 1e-12));
    assert_eq!(counts[0] + counts[1], 0, "only species 1 is drawn");
    for (p, &count) in counts[2..].iter().enumerate() {
        let expected = bounds.get(2 + p).total / total;
        let got = count as f64 / n as f64;
        let sigma = (expected * (1.0 - expected) / n as f64).sqrt();
        assert!(
            (got - expected).abs() < 5.0 * sigma + 1e-12,
            "{p}: {got} vs {expected}"
        );
    }
    // A species of two has one level: both particles get the larger bound.
    bounds.rebuild(0, &[DVec2::new(3.0, 0.0), DVec2::new(1.0, 0.0)], |v| {
        v.length_squared()
    });
    assert!(bounds.get(1).total >= 3.0 && bounds.get(1).total < 3.0 * (1.0 + 1e-12));
    let sampler = level_sampler(&bounds, 0);
    let mut pair = [0usize; 2];
    for _ in 0..40_000 {
        pair[draw(&bounds, &sampler, &mut state)] += 1;
    }
    let share = pair[0] as f64 / 40_000.0;
    assert!((share - 0.5).abs() < 0.0125, "{share}");
}

#[test]
fn frozen_sampler_draws_by_weight() {
    let weights = [0.5, 0.0, 3.0, 1.25, 0.25];
    let mut sampler = FrozenSampler::default();
    for (c, &w) in weights.iter().enumerate() {
        let pick = Pick {
            category: c as u32,
            start: 10 * c as u32,
            count: 1 + c as u32,
        };
        sampler.push(pick, w);
    }
    sampler.build();
    assert_eq!(sampler.total(), 5.0);
    let mut counts = [0usize; 5];
    let n = 200_000;
    let mut state = 3;
    for _ in 0..n {
        // SAFETY: the sampler holds picks of positive weight.
        let pick = unsafe { sampler.sample(lcg(&mut state)) };
        let c = pick.category as usize;
        assert_eq!((pick.start, pick.count), (10 * c as u32, 1 + c as u32));
        counts[c] += 1;
    }
    assert_eq!(counts[1], 0, "a zero weight is never drawn");
    for (k, w) in weights.iter().enumerate() {
        let p = w / 5.0;
        let got = counts[k] as f64 / n as f64;
        let sigma = (p * (1.0 - p) / n as f64).sqrt();
        assert!((got - p).abs() < 5.0 * sigma + 1e-12, "{k}: {got} vs {p}");
    }
}

#[test]
fn excess_sampling_is_proportional_to_excess() {
    let velocities = vec![DVec2::new(1.0, 0.0); 6];
    let mut bounds = EpochBounds::new(&[6]);
    bounds.rebuild(0, &velocities, |v| v.length_squared());
    // Excesses 1, 3 and 0.5 (particle 4 gets one and loses it again).
    bounds.set(0, 1, 4.0);
    bounds.set(0, 4, 9.0);
    bounds.set(0, 3, 16.0);
    bounds.set(0, 5, 2.25);
    bounds.set(0, 4, 0.25);
    let mut counts = [0usize; 6];
    let n = 200_000;
    let mut state = 7;
    for _ in 0..n {
        counts[bounds.sample_excess(0, || lcg(&mut state)).unwrap()] += 1;
    }
    assert!((bounds.excess_weight(0) - 4.5).abs() < 1e-12);
    // Particle 4 keeps its entry, at zero excess, until the epoch ends.
    assert_eq!(bounds.species[0].excess_members.len(), 5);
    for (k, expected) in [0.0, 1.0, 0.0, 3.0, 0.0, 0.5].iter().enumerate() {
        let p = expected / 4.5;
        let got = counts[k] as f64 / n as f64;
        let sigma = (p * (1.0 - p) / n as f64).sqrt();
        assert!((got - p).abs() < 5.0 * sigma + 1e-12, "{k}: {got} vs {p}");
    }
    // Once every excess has gone, the list holds entries but proposes no particle.
    for k in [1, 3, 5] {
        bounds.set(0, k, 0.25);
    }
    assert!(bounds.excess_weight(0).abs() < 1e-12);
    assert_eq!(bounds.sample_excess(0, || lcg(&mut state)), None);
    // A new epoch empties the list.
    bounds.rebuild(0, &velocities, |v| v.length_squared());
    assert_eq!(bounds.species[0].excess_members.len(), 1);
    assert_eq!(bounds.sample_excess(0, || lcg(&mut state)), None);
}
