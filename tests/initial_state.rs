//! A user's initial state: ESMC's velocities and MD's positions and velocities, checked and
//! refused with an error that names the argument, taken back out of a solver, and given to
//! another that then runs as the first.

use granular_rheology::prelude::*;

fn binary<const D: usize>(x1: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.5)
        .mole_fraction(x1)
        .restitution(0.9)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

/// The argument an [`Error::InitialState`] names; panics on any other outcome.
fn refused<T: std::fmt::Debug>(result: Result<T>) -> &'static str {
    match result {
        Err(Error::InitialState { name, problem, fix }) => {
            assert!(!problem.is_empty() && !fix.is_empty());
            name
        }
        other => panic!("expected an initial-state error, got {other:?}"),
    }
}

fn esmc_config() -> EsmcConfig {
    EsmcConfig {
        particles: 1001,
        replicas: 2,
        seed: 9,
        ..EsmcConfig::default()
    }
}

#[test]
fn esmc_refuses_bad_velocities() {
    let mix = binary::<2>(0.3, 0.2);
    let builder = || Esmc::builder(&mix).config(esmc_config());
    let good = builder().build().unwrap().velocities().to_vec();
    let mut short = good.clone();
    short.pop();
    assert_eq!(refused(builder().velocities(short).build()), "velocities");
    let mut nan = good.clone();
    nan[17].y = f64::NAN;
    assert_eq!(refused(builder().velocities(nan).build()), "velocities");
    let drifting: Vec<_> = good.iter().map(|v| *v + glam::DVec2::X * 1e-3).collect();
    let err = builder().velocities(drifting).build();
    assert!(
        err.as_ref().unwrap_err().to_string().contains("drift"),
        "{err:?}"
    );
    assert_eq!(refused(err), "velocities");
    let at_rest = vec![glam::DVec2::ZERO; good.len()];
    assert_eq!(refused(builder().velocities(at_rest).build()), "velocities");
    // A drift far below the tolerance is rounding, and accepted.
    let rounded: Vec<_> = good.iter().map(|v| *v + glam::DVec2::Y * 1e-14).collect();
    builder().velocities(rounded).build().unwrap();
}

#[test]
fn esmc_runs_the_same_from_the_same_velocities() {
    let mix = binary::<3>(0.3, 0.2);
    let shear = UniformShear::new(1.0).unwrap();
    let builder = || {
        Esmc::builder(&mix)
            .shear(shear)
            .config(esmc_config())
            .replica(1)
    };
    let drawn = builder().build().unwrap();
    // The apportionment of 1001 particles at x1 = 0.3, species one after another.
    assert_eq!(drawn.species_counts(), vec![300, 701]);
    let velocities = drawn.velocities().to_vec();
    let mut first = builder().velocities(velocities.clone()).build().unwrap();
    // Taken as given: no draw, no rescaling.
    assert_eq!(first.velocities(), velocities.as_slice());
    assert_eq!(first.temperature(), drawn.temperature());
    let length = RunLength::CollisionsPerParticle(5.0);
    first.measure_window(length, &mut ()).unwrap();
    // Out of one solver and into another: the same random stream gives the same windows.
    let mut a = builder()
        .velocities(first.velocities().to_vec())
        .build()
        .unwrap();
    let mut b = builder()
        .velocities(first.velocities().to_vec())
        .build()
        .unwrap();
    for _ in 0..2 {
        assert_eq!(
            a.measure_window(length, &mut ()).unwrap(),
            b.measure_window(length, &mut ()).unwrap()
        );
    }
    assert_eq!(a.velocities(), b.velocities());
    // Replicas all start from the given velocities, each on its own stream.
    let plan = RunPlan::steady_state()
        .warm_up(5.0)
        .measure(10.0)
        .windows(4);
    let report = builder()
        .velocities(velocities)
        .run_replicas(&plan)
        .unwrap();
    assert_eq!(report.windows.len(), 8);
}

fn md_config(particles: usize) -> EdmdConfig {
    EdmdConfig {
        particles,
        temperature: 2.0,
        seed: 4,
        ..EdmdConfig::default()
    }
}

