//! The one-point call: one answer wherever a point runs, each method's own defaults, sizes
//! refused before allocation, serde forms that read back, and sweep files of earlier versions
//! that still resume.

use granular_rheology::point::{
    Method, MethodSettings, MixtureSpec, PointControl, PointReport, PointRequest, PointSpec,
    Species, WarningCode, run_point,
};
use granular_rheology::sweep::{EsmcSettings, MethodSpec, StatePoint, Sweep, SweepFiles};
use granular_rheology::{Error, Estimate, Preset, RunSettings};

fn paper_2d() -> PointSpec {
    PointSpec {
        dimension: 2,
        mixture: MixtureSpec::binary(4.0, 1.0, 0.5, 0.9, 0.2),
        shear_rate: 1.0,
        rough: None,
    }
}

fn tiny(method: Method) -> PointRequest {
    let mut r = PointRequest::new(paper_2d(), method, Preset::Quick, 11);
    match &mut r.method {
        MethodSettings::Esmc(s) => {
            s.config.particles = 300;
            s.config.replicas = 2;
            s.run = RunSettings {
                require_steady: false,
                ..RunSettings::collisions(10.0, 20.0, 4)
            };
        }
        MethodSettings::Md(s) => {
            s.config.particles = 200;
            s.run = RunSettings {
                require_steady: false,
                ..RunSettings::collisions(20.0, 20.0, 4)
            };
        }
        _ => {}
    }
    r
}

#[test]
fn each_method_takes_its_own_preset() {
    let md = PointRequest::new(paper_2d(), Method::Md, Preset::Standard, 1);
    let MethodSettings::Md(s) = &md.method else {
        panic!("an MD request")
    };
    assert_eq!(s.config.particles, Preset::Standard.md_config().particles);
    assert_ne!(s.config.particles, Preset::Standard.esmc_config().particles);
    assert_eq!(s.run, RunSettings::from(&Preset::Standard.md_plan()));
    let esmc = PointRequest::new(paper_2d(), Method::Esmc, Preset::Standard, 1);
    let MethodSettings::Esmc(s) = &esmc.method else {
        panic!("an ESMC request")
    };
    assert_eq!(s.config.particles, Preset::Standard.esmc_config().particles);
}

#[test]
fn a_sweep_point_is_the_point_run_alone() {
    let settings = match tiny(Method::Esmc).method {
        MethodSettings::Esmc(s) => s,
        _ => unreachable!(),
    };
    let point = StatePoint::new(2)
        .packing_fraction(0.2)
        .restitution(0.9)
        .mass_ratio(4.0);
    let sweep = Sweep::new(5)
        .point(point)
        .method(MethodSpec::esmc(settings));
    let task = sweep.task(0).unwrap();
    let record = sweep
        .run_task(&task, &Default::default())
        .expect("not stopped");
    let alone = run_point(
        &PointRequest {
            point: point.spec(),
            method: MethodSettings::Esmc(settings),
            seed: task.seed,
            closure: None,
        },
        &PointControl::default(),
    )
    .unwrap();
    assert_eq!(record.rheology.as_ref(), Some(&alone.rheology));
    assert_eq!(record.warnings, alone.warnings);
    // The spec of a binary point is the binary builder's mixture, bit for bit.
    assert_eq!(
        point.spec().mixture.mixture::<2>().unwrap(),
        point.mixture::<2>().unwrap()
    );
}

