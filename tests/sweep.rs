//! Sweeps: files, resume, interruption, shards and merge, fingerprints and seeds.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use granular_rheology::sweep::{
    EsmcSettings, MethodSpec, RunSettings, StatePoint, Sweep, SweepFiles, SweepRecord, merge,
    read_records,
};
use granular_rheology::{Error, EsmcConfig, StopFlag};

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "granular-rheology-sweep-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A very small ESMC: 200 particles, 2 replicas, 10 + 20 collisions per particle.
fn tiny_esmc() -> EsmcSettings {
    EsmcSettings {
        config: EsmcConfig {
            particles: 200,
            replicas: 2,
            ..EsmcConfig::default()
        },
        run: RunSettings {
            require_steady: false,
            ..RunSettings::collisions(10.0, 20.0, 4)
        },
    }
}

/// Four points (three sheared, one cooling; 2D and 3D) by Grad, Navier–Stokes and ESMC.
fn tiny_sweep(seed: u64) -> Sweep {
    let base = StatePoint::new(2).packing_fraction(0.05).restitution(0.9);
    Sweep::new(seed)
        .points([1.0, 4.0].map(|m| base.mass_ratio(m)))
        .point(StatePoint::new(3).mass_ratio(2.0).packing_fraction(0.1))
        .point(base.mass_ratio(2.0).shear_rate(0.0))
        .method(MethodSpec::grad())
        .method(MethodSpec::navier_stokes())
        .method(MethodSpec::esmc(tiny_esmc()))
}

fn sorted(mut records: Vec<SweepRecord>) -> Vec<SweepRecord> {
    records.sort_by_key(|r| r.index);
    records
}

/// Same records, ignoring order and wall-clock times.
fn assert_same_records(a: Vec<SweepRecord>, b: Vec<SweepRecord>) {
    let (a, b) = (sorted(a), sorted(b));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(x.same_result(y), "records differ:\n{x:?}\n{y:?}");
    }
}

fn lines(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count()
}

#[test]
fn writes_one_row_per_point_and_a_rerun_skips_them() {
    let dir = scratch("files");
    let sweep = tiny_sweep(7);
    let files = SweepFiles::in_dir(dir.join("nested"), "tiny");
    let summary = sweep.runner().progress_bar(false).run(&files).unwrap();
    assert_eq!(summary.tasks, 12);
    assert_eq!(summary.written, 12);
    assert_eq!(summary.failed, 0, "{summary}");
    assert!(summary.is_complete());
    assert_eq!(lines(&files.jsonl), 12);
    assert_eq!(lines(&files.csv), 13, "header and 12 rows");

    let columns = SweepRecord::csv_header().len();
    let mut csv = csv::Reader::from_path(&files.csv).unwrap();
    assert_eq!(csv.headers().unwrap().len(), columns);
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 12);
    assert!(rows.iter().all(|row| row.len() == columns));

    let records = read_records(&files.jsonl).unwrap();
    let fingerprint = sweep.fingerprint();
    assert!(records.iter().all(|r| r.fingerprint == fingerprint));
    let mut keys: Vec<&str> = records.iter().map(|r| r.key.as_str()).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 12);
    for r in &records {
        let rheology = r.rheology.as_ref().expect("every tiny point succeeds");
        // The cooling state has no reduced viscosity; sheared points do.
        assert_eq!(
            rheology.reduced_viscosity.is_some(),
            r.point.shear_rate != 0.0
        );
        assert_eq!(r.cost.is_some(), r.label == "esmc");
        // The line parses back to the same record.
        let again = SweepRecord::from_json(&r.to_json(), "memory", 1).unwrap();
        assert_eq!(again.to_json(), r.to_json());
    }

    let before = (
        std::fs::read(&files.jsonl).unwrap(),
        std::fs::read(&files.csv).unwrap(),
    );
    let done = Arc::new(AtomicUsize::new(0));
    let counter = done.clone();
    let summary = sweep
        .runner()
        .progress_bar(false)
        .on_record(move |_| {
            counter.fetch_add(1, Ordering::Relaxed);
        })
        .run(&files)
        .unwrap();
    assert_eq!(summary.skipped, 12);
    assert_eq!(summary.written, 0);
    assert_eq!(done.load(Ordering::Relaxed), 0, "no point ran again");
    let after = (
        std::fs::read(&files.jsonl).unwrap(),
        std::fs::read(&files.csv).unwrap(),
    );
    assert!(before == after, "a finished sweep's files are unchanged");
}

