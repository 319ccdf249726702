//! One side of a comparison, read from what the user gives: an mjgrasp output folder (its records
//! and summary), a records file, or another engine's verdicts as JSONL or CSV (docs/schema.md).

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::engine::EngineInfo;
use crate::report::summary::RunSummary;
use crate::report::{RESULTS_FILE, SUMMARY_FILE};

/// One grasp's verdict: the part of a record a comparison reads.
#[derive(Debug, Clone, Deserialize)]
pub struct Verdict {
    pub object: String,
    pub grasp_index: usize,
    pub success: bool,
    #[serde(default)]
    pub failed_stage: Option<String>,
    #[serde(default)]
    pub reason: Option<String>,
    #[serde(default)]
    pub class: Option<String>,
    #[serde(default)]
    pub label: Option<bool>,
    #[serde(default)]
    pub protocol: Option<String>,
    #[serde(default)]
    pub protocol_version: Option<u32>,
    #[serde(default)]
    pub protocol_hash: Option<String>,
    #[serde(default)]
    pub seed: Option<u64>,
    #[serde(default)]
    pub engine: Option<EngineInfo>,
}

impl Verdict {
    /// `lift v3`, `custom:lift v3 #…`, or `unnamed` for records that do not say.
    fn protocol_label(&self) -> String {
        let Some(name) = &self.protocol else { return "unnamed".into() };
        let version = self.protocol_version.map_or(String::new(), |v| format!(" v{v}"));
        let hash = self.protocol_hash.as_ref().map_or(String::new(), |h| format!(" #{h}"));
        format!("{name}{version}{hash}")
    }

    /// `held`, or the stage the object was lost at.
    pub fn outcome(&self) -> &str {
        if self.success { "held" } else { self.failed_stage.as_deref().unwrap_or("failed") }
    }
}

/// What a side's file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// An mjgrasp output folder with its summary.
    Run,
    /// A records file (or a folder without a summary yet).
    Records,
    /// Verdicts as CSV.
    Csv,
}

/// What one side of a comparison is: where it comes from, what ran it, and how many of its grasps
/// carry a label. Fields a file does not state are empty.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Side {
    pub grasps: u64,
    /// Every protocol its records name, sorted.
    pub protocols: Vec<String>,
    pub labelled: u64,
    #[serde(default)]
    pub source: Option<Source>,
    /// Every engine its records name (`mujoco 3.17.0`), sorted.
    #[serde(default)]
    pub engines: Vec<String>,
    /// Every seed its records name.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// The gripper, from a run's summary.
    #[serde(default)]
    pub gripper: Option<String>,
    /// Each object's parts hash, from a run's summary.
    #[serde(default)]
    pub parts: BTreeMap<String, String>,
    /// The decomposition settings (JSON) and the mjgrasp version, from a run's summary.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mjgrasp_version: Option<String>,
}

impl Side {
    fn add(&mut self, v: &Verdict) {
        self.grasps += 1;
        self.labelled += u64::from(v.label.is_some());
        insert_sorted(&mut self.protocols, v.protocol_label());
        if let Some(engine) = &v.engine {
            insert_sorted(&mut self.engines, format!("{} {}", engine.name, engine.version));
        }
        if let Some(seed) = v.seed {
            insert_sorted(&mut self.seeds, seed);
        }
    }

    pub fn human(&self) -> String {
        let engine = if self.engines.is_empty() { "engine not stated".into() } else { self.engines.join(", ") };
        format!("{engine} · protocol {} · {} of {} grasps labelled", self.protocols.join(", "), self.labelled, self.grasps)
    }
}

fn insert_sorted<T: Ord>(list: &mut Vec<T>, item: T) {
    if let Err(at) = list.binary_search(&item) {
        list.insert(at, item);
    }
}

/// A side read: what it is, and its verdicts by (object, grasp index) in file order.
pub struct ReadSide {
    pub path: PathBuf,
    /// The run folder and its summary when the side is a finished run (replays are made from it).
    pub run: Option<(PathBuf, RunSummary)>,
    pub side: Side,
    pub verdicts: Vec<Verdict>,
}

