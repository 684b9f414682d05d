//! The files of a sweep: where a sweep or shard writes, appending records to them, reading
//! them back for a resume, and merging the files of several shards into one.

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, Write};
use std::path::{Path, PathBuf};

use super::SweepRecord;
use crate::error::{Error, Result};

/// The two output files of a sweep or shard.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepFiles {
    /// The JSON-lines file (the reference for resume and merge).
    pub jsonl: PathBuf,
    /// The CSV file.
    pub csv: PathBuf,
}

impl SweepFiles {
    /// `DIR/STEM.jsonl` and `DIR/STEM.csv`.
    pub fn in_dir(dir: impl AsRef<Path>, stem: &str) -> Self {
        let dir = dir.as_ref();
        Self {
            jsonl: dir.join(format!("{stem}.jsonl")),
            csv: dir.join(format!("{stem}.csv")),
        }
    }
    /// The files of shard `k` of `n`: `DIR/STEM-shard-K-of-N.jsonl` and `.csv`.
    pub fn shard(dir: impl AsRef<Path>, stem: &str, k: usize, n: usize) -> Self {
        Self::in_dir(dir, &format!("{stem}-shard-{k}-of-{n}"))
    }
}

/// The open output files.
pub(super) struct Sink {
    jsonl: File,
    csv: File,
    paths: SweepFiles,
}

impl Sink {
    pub(super) fn open(files: &SweepFiles) -> Result<Self> {
        let open = |p: &Path| {
            OpenOptions::new()
                .append(true)
                .create(true)
                .open(p)
                .map_err(|e| io_error(p, e))
        };
        Ok(Self {
            jsonl: open(&files.jsonl)?,
            csv: open(&files.csv)?,
            paths: files.clone(),
        })
    }
    /// Appends the record to the JSON lines, then to the CSV, flushing both.
    pub(super) fn append(&mut self, record: &SweepRecord) -> Result<()> {
        let line = format!("{}\n", record.to_json());
        self.jsonl
            .write_all(line.as_bytes())
            .and_then(|_| self.jsonl.flush())
            .map_err(|e| io_error(&self.paths.jsonl, e))?;
        let mut row = csv::Writer::from_writer(Vec::new());
        row.write_record(record.csv_row())
            .map_err(|e| csv_error(&self.paths.csv, e))?;
        let row = row
            .into_inner()
            .map_err(|e| io_error(&self.paths.csv, e.into_error()))?;
        self.csv
            .write_all(&row)
            .and_then(|_| self.csv.flush())
            .map_err(|e| io_error(&self.paths.csv, e))
    }
}

