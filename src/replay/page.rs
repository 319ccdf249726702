//! The HTML report's replays and the page written with them. The trials are chosen from each
//! run's records so that a reader can watch what the numbers are made of: where the simulation
//! and the dataset's labels disagree (held but labelled bad, failed but labelled good), a failure
//! of each stage, and successes — taken in turn from each of these kinds and, within a kind, from
//! each object in turn.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use rayon::prelude::*;

use crate::geometry::decomposition::Isolation;
use crate::report::RESULTS_FILE;
use crate::report::html::{Page, PageReplay, render};
use crate::report::jsonl::for_each_record;
use crate::report::paper::{ModelRun, Table};
use crate::report::plots::SvgPlot;
use crate::report::record::GraspRecord;
use crate::report::summary::RunSummary;

/// The frame rate of a report's replays.
pub const REPORT_FPS: f64 = 30.0;

/// A record chosen for replay, and why.
#[derive(Debug, Clone)]
pub struct Chosen {
    pub record: GraspRecord,
    pub why: String,
}

/// Why a record is worth watching; the kinds are taken in this order.
fn kind(record: &GraspRecord) -> (u8, String) {
    let verdict = crate::replay::verdict(record.success, &record.failed_stage);
    match (record.success, record.label) {
        (true, Some(false)) => (0, format!("{verdict}, labelled bad")),
        (false, Some(true)) => (1, format!("{verdict}, labelled good")),
        (false, _) => (2, verdict),
        (true, _) => (3, verdict),
    }
}

/// Up to `count` records of the run's results, spread over kinds and objects.
pub fn choose(run: &Path, count: usize) -> Result<Vec<Chosen>> {
    // kind -> object -> its first `count` records of that kind, in file order.
    let mut kinds: BTreeMap<(u8, String), BTreeMap<String, Vec<GraspRecord>>> = BTreeMap::new();
    for_each_record(&run.join(RESULTS_FILE), |record, _| {
        let objects = kinds.entry(kind(&record)).or_default();
        let list = objects.entry(record.object.clone()).or_default();
        if list.len() < count {
            list.push(record);
        }
        Ok(())
    })?;
    let mut queues: Vec<(String, Vec<GraspRecord>)> = kinds.into_iter().map(|((_, why), objects)| (why, interleave(objects.into_values().collect()))).collect();
    for (_, queue) in &mut queues {
        queue.reverse();
    }
    let mut chosen = Vec::new();
    while chosen.len() < count && queues.iter().any(|(_, q)| !q.is_empty()) {
        for (why, queue) in &mut queues {
            if chosen.len() < count
                && let Some(record) = queue.pop()
            {
                chosen.push(Chosen { record, why: why.clone() });
            }
        }
    }
    Ok(chosen)
}

/// The first of each list, then the second of each, …
fn interleave(lists: Vec<Vec<GraspRecord>>) -> Vec<GraspRecord> {
    let longest = lists.iter().map(Vec::len).max().unwrap_or(0);
    let mut iters: Vec<_> = lists.into_iter().map(Vec::into_iter).collect();
    (0..longest).flat_map(|_| iters.iter_mut().filter_map(Iterator::next).collect::<Vec<_>>()).collect()
}

/// A report page to write.
pub struct PageRequest<'a> {
    pub runs: &'a [ModelRun],
    pub summaries: &'a [RunSummary],
    pub table: &'a Table,
    pub plots: &'a [SvgPlot],
    /// The `.html` file; the replays' `.glb` files go into `replays/` beside it.
    pub out: &'a Path,
    /// Replays on the page, shared out over the runs.
    pub replays: usize,
    pub cache: Option<PathBuf>,
}

/// A page written.
pub struct PageWritten {
    pub bytes: usize,
    pub replays: usize,
    /// Replays chosen but not made, as the page says them.
    pub notes: Vec<String>,
}

/// Chooses, replays and writes the page.
pub fn write_page(request: &PageRequest, worker: &Isolation) -> Result<PageWritten> {
    let per_run = request.replays.div_ceil(request.runs.len().max(1));
    let mut left = request.replays;
    let mut sets = Vec::new();
    for (run, summary) in request.runs.iter().zip(request.summaries) {
        let chosen = choose(&run.dir, per_run.min(left))?;
        left -= chosen.len();
        sets.push(ReplaySet { model: &run.name, run: &run.dir, summary, chosen });
    }
    let folder = request.out.parent().unwrap_or(Path::new(".")).join("replays");
    let (replays, notes) = replay_sets(&sets, &folder, request.cache.clone(), worker);
    let page = Page {
        table: request.table,
        runs: request.runs.iter().map(|r| r.name.as_str()).zip(request.summaries).collect(),
        plots: request.plots,
        replays: &replays,
        replay_notes: &notes,
    };
    let html = render(&page);
    crate::atomic::write_atomic(request.out, html.as_bytes())?;
    Ok(PageWritten { bytes: html.len(), replays: replays.len(), notes })
}

