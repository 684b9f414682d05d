//! Validation of the event-driven solver against ESMC and closed forms (all ignored: run with
//! `cargo test --release -j 1 --test edmd_validation -- --ignored --nocapture --test-threads 1`).
//! The numbers are recorded in docs/validation.md ("Event-driven MD").

use granular_rheology::edmd::{Edmd, EdmdConfig};
use granular_rheology::esmc::{Esmc, EsmcConfig};
use granular_rheology::prelude::*;
use granular_rheology::{Estimate, EventKind, RunLength, RunReport};

fn config(particles: usize, seed: u64) -> EdmdConfig {
    EdmdConfig {
        particles,
        seed,
        ..EdmdConfig::default()
    }
}

/// The equimolar binary of the paper: equal sizes, m1/m2 given, all α equal.
fn paper_mixture<const D: usize>(phi: f64, alpha: f64, mass_ratio: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(mass_ratio)
        .mole_fraction(0.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

fn esmc<const D: usize>(mix: &DiscreteMixture<D>) -> RunReport<D>
where
    Dim<D>: Dimension,
{
    Esmc::<D>::run_replicas(
        mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        EsmcConfig {
            particles: 20_000,
            replicas: 4,
            ..EsmcConfig::default()
        },
        &RunPlan::steady_state()
            .warm_up(150.0)
            .measure(200.0)
            .windows(20),
    )
    .unwrap()
}

fn md<const D: usize>(
    mix: &DiscreteMixture<D>,
    particles: usize,
    measure: f64,
) -> (RunReport<D>, granular_rheology::edmd::Homogeneity)
where
    Dim<D>: Dimension,
{
    let mut md =
        Edmd::<D>::new(mix, UniformShear::new(1.0).unwrap(), config(particles, 7)).unwrap();
    let report = md
        .run(
            &RunPlan::steady_state()
                .warm_up(150.0)
                .measure(measure)
                .windows(20),
            &mut (),
        )
        .unwrap();
    md.check_state().unwrap();
    (report, md.homogeneity())
}

fn quantities<const D: usize>(r: &RunReport<D>) -> [(&'static str, Estimate); 4]
where
    Dim<D>: Dimension,
{
    let r = &r.rheology;
    [
        ("Pi", r.reduced_pressure.unwrap()),
        ("mu", r.reduced_viscosity.unwrap()),
        ("T1/T2", r.temperature_ratio),
        ("theta", r.reduced_temperature.unwrap()),
    ]
}

/// Prints MD against ESMC and returns the relative differences (MD/ESMC − 1) and their
/// combined relative errors.
fn compare<const D: usize>(label: &str, md: &RunReport<D>, mc: &RunReport<D>) -> Vec<(f64, f64)>
where
    Dim<D>: Dimension,
{
    let mut out = Vec::new();
    println!(
        "{label}: a* (MD) = {}, a* (ESMC) = {}",
        md.rheology.reduced_shear_rate, mc.rheology.reduced_shear_rate
    );
    for ((name, a), (_, b)) in quantities(md).into_iter().zip(quantities(mc)) {
        let diff = a.mean / b.mean - 1.0;
        let err = ((a.std_error / a.mean).powi(2) + (b.std_error / b.mean).powi(2)).sqrt();
        println!(
            "  {name:6} MD {:.5} ± {:.5}  ESMC {:.5} ± {:.5}  MD/ESMC − 1 = {:+.4} ± {:.4}",
            a.mean, a.std_error, b.mean, b.std_error, diff, err
        );
        out.push((diff, err));
    }
    out
}

fn print_homogeneity(label: &str, h: &granular_rheology::edmd::Homogeneity) {
    println!(
        "  {label}: fitted a = {:.4}, density deviation = {:.3}, clustering index = {:.3} ({} snapshots)",
        h.fitted_shear_rate, h.density_deviation, h.clustering_index, h.snapshots
    );
}

#[test]
#[ignore = "long: MD against ESMC in the dilute binary"]
fn dilute_binary_usf_agrees_with_esmc() {
    let mix = paper_mixture::<2>(0.05, 0.9, 4.0);
    let mc = esmc(&mix);
    for n in [500usize, 2_000, 8_000] {
        let (r, h) = md(&mix, n, 1000.0);
        let diffs = compare(&format!("2D phi=0.05 alpha=0.9 m1/m2=4 N={n}"), &r, &mc);
        print_homogeneity("MD", &h);
        if n == 2_000 {
            for (d, e) in diffs {
                assert!(d.abs() < 0.03 + 3.0 * e, "difference {d} ± {e}");
            }
        }
    }
}

#[test]
#[ignore = "long: the paper's 2D state phi = 0.2"]
fn paper_2d_phi02_md_against_esmc() {
    for alpha in [0.9, 0.75] {
        let mix = paper_mixture::<2>(0.2, alpha, 4.0);
        let mc = esmc(&mix);
        for n in [1_000usize, 2_000, 8_000] {
            let (r, h) = md(&mix, n, 1000.0);
            compare(&format!("2D phi=0.2 alpha={alpha} m1/m2=4 N={n}"), &r, &mc);
            print_homogeneity("MD", &h);
        }
    }
}

#[test]
#[ignore = "long: the paper's 3D state phi = 0.1, alpha = 0.7"]
fn paper_3d_phi01_md_against_esmc() {
    let mix = paper_mixture::<3>(0.1, 0.7, 4.0);
    let mc = esmc(&mix);
    // N = 8000 is unstable: a dilute band forms and the temperature drifts up.
    for n in [1_000usize, 2_000, 8_000] {
        let (r, h) = md(&mix, n, 1000.0);
        compare(&format!("3D phi=0.1 alpha=0.7 m1/m2=4 N={n}"), &r, &mc);
        print_homogeneity("MD", &h);
    }
}

/// Z = p/(nT) of an elastic fluid against 1 + (S_d/(2d)) n Σ_ij x_i x_j σ_ij^d χ_ij.
fn equation_of_state<const D: usize>(mix: &DiscreteMixture<D>, particles: usize) -> (f64, f64, f64)
where
    Dim<D>: Dimension,
{
    let s = mix.species();
    let mut sum = 0.0;
    for i in 0..s {
        for j in 0..s {
            let sigma = 0.5 * (mix.diameter(i) + mix.diameter(j));
            sum += mix.mole_fraction(i)
                * mix.mole_fraction(j)
                * sigma.powi(D as i32)
                * mix.contact_value(i, j);
        }
    }
    let prefactor = if D == 2 {
        core::f64::consts::FRAC_PI_2
    } else {
        2.0 * core::f64::consts::PI / 3.0
    };
    let expected = 1.0 + prefactor * mix.number_density() * sum;
    let mut md = Edmd::<D, _, _>::new(mix, HomogeneousCooling, config(particles, 5)).unwrap();
    let report = md
        .run(
            &RunPlan::steady_state()
                .warm_up(50.0)
                .measure(1000.0)
                .windows(20),
            &mut (),
        )
        .unwrap();
    let z = report.rheology.compressibility;
    (z.mean, z.std_error, expected)
}

#[test]
#[ignore = "long: elastic equations of state to 1 %"]
fn elastic_equations_of_state() {
    let mono = |d: usize, phi: f64| (d, phi, 1.0);
    for (d, phi, size_ratio) in [
        mono(2, 0.2),
        mono(2, 0.4),
        mono(3, 0.2),
        mono(3, 0.3),
        (2, 0.3, 1.5),
        (3, 0.3, 1.5),
    ] {
        let (z, se, e) = if d == 2 {
            let mix = DiscreteMixture::<2>::binary()
                .size_ratio(size_ratio)
                .packing_fraction(phi)
                .build()
                .unwrap();
            equation_of_state::<2>(&mix, 4_000)
        } else {
            let mix = DiscreteMixture::<3>::binary()
                .size_ratio(size_ratio)
                .packing_fraction(phi)
                .build()
                .unwrap();
            equation_of_state::<3>(&mix, 4_000)
        };
        println!(
            "d = {d}, phi = {phi}, sigma1/sigma2 = {size_ratio}: Z = {z:.5} ± {se:.5}, contact-value form {e:.5}, relative difference {:+.4}",
            z / e - 1.0
        );
        assert!((z / e - 1.0).abs() < 0.01 + 3.0 * se / e);
    }
}

#[test]
#[ignore = "long: conservation over a million collisions"]
fn conservation_over_a_million_collisions() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(3.0)
        .size_ratio(1.4)
        .packing_fraction(0.3)
        .build()
        .unwrap();
    let mut md = Edmd::<3, _, _>::new(&mix, HomogeneousCooling, config(2_000, 11)).unwrap();
    let (p0, e0) = (md.momentum(), md.kinetic_energy());
    let scale: f64 = (2.0 * e0 * 2_000.0).sqrt();
    let mut done = 0u64;
    while done < 1_000_000 {
        if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
            done += 1;
        }
    }
    let (p1, e1) = (md.momentum(), md.kinetic_energy());
    println!(
        "3D elastic binary, N = 2000, 1e6 collisions: |dP|/sqrt(2 E N) = {:.2e}, |dE|/E = {:.2e}",
        (p1 - p0).length() / scale,
        (e1 / e0 - 1.0).abs()
    );
    assert!((p1 - p0).length() < 1e-10 * scale);
    assert!((e1 / e0 - 1.0).abs() < 1e-10);
    md.check_state().unwrap();
    // Under shear Σ m v_y is untouched by the boundaries and conserved by collisions.
    let mix = paper_mixture::<2>(0.2, 0.8, 4.0);
    let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config(4_000, 3)).unwrap();
    let py0 = md.momentum()[1];
    let mut done = 0u64;
    while done < 1_000_000 {
        if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
            done += 1;
        }
    }
    let py1 = md.momentum()[1];
    let scale = (2.0 * md.kinetic_energy() * 4_000.0).sqrt();
    println!(
        "2D sheared alpha = 0.8, N = 4000, 1e6 collisions: |dP_y|/sqrt(2 E N) = {:.2e}",
        (py1 - py0).abs() / scale
    );
    assert!((py1 - py0).abs() < 1e-10 * scale);
    md.check_state().unwrap();
}

