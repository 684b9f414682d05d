//! MD boxes in parallel: several boxes are the single-box runs of their seeds, combined as
//! ESMC combines replicas, and the point driver runs them for `replicas > 1`.

use granular_rheology::esmc::combine_replicas;
use granular_rheology::observe::ReducedUnits;
use granular_rheology::point::{
    Method, MethodSettings, MixtureSpec, PointControl, PointRequest, PointSpec, run_point,
};
use granular_rheology::prelude::*;

fn mixture() -> DiscreteMixture<2> {
    DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap()
}

fn plan() -> RunPlan {
    RunPlan::steady_state()
        .warm_up(20.0)
        .measure(40.0)
        .windows(4)
        .require_steady(false)
}

#[test]
fn boxes_are_the_single_box_runs_of_their_seeds_combined() {
    let mix = mixture();
    let shear = UniformShear::new(1.0).unwrap();
    let config = EdmdConfig {
        particles: 300,
        replicas: 3,
        ..EdmdConfig::default()
    };
    let together =
        Edmd::run_replicas(&mix, shear, SmoothInelastic, config.clone(), &plan()).unwrap();
    let mut single_box = Edmd::new(
        &mix,
        shear,
        EdmdConfig {
            replicas: 1,
            ..config.clone()
        },
    )
    .unwrap();
    let alone = single_box.run(&plan(), &mut ()).unwrap();
    // Box 0 of the combination is the single-box run of the configured seed, window for window.
    let first: Vec<f64> = together.windows[..4]
        .iter()
        .map(|w| w.temperature())
        .collect();
    let single: Vec<f64> = alone.windows.iter().map(|w| w.temperature()).collect();
    assert_eq!(first, single);
    // The other boxes start elsewhere, so their windows differ from box 0's.
    let second: Vec<f64> = together.windows[4..8]
        .iter()
        .map(|w| w.temperature())
        .collect();
    assert_ne!(first, second);
    // The combined rheology is `combine_replicas` of the boxes' reports.
    assert_eq!(together.windows.len(), 12);
    let units = ReducedUnits::of(&mix);
    let split: Vec<RunReport<2>> = together
        .windows
        .chunks(4)
        .map(|w| RunReport {
            windows: w.to_vec(),
            ..alone.clone()
        })
        .collect();
    let again = combine_replicas(&units, split).unwrap();
    assert_eq!(again.rheology, together.rheology);
}

#[test]
fn the_point_driver_runs_md_boxes_in_parallel() {
    let point = PointSpec {
        dimension: 2,
        mixture: MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2),
        shear_rate: 1.0,
        rough: None,
    };
    let run = |replicas: usize| {
        let mut r = PointRequest::new(point.clone(), Method::Md, Preset::Quick, 5);
        let MethodSettings::Md(s) = &mut r.method else {
            unreachable!()
        };
        s.config.replicas = replicas;
        run_point(&r, &PointControl::default()).unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(
        two.counters.unwrap().collisions,
        2 * one.counters.unwrap().collisions
    );
    let (a, b) = (
        one.rheology.reduced_viscosity.unwrap(),
        two.rheology.reduced_viscosity.unwrap(),
    );
    // Two boxes: the same state within the errors, and a smaller error bar.
    assert!((a.mean - b.mean).abs() < 4.0 * (a.std_error.powi(2) + b.std_error.powi(2)).sqrt());
    assert!(
        b.std_error < a.std_error,
        "{} vs {}",
        b.std_error,
        a.std_error
    );
    let mut r = PointRequest::new(point, Method::Md, Preset::Quick, 5);
    let MethodSettings::Md(s) = &mut r.method else {
        unreachable!()
    };
    s.config.replicas = 2000;
    assert!(run_point(&r, &PointControl::default()).is_err());
}
