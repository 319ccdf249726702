//! Run summaries (schema `mjgrasp.summary/1`): per object and pooled, computed from the
//! per-grasp records alone so that a resumed run summarises exactly like an uninterrupted one.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::engine::rapier::RapierSettings;
use crate::engine::{EngineInfo, EngineKind};
use crate::geometry::decomposition::DecompositionParams;
use crate::metrics::emd::{EmdParams, EmdStats};
use crate::object::GeometryStats;
use crate::outcome::Outcome;
use crate::protocol::{FLEX_IMITATION, Protocol, ProtocolId};
use crate::report::agreement::{Agreement, Confusion};
use crate::report::record::GraspRecord;
use crate::report::stats::{LabelAgreement, Rate};
use crate::report::timings::RunTiming;
use crate::scene::gripper::GripperInfo;
use crate::shard::Shard;

pub const SUMMARY_SCHEMA: &str = "mjgrasp.summary/1";

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tally {
    pub grasps: u64,
    pub successes: u64,
    pub success_rate: f64,
    /// The success rate with its n and Wilson 95 % interval; null without grasps (absent before 0.3).
    #[serde(default)]
    pub success: Option<Rate>,
    /// Failed grasps by the stage where they failed.
    pub failed_stages: BTreeMap<String, u64>,
    /// Against the dataset labels, for the grasps that have one.
    pub agreement: Option<Agreement>,
    /// The same with its n: balanced accuracy, precision and recall (with Wilson intervals),
    /// Cohen's κ (absent before 0.3).
    #[serde(default)]
    pub labels: Option<LabelAgreement>,
    /// When the protocol perturbs: grasps still held after the perturbations.
    pub robustness: Option<Robustness>,
    /// When the protocol computes grasp analytics: successful grasps in force closure.
    pub force_closure: Option<ForceClosure>,
}

/// Robust grasps, absolute (÷ all grasps) and relative (÷ successes), as the thesis reports them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Robustness {
    pub robust: u64,
    pub absolute: f64,
    pub relative: f64,
    /// Successful grasps by the perturbation stage where they were lost.
    pub lost_at: BTreeMap<String, u64>,
}

/// Successful grasps in force closure, absolute and relative; the thesis's published counting
/// rule beside ours; medians of σ_min and ε over the successful grasps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ForceClosure {
    pub in_closure: u64,
    pub absolute: f64,
    pub relative: f64,
    pub published: u64,
    pub published_absolute: f64,
    pub published_relative: f64,
    pub median_sigma_min: Option<f64>,
    pub median_epsilon: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ObjectSummary {
    pub object: String,
    pub class: String,
    #[serde(flatten)]
    pub tally: Tally,
    pub geometry: GeometryStats,
    /// For a generated grasp set of an object with labelled dataset grasps.
    #[serde(default)]
    pub emd: Option<EmdReport>,
    /// How far the grasps put the hand's closing point from the object (absent before 0.12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<crate::geometry::placement::Placement>,
}

/// EMD of a generated set to the dataset's good grasps (`object_in_gripper` = 1), and the
/// "EMD-DD" baseline: one fixed draw of as many dataset grasps against fresh draws.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EmdReport {
    pub params: EmdParams,
    pub to_dataset: EmdStats,
    pub dataset_baseline: EmdStats,
    /// Good grasps in the dataset.
    pub dataset_grasps: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectError {
    pub object: String,
    pub error: String,
}

/// The engine of a run: its name and version, and for rapier the settings it derived from the
/// protocol (MuJoCo's are the protocol's `physics`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineSummary {
    #[serde(flatten)]
    pub info: EngineInfo,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rapier: Option<RapierSettings>,
}

