//! Run summaries (schema `mjgrasp.summary/1`): per object and pooled, computed from the
//! per-grasp records alone so that a resumed run summarises exactly like an uninterrupted one.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::geometry::decomposition::DecompositionParams;
use crate::object::GeometryStats;
use crate::report::agreement::{Agreement, Confusion};
use crate::report::record::GraspRecord;
use crate::sim::protocol::Protocol;

pub const SUMMARY_SCHEMA: &str = "mjgrasp.summary/1";

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tally {
    pub grasps: u64,
    pub successes: u64,
    pub success_rate: f64,
    /// Failed grasps by the stage where they failed.
    pub failed_stages: BTreeMap<String, u64>,
    /// Against the dataset labels, for the grasps that have one.
    pub agreement: Option<Agreement>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ObjectSummary {
    pub object: String,
    pub class: String,
    #[serde(flatten)]
    pub tally: Tally,
    pub geometry: GeometryStats,
}

#[derive(Debug, Clone, Serialize)]
pub struct ObjectError {
    pub object: String,
    pub error: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub schema: &'static str,
    pub mjgrasp_version: &'static str,
    pub mujoco_version: &'static str,
    pub seed: u64,
    pub protocol: Protocol,
    pub decomposition: DecompositionParams,
    pub objects: Vec<ObjectSummary>,
    /// Pooled over all objects.
    pub total: Tally,
    /// Objects that could not be evaluated, with the reason.
    pub errors: Vec<ObjectError>,
}

impl Tally {
    pub fn of<'a>(records: impl IntoIterator<Item = &'a GraspRecord>) -> Self {
        let mut grasps = 0;
        let mut successes = 0;
        let mut failed_stages = BTreeMap::new();
        let mut confusion = Confusion::default();
        for r in records {
            grasps += 1;
            successes += r.success as u64;
            if let Some(stage) = &r.failed_stage {
                *failed_stages.entry(stage.clone()).or_insert(0) += 1;
            }
            if let Some(label) = r.label {
                confusion.add(r.success, label);
            }
        }
        let success_rate = if grasps > 0 { successes as f64 / grasps as f64 } else { 0.0 };
        Tally { grasps, successes, success_rate, failed_stages, agreement: confusion.agreement() }
    }
}

impl RunSummary {
    /// Writes the summary as pretty JSON, atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::atomic::write_atomic(path, &serde_json::to_vec_pretty(self)?)
    }

    /// A few lines for the terminal.
    pub fn human(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "protocol {} v{} · seed {} · mjgrasp {} · MuJoCo {}",
            self.protocol.name, self.protocol.version, self.seed, self.mjgrasp_version, self.mujoco_version
        );
        let _ = writeln!(out, "{:<58} {:>6} {:>8} {:>9}", "object", "grasps", "success", "bal.acc.");
        let line = |name: &str, t: &Tally| {
            let bal = t.agreement.and_then(|a| a.balanced_accuracy).map_or("-".to_string(), |b| format!("{b:.3}"));
            format!("{:<58} {:>6} {:>7.1}% {:>9}\n", name, t.grasps, 100.0 * t.success_rate, bal)
        };
        for o in &self.objects {
            out.push_str(&line(&o.object, &o.tally));
        }
        out.push_str(&line("all objects (pooled)", &self.total));
        for e in &self.errors {
            let _ = writeln!(out, "error: {}: {}", e.object, e.error);
        }
        out
    }
}
