//! Replicas in parallel: the wall time of a fixed amount of work, two replicas of one state
//! point, on one thread against two, for ESMC (replicas) and MD (boxes).
//!
//! `cargo bench --bench replicas` (env `ROUNDS`, default 5). Each round runs the same work
//! on a one-thread and on a two-thread rayon pool, in alternating order; the table gives the
//! median wall times and the median of the paired ratios t(1 thread)/t(2 threads), which is
//! 2 for perfect scaling on two free cores.

use std::time::Instant;

use granular_rheology::prelude::*;

/// The paper's 2D state: m1/m2 = 4, α = 0.9, φ = 0.2.
fn paper_mixture() -> DiscreteMixture<2> {
    DiscreteMixture::<2>::binary()
        .mass_ratio(4.0)
        .restitution(0.9)
        .packing_fraction(0.2)
        .build()
        .unwrap()
}

/// Warm-up of 20 and `measure` collisions per particle in 8 windows, steady or not: the
/// bench times work, not a result.
fn plan(measure: f64) -> RunPlan {
    RunPlan::steady_state()
        .warm_up(20.0)
        .measure(measure)
        .windows(8)
        .require_steady(false)
}

fn esmc_work() {
    let mix = paper_mixture();
    let config = EsmcConfig {
        particles: 20_000,
        replicas: 2,
        ..EsmcConfig::default()
    };
    let plan = plan(180.0);
    Esmc::<2>::run_replicas(
        &mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
}

fn md_work() {
    let mix = paper_mixture();
    let config = EdmdConfig {
        particles: 2000,
        replicas: 2,
        ..EdmdConfig::default()
    };
    let plan = plan(200.0);
    Edmd::run_replicas(
        &mix,
        UniformShear::new(1.0).unwrap(),
        SmoothInelastic,
        config,
        &plan,
    )
    .unwrap();
}

fn wall(threads: usize, work: fn()) -> f64 {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let start = Instant::now();
    pool.install(work);
    start.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not used.
    let rounds: usize = std::env::var("ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    println!(
        "| route | work | 1 thread (s) | 2 threads (s) | paired speed-up (median of {rounds}) |"
    );
    println!("|---|---|---|---|---|");
    for (name, what, work) in [
        (
            "ESMC",
            "2 replicas × 2·10⁴ disks, 200 collisions per particle",
            esmc_work as fn(),
        ),
        (
            "MD",
            "2 boxes × 2000 disks, 220 collisions per particle",
            md_work as fn(),
        ),
    ] {
        let (mut one, mut two, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
        for round in 0..rounds {
            // Alternate the order so that a drift of the machine's load favours neither.
            let (a, b) = if round % 2 == 0 {
                let a = wall(1, work);
                (a, wall(2, work))
            } else {
                let b = wall(2, work);
                (wall(1, work), b)
            };
            one.push(a);
            two.push(b);
            ratio.push(a / b);
        }
        println!(
            "| {name} | {what} | {:.2} | {:.2} | {:.2} |",
            median(one),
            median(two),
            median(ratio)
        );
    }
}