#[test]
fn sizes_beyond_the_machine_are_refused_before_allocation() {
    let mut huge = tiny(Method::Md);
    if let MethodSettings::Md(s) = &mut huge.method {
        s.config.particles = 1_000_000_000_000;
    }
    match run_point(&huge, &PointControl::default()) {
        Err(Error::TooLarge { name, reason, .. }) => {
            assert_eq!(name, "particles");
            assert!(
                reason.contains("GiB") && reason.contains("available"),
                "{reason}"
            );
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
    let mut many = tiny(Method::Esmc);
    if let MethodSettings::Esmc(s) = &mut many.method {
        s.config.replicas = 1_000_000;
    }
    assert!(matches!(
        run_point(&many, &PointControl::default()),
        Err(Error::TooLarge {
            name: "replicas",
            ..
        })
    ));
    let mut windows = tiny(Method::Esmc);
    if let MethodSettings::Esmc(s) = &mut windows.method {
        s.run.windows = 1_000_000;
    }
    assert!(matches!(
        run_point(&windows, &PointControl::default()),
        Err(Error::TooLarge {
            name: "windows",
            ..
        })
    ));
}

#[test]
fn requests_and_reports_read_back_from_json() {
    for method in [Method::Esmc, Method::Md, Method::NavierStokes] {
        let report = run_point(&tiny(method), &PointControl::default()).unwrap();
        let text = serde_json::to_string(&report).unwrap();
        let back: PointReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back, report, "{text}");
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }
    // The one encoding of non-finite numbers.
    let e = Estimate {
        mean: f64::NAN,
        std_error: f64::INFINITY,
        samples: 1,
    };
    let text = serde_json::to_string(&e).unwrap();
    assert_eq!(text, r#"{"mean":"NaN","stderr":"inf","samples":1}"#);
    let back: Estimate = serde_json::from_str(&text).unwrap();
    assert!(back.mean.is_nan() && back.std_error == f64::INFINITY);
}

#[test]
fn any_number_of_species_runs_and_reports_every_fraction() {
    let mut point = paper_2d();
    point.mixture.species = vec![
        Species {
            mass: 1.0,
            diameter: 1.0,
            fraction: 0.3,
        },
        Species {
            mass: 0.5,
            diameter: 1.0,
            fraction: 0.3,
        },
        Species {
            mass: 0.25,
            diameter: 1.0,
            fraction: 0.4,
        },
    ];
    let mut request = tiny(Method::Esmc);
    request.point = point;
    let report = run_point(&request, &PointControl::default()).unwrap();
    let fractions = &report.rheology.temperature_fractions;
    assert_eq!(fractions.len(), 3);
    // x_i-weighted T_i/T sum to 1 exactly, whatever the noise.
    let sum: f64 = [0.3, 0.3, 0.4]
        .iter()
        .zip(fractions)
        .map(|(x, t)| x * t.mean)
        .sum();
    assert!((sum - 1.0).abs() < 1e-9, "{sum}");
}

#[test]
fn an_md_point_reports_its_box_and_its_start() {
    let report = run_point(&tiny(Method::Md), &PointControl::default()).unwrap();
    let d = report.diagnostics;
    assert!(d.clustering_index.is_some() && d.flow_index.is_some());
    let expected = granular_rheology::start::start_temperature(
        &paper_2d().mixture.mixture::<2>().unwrap(),
        1.0,
        1.0,
    )
    .unwrap()
    .0;
    assert_eq!(d.start_temperature, Some(expected));
    // Few effective samples in so short a run: said, with its code.
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.code == WarningCode::FewSamples),
        "{:?}",
        report.warnings
    );
}

#[test]
fn a_stop_before_the_run_reports_it_stopped_or_refuses_without_samples() {
    let control = PointControl::default();
    control.stop.stop();
    let mut request = tiny(Method::Esmc);
    if let MethodSettings::Esmc(s) = &mut request.method {
        s.run.warm_up = granular_rheology::RunLength::CollisionsPerParticle(0.0);
    }
    match run_point(&request, &control) {
        Ok(report) => assert!(report.stopped),
        Err(Error::TooFewSamples { .. }) => {}
        Err(e) => panic!("unexpected error {e}"),
    }
}

/// A sweep file written by version 0.1.0 (the hand-written JSON of that version): shard 0 of
/// 10 of the `sweep` example's Fig. 1 sweep, a Grad point and a quick ESMC point.
const OLD_FILE: &str = include_str!("data/fig1-shard-0-of-10-v0.1.0.jsonl");