/// Haff's law T(t) = T0/(1 + ζ0 √T0 t/2)² and ζ/ν = (1 − α²)/d, with the clustering index
/// recorded per window.
fn haff<const D: usize>(phi: f64, alpha: f64, particles: usize, windows: usize)
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap();
    let chi = mix.contact_value(0, 0);
    let n = mix.number_density();
    let mean_relative_speed = if D == 2 {
        core::f64::consts::PI.sqrt()
    } else {
        4.0 / core::f64::consts::PI.sqrt()
    };
    let nu = chi * n * Dim::<D>::hemisphere_moment(1) * mean_relative_speed;
    let zeta0 = (1.0 - alpha * alpha) * nu / D as f64;
    let mut md = Edmd::<D, _, _>::new(&mix, HomogeneousCooling, config(particles, 9)).unwrap();
    md.measure_window(RunLength::CollisionsPerParticle(5.0), &mut ())
        .unwrap();
    let t0 = md.temperature();
    let start = md.time();
    let c0 = md.event_counts().collisions;
    println!(
        "{D}D HCS phi = {phi}, alpha = {alpha}, N = {particles}, L = {:.1}:",
        md.box_lengths()[0]
    );
    for _ in 0..windows {
        // T falls by exp(−(ζ/ν) c) over c collisions per particle: ζ/ν is measured over a short
        // window, where the ratio of window averages is unbiased.
        md.measure_window(RunLength::CollisionsPerParticle(18.0), &mut ())
            .unwrap();
        let w = md
            .measure_window(RunLength::CollisionsPerParticle(2.0), &mut ())
            .unwrap();
        let tau = md.time() - start;
        let haff = t0 / (1.0 + 0.5 * zeta0 * t0.sqrt() * tau).powi(2);
        md.reset_homogeneity();
        md.record_homogeneity();
        let h = md.homogeneity();
        println!(
            "  collisions/particle {:6.0}: T/T_Haff − 1 = {:+.4}, zeta/nu = {:.4} (expected {:.4}), clustering index {:.2}, density deviation {:.2}",
            2.0 * (md.event_counts().collisions - c0) as f64 / particles as f64,
            md.temperature() / haff - 1.0,
            w.cooling_rate() / w.collision_frequency,
            (1.0 - alpha * alpha) / D as f64,
            h.clustering_index,
            h.density_deviation,
        );
    }
    md.check_state().unwrap();
}

