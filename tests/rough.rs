//! Rough particles in both simulation routes: the smooth limit of the rough rule, and the
//! equipartition that perfectly rough elastic particles reach.

use granular_rheology::Spin;
use granular_rheology::collision::RoughInelastic;
use granular_rheology::prelude::*;

fn binary<const D: usize>(alpha: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

/// The shared fields of a rough run's rheology, the rough-only ones emptied.
fn shared(mut r: Rheology) -> Rheology {
    assert!(!r.rotational_temperature_ratios.is_empty());
    r.rotational_temperature_ratios.clear();
    r.mean_spins.clear();
    r
}

fn plan() -> RunPlan {
    RunPlan::steady_state()
        .warm_up(10.0)
        .measure(20.0)
        .windows(4)
        .require_steady(false)
}

/// β = −1 everywhere is the smooth rule: spins are stored and drawn but never touched, and
/// every shared observable is the smooth run's, bit for bit, in both routes.
#[test]
fn smooth_rough_runs_are_the_smooth_runs_bit_for_bit() {
    let config = EsmcConfig {
        particles: 2000,
        replicas: 2,
        ..EsmcConfig::default()
    };
    let mix = binary::<2>(0.9, 0.2);
    let smooth = Esmc::builder(&mix)
        .config(config)
        .run_replicas(&plan())
        .unwrap();
    let rough = Esmc::builder(&mix)
        .rule(RoughInelastic::new(&mix))
        .config(config)
        .run_replicas(&plan())
        .unwrap();
    assert_eq!(shared(rough.rheology), smooth.rheology);

    let mix = binary::<3>(0.8, 0.1);
    let smooth = Esmc::builder(&mix)
        .shear(HomogeneousCooling)
        .config(config)
        .run_replicas(&plan())
        .unwrap();
    let rough = Esmc::builder(&mix)
        .rule(RoughInelastic::new(&mix))
        .shear(HomogeneousCooling)
        .config(config)
        .run_replicas(&plan())
        .unwrap();
    assert_eq!(shared(rough.rheology), smooth.rheology);

    let md = EdmdConfig {
        particles: 500,
        ..EdmdConfig::default()
    };
    let mix = binary::<2>(0.9, 0.2);
    let smooth = Edmd::builder(&mix)
        .config(md.clone())
        .build()
        .unwrap()
        .run(&plan(), &mut ())
        .unwrap();
    let rough = Edmd::builder(&mix)
        .rule(RoughInelastic::new(&mix))
        .config(md)
        .build()
        .unwrap()
        .run(&plan(), &mut ())
        .unwrap();
    assert_eq!(shared(rough.rheology), smooth.rheology);
}

/// T_rot,i/T_i of one measured window, per species.
fn ratios<const D: usize>(w: &WindowSample<D>) -> Vec<f64> {
    let spin = w.spin.as_ref().unwrap();
    (0..w.partial_temperatures.len())
        .map(|i| spin.rotational_temperature(i) / w.partial_temperatures[i])
        .collect()
}

/// Perfectly rough elastic particles (α = 1, β = 1) started without spin share their energy
/// equally between every degree of freedom: T_rot,i = T_i for both species, in both routes,
/// with the total energy conserved. Tolerance 3 %: the window averages 1000 particles of
/// each species over 30 collision times, whose relative scatter in T_rot is below 1 %.
#[test]
fn perfectly_rough_elastic_particles_reach_equipartition() {
    fn check<const D: usize>(solver: &mut dyn Solver<D>, label: &str)
    where
        Dim<D>: Dimension,
    {
        solver
            .measure_window(RunLength::CollisionsPerParticle(20.0), &mut ())
            .unwrap();
        let w = solver
            .measure_window(RunLength::CollisionsPerParticle(30.0), &mut ())
            .unwrap();
        for r in ratios(&w) {
            assert!((r - 1.0).abs() < 0.03, "{label}: T_rot/T_tr = {r}");
        }
    }
    fn zero_spin_start<const D: usize>() -> (
        Esmc<D, RoughInelastic, HomogeneousCooling>,
        Edmd<D, RoughInelastic, HomogeneousCooling>,
    )
    where
        Dim<D>: Dimension,
    {
        let mix = binary::<D>(1.0, 0.1);
        let rule = RoughInelastic::new(&mix).beta(1.0).unwrap();
        let mut esmc = Esmc::builder(&mix)
            .rule(rule.clone())
            .shear(HomogeneousCooling)
            .config(EsmcConfig {
                particles: 2000,
                ..EsmcConfig::default()
            })
            .build()
            .unwrap();
        let mut md = Edmd::builder(&mix)
            .rule(rule)
            .shear(HomogeneousCooling)
            .config(EdmdConfig {
                particles: 2000,
                ..EdmdConfig::default()
            })
            .build()
            .unwrap();
        esmc.set_spins(&vec![Spin::ZERO; 2000]).unwrap();
        md.set_spins(&vec![Spin::ZERO; 2000]).unwrap();
        (esmc, md)
    }
    let (mut esmc, mut md) = zero_spin_start::<2>();
    let t0 = Solver::temperature(&md);
    check::<2>(&mut esmc, "ESMC 2D");
    check::<2>(&mut md, "MD 2D");
    // Energy moved from translation into rotation: d T_tr = d_rot T_rot at equipartition.
    let t = Solver::temperature(&md);
    assert!(
        (t / t0 - 2.0 / 3.0).abs() < 0.03,
        "MD 2D: T_tr fell by {}",
        t / t0
    );
    let (mut esmc, mut md) = zero_spin_start::<3>();
    check::<3>(&mut esmc, "ESMC 3D");
    check::<3>(&mut md, "MD 3D");
}

/// A user's observer sees the spins in each snapshot, in the order of the velocities, and
/// can form the rotational temperature itself: its 20 end-of-window values agree with the
/// solvers' time averages over the windows within 5 %, against a scatter of about 2.6 % per
/// snapshot of 1000 spheres (0.6 % for the mean of 20).
#[test]
fn observers_see_the_spins_in_every_snapshot() {
    #[derive(Default)]
    struct RotationalEnergy {
        samples: Vec<f64>,
        windows: Vec<f64>,
        inertia: f64,
    }
    impl<const D: usize> Observer<D> for RotationalEnergy
    where
        Dim<D>: Dimension,
    {
        fn sample(&mut self, snapshot: &Snapshot<'_, D>) {
            let spins = snapshot.spins.expect("a rough run's snapshot has spins");
            assert_eq!(spins.len(), snapshot.velocities.len());
            let n = spins.len() as f64;
            let dof = if D == 2 { 1.0 } else { 3.0 };
            let mean = spins.iter().copied().sum::<Spin>() / n;
            let square = spins.iter().map(|w| w.length_squared()).sum::<f64>() / n;
            self.samples
                .push(self.inertia * (square - mean.length_squared()) / dof);
        }
        fn window(&mut self, window: &WindowSample<D>) {
            let spin = window
                .spin
                .as_ref()
                .expect("a rough run's window has spins");
            self.windows.push(spin.rotational_temperature(0));
        }
    }
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(0.9)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let rule = RoughInelastic::new(&mix).beta(0.5).unwrap();
    let mut observer = RotationalEnergy {
        inertia: rule.moment_of_inertia(0),
        ..Default::default()
    };
    let mut md = Edmd::builder(&mix)
        .rule(rule.clone())
        .config(EdmdConfig {
            particles: 1000,
            ..EdmdConfig::default()
        })
        .build()
        .unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(40.0)
        .windows(20)
        .require_steady(false);
    md.run(&plan, &mut observer).unwrap();
    assert_eq!(observer.samples.len(), 20);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (sampled, averaged) = (mean(&observer.samples), mean(&observer.windows));
    assert!(
        (sampled / averaged - 1.0).abs() < 0.05,
        "{sampled} against {averaged}"
    );
    let smooth = Edmd::builder(&mix).build().unwrap();
    assert!(smooth.snapshot().spins.is_none());
}