/// Where a model's replays go and what they are made from.
pub(crate) struct ReplaySet<'a> {
    pub model: &'a str,
    pub run: &'a Path,
    pub summary: &'a RunSummary,
    pub chosen: Vec<Chosen>,
}

/// Replays every chosen trial into `out/<model>/` (in parallel), each checked against its
/// record; returns the page's replays and a note for each one that could not be made.
pub(crate) fn replay_sets(sets: &[ReplaySet], out: &Path, cache: Option<PathBuf>, worker: &Isolation) -> (Vec<PageReplay>, Vec<String>) {
    let jobs: Vec<(&ReplaySet, &Chosen)> = sets.iter().flat_map(|set| set.chosen.iter().map(move |c| (set, c))).collect();
    let results: Vec<Result<PageReplay>> = jobs.par_iter().map(|(set, chosen)| replay_one(set, chosen, out, cache.clone(), worker)).collect();
    let mut replays = Vec::new();
    let mut notes = Vec::new();
    for ((set, chosen), result) in jobs.iter().zip(results) {
        match result {
            Ok(replay) => replays.push(replay),
            Err(e) => notes.push(format!("Replay of model {} object {} grasp {} not made: {e:#}", set.model, chosen.record.object, chosen.record.grasp_index)),
        }
    }
    (replays, notes)
}

fn replay_one(set: &ReplaySet, chosen: &Chosen, out: &Path, cache: Option<PathBuf>, worker: &Isolation) -> Result<PageReplay> {
    let record = &chosen.record;
    let object = set.summary.sources.get(&record.object).with_context(|| {
        format!("{}'s summary does not say where object {} is (written before mjgrasp 0.3.1: run it again)", set.run.display(), record.object)
    })?;
    let glb = out.join(file_safe(set.model)).join(format!("{}-{}.glb", record.object, record.grasp_index));
    if let Some(dir) = glb.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    let request = crate::replay::ReplayRequest {
        run: set.run,
        object,
        dataset: set.summary.dataset.as_deref(),
        grasp: record.grasp_index,
        out: &glb,
        fps: REPORT_FPS,
        cache,
    };
    crate::replay::replay(&request, worker)?;
    let bytes = std::fs::read(&glb).with_context(|| format!("{}: cannot read", glb.display()))?;
    Ok(PageReplay {
        model: set.model.to_string(),
        object: record.object.clone(),
        grasp: record.grasp_index,
        why: chosen.why.clone(),
        success: record.success,
        failed_stage: record.failed_stage.clone(),
        reason: record.reason.clone(),
        label: record.label,
        glb: PageReplay::glb_base64(&bytes),
        pair: None,
    })
}

/// A model name as one folder name.
fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(object: &str, grasp: usize, success: bool, stage: Option<&str>, label: Option<bool>) -> GraspRecord {
        let measurements = serde_json::to_value(crate::sim::trial::Measurements::default()).unwrap();
        serde_json::from_value(serde_json::json!({
            "schema": "mjgrasp.grasp/2", "object": object, "class": "Mug", "grasp_index": grasp, "success": success,
            "failed_stage": stage, "reason": null, "label": label, "measurements": measurements, "steps": 1,
            "protocol": "lift", "protocol_version": 1, "seed": 0, "mjgrasp_version": "x", "mujoco_version": "y"
        }))
        .expect("a record")
    }

    #[test]
    fn takes_each_kind_in_turn_and_each_object_within_a_kind() {
        let dir = tempfile::tempdir().unwrap();
        let records = [
            record("a", 0, true, None, Some(true)),
            record("a", 1, true, None, Some(true)),
            record("b", 0, true, None, Some(true)),
            record("a", 2, false, Some("lift"), Some(false)),
            record("a", 3, false, Some("lift"), Some(true)),
            record("b", 1, true, None, Some(false)),
            record("b", 2, false, Some("shake"), Some(false)),
        ];
        let lines: String = records.iter().map(|r| serde_json::to_string(r).unwrap() + "\n").collect();
        std::fs::write(dir.path().join(RESULTS_FILE), lines).unwrap();
        let chosen = choose(dir.path(), 5).unwrap();
        let got: Vec<(String, usize, String)> = chosen.iter().map(|c| (c.record.object.clone(), c.record.grasp_index, c.why.clone())).collect();
        let want = [
            ("b", 1, "held, labelled bad"),
            ("a", 3, "failed at lift, labelled good"),
            ("a", 2, "failed at lift"),
            ("b", 2, "failed at shake"),
            ("a", 0, "held"),
        ];
        assert_eq!(got, want.map(|(o, g, w)| (o.to_string(), g, w.to_string())));
        // The second held grasp comes from the other object.
        let six = choose(dir.path(), 6).unwrap();
        assert_eq!((six[5].record.object.as_str(), six[5].record.grasp_index), ("b", 0));
    }
}