#[test]
#[ignore = "long: Haff's law and the onset of clustering"]
fn haff_law_and_clustering_onset() {
    haff::<2>(0.05, 0.9, 2_000, 5);
    haff::<3>(0.05, 0.9, 2_000, 5);
    // A larger dilute system: the clustering instability sets in.
    haff::<2>(0.05, 0.9, 40_000, 25);
}

#[test]
#[ignore = "long: shear banding in a large strongly inelastic 3D box"]
fn shear_banding_in_a_large_3d_box() {
    let mix = paper_mixture::<3>(0.1, 0.7, 4.0);
    for sliding in [true, false] {
        let config = EdmdConfig {
            sliding_cells: sliding,
            ..config(8_000, 7)
        };
        let mut md = Edmd::<3>::new(&mix, UniformShear::new(1.0).unwrap(), config).unwrap();
        println!("3D phi=0.1 alpha=0.7 m1/m2=4 N=8000 sliding={sliding}:");
        // The band must show: in the density profile, or as a run that is not steady.
        let mut flagged = false;
        for block in 1..=8 {
            let plan = RunPlan::steady_state()
                .warm_up(0.0)
                .measure(100.0)
                .windows(5);
            let r = match md.run(&plan, &mut ()) {
                Ok(r) => r,
                Err(Error::NotSteady { .. }) => {
                    println!("  {:4} coll./particle: not steady", 100 * block);
                    flagged = true;
                    break;
                }
                Err(e) => panic!("{e}"),
            };
            md.reset_homogeneity();
            md.record_homogeneity();
            let h = md.homogeneity();
            let (lo, hi) = h
                .density
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
            println!(
                "  {:4} coll./particle: theta = {:.3}, energy balance = {}, density deviation = {:.2}, bin densities {lo:.3}–{hi:.3}",
                100 * block,
                r.rheology.reduced_temperature.unwrap().mean,
                r.rheology.energy_balance.unwrap(),
                h.density_deviation,
            );
            flagged |= h.density_deviation > 1.3;
        }
        assert!(flagged, "sliding = {sliding}: the band went unnoticed");
        md.check_state().unwrap();
    }
}

