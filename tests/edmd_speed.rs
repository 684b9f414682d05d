//! Throughput and memory report (ignored: run with `--ignored --nocapture` in release).

use std::time::Instant;

use granular_rheology::EventKind;
use granular_rheology::edmd::{Edmd, EdmdConfig, QueueKind};
use granular_rheology::prelude::*;

#[test]
#[ignore = "timing report"]
fn collisions_per_second() {
    for n in [1_000usize, 10_000] {
        for queue in [QueueKind::SingleEvent, QueueKind::BinaryHeap] {
            let mix = DiscreteMixture::<3>::builder()
                .species(1.0, 1.0, 1.0)
                .packing_fraction(0.4)
                .build()
                .unwrap();
            let config = EdmdConfig {
                particles: n,
                queue,
                ..EdmdConfig::default()
            };
            let mut md = Edmd::<3, _, _>::new(&mix, HomogeneousCooling, config.clone()).unwrap();
            let target = 2_000_000u64;
            let start = Instant::now();
            let mut done = 0;
            while done < target {
                if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
                    done += 1;
                }
            }
            let rate = target as f64 / start.elapsed().as_secs_f64();
            let ev = md.event_counts();
            println!(
                "3D elastic phi=0.4 N={n} {queue:?}: {rate:.3e} collisions/s, {:.0} B/particle, events/collision {:.2}, crossings/collision {:.2}",
                md.memory_bytes() as f64 / n as f64,
                ev.processed as f64 / ev.collisions as f64,
                ev.cell_crossings as f64 / ev.collisions as f64,
            );
            let mix = DiscreteMixture::<2>::builder()
                .species(1.0, 1.0, 1.0)
                .restitution(0.9)
                .packing_fraction(0.2)
                .build()
                .unwrap();
            let mut md = Edmd::<2>::new(&mix, UniformShear::new(1.0).unwrap(), config).unwrap();
            let start = Instant::now();
            let mut done = 0;
            while done < target {
                if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
                    done += 1;
                }
            }
            let rate = target as f64 / start.elapsed().as_secs_f64();
            let ev = md.event_counts();
            println!(
                "2D sheared alpha=0.9 phi=0.2 N={n} {queue:?}: {rate:.3e} collisions/s, {:.0} B/particle, crossings/collision {:.2}, LE/collision {:.3}, shifts {}",
                md.memory_bytes() as f64 / n as f64,
                ev.cell_crossings as f64 / ev.collisions as f64,
                ev.boundary_crossings as f64 / ev.collisions as f64,
                ev.shifts
            );
        }
    }
}
