//! The per-grasp JSONL file: appended as the run goes, read back line by line to resume and merge.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::report::record::GraspRecord;

/// Calls `each` for every complete record of an earlier run, in file order, and returns the
/// byte length of that complete part: a torn last line (a killed run), or a last line without
/// its newline, is not part of it.
pub fn for_each_record(path: &Path, mut each: impl FnMut(GraspRecord, &str) -> Result<()>) -> Result<u64> {
    if !path.exists() {
        return Ok(0);
    }
    let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut reader = BufReader::new(file);
    let (mut line, mut complete, mut number) = (String::new(), 0u64, 0usize);
    loop {
        line.clear();
        let read = reader.read_line(&mut line).with_context(|| format!("{}: cannot read", path.display()))?;
        if read == 0 {
            return Ok(complete);
        }
        number += 1;
        let terminated = line.ends_with('\n');
        match serde_json::from_str::<GraspRecord>(line.trim_end()) {
            Ok(record) if terminated => each(record, line.trim_end())?,
            Ok(_) => return Ok(complete),
            Err(_) if !terminated => return Ok(complete),
            Err(e) => bail!("{}: line {number} is not a grasp record: {e}", path.display()),
        }
        complete += read as u64;
    }
}

/// Appends records (and `timings.jsonl` rows) and flushes after each batch, so finished work
/// survives a crash.
pub struct RecordWriter {
    out: BufWriter<File>,
}

impl RecordWriter {
    /// Opens `path` for appending after its first `keep` bytes (dropping a torn last line).
    pub fn resume(path: &Path, keep: u64) -> Result<Self> {
        let file =
            OpenOptions::new().create(true).write(true).truncate(false).open(path).with_context(|| format!("{}: cannot open for writing", path.display()))?;
        file.set_len(keep).with_context(|| format!("{}: cannot truncate", path.display()))?;
        let file = OpenOptions::new().append(true).open(path).with_context(|| format!("{}: cannot append", path.display()))?;
        Ok(Self { out: BufWriter::new(file) })
    }

    pub fn write_batch(&mut self, records: &[GraspRecord]) -> Result<()> {
        for r in records {
            self.write_line(&encode(r)?)?;
        }
        self.flush()
    }

    /// Writes one already-encoded record line (merging copies lines verbatim).
    pub fn write_line(&mut self, line: &str) -> Result<()> {
        self.out.write_all(line.as_bytes())?;
        self.out.write_all(b"\n")?;
        Ok(())
    }

    pub fn flush(&mut self) -> Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_data()?;
        Ok(())
    }
}

/// One record as its JSON line (without the newline).
pub fn encode(record: &GraspRecord) -> Result<String> {
    Ok(serde_json::to_string(record)?)
}
