//! `mjgrasp merge`: joins the output folders of the shards of one run into the folder an
//! unsharded run writes — the same records in the same order, and the same summary.

use std::fs::File;
use std::io::{BufRead, BufReader, Lines};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::inputs::fingerprint::check_unchanged;
use crate::report::jsonl::{RecordWriter, UniqueRecords};
use crate::report::record::GraspRecord;
use crate::report::summary::{RunSummary, TallyCounter};
use crate::report::timings::RunTiming;
use crate::report::{RESULTS_FILE, SUMMARY_FILE};

/// One shard's output: its summary and its records, read in order.
struct ShardOutput {
    dir: PathBuf,
    summary: RunSummary,
    lines: std::iter::Peekable<Lines<BufReader<File>>>,
    /// Lines taken so far, and each grasp's first record (a grasp is merged once).
    taken: usize,
    unique: UniqueRecords,
}

impl ShardOutput {
    fn open(dir: &Path) -> Result<Self> {
        let path = dir.join(SUMMARY_FILE);
        let summary = RunSummary::read(&path).context("is the shard finished?")?;
        let results = dir.join(RESULTS_FILE);
        let file = File::open(&results).with_context(|| format!("{}: cannot open", results.display()))?;
        Ok(ShardOutput { dir: dir.to_path_buf(), summary, lines: BufReader::new(file).lines().peekable(), taken: 0, unique: UniqueRecords::new(&results) })
    }

    /// The next record lines while they belong to `object`, verbatim.
    fn take_object(&mut self, object: &str) -> Result<Vec<(String, GraspRecord)>> {
        let mut taken = Vec::new();
        while let Some(line) = self.lines.peek() {
            let line = line.as_ref().map_err(|e| anyhow::anyhow!("{}: {e}", self.dir.display()))?;
            let record: GraspRecord =
                serde_json::from_str(line).with_context(|| format!("{}: a line is not a grasp record", self.dir.join(RESULTS_FILE).display()))?;
            if record.object != object {
                break;
            }
            let line = line.clone();
            self.lines.next();
            self.taken += 1;
            if self.unique.first(&record, &line, self.taken)? {
                taken.push((line, record));
            }
        }
        Ok(taken)
    }
}

/// Merges the shard folders `dirs` (any order) into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<RunSummary> {
    let mut shards: Vec<ShardOutput> = dirs.iter().map(|d| ShardOutput::open(d)).collect::<Result<_>>()?;
    check_complete_set(&mut shards)?;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let _lock = crate::folder_lock::lock_folder(out)?;
    let mut writer = RecordWriter::resume(&out.join(RESULTS_FILE), 0)?;
    let longest = shards.iter().map(|s| s.summary.inputs.len()).max().unwrap_or(0);
    let mut total = TallyCounter::for_protocol(&shards[0].summary.protocol);
    let (mut objects, mut errors, mut inputs) = (Vec::new(), Vec::new(), Vec::new());
    // Shard i holds the objects i, i + n, i + 2n, … of the whole run: interleave them back.
    for position in 0..longest {
        for shard in shards.iter_mut() {
            let Some(name) = shard.summary.inputs.get(position).cloned() else { continue };
            inputs.push(name.clone());
            if let Some(error) = shard.summary.errors.iter().find(|e| e.object == name) {
                errors.push(error.clone());
                continue;
            }
            let summary = shard
                .summary
                .objects
                .iter()
                .find(|o| o.object == name)
                .cloned()
                .with_context(|| format!("{}: {name} is neither evaluated nor failed in its summary", shard.dir.display()))?;
            for (line, record) in shard.take_object(&name)? {
                writer.write_line(&line)?;
                total.add(&record);
            }
            objects.push(summary);
        }
    }
    writer.flush()?;
    shards.iter().for_each(|s| s.unique.warn_dropped());
    let first = &shards[0].summary;
    let timings: Vec<RunTiming> = shards.iter().filter_map(|s| s.summary.timing).collect();
    let sources = shards.iter().flat_map(|s| s.summary.sources.clone()).collect();
    // The shards' files together; a run-level file (protocol, gripper) read with other bytes by
    // two shards makes them two runs.
    let input_files = shards.iter().try_fold(Vec::new(), |union, s| check_unchanged(&union, &s.summary.input_files))?;
    let merged =
        RunSummary { shard: None, inputs, sources, input_files, objects, errors, total: total.tally(), timing: RunTiming::combined(&timings), ..first.clone() };
    merged.write(&out.join(SUMMARY_FILE))?;
    Ok(merged)
}

/// The folders must be shards 0..n−1 of one n-way split of one run (same protocol, seed,
/// decomposition and versions); sorts them by shard index.
fn check_complete_set(shards: &mut [ShardOutput]) -> Result<()> {
    if shards.is_empty() {
        bail!("merge needs the output folders of the shards");
    }
    for s in shards.iter() {
        if s.summary.shard.is_none() {
            bail!("{}: not a shard (run with --shard i/n)", s.dir.display());
        }
    }
    shards.sort_by_key(|s| s.summary.shard.map(|x| x.index));
    let count = shards[0].summary.shard.map(|x| x.count).unwrap_or(0);
    let reference = &shards[0].summary;
    for (i, s) in shards.iter().enumerate() {
        let shard = s.summary.shard.expect("checked");
        if shard.count != count || shard.index != i || shards.len() != count {
            bail!(
                "{}: shard {}/{}; merge needs each of the shards 0/{count} … {}/{count} exactly once",
                s.dir.display(),
                shard.index,
                shard.count,
                count.saturating_sub(1)
            );
        }
        let same = s.summary.protocol == reference.protocol
            && s.summary.seed == reference.seed
            && s.summary.decomposition == reference.decomposition
            && s.summary.mjgrasp_version == reference.mjgrasp_version;
        if !same {
            bail!("{}: another run than {} (protocol, seed, decomposition or version differ)", s.dir.display(), shards[0].dir.display());
        }
    }
    Ok(())
}
