//! A species split into two identical halves is the same fluid for the simulations too: a
//! ternary A(x/2), A(x/2), B gives the binary A–B rheology within the statistical errors, and
//! the two halves share one temperature. (The random streams differ, so the comparison is
//! statistical: four combined standard errors.)

use granular_rheology::point::{
    Method, MixtureSpec, PointControl, PointRequest, PointSpec, Species, run_point,
};
use granular_rheology::prelude::*;

fn spec(dimension: usize, split: bool) -> PointSpec {
    let mut mixture = MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2);
    if split {
        let a = mixture.species[0];
        let half = Species {
            fraction: a.fraction / 2.0,
            ..a
        };
        mixture.species = vec![half, half, mixture.species[1]];
    }
    PointSpec {
        dimension,
        mixture,
        shear_rate: 1.0,
        rough: None,
    }
}

fn close(what: &str, a: Estimate, b: Estimate) {
    let combined = (a.std_error.powi(2) + b.std_error.powi(2)).sqrt();
    assert!(
        (a.mean - b.mean).abs() <= 4.0 * combined,
        "{what}: {} ± {} against {} ± {}",
        a.mean,
        a.std_error,
        b.mean,
        b.std_error
    );
}

fn check(method: Method, dimension: usize) {
    let run = |split| {
        run_point(
            &PointRequest::new(spec(dimension, split), method, Preset::Quick, 17),
            &PointControl::default(),
        )
        .unwrap()
        .rheology
    };
    let (binary, ternary) = (run(false), run(true));
    let ctx = format!("{method:?}, d = {dimension}");
    close(
        &format!("{ctx}: mu"),
        ternary.reduced_viscosity.unwrap(),
        binary.reduced_viscosity.unwrap(),
    );
    close(
        &format!("{ctx}: theta"),
        ternary.reduced_temperature.unwrap(),
        binary.reduced_temperature.unwrap(),
    );
    close(
        &format!("{ctx}: Pi"),
        ternary.reduced_pressure.unwrap(),
        binary.reduced_pressure.unwrap(),
    );
    let t = &ternary.temperature_fractions;
    close(&format!("{ctx}: T of the two halves"), t[0], t[1]);
    close(
        &format!("{ctx}: T_B/T"),
        t[2],
        binary.temperature_fractions[1],
    );
}

#[test]
fn esmc_sees_a_split_species_as_one() {
    check(Method::Esmc, 2);
    check(Method::Esmc, 3);
}

#[test]
fn md_sees_a_split_species_as_one() {
    check(Method::Md, 2);
    check(Method::Md, 3);
}
