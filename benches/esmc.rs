//! ESMC throughput: accepted collisions per second on one core, for the paper's 2D state
//! (φ = 0.2, α = 0.9, m1/m2 = 4, x1 = 1/2, N = 1e5) and a 3D state (φ = 0.1, α = 0.7,
//! m1/m2 = 4), exact and stepped schemes, Enskog and Boltzmann kernels, sheared and cooling.
//! Each iteration runs until 10 000 more collisions have been accepted, so criterion's
//! "elements per second" is collisions per second.

use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use granular_rheology::prelude::*;

const CHUNK: u64 = 10_000;

fn bench_state<const D: usize, S: ShearState<D>>(
    c: &mut Criterion,
    name: &str,
    mix: &DiscreteMixture<D>,
    shear: S,
    scheme: Scheme,
    particles: usize,
) where
    Dim<D>: Dimension,
{
    let config = EsmcConfig {
        particles,
        scheme,
        ..EsmcConfig::default()
    };
    let mut esmc = Esmc::<D, SmoothInelastic, S>::new(mix, shear, config).unwrap();
    // Relax towards the steady state first.
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(2.0)
        .windows(2)
        .require_steady(false);
    esmc.run(&plan, &mut ()).unwrap();
    let mut group = c.benchmark_group("esmc");
    group.throughput(Throughput::Elements(CHUNK));
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut elapsed = Duration::ZERO;
            for _ in 0..iters {
                let start_collisions = esmc.counters().collisions;
                let start = Instant::now();
                while esmc.counters().collisions - start_collisions < CHUNK {
                    esmc.advance().unwrap();
                }
                let done = esmc.counters().collisions - start_collisions;
                elapsed += start.elapsed().mul_f64(CHUNK as f64 / done as f64);
            }
            elapsed
        })
    });
    group.finish();
}

fn esmc_benches(c: &mut Criterion) {
    let paper_2d = DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap();
    let state_3d = DiscreteMixture::<3>::binary()
        .mass_ratio(4.0)
        .restitution(0.7)
        .packing_fraction(0.1)
        .build()
        .unwrap();
    let shear = UniformShear::new(1.0).unwrap();
    let stepped = Scheme::Stepped { dt: 0.05 };
    bench_state(
        c,
        "2d_enskog_shear_exact_n1e5",
        &paper_2d,
        shear,
        Scheme::Exact,
        100_000,
    );
    bench_state(
        c,
        "2d_enskog_shear_stepped_n1e5",
        &paper_2d,
        shear,
        stepped,
        100_000,
    );
    bench_state(
        c,
        "3d_enskog_shear_exact_n1e5",
        &state_3d,
        shear,
        Scheme::Exact,
        100_000,
    );
    bench_state(
        c,
        "3d_enskog_shear_stepped_n1e5",
        &state_3d,
        shear,
        stepped,
        100_000,
    );
    bench_state(
        c,
        "3d_boltzmann_shear_exact_n1e5",
        &state_3d.to_dilute(),
        shear,
        Scheme::Exact,
        100_000,
    );
    bench_state(
        c,
        "3d_enskog_cooling_exact_n1e5",
        &state_3d,
        HomogeneousCooling,
        Scheme::Exact,
        100_000,
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = esmc_benches
}
criterion_main!(benches);
