//! `--checkpoint PATH` of the rheology driver: the solvers' states and the run's progress in
//! one CBOR file, rewritten atomically at every measurement window's end.
//!
//! CBOR (ciborium) stores every f64 bit for bit, infinities included, so a run continued from
//! the file is the uninterrupted run. The file also holds the flags of the run that wrote it,
//! and a run with other flags refuses it instead of continuing someone else's state.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

use granular_rheology::{Error, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes `(flags, value)` to `path`: into a temporary file beside it, flushed to the disk,
/// then renamed over it, so that a kill at any moment leaves the previous checkpoint whole.
pub fn write<T: Serialize + ?Sized>(path: &Path, flags: &str, value: &T) -> Result<()> {
    let tmp = path.with_file_name(format!(
        "{}.tmp",
        path.file_name()
            .map_or("checkpoint".into(), |n| n.to_string_lossy())
    ));
    let file = File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
    let mut out = BufWriter::new(file);
    ciborium::into_writer(&(flags, value), &mut out).map_err(|e| io_error(&tmp, e))?;
    out.flush().map_err(|e| io_error(&tmp, e))?;
    let file = out.into_inner().map_err(|e| io_error(&tmp, e))?;
    file.sync_all().map_err(|e| io_error(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| io_error(path, e))
}

/// The value saved at `path`, if the file exists; an error when it belongs to a run with
/// other flags or cannot be read.
pub fn read<T: DeserializeOwned>(path: &Path, flags: &str) -> Result<Option<T>> {
    let file = match File::open(path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_error(path, e)),
    };
    let (saved, value): (String, T) = ciborium::from_reader(BufReader::new(file))
        .map_err(|e| io_error(path, format!("not a checkpoint of this driver ({e})")))?;
    if saved != flags {
        return Err(io_error(
            path,
            format!(
                "--checkpoint: the file holds another run (flags '{saved}'); \
                 give the same flags, or another path to start afresh"
            ),
        ));
    }
    Ok(Some(value))
}