impl EngineSummary {
    pub fn of(engine: EngineKind, protocol: &Protocol) -> Self {
        let rapier = (engine == EngineKind::Rapier).then(|| RapierSettings::for_protocol(protocol));
        EngineSummary { info: engine.info(), rapier }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSummary {
    pub schema: String,
    pub mjgrasp_version: String,
    pub mujoco_version: String,
    /// The engine of every trial and its settings (absent before 0.12: MuJoCo).
    #[serde(default)]
    pub engine: Option<EngineSummary>,
    pub seed: u64,
    pub protocol: Protocol,
    /// What the protocol is: a preset as defined, or custom with its hash (absent before 0.3).
    #[serde(default)]
    pub protocol_id: Option<ProtocolId>,
    pub gripper: GripperInfo,
    #[serde(deserialize_with = "crate::geometry::decomposition::deserialize_compat")]
    pub decomposition: DecompositionParams,
    /// The shard this run evaluated; null for a whole (or merged) run.
    pub shard: Option<Shard>,
    /// The objects this run was given, in order (evaluated or failed).
    pub inputs: Vec<String>,
    /// Each input's file, absolute, by stem, and the dataset root that resolves an ACRONYM file's
    /// mesh: where `report --html` reads the objects again for its replays (absent before 0.3.1).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sources: BTreeMap<String, PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dataset: Option<PathBuf>,
    /// Every input file that changes a record, with the SHA-256 of its bytes (absent before 0.12).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub input_files: Vec<crate::inputs::fingerprint::InputFile>,
    pub objects: Vec<ObjectSummary>,
    /// Pooled over all objects.
    pub total: Tally,
    /// Objects that could not be evaluated, with the reason.
    pub errors: Vec<ObjectError>,
    /// Wall and CPU time of the process that wrote this summary: the one part that differs
    /// between two runs of the same settings.
    #[serde(default)]
    pub timing: Option<RunTiming>,
}

/// Counts records one at a time, so a run's summary never needs its records in memory (only
/// σ_min and ε of successful grasps are kept, for the medians).
#[derive(Debug, Clone, Default)]
pub struct TallyCounter {
    grasps: u64,
    successes: u64,
    failed_stages: BTreeMap<String, u64>,
    confusion: Confusion,
    perturbed: bool,
    robust: u64,
    lost_at: BTreeMap<String, u64>,
    analysed: bool,
    in_closure: u64,
    published: u64,
    sigma_min: Vec<f64>,
    epsilon: Vec<f64>,
}

impl TallyCounter {
    /// A counter that reports robustness and force closure (zero when nothing reached them)
    /// exactly when `protocol` measures them.
    pub fn for_protocol(protocol: &Protocol) -> Self {
        TallyCounter { perturbed: !protocol.robustness.is_empty(), analysed: protocol.quality.is_some(), ..Default::default() }
    }

    pub fn add(&mut self, r: &GraspRecord) {
        self.grasps += 1;
        self.successes += r.success as u64;
        if let Some(stage) = &r.failed_stage {
            *self.failed_stages.entry(stage.clone()).or_insert(0) += 1;
        }
        if let Some(label) = r.label {
            self.confusion.add(r.success, label);
        }
        self.perturbed |= r.k.is_some();
        self.robust += (r.robust == Some(true)) as u64;
        if let Some(stage) = &r.robust_failed_stage {
            *self.lost_at.entry(stage.clone()).or_insert(0) += 1;
        }
        if let Some(q) = &r.quality {
            self.analysed = true;
            if r.success {
                self.in_closure += q.force_closure as u64;
                self.published += q.force_closure_published as u64;
                self.sigma_min.push(q.sigma_min);
                self.epsilon.push(q.epsilon);
            }
        }
    }

    /// Adds everything `other` counted.
    pub fn merge(&mut self, other: &TallyCounter) {
        self.grasps += other.grasps;
        self.successes += other.successes;
        for (stage, n) in &other.failed_stages {
            *self.failed_stages.entry(stage.clone()).or_insert(0) += n;
        }
        self.confusion.merge(&other.confusion);
        self.perturbed |= other.perturbed;
        self.robust += other.robust;
        for (stage, n) in &other.lost_at {
            *self.lost_at.entry(stage.clone()).or_insert(0) += n;
        }
        self.analysed |= other.analysed;
        self.in_closure += other.in_closure;
        self.published += other.published;
        self.sigma_min.extend_from_slice(&other.sigma_min);
        self.epsilon.extend_from_slice(&other.epsilon);
    }

    pub fn tally(&self) -> Tally {
        let share = |n: u64, of: u64| if of > 0 { n as f64 / of as f64 } else { 0.0 };
        let (grasps, successes) = (self.grasps, self.successes);
        let robustness = self.perturbed.then(|| Robustness {
            robust: self.robust,
            absolute: share(self.robust, grasps),
            relative: share(self.robust, successes),
            lost_at: self.lost_at.clone(),
        });
        let force_closure = self.analysed.then(|| ForceClosure {
            in_closure: self.in_closure,
            absolute: share(self.in_closure, grasps),
            relative: share(self.in_closure, successes),
            published: self.published,
            published_absolute: share(self.published, grasps),
            published_relative: share(self.published, successes),
            median_sigma_min: median(self.sigma_min.clone()),
            median_epsilon: median(self.epsilon.clone()),
        });
        Tally {
            grasps,
            successes,
            success_rate: share(successes, grasps),
            success: Rate::of(successes, grasps),
            failed_stages: self.failed_stages.clone(),
            agreement: self.confusion.agreement(),
            labels: LabelAgreement::of(&self.confusion),
            robustness,
            force_closure,
        }
    }
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let mid = values.len() / 2;
    Some(if values.len().is_multiple_of(2) { (values[mid - 1] + values[mid]) / 2.0 } else { values[mid] })
}

impl RunSummary {
    /// Reads a `summary.json`.
    pub fn read(path: &Path) -> Result<RunSummary> {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}: not an mjgrasp summary", path.display()))
    }

    /// Writes the summary as pretty JSON, atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::atomic::write_atomic(path, &serde_json::to_vec_pretty(self)?)
    }

