//! Throughput, event mix and memory report (ignored: run with
//! `cargo test --release -j 1 --test edmd_speed -- --ignored --nocapture`; set `EDMD_N` to
//! change N from its default 11000).

use std::time::Instant;

use granular_rheology::edmd::{Edmd, EdmdConfig, EventQueue};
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

fn collisions<const D: usize, S, Q>(md: &mut Edmd<D, SmoothInelastic, S, Q>, count: u64)
where
    Dim<D>: Dimension,
    S: ShearState<D>,
    Q: EventQueue,
{
    let mut done = 0;
    while done < count {
        if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
            done += 1;
        }
    }
}

fn report<const D: usize, S, Q>(md: &mut Edmd<D, SmoothInelastic, S, Q>, label: &str)
where
    Dim<D>: Dimension,
    S: ShearState<D>,
    Q: EventQueue,
{
    let e0 = md.event_counts();
    let target = 2_000_000u64;
    let start = Instant::now();
    collisions(md, target);
    let rate = target as f64 / start.elapsed().as_secs_f64();
    let e = md.event_counts();
    let c = (e.collisions - e0.collisions) as f64;
    let per = |a: u64, b: u64| (a - b) as f64 / c;
    println!(
        "{label}: {rate:.3e} collisions/s, {:.0} B/particle, events/collision {:.2} (crossings {:.2}, boundary {:.3}, shifts {:.5}, stale {:.2})",
        md.memory_bytes() as f64 / md.particles() as f64,
        per(e.processed, e0.processed),
        per(e.cell_crossings, e0.cell_crossings),
        per(e.boundary_crossings, e0.boundary_crossings),
        per(e.shifts, e0.shifts),
        per(e.stale, e0.stale),
    );
}

#[test]
#[ignore = "timing report"]
fn collisions_per_second() {
    let n: usize = std::env::var("EDMD_N").map_or(11_000, |s| s.parse().unwrap());
    let config = EdmdConfig {
        particles: n,
        ..EdmdConfig::default()
    };
    for phi in [0.2, 0.4] {
        let mut md =
            Edmd::<3, _, _>::new(&mono::<3>(phi, 1.0), HomogeneousCooling, config.clone()).unwrap();
        collisions(&mut md, 5 * n as u64);
        report(&mut md, &format!("3D elastic phi={phi} N={n}"));
    }
    // The fixed grid is slow at large N (crossings per collision grow as L_y/ℓ_x).
    let grids: &[bool] = if n <= 20_000 { &[true, false] } else { &[true] };
    for &sliding in grids {
        let config = EdmdConfig {
            sliding_cells: sliding,
            ..config.clone()
        };
        let mut md = Edmd::<2>::new(
            &mono::<2>(0.2, 0.9),
            UniformShear::new(1.0).unwrap(),
            config.clone(),
        )
        .unwrap();
        collisions(&mut md, 50 * n as u64);
        report(
            &mut md,
            &format!("2D sheared phi=0.2 alpha=0.9 N={n} sliding={sliding}"),
        );
        let mut md = Edmd::<3>::new(
            &mono::<3>(0.2, 0.9),
            UniformShear::new(1.0).unwrap(),
            config,
        )
        .unwrap();
        collisions(&mut md, 50 * n as u64);
        report(
            &mut md,
            &format!("3D sheared phi=0.2 alpha=0.9 N={n} sliding={sliding}"),
        );
    }
}
