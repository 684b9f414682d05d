//! Memory latency, memory-level parallelism and the cost of a few arithmetic operations on
//! the machine at hand: the measured half of the roofline for the exact ESMC scheme in
//! `docs/performance.md` ("ESMC against its limit: a roofline").
//!
//! A candidate of the exact scheme reads a handful of particles' entries at random
//! positions of arrays of N entries (velocities and bounds of 16 bytes each in 2D), so its
//! cost is bounded below by how fast this machine serves random reads from arrays of that
//! size. This bench measures it with pointer chasing: an array of 16-byte entries (the
//! stride of a 2D velocity and of a particle's bound), each holding the index of the next,
//! linked into one random cycle through every entry (Sattolo's algorithm), so that every
//! load depends on the one before and no prefetcher can guess the next address.
//!
//! - *dependent*: one chain, the latency of one load (ns per load), with the array in
//!   4 KiB pages and, as the solver asks for its large arrays, advised for transparent
//!   huge pages (only arrays of at least two huge pages are advised, as in the solver);
//! - *k chains*: k = 2, 4, 8, 16 independent chains through the same cycle, interleaved,
//!   which the processor can overlap: ns per load falls by the memory-level parallelism it
//!   gives;
//! - *gather*: loads at addresses from a hash of a counter, none depending on another
//!   (how the solver's look-ahead reads a candidate's particles), each with a few integer
//!   operations of its own (its time where the array fits L1 is theirs).
//!
//! The last column, the dependent time over that of 16 chains, is the memory-level
//! parallelism the machine gives at that size.
//!
//! Sizes from 10³ to 10⁷ entries cover L1, L2, L3 and DRAM; 10⁵ entries is one of the
//! solver's per-particle arrays at N = 10⁵ in 2D, and 2.75·10⁵ entries (4.4 MB) about all
//! of them together (velocities, bounds, member list, alias table and excess lists). It also times one xoshiro256++ step (the solver's generator), an `f64` add,
//! multiply, divide and `sqrt`, each in a dependent chain (latency) and in independent ones
//! (throughput), and integer additions: one chain of them (one cycle each) gives the core's
//! clock, eight the number of simple operations it completes per cycle.
//!
//! `cargo bench --bench memory_latency`; `MEMORY_LATENCY_ROUNDS` (default 7) and
//! `MEMORY_LATENCY_LOADS` (loads per round, default 2²³) override the defaults. Every
//! figure is the median of the rounds, timed by the thread's CPU time where the platform
//! reports it (the wall clock otherwise), and printed as markdown tables.

use std::hint::black_box;
use std::time::Instant;

/// One entry of the chased array: 16 bytes, the size of a 2D velocity and of a particle's
/// bound in the solver, holding the index of the next entry.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(16))]
struct Entry {
    next: u32,
    _rest: [u32; 3],
}

/// xoshiro256++ as the solver uses it (`src/esmc/rng.rs`), seeded by SplitMix64.
struct Xoshiro {
    s: [u64; 4],
}

impl Xoshiro {
    fn new(seed: u64) -> Self {
        let mut state = seed;
        let mut s = [0u64; 4];
        for word in &mut s {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            *word = z ^ (z >> 31);
        }
        Self { s }
    }

