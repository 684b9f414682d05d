//! Dynamics invariants of the event-driven solver: conservation laws, no overlaps, queue
//! equivalence, Lees–Edwards offset, error reporting.

use granular_rheology::edmd::{Edmd, EdmdConfig, EventQueue, HeapQueue, QueueKind};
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

fn config(particles: usize, queue: QueueKind) -> EdmdConfig {
    EdmdConfig {
        particles,
        queue,
        seed: 11,
        ..EdmdConfig::default()
    }
}

fn conserves<const D: usize>(phi: f64, queue: QueueKind)
where
    Dim<D>: Dimension,
{
    let mix = mixture::<D>(phi, 1.0);
    let mut md = Edmd::<D, _, _>::new(&mix, HomogeneousCooling, config(300, queue)).unwrap();
    let p0 = md.momentum();
    let e0 = md.kinetic_energy();
    for _ in 0..30_000 {
        md.next_event().unwrap();
    }
    let p1 = md.momentum();
    let e1 = md.kinetic_energy();
    let scale = (2.0 * e0 * 4.0 * 300.0).sqrt();
    assert!(
        (p1 - p0).length() < 1e-11 * scale,
        "momentum {p0:?} -> {p1:?}"
    );
    assert!((e1 - e0).abs() < 1e-11 * e0, "energy {e0} -> {e1}");
    md.check_state().unwrap();
    assert!(md.max_overlap_brute(1e-9).is_none());
    assert!(md.event_counts().collisions > 5_000);
}

#[test]
fn elastic_momentum_and_energy_are_conserved_2d() {
    conserves::<2>(0.5, QueueKind::SingleEvent);
    conserves::<2>(0.3, QueueKind::BinaryHeap);
}

#[test]
fn elastic_momentum_and_energy_are_conserved_3d() {
    conserves::<3>(0.35, QueueKind::SingleEvent);
    conserves::<3>(0.2, QueueKind::BinaryHeap);
}

fn no_overlaps<const D: usize>(phi: f64, alpha: f64, rate: f64, queue: QueueKind)
where
    Dim<D>: Dimension,
{
    let mix = mixture::<D>(phi, alpha);
    let mut md =
        Edmd::<D>::new(&mix, UniformShear::new(rate).unwrap(), config(400, queue)).unwrap();
    let mut boundary = 0;
    for round in 0..20 {
        for _ in 0..4_000 {
            if let EventKind::BoundaryCrossing { .. } = md.next_event().unwrap().kind {
                boundary += 1;
            }
        }
        md.check_state().unwrap();
        if round % 5 == 4 {
            assert_eq!(md.max_overlap_brute(1e-9), None, "round {round}");
        }
    }
    assert!(boundary > 10);
    // Σ m v_y is untouched by the boundaries and conserved by collisions.
    assert!(md.momentum().y().abs() < 1e-10 * 400.0);
}

#[test]
fn no_overlaps_under_shear_2d() {
    no_overlaps::<2>(0.4, 0.9, 1.0, QueueKind::SingleEvent);
    no_overlaps::<2>(0.2, 1.0, -0.7, QueueKind::BinaryHeap);
}

#[test]
fn no_overlaps_under_shear_3d() {
    no_overlaps::<3>(0.3, 0.8, 1.0, QueueKind::SingleEvent);
    no_overlaps::<3>(0.1, 0.95, 2.0, QueueKind::BinaryHeap);
}

#[test]
fn no_overlaps_when_cooling() {
    let mix = mixture::<3>(0.25, 0.7);
    let mut md = Edmd::<3, _, _>::new(
        &mix,
        HomogeneousCooling,
        config(300, QueueKind::SingleEvent),
    )
    .unwrap();
    for _ in 0..30_000 {
        md.next_event().unwrap();
    }
    md.check_state().unwrap();
    assert_eq!(md.max_overlap_brute(1e-9), None);
}