#[test]
fn an_interrupted_sweep_resumes_to_the_uninterrupted_result() {
    let dir = scratch("resume");
    let sweep = tiny_sweep(11);
    let whole = SweepFiles::in_dir(&dir, "whole");
    sweep.runner().progress_bar(false).run(&whole).unwrap();

    let parts = SweepFiles::in_dir(&dir, "parts");
    let stop = StopFlag::new();
    let flag = stop.clone();
    let summary = sweep
        .runner()
        .threads(1)
        .progress_bar(false)
        .stop_flag(stop)
        .on_record(move |_| flag.stop())
        .run(&parts)
        .unwrap();
    assert_eq!(summary.written, 1);
    assert_eq!(summary.remaining, 11);
    assert!(!summary.is_complete());
    assert_eq!(lines(&parts.jsonl), 1);

    // A killed job can leave half a line: it is dropped and its point runs again.
    let mut text = std::fs::read_to_string(&parts.jsonl).unwrap();
    text.push_str("{\"fingerprint\": \"half a li");
    std::fs::write(&parts.jsonl, text).unwrap();

    let summary = sweep.runner().progress_bar(false).run(&parts).unwrap();
    assert_eq!(summary.skipped, 1);
    assert_eq!(summary.written, 11);
    assert!(summary.is_complete());
    assert_eq!(lines(&parts.csv), 13);
    assert_same_records(
        read_records(&whole.jsonl).unwrap(),
        read_records(&parts.jsonl).unwrap(),
    );

    // In parallel, stopped while other simulations run: those are discarded, not failed.
    let parallel = SweepFiles::in_dir(&dir, "parallel");
    let stop = StopFlag::new();
    let flag = stop.clone();
    let summary = sweep
        .runner()
        .threads(3)
        .progress_bar(false)
        .stop_flag(stop)
        .on_record(move |r| {
            if r.label == "esmc" {
                flag.stop()
            }
        })
        .run(&parallel)
        .unwrap();
    assert_eq!(summary.failed, 0, "{summary}");
    assert!(summary.written >= 1);
    let summary = sweep.runner().progress_bar(false).run(&parallel).unwrap();
    assert!(summary.is_complete() && summary.failed == 0, "{summary}");
    assert_same_records(
        read_records(&whole.jsonl).unwrap(),
        read_records(&parallel.jsonl).unwrap(),
    );
}

#[test]
fn merged_shards_equal_the_unsharded_sweep() {
    let dir = scratch("shards");
    let sweep = tiny_sweep(13);
    let whole = SweepFiles::in_dir(&dir, "whole");
    sweep.runner().progress_bar(false).run(&whole).unwrap();

    let mut shard_files = Vec::new();
    for k in 0..2 {
        let files = SweepFiles::shard(&dir, "tiny", k, 2);
        let runner = sweep.runner().progress_bar(false).shard(k, 2);
        assert!(runner.tasks().iter().all(|t| t.index % 2 == k));
        let summary = runner.run(&files).unwrap();
        assert_eq!(summary.written, 6);
        shard_files.push(files.jsonl);
    }
    let merged = SweepFiles::in_dir(&dir, "merged");
    let summary = merge(&shard_files, &merged).unwrap();
    assert_eq!(summary.records, 12);
    assert_eq!(summary.duplicates, 0);
    assert_eq!(summary.fingerprint, sweep.fingerprint());
    let records = read_records(&merged.jsonl).unwrap();
    assert!(records.windows(2).all(|w| w[0].index < w[1].index));
    assert!(sweep.pending(&records).is_empty());
    assert_same_records(read_records(&whole.jsonl).unwrap(), records);
    assert_eq!(lines(&merged.csv), 13);

    // Merging a shard with the whole sweep keeps one record per point.
    let summary = merge(&[&shard_files[0], &whole.jsonl], &merged).unwrap();
    assert_eq!((summary.records, summary.duplicates), (12, 6));
    // A shard index outside 0..n is refused.
    let err = sweep.runner().shard(2, 2).run(&merged).unwrap_err();
    assert!(matches!(err, Error::InvalidSweep { .. }), "{err}");
}

