//! Checkpoints of a point's run (`checkpoint` feature): the solvers' states and the run's
//! progress in one CBOR file, rewritten atomically at every measurement window's end.
//!
//! CBOR stores every f64 bit for bit, infinities included, so a run continued from the file
//! is the uninterrupted run (`tools/checkpoint-kill.sh` kills one at random moments and checks
//! this). The file also holds the request that wrote it, and a run of another request refuses
//! it instead of continuing someone else's state.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;
use std::sync::Mutex;

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::PointRequest;
use super::run::{PointRule, PointShear};
use crate::dim::{Dim, Dimension};
use crate::edmd::{Edmd, EdmdConfig};
use crate::error::{Error, Result};
use crate::esmc::{Esmc, EsmcConfig, combine_replicas, finished_replicas};
use crate::mixture::DiscreteMixture;
use crate::observe::ReducedUnits;
use crate::run::{RunPlan, RunReport};
use crate::solver::{RunProgress, run_with_checkpoints};

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The text that ties a checkpoint to its request: every input after defaults.
fn identity(request: &PointRequest) -> String {
    format!("{request:?}")
}

/// Writes `(identity, value)` to `path`: into a temporary file beside it, flushed to the
/// disk, then renamed over it, so that a kill at any moment leaves the previous checkpoint
/// whole.
pub fn write<T: Serialize + ?Sized>(path: &Path, identity: &str, value: &T) -> Result<()> {
    let tmp = path.with_file_name(format!(
        "{}.tmp",
        path.file_name()
            .map_or("checkpoint".into(), |n| n.to_string_lossy())
    ));
    let file = File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
    let mut out = BufWriter::new(file);
    ciborium::into_writer(&(identity, value), &mut out).map_err(|e| io_error(&tmp, e))?;
    out.flush().map_err(|e| io_error(&tmp, e))?;
    let file = out.into_inner().map_err(|e| io_error(&tmp, e))?;
    file.sync_all().map_err(|e| io_error(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| io_error(path, e))
}

/// The value saved at `path`, if the file exists; an error when it belongs to another
/// request or cannot be read.
pub fn read<T: DeserializeOwned>(path: &Path, identity: &str) -> Result<Option<T>> {
    let file = match File::open(path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_error(path, e)),
    };
    let (saved, value): (String, T) = ciborium::from_reader(BufReader::new(file))
        .map_err(|e| io_error(path, format!("not a checkpoint of a state point ({e})")))?;
    if saved != identity {
        return Err(io_error(
            path,
            "the checkpoint holds another run (other inputs); give the same inputs, or \
             another path to start afresh",
        ));
    }
    Ok(Some(value))
}

/// The replicas of [`Esmc::run_replicas`], each on its own thread, with one checkpoint file
/// holding every replica's latest state and progress.
pub(super) fn checkpointed_esmc<const D: usize, K: PointRule, S: PointShear<D>>(
    request: &PointRequest,
    path: &Path,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
    config: EsmcConfig,
    plan: &RunPlan,
) -> Result<RunReport<D>>
where
    Dim<D>: Dimension,
{
    type Saved<const D: usize, K, S> = Vec<Option<(Esmc<D, K, S>, RunProgress<D>)>>;
    let id = identity(request);
    let mut saved: Saved<D, K, S> = read(path, &id)?.unwrap_or_default();
    saved.resize_with(config.replicas, || None);
    let slots = Mutex::new(saved);
    let run_one = |r: usize| -> Result<RunReport<D>> {
        let resumed = slots.lock().expect("no thread panics holding it")[r].take();
        let (mut solver, progress) = match resumed {
            Some((solver, progress)) => (solver, Some(progress)),
            None => (
                Esmc::builder(mix)
                    .rule(rule.clone())
                    .shear(shear)
                    .config(config)
                    .replica(r as u64)
                    .build()?,
                None,
            ),
        };
        run_with_checkpoints(&mut solver, plan, &mut (), progress, &mut |s, p| {
            let mut slots = slots.lock().expect("no thread panics holding it");
            slots[r] = Some((s.clone(), p.clone()));
            write(path, &id, &*slots)
        })
    };
    let reports = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..config.replicas)
            .map(|r| scope.spawn(move || run_one(r)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a replica thread panicked"))
            .collect::<Vec<_>>()
    });
    // As in `Esmc::run_replicas`: after a stop, the replicas without a finished window are
    // left out, and the run counts as stopped.
    let (reports, dropped) = finished_replicas(reports, plan.stop.is_stopped(), |r| r)?;
    let mut combined = combine_replicas(&ReducedUnits::of(mix), reports)?;
    combined.stopped |= dropped;
    Ok(combined)
}

/// An MD run that saves its state at every window's end and continues from the file.
pub(super) fn checkpointed_md<const D: usize, K: PointRule, S: PointShear<D>>(
    request: &PointRequest,
    path: &Path,
    mix: &DiscreteMixture<D>,
    shear: S,
    rule: K,
    config: EdmdConfig,
    plan: &RunPlan,
) -> Result<(Edmd<D, K, S>, RunReport<D>)>
where
    Dim<D>: Dimension,
{
    let id = identity(request);
    let (mut md, progress) = match read::<(Edmd<D, K, S>, RunProgress<D>)>(path, &id)? {
        Some((md, progress)) => (md, Some(progress)),
        None => (Edmd::with_rule(mix, shear, rule, config)?, None),
    };
    let report = run_with_checkpoints(&mut md, plan, &mut (), progress, &mut |s, p| {
        write(path, &id, &(s, p))
    })?;
    Ok((md, report))
}
