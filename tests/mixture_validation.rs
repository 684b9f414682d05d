//! Every invalid mixture parameter returns an error naming the parameter and its range.

use granular_rheology::prelude::*;

fn out_of_range_name(result: Result<DiscreteMixture<3>>) -> &'static str {
    match result {
        Err(Error::OutOfRange { name, expected, .. }) => {
            assert!(!expected.is_empty());
            name
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
}

#[test]
fn bad_masses_and_diameters_are_rejected() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = DiscreteMixture::<3>::builder()
            .species(bad, 1.0, 1.0)
            .build();
        assert_eq!(out_of_range_name(r), "mass");
        let r = DiscreteMixture::<3>::builder()
            .species(1.0, bad, 1.0)
            .build();
        assert_eq!(out_of_range_name(r), "diameter");
        let r = DiscreteMixture::<3>::binary().mass_ratio(bad).build();
        assert_eq!(out_of_range_name(r), "mass_ratio");
        let r = DiscreteMixture::<3>::binary().size_ratio(bad).build();
        assert_eq!(out_of_range_name(r), "size_ratio");
    }
}

#[test]
fn restitution_outside_unit_interval_is_rejected() {
    for bad in [0.0, -0.1, 1.0 + 1e-12, f64::NAN] {
        let r = DiscreteMixture::<3>::binary().restitution(bad).build();
        assert_eq!(out_of_range_name(r), "restitution alpha_ij");
        let r = DiscreteMixture::<3>::binary().restitution_12(bad).build();
        assert_eq!(out_of_range_name(r), "restitution alpha_ij");
    }
    assert!(
        DiscreteMixture::<3>::binary()
            .restitution(1.0)
            .build()
            .is_ok()
    );
}

#[test]
fn asymmetric_restitution_is_rejected() {
    let r = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 0.5)
        .species(1.0, 1.0, 0.5)
        .restitution_matrix(vec![vec![0.9, 0.8], vec![0.7, 0.9]])
        .build();
    assert!(matches!(
        r,
        Err(Error::AsymmetricRestitution { i: 1, j: 0, .. })
    ));
    let message = r.unwrap_err().to_string();
    assert!(message.contains("alpha[1][0] = 0.7"), "{message}");
}

#[test]
fn bad_composition_is_rejected() {
    let r = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 0.6)
        .species(1.0, 1.0, 0.6)
        .build();
    assert!(matches!(r, Err(Error::Composition { sum }) if (sum - 1.2).abs() < 1e-12));
    let r = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, -0.1)
        .species(1.0, 1.0, 1.1)
        .build();
    assert_eq!(out_of_range_name(r), "mole_fraction");
    let r = DiscreteMixture::<3>::binary().mole_fraction(1.5).build();
    assert_eq!(out_of_range_name(r), "mole_fraction");
    let r = DiscreteMixture::<3>::builder().build();
    assert!(matches!(
        r,
        Err(Error::Shape {
            name: "species",
            ..
        })
    ));
}

#[test]
fn packing_fraction_must_be_a_fluid() {
    for bad in [0.0, -0.1, 0.64, 0.9, f64::NAN] {
        let r = DiscreteMixture::<3>::binary().packing_fraction(bad).build();
        assert_eq!(out_of_range_name(r), "packing_fraction");
    }
    assert!(
        DiscreteMixture::<2>::binary()
            .packing_fraction(0.8)
            .build()
            .is_ok()
    );
    let too_dense = DiscreteMixture::<2>::binary()
        .packing_fraction(0.85)
        .build();
    assert!(matches!(
        too_dense,
        Err(Error::OutOfRange {
            name: "packing_fraction",
            ..
        })
    ));
    // A number density that implies an overfull box is rejected too.
    let r = DiscreteMixture::<3>::binary().number_density(2.0).build();
    assert_eq!(out_of_range_name(r), "packing_fraction");
}

#[test]
fn trace_species_and_many_species_build() {
    let mix = DiscreteMixture::<3>::binary()
        .mole_fraction(0.0)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    assert_eq!(mix.partial_density(0), 0.0);
    assert!(mix.mean_free_path().is_infinite());
    let four = DiscreteMixture::<2>::builder()
        .species(1.0, 1.0, 0.25)
        .species(2.0, 1.5, 0.25)
        .species(3.0, 0.5, 0.25)
        .species(4.0, 2.0, 0.25)
        .restitution(0.8)
        .pair_restitution(0, 3, 0.5)
        .packing_fraction(0.3)
        .build()
        .unwrap();
    assert_eq!(four.restitution(3, 0), 0.5);
    assert_eq!(four.restitution(1, 2), 0.8);
    let table = four.pair_table().unwrap();
    assert_eq!(table.pair(0, 3).alpha, 0.5);
    assert_eq!(table.pair(3, 0).mu_ij, 4.0 / 5.0);
}

#[test]
fn derived_quantities_follow_the_paper() {
    use core::f64::consts::PI;
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .size_ratio(2.0)
        .mole_fraction(0.5)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    // ϱ_i = 6 m_i/(π σ_i³).
    assert!((mix.material_density(0) - 6.0 / PI).abs() < 1e-14);
    assert!((mix.material_density(1) - 6.0 * 0.25 / (PI * 0.125)).abs() < 1e-14);
    assert!((mix.contact_distance(0, 1) - 0.75).abs() < 1e-15);
    assert!((mix.mass_fraction(0, 1) - 0.8).abs() < 1e-15);
    // λ_11 = 1/(√2 n_1 π σ_1²).
    let lambda = 1.0 / (2f64.sqrt() * mix.partial_density(0) * PI);
    assert!((mix.mean_free_path() - lambda).abs() < 1e-12 * lambda);
    let sum: f64 = (0..2).map(|i| mix.partial_packing_fraction(i)).sum();
    assert!((sum - 0.1).abs() < 1e-14);
}
