//! Rough particles under shear: event-driven MD against ESMC, and the mean spin against half
//! the vorticity. The long comparisons are ignored: run them with
//! `cargo test --release -j 1 --test rough_validation -- --ignored --nocapture --test-threads 1`;
//! their numbers are recorded in docs/validation.md ("Rough particles").

use granular_rheology::collision::RoughInelastic;
use granular_rheology::prelude::*;
use granular_rheology::{Estimate, RunReport};

/// The paper's equimolar binary (m1/m2 = 4, equal sizes) with tangential restitution `beta`.
fn rough_binary<const D: usize>(
    phi: f64,
    alpha: f64,
    beta: f64,
) -> (DiscreteMixture<D>, RoughInelastic)
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap();
    let rule = RoughInelastic::new(&mix).beta(beta).unwrap();
    (mix, rule)
}

fn plan(warm_up: f64, measure: f64) -> RunPlan {
    RunPlan::steady_state()
        .warm_up(warm_up)
        .measure(measure)
        .windows(20)
}

fn esmc<const D: usize>(
    mix: &DiscreteMixture<D>,
    rule: &RoughInelastic,
    particles: usize,
    plan: &RunPlan,
) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    Esmc::builder(mix)
        .rule(rule.clone())
        .config(EsmcConfig {
            particles,
            replicas: 4,
            ..EsmcConfig::default()
        })
        .run_replicas(plan)
        .unwrap()
}

fn md<const D: usize>(
    mix: &DiscreteMixture<D>,
    rule: &RoughInelastic,
    particles: usize,
    plan: &RunPlan,
) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    let config = EdmdConfig {
        particles,
        seed: 7,
        temperature: granular_rheology::start::start_temperature(mix, 1.0, 1.0)
            .unwrap()
            .0,
        ..EdmdConfig::default()
    };
    Edmd::builder(mix)
        .rule(rule.clone())
        .config(config)
        .build()
        .unwrap()
        .run(plan, &mut ())
        .unwrap()
}

/// The compared quantities: Π, μ, T1/T2, θ, T_rot,i/T_i and the mean spins over −a/2.
fn quantities<const D: usize>(r: &RunReport<D>) -> Vec<(String, Estimate)>
where
    Dim<D>: Dimension,
{
    let h = &r.rheology;
    let mut out = vec![
        ("Pi".to_string(), h.reduced_pressure.unwrap()),
        ("mu".to_string(), h.reduced_viscosity.unwrap()),
        ("T1/T2".to_string(), h.temperature_ratio),
        ("theta".to_string(), h.reduced_temperature.unwrap()),
    ];
    for (i, e) in h.rotational_temperature_ratios.iter().enumerate() {
        out.push((format!("Trot{}/T{}", i + 1, i + 1), *e));
    }
    let half_vorticity = -0.5 * h.shear_rate;
    for (i, e) in h.mean_spins.iter().enumerate() {
        let scaled = Estimate {
            mean: e.mean / half_vorticity,
            std_error: e.std_error / half_vorticity.abs(),
            ..*e
        };
        out.push((format!("w{}/(-a/2)", i + 1), scaled));
    }
    out
}

/// Prints `a` against `b` and returns, per quantity, the name, a/b − 1 and its combined error.
fn compare<const D: usize>(
    label: &str,
    a: &RunReport<D>,
    b: &RunReport<D>,
) -> Vec<(String, f64, f64)>
where
    Dim<D>: Dimension,
{
    println!("{label}");
    quantities(a)
        .into_iter()
        .zip(quantities(b))
        .map(|((name, x), (_, y))| {
            let diff = x.mean / y.mean - 1.0;
            let err = ((x.std_error / x.mean).powi(2) + (y.std_error / y.mean).powi(2)).sqrt();
            println!(
                "  {name:12} MD {:.5} ± {:.5}  ESMC {:.5} ± {:.5}  MD/ESMC − 1 = {:+.4} ± {:.4}",
                x.mean, x.std_error, y.mean, y.std_error, diff, err
            );
            (name, diff, err)
        })
        .collect()
}

