//! Collisions per second of elastic hard spheres for one N and φ, with the set-up cost, the
//! event mix and the memory per particle:
//!
//! ```text
//! cargo run --release --example edmd_rate -- N PHI [SKIN] [BATCHES] [BATCH]
//! ```
//!
//! `SKIN` is `default`, `cells` or a neighbour-list skin in contact distances; the run makes
//! 5 collisions per particle first, then times `BATCHES` (default 7) batches of `BATCH`
//! (default 2·10⁵) collisions and prints each rate and the median, by the wall clock and per
//! second of CPU time of the thread (Linux only). `EDMD_REORDER` sets the collisions per
//! particle between renumberings of the storage (`off`: never).

use std::time::Instant;

use granular_rheology::edmd::{Edmd, EdmdConfig};
use granular_rheology::prelude::*;

#[path = "support/collisions.rs"]
mod collisions;
use collisions::advance_collisions as collisions;

#[path = "support/cpu_time.rs"]
#[allow(dead_code)] // each example uses the clocks it needs
mod cpu_time;

/// Seconds this thread has run on a CPU, to discount the time other jobs take.
fn cpu_seconds() -> f64 {
    cpu_time::thread_seconds().unwrap_or(f64::NAN)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(11_000, |s| s.parse().unwrap());
    let phi: f64 = args.get(1).map_or(0.4, |s| s.parse().unwrap());
    let skin = args.get(2).map_or("default", String::as_str);
    let batches: usize = args.get(3).map_or(7, |s| s.parse().unwrap());
    let batch: u64 = args.get(4).map_or(200_000, |s| s.parse().unwrap());
    let mix = DiscreteMixture::<3>::builder()
        .species(1.0, 1.0, 1.0)
        .restitution(1.0)
        .packing_fraction(phi)
        .build()
        .unwrap();
    let config = EdmdConfig {
        particles: n,
        ..EdmdConfig::default()
    };
    let start = Instant::now();
    let mut md = Edmd::<3, _, _>::new(&mix, HomogeneousCooling, config).unwrap();
    let built = start.elapsed().as_secs_f64();
    match skin {
        "default" => {}
        "cells" => md.set_neighbour_skin(None).unwrap(),
        s => md.set_neighbour_skin(Some(s.parse().unwrap())).unwrap(),
    }
    if let Ok(r) = std::env::var("EDMD_REORDER") {
        md.set_reorder_interval(r.parse().ok()).unwrap();
    }
    collisions(&mut md, 5 * n as u64);
    let warm = start.elapsed().as_secs_f64() - built;
    let e0 = md.event_counts();
    let mut rates = Vec::new();
    let mut cpu_rates = Vec::new();
    for _ in 0..batches {
        let (t, c) = (Instant::now(), cpu_seconds());
        collisions(&mut md, batch);
        rates.push(batch as f64 / t.elapsed().as_secs_f64());
        cpu_rates.push(batch as f64 / (cpu_seconds() - c));
    }
    let e = md.event_counts();
    let c = (e.collisions - e0.collisions) as f64;
    let mut sorted = rates.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    cpu_rates.sort_by(f64::total_cmp);
    let cpu_median = cpu_rates[cpu_rates.len() / 2];
    let rates: Vec<String> = rates.iter().map(|r| format!("{r:.3e}")).collect();
    println!(
        "N={n} phi={phi} skin={:?} reorder={:?}: median {median:.3e} collisions/s [{}], per CPU-second \
         {cpu_median:.3e}; set-up {built:.1} s, \
         5 collisions/particle {warm:.1} s; {:.0} B/particle; per collision: events {:.2}, \
         renewals {:.3}, stale {:.3}",
        md.neighbour_skin(),
        md.reorder_interval(),
        rates.join(" "),
        md.memory_bytes() as f64 / n as f64,
        (e.processed - e0.processed) as f64 / c,
        (e.list_renewals - e0.list_renewals) as f64 / c,
        (e.stale - e0.stale) as f64 / c,
    );
}