fn csv_error(path: &Path, e: csv::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The CSV file of `records`: the header, then one row per record.
fn csv_bytes(path: &Path, records: &[SweepRecord]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(SweepRecord::csv_header())
        .map_err(|e| csv_error(path, e))?;
    for r in records {
        w.write_record(r.csv_row())
            .map_err(|e| csv_error(path, e))?;
    }
    w.into_inner().map_err(|e| io_error(path, e.into_error()))
}

fn io_error(path: &Path, e: std::io::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Reads the records of a sweep's JSON-lines file, checks their fingerprint, drops an
/// unterminated last line (an interrupted write) and rewrites the CSV from the records.
pub(super) fn open_for_append(files: &SweepFiles, fingerprint: &str) -> Result<Vec<SweepRecord>> {
    for dir in [files.jsonl.parent(), files.csv.parent()]
        .into_iter()
        .flatten()
    {
        if !dir.as_os_str().is_empty() {
            fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        }
    }
    let (records, valid_len, total_len) = if files.jsonl.exists() {
        read_jsonl(&files.jsonl)?
    } else {
        (Vec::new(), 0, 0)
    };
    let path = files.jsonl.display().to_string();
    if let Some(r) = records.iter().find(|r| r.fingerprint != fingerprint) {
        return Err(Error::SweepMismatch {
            path,
            expected: fingerprint.to_string(),
            found: r.fingerprint.clone(),
        });
    }
    if valid_len < total_len {
        let file = OpenOptions::new()
            .write(true)
            .open(&files.jsonl)
            .map_err(|e| io_error(&files.jsonl, e))?;
        file.set_len(valid_len)
            .map_err(|e| io_error(&files.jsonl, e))?;
    }
    write_csv(&files.csv, &records)?;
    Ok(records)
}

/// Reads a JSON-lines file: the records, the length in bytes of the complete lines, and the
/// file's length. An unterminated last line that does not parse is left out; any other bad
/// line is an error.
fn read_jsonl(path: &Path) -> Result<(Vec<SweepRecord>, u64, u64)> {
    let mut file = File::open(path).map_err(|e| io_error(path, e))?;
    let total = file
        .seek(std::io::SeekFrom::End(0))
        .map_err(|e| io_error(path, e))?;
    file.rewind().map_err(|e| io_error(path, e))?;
    let mut reader = BufReader::new(file);
    let name = path.display().to_string();
    let mut records = Vec::new();
    let mut valid = 0u64;
    let mut line = String::new();
    let mut number = 0;
    loop {
        line.clear();
        let read = reader.read_line(&mut line).map_err(|e| io_error(path, e))?;
        if read == 0 {
            break;
        }
        number += 1;
        let complete = line.ends_with('\n');
        let text = line.trim();
        if text.is_empty() {
            if complete {
                valid += read as u64;
            }
            continue;
        }
        if !complete {
            // An unterminated last line was cut short by an interruption: its point runs
            // again.
            break;
        }
        records.push(SweepRecord::from_json(text, &name, number)?);
        valid += read as u64;
    }
    Ok((records, valid, total))
}

/// Writes the CSV header and one row per record, replacing the file.
fn write_csv(path: &Path, records: &[SweepRecord]) -> Result<()> {
    fs::write(path, csv_bytes(path, records)?).map_err(|e| io_error(path, e))
}

/// Reads every record of a sweep's JSON-lines file (all complete lines; an interrupted last
/// line is left out).
pub fn read_records(path: impl AsRef<Path>) -> Result<Vec<SweepRecord>> {
    read_jsonl(path.as_ref()).map(|(r, _, _)| r)
}

/// What [`merge`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeSummary {
    /// The common fingerprint (empty when every input was empty).
    pub fingerprint: String,
    /// Records written.
    pub records: usize,
    /// Records left out because another input already held their key.
    pub duplicates: usize,
}

/// Joins the JSON-lines files of several shards (or several runs) of one sweep into `output`,
/// sorted by index, one record per key (the first found), and writes the matching CSV.
///
/// Refuses, with [`Error::SweepMismatch`], inputs whose records carry different fingerprints.
/// The output may be one of the inputs: everything is read before anything is written, and
/// each output file is replaced at once. Use [`Sweep::pending`] on the result to see what is
/// still missing.
///
/// [`Sweep::pending`]: super::Sweep::pending
pub fn merge(inputs: &[impl AsRef<Path>], output: &SweepFiles) -> Result<MergeSummary> {
    if inputs.is_empty() {
        return Err(Error::InvalidSweep {
            reason: "merge needs at least one input file".into(),
        });
    }
    let mut fingerprint: Option<(String, String)> = None;
    let mut keys = HashSet::new();
    let mut merged = Vec::new();
    let mut duplicates = 0;
    for input in inputs {
        let path = input.as_ref();
        for r in read_records(path)? {
            match &fingerprint {
                None => fingerprint = Some((r.fingerprint.clone(), path.display().to_string())),
                Some((expected, _)) if *expected != r.fingerprint => {
                    return Err(Error::SweepMismatch {
                        path: path.display().to_string(),
                        expected: expected.clone(),
                        found: r.fingerprint,
                    });
                }
                Some(_) => {}
            }
            if keys.insert(r.key.clone()) {
                merged.push(r);
            } else {
                duplicates += 1;
            }
        }
    }
    merged.sort_by_key(|r| r.index);
    let mut text = String::new();
    for r in &merged {
        text.push_str(&r.to_json());
        text.push('\n');
    }
    for dir in [output.jsonl.parent(), output.csv.parent()]
        .into_iter()
        .flatten()
    {
        if !dir.as_os_str().is_empty() {
            fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        }
    }
    replace_file(&output.jsonl, text.as_bytes())?;
    replace_file(&output.csv, &csv_bytes(&output.csv, &merged)?)?;
    Ok(MergeSummary {
        fingerprint: fingerprint.map(|f| f.0).unwrap_or_default(),
        records: merged.len(),
        duplicates,
    })
}

impl super::Sweep {
    /// [`merge`] for the files of this sweep only: an input holding a record of another
    /// sweep (another fingerprint) is refused with [`Error::SweepMismatch`] before anything is
    /// written.
    pub fn merge(&self, inputs: &[impl AsRef<Path>], output: &SweepFiles) -> Result<MergeSummary> {
        let expected = self.fingerprint();
        for input in inputs {
            let path = input.as_ref();
            if let Some(r) = read_records(path)?
                .into_iter()
                .find(|r| r.fingerprint != expected)
            {
                return Err(Error::SweepMismatch {
                    path: path.display().to_string(),
                    expected,
                    found: r.fingerprint,
                });
            }
        }
        merge(inputs, output)
    }
}

/// Writes `bytes` to a temporary file next to `path`, then renames it over `path`.
fn replace_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, bytes).map_err(|e| io_error(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| io_error(path, e))
}
