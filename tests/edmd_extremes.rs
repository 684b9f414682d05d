//! Event-driven MD at the edges of its range: each run ends with finite results that pass the
//! steady energy balance, or with a clear error — never a hang or a NaN.

use granular_rheology::prelude::*;

fn sheared<const D: usize>(
    mix: &DiscreteMixture<D>,
    particles: usize,
    rate: f64,
) -> Result<Rheology>
where
    Dim<D>: Dimension,
{
    let config = EdmdConfig {
        particles,
        ..EdmdConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(60.0)
        .measure(60.0)
        .windows(6);
    Ok(Edmd::<D>::new(mix, UniformShear::new(rate)?, config)?
        .run(&plan, &mut ())?
        .rheology)
}

fn assert_sane(label: &str, r: &Rheology) {
    for (name, e) in [
        ("mu", r.reduced_viscosity.unwrap()),
        ("theta", r.reduced_temperature.unwrap()),
        ("T1/T2", r.temperature_ratio),
        ("p/(nT)", r.compressibility),
    ] {
        assert!(e.mean.is_finite() && e.mean > 0.0, "{label}: {name} = {e}");
    }
    let balance = r.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 4.0 * balance.std_error + 0.03,
        "{label}: energy balance {balance}"
    );
}

#[test]
fn extreme_mass_and_size_ratios_and_trace_species() {
    for (mass_ratio, size_ratio, x1) in [
        (1e2, 1.0, 0.5),
        (1e-2, 1.0, 0.5),
        (1.0, 5.0, 0.5),
        (4.0, 1.0, 0.01),
    ] {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(mass_ratio)
            .size_ratio(size_ratio)
            .mole_fraction(x1)
            .restitution(0.9)
            .packing_fraction(0.2)
            .build()
            .unwrap();
        let label = format!("m1/m2 = {mass_ratio}, s1/s2 = {size_ratio}, x1 = {x1}");
        assert_sane(&label, &sheared(&mix, 600, 1.0).unwrap());
    }
}

#[test]
fn dense_packings_run() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(2.0)
        .restitution(0.9)
        .packing_fraction(0.45)
        .build()
        .unwrap();
    assert_sane("3D phi = 0.45", &sheared(&mix, 500, 1.0).unwrap());
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(2.0)
        .restitution(0.9)
        .packing_fraction(0.6)
        .build()
        .unwrap();
    assert_sane("2D phi = 0.6", &sheared(&mix, 500, 1.0).unwrap());
}

#[test]
fn strong_dissipation_without_guard_reports_collapse_or_runs() {
    let mix = DiscreteMixture::<2>::binary()
        .restitution(0.2)
        .packing_fraction(0.3)
        .build()
        .unwrap();
    match sheared(&mix, 500, 1.0) {
        Ok(r) => assert_sane("alpha = 0.2", &r),
        Err(e) => assert!(matches!(e, Error::InelasticCollapse { .. }), "{e}"),
    }
}

#[test]
fn elastic_shear_is_not_steady() {
    let mix = DiscreteMixture::<2>::binary()
        .restitution(1.0)
        .build()
        .unwrap();
    assert!(matches!(
        sheared(&mix, 300, 1.0),
        Err(Error::NotSteady { .. })
    ));
}