#[test]
fn md_refuses_bad_states() {
    let mix = binary::<2>(0.5, 0.2);
    let shear = UniformShear::new(1.0).unwrap();
    let builder = || Edmd::builder(&mix).shear(shear).config(md_config(200));
    let solver = builder().build().unwrap();
    let (r, v) = (solver.positions(), solver.peculiar_velocities());
    let length = solver.box_lengths();
    let try_state =
        |r: Vec<glam::DVec2>, v: Vec<glam::DVec2>| refused(builder().initial_state(r, v).build());
    let mut short = r.clone();
    short.pop();
    assert_eq!(try_state(short, v.clone()), "positions");
    assert_eq!(try_state(r.clone(), v[1..].to_vec()), "velocities");
    let mut nan = r.clone();
    nan[3].x = f64::NAN;
    assert_eq!(try_state(nan, v.clone()), "positions");
    let mut infinite = v.clone();
    infinite[3].x = f64::INFINITY;
    assert_eq!(try_state(r.clone(), infinite), "velocities");
    let mut outside = r.clone();
    outside[5].y = length.y;
    assert_eq!(try_state(outside, v.clone()), "positions");
    let mut negative = r.clone();
    negative[5].x = -1e-12;
    assert_eq!(try_state(negative, v.clone()), "positions");
    // Particle 1 of species 1 (diameter 1) half a diameter from particle 0.
    let mut overlapping = r.clone();
    overlapping[1] = overlapping[0] + glam::DVec2::new(0.5, 0.0);
    if overlapping[1].x >= length.x {
        overlapping[1].x -= length.x;
    }
    let err = builder().initial_state(overlapping, v.clone()).build();
    assert!(
        err.as_ref().unwrap_err().to_string().contains("overlap"),
        "{err:?}"
    );
    assert_eq!(refused(err), "positions");
    let drifting: Vec<_> = v.iter().map(|u| *u + glam::DVec2::Y * 1e-3).collect();
    assert_eq!(try_state(r.clone(), drifting), "velocities");
    assert_eq!(
        try_state(r.clone(), vec![glam::DVec2::ZERO; v.len()]),
        "velocities"
    );
    // The state itself is accepted.
    builder()
        .initial_state(r, v)
        .build()
        .unwrap()
        .check_state()
        .unwrap();
}

#[test]
fn md_box_and_counts_come_without_building() {
    let mix = binary::<3>(0.3, 0.3);
    let solver = Edmd::builder(&mix).config(md_config(301)).build().unwrap();
    let (length, counts) = Edmd::box_for(&mix, 301).unwrap();
    assert_eq!(length, solver.box_lengths());
    assert_eq!(counts, solver.species_counts());
    assert!(Edmd::box_for(&mix, 1).is_err());
}

/// Without shear the state comes out and goes back in exactly: the same events follow.
#[test]
fn md_continues_from_its_own_state_in_the_cooling_state() {
    let mix = binary::<3>(0.5, 0.2);
    let builder = || {
        Edmd::builder(&mix)
            .shear(HomogeneousCooling)
            .config(md_config(300))
    };
    let mut a = builder().build().unwrap();
    let mut b = builder()
        .initial_state(a.positions(), a.peculiar_velocities())
        .build()
        .unwrap();
    assert_eq!(a.temperature(), b.temperature());
    for _ in 0..3000 {
        assert_eq!(a.next_event().unwrap(), b.next_event().unwrap());
    }
}

/// Under shear the lab velocity is rebuilt as V + a (y − L_y/2) x̂, which rounds: the same
/// events follow, at times equal to rounding.
#[test]
fn md_continues_from_its_own_state_under_shear() {
    let mix = binary::<2>(0.5, 0.25);
    let shear = UniformShear::new(1.0).unwrap();
    let builder = || Edmd::builder(&mix).shear(shear).config(md_config(300));
    let mut a = builder().build().unwrap();
    let mut b = builder()
        .initial_state(a.positions(), a.peculiar_velocities())
        .build()
        .unwrap();
    for _ in 0..500 {
        let (ea, eb) = (a.next_event().unwrap(), b.next_event().unwrap());
        assert_eq!(ea.kind, eb.kind);
        assert!(
            (ea.time - eb.time).abs() <= 1e-9 * ea.time.max(1.0),
            "{ea:?} {eb:?}"
        );
    }
}

/// A dense, melted state handed to a solver of the same configuration is accepted and runs
/// (no melting for a given state).
#[test]
fn md_takes_a_dense_state() {
    let mix = binary::<2>(0.5, 0.6);
    let builder = || {
        Edmd::builder(&mix)
            .shear(HomogeneousCooling)
            .config(md_config(400))
    };
    let melted = builder().build().unwrap();
    let mut b = builder()
        .initial_state(melted.positions(), melted.peculiar_velocities())
        .build()
        .unwrap();
    assert_eq!(b.time(), 0.0);
    b.measure_window(RunLength::CollisionsPerParticle(2.0), &mut ())
        .unwrap();
    b.check_state().unwrap();
}
