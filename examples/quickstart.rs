//! Quick start: the paper's 2D state (φ = 0.2, m1/m2 = 4, α = 0.9, x1 = 1/2, equal sizes):
//! its contact values, densities and mean free path, then its steady shear rheology by the
//! three routes — a small ESMC, a small event-driven MD and kinetic theory — side by side.
//!
//! ```text
//! cargo run --release --example quickstart
//! ```

use std::time::Instant;

use granular_rheology::prelude::*;
use granular_rheology::{Edmd, EdmdConfig, theory};

fn main() -> Result<()> {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.0)
        .mole_fraction(0.5)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()?;
    describe(&mix);

    let shear = UniformShear::new(1.0)?;
    let plan = RunPlan::steady_state()
        .warm_up(100.0)
        .measure(100.0)
        .windows(20);

    let started = Instant::now();
    let esmc_config = EsmcConfig {
        particles: 10_000,
        replicas: 4,
        ..EsmcConfig::default()
    };
    let esmc = Esmc::<2>::run_replicas(&mix, shear, SmoothInelastic, esmc_config, &plan)?;
    let esmc_seconds = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let md_config = EdmdConfig {
        particles: 2000,
        ..EdmdConfig::default()
    };
    let md = Edmd::<2>::new(&mix, shear, md_config)?.run(&plan, &mut ())?;
    let md_seconds = started.elapsed().as_secs_f64();

    let eg = theory::enskog_grad_usf::<2>(&mix)?.rheology();
    let ns = theory::navier_stokes_usf::<2>(&mix)?.rheology();
    let grad = theory::dilute_grad::<2>(&mix.to_dilute())?.rheology();

    println!();
    println!("steady uniform shear flow, reduced units of species 1 (Eqs. (13)-(15)):");
    println!(
        "{:>8} {:>24} {:>24} {:>12} {:>14} {:>14}",
        "",
        "ESMC (N = 1e4, 4 rep.)",
        "MD (N = 2000)",
        "Enskog-Grad",
        "Navier-Stokes",
        "Grad (dilute)"
    );
    let row = |name: &str, pick: &dyn Fn(&Rheology) -> Estimate| {
        println!(
            "{:>8} {:>24} {:>24} {:>12.5} {:>14.5} {:>14.5}",
            name,
            pick(&esmc.rheology).to_string(),
            pick(&md.rheology).to_string(),
            pick(&eg).mean,
            pick(&ns).mean,
            pick(&grad).mean
        );
    };
    row("mu", &|r| r.reduced_viscosity.unwrap());
    row("theta", &|r| r.reduced_temperature.unwrap());
    row("Pi", &|r| r.reduced_pressure.unwrap());
    row("T1/T2", &|r| r.temperature_ratio);
    row("p/(nT)", &|r| r.compressibility);
    println!();
    println!(
        "cost: ESMC {:.2} s ({:.2e} collisions/s, acceptance {:.2}), MD {:.2} s ({:.2e} collisions/s)",
        esmc_seconds,
        esmc.counters.collisions as f64 / esmc_seconds,
        esmc.counters.acceptance_ratio(),
        md_seconds,
        md.counters.collisions as f64 / md_seconds
    );
    println!(
        "Enskog-Grad solves the Enskog equation that ESMC samples; the Grad column is the \
         Boltzmann limit at the same density. The paper reports ESMC and MD within 5-7 % at this \
         state; docs/validation.md compares the routes."
    );
    Ok(())
}

fn describe<const D: usize>(mix: &DiscreteMixture<D>)
where
    Dim<D>: Dimension,
{
    println!(
        "{}-component mixture of {} (d = {D}), packing fraction phi = {:.4}, n = {:.6}",
        mix.species(),
        Dim::<D>::PARTICLE,
        mix.packing_fraction(),
        mix.number_density()
    );
    println!();
    println!(
        "{:>8} {:>10} {:>10} {:>8} {:>12} {:>12} {:>12}",
        "species", "mass", "diameter", "x_i", "n_i", "phi_i", "rho_i"
    );
    for i in 0..mix.species() {
        println!(
            "{:>8} {:>10.4} {:>10.4} {:>8.4} {:>12.6} {:>12.6} {:>12.6}",
            i + 1,
            mix.mass(i),
            mix.diameter(i),
            mix.mole_fraction(i),
            mix.partial_density(i),
            mix.partial_packing_fraction(i),
            mix.material_density(i)
        );
    }
    println!();
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>10}",
        "pair", "sigma_ij", "mu_ij", "alpha_ij", "chi_ij"
    );
    for i in 0..mix.species() {
        for j in i..mix.species() {
            println!(
                "{:>8} {:>10.4} {:>10.4} {:>10.4} {:>10.6}",
                format!("{}-{}", i + 1, j + 1),
                mix.contact_distance(i, j),
                mix.mass_fraction(i, j),
                mix.restitution(i, j),
                mix.contact_value(i, j)
            );
        }
    }
    println!();
    println!(
        "mean free path lambda_11 = 1/(sqrt(2) n_1 sigma~_11) = {:.6} sigma_1",
        mix.mean_free_path() / mix.diameter(0)
    );
}
