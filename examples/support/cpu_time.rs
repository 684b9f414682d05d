//! CPU time for the measuring examples: a cost that other jobs on a shared machine disturb
//! far less than the wall clock. Included with `#[path]` by each example that needs it.

/// Seconds of CPU time used so far by the calling thread, where the platform reports it.
pub fn thread_seconds() -> Option<f64> {
    ::cpu_time::ThreadTime::try_now()
        .ok()
        .map(|t| t.as_duration().as_secs_f64())
}

/// Seconds of CPU time used so far by the whole process (all threads), where reported.
pub fn process_seconds() -> Option<f64> {
    ::cpu_time::ProcessTime::try_now()
        .ok()
        .map(|t| t.as_duration().as_secs_f64())
}
