//! Moderately dense mixtures: the Enskog equation of state and the Navier–Stokes shear
//! viscosity applied to steady uniform shear flow, against the tables and limits of the
//! theory notes (theory-enskog-ns.md) and classical closed forms written out here.
//!
//! Tolerances: tabulated values are checked to half a unit of their last printed digit.

use granular_rheology::prelude::*;
use granular_rheology::theory::{self, ChapmanEnskogReference};

const PI: f64 = core::f64::consts::PI;

fn within_printed(got: f64, printed: &str, what: &str) {
    let want: f64 = printed.parse().unwrap();
    let decimals = printed.split('.').nth(1).map_or(0, |f| f.len() as i32);
    let tol = 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, notes print {printed}"
    );
}

fn equimolar<const D: usize>(
    mass_ratio: f64,
    size_ratio: f64,
    alpha: f64,
    phi: f64,
) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(mass_ratio)
        .size_ratio(size_ratio)
        .mole_fraction(0.5)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

/// Notes §3, table of Z = p/(nT) at α = 1, x1 = 1/2, for σ1/σ2 = 1 and 2.
#[test]
fn compressibility_table() {
    let two: [(f64, &str, &str); 4] = [
        (0.05, "1.10837950", "1.10280471"),
        (0.10, "1.23611111", "1.22361111"),
        (0.20, "1.57031250", "1.53828125"),
        (0.40, "2.83333333", "2.71666667"),
    ];
    for (phi, equal, double) in two {
        for (ratio, printed) in [(1.0, equal), (2.0, double)] {
            let mix = equimolar::<2>(3.0, ratio, 1.0, phi);
            let z = theory::enskog_compressibility::<2>(&mix, &[1.0, 1.0]).unwrap();
            within_printed(z, printed, &format!("2D Z, phi {phi}, size ratio {ratio}"));
            let elastic = theory::elastic_compressibility::<2>(&mix).unwrap();
            assert!((elastic - z).abs() < 1e-14);
        }
    }
    let three: [(f64, &str, &str); 3] = [
        (0.10, "1.52126200", "1.45044793"),
        (0.20, "2.40625000", "2.20003858"),
        (0.30, "3.97376093", "3.50583090"),
    ];
    for (phi, equal, double) in three {
        for (ratio, printed) in [(1.0, equal), (2.0, double)] {
            let mix = equimolar::<3>(0.5, ratio, 1.0, phi);
            let z = theory::enskog_compressibility::<3>(&mix, &[1.0, 1.0]).unwrap();
            within_printed(z, printed, &format!("3D Z, phi {phi}, size ratio {ratio}"));
        }
    }
}

/// One species at α = 1: Henderson's 1 + 2φχ (disks) and Carnahan–Starling's 1 + 4φχ
/// (spheres), i.e. (1 + φ²/8)/(1 − φ)² and (1 + φ + φ² − φ³)/(1 − φ)³.
#[test]
fn compressibility_one_component_closed_forms() {
    for &phi in &[0.01, 0.1, 0.3, 0.5] {
        let d2 = DiscreteMixture::<2>::builder()
            .species(1.0, 1.0, 1.0)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let z2 = theory::enskog_compressibility::<2>(&d2, &[2.5]).unwrap();
        let henderson = (1.0 + phi * phi / 8.0) / (1.0 - phi).powi(2);
        assert!((z2 - henderson).abs() < 1e-13 * henderson);
        let d3 = DiscreteMixture::<3>::builder()
            .species(1.0, 1.0, 1.0)
            .packing_fraction(phi.min(0.5))
            .build()
            .unwrap();
        let z3 = theory::enskog_compressibility::<3>(&d3, &[0.7]).unwrap();
        let cs = (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3);
        assert!((z3 - cs).abs() < 1e-13 * cs);
    }
}

