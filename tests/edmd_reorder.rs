//! Renumbering the particle storage by position changes neither the dynamics nor the
//! particle numbers seen outside: the same collision sequence, no overlaps, conservation.

use granular_rheology::edmd::{Edmd, EdmdConfig};
use granular_rheology::prelude::*;
use granular_rheology::{EventKind, ShearState, SmoothInelastic};

fn mixture<const D: usize>(phi: f64, alpha: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.5)
        .mole_fraction(0.4)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

/// The first `count` collisions (as ordered pairs of particle numbers) with the storage
/// renumbered every `interval` collisions per particle, and the state at the end.
fn run<const D: usize, S: ShearState<D>>(
    md: &mut Edmd<D, SmoothInelastic, S>,
    interval: Option<f64>,
    count: usize,
) -> Vec<(usize, usize)>
where
    Dim<D>: Dimension,
{
    md.set_reorder_interval(interval).unwrap();
    assert_eq!(md.reorder_interval(), interval);
    let mut seq = Vec::new();
    while seq.len() < count {
        if let EventKind::Collision { k, l } = md.next_event().unwrap().kind {
            seq.push((k, l));
        }
    }
    md.check_state().unwrap();
    assert_eq!(md.max_overlap_brute(1e-9), None);
    seq
}

fn agree(a: &[(usize, usize)], b: &[(usize, usize)]) -> usize {
    a.iter()
        .zip(b)
        .take_while(|(x, y)| (x.0.min(x.1), x.0.max(x.1)) == (y.0.min(y.1), y.0.max(y.1)))
        .count()
}

#[test]
fn renumbering_keeps_the_collision_sequence_and_the_numbers() {
    // Lists (3D, φ = 0.35), cells (3D, φ = 0.2) and sliding cells under shear (2D).
    for phi in [0.35, 0.2] {
        let config = EdmdConfig {
            particles: 1500,
            seed: 9,
            ..EdmdConfig::default()
        };
        let new = || {
            Edmd::<3, _, _>::new(&mixture::<3>(phi, 1.0), HomogeneousCooling, config.clone())
                .unwrap()
        };
        let (mut a, mut b) = (new(), new());
        assert_eq!(a.reorder_interval(), None);
        let plain = run(&mut a, None, 4000);
        // About five renumberings.
        let renumbered = run(&mut b, Some(1.0), 4000);
        let same = agree(&plain, &renumbered);
        assert!(same >= 2000, "3D φ = {phi}: {same} collisions agree");
        // The same particles end where they were, by number.
        let (sa, sb) = (a.snapshot(), b.snapshot());
        let (pa, pb) = (sa.positions.unwrap(), sb.positions.unwrap());
        let close = pa
            .iter()
            .zip(pb)
            .filter(|(x, y)| (**x - **y).length() < 1e-6)
            .count();
        assert!(
            close * 10 >= 9 * pa.len(),
            "{close} of {} in place",
            pa.len()
        );
        assert!((a.kinetic_energy() - b.kinetic_energy()).abs() < 1e-9 * a.kinetic_energy());
    }
    let config = EdmdConfig {
        particles: 1000,
        seed: 3,
        ..EdmdConfig::default()
    };
    let new = || {
        Edmd::<2>::new(
            &mixture::<2>(0.3, 0.9),
            UniformShear::new(1.0).unwrap(),
            config.clone(),
        )
        .unwrap()
    };
    let (mut a, mut b) = (new(), new());
    let plain = run(&mut a, None, 3000);
    let renumbered = run(&mut b, Some(0.7), 3000);
    let same = agree(&plain, &renumbered);
    assert!(same >= 1500, "2D sheared: {same} collisions agree");
    assert!(b.sliding_cells());
}

#[test]
fn renumbering_keeps_species_ranges_and_rejects_bad_intervals() {
    let config = EdmdConfig {
        particles: 1200,
        ..EdmdConfig::default()
    };
    let mut md = Edmd::<3, _, _>::new(&mixture::<3>(0.3, 0.8), HomogeneousCooling, config).unwrap();
    let t0 = md.partial_temperatures();
    md.set_reorder_interval(Some(0.5)).unwrap();
    // Renumbering moves nothing: the partial temperatures are those of the same particles.
    let t1 = md.partial_temperatures();
    for (x, y) in t0.iter().zip(&t1) {
        assert!((x - y).abs() < 1e-12 * x, "{t0:?} {t1:?}");
    }
    for _ in 0..20_000 {
        md.next_event().unwrap();
    }
    md.check_state().unwrap();
    assert!(md.set_reorder_interval(Some(0.0)).is_err());
    assert!(md.set_reorder_interval(Some(f64::INFINITY)).is_err());
    assert_eq!(md.reorder_interval(), Some(0.5));
    assert_eq!(md.species_counts(), vec![480, 720]);
}
