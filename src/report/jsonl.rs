//! The per-grasp JSONL file: appended as the run goes, read back to resume.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::report::record::{GraspRecord, RecordKey};

/// Reads the complete records of an earlier run; a torn last line (a killed run) is dropped.
pub fn read_records(path: &Path) -> Result<Vec<GraspRecord>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let lines: Vec<String> = BufReader::new(file).lines().collect::<std::io::Result<_>>()?;
    let mut records = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        match serde_json::from_str::<GraspRecord>(line) {
            Ok(r) => records.push(r),
            Err(_) if i + 1 == lines.len() => break,
            Err(e) => bail!("{}: line {} is not a grasp record: {e}", path.display(), i + 1),
        }
    }
    Ok(records)
}

/// Appends records and flushes after each batch, so finished work survives a crash.
pub struct RecordWriter {
    out: BufWriter<File>,
}

impl RecordWriter {
    /// Opens `path` for appending, first rewriting it to hold exactly `kept` (drops a torn line).
    pub fn resume(path: &Path, kept: &[GraspRecord]) -> Result<Self> {
        let mut bytes = Vec::new();
        encode(kept, &mut bytes)?;
        crate::atomic::write_atomic(path, &bytes)?;
        let file = OpenOptions::new().append(true).open(path).with_context(|| format!("{}: cannot append", path.display()))?;
        Ok(Self { out: BufWriter::new(file) })
    }

    pub fn write_batch(&mut self, records: &[GraspRecord]) -> Result<()> {
        encode(records, &mut self.out)?;
        self.out.flush()?;
        Ok(())
    }
}

/// One JSON line per record.
fn encode(records: &[GraspRecord], out: &mut impl Write) -> Result<()> {
    for r in records {
        serde_json::to_writer(&mut *out, r)?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

pub fn keys(records: &[GraspRecord]) -> HashSet<RecordKey> {
    records.iter().map(GraspRecord::key).collect()
}
