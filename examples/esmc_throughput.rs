//! Exact-scheme ESMC throughput for profiling: relaxes one of the states of
//! `benches/esmc.rs` (`3d`: φ = 0.1, α = 0.7, sheared; `3d-boltzmann`: its Boltzmann limit;
//! `3d-cooling`: its cooling state; `2d`: the paper's φ = 0.2, α = 0.9, sheared), then times a
//! fixed number of accepted collisions and prints collisions per second.
//!
//! `cargo run --release --example esmc_throughput -- [3d|3d-boltzmann|3d-cooling|2d]
//! [particles] [collisions] [epoch]`, the epoch in mean free times (default that of
//! `EsmcConfig`).
//!
//! Where the platform reports it, it also prints the rate per second of CPU time of the
//! thread, which a shared machine disturbs less than the wall clock.

use std::time::Instant;

use granular_rheology::prelude::*;

#[path = "support/cpu_time.rs"]
#[allow(dead_code)] // each example uses the clocks it needs
mod cpu_time;

fn measure<const D: usize, S: ShearState<D>>(
    mix: &DiscreteMixture<D>,
    shear: S,
    particles: usize,
    collisions: u64,
    epoch: f64,
) where
    Dim<D>: Dimension,
{
    let config = EsmcConfig {
        particles,
        epoch,
        ..EsmcConfig::default()
    };
    let mut esmc = Esmc::<D, SmoothInelastic, S>::new(mix, shear, config).unwrap();
    let plan = RunPlan::steady_state()
        .warm_up(20.0)
        .measure(2.0)
        .windows(2)
        .require_steady(false);
    esmc.run(&plan, &mut ()).unwrap();
    let start = esmc.counters();
    let cpu = cpu_time::thread_seconds();
    let clock = Instant::now();
    let mut epochs = 0u64;
    while esmc.counters().collisions - start.collisions < collisions {
        esmc.advance().unwrap();
        epochs += 1;
    }
    let seconds = clock.elapsed().as_secs_f64();
    let cpu_seconds = cpu.zip(cpu_time::thread_seconds()).map(|(a, b)| b - a);
    let end = esmc.counters();
    let done = end.collisions - start.collisions;
    print!(
        "{done} collisions ({} per epoch) in {seconds:.3} s: {:.3e} collisions/s, \
         acceptance {:.3}",
        done / epochs.max(1),
        done as f64 / seconds,
        done as f64 / (end.candidates - start.candidates) as f64
    );
    match cpu_seconds {
        Some(c) => println!(
            "; {c:.3} s CPU: {:.3e} collisions per CPU second",
            done as f64 / c
        ),
        None => println!(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let state = args.get(1).map_or("3d", String::as_str);
    let particles = args.get(2).map_or(100_000, |s| s.parse().unwrap());
    let collisions = args.get(3).map_or(20_000_000, |s| s.parse().unwrap());
    let epoch = args
        .get(4)
        .map_or(EsmcConfig::default().epoch, |s| s.parse().unwrap());
    let shear = UniformShear::new(1.0).unwrap();
    match state {
        "2d" => {
            let mix = DiscreteMixture::<2>::binary()
                .mass_ratio(4.0)
                .restitution(0.9)
                .packing_fraction(0.2)
                .build()
                .unwrap();
            measure(&mix, shear, particles, collisions, epoch);
        }
        _ => {
            let mix = DiscreteMixture::<3>::binary()
                .mass_ratio(4.0)
                .restitution(0.7)
                .packing_fraction(0.1)
                .build()
                .unwrap();
            if state == "3d-cooling" {
                measure(&mix, HomogeneousCooling, particles, collisions, epoch);
            } else if state == "3d-boltzmann" {
                measure(&mix.to_dilute(), shear, particles, collisions, epoch);
            } else {
                measure(&mix, shear, particles, collisions, epoch);
            }
        }
    }
}