/// 80 independent MD runs of the paper's 2D state (N = 2000, 100 + 400 collisions per
/// particle in 40 windows): the scatter of their means matches the errors they report
/// within three times the ratio's own uncertainty (1/√158 ≈ 0.080), and few of them lie
/// beyond two error bars. Before the Γ-method, the windows taken as independent gave
/// errors 1.2–1.9 times too small here.
#[test]
#[ignore = "long: 80 runs"]
fn single_run_error_bars_are_calibrated() {
    use granular_rheology::observe::calibration;
    use rayon::prelude::*;
    let mix = paper_mixture::<2>(0.2, 0.9, 4.0);
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(400.0)
        .windows(40);
    let reports: Vec<[(&str, Estimate); 6]> = (1..=80u64)
        .into_par_iter()
        .map(|seed| {
            let start = granular_rheology::start::steady_temperature(&mix, 1.0).unwrap();
            let config = EdmdConfig {
                temperature: start.or(1.0),
                ..config(2000, seed)
            };
            let shear = UniformShear::new(1.0).unwrap();
            let r = Edmd::<2>::new(&mix, shear, config)
                .unwrap()
                .run(&plan, &mut ())
                .unwrap()
                .rheology;
            [
                ("mu", r.reduced_viscosity.unwrap()),
                ("theta", r.reduced_temperature.unwrap()),
                ("pi", r.reduced_pressure.unwrap()),
                ("t1_t2", r.temperature_ratio),
                ("p_over_nt", r.compressibility),
                ("zeta", r.reduced_cooling_rate),
            ]
        })
        .collect();
    for index in 0..6 {
        let name = reports[0][index].0;
        let estimates: Vec<Estimate> = reports.iter().map(|r| r[index].1).collect();
        let c = calibration(&estimates).unwrap();
        println!("{name}: {c}");
        assert!(c.agrees(3.0), "{name}: {c:?}");
        assert!(c.beyond_two < 0.15, "{name}: {c:?}");
    }
}