/// The inelastic equation of state with partial temperatures, written out from the notes' §3
/// (symmetrised form): p = nT + (S_d/(4d)) Σ_ij (1+α_ij) χ_ij σ_ij^d n_i n_j (μ_ji T_i + μ_ij T_j).
#[test]
fn compressibility_with_partial_temperatures() {
    let mix = DiscreteMixture::<3>::binary()
        .mass_ratio(3.0)
        .size_ratio(1.7)
        .mole_fraction(0.3)
        .restitution_11(0.6)
        .restitution_22(0.9)
        .restitution_12(0.75)
        .packing_fraction(0.25)
        .build()
        .unwrap();
    let temps = [1.9, 0.6];
    let z = theory::enskog_compressibility::<3>(&mix, &temps).unwrap();
    let n = mix.number_density();
    let t: f64 = (0..2).map(|i| mix.mole_fraction(i) * temps[i]).sum();
    let mut sum = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            sum += (1.0 + mix.restitution(i, j))
                * mix.contact_value(i, j)
                * mix.contact_distance(i, j).powi(3)
                * mix.partial_density(i)
                * mix.partial_density(j)
                * (mix.mass_fraction(j, i) * temps[i] + mix.mass_fraction(i, j) * temps[j]);
        }
    }
    let expected = 1.0 + 4.0 * PI / 12.0 * sum / (n * t);
    assert!((z - expected).abs() < 1e-13);
    // Boltzmann limit: p = nT.
    let dilute = mix.to_dilute();
    assert_eq!(
        theory::enskog_compressibility::<3>(&dilute, &temps).unwrap(),
        1.0
    );
    // Wrong shapes and temperatures are errors.
    assert!(matches!(
        theory::enskog_compressibility::<3>(&mix, &[1.0]),
        Err(Error::Shape { .. })
    ));
    assert!(theory::enskog_compressibility::<3>(&mix, &[1.0, -1.0]).is_err());
    assert!(theory::enskog_compressibility::<3>(&mix, &[1.0, f64::NAN]).is_err());
}

/// Notes §6: the paper's Fig. 6 lines (d = 3, x1 = 1/2, σ1 = σ2, m1/m2 = 4, φ = 0.1,
/// HCS variant): Π, μ, θ, T1/T2, Z = p/nT, η* = η/η_0(m_1, σ_1).
#[test]
fn figure_6_navier_stokes_lines() {
    let table: [(f64, [&str; 6]); 11] = [
        (
            0.50,
            [
                "0.1773324",
                "0.1205877",
                "1.313484",
                "2.0691011",
                "1.3500914",
                "1.1397688",
            ],
        ),
        (
            0.55,
            [
                "0.1847292",
                "0.1196806",
                "1.352796",
                "1.9290873",
                "1.3655363",
                "1.1146379",
            ],
        ),
        (
            0.60,
            [
                "0.1950586",
                "0.1196918",
                "1.412066",
                "1.7967393",
                "1.3813701",
                "1.0910961",
            ],
        ),
        (
            0.65,
            [
                "0.2094427",
                "0.1208012",
                "1.498589",
                "1.6718758",
                "1.3975994",
                "1.0689475",
            ],
        ),
        (
            0.70,
            [
                "0.2297821",
                "0.1233233",
                "1.624792",
                "1.5543751",
                "1.4142247",
                "1.0480275",
            ],
        ),
        (
            0.75,
            [
                "0.2595296",
                "0.1278174",
                "1.813321",
                "1.4441579",
                "1.4312390",
                "1.0282035",
            ],
        ),
        (
            0.80,
            [
                "0.3056234",
                "0.1353449",
                "2.109746",
                "1.3411687",
                "1.4486262",
                "1.0093763",
            ],
        ),
        (
            0.85,
            [
                "0.3842883",
                "0.1481719",
                "2.620694",
                "1.2453542",
                "1.4663611",
                "0.9914799",
            ],
        ),
        (
            0.90,
            [
                "0.5442386",
                "0.1722524",
                "3.666366",
                "1.1566407",
                "1.4844087",
                "0.9744814",
            ],
        ),
        (
            0.95,
            [
                "1.029099",
                "0.2315257",
                "6.848215",
                "1.0749134",
                "1.5027257",
                "0.9583780",
            ],
        ),
        (
            0.99,
            [
                "4.925333",
                "0.4976034",
                "32.45604",
                "1.0144480",
                "1.5175397",
                "0.9461540",
            ],
        ),
    ];
    for (alpha, cols) in table {
        let mix = equimolar::<3>(4.0, 1.0, alpha, 0.1);
        within_printed(mix.contact_value(0, 1), "1.3031550069", "chi_12");
        let ns = theory::navier_stokes_usf::<3>(&mix).unwrap();
        let r = ns.rheology();
        let got = [
            r.reduced_pressure.unwrap().mean,
            r.reduced_viscosity.unwrap().mean,
            r.reduced_temperature.unwrap().mean,
            r.temperature_ratio.mean,
            r.compressibility.mean,
            ns.reduced_viscosity,
        ];
        for (k, (g, p)) in got.iter().zip(cols).enumerate() {
            within_printed(*g, p, &format!("alpha {alpha}, column {k}"));
        }
        // Exact identities of any steady USF (notes §6): Π = φ Z θ for equal sizes, and
        // μ = (d/2) φ ζ̂ θ^(3/2) with ζ̂ = ζ σ_1/√(T/m_1).
        let theta = r.reduced_temperature.unwrap().mean;
        let zeta_hat = ns.cooling_rate * mix.diameter(0) / (1.0 / mix.mass(0)).sqrt();
        let pi = r.reduced_pressure.unwrap().mean;
        assert!((pi - 0.1 * r.compressibility.mean * theta).abs() < 1e-12 * pi);
        let mu = r.reduced_viscosity.unwrap().mean;
        assert!((mu - 1.5 * 0.1 * zeta_hat * theta.powf(1.5)).abs() < 1e-12 * mu);
        assert!((r.energy_balance.unwrap().mean - 1.0).abs() < 1e-12);
        assert_eq!(r.first_normal_stress_difference.mean, 0.0);
    }
}