#[test]
fn files_of_another_sweep_are_refused() {
    let dir = scratch("foreign");
    let ours = Sweep::new(1)
        .point(StatePoint::new(2).packing_fraction(0.05))
        .method(MethodSpec::grad());
    let theirs = Sweep::new(2)
        .point(StatePoint::new(2).packing_fraction(0.05))
        .method(MethodSpec::grad());
    assert_ne!(ours.fingerprint(), theirs.fingerprint());
    let a = SweepFiles::in_dir(&dir, "ours");
    let b = SweepFiles::in_dir(&dir, "theirs");
    ours.runner().progress_bar(false).run(&a).unwrap();
    theirs.runner().progress_bar(false).run(&b).unwrap();

    let err = merge(&[&a.jsonl, &b.jsonl], &SweepFiles::in_dir(&dir, "mixed")).unwrap_err();
    match &err {
        Error::SweepMismatch {
            path,
            expected,
            found,
        } => {
            assert!(path.ends_with("theirs.jsonl"));
            assert_eq!(expected, &ours.fingerprint());
            assert_eq!(found, &theirs.fingerprint());
        }
        other => panic!("expected SweepMismatch, got {other}"),
    }
    assert!(err.to_string().contains("belongs to sweep"));
    // A sweep merges only its own files, even when all inputs agree among themselves.
    let mine = SweepFiles::in_dir(&dir, "mine");
    let err = ours.merge(&[&b.jsonl], &mine).unwrap_err();
    assert!(matches!(err, Error::SweepMismatch { .. }), "{err}");
    assert!(!mine.jsonl.exists());
    assert_eq!(ours.merge(&[&a.jsonl], &mine).unwrap().records, 1);
    // Resuming into the other sweep's file is refused too, and leaves it alone.
    let before = std::fs::read(&b.jsonl).unwrap();
    let err = ours.runner().progress_bar(false).run(&b).unwrap_err();
    assert!(matches!(err, Error::SweepMismatch { .. }));
    assert_eq!(std::fs::read(&b.jsonl).unwrap(), before);
    // A line that is not a record is an I/O error naming the line.
    std::fs::write(&a.jsonl, "not json\n").unwrap();
    let err = read_records(&a.jsonl).unwrap_err();
    assert!(matches!(&err, Error::Io { message, .. } if message.contains("line 1")));
}

#[test]
fn seeds_and_fingerprints_are_stable() {
    let sweep = tiny_sweep(2006);
    let tasks = sweep.tasks();
    // Method-major order: all points of the first method, then the next.
    assert_eq!(tasks[1].point_index, 1);
    assert_eq!(tasks[4].method_index, 1);
    let key = &tasks[0].key;
    assert_eq!(
        key,
        "grad|d=2|phi=0.05|alpha=0.9/0.9/0.9|m1/m2=1.0|s1/s2=1.0|x1=0.5|a=1.0|enskog"
    );
    // Pinned values: a change here (of the hash, the key format, or of a default setting the
    // tiny sweep inherits) invalidates every sweep file written so far.
    assert_eq!(sweep.task_seed(key), 0x4bdd_2a5b_ee6a_8e74);
    assert_eq!(sweep.fingerprint(), "1ed5df47e753c2bd6f6b3a6f497c64d0");
    let mut seeds: Vec<u64> = tasks.iter().map(|t| t.seed).collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), tasks.len(), "every task has its own seed");

    // A point keeps its seed when the sweep around it changes, so it can be rerun alone.
    let alone = Sweep::new(2006)
        .point(sweep.points[1])
        .method(MethodSpec::esmc(tiny_esmc()));
    let task = alone.task(0).unwrap();
    let original = tasks.iter().find(|t| t.key == task.key).unwrap();
    assert_eq!(task.seed, original.seed);
    let stop = StopFlag::new();
    let a = alone.run_task(&task, &stop).unwrap();
    let b = sweep.run_task(original, &stop).unwrap();
    assert_eq!(
        a.rheology, b.rheology,
        "same point, same seed, same numbers"
    );
    assert_ne!(Sweep::new(2007).task_seed(key), sweep.task_seed(key));

    // Any setting changes the fingerprint.
    let mut other = tiny_esmc();
    other.config.particles += 1;
    let changed = Sweep {
        methods: vec![
            MethodSpec::grad(),
            MethodSpec::navier_stokes(),
            MethodSpec::esmc(other),
        ],
        ..sweep.clone()
    };
    assert_ne!(changed.fingerprint(), sweep.fingerprint());
}

