//! Quick start: the paper's 2D state (φ = 0.2, m1/m2 = 4, α = 0.9, x1 = 1/2, equal sizes),
//! its contact values, densities and mean free path.
//!
//! ```text
//! cargo run --release --example quickstart
//! ```

use granular_rheology::prelude::*;

fn main() -> Result<()> {
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .size_ratio(1.0)
        .mole_fraction(0.5)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()?;
    describe(&mix);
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