    /// Whether every object given was evaluated, some, or none. A shard given no object (more
    /// shards than objects, as job arrays make) had nothing to do, and did it.
    pub fn outcome(&self) -> Outcome {
        if self.is_empty_shard() {
            return Outcome::Complete;
        }
        Outcome::of(self.objects.len() + self.errors.len(), self.errors.len())
    }

    /// A shard of a run with fewer objects than shards, that was given none.
    pub fn is_empty_shard(&self) -> bool {
        self.shard.is_some() && self.inputs.is_empty()
    }

    /// `lift v3`, or `custom:lift v3 #…` for a protocol that is not a preset as defined.
    pub fn protocol_label(&self) -> String {
        self.protocol_id.as_ref().map_or_else(|| format!("{} v{}", self.protocol.name, self.protocol.version), ProtocolId::label)
    }

    /// A few lines for the terminal. Label agreement is said to be a fidelity only for the
    /// preset that imitates the labels' test (docs/protocol.md): `lift` scores 0.50 against FleX
    /// by design, which a reader would otherwise take for a poor evaluator.
    pub fn human(&self) -> String {
        let mut out = String::new();
        let engine = match &self.engine {
            Some(e) if e.info.name != "mujoco" => format!("{} {}", e.info.name, e.info.version),
            _ => format!("MuJoCo {}", self.mujoco_version),
        };
        let _ = writeln!(out, "protocol {} · seed {} · mjgrasp {} · {engine}", self.protocol_label(), self.seed, self.mjgrasp_version);
        if let (Some(shard), true) = (self.shard, self.is_empty_shard()) {
            let _ = writeln!(
                out,
                "shard {}/{} holds no object: the run has fewer objects than shards, so there is nothing to evaluate here \
                 (merge takes this folder as it is)",
                shard.index, shard.count
            );
            return out;
        }
        // Names are cut in the middle so that a row fits a 100-column terminal.
        const NAME: usize = 44;
        let _ = writeln!(out, "{:<NAME$} {:>6} {:>20} {:>8} {:>5} {:>10}", "object", "grasps", "success [95 % CI]", "bal.acc.", "parts", "excess p95");
        let line = |name: &str, t: &Tally, geometry: Option<&GeometryStats>| {
            let success = t.success.map_or("-".to_string(), |r| format!("{:.1}% [{:.1}, {:.1}]", 100.0 * r.rate, 100.0 * r.low, 100.0 * r.high));
            let bal = t.agreement.and_then(|a| a.balanced_accuracy).map_or("-".to_string(), |b| format!("{b:.3}"));
            let parts = geometry.map_or(String::new(), |g| g.hull_count.to_string());
            let excess = geometry.and_then(|g| g.surface_error).map_or(String::new(), |e| format!("{:.2} mm", e.excess.p95_mm));
            format!("{:<NAME$} {:>6} {success:>20} {bal:>8} {parts:>5} {excess:>10}\n", crate::notice::fit(name, NAME), t.grasps)
        };
        for o in &self.objects {
            out.push_str(&line(&o.object, &o.tally, Some(&o.geometry)));
        }
        out.push_str(&line("all objects (pooled)", &self.total, None));
        if let Some(labels) = &self.total.labels {
            out.push_str(&labels_line(labels));
        }
        if let (Some(made_for), Some(_)) = (&self.gripper.labels_for, &self.total.agreement) {
            let _ = writeln!(
                out,
                "bal.acc. scores {} against labels made for {made_for}'s grasps (--force-gripper): it is not this gripper's fidelity",
                self.gripper.name
            );
        }
        if self.total.agreement.is_some() && self.protocol.name != FLEX_IMITATION {
            let _ = writeln!(
                out,
                "bal.acc. against the FleX labels: {} is not a FleX imitation, so this is not its fidelity (--protocol {FLEX_IMITATION} is)",
                self.protocol.name
            );
        }
        if self.total.robustness.is_some() || self.total.force_closure.is_some() {
            out.push_str(&self.thesis_table());
        }
        for e in &self.errors {
            let _ = writeln!(out, "error: {}: {}", e.object, e.error);
        }
        match self.outcome() {
            Outcome::Complete => {}
            Outcome::Partial => {
                let _ = writeln!(out, "{} of {} objects failed: the others' results are kept", self.errors.len(), self.errors.len() + self.objects.len());
            }
            Outcome::Nothing => {
                let _ = writeln!(out, "nothing evaluated: every object failed");
            }
        }
        if let Some(t) = &self.timing {
            let _ = writeln!(
                out,
                "wall {:.1} s · CPU {:.1} s · {} · utilisation {:.2}",
                t.wall_seconds,
                t.cpu_seconds,
                crate::notice::plural(t.threads, "thread"),
                t.utilisation
            );
        }
        out
    }