fn collision_sequence<const D: usize, Q: EventQueue>(queue: Q, rate: f64) -> Vec<(usize, usize)>
where
    Dim<D>: Dimension,
{
    let mix = mixture::<D>(0.3, 0.9);
    let mut md = Edmd::<D, _, _, Q>::with_queue(
        &mix,
        UniformShear::new(rate).unwrap(),
        SmoothInelastic,
        config(200, QueueKind::SingleEvent),
        queue,
    )
    .unwrap();
    let mut seq = Vec::new();
    while seq.len() < 3000 {
        if let EventKind::Collision { k, l } = md.next_event().unwrap().kind {
            seq.push((k.min(l), k.max(l)));
        }
    }
    seq
}

#[test]
fn queues_give_the_same_collision_sequence() {
    use granular_rheology::edmd::SingleEventQueue;
    for rate in [0.0, 1.0] {
        let a = collision_sequence::<2, _>(HeapQueue::new(), rate);
        let b = collision_sequence::<2, _>(SingleEventQueue::new(), rate);
        let same = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        assert!(
            same >= 1000,
            "2D sequences agree for {same} collisions only"
        );
        let a = collision_sequence::<3, _>(HeapQueue::new(), rate);
        let b = collision_sequence::<3, _>(SingleEventQueue::new(), rate);
        let same = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        assert!(
            same >= 1000,
            "3D sequences agree for {same} collisions only"
        );
    }
}

#[test]
fn lees_edwards_offset_does_not_drift() {
    let mix = mixture::<2>(0.1, 0.8);
    let rate = 0.37;
    let mut md = Edmd::<2>::new(
        &mix,
        UniformShear::new(rate).unwrap(),
        config(200, QueueKind::SingleEvent),
    )
    .unwrap();
    let l = md.box_lengths();
    for _ in 0..200_000 {
        md.next_event().unwrap();
    }
    let t = md.time();
    let exact = (rate * l.y * t).rem_euclid(l.x);
    let got = md.lees_edwards_offset();
    let diff = (got - exact).abs().min(l.x - (got - exact).abs());
    assert!(
        diff < 1e-9 * l.x * (1.0 + rate * l.y * t / l.x),
        "offset {got} vs {exact} at t = {t}"
    );
    assert!(md.event_counts().shifts > 10);
    md.check_state().unwrap();
}

#[test]
fn infeasible_packing_is_reported() {
    let mix = mixture::<3>(0.6, 1.0);
    let err = Edmd::<3, _, _>::new(
        &mix,
        HomogeneousCooling,
        config(100, QueueKind::SingleEvent),
    )
    .unwrap_err();
    assert!(matches!(err, Error::InfeasiblePacking { .. }), "{err}");
    // Too few particles for four cells along x.
    let mix = mixture::<2>(0.3, 1.0);
    let err = Edmd::<2>::new(
        &mix,
        UniformShear::new(1.0).unwrap(),
        config(4, QueueKind::SingleEvent),
    )
    .unwrap_err();
    assert!(matches!(err, Error::InfeasiblePacking { .. }), "{err}");
}

#[test]
fn dense_lattice_starts_melt_without_overlaps() {
    let mono3 = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 1.0)
        .packing_fraction(0.5)
        .build()
        .unwrap();
    let md = Edmd::<3, _, _>::new(
        &mono3,
        HomogeneousCooling,
        config(500, QueueKind::SingleEvent),
    )
    .unwrap();
    md.check_state().unwrap();
    assert_eq!(md.max_overlap_brute(1e-9), None);
    assert!((md.temperature() - 1.0).abs() < 1e-12);
    let mono2 = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 1.0)
        .packing_fraction(0.7)
        .build()
        .unwrap();
    let md = Edmd::<2>::new(
        &mono2,
        UniformShear::new(1.0).unwrap(),
        config(400, QueueKind::SingleEvent),
    )
    .unwrap();
    md.check_state().unwrap();
    assert_eq!(md.max_overlap_brute(1e-9), None);
    assert!(md.peculiar_momentum().length() < 1e-10);
}

