//! Sizes beyond the machine, refused before anything is allocated.
//!
//! A simulation's memory grows as particles × bytes per particle, for every ESMC replica that
//! runs at once. The bytes per particle below are the growth of the peak resident memory from
//! N = 10⁵ to 10⁶ (`/usr/bin/time`, `docs/performance.md`, "Peak memory of a state point"),
//! the larger of disks and spheres and of resident and allocated, rounded up by a quarter for
//! the allocator's slack. A run whose estimate exceeds the memory the operating system
//! reports available is refused with the estimate; so are replica and window counts that
//! would run for days without a better answer.

use super::{MethodSettings, PointRequest};
use crate::error::{Error, Result};

/// ESMC's peak bytes per particle of one replica (resident growth measured 38 for disks, 45
/// for spheres; 56 allocated in 3D, `docs/performance.md`; spins add 24).
pub const ESMC_BYTES_PER_PARTICLE: u64 = 70;
/// Event-driven MD's peak bytes per particle (measured 337 for disks, 352 for spheres; spins
/// add 24).
pub const MD_BYTES_PER_PARTICLE: u64 = 440;
pub use crate::replicas::MAX_REPLICAS;
/// The most measurement windows: beyond this windows hold too few collisions to be
/// independent, and the Γ-method's cost grows without a better error bar.
pub const MAX_WINDOWS: usize = 100_000;

/// The memory the operating system reports available (Linux: `MemAvailable` of
/// `/proc/meminfo`), `None` where it does not say.
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The estimated peak memory of the request in bytes: 0 for theory.
pub fn estimated_bytes(request: &PointRequest) -> u64 {
    let spin = if request.point.rough.is_some() { 24 } else { 0 };
    match &request.method {
        MethodSettings::Esmc(s) => {
            let at_once = s.config.replicas.min(threads()).max(1) as u64;
            (s.config.particles as u64)
                .saturating_mul(ESMC_BYTES_PER_PARTICLE + spin)
                .saturating_mul(at_once)
        }
        MethodSettings::Md(s) => {
            let at_once = s.config.replicas.min(threads()).max(1) as u64;
            (s.config.particles as u64)
                .saturating_mul(MD_BYTES_PER_PARTICLE + spin)
                .saturating_mul(at_once)
        }
        MethodSettings::Grad | MethodSettings::NavierStokes | MethodSettings::EnskogGrad => 0,
    }
}

/// How many replicas run at once.
fn threads() -> usize {
    #[cfg(feature = "rayon")]
    return rayon::current_num_threads();
    #[cfg(not(feature = "rayon"))]
    1
}

/// Refuses replica and window counts beyond [`MAX_REPLICAS`] and [`MAX_WINDOWS`], and a
/// run whose [`estimated_bytes`] exceed [`available_bytes`].
pub fn check(request: &PointRequest) -> Result<()> {
    let too_many = |replicas: usize| {
        (replicas > MAX_REPLICAS).then(|| Error::TooLarge {
            name: "replicas",
            value: replicas as f64,
            reason: format!(
                "at most {MAX_REPLICAS} replicas per point; for more independent runs, sweep \
                 over seeds"
            ),
        })
    };
    let (particles, windows) = match &request.method {
        MethodSettings::Esmc(s) => {
            if let Some(e) = too_many(s.config.replicas) {
                return Err(e);
            }
            (s.config.particles, s.run.windows)
        }
        MethodSettings::Md(s) => {
            if let Some(e) = too_many(s.config.replicas) {
                return Err(e);
            }
            (s.config.particles, s.run.windows)
        }
        MethodSettings::Grad | MethodSettings::NavierStokes | MethodSettings::EnskogGrad => {
            return Ok(());
        }
    };
    if windows > MAX_WINDOWS {
        return Err(Error::TooLarge {
            name: "windows",
            value: windows as f64,
            reason: format!(
                "at most {MAX_WINDOWS} measurement windows; 20 to 100 give the error bars \
                 (docs/model.md, \"Error bars\")"
            ),
        });
    }
    let need = estimated_bytes(request);
    if let Some(have) = available_bytes()
        && need > have
    {
        let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
        return Err(Error::TooLarge {
            name: "particles",
            value: particles as f64,
            reason: format!(
                "the run needs about {:.1} GiB ({} bytes per particle{}), and {:.1} GiB are \
                 available; use at most {} particles",
                gib(need),
                need / (particles.max(1) as u64),
                if matches!(request.method, MethodSettings::Esmc(_)) {
                    ", for the replicas that run at once"
                } else {
                    ""
                },
                gib(have),
                (particles as u128 * have as u128 / need.max(1) as u128) as u64
            ),
        });
    }
    Ok(())
}