#[test]
fn sweep_files_of_earlier_versions_still_resume() {
    let base = StatePoint::new(2)
        .packing_fraction(0.05)
        .restitution(0.9)
        .mole_fraction(0.5)
        .size_ratio(1.0);
    let sweep = Sweep::new(2006)
        .points([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0].map(|m| base.mass_ratio(m)))
        .method(MethodSpec::grad())
        .method(MethodSpec::esmc(EsmcSettings::quick()));
    let dir = std::env::temp_dir().join(format!("granular-rheology-old-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let files = SweepFiles::shard(&dir, "fig1", 0, 10);
    std::fs::write(&files.jsonl, OLD_FILE).unwrap();
    let summary = sweep
        .runner()
        .shard(0, 10)
        .progress_bar(false)
        .run(&files)
        .unwrap();
    assert_eq!((summary.tasks, summary.skipped, summary.written), (2, 2, 0));
    let records = granular_rheology::sweep::read_records(&files.jsonl).unwrap();
    assert_eq!(records.len(), 2);
    // The Grad point, rerun today, gives the numbers stored by the old version.
    let grad = &records[0];
    let task = sweep.task(grad.index).unwrap();
    let again = sweep.run_task(&task, &Default::default()).unwrap();
    assert!(again.same_result(grad), "{again:?}\n{grad:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stop_during_the_measurement_keeps_the_replicas_that_measured() {
    // More replicas than threads: a stop raised in the first replicas' measurement reaches
    // the last ones before or as they start, and they have nothing to give.
    let mut request = tiny(Method::Esmc);
    if let MethodSettings::Esmc(s) = &mut request.method {
        s.config.replicas = 16;
        s.run = RunSettings {
            require_steady: false,
            ..RunSettings::collisions(5.0, 200.0, 20)
        };
    }
    let control = PointControl::default();
    let stop = control.stop.clone();
    let control = PointControl {
        progress: Some(std::sync::Arc::new(
            move |p: &granular_rheology::Progress| {
                if p.stage == granular_rheology::Stage::Measure && p.fraction >= 0.3 {
                    stop.stop();
                }
            },
        )),
        ..control
    };
    let report = run_point(&request, &control).expect("the measured windows are kept");
    assert!(report.stopped);
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.code == WarningCode::Stopped)
    );
    let theta = report.rheology.reduced_temperature.unwrap();
    assert!(theta.mean > 0.0 && theta.samples >= 1, "{theta:?}");
}

#[test]
fn mixtures_read_back_through_their_builder() {
    use granular_rheology::DiscreteMixture;
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let text = serde_json::to_string(&mix).unwrap();
    assert_eq!(
        serde_json::from_str::<DiscreteMixture<3>>(&text).unwrap(),
        mix
    );
    // A file cannot hold what the builder refuses: a negative mass.
    let bad = text.replacen("\"masses\":[1.0", "\"masses\":[-1.0", 1);
    assert_ne!(bad, text);
    assert!(serde_json::from_str::<DiscreteMixture<3>>(&bad).is_err());
}

#[test]
fn the_theory_routes_are_their_library_functions_in_either_closure() {
    use granular_rheology::theory::{self, ChapmanEnskogReference, Closure};
    let mix = paper_2d().mixture.mixture::<2>().unwrap();
    let run = |method, closure| {
        let mut r = PointRequest::new(paper_2d(), method, Preset::Standard, 1);
        r.closure = closure;
        run_point(&r, &PointControl::default())
    };
    let eg = run(Method::EnskogGrad, None).unwrap();
    assert_eq!(
        eg.rheology,
        theory::enskog_grad_usf::<2>(&mix).unwrap().rheology()
    );
    assert_eq!(
        run(Method::EnskogGrad, Some(Closure::Maxwellian))
            .unwrap()
            .rheology,
        eg.rheology
    );
    // Navier–Stokes in the first-Sonine closure takes the Sonine cooling-state temperatures.
    let ns = run(Method::NavierStokes, Some(Closure::Sonine)).unwrap();
    let hcs = theory::cooling_state::<2>(&mix).unwrap().sonine.unwrap();
    let fractions: Vec<f64> = ns
        .rheology
        .temperature_fractions
        .iter()
        .map(|e| e.mean)
        .collect();
    assert_eq!(fractions, hcs.temperature_fractions);
    let direct = theory::navier_stokes_usf_closure::<2>(
        &mix,
        ChapmanEnskogReference::HomogeneousCooling,
        Closure::Sonine,
    )
    .unwrap();
    assert_eq!(ns.rheology, direct.rheology());
    for method in [Method::Grad, Method::EnskogGrad] {
        let e = run(method, Some(Closure::Sonine)).unwrap_err();
        assert!(matches!(e, Error::NotModelled { .. }), "{e}");
    }
}