#[test]
fn inconsistent_sweeps_are_refused() {
    let p = StatePoint::new(2);
    let twice = Sweep::new(1).point(p).point(p).method(MethodSpec::grad());
    assert!(matches!(twice.validate(), Err(Error::InvalidSweep { .. })));
    let labels = Sweep::new(1)
        .point(p)
        .method(MethodSpec::grad())
        .method(MethodSpec::grad());
    assert!(matches!(labels.validate(), Err(Error::InvalidSweep { .. })));
    let relabelled = Sweep::new(1)
        .point(p)
        .method(MethodSpec::grad())
        .method(MethodSpec::grad().label("grad-again"));
    assert!(relabelled.validate().is_ok());
    let four = Sweep::new(1)
        .point(StatePoint::new(4))
        .method(MethodSpec::grad());
    assert!(matches!(four.validate(), Err(Error::OutOfRange { .. })));
    assert!(Sweep::new(1).validate().is_err());

    // A point outside the mixture builder's range is a failed record, not an abort.
    let dir = scratch("invalid");
    let bad = Sweep::new(1)
        .point(p.packing_fraction(-0.1))
        .method(MethodSpec::grad());
    let files = SweepFiles::in_dir(&dir, "bad");
    let summary = bad.runner().progress_bar(false).run(&files).unwrap();
    assert_eq!((summary.written, summary.failed), (1, 1));
    let records = read_records(&files.jsonl).unwrap();
    assert!(records[0].rheology.is_none());
    assert!(records[0].error.as_ref().unwrap().contains("out of range"));
}

#[test]
fn md_points_run_and_reproduce() {
    use granular_rheology::EdmdConfig;
    use granular_rheology::sweep::MdSettings;
    let md = MdSettings {
        config: EdmdConfig {
            particles: 200,
            ..EdmdConfig::default()
        },
        run: RunSettings {
            require_steady: false,
            ..RunSettings::collisions(10.0, 20.0, 4)
        },
        steady_start: true,
    };
    let sweep = Sweep::new(3)
        .point(StatePoint::new(2).packing_fraction(0.1).mass_ratio(2.0))
        .method(MethodSpec::md(md));
    let task = sweep.task(0).unwrap();
    let stop = StopFlag::new();
    let a = sweep.run_task(&task, &stop).unwrap();
    let b = sweep.run_task(&task, &stop).unwrap();
    assert!(a.error.is_none(), "{:?}", a.error);
    assert!(a.same_result(&b));
    assert!(a.cost.unwrap().collisions > 0);
}

