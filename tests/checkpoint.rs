//! Checkpoints (the `serde` feature): a solver serialised to CBOR bytes after one window and
//! restored into a fresh value measures the next windows exactly as the uninterrupted solver
//! does, in both routes, 2D and 3D, sheared and cooling.

#![cfg(feature = "serde")]

use granular_rheology::edmd::QueueKind;
use granular_rheology::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// CBOR bytes of `value` (every f64 bit for bit, infinities and NaN included).
fn to_bytes<T: Serialize>(value: &T) -> Vec<u8> {
    let mut bytes = Vec::new();
    ciborium::into_writer(value, &mut bytes).expect("serialises");
    bytes
}

fn from_bytes<T: DeserializeOwned>(bytes: &[u8]) -> T {
    ciborium::from_reader(bytes).expect("deserialises")
}

fn binary<const D: usize>(alpha: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.2)
        .mole_fraction(0.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

/// `a` and `b`, two identically built solvers, each measure a window of `cpp` collisions per
/// particle; `b` then goes through bytes into a fresh value, and both measure two more
/// windows. Everything the restored solver measures, its time, counters and populations
/// equal the uninterrupted one's bit for bit.
fn restart_is_exact<const D: usize, T>(mut a: T, b: T, cpp: f64)
where
    Dim<D>: Dimension,
    T: Solver<D> + Serialize + DeserializeOwned,
{
    let length = RunLength::CollisionsPerParticle(cpp);
    let mut b = b;
    let first = a.measure_window(length, &mut ()).unwrap();
    assert_eq!(first, b.measure_window(length, &mut ()).unwrap());
    let bytes = to_bytes(&b);
    drop(b);
    let mut restored: T = from_bytes(&bytes);
    // The round trip loses nothing: the restored solver serialises to the same bytes.
    assert_eq!(to_bytes(&restored), bytes);
    for _ in 0..2 {
        let expected = a.measure_window(length, &mut ()).unwrap();
        let found = restored.measure_window(length, &mut ()).unwrap();
        assert!(expected.duration > 0.0);
        assert_eq!(expected, found);
        assert_eq!(a.time(), restored.time());
        assert_eq!(a.counters(), restored.counters());
        let (sa, sb) = (a.snapshot(), restored.snapshot());
        assert_eq!(sa.velocities, sb.velocities);
        assert_eq!(sa.positions, sb.positions);
        assert_eq!(sa.shear_rate, sb.shear_rate);
    }
}

fn esmc<const D: usize, K, S>(
    mix: &DiscreteMixture<D>,
    rule: K,
    shear: S,
    config: EsmcConfig,
) -> Esmc<D, K, S>
where
    Dim<D>: Dimension,
    K: EnskogCollision + Clone,
    S: ShearState<D>,
{
    Esmc::builder(mix)
        .rule(rule)
        .shear(shear)
        .config(config)
        .replica(1)
        .build()
        .unwrap()
}

fn esmc_config(particles: usize) -> EsmcConfig {
    EsmcConfig {
        particles,
        replicas: 1,
        seed: 17,
        ..EsmcConfig::default()
    }
}

#[test]
fn esmc_restarts_exactly_under_shear_in_2d() {
    let mix = binary::<2>(0.9, 0.2);
    let shear = UniformShear::new(1.0).unwrap();
    let make = || esmc(&mix, SmoothInelastic, shear, esmc_config(2000));
    restart_is_exact(make(), make(), 5.0);
}

#[test]
fn esmc_restarts_exactly_in_the_cooling_state_in_3d() {
    // Auto: the scaled cooling state, rescaled at every epoch.
    let mix = binary::<3>(0.8, 0.2);
    let make = || esmc(&mix, SmoothInelastic, HomogeneousCooling, esmc_config(2000));
    restart_is_exact(make(), make(), 5.0);
}

#[test]
fn esmc_restarts_exactly_with_the_stepped_scheme() {
    let mix = binary::<2>(0.8, 0.3);
    let config = EsmcConfig {
        scheme: Scheme::Stepped { dt: 0.05 },
        ..esmc_config(1000)
    };
    let shear = UniformShear::new(0.5).unwrap();
    let make = || esmc(&mix, SmoothInelastic, shear, config);
    restart_is_exact(make(), make(), 3.0);
}

#[test]
fn esmc_restarts_exactly_with_a_user_rule_and_the_species_maximum_in_3d() {
    let mix = binary::<3>(1.0, 0.25);
    let rule = Viscoelastic::new(0.1)
        .unwrap()
        .with_pair(0, 1, 0.2)
        .unwrap();
    let config = EsmcConfig {
        majorant: Majorant::SpeciesMaximum,
        temperature_control: TemperatureControl::Rescale,
        ..esmc_config(1500)
    };
    let shear = UniformShear::new(1.0).unwrap();
    let make = || esmc(&mix, rule.clone(), shear, config);
    restart_is_exact(make(), make(), 4.0);
}

#[test]
fn esmc_restarts_exactly_while_cooling_freely_in_2d() {
    let mix = binary::<2>(0.7, 0.1);
    let config = EsmcConfig {
        temperature_control: TemperatureControl::Free,
        observables: Observables::RHEOLOGY_ONLY,
        ..esmc_config(1000)
    };
    let make = || esmc(&mix, SmoothInelastic, HomogeneousCooling, config);
    restart_is_exact(make(), make(), 4.0);
}

fn md<const D: usize, S>(
    mix: &DiscreteMixture<D>,
    shear: S,
    config: EdmdConfig,
) -> Edmd<D, SmoothInelastic, S>
where
    Dim<D>: Dimension,
    S: ShearState<D>,
{
    Edmd::builder(mix)
        .shear(shear)
        .config(config)
        .build()
        .unwrap()
}

fn md_config(particles: usize, temperature: f64) -> EdmdConfig {
    EdmdConfig {
        particles,
        temperature,
        seed: 5,
        ..EdmdConfig::default()
    }
}

#[test]
fn md_restarts_exactly_under_shear_with_sliding_cells_in_2d() {
    let mix = binary::<2>(0.9, 0.2);
    let shear = UniformShear::new(1.0).unwrap();
    let make = || md(&mix, shear, md_config(500, 3.0));
    let a = make();
    assert!(a.sliding_cells());
    restart_is_exact(a, make(), 5.0);
}

#[test]
fn md_restarts_exactly_under_shear_with_a_fixed_grid_and_renumbering_in_3d() {
    let mix = binary::<3>(0.9, 0.2);
    let shear = UniformShear::new(-0.5).unwrap();
    let config = EdmdConfig {
        sliding_cells: false,
        ..md_config(600, 0.5)
    };
    let make = || {
        let mut solver = md(&mix, shear, config.clone());
        solver.set_reorder_interval(Some(2.0)).unwrap();
        solver
    };
    let a = make();
    assert!(!a.sliding_cells());
    restart_is_exact(a, make(), 5.0);
}

#[test]
fn md_restarts_exactly_with_the_collapse_guard_and_the_binary_heap() {
    // The guard keeps each particle's last collision time, f64::NEG_INFINITY before its
    // first; the heap keeps every predicted event, infinite times included.
    let mix = binary::<2>(0.6, 0.3);
    let config = EdmdConfig {
        collapse_guard: Some(1e-3),
        queue: QueueKind::BinaryHeap,
        ..md_config(400, 1.0)
    };
    let shear = UniformShear::new(1.0).unwrap();
    let make = || md(&mix, shear, config.clone());
    restart_is_exact(make(), make(), 5.0);
}

#[test]
fn md_restarts_exactly_in_the_cooling_state_in_3d() {
    let mix = binary::<3>(0.8, 0.2);
    let make = || md(&mix, HomogeneousCooling, md_config(500, 1.0));
    restart_is_exact(make(), make(), 5.0);
}

#[test]
fn md_restarts_exactly_with_neighbour_lists_in_3d() {
    let mix = binary::<3>(0.9, 0.45);
    let make = || md(&mix, HomogeneousCooling, md_config(500, 1.0));
    let a = make();
    assert!(a.neighbour_skin().is_some());
    restart_is_exact(a, make(), 4.0);
}

#[test]
fn md_restarts_exactly_after_melting_a_lattice_in_2d() {
    let mix = binary::<2>(0.9, 0.6);
    let make = || md(&mix, HomogeneousCooling, md_config(400, 1.0));
    restart_is_exact(make(), make(), 4.0);
}

/// Between any two events, not only between windows: the restored solver executes the same
/// events, in order, at the same times. Early on, with the collapse guard, many particles
/// have not collided yet (their last collision is at −∞).
#[test]
fn md_restarts_exactly_between_two_events() {
    let mix = binary::<2>(0.85, 0.25);
    let shear = UniformShear::new(1.0).unwrap();
    let config = EdmdConfig {
        collapse_guard: Some(1e-3),
        ..md_config(300, 2.0)
    };
    let mut a = md(&mix, shear, config);
    for _ in 0..1234 {
        a.next_event().unwrap();
    }
    let mut b: Edmd<2, SmoothInelastic, UniformShear> = from_bytes(&to_bytes(&a));
    for _ in 0..5000 {
        assert_eq!(a.next_event().unwrap(), b.next_event().unwrap());
    }
    assert_eq!(a.event_counts(), b.event_counts());
    a.check_state().unwrap();
    b.check_state().unwrap();
}

/// The public data types a user stores come back as they were written.
#[test]
fn configurations_and_reports_round_trip() {
    let mix = binary::<2>(0.9, 0.2);
    let config = esmc_config(1000);
    assert_eq!(from_bytes::<EsmcConfig>(&to_bytes(&config)), config);
    let md_config = EdmdConfig {
        collapse_guard: Some(1e-4),
        ..md_config(300, 1.0)
    };
    assert_eq!(from_bytes::<EdmdConfig>(&to_bytes(&md_config)), md_config);
    let rule = Elastic(Viscoelastic::new(0.3).unwrap().floor(0.2).unwrap());
    assert_eq!(from_bytes::<Elastic<Viscoelastic>>(&to_bytes(&rule)), rule);
    let table = mix.pair_table().unwrap();
    assert_eq!(from_bytes::<PairTable>(&to_bytes(&table)), table);
    let plan = RunPlan::steady_state()
        .warm_up(5.0)
        .measure(10.0)
        .windows(4);
    let report = esmc(&mix, SmoothInelastic, UniformShear::UNIT, config)
        .run(&plan, &mut ())
        .unwrap();
    let bytes = to_bytes(&report);
    let back: RunReport<2> = from_bytes(&bytes);
    assert_eq!(to_bytes(&back), bytes);
    assert_eq!(back.windows, report.windows);
}

/// A damaged ESMC checkpoint is refused, not run: its unchecked loop relies on the sizes.
#[test]
fn a_damaged_esmc_checkpoint_is_refused() {
    let mix = binary::<2>(0.9, 0.2);
    let mut solver = esmc(&mix, SmoothInelastic, UniformShear::UNIT, esmc_config(500));
    solver.step().unwrap();
    let value: ciborium::Value = from_bytes(&to_bytes(&solver));
    let ciborium::Value::Map(mut fields) = value else {
        panic!("a solver is a map of its fields");
    };
    for (key, value) in &mut fields {
        if key.as_text() == Some("velocities")
            && let ciborium::Value::Array(v) = value
        {
            v.pop();
        }
    }
    let mut bytes = Vec::new();
    ciborium::into_writer(&ciborium::Value::Map(fields), &mut bytes).unwrap();
    let err = ciborium::from_reader::<Esmc<2>, _>(bytes.as_slice()).unwrap_err();
    assert!(err.to_string().contains("not an ESMC checkpoint"), "{err}");
}

/// The checked constructors of the rules and states also check what is read.
#[test]
fn out_of_range_rules_and_states_are_refused_when_read() {
    use ciborium::Value;
    let write = |value: Value| {
        let mut bytes = Vec::new();
        ciborium::into_writer(&value, &mut bytes).unwrap();
        bytes
    };
    let rate = |r: f64| write(Value::Map(vec![("rate".into(), Value::Float(r))]));
    assert_eq!(
        from_bytes::<UniformShear>(&rate(0.5)),
        UniformShear::new(0.5).unwrap()
    );
    assert!(ciborium::from_reader::<UniformShear, _>(rate(f64::NAN).as_slice()).is_err());
    let rule = Viscoelastic::new(0.1)
        .unwrap()
        .with_pair(1, 0, 0.3)
        .unwrap();
    let Value::Map(mut fields) = from_bytes::<Value>(&to_bytes(&rule)) else {
        panic!("a rule is a map of its fields");
    };
    assert_eq!(
        from_bytes::<Viscoelastic>(&write(Value::Map(fields.clone()))),
        rule
    );
    for (key, value) in &mut fields {
        if key.as_text() == Some("floor") {
            *value = Value::Float(1.5);
        }
    }
    assert!(
        ciborium::from_reader::<Viscoelastic, _>(write(Value::Map(fields)).as_slice()).is_err()
    );
}
