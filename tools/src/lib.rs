//! Helpers shared by the documentation generators in `src/bin/`: `tradeoff` (the page
//! `docs/speed-accuracy.md`), `paper_figures` (the reference paper's figures in
//! `docs/figures`) and `error_calibration` (the check of the error bars against the scatter of
//! independent runs). Run them from the repository's root:
//!
//! ```text
//! cargo run --release -p granular-rheology-tools --bin paper_figures -- --quick
//! ```

pub mod cpu_time {
    //! CPU time, a cost that other jobs on a shared machine disturb far less than the wall
    //! clock.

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
}
