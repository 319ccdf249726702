//! The per-grasp JSONL file: appended as the run goes, read back line by line to resume and merge.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use anyhow::{Context, Result, bail};
use sha2::{Digest, Sha256};

use crate::report::record::GraspRecord;

/// Calls `each` for every complete record of an earlier run, in file order, and returns the
/// byte length of that complete part: a torn last line (a killed run), or a last line without
/// its newline, is not part of it. A grasp is never read twice: a byte-identical repeat is
/// dropped with a warning, a repeat with another result is an error naming both lines.
pub fn for_each_record(path: &Path, mut each: impl FnMut(GraspRecord, &str) -> Result<()>) -> Result<u64> {
    if !path.exists() {
        return Ok(0);
    }
    let mut unique = UniqueRecords::new(path);
    let complete = read_records(path, |record, line, number| {
        if unique.first(&record, line, number)? {
            each(record, line)?;
        }
        Ok(())
    })?;
    unique.warn_dropped();
    Ok(complete)
}

/// Tells a grasp's first record from repeats of it (the same object and grasp index).
pub struct UniqueRecords {
    path: std::path::PathBuf,
    /// The line of each grasp's first record and the SHA-256 of its text.
    seen: HashMap<(String, usize), (usize, [u8; 32])>,
    /// Byte-identical repeats dropped: how many, and the first one's line and original.
    dropped: usize,
    first_dropped: Option<(usize, usize)>,
}

impl UniqueRecords {
    pub fn new(path: &Path) -> Self {
        UniqueRecords { path: path.to_path_buf(), seen: HashMap::new(), dropped: 0, first_dropped: None }
    }

    /// Whether the record on line `number` is its grasp's first; a repeat with other bytes is an error.
    pub fn first(&mut self, record: &GraspRecord, line: &str, number: usize) -> Result<bool> {
        let digest: [u8; 32] = Sha256::digest(line.as_bytes()).into();
        match self.seen.entry((record.object.clone(), record.grasp_index)) {
            Entry::Vacant(slot) => {
                slot.insert((number, digest));
                Ok(true)
            }
            Entry::Occupied(first) if first.get().1 == digest => {
                self.dropped += 1;
                self.first_dropped.get_or_insert((number, first.get().0));
                Ok(false)
            }
            Entry::Occupied(first) => bail!(
                "{}: line {number} is a second record of object {} grasp {} (the first is line {}) with another result: two runs \
                 wrote into this folder; keep one of them (e.g. evaluate again into a new --out)",
                self.path.display(),
                record.object,
                record.grasp_index,
                first.get().0
            ),
        }
    }

    /// Says on stderr how many byte-identical repeats were dropped.
    pub fn warn_dropped(&self) {
        if let Some((line, original)) = self.first_dropped {
            eprintln!(
                "mjgrasp: warning: {}: {} repeated record(s) dropped, each byte-identical to its grasp's first (line {line} repeats line {original})",
                self.path.display(),
                self.dropped
            );
        }
    }
}

/// Calls `each` with every complete record, its line and line number; returns the complete part's length.
fn read_records(path: &Path, mut each: impl FnMut(GraspRecord, &str, usize) -> Result<()>) -> Result<u64> {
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
            Ok(record) if terminated => each(record, line.trim_end(), number)?,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn record_line(object: &str, grasp: usize, steps: u64) -> String {
        serde_json::json!({
            "schema": "mjgrasp.grasp/2", "object": object, "class": "Mug", "grasp_index": grasp, "success": true,
            "failed_stage": null, "reason": null, "label": null, "score": null,
            "measurements": {"start_penetration": 0.0, "closed_gap": 0.05, "contacts_after_close": 4, "closing_rotation": 0.0,
                             "contacts_final": 4, "displacement": 0.0, "rotation": 0.0, "hand_object_distance": 0.0},
            "steps": steps, "protocol": "lift", "protocol_version": 3, "seed": 0, "mjgrasp_version": "0.11.0", "mujoco_version": "3.17.0"
        })
        .to_string()
    }

    #[test]
    fn a_grasp_is_read_once_and_a_different_repeat_is_refused_naming_both_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("grasps.jsonl");
        let (a, b) = (record_line("mug", 0, 10), record_line("mug", 1, 10));
        std::fs::write(&path, format!("{a}\n{b}\n{a}\n")).unwrap();
        let mut read = Vec::new();
        for_each_record(&path, |r, _| {
            read.push(r.grasp_index);
            Ok(())
        })
        .unwrap();
        assert_eq!(read, vec![0, 1], "the byte-identical repeat is dropped");
        std::fs::write(&path, format!("{a}\n{b}\n{}\n", record_line("mug", 0, 11))).unwrap();
        let e = for_each_record(&path, |_, _| Ok(())).unwrap_err().to_string();
        assert!(e.contains("grasps.jsonl: line 3 is a second record of object mug grasp 0 (the first is line 1)"), "{e}");
    }
}