/// Free cooling is estimated from windows scaled to one temperature, where earlier releases
/// took raw windows and biased the reduced cooling rate by large factors. A sweep holding a
/// freely cooling task must not resume from such files, while sheared sweeps (the figures'
/// caches) and rescaled cooling keep their fingerprints. The pinned values were computed by
/// the release before the change.
#[test]
fn free_cooling_sweeps_do_not_resume_raw_window_files() {
    use granular_rheology::Preset;
    use granular_rheology::esmc::TemperatureControl;
    use granular_rheology::sweep::{MdSettings, MethodSettings};
    // Started at the configured temperature, as every MD sweep did before the steady start.
    let md = MethodSpec {
        label: "md".into(),
        settings: MethodSettings::Md(MdSettings {
            steady_start: false,
            ..MdSettings::preset(Preset::Quick)
        }),
    };
    let sheared = StatePoint::new(2).packing_fraction(0.1);
    let cooling = sheared.shear_rate(0.0);
    let md_sheared = Sweep::new(2006).point(sheared).method(md.clone());
    let md_cooling = Sweep::new(2006).point(cooling).method(md);
    let free = EsmcSettings {
        config: EsmcConfig {
            temperature_control: TemperatureControl::Free,
            ..tiny_esmc().config
        },
        ..tiny_esmc()
    };
    let esmc_free = Sweep::new(2006)
        .point(cooling)
        .method(MethodSpec::esmc(free));
    let esmc_free_sheared = Sweep::new(2006)
        .point(sheared)
        .method(MethodSpec::esmc(free));
    assert_eq!(md_sheared.fingerprint(), "a69203476e14e025006b28fd22baf1c4");
    assert_eq!(
        esmc_free_sheared.fingerprint(),
        "1d2952a923b2e91f4c4b7e2036572b55"
    );
    assert_ne!(md_cooling.fingerprint(), "95827aae23e9cec2fcd2e5398a1f800f");
    assert_ne!(esmc_free.fingerprint(), "ab8e2ba88ede32ae5034bd6cbb00229a");
}

/// One state point and seed give one answer: an MD sweep point starts where the `rheology`
/// driver starts, at the shared start temperature, and its files do not mix with those of
/// sweeps that started at T = 1.
#[test]
fn md_sweep_points_start_at_the_shared_start_temperature() {
    use granular_rheology::prelude::*;
    use granular_rheology::start::start_temperature;
    use granular_rheology::sweep::MdSettings;
    let settings = MdSettings {
        config: EdmdConfig {
            particles: 200,
            ..EdmdConfig::default()
        },
        run: RunSettings {
            require_steady: false,
            ..RunSettings::collisions(5.0, 10.0, 2)
        },
        steady_start: true,
    };
    let point = StatePoint::new(2)
        .packing_fraction(0.1)
        .mass_ratio(2.0)
        .restitution(0.95);
    let sweep = Sweep::new(3)
        .point(point)
        .method(MethodSpec::md(settings.clone()));
    let task = sweep.task(0).unwrap();
    let record = sweep.run_task(&task, &StopFlag::new()).unwrap();
    let by_sweep = record.rheology.expect("the point ran");

    // The same point by hand, through the library, at the shared start temperature.
    let mix = point.mixture::<2>().unwrap();
    let (t, note) = start_temperature(&mix, 1.0, 1.0).unwrap();
    assert!(note.is_none());
    // At alpha = 0.95 the steady temperature is far from 1, so the start matters.
    assert!(t > 5.0, "steady estimate {t}");
    let config = EdmdConfig {
        seed: task.seed,
        temperature: t,
        ..settings.config.clone()
    };
    let plan = settings.run.plan(StopFlag::new());
    let by_hand = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config)
        .unwrap()
        .run(&plan, &mut ())
        .unwrap()
        .rheology;
    let theta = |r: &granular_rheology::observe::Rheology| r.reduced_temperature.unwrap().mean;
    assert_eq!(theta(&by_sweep), theta(&by_hand));
    let mu = |r: &granular_rheology::observe::Rheology| r.reduced_viscosity.unwrap().mean;
    assert_eq!(mu(&by_sweep), mu(&by_hand));

    let from_one = Sweep::new(3)
        .point(point)
        .method(MethodSpec::md(MdSettings {
            steady_start: false,
            ..settings
        }));
    assert_ne!(sweep.fingerprint(), from_one.fingerprint());
}