#[test]
fn inelastic_collapse_is_reported_and_the_guard_prevents_it() {
    // Strongly inelastic dense cooling: the clock stalls without the TC model.
    let mix = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(0.05)
        .packing_fraction(0.5)
        .build()
        .unwrap();
    let mut md = Edmd::<2, _, _>::new(
        &mix,
        HomogeneousCooling,
        config(100, QueueKind::SingleEvent),
    )
    .unwrap();
    let mut result = Ok(());
    for _ in 0..3_000_000 {
        if let Err(e) = md.next_event() {
            result = Err(e);
            break;
        }
    }
    let err = result.expect_err("collapse expected");
    assert!(matches!(err, Error::InelasticCollapse { .. }), "{err}");
    assert!(err.to_string().contains("collapse guard"));
    let guarded = EdmdConfig {
        collapse_guard: Some(1e-5),
        ..config(100, QueueKind::SingleEvent)
    };
    let mut md = Edmd::<2, _, _>::new(&mix, HomogeneousCooling, guarded).unwrap();
    for _ in 0..300_000 {
        md.next_event().unwrap();
    }
    assert!(md.event_counts().guarded > 0);
    md.check_state().unwrap();
}

fn grid_sequence<const D: usize>(sliding: bool, rate: f64, particles: usize) -> Vec<(usize, usize)>
where
    Dim<D>: Dimension,
{
    let mix = mixture::<D>(0.3, 0.9);
    let config = EdmdConfig {
        sliding_cells: sliding,
        ..config(particles, QueueKind::SingleEvent)
    };
    let mut md = Edmd::<D>::new(&mix, UniformShear::new(rate).unwrap(), config).unwrap();
    assert_eq!(md.sliding_cells(), sliding);
    let mut seq = Vec::new();
    while seq.len() < 3000 {
        if let EventKind::Collision { k, l } = md.next_event().unwrap().kind {
            seq.push((k.min(l), k.max(l)));
        }
    }
    md.check_state().unwrap();
    seq
}

#[test]
fn sliding_and_fixed_cells_give_the_same_collision_sequence() {
    for rate in [1.0, -0.7] {
        let a = grid_sequence::<2>(true, rate, 400);
        let b = grid_sequence::<2>(false, rate, 400);
        let same = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        assert!(
            same >= 1000,
            "2D sequences agree for {same} collisions only"
        );
        let a = grid_sequence::<3>(true, rate, 1500);
        let b = grid_sequence::<3>(false, rate, 1500);
        let same = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        assert!(
            same >= 1000,
            "3D sequences agree for {same} collisions only"
        );
    }
}

#[test]
fn sliding_rows_keep_particles_in_their_cells() {
    fn run<const D: usize>(rate: f64, queue: QueueKind, particles: usize)
    where
        Dim<D>: Dimension,
    {
        let mix = mixture::<D>(0.3, 0.8);
        let mut md = Edmd::<D>::new(
            &mix,
            UniformShear::new(rate).unwrap(),
            config(particles, queue),
        )
        .unwrap();
        assert!(md.sliding_cells());
        for _ in 0..15 {
            for _ in 0..4_000 {
                md.next_event().unwrap();
            }
            // Also checks that every particle lies in its (sliding) cell.
            md.check_state().unwrap();
        }
        assert_eq!(md.max_overlap_brute(1e-9), None);
        assert!(md.event_counts().shifts > 5, "{:?}", md.event_counts());
    }
    run::<2>(2.0, QueueKind::SingleEvent, 400);
    run::<2>(-1.5, QueueKind::BinaryHeap, 400);
    run::<3>(2.0, QueueKind::BinaryHeap, 1500);
    run::<3>(-1.5, QueueKind::SingleEvent, 1500);
}