    #[inline(always)]
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// An index below `n` (Lemire's multiply).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// Asks for transparent huge pages for the whole huge pages inside `v`'s capacity, as the
/// solver does for its large arrays (`src/huge_pages.rs`): only where that covers at least
/// two of them.
fn advise_huge_pages(v: &mut Vec<Entry>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE_PAGE: usize = 2 << 20;
        let bytes = v.capacity() * core::mem::size_of::<Entry>();
        let start = v.as_mut_ptr() as usize;
        let first = start.next_multiple_of(HUGE_PAGE);
        let end = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
        if end >= first + 2 * HUGE_PAGE {
            // SAFETY: the range lies within memory this vector owns; the advice changes only
            // how the kernel backs it.
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// `n` entries linked into one random cycle through all of them (Sattolo's algorithm).
fn cycle(n: usize, huge: bool, rng: &mut Xoshiro) -> Vec<Entry> {
    let mut order: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        let j = rng.below(i);
        order.swap(i, j);
    }
    let mut entries = Vec::with_capacity(n);
    if huge {
        advise_huge_pages(&mut entries);
    }
    entries.resize(n, Entry::default());
    for (entry, &next) in entries.iter_mut().zip(&order) {
        entry.next = next;
    }
    entries
}

/// Follows `K` chains from `starts`, one load of each in turn, `loads` loads in all.
#[inline(never)]
fn chase<const K: usize>(entries: &[Entry], starts: [u32; K], loads: usize) -> u32 {
    let mut at = starts;
    for _ in 0..loads / K {
        for i in &mut at {
            *i = entries[*i as usize].next;
        }
    }
    at.iter().fold(0, |acc, &i| acc ^ i)
}

/// `loads` loads at positions from a hash of a counter: none waits for another.
#[inline(never)]
fn gather(entries: &[Entry], loads: usize) -> u32 {
    // Fewer than 2^32 entries: 32 hashed bits times n, shifted down, is an index below n.
    let n = entries.len() as u64;
    let mut x = 0x243f_6a88_85a3_08d3u64;
    let mut sum = 0u32;
    for _ in 0..loads {
        x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let h = (x ^ (x >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9) >> 32;
        let i = ((h * n) >> 32) as usize;
        sum = sum.wrapping_add(entries[i].next);
    }
    sum
}

/// The median of `values` (sorted in place).
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let m = values.len() / 2;
    if values.len() % 2 == 1 {
        values[m]
    } else {
        0.5 * (values[m - 1] + values[m])
    }
}

/// Seconds of CPU time of this thread where the platform reports it (a shared machine
/// disturbs it far less than the wall clock), else of the wall clock since `origin`.
fn seconds(origin: Instant) -> f64 {
    match cpu_time::ThreadTime::try_now() {
        Ok(t) => t.as_duration().as_secs_f64(),
        Err(_) => origin.elapsed().as_secs_f64(),
    }
}

/// Median over `rounds` of the nanoseconds per operation of `run(ops)`, after one
/// untimed call.
fn per_op(rounds: usize, ops: usize, mut run: impl FnMut(usize) -> u64) -> f64 {
    black_box(run(ops.min(1 << 20)));
    let origin = Instant::now();
    let mut times: Vec<f64> = (0..rounds)
        .map(|_| {
            let start = seconds(origin);
            black_box(run(ops));
            (seconds(origin) - start) * 1e9 / ops as f64
        })
        .collect();
    median(&mut times)
}

/// ns per load of `K` interleaved chains spread evenly along the cycle.
fn chains<const K: usize>(entries: &[Entry], rounds: usize, loads: usize) -> f64 {
    // Starts K equal arcs apart along the cycle, so the chains never meet.
    let mut starts = [0u32; K];
    let mut i = 0u32;
    let step = entries.len() / K;
    for (c, start) in starts.iter_mut().enumerate() {
        *start = i;
        if c + 1 < K {
            for _ in 0..step {
                i = entries[i as usize].next;
            }
        }
    }
    per_op(rounds, loads, |l| u64::from(chase::<K>(entries, starts, l)))
}

/// ns per step of a chain of `ops` dependent integer additions (one cycle each).
#[cfg(target_arch = "x86_64")]
fn add_chain(ops: usize) -> u64 {
    let mut x = 0u64;
    for _ in 0..ops / 8 {
        // SAFETY: register arithmetic only.
        unsafe {
            core::arch::asm!(
                "add {0}, 1", "add {0}, 1", "add {0}, 1", "add {0}, 1",
                "add {0}, 1", "add {0}, 1", "add {0}, 1", "add {0}, 1",
                inout(reg) x,
                options(nomem, nostack),
            );
        }
    }
    x
}

/// ns per step of eight interleaved chains of `ops` integer additions in all: how many
/// simple operations the core completes per cycle.
#[cfg(target_arch = "x86_64")]
fn add_chains(ops: usize) -> u64 {
    let mut x = [0u64; 8];
    for _ in 0..ops / 16 {
        // SAFETY: register arithmetic only.
        unsafe {
            core::arch::asm!(
                "add {0}, 1", "add {1}, 1", "add {2}, 1", "add {3}, 1",
                "add {4}, 1", "add {5}, 1", "add {6}, 1", "add {7}, 1",
                "add {0}, 1", "add {1}, 1", "add {2}, 1", "add {3}, 1",
                "add {4}, 1", "add {5}, 1", "add {6}, 1", "add {7}, 1",
                inout(reg) x[0], inout(reg) x[1], inout(reg) x[2], inout(reg) x[3],
                inout(reg) x[4], inout(reg) x[5], inout(reg) x[6], inout(reg) x[7],
                options(nomem, nostack),
            );
        }
    }
    x.iter().fold(0, |a, &b| a ^ b)
}

/// ns per application of `f` in `K` interleaved chains of `ops` applications in all
/// (`K` = 1: its latency; more: its throughput).
fn float_op<const K: usize>(rounds: usize, ops: usize, f: impl Fn(f64) -> f64) -> f64 {
    per_op(rounds, ops, |n| {
        let mut x: [f64; K] = core::array::from_fn(|i| black_box(1.3 + 0.01 * i as f64));
        for _ in 0..n / K {
            for v in &mut x {
                *v = f(*v);
            }
        }
        x.iter().fold(0, |a, v| a ^ v.to_bits())
    })
}

/// The cache sizes the operating system reports for the first core (Linux).
fn caches() -> Vec<String> {
    let mut found = Vec::new();
    for index in 0..8 {
        let dir = format!("/sys/devices/system/cpu/cpu0/cache/index{index}");
        let read = |f: &str| std::fs::read_to_string(format!("{dir}/{f}")).ok();
        let (Some(level), Some(kind), Some(size)) = (read("level"), read("type"), read("size"))
        else {
            break;
        };
        let shared = read("shared_cpu_list").unwrap_or_default();
        found.push(format!(
            "L{} {} {} (cpus {})",
            level.trim(),
            kind.trim(),
            size.trim(),
            shared.trim()
        ));
    }
    found
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Streams over `megabytes` of memory until killed: a co-runner that takes the shared L3
/// from whatever runs on the other cores, as another tenant of the machine would
/// (`cargo bench --bench memory_latency -- --stream 32`, used by `benches/campaign.sh`).
fn stream(megabytes: usize) -> ! {
    let n = megabytes.max(1) * (1 << 20) / 8;
    let mut a: Vec<u64> = (0..n as u64).collect();
    let mut sum = 0u64;
    loop {
        for x in a.iter_mut().step_by(8) {
            sum = sum.wrapping_add(*x);
            *x = sum;
        }
        black_box(sum);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(k) = args.iter().position(|a| a == "--stream") {
        stream(args.get(k + 1).and_then(|m| m.parse().ok()).unwrap_or(32));
    }
    let rounds = env_usize("MEMORY_LATENCY_ROUNDS", 7).max(1);
    let loads = env_usize("MEMORY_LATENCY_LOADS", 1 << 23).max(64);
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    println!("CPU: {model}");
    for cache in caches() {
        println!("  {cache}");
    }
    let clock = if cpu_time::ThreadTime::try_now().is_ok() {
        "CPU time of the thread"
    } else {
        "wall clock"
    };
    println!("median of {rounds} rounds of {loads} operations each, timed by the {clock}\n");

    // The clock, from a chain of one-cycle additions.
    #[cfg(target_arch = "x86_64")]
    let (cycle_ns, add_throughput) = (
        per_op(rounds, loads * 4, add_chain),
        per_op(rounds, loads * 4, add_chains),
    );
    #[cfg(not(target_arch = "x86_64"))]
    let (cycle_ns, add_throughput) = (f64::NAN, f64::NAN);
    let cycles = |ns: f64| ns / cycle_ns;

    let xoshiro = per_op(rounds, loads * 4, |n| {
        let mut r = Xoshiro::new(7);
        let mut acc = 0u64;
        for _ in 0..n {
            acc = acc.wrapping_add(r.next_u64());
        }
        acc
    });
    let xoshiro4 = per_op(rounds, loads * 4, |n| {
        let mut r: [Xoshiro; 4] = core::array::from_fn(|i| Xoshiro::new(7 + i as u64));
        let mut acc = 0u64;
        for _ in 0..n / 4 {
            for g in &mut r {
                acc = acc.wrapping_add(g.next_u64());
            }
        }
        acc
    });
    let a = 1.0 + 1e-9;
    let add = float_op::<1>(rounds, loads, move |x| x + a);
    let add8 = float_op::<8>(rounds, loads, move |x| x + a);
    let mul = float_op::<1>(rounds, loads, move |x| x * a);
    let mul8 = float_op::<8>(rounds, loads, move |x| x * a);
    // x ↦ 2/x and x ↦ 1.5 √x keep ordinary operands throughout (a 2-cycle and a fixed
    // point 2.25).
    let div = float_op::<1>(rounds, loads, |x| 2.0 / x);
    let div8 = float_op::<8>(rounds, loads, |x| 2.0 / x);
    let sqrt_mul = float_op::<1>(rounds, loads, |x| x.sqrt() * 1.5);
    let sqrt_mul8 = float_op::<8>(rounds, loads, |x| x.sqrt() * 1.5);
    println!(
        "| operation | dependent chain: ns (cycles) | independent: ns (cycles) per operation |"
    );
    println!("|---|---|---|");
    let cell = |ns: f64| format!("{ns:.3} ({:.1})", cycles(ns));
    println!(
        "| integer add (the clock: {:.2} GHz; 8 chains) | {} | {} |",
        1.0 / cycle_ns,
        cell(cycle_ns),
        cell(add_throughput)
    );
    println!(
        "| xoshiro256++ step (4 generators) | {} | {} |",
        cell(xoshiro),
        cell(xoshiro4)
    );
    println!("| f64 add (8 chains) | {} | {} |", cell(add), cell(add8));
    println!(
        "| f64 multiply (8 chains) | {} | {} |",
        cell(mul),
        cell(mul8)
    );
    println!("| f64 divide (8 chains) | {} | {} |", cell(div), cell(div8));
    println!(
        "| f64::sqrt then multiply (8 chains) | {} | {} |",
        cell(sqrt_mul),
        cell(sqrt_mul8)
    );
    println!(
        "| f64::sqrt alone (the line above less a multiply) | {} | |",
        cell(sqrt_mul - mul)
    );
    println!();

    let mut rng = Xoshiro::new(0x5eed);
    println!(
        "| entries (16 B) | footprint | dependent, 4 KiB pages | dependent, huge pages advised \
         | k = 2 | k = 4 | k = 8 | k = 16 | gather | dependent / (k = 16) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for n in [1_000usize, 10_000, 100_000, 275_000, 1_000_000, 10_000_000] {
        let small = cycle(n, false, &mut rng);
        let plain = per_op(rounds, loads, |l| u64::from(chase::<1>(&small, [0], l)));
        drop(small);
        let entries = cycle(n, true, &mut rng);
        let dependent = per_op(rounds, loads, |l| u64::from(chase::<1>(&entries, [0], l)));
        let k2 = chains::<2>(&entries, rounds, loads);
        let k4 = chains::<4>(&entries, rounds, loads);
        let k8 = chains::<8>(&entries, rounds, loads);
        let k16 = chains::<16>(&entries, rounds, loads);
        let all = per_op(rounds, loads, |l| u64::from(gather(&entries, l)));
        let bytes = n * core::mem::size_of::<Entry>();
        let footprint = if bytes >= 1 << 20 {
            format!("{:.1} MiB", bytes as f64 / f64::from(1 << 20))
        } else {
            format!("{:.0} KiB", bytes as f64 / 1024.0)
        };
        let cell = |ns: f64| format!("{ns:.2} ns ({:.0} cy)", cycles(ns));
        println!(
            "| {n} | {footprint} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            cell(plain),
            cell(dependent),
            cell(k2),
            cell(k4),
            cell(k8),
            cell(k16),
            cell(all),
            dependent / k16
        );
    }
}
