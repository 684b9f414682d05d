//! The solver contract as a user crate meets it: rules whose restitution is their own, the
//! collapse guard acting through the rule, one driver with one tolerance for both routes,
//! observers that see every window, and either route behind `Box<dyn Solver<D>>`.

use granular_rheology::prelude::*;
use granular_rheology::run::Stage;

fn dilute_binary<const D: usize>(alpha: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .mole_fraction(0.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

fn esmc_config(particles: usize) -> EsmcConfig {
    EsmcConfig {
        particles,
        replicas: 4,
        ..EsmcConfig::default()
    }
}

/// A mixture with α = 1 and a dissipative rule is a steady sheared state: the rule, not the
/// table, says whether collisions dissipate.
#[test]
fn a_dissipative_rule_on_an_elastic_table_reaches_a_steady_state() {
    let mix = dilute_binary::<2>(1.0, 0.05);
    let rule = Viscoelastic::new(0.1).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(60.0)
        .measure(60.0)
        .windows(6);
    let esmc = Esmc::builder(&mix)
        .rule(rule.clone())
        .config(esmc_config(2000))
        .run_replicas(&plan)
        .unwrap();
    let md_config = EdmdConfig {
        particles: 400,
        temperature: esmc.windows[0].temperature(),
        ..EdmdConfig::default()
    };
    let md = Edmd::builder(&mix)
        .rule(rule)
        .config(md_config)
        .build()
        .unwrap()
        .run(&plan, &mut ())
        .unwrap();
    for report in [&esmc, &md] {
        let balance = report.rheology.energy_balance.unwrap();
        assert!(
            (balance.mean - 1.0).abs() < 0.05 + 3.0 * balance.std_error,
            "{balance:?}"
        );
    }
    // And the elastic rule on the same table is refused before any work.
    let err = Esmc::builder(&mix)
        .config(esmc_config(2000))
        .build()
        .unwrap()
        .run(&plan, &mut ());
    assert!(
        matches!(err, Err(Error::NotSteady { time, .. }) if time == 0.0),
        "{err:?}"
    );
}

/// The viscoelastic rule in the dilute limit: MD against ESMC, as for constant α
/// (docs/validation.md): 2D, φ = 0.05, m1/m2 = 4. The tolerance is the 3 % finite-size and
/// Enskog allowance of the constant-α comparison plus three combined standard errors.
#[test]
fn viscoelastic_md_agrees_with_esmc_in_the_dilute_limit() {
    let mix = dilute_binary::<2>(1.0, 0.05);
    let rule = Viscoelastic::new(0.1).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(300.0)
        .windows(15);
    let mc = Esmc::builder(&mix)
        .rule(rule.clone())
        .config(esmc_config(5000))
        .run_replicas(&plan)
        .unwrap();
    let md_config = EdmdConfig {
        particles: 1000,
        seed: 7,
        temperature: mc.windows[0].temperature(),
        ..EdmdConfig::default()
    };
    let md = Edmd::builder(&mix)
        .rule(rule)
        .config(md_config)
        .build()
        .unwrap()
        .run(&plan, &mut ())
        .unwrap();
    let pick = |r: &RunReport<2>| {
        let r = &r.rheology;
        [
            ("mu", r.reduced_viscosity.unwrap()),
            ("theta", r.reduced_temperature.unwrap()),
            ("T1/T2", r.temperature_ratio),
        ]
    };
    for ((name, a), (_, b)) in pick(&md).into_iter().zip(pick(&mc)) {
        let diff = a.mean / b.mean - 1.0;
        let err = ((a.std_error / a.mean).powi(2) + (b.std_error / b.mean).powi(2)).sqrt();
        assert!(diff.abs() < 0.03 + 3.0 * err, "{name}: MD {a:?} ESMC {b:?}");
    }
}

/// The collapse guard makes a guarded contact elastic through the rule's own elastic
/// counterpart: with t_c longer than the run every collision after a particle's first is
/// guarded, and a freely cooling viscoelastic gas keeps nearly all its energy.
#[test]
fn the_collapse_guard_acts_on_a_velocity_dependent_rule() {
    let mix = dilute_binary::<3>(1.0, 0.1);
    let rule = Viscoelastic::new(0.3).unwrap();
    let cooled = |guard: Option<f64>| {
        let config = EdmdConfig {
            particles: 500,
            collapse_guard: guard,
            ..EdmdConfig::default()
        };
        let mut md = Edmd::builder(&mix)
            .rule(rule.clone())
            .shear(HomogeneousCooling)
            .config(config)
            .build()
            .unwrap();
        let t0 = md.temperature();
        let window = md
            .measure_window(RunLength::CollisionsPerParticle(20.0), &mut ())
            .unwrap();
        (
            md.temperature() / t0,
            md.event_counts().guarded_fraction(),
            window,
        )
    };
    let (free, none_guarded, _) = cooled(None);
    let (guarded, share, window) = cooled(Some(1e9));
    assert_eq!(none_guarded, 0.0);
    assert!(free < 0.5, "unguarded gas cooled to {free} of T0");
    // Only each particle's first collision (at most N/2 of 5000) may dissipate.
    assert!(share > 0.9, "guarded share {share}");
    assert!(guarded > 0.8, "guarded gas cooled to {guarded} of T0");
    assert!(window.cooling_power >= 0.0);
}

/// One tolerance, one place: a measurement that still holds a transient is refused by both
/// routes from the same plan.
#[test]
fn both_routes_refuse_a_measured_transient_with_the_plans_tolerance() {
    let mix = dilute_binary::<2>(0.7, 0.1);
    let plan = RunPlan::steady_state()
        .warm_up(0.0)
        .measure(10.0)
        .windows(5);
    let hot = 1e4;
    let esmc = Esmc::builder(&mix)
        .config(EsmcConfig {
            particles: 2000,
            initial_temperature: Some(hot),
            ..EsmcConfig::default()
        })
        .build()
        .unwrap()
        .run(&plan, &mut ());
    let md = Edmd::builder(&mix)
        .config(EdmdConfig {
            particles: 400,
            temperature: hot,
            ..EdmdConfig::default()
        })
        .build()
        .unwrap()
        .run(&plan, &mut ());
    assert!(matches!(esmc, Err(Error::NotSteady { .. })), "{esmc:?}");
    assert!(matches!(md, Err(Error::NotSteady { .. })), "{md:?}");
    // A loose enough tolerance accepts the same runs.
    let loose = plan.clone().steady_tolerance(1e9);
    assert!(
        Esmc::builder(&mix)
            .config(EsmcConfig {
                particles: 2000,
                initial_temperature: Some(hot),
                ..EsmcConfig::default()
            })
            .build()
            .unwrap()
            .run(&loose, &mut ())
            .is_ok()
    );
}

/// Counts the windows it is shown and keeps the last.
#[derive(Default)]
struct Windows {
    seen: Vec<WindowSample<2>>,
    snapshots: usize,
    collisions: u64,
}

impl Observer<2> for Windows {
    fn collision(&mut self, _record: &CollisionRecord<2>) {
        self.collisions += 1;
    }
    fn sample(&mut self, _snapshot: &Snapshot<'_, 2>) {
        self.snapshots += 1;
    }
    fn window(&mut self, window: &WindowSample<2>) {
        self.seen.push(window.clone());
    }
    fn wants_collisions(&self) -> bool {
        true
    }
}

#[test]
fn observers_see_every_window_in_both_routes_and_per_replica() {
    let mix = dilute_binary::<2>(0.8, 0.1);
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(20.0)
        .windows(5);
    let mut routes: Vec<Box<dyn Solver<2>>> = vec![
        Box::new(
            Esmc::builder(&mix)
                .config(EsmcConfig {
                    particles: 2000,
                    ..EsmcConfig::default()
                })
                .build()
                .unwrap(),
        ),
        Box::new(
            Edmd::builder(&mix)
                .config(EdmdConfig {
                    particles: 400,
                    temperature: 0.2,
                    ..EdmdConfig::default()
                })
                .build()
                .unwrap(),
        ),
    ];
    for solver in &mut routes {
        let mut observer = Windows::default();
        let report = solver.run(&plan, &mut observer).unwrap();
        assert_eq!(observer.seen, report.windows);
        assert_eq!(observer.snapshots, report.windows.len());
        // The observer sees the measured collisions only, not the warm-up's.
        let measured: f64 = report
            .windows
            .iter()
            .map(|w| w.collision_frequency * w.duration * solver.particles() as f64 / 2.0)
            .sum();
        assert!(
            (observer.collisions as f64 - measured).abs() < 0.5,
            "{measured}"
        );
        assert!(observer.collisions < report.counters.collisions);
    }
    let (report, observers) = Esmc::builder(&mix)
        .config(esmc_config(2000))
        .run_replicas_observed(&plan, |_| Windows::default())
        .unwrap();
    assert_eq!(observers.len(), 4);
    let seen: Vec<WindowSample<2>> = observers.into_iter().flat_map(|o| o.seen).collect();
    assert_eq!(seen, report.windows);
}

/// A hand-written loop over the contract: steps and windows without the driver.
#[test]
fn a_loop_over_dyn_solvers_measures_windows() {
    let mix = dilute_binary::<2>(0.8, 0.1);
    let mut solver: Box<dyn Solver<2>> = Box::new(
        Edmd::builder(&mix)
            .config(EdmdConfig {
                particles: 400,
                ..EdmdConfig::default()
            })
            .build()
            .unwrap(),
    );
    let start = solver.counters().collisions;
    let stats = solver.step().unwrap();
    assert!(stats.collisions >= 200, "{stats:?}");
    assert_eq!(solver.counters().collisions - start, stats.collisions);
    solver.open_window(Stage::Measure);
    let window = solver.close_window(Stage::Measure).unwrap().unwrap();
    assert_eq!(window.duration, 0.0);
    let window = solver
        .measure_window(RunLength::CollisionsPerParticle(5.0), &mut ())
        .unwrap();
    assert!(window.duration > 0.0 && window.temperature() > 0.0);
}

/// A steady MD state forks: clones continue exactly as the original, side by side in threads.
#[test]
fn md_states_fork_into_identical_runs() {
    fn clone_sync_send<T: Clone + Sync + Send>() {}
    clone_sync_send::<Edmd<2>>();
    clone_sync_send::<Edmd<3, Viscoelastic, HomogeneousCooling>>();
    let mix = dilute_binary::<2>(0.8, 0.2);
    let mut md = Edmd::builder(&mix)
        .config(EdmdConfig {
            particles: 500,
            temperature: 0.3,
            ..EdmdConfig::default()
        })
        .build()
        .unwrap();
    md.measure_window(RunLength::CollisionsPerParticle(10.0), &mut ())
        .unwrap();
    let forks = vec![md.clone(), md.clone()];
    let windows: Vec<WindowSample<2>> = std::thread::scope(|scope| {
        let handles: Vec<_> = forks
            .into_iter()
            .map(|mut fork| {
                scope.spawn(move || {
                    fork.measure_window(RunLength::CollisionsPerParticle(10.0), &mut ())
                        .unwrap()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let original = md
        .measure_window(RunLength::CollisionsPerParticle(10.0), &mut ())
        .unwrap();
    assert_eq!(windows[0], original);
    assert_eq!(windows[1], original);
}

/// The start temperature says when it has no estimate instead of leaving T = 1 in silence.
#[test]
fn the_start_temperature_says_when_it_has_no_estimate() {
    use granular_rheology::start::{StartTemperature, steady_temperature};
    // Elastic particles heat up without end under shear: no steady temperature.
    let elastic = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 0.3)
        .species(2.0, 1.0, 0.3)
        .species(4.0, 1.0, 0.4)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    match steady_temperature(&elastic, 1.0).unwrap() {
        StartTemperature::Unknown(why) => assert!(why.contains("restitution"), "{why}"),
        other => panic!("elastic particles have no steady temperature: {other:?}"),
    }
    let binary = dilute_binary::<3>(0.9, 0.1);
    let theta = granular_rheology::theory::navier_stokes_usf::<3>(&binary)
        .unwrap()
        .rheology()
        .reduced_temperature
        .unwrap()
        .mean;
    // T = θ m1 σ1² a² with m1 = σ1 = 1, a = 2.
    let t = steady_temperature(&binary, 2.0).unwrap().or(f64::NAN);
    assert!((t / (4.0 * theta) - 1.0).abs() < 1e-12, "{t} {theta}");
    assert!(steady_temperature(&binary, 0.0).is_err());
}

/// Continues a run from a copy of the solver and the progress taken at a checkpoint, and
/// checks that it gives the uninterrupted run's report.
fn resumes_exactly<S: Solver<2> + Clone>(mut solver: S, plan: &RunPlan) {
    use granular_rheology::solver::{RunProgress, run_with_checkpoints};
    let mut saved: Option<(S, RunProgress<2>)> = None;
    let full = run_with_checkpoints(&mut solver, plan, &mut (), None, &mut |s, p| {
        if p.windows_done == 3 {
            saved = Some((s.clone(), p.clone()));
        }
        Ok(())
    })
    .unwrap();
    let (mut restored, progress) = saved.expect("a checkpoint after window 3");
    let resumed =
        run_with_checkpoints(&mut restored, plan, &mut (), Some(progress), &mut |_, _| {
            Ok(())
        })
        .unwrap();
    assert_eq!(resumed.windows, full.windows);
    assert_eq!(resumed.rheology, full.rheology);
    assert_eq!(resumed.counters.collisions, full.counters.collisions);
    assert_eq!(resumed.counters.candidates, full.counters.candidates);
}

#[test]
fn runs_continue_from_a_checkpoint_as_if_uninterrupted() {
    let mix = dilute_binary::<2>(0.8, 0.2);
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(30.0)
        .windows(6);
    resumes_exactly(
        Esmc::builder(&mix)
            .config(EsmcConfig {
                particles: 2000,
                ..EsmcConfig::default()
            })
            .build()
            .unwrap(),
        &plan,
    );
    resumes_exactly(
        Edmd::builder(&mix)
            .config(EdmdConfig {
                particles: 500,
                temperature: 0.3,
                ..EdmdConfig::default()
            })
            .build()
            .unwrap(),
        &plan,
    );
    let cooling = plan.clone().require_steady(false);
    resumes_exactly(
        Edmd::builder(&mix)
            .shear(HomogeneousCooling)
            .config(EdmdConfig {
                particles: 500,
                ..EdmdConfig::default()
            })
            .build()
            .unwrap(),
        &cooling,
    );
}

/// The smooth rule with a spin that counts its particle's collisions: each collision adds ẑ
/// to both spins. It exercises the solvers' spin storage, not rough physics.
#[derive(Debug, Clone)]
struct CountingSpins;

impl EnskogCollision for CountingSpins {
    const SPIN: bool = true;
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        SmoothInelastic.collide(pair, v1, v2, n, gn)
    }
    fn restitution(&self, pair: &PairParams, _gn: f64) -> f64 {
        pair.alpha
    }
    fn is_elastic(&self, pair: &PairParams) -> bool {
        pair.alpha == 1.0
    }
    fn collide_with_spin<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        spins: [granular_rheology::Spin; 2],
        n: VecD<D>,
        gn: f64,
        _shift: VecD<D>,
    ) -> granular_rheology::collision::SpinOutcome<D>
    where
        Dim<D>: Dimension,
    {
        let z = granular_rheology::Spin::Z;
        granular_rheology::collision::SpinOutcome::spinless(
            self.collide(pair, v1, v2, n, gn),
            [spins[0] + z, spins[1] + z],
        )
    }
}

/// Collisions of each particle, by the numbers the solver reports.
struct PerParticle(Vec<f64>);

impl Observer<2> for PerParticle {
    fn collision(&mut self, record: &CollisionRecord<2>) {
        self.0[record.k] += 1.0;
        self.0[record.l] += 1.0;
    }
    fn wants_collisions(&self) -> bool {
        true
    }
}

/// Solvers keep a spin per particle only for a rule that has them, and keep it with its
/// particle: through MD's renumbering of the storage too.
#[test]
fn spins_are_stored_only_where_the_rule_has_them_and_follow_their_particles() {
    let mix = dilute_binary::<2>(0.8, 0.2);
    let length = RunLength::CollisionsPerParticle(10.0);
    let config = EsmcConfig {
        particles: 2000,
        ..EsmcConfig::default()
    };
    let smooth = Esmc::builder(&mix).config(config).build().unwrap();
    let mut spinning = Esmc::builder(&mix)
        .rule(CountingSpins)
        .config(config)
        .build()
        .unwrap();
    assert!(smooth.spins().is_empty());
    assert!(spinning.memory_per_particle() > smooth.memory_per_particle());
    let mut counts = PerParticle(vec![0.0; 2000]);
    spinning.measure_window(length, &mut counts).unwrap();
    let spins: Vec<f64> = spinning.spins().iter().map(|w| w.z).collect();
    assert_eq!(spins, counts.0);

    let md_config = EdmdConfig {
        particles: 1000,
        temperature: 0.3,
        ..EdmdConfig::default()
    };
    let smooth = Edmd::builder(&mix)
        .config(md_config.clone())
        .build()
        .unwrap();
    let mut spinning = Edmd::builder(&mix)
        .rule(CountingSpins)
        .config(md_config)
        .build()
        .unwrap();
    assert!(smooth.spins().is_empty());
    assert!(spinning.memory_bytes() > smooth.memory_bytes());
    // Renumber the storage by position every collision per particle.
    spinning.set_reorder_interval(Some(1.0)).unwrap();
    let mut counts = PerParticle(vec![0.0; 1000]);
    spinning.measure_window(length, &mut counts).unwrap();
    let spins: Vec<f64> = spinning.spins().iter().map(|w| w.z).collect();
    assert!(counts.0.iter().sum::<f64>() > 9000.0);
    assert_eq!(spins, counts.0);
}

/// A stop flag raised inside the last window cuts it short, so the run is a stopped one in
/// both routes: a sweep must not record its truncated last window as a finished point.
#[test]
fn a_stop_inside_the_last_window_marks_the_run_stopped() {
    /// Raises the stop flag after `after` measured collisions.
    struct StopAfter {
        seen: usize,
        after: usize,
        stop: StopFlag,
    }
    impl<const D: usize> Observer<D> for StopAfter
    where
        Dim<D>: Dimension,
    {
        fn collision(&mut self, _record: &CollisionRecord<D>) {
            self.seen += 1;
            if self.seen == self.after {
                self.stop.stop();
            }
        }
        fn wants_collisions(&self) -> bool {
            true
        }
    }
    let mix = dilute_binary::<2>(0.9, 0.1);
    let run = |solver: &mut dyn Solver<2>, particles: usize| {
        let stop = StopFlag::new();
        let plan = RunPlan::steady_state()
            .warm_up(5.0)
            .measure(40.0)
            .windows(4)
            .require_steady(false)
            .stop_flag(stop.clone());
        // 40 collisions per particle are 20 N collisions; stop halfway through window 4.
        let mut observer = StopAfter {
            seen: 0,
            after: 35 * particles / 2,
            stop,
        };
        solver.run(&plan, &mut observer).unwrap()
    };
    let mut esmc = Esmc::builder(&mix)
        .config(EsmcConfig {
            particles: 2000,
            ..EsmcConfig::default()
        })
        .build()
        .unwrap();
    let report = run(&mut esmc, 2000);
    assert!(
        report.stopped,
        "ESMC: the cut last window counted as finished"
    );
    let mut md = Edmd::builder(&mix)
        .config(EdmdConfig {
            particles: 500,
            ..EdmdConfig::default()
        })
        .build()
        .unwrap();
    let report = run(&mut md, 500);
    assert!(
        report.stopped,
        "MD: the cut last window counted as finished"
    );
}
