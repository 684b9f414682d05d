//! Neighbour lists for pair prediction: the same collision sequence as the cells, no
//! overlaps, conservation, and the switch.

use granular_rheology::edmd::{Edmd, EdmdConfig, QueueKind};
use granular_rheology::prelude::*;
use granular_rheology::{EventKind, Vector};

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

fn sequence<const D: usize>(
    skin: Option<f64>,
    phi: f64,
    alpha: f64,
    particles: usize,
    queue: QueueKind,
) -> Vec<(usize, usize)>
where
    Dim<D>: Dimension,
{
    let config = EdmdConfig {
        particles,
        queue,
        seed: 5,
        ..EdmdConfig::default()
    };
    let mut md =
        Edmd::<D, _, _>::new(&mixture::<D>(phi, alpha), HomogeneousCooling, config).unwrap();
    // Lists are the default without shear in dense systems.
    let dense = phi >= [0.7, 0.45][(D == 3) as usize];
    assert_eq!(md.neighbour_skin(), dense.then_some(0.6));
    md.set_neighbour_skin(skin).unwrap();
    assert_eq!(md.neighbour_skin(), skin);
    let mut seq = Vec::new();
    while seq.len() < 3000 {
        if let EventKind::Collision { k, l } = md.next_event().unwrap().kind {
            seq.push((k.min(l), k.max(l)));
        }
    }
    md.check_state().unwrap();
    assert_eq!(md.max_overlap_brute(1e-9), None);
    if skin.is_some() {
        let counts = md.event_counts();
        assert!(
            counts.list_renewals > 0 && counts.cell_crossings == 0,
            "{counts:?}"
        );
    }
    seq
}

#[test]
fn lists_and_cells_give_the_same_collision_sequence() {
    for (phi, alpha) in [(0.2, 1.0), (0.35, 0.9)] {
        for queue in [QueueKind::SingleEvent, QueueKind::BinaryHeap] {
            let cells = sequence::<2>(None, phi, alpha, 500, queue);
            for skin in [0.1, 0.3] {
                let lists = sequence::<2>(Some(skin), phi, alpha, 500, queue);
                let same = cells.iter().zip(&lists).take_while(|(x, y)| x == y).count();
                assert!(
                    same >= 1000,
                    "2D φ = {phi}, skin {skin}: {same} collisions agree"
                );
            }
            let cells = sequence::<3>(None, phi, alpha, 1500, queue);
            let lists = sequence::<3>(Some(0.2), phi, alpha, 1500, queue);
            let same = cells.iter().zip(&lists).take_while(|(x, y)| x == y).count();
            assert!(same >= 1000, "3D φ = {phi}: {same} collisions agree");
        }
    }
}

fn conserves<const D: usize>(phi: f64, skin: f64, particles: usize)
where
    Dim<D>: Dimension,
{
    let config = EdmdConfig {
        particles,
        seed: 3,
        ..EdmdConfig::default()
    };
    let mut md = Edmd::<D, _, _>::new(&mixture::<D>(phi, 1.0), HomogeneousCooling, config).unwrap();
    md.set_neighbour_skin(Some(skin)).unwrap();
    let p0 = md.momentum();
    let e0 = md.kinetic_energy();
    for _ in 0..10 {
        for _ in 0..5_000 {
            md.next_event().unwrap();
        }
        // Also checks that every particle stays within δ of its list centre.
        md.check_state().unwrap();
    }
    let p1 = md.momentum();
    let e1 = md.kinetic_energy();
    let scale = (2.0 * e0 * 4.0 * particles as f64).sqrt();
    assert!(
        (p1 - p0).length() < 1e-11 * scale,
        "momentum {p0:?} -> {p1:?}"
    );
    assert!((e1 - e0).abs() < 1e-11 * e0, "energy {e0} -> {e1}");
    assert_eq!(md.max_overlap_brute(1e-9), None);
}

#[test]
fn lists_conserve_and_keep_particles_apart() {
    conserves::<2>(0.5, 0.5, 400);
    conserves::<2>(0.55, 0.9, 400);
    conserves::<2>(0.1, 0.05, 400);
    conserves::<3>(0.35, 0.2, 1000);
}