/// Reads a side: an output folder, a records file or a verdicts file (`.csv`: CSV, else JSONL).
pub fn read_side(path: &Path) -> Result<ReadSide> {
    let (results, folder) = if path.is_dir() { (path.join(RESULTS_FILE), Some(path)) } else { (path.to_path_buf(), None) };
    let csv = results.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut side = Side::default();
    let mut verdicts = Vec::new();
    let mut seen = BTreeSet::new();
    let mut each = |v: Verdict, line: usize| {
        if !seen.insert((v.object.clone(), v.grasp_index)) {
            bail!("{}: line {line}: object {} grasp {} appears twice", results.display(), v.object, v.grasp_index);
        }
        side.add(&v);
        verdicts.push(v);
        Ok(())
    };
    if csv {
        read_csv(&results, &mut each)?
    } else {
        read_jsonl(&results, &mut each)?
    }
    side.source = Some(if csv { Source::Csv } else { Source::Records });
    let summary_file = folder.map(|f| f.join(SUMMARY_FILE)).filter(|s| s.is_file());
    let mut run = None;
    if let Some(file) = summary_file {
        let summary = RunSummary::read(&file)?;
        side.source = Some(Source::Run);
        side.gripper = Some(summary.gripper.name.clone());
        side.decomposition = Some(serde_json::to_string(&summary.decomposition)?);
        side.mjgrasp_version = Some(summary.mjgrasp_version.clone());
        side.parts = summary.objects.iter().filter_map(|o| Some((o.object.clone(), o.geometry.parts_hash.clone()?))).collect();
        run = folder.map(|f| (f.to_path_buf(), summary));
    }
    Ok(ReadSide { path: results, run, side, verdicts })
}

fn read_jsonl(path: &Path, each: &mut dyn FnMut(Verdict, usize) -> Result<()>) -> Result<()> {
    let file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.with_context(|| format!("{}: cannot read", path.display()))?;
        if line.trim().is_empty() {
            continue;
        }
        let verdict: Verdict = serde_json::from_str(&line)
            .with_context(|| format!("{}: line {}: not a verdict (a JSON object with object, grasp_index and success)", path.display(), i + 1))?;
        each(verdict, i + 1)?;
    }
    Ok(())
}

/// The CSV columns read; others are ignored.
const CSV_COLUMNS: [&str; 4] = ["object", "grasp_index", "success", "failed_stage"];

fn read_csv(path: &Path, each: &mut dyn FnMut(Verdict, usize) -> Result<()>) -> Result<()> {
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_path(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let headers = reader.headers().with_context(|| format!("{}: cannot read its header", path.display()))?.clone();
    let column = |name: &str| headers.iter().position(|h| h == name);
    let [object, grasp, success, stage] = CSV_COLUMNS.map(column);
    let (Some(object), Some(grasp), Some(success)) = (object, grasp, success) else {
        bail!(
            "{}: the header must name the columns object, grasp_index and success (it has: {})",
            path.display(),
            headers.iter().collect::<Vec<_>>().join(", ")
        );
    };
    for (i, row) in reader.records().enumerate() {
        let line = i + 2;
        let row = row.with_context(|| format!("{}: line {line}: not a CSV row", path.display()))?;
        let field = |at: usize| row.get(at).unwrap_or("");
        let grasp_index =
            field(grasp).parse().with_context(|| format!("{}: line {line}: grasp_index {:?} is not a whole number", path.display(), field(grasp)))?;
        let success =
            parse_bool(field(success)).with_context(|| format!("{}: line {line}: success {:?} is not true/false or 1/0", path.display(), field(success)))?;
        let failed_stage = stage.map(field).filter(|s| !s.is_empty()).map(str::to_string);
        if field(object).is_empty() {
            bail!("{}: line {line}: the object is empty", path.display());
        }
        let verdict = Verdict {
            object: field(object).to_string(),
            grasp_index,
            success,
            failed_stage: if success { None } else { failed_stage },
            reason: None,
            class: None,
            label: None,
            protocol: None,
            protocol_version: None,
            protocol_hash: None,
            seed: None,
            engine: None,
        };
        each(verdict, line)?;
    }
    Ok(())
}

fn parse_bool(text: &str) -> Option<bool> {
    match text.to_ascii_lowercase().as_str() {
        "true" | "1" | "yes" => Some(true),
        "false" | "0" | "no" => Some(false),
        _ => None,
    }
}
