//! Command-line driver: the rheology of one state point by one method, through the library's
//! one-point call `point::run_point`. Every flag is explained in `docs/cli.md`; `--help`
//! lists them with units, defaults and ranges.
//!
//! ```text
//! cargo run --release --example rheology -- --method esmc --dim 2 --phi 0.2 --alpha 0.9 \
//!     --mass-ratio 4 --size-ratio 1 --x1 0.5
//! cargo run --release --example rheology -- --method md --species 1:1:0.3 --species 0.5:1:0.3 \
//!     --species 0.25:1:0.4 --alpha-pair 1:3:0.8 --json
//! ```

use std::io::Write as _;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use clap::{CommandFactory, FromArgMatches, parser::ValueSource};
use granular_rheology::Error;
use granular_rheology::point::{PointControl, run_point};

#[path = "support/cli.rs"]
mod cli;
#[path = "support/output.rs"]
mod output;

use cli::Cli;

/// Writes to standard output; a reader that closed the pipe early (`| head`) ends it quietly.
fn emit(text: &str) -> ExitCode {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write the result: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let c = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let given: Vec<String> = matches
        .ids()
        .filter(|id| matches.value_source(id.as_str()) == Some(ValueSource::CommandLine))
        .map(|id| id.to_string())
        .collect();
    let request = match c.request() {
        Ok(r) => r,
        Err(message) => {
            eprintln!("error: {message}");
            return ExitCode::from(2);
        }
    };
    // The first Ctrl-C stops at the next window and keeps what was measured; a second exits.
    let shown = Arc::new(AtomicBool::new(false));
    let progress_line = {
        let shown = shown.clone();
        move |p: &_| {
            shown.store(true, Ordering::Relaxed);
            eprint!("\r{p}   ");
        }
    };
    let control = PointControl {
        checkpoint: c.checkpoint.clone(),
        progress: (!c.quiet && !c.json).then(|| Arc::new(progress_line) as _),
        ..PointControl::default()
    };
    let (stop, presses) = (control.stop.clone(), Arc::new(AtomicUsize::new(0)));
    let _ = ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) > 0 {
            std::process::exit(130);
        }
        stop.stop();
    });
    if let Some(path) = c.checkpoint.as_ref().filter(|p| p.exists() && !c.quiet) {
        eprintln!("note: continuing from {}", path.display());
    }
    let result = run_point(&request, &control);
    if shown.load(Ordering::Relaxed) {
        eprintln!();
    }
    match result {
        Ok(mut report) => {
            report.warnings.extend(c.ignored(&given));
            if !c.quiet && !c.json {
                report
                    .warnings
                    .iter()
                    .for_each(|w| eprintln!("warning: {}", w.message));
            }
            emit(&if c.json {
                output::json(&report)
            } else {
                output::table(&report)
            })
        }
        Err(e) if control.stop.is_stopped() => {
            eprintln!(
                "stopped before two measurement windows had finished: nothing to report ({e})"
            );
            ExitCode::from(130)
        }
        Err(e) => {
            match cli::flags_of(&e) {
                Some(flags) => eprintln!("error: {flags}: {e}"),
                None => eprintln!("error: {e}"),
            }
            if matches!(e, Error::InelasticCollapse { .. }) {
                eprintln!(
                    "hint: MD's guard is --tc T, a contact duration in the units of this \
                           driver (for example --tc 1e-4); see docs/validation.md, \"The collapse guard\""
                );
            }
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
#[path = "support/rheology_tests.rs"]
mod tests;