    /// The thesis's Table 3.1 columns (percentages), per object and pooled.
    fn thesis_table(&self) -> String {
        let mut out =
            format!("\n{:<58} {:>8} {:>10} {:>10} {:>8} {:>8} {:>13}\n", "object", "success", "robust abs", "robust rel", "FC abs", "FC rel", "FC publ. rel");
        let pct = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.1}%", 100.0 * v));
        let row = |name: &str, t: &Tally| {
            let (r, f) = (t.robustness.as_ref(), t.force_closure.as_ref());
            format!(
                "{:<58} {:>8} {:>10} {:>10} {:>8} {:>8} {:>13}\n",
                name,
                pct(Some(t.success_rate)),
                pct(r.map(|r| r.absolute)),
                pct(r.map(|r| r.relative)),
                pct(f.map(|f| f.absolute)),
                pct(f.map(|f| f.relative)),
                pct(f.map(|f| f.published_relative))
            )
        };
        for o in &self.objects {
            out.push_str(&row(&o.object, &o.tally));
        }
        out.push_str(&row("all objects (pooled)", &self.total));
        out
    }
}

/// The pooled agreement with the labels, each figure with its n or interval and its chance level
/// (docs/metrics.md).
fn labels_line(labels: &LabelAgreement) -> String {
    let figure = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    let recall = labels.recall.map_or(String::new(), |r| format!(" · held {:.1}% [{:.1}, {:.1}] of the good", 100.0 * r.rate, 100.0 * r.low, 100.0 * r.high));
    format!("labels, n={}: bal.acc. {} (chance 0.5) · κ {} (chance 0){recall}\n", labels.n, figure(labels.balanced_accuracy), figure(labels.cohen_kappa))
}
