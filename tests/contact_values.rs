//! Contact values χ_ij against closed forms and hand-computed mixture values.

use approx::assert_relative_eq;
use granular_rheology::mixture::monodisperse_contact_value;
use granular_rheology::prelude::*;

#[test]
fn equal_sizes_give_henderson_in_2d() {
    for phi in [0.01, 0.1, 0.2, 0.4, 0.6, 0.8] {
        let mix = DiscreteMixture::<2>::binary()
            .mass_ratio(3.0)
            .mole_fraction(0.3)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let henderson = (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi));
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            assert_relative_eq!(mix.contact_value(i, j), henderson, max_relative = 1e-13);
        }
        assert_relative_eq!(
            monodisperse_contact_value::<2>(phi),
            henderson,
            max_relative = 1e-13
        );
    }
}

#[test]
fn equal_sizes_give_carnahan_starling_in_3d() {
    for phi in [0.01, 0.1, 0.3, 0.5, 0.6] {
        let mix = DiscreteMixture::<3>::binary()
            .mass_ratio(0.1)
            .mole_fraction(0.8)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let cs = (1.0 - phi / 2.0) / (1.0 - phi).powi(3);
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            assert_relative_eq!(mix.contact_value(i, j), cs, max_relative = 1e-13);
        }
    }
}

/// 2D, σ1 = 1, σ2 = 1/2, x1 = 1/2, φ = 0.3: n π/4 = 0.3/0.625, so
/// β = (π/4)(n1 σ1 + n2 σ2) = 0.48 · 0.75 = 0.36 exactly, and q_ij = σiσj/σij is 1, 2/3, 1/2.
#[test]
fn jenkins_mancini_by_hand() {
    let mix = DiscreteMixture::<2>::binary()
        .size_ratio(2.0)
        .packing_fraction(0.3)
        .build()
        .unwrap();
    let beta = 0.36;
    let expect = |q: f64| 1.0 / 0.7 + 9.0 / 16.0 * beta * q / 0.49;
    assert_relative_eq!(mix.contact_value(0, 0), expect(1.0), max_relative = 1e-13);
    assert_relative_eq!(
        mix.contact_value(0, 1),
        expect(2.0 / 3.0),
        max_relative = 1e-13
    );
    assert_relative_eq!(
        mix.contact_value(1, 0),
        expect(2.0 / 3.0),
        max_relative = 1e-13
    );
    assert_relative_eq!(mix.contact_value(1, 1), expect(0.5), max_relative = 1e-13);
    assert_relative_eq!(
        mix.contact_value(0, 0),
        1.8418367346938775,
        max_relative = 1e-13
    );
}

/// 3D, σ1 = 1, σ2 = 1/2, x1 = 1/4, φ = 1/4: n π/6 = 0.25/0.34375 = 8/11, so
/// β = (π/6)(n1 σ1² + n2 σ2²) = (8/11)(0.25 + 0.1875) = 7/22.
#[test]
fn boublik_grundke_henderson_by_hand() {
    let mix = DiscreteMixture::<3>::binary()
        .size_ratio(2.0)
        .mole_fraction(0.25)
        .packing_fraction(0.25)
        .build()
        .unwrap();
    let beta = 7.0 / 22.0;
    let free: f64 = 0.75;
    let expect = |q: f64| {
        1.0 / free + 1.5 * beta * q / free.powi(2) + 0.5 * (beta * q).powi(2) / free.powi(3)
    };
    assert_relative_eq!(mix.contact_value(0, 0), expect(1.0), max_relative = 1e-13);
    assert_relative_eq!(
        mix.contact_value(0, 1),
        expect(2.0 / 3.0),
        max_relative = 1e-13
    );
    assert_relative_eq!(mix.contact_value(1, 1), expect(0.5), max_relative = 1e-13);
}

/// The elastic Enskog equation of state p/(nT) = 1 + (S_d/(2d)) n Σ x_i x_j σ_ij^d χ_ij at
/// x1 = 1/2, against the independent reference table in the theory notes
/// (theory-enskog-ns.md §3, printed to 8 decimals).
#[test]
fn contact_values_reproduce_reference_equation_of_state() {
    fn compressibility<const D: usize>(phi: f64, size_ratio: f64) -> f64
    where
        Dim<D>: Dimension,
    {
        let mix = DiscreteMixture::<D>::binary()
            .size_ratio(size_ratio)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let mut sum = 0.0;
        for i in 0..2 {
            for j in 0..2 {
                sum += mix.mole_fraction(i)
                    * mix.mole_fraction(j)
                    * mix.contact_distance(i, j).powi(D as i32)
                    * mix.contact_value(i, j);
            }
        }
        1.0 + Dim::<D>::SOLID_ANGLE / (2.0 * D as f64) * mix.number_density() * sum
    }
    let table_2d = [
        (0.05, 1.10837950, 1.10280471),
        (0.10, 1.23611111, 1.22361111),
        (0.20, 1.57031250, 1.53828125),
        (0.40, 2.83333333, 2.71666667),
    ];
    for (phi, equal, double) in table_2d {
        assert_relative_eq!(compressibility::<2>(phi, 1.0), equal, epsilon = 1e-8);
        assert_relative_eq!(compressibility::<2>(phi, 2.0), double, epsilon = 1e-8);
    }
    let table_3d = [
        (0.10, 1.52126200, 1.45044793),
        (0.20, 2.40625000, 2.20003858),
        (0.30, 3.97376093, 3.50583090),
    ];
    for (phi, equal, double) in table_3d {
        assert_relative_eq!(compressibility::<3>(phi, 1.0), equal, epsilon = 1e-8);
        assert_relative_eq!(compressibility::<3>(phi, 2.0), double, epsilon = 1e-8);
    }
}

#[test]
fn boltzmann_limit_and_tables() {
    let dilute = DiscreteMixture::<3>::binary()
        .size_ratio(2.0)
        .packing_fraction(0.3)
        .boltzmann()
        .build()
        .unwrap();
    assert!(dilute.is_dilute());
    assert_eq!(dilute.contact_value(0, 1), 1.0);
    let table = DiscreteMixture::<2>::binary()
        .contact(ContactModel::Table(vec![vec![1.5, 1.2], vec![1.2, 1.1]]))
        .build()
        .unwrap();
    assert_eq!(table.contact_value(1, 0), 1.2);
    assert!(!table.is_dilute());
    let asymmetric = DiscreteMixture::<2>::binary()
        .contact(ContactModel::Table(vec![vec![1.5, 1.2], vec![1.3, 1.1]]))
        .build();
    assert!(matches!(asymmetric, Err(Error::OutOfRange { .. })));
    let wrong_shape = DiscreteMixture::<2>::binary()
        .contact(ContactModel::Table(vec![vec![1.5]]))
        .build();
    assert!(matches!(wrong_shape, Err(Error::Shape { .. })));
}
