//! ESMC in the Boltzmann limit (χ = 1, no contact shift: plain DSMC in the Lagrangian frame)
//! against two independent references for dilute sheared mixtures:
//! - the homogeneous DSMC of the reference script tabulated in theory-boltzmann-grad.md §8
//!   (N = 2e4, two seeds that agree to 0.6 % in a*, 0.3 % in P*_xy and 1.1 % in θ), which
//!   solves the same Boltzmann equation exactly up to statistics;
//! - the Grad solution of the theory module, which the same notes find accurate to 1–2 % in
//!   a*, 0.4–0.7 % in T1/T2 and 2–4 % in θ at α = 0.9 in 2D.

use granular_rheology::prelude::*;
use granular_rheology::theory;

struct Dilute {
    theta: Estimate,
    ratio: Estimate,
    /// a* = a/ν, ν = n σ_12^(d−1) [2T(m1+m2)/(m1 m2)]^(1/2), the notes' unit.
    a_star: f64,
    /// P_xy/(nT) = −μ/Π (p = nT in the Boltzmann limit).
    pxy: f64,
}

fn dilute_run<const D: usize>(
    mass_ratio: f64,
    alpha: f64,
    phi: f64,
    particles: usize,
    warm: f64,
    measure: f64,
) -> Dilute
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::binary()
        .mass_ratio(mass_ratio)
        .restitution(alpha)
        .packing_fraction(phi)
        .boltzmann()
        .build()
        .unwrap();
    let config = EsmcConfig {
        particles,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let plan = RunPlan::steady_state()
        .warm_up(warm)
        .measure(measure)
        .windows(10);
    let report = Esmc::<D>::run_replicas(
        &mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
    let r = report.rheology;
    let mu = r.reduced_viscosity.unwrap().mean;
    let pi = r.reduced_pressure.unwrap().mean;
    Dilute {
        theta: r.reduced_temperature.unwrap(),
        ratio: r.temperature_ratio,
        a_star: r.reduced_shear_rate.mean / (2.0 * (1.0 + mass_ratio)).sqrt(),
        pxy: -mu / pi,
    }
}

fn close(x: f64, reference: f64, relative: f64) -> bool {
    (x / reference - 1.0).abs() < relative
}

#[test]
fn dilute_esmc_matches_reference_dsmc_and_grad_in_2d() {
    let run = dilute_run::<2>(4.0, 0.9, 0.05, 4000, 100.0, 60.0);
    let theta_se = run.theta.relative_error();
    let ratio_se = run.ratio.relative_error();
    // Reference DSMC: a* 0.5044, T1/T2 1.2435, P*_xy −0.3075, θ 96.97.
    assert!(
        close(run.theta.mean, 96.97, 0.011 + 3.0 * theta_se),
        "theta {}",
        run.theta
    );
    assert!(
        close(run.ratio.mean, 1.2435, 0.004 + 3.0 * ratio_se),
        "T1/T2 {}",
        run.ratio
    );
    assert!(
        close(run.a_star, 0.5044, 0.006 + 1.5 * theta_se),
        "a* {}",
        run.a_star
    );
    assert!(close(run.pxy, -0.3075, 0.015), "P*_xy {}", run.pxy);
    // Grad: overestimates θ by 2–4 % and T1/T2 by 0.4–0.7 %.
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.05)
        .boltzmann()
        .build()
        .unwrap();
    let grad = theory::dilute_grad::<2>(&mix).unwrap().rheology();
    let grad_theta = grad.reduced_temperature.unwrap().mean;
    let excess = grad_theta / run.theta.mean - 1.0;
    assert!(
        excess > 0.0 && excess < 0.05,
        "Grad theta {grad_theta} vs {}",
        run.theta
    );
    // Grad's accuracy plus three of the run's standard errors (about 0.4 % each here): the
    // mean alone can miss a 1 % band by chance.
    let ratio_excess = grad.temperature_ratio.mean / run.ratio.mean - 1.0;
    assert!(
        ratio_excess.abs() < 0.01 + 3.0 * ratio_se,
        "Grad T1/T2 {} vs {}",
        grad.temperature_ratio,
        run.ratio
    );
}

/// The whole reference table (theory-boltzmann-grad.md §8), at larger N and longer runs.
#[test]
#[ignore = "long: about a minute on two cores"]
fn dilute_esmc_matches_the_reference_dsmc_table() {
    let rows_2d = [
        (1.0, 0.9, 0.5862, 1.0006, -0.2924, 179.5),
        (4.0, 0.9, 0.5044, 1.2435, -0.3075, 96.97),
        (10.0, 0.9, 0.3730, 1.7191, -0.3293, 80.63),
        (1.0, 0.75, 0.9925, 0.9997, -0.4126, 62.62),
        (4.0, 0.75, 0.8129, 1.6004, -0.4188, 37.34),
        (10.0, 0.75, 0.5372, 2.8518, -0.4263, 38.86),
    ];
    for (mass_ratio, alpha, a_star, ratio, pxy, theta) in rows_2d {
        let run = dilute_run::<2>(mass_ratio, alpha, 0.05, 20_000, 150.0, 200.0);
        println!(
            "2D m1/m2 = {mass_ratio}, alpha = {alpha}: a* {:.4} ({a_star}), T1/T2 {} ({ratio}), P*xy {:.4} ({pxy}), theta {} ({theta})",
            run.a_star, run.ratio, run.pxy, run.theta
        );
        assert!(close(run.theta.mean, theta, 0.015), "theta");
        assert!(close(run.ratio.mean, ratio, 0.006), "T1/T2");
        assert!(close(run.a_star, a_star, 0.008), "a*");
        assert!(close(run.pxy, pxy, 0.015), "P*_xy");
    }
    let rows_3d = [
        (4.0, 0.5, 1.9478, 2.2268, -0.5607, 0.7226),
        (4.0, 0.7, 1.5225, 1.7412, -0.5053, 1.183),
        (4.0, 0.9, 0.8819, 1.2491, -0.3474, 3.525),
    ];
    for (mass_ratio, alpha, a_star, ratio, pxy, theta) in rows_3d {
        let run = dilute_run::<3>(mass_ratio, alpha, 0.1, 20_000, 150.0, 200.0);
        println!(
            "3D m1/m2 = {mass_ratio}, alpha = {alpha}: a* {:.4} ({a_star}), T1/T2 {} ({ratio}), P*xy {:.4} ({pxy}), theta {} ({theta})",
            run.a_star, run.ratio, run.pxy, run.theta
        );
        assert!(close(run.theta.mean, theta, 0.015), "theta");
        assert!(close(run.ratio.mean, ratio, 0.006), "T1/T2");
        assert!(close(run.a_star, a_star, 0.008), "a*");
        assert!(close(run.pxy, pxy, 0.015), "P*_xy");
    }
}