#[test]
fn the_switch() {
    let config = EdmdConfig {
        particles: 300,
        ..EdmdConfig::default()
    };
    let mix = mixture::<2>(0.3, 0.9);
    let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config.clone()).unwrap();
    assert_eq!(md.neighbour_skin(), None);
    assert!(md.set_neighbour_skin(Some(0.2)).is_err());
    let mut md = Edmd::<2, _, _>::new(&mix, HomogeneousCooling, config).unwrap();
    assert!(md.set_neighbour_skin(Some(0.0)).is_err());
    assert!(md.set_neighbour_skin(Some(1.0)).is_err());
    for skin in [None, Some(0.4), None, Some(0.1)] {
        md.set_neighbour_skin(skin).unwrap();
        for _ in 0..3_000 {
            md.next_event().unwrap();
        }
        md.check_state().unwrap();
    }
    assert_eq!(md.max_overlap_brute(1e-9), None);
}

#[test]
fn dense_unsheared_boxes_default_to_lists() {
    fn skin<const D: usize>(phi: f64, particles: usize) -> Option<f64>
    where
        Dim<D>: Dimension,
    {
        let mix = DiscreteMixture::<D>::builder()
            .species(1.0, 1.0, 1.0)
            .restitution(1.0)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let config = EdmdConfig {
            particles,
            ..EdmdConfig::default()
        };
        Edmd::<D, _, _>::new(&mix, HomogeneousCooling, config)
            .unwrap()
            .neighbour_skin()
    }
    assert_eq!(skin::<2>(0.72, 900), Some(0.6));
    assert_eq!(skin::<2>(0.65, 900), None);
    assert_eq!(skin::<3>(0.5, 1000), Some(0.6));
    assert_eq!(skin::<3>(0.4, 1000), None);
}

/// Lists longer than a renewal's gathering array (256 partners): a trace of disks 20 times
/// larger makes every list reach 1.3 large diameters. The sequence still matches the
/// cells', and at least one list is counted from the positions to exceed the array.
#[test]
fn lists_longer_than_the_gathering_array() {
    let mix = DiscreteMixture::<2>::binary()
        .size_ratio(20.0)
        .mole_fraction(0.003)
        .restitution(1.0)
        .packing_fraction(0.3)
        .build()
        .unwrap();
    let run = |skin: Option<f64>| {
        let config = EdmdConfig {
            particles: 1500,
            seed: 3,
            ..EdmdConfig::default()
        };
        let mut md = Edmd::<2, _, _>::new(&mix, HomogeneousCooling, config).unwrap();
        md.set_neighbour_skin(skin).unwrap();
        let mut seq = Vec::new();
        while seq.len() < 1500 {
            if let EventKind::Collision { k, l } = md.next_event().unwrap().kind {
                seq.push((k.min(l), k.max(l)));
            }
        }
        assert_eq!(md.max_overlap_brute(1e-9), None);
        (md, seq)
    };
    let (lists, with_lists) = run(Some(0.3));
    let (_, with_cells) = run(None);
    let same = with_cells
        .iter()
        .zip(&with_lists)
        .take_while(|(x, y)| x == y)
        .count();
    assert!(same >= 1000, "{same} collisions agree");
    // A list holds every centre within σ_max (1 + skin) of its own, and each centre lies
    // within σ_max skin / 2 of its particle: every particle within σ_max is listed.
    let sigma_max = mix.diameter(0).max(mix.diameter(1));
    let snapshot = lists.snapshot();
    let positions = snapshot.positions.unwrap();
    let length = (positions.len() as f64 / mix.number_density()).sqrt();
    let most = positions
        .iter()
        .map(|p| {
            positions
                .iter()
                .filter(|q| {
                    let mut d = *p - **q;
                    for a in 0..2 {
                        d[a] -= length * (d[a] / length).round();
                    }
                    d.length() < sigma_max
                })
                .count()
                - 1
        })
        .max()
        .unwrap();
    assert!(
        most > 256,
        "the longest list holds at least {most} partners"
    );
}
