//! Collisions per second of the event-driven solver: elastic spheres at φ = 0.2 and 0.4,
//! sheared inelastic disks and spheres at φ = 0.2, α = 0.9, for N = 10³ and 1.1·10⁴ (10⁴
//! for disks) with both event queues. N = 1.1·10⁵ (10⁵ for disks) is added when
//! `EDMD_BENCH_LARGE` is set: `EDMD_BENCH_LARGE=1 cargo bench -j 1 --bench edmd -- '/1[01]0000$'`.
//! The elastic runs use neighbour lists (the default without shear); `EDMD_BENCH_SKIN=cells`
//! predicts from the cells instead, `EDMD_BENCH_SKIN=0.3` sets another skin.

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use granular_rheology::edmd::{Edmd, EdmdConfig, EventQueue, QueueKind};
use granular_rheology::prelude::*;
use granular_rheology::{EventKind, ShearState};

fn mono<const D: usize>(phi: f64, alpha: f64) -> DiscreteMixture<D>
where
    Dim<D>: Dimension,
{
    DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(alpha)
        .packing_fraction(phi)
        .build()
        .unwrap()
}

/// Times `iters` batches of `batch` collisions.
fn collisions<const D: usize, S, Q>(
    md: &mut Edmd<D, SmoothInelastic, S, Q>,
    batch: u64,
    iters: u64,
) -> Duration
where
    Dim<D>: Dimension,
    S: ShearState<D>,
    Q: EventQueue,
{
    let start = Instant::now();
    for _ in 0..iters {
        let mut done = 0;
        while done < batch {
            if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
                done += 1;
            }
        }
    }
    start.elapsed()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("edmd_collisions");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(5));
    let batch = 100_000u64;
    group.throughput(Throughput::Elements(batch));
    // EDMD_BENCH_SKIN=cells predicts elastic pairs from the cells, =0.3 sets the skin.
    let skin = std::env::var("EDMD_BENCH_SKIN")
        .ok()
        .map(|s| s.parse::<f64>().ok());
    let mut sizes = vec![1_000usize, 11_000];
    if std::env::var_os("EDMD_BENCH_LARGE").is_some() {
        sizes.push(110_000);
    }
    for n in sizes {
        for queue in [QueueKind::SingleEvent, QueueKind::BinaryHeap] {
            let config = EdmdConfig {
                particles: n,
                queue,
                ..EdmdConfig::default()
            };
            let id = format!("{queue:?}/{n}");
            for phi in [0.2, 0.4] {
                let mix = mono::<3>(phi, 1.0);
                let mut md =
                    Edmd::<3, _, _>::new(&mix, HomogeneousCooling, config.clone()).unwrap();
                if let Some(skin) = skin {
                    md.set_neighbour_skin(skin).unwrap();
                }
                collisions(&mut md, 5 * n as u64, 1);
                group.bench_function(BenchmarkId::new(format!("elastic_3d_phi{phi}"), &id), |b| {
                    b.iter_custom(|iters| collisions(&mut md, batch, iters))
                });
            }
            // 2D sizes of the earlier measurements: 10³ and 10⁴ (10⁵ when large).
            let n2 = if n == 1_000 { n } else { n / 11 * 10 };
            let mix = mono::<2>(0.2, 0.9);
            let config2 = EdmdConfig {
                particles: n2,
                ..config.clone()
            };
            let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config2).unwrap();
            // Reach the sheared steady state first.
            collisions(&mut md, 50 * n2 as u64, 1);
            let id2 = format!("{queue:?}/{n2}");
            group.bench_function(BenchmarkId::new("sheared_2d_phi0.2_alpha0.9", &id2), |b| {
                b.iter_custom(|iters| collisions(&mut md, batch, iters))
            });
            let mix = mono::<3>(0.2, 0.9);
            let mut md = Edmd::<3>::new(&mix, UniformShear::new(1.0).unwrap(), config).unwrap();
            collisions(&mut md, 50 * n as u64, 1);
            group.bench_function(BenchmarkId::new("sheared_3d_phi0.2_alpha0.9", &id), |b| {
                b.iter_custom(|iters| collisions(&mut md, batch, iters))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
