//! Helpers shared by the documentation generators in `src/bin/`: `tradeoff` (the page
//! `docs/speed-accuracy.md`), `paper_figures` (the reference paper's figures in
//! `docs/figures`) and `error_calibration` (the check of the error bars against the scatter of
//! independent runs). Run them from the repository's root:
//!
//! ```text
//! cargo run --release -p granular-rheology-tools --bin paper_figures -- --quick
//! ```

/// CPU time, the same clocks as the measuring examples use.
#[path = "../../examples/support/cpu_time.rs"]
pub mod cpu_time;