/// Dilute rough shear flow (φ = 0.05, α = 0.9): MD and ESMC agree within 3 % (plus three
/// combined standard errors) in Π, μ, T1/T2, θ and T_rot,i/T_i, for disks and spheres, at
/// β = 1 and β = 0.9. At β = 0.5 the tangential dissipation makes the state as dissipative as
/// the smooth one at α = 0.75, where MD lies 4–5 % above ESMC already for smooth particles
/// (docs/validation.md): that case is printed, not asserted. The MD boxes are small (500
/// disks, 1000 spheres) because larger dilute sheared boxes hold the onset of clustering.
/// The mean spins are printed against −a/2.
#[test]
#[ignore = "long: rough MD against ESMC in dilute shear flow"]
fn dilute_rough_shear_md_agrees_with_esmc() {
    fn case<const D: usize>(beta: f64, particles: usize, assert: bool)
    where
        Dim<D>: Dimension,
    {
        let (mix, rule) = rough_binary::<D>(0.05, 0.9, beta);
        let mc = esmc(&mix, &rule, 20_000, &plan(150.0, 300.0));
        let dynamics = md(&mix, &rule, particles, &plan(150.0, 3000.0));
        let label = format!("{D}D phi = 0.05, alpha = 0.9, beta = {beta}, MD N = {particles}");
        for (name, d, e) in compare(&label, &dynamics, &mc) {
            if assert && !name.starts_with('w') {
                assert!(
                    d.abs() < 0.03 + 3.0 * e,
                    "{label}: {name} differs by {d} ± {e}"
                );
            }
        }
    }
    for (beta, assert) in [(1.0, true), (0.9, true), (0.5, false)] {
        case::<2>(beta, 500, assert);
        case::<3>(beta, 1000, assert);
    }
}

/// The paper's 2D state φ = 0.2, α = 0.9 made rough (β = 0.5): the gap between MD and ESMC,
/// reported, not asserted; and the mean spins against −a/2, where the contact shift couples
/// spin and flow.
#[test]
#[ignore = "long: rough MD against ESMC at the paper's 2D phi = 0.2"]
fn dense_rough_shear_gap_is_reported() {
    let (mix, rule) = rough_binary::<2>(0.2, 0.9, 0.5);
    let mc = esmc(&mix, &rule, 20_000, &plan(150.0, 300.0));
    let dynamics = md(&mix, &rule, 2_000, &plan(150.0, 1500.0));
    compare("2D phi = 0.2, alpha = 0.9, beta = 0.5", &dynamics, &mc);
}

/// Fast: in dense rough shear flow (2D, φ = 0.2, α = 0.9, β = 0.5) ESMC's mean spin is
/// near half the vorticity, −a/2, and its steady energy balance closes with the component
/// P_yx that does the work. Tolerances: ±15 % in the spin and ±5 % in the balance, against
/// the run's standard errors of about 3 % and 1 %.
#[test]
fn dense_rough_shear_spins_at_half_the_vorticity() {
    let (mix, rule) = rough_binary::<2>(0.2, 0.9, 0.5);
    let report = esmc(&mix, &rule, 4_000, &plan(60.0, 60.0));
    let r = &report.rheology;
    for w in &r.mean_spins {
        let ratio = w.mean / (-0.5 * r.shear_rate);
        assert!(
            (ratio - 1.0).abs() < 0.15,
            "mean spin {w} is {ratio} of -a/2"
        );
    }
    let balance = r.energy_balance.unwrap();
    assert!(
        (balance.mean - 1.0).abs() < 0.05,
        "energy balance {balance}"
    );
}

/// The Boltzmann limit has no contact shift, so the vorticity does not set the mean spin:
/// the mean spins stay small, far from −a/2, while the Enskog run at the same φ = 0.05
/// spins at about −a/2. Printed for docs/validation.md and asserted loosely: below a fifth
/// of a/2, against about one with the shift.
#[test]
#[ignore = "long: the mean spin in the Boltzmann limit"]
fn boltzmann_limit_leaves_the_mean_spin_free() {
    fn case<const D: usize>()
    where
        Dim<D>: Dimension,
    {
        let (mix, rule) = rough_binary::<D>(0.05, 0.9, 0.5);
        let plan = plan(100.0, 300.0);
        for (label, mix) in [("Enskog", mix.clone()), ("Boltzmann", mix.to_dilute())] {
            let r = esmc(&mix, &rule, 20_000, &plan).rheology;
            let spins: Vec<String> = r.mean_spins.iter().map(|e| e.to_string()).collect();
            println!("{D}D {label}: mean spins {spins:?} (a = {})", r.shear_rate);
            if label == "Boltzmann" {
                for w in &r.mean_spins {
                    assert!(w.mean.abs() < 0.1 * r.shear_rate, "{D}D: {w}");
                }
            }
        }
    }
    case::<2>();
    case::<3>();
}
