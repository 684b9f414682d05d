//! Cost of the kinetic theories per state point: the Enskog–Grad solution (2D and 3D, the
//! paper's dense states), the Navier–Stokes and dilute Grad solutions beside it, and a sweep
//! of 1000 Enskog–Grad points (φ from 0.01 to 0.5, α from 0.5 to 0.99) on one core.
//!
//! `cargo bench --bench theory`; criterion's median is the cost of one point (or of the whole
//! sweep for `sweep_1000`).

use criterion::{Criterion, criterion_group, criterion_main};
use granular_rheology::dim::{Dim, Dimension};
use granular_rheology::prelude::*;
use granular_rheology::theory;

fn mixture<const D: usize>(alpha: f64, phi: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::binary()
        .mass_ratio(4.0)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

fn one_point(c: &mut Criterion) {
    let mut group = c.benchmark_group("theory");
    let disks = mixture::<2>(0.9, 0.2);
    let spheres = mixture::<3>(0.7, 0.1);
    let dense = mixture::<3>(0.5, 0.4);
    group.bench_function("enskog_grad_2d_phi0.2_alpha0.9", |b| {
        b.iter(|| theory::enskog_grad_usf::<2>(&disks).unwrap())
    });
    group.bench_function("enskog_grad_3d_phi0.1_alpha0.7", |b| {
        b.iter(|| theory::enskog_grad_usf::<3>(&spheres).unwrap())
    });
    group.bench_function("enskog_grad_3d_phi0.4_alpha0.5", |b| {
        b.iter(|| theory::enskog_grad_usf::<3>(&dense).unwrap())
    });
    group.bench_function("navier_stokes_3d_phi0.1_alpha0.7", |b| {
        b.iter(|| theory::navier_stokes_usf::<3>(&spheres).unwrap())
    });
    group.bench_function("dilute_grad_3d_alpha0.7", |b| {
        b.iter(|| theory::dilute_grad::<3>(&spheres.to_dilute()).unwrap())
    });
    group.finish();
}

fn sweep(c: &mut Criterion) {
    // 1000 points: 20 packings × 25 restitutions in each dimension.
    let points: Vec<(f64, f64)> = (0..20)
        .flat_map(|i| {
            (0..25).map(move |j| (0.01 + 0.49 * i as f64 / 19.0, 0.5 + 0.49 * j as f64 / 24.0))
        })
        .collect();
    let disks: Vec<_> = points
        .iter()
        .map(|&(phi, a)| mixture::<2>(a, phi))
        .collect();
    let spheres: Vec<_> = points
        .iter()
        .map(|&(phi, a)| mixture::<3>(a, phi))
        .collect();
    let mut group = c.benchmark_group("theory");
    group.sample_size(10);
    group.bench_function("enskog_grad_sweep_1000", |b| {
        b.iter(|| {
            let solved = disks
                .iter()
                .filter(|m| theory::enskog_grad_usf::<2>(*m).is_ok())
                .count()
                + spheres
                    .iter()
                    .filter(|m| theory::enskog_grad_usf::<3>(*m).is_ok())
                    .count();
            assert_eq!(solved, 1000, "every point of the sweep solves");
            solved
        })
    });
    group.finish();
}

criterion_group!(benches, one_point, sweep);
criterion_main!(benches);