/// Notes §5.5: identical species give the dense one-component Garzó–Dufty viscosity,
/// η/η_0 = η_k*[1 + 2^(d−1)φχ(1+α)/(d+2)] + d κ*/(d+2), with
/// η_k* = [1 − 2^(d−2)(1+α)(1−3α)φχ/(d+2)]/(ν* − ζ*/2), ν* = χ(1+α)(2d+3−3α)/(4d),
/// ζ* = (d+2)χ(1−α²)/(4d), κ* = 2^(2d+1)φ²χ(1+α)/(π(d+2)).
fn identical_species_viscosity<const D: usize>()
where
    Dim<D>: Dimension,
{
    let d = D as f64;
    for &alpha in &[0.6, 0.9, 1.0] {
        for &phi in &[0.05, 0.2] {
            let mix = DiscreteMixture::<D>::binary()
                .mole_fraction(0.3)
                .restitution(alpha)
                .packing_fraction(phi)
                .build()
                .unwrap();
            let chi = mix.contact_value(0, 0);
            let nu = chi * (1.0 + alpha) * (2.0 * d + 3.0 - 3.0 * alpha) / (4.0 * d);
            let zeta = (d + 2.0) * chi * (1.0 - alpha * alpha) / (4.0 * d);
            let eta_k = (1.0
                - 2f64.powi(D as i32 - 2) * (1.0 + alpha) * (1.0 - 3.0 * alpha) * phi * chi
                    / (d + 2.0))
                / (nu - 0.5 * zeta);
            let kappa =
                2f64.powi(2 * D as i32 + 1) * phi * phi * chi * (1.0 + alpha) / (PI * (d + 2.0));
            let expected = eta_k
                * (1.0 + 2f64.powi(D as i32 - 1) * phi * chi * (1.0 + alpha) / (d + 2.0))
                + d / (d + 2.0) * kappa;
            let v = theory::shear_viscosity::<D>(&mix, ChapmanEnskogReference::HomogeneousCooling)
                .unwrap();
            assert!(
                ((v.reduced - expected) / expected).abs() < 1e-12,
                "d {D}, alpha {alpha}, phi {phi}: {} vs {expected}",
                v.reduced
            );
            assert!((v.temperature_fractions[0] - 1.0).abs() < 1e-12);
            // Identical species take T1 = T2 without solving; masses 1 ± δ apart, δ = 1e−6, go
            // through the root finder and must land within O(δ) of the same viscosity
            // (measured: η changes by ∓0.35δ, T1/T − 1 by at most 0.24δ).
            for mr in [1.0 + 1e-6, 1.0 - 1e-6] {
                let near = DiscreteMixture::<D>::binary()
                    .mass_ratio(mr)
                    .mole_fraction(0.3)
                    .restitution(alpha)
                    .packing_fraction(phi)
                    .build()
                    .unwrap();
                let w =
                    theory::shear_viscosity::<D>(&near, ChapmanEnskogReference::HomogeneousCooling)
                        .unwrap();
                assert!(
                    ((w.reduced - expected) / expected).abs() < 1e-6,
                    "d {D}, alpha {alpha}, phi {phi}, m1/m2 {mr}: {} vs {expected}",
                    w.reduced
                );
                assert!((w.temperature_fractions[0] - 1.0).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn identical_species_viscosity_is_one_component() {
    identical_species_viscosity::<2>();
    identical_species_viscosity::<3>();
}

/// The classical elastic Enskog viscosity of one species: (1 + 8φχ/5)²/χ + 768φ²χ/(25π) for
/// spheres and (1 + φχ)²/χ + 8φ²χ/π for disks.
#[test]
fn elastic_enskog_viscosity() {
    for &phi in &[0.05, 0.2, 0.4] {
        let m2 = DiscreteMixture::<2>::builder()
            .species(1.0, 1.0, 1.0)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let chi = m2.contact_value(0, 0);
        let v =
            theory::shear_viscosity::<2>(&m2, ChapmanEnskogReference::HomogeneousCooling).unwrap();
        let classical = (1.0 + phi * chi).powi(2) / chi + 8.0 * phi * phi * chi / PI;
        assert!((v.reduced - classical).abs() < 1e-12 * classical);
        assert_eq!(v.cooling_rate, 0.0);
        let m3 = DiscreteMixture::<3>::builder()
            .species(1.0, 1.0, 1.0)
            .packing_fraction(phi)
            .build()
            .unwrap();
        let chi = m3.contact_value(0, 0);
        let v =
            theory::shear_viscosity::<3>(&m3, ChapmanEnskogReference::HomogeneousCooling).unwrap();
        let classical =
            (1.0 + 1.6 * phi * chi).powi(2) / chi + 768.0 * phi * phi * chi / (25.0 * PI);
        assert!((v.reduced - classical).abs() < 1e-12 * classical);
    }
}

/// The first Chapman–Cowling approximation [η]_1 of a dilute elastic binary mixture of hard
/// spheres (Hirschfelder, Curtiss & Bird, Eqs. 8.2-22 to 8.2-25, with A* = 1 for hard
/// spheres), written out here.
#[test]
fn dilute_elastic_mixture_is_chapman_cowling() {
    for &(mr, sr, x1) in &[(4.0, 1.0, 0.5), (0.3, 2.0, 0.2), (10.0, 0.5, 0.7)] {
        let mix = DiscreteMixture::<3>::binary()
            .mass_ratio(mr)
            .size_ratio(sr)
            .mole_fraction(x1)
            .packing_fraction(0.1)
            .boltzmann()
            .build()
            .unwrap();
        let m = [mix.mass(0), mix.mass(1)];
        let x = [x1, 1.0 - x1];
        let t = 1.0;
        // Interaction viscosities η_ij = (5/16) √(2 m_i m_j T/(π(m_i + m_j)))/σ_ij².
        let eta = |i: usize, j: usize| {
            5.0 / 16.0 * (2.0 * m[i] * m[j] * t / (PI * (m[i] + m[j]))).sqrt()
                / mix.contact_distance(i, j).powi(2)
        };
        let f = m[0] * m[1] / (m[0] + m[1]).powi(2);
        let a_star = 1.0;
        let h11 = x[0] * x[0] / eta(0, 0)
            + 2.0 * x[0] * x[1] / eta(0, 1) * f * (5.0 / (3.0 * a_star) + m[1] / m[0]);
        let h22 = x[1] * x[1] / eta(1, 1)
            + 2.0 * x[0] * x[1] / eta(0, 1) * f * (5.0 / (3.0 * a_star) + m[0] / m[1]);
        let h12 = -2.0 * x[0] * x[1] / eta(0, 1) * f * (5.0 / (3.0 * a_star) - 1.0);
        // [η]_1 = −det[[H11, H12, x1], [H12, H22, x2], [x1, x2, 0]] / det[[H11, H12], [H12, H22]].
        let det3 = -h11 * x[1] * x[1] + 2.0 * h12 * x[0] * x[1] - h22 * x[0] * x[0];
        let expected = -det3 / (h11 * h22 - h12 * h12);
        let v =
            theory::shear_viscosity::<3>(&mix, ChapmanEnskogReference::HomogeneousCooling).unwrap();
        assert!(
            ((v.viscosity - expected) / expected).abs() < 1e-12,
            "{mr} {sr} {x1}: {} vs {expected}",
            v.viscosity
        );
    }
}

/// Notes §5.6: the cooling term orders the three Chapman–Enskog variants,
/// θ_steady < θ_HCS < θ_Gaussian (a larger −cζ term raises η and so θ = 2η/(d n ζ m_1 σ_1²)).
#[test]
fn chapman_enskog_variants_are_ordered() {
    let mix = equimolar::<3>(4.0, 1.0, 0.7, 0.1);
    let theta = |r: ChapmanEnskogReference| {
        theory::navier_stokes_usf_with::<3>(&mix, r)
            .unwrap()
            .rheology()
            .reduced_temperature
            .unwrap()
            .mean
    };
    let (s, h, g) = (
        theta(ChapmanEnskogReference::Steady),
        theta(ChapmanEnskogReference::HomogeneousCooling),
        theta(ChapmanEnskogReference::GaussianThermostat),
    );
    assert!(s < h && h < g, "{s} {h} {g}");
}

/// Swapping the species labels leaves the Navier–Stokes USF state unchanged (T1/T2 → T2/T1).
#[test]
fn navier_stokes_relabelling() {
    let build = |first: (f64, f64, f64), second: (f64, f64, f64), a11: f64, a22: f64| {
        DiscreteMixture::<2>::builder()
            .species(first.0, first.1, first.2)
            .species(second.0, second.1, second.2)
            .restitution_matrix(vec![vec![a11, 0.8], vec![0.8, a22]])
            .packing_fraction(0.25)
            .build()
            .unwrap()
    };
    let (one, two) = ((1.0, 1.0, 0.35), (0.2, 0.6, 0.65));
    let a = theory::navier_stokes_usf::<2>(&build(one, two, 0.7, 0.9)).unwrap();
    let b = theory::navier_stokes_usf::<2>(&build(two, one, 0.9, 0.7)).unwrap();
    let rel = |x: f64, y: f64| ((x - y) / y).abs() < 1e-10;
    assert!(rel(a.temperature_ratio, 1.0 / b.temperature_ratio));
    assert!(rel(a.shear_rate, b.shear_rate));
    assert!(rel(a.viscosity, b.viscosity));
    assert!(rel(a.compressibility, b.compressibility));
    assert!(rel(a.cooling_rate, b.cooling_rate));
    assert!(rel(a.kinetic_viscosities[0], b.kinetic_viscosities[1]));
}

#[test]
fn navier_stokes_rejects_elastic_particles() {
    let mix = equimolar::<3>(4.0, 1.0, 1.0, 0.1);
    assert!(matches!(
        theory::navier_stokes_usf::<3>(&mix),
        Err(Error::OutOfRange { .. })
    ));
}
