//! Collisions per second of inelastic hard disks or spheres in steady uniform shear flow
//! (Lees–Edwards boundaries), for one N:
//!
//! ```text
//! cargo run --release --example edmd_shear_rate -- N [DIM] [PHI] [BATCHES] [BATCH]
//! ```
//!
//! One species, α = 0.9, shear rate 1, φ = 0.2 by default, DIM = 3 by default. The run starts
//! at the Navier–Stokes estimate of the steady temperature and makes 20 collisions per
//! particle first, then times `BATCHES` (default 5) batches of `BATCH` (default 2·10⁵)
//! collisions and prints each rate and the median, per second of CPU time of the thread
//! (Linux only; elsewhere the wall clock), with the events per collision.

use std::time::Instant;

use granular_rheology::SmoothInelastic;
use granular_rheology::edmd::{Edmd, EdmdConfig};
use granular_rheology::prelude::*;

#[path = "support/cpu_time.rs"]
#[allow(dead_code)] // each example uses the clocks it needs
mod cpu_time;

/// Seconds this thread has run on a CPU, or wall-clock seconds where that is not reported.
fn seconds(start: Instant) -> f64 {
    cpu_time::thread_seconds().unwrap_or_else(|| start.elapsed().as_secs_f64())
}

#[path = "support/collisions.rs"]
mod collisions;
use collisions::advance_collisions as collisions;

fn run<const D: usize>(n: usize, phi: f64, batches: usize, batch: u64)
where
    Dim<D>: Dimension,
{
    let mix = DiscreteMixture::<D>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(0.9)
        .packing_fraction(phi)
        .build()
        .unwrap();
    let start = granular_rheology::start::steady_temperature(&mix, 1.0).unwrap();
    let config = EdmdConfig {
        particles: n,
        temperature: start.or(1.0),
        ..EdmdConfig::default()
    };
    let mut md =
        Edmd::<D, SmoothInelastic, _>::new(&mix, UniformShear::new(1.0).unwrap(), config).unwrap();
    collisions(&mut md, 10 * n as u64);
    let clock = Instant::now();
    let events_before = md.event_counts();
    let mut rates = Vec::with_capacity(batches);
    for _ in 0..batches {
        let t = seconds(clock);
        collisions(&mut md, batch);
        rates.push(batch as f64 / (seconds(clock) - t));
    }
    let events = md.event_counts();
    let per_collision = (events.processed - events_before.processed) as f64
        / (events.collisions - events_before.collisions) as f64;
    let mut sorted = rates.clone();
    sorted.sort_by(f64::total_cmp);
    let shown: Vec<String> = rates.iter().map(|r| format!("{r:.3e}")).collect();
    println!(
        "{D}D sheared N={n} phi={phi}: median {:.3e} collisions per CPU-second [{}]; \
         events per collision {per_collision:.2}",
        sorted[sorted.len() / 2],
        shown.join(" ")
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(11_000, |s| s.parse().unwrap());
    let dim: usize = args.get(1).map_or(3, |s| s.parse().unwrap());
    let phi: f64 = args.get(2).map_or(0.2, |s| s.parse().unwrap());
    let batches: usize = args.get(3).map_or(5, |s| s.parse().unwrap());
    let batch: u64 = args.get(4).map_or(200_000, |s| s.parse().unwrap());
    match dim {
        2 => run::<2>(n, phi, batches, batch),
        3 => run::<3>(n, phi, batches, batch),
        _ => {
            eprintln!("DIM must be 2 or 3");
            std::process::exit(2);
        }
    }
}
