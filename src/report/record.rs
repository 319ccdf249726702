//! The per-grasp record (one JSON line each), schema `mjgrasp.grasp/1` (docs/schema.md).

use serde::{Deserialize, Serialize};

use crate::engine::EngineInfo;
use crate::metrics::quality::GraspQuality;
use crate::protocol::Protocol;
use crate::sim::trial::{Failure, Measurements, TrialOutcome};

pub const GRASP_SCHEMA: &str = "mjgrasp.grasp/2";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspRecord {
    pub schema: String,
    pub object: String,
    pub class: String,
    /// Row of the grasp in its input file.
    pub grasp_index: usize,
    pub success: bool,
    /// Where it failed (see [`crate::sim::trial::Failure`]); null on success.
    pub failed_stage: Option<String>,
    pub reason: Option<String>,
    /// The dataset label (FleX `object_in_gripper`), when the input has one.
    pub label: Option<bool>,
    /// Generator confidence, when the grasp file has one.
    pub score: Option<f64>,
    pub measurements: Measurements,
    /// Perturbation scale k of this grasp, when the protocol perturbs.
    #[serde(default)]
    pub k: Option<f64>,
    /// Still held after the perturbations; null when they did not run.
    #[serde(default)]
    pub robust: Option<bool>,
    #[serde(default)]
    pub robust_failed_stage: Option<String>,
    #[serde(default)]
    pub robust_reason: Option<String>,
    /// Grasp analytics, when the protocol computes them and the trial got that far.
    #[serde(default)]
    pub quality: Option<GraspQuality>,
    pub steps: u64,
    /// The preset's name, or `custom:<name>` for a protocol that is not a preset as defined.
    pub protocol: String,
    pub protocol_version: u32,
    /// A custom protocol's content hash ([`crate::protocol::ProtocolId`]); absent for a preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol_hash: Option<String>,
    pub seed: u64,
    pub mjgrasp_version: String,
    pub mujoco_version: String,
    /// The engine that simulated the trial (absent before 0.12: MuJoCo).
    #[serde(default = "legacy_engine")]
    pub engine: EngineInfo,
}

pub(crate) fn legacy_engine() -> EngineInfo {
    EngineInfo::legacy_mujoco(crate::MUJOCO_VERSION)
}

/// Identifies a record for resuming and comparing.
pub type RecordKey = (String, usize);

impl GraspRecord {
    pub fn key(&self) -> RecordKey {
        (self.object.clone(), self.grasp_index)
    }

    /// The record of `outcome`, a trial of `protocol`, which names where it failed.
    pub fn from_outcome(
        outcome: TrialOutcome,
        protocol: &Protocol,
        context: &RecordContext,
        grasp_index: usize,
        label: Option<bool>,
        score: Option<f64>,
    ) -> Self {
        let named = |f: Failure| (protocol.failure_name(f.at), f.reason);
        let (failed_stage, reason) = outcome.failure.map(named).unzip();
        let (robust_failed_stage, robust_reason) = outcome.robust_failure.map(named).unzip();
        GraspRecord {
            schema: GRASP_SCHEMA.into(),
            object: context.object.clone(),
            class: context.class.clone(),
            grasp_index,
            success: outcome.success,
            failed_stage,
            reason,
            label,
            score,
            measurements: outcome.measurements,
            k: outcome.k,
            robust: outcome.robust,
            robust_failed_stage,
            robust_reason,
            quality: outcome.quality,
            steps: outcome.steps,
            protocol: context.protocol.clone(),
            protocol_version: context.protocol_version,
            protocol_hash: context.protocol_hash.clone(),
            seed: context.seed,
            mjgrasp_version: crate::VERSION.into(),
            mujoco_version: crate::MUJOCO_VERSION.into(),
            engine: context.engine.clone(),
        }
    }
}

/// What every record of one object shares.
pub struct RecordContext {
    pub object: String,
    pub class: String,
    pub protocol: String,
    pub protocol_version: u32,
    pub protocol_hash: Option<String>,
    pub seed: u64,
    pub engine: EngineInfo,
}
