//! CPU time for the measuring examples: a cost that other jobs on a shared machine disturb
//! far less than the wall clock. Included with `#[path]` by each example that needs it.

/// Seconds of CPU time used so far by the calling thread, where the platform reports it.
pub fn thread_seconds() -> Option<f64> {
    #[cfg(unix)]
    return clock(libc::CLOCK_THREAD_CPUTIME_ID);
    #[cfg(not(unix))]
    None
}

/// Seconds of CPU time used so far by the whole process (all threads), where reported.
pub fn process_seconds() -> Option<f64> {
    #[cfg(unix)]
    return clock(libc::CLOCK_PROCESS_CPUTIME_ID);
    #[cfg(not(unix))]
    None
}

#[cfg(unix)]
fn clock(id: libc::clockid_t) -> Option<f64> {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec; the call only writes into it.
    let ok = unsafe { libc::clock_gettime(id, &mut t) } == 0;
    ok.then_some(t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64)
}
