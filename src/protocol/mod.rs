//! Protocols as versioned data: a physics block, a grip force, a list of stages and a success
//! rule. Every report embeds the whole struct, so a number can always be traced to its settings.
//! Changing any value of a preset requires bumping its `version`, and so does a change of the
//! bundled hand's geometry, which every preset's results depend on (lift, full and thesis v2,
//! se3dif v3: the rounded fingertips; acronym v4: its softer first touch and 3 Hz shakes).

pub mod physics;
pub mod rapier;
mod stage_id;

pub use stage_id::{FailedAt, Phase, Running, StageId};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::metrics::grasp_matrix::MatrixForm;
use crate::metrics::quality::{ContactSource, QualityParams, TorqueLength};
use crate::protocol::physics::{Cone, FingerDrive, Physics};
use crate::protocol::rapier::RapierPhysics;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Protocol {
    pub name: String,
    pub version: u32,
    pub description: String,
    pub physics: Physics,
    /// Closing force per finger, N.
    pub grip_force: f64,
    /// Deepest hand–object overlap accepted at the start, m (hulls over-cover the mesh
    /// slightly); `None` skips the check, as the Isaac Gym evaluator does.
    pub start_penetration_tolerance: Option<f64>,
    /// Whether both fingers must still touch the object after every stage.
    pub check_contact_each_stage: bool,
    pub stages: Vec<Stage>,
    pub success: SuccessRule,
    /// Grasp analytics on the contacts where `success` is judged, when set.
    #[serde(default)]
    pub quality: Option<QualityParams>,
    /// Perturbations run after a successful grasp; robust = the success rule still holds after them.
    #[serde(default)]
    pub robustness: Vec<Stage>,
    /// Range [min, max] of the per-grasp scale k ~ U[min, max] of the `*_per_k` parameters.
    #[serde(default)]
    pub perturbation_scale: Option<[f64; 2]>,
    /// rapier's own values for `--engine rapier`; left out: [`RapierPhysics::calibrated`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rapier: Option<RapierPhysics>,
}

/// One phase of a trial. Durations in seconds, distances in metres, angles in radians; axes are
/// in the hand frame unless said otherwise.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Stage {
    /// Close both fingers with the grip force until they stop (speed below `settle_speed` for
    /// `settle_time`) or `max_time` passes.
    Close {
        max_time: f64,
        settle_speed: f64,
        settle_time: f64,
    },
    /// Apply m·g to the object along world −z from now on.
    GravityOn {
        g: f64,
    },
    /// Move the hand by `height` along world +z with a minimum-jerk profile.
    Lift {
        height: f64,
        duration: f64,
    },
    Hold {
        duration: f64,
    },
    /// Sinusoidal translation A·sin(2πft) along `axis` (in `frame`) about the current pose.
    ShakeTranslate {
        name: String,
        axis: [f64; 3],
        frame: AxisFrame,
        amplitude: f64,
        frequency: f64,
        cycles: f64,
    },
    /// Sinusoidal rotation θ·sin(2πft) about `axis` through the TCP.
    ShakeRotate {
        name: String,
        axis: [f64; 3],
        amplitude: f64,
        frequency: f64,
        cycles: f64,
    },
    /// Constant finger force for a number of steps (SE(3)-DiffusionFields' squeeze).
    Squeeze {
        steps: u32,
        force: f64,
    },
    /// Finger force rising by `increment` per step.
    RampForce {
        steps: u32,
        increment: f64,
    },
    /// Each step, set the hand target a `fraction` of the way from the hand's position to `goal` (world frame, relative
    /// to the object's start), fingers held by a PD (`kp`, `kd`) on top of the current force.
    AttractTo {
        steps: u32,
        goal: [f64; 3],
        fraction: f64,
        kp: f64,
        kd: f64,
    },
    /// Hold until the trial has run `step` protocol steps in all.
    HoldUntil {
        step: u64,
    },
    /// Translation A·sin(t/τ) along `axis` (world) for `oscillations` periods of 2πτ, with
    /// A = amplitude_per_k·k and τ = time_constant_per_k·k.
    Oscillate {
        name: String,
        axis: [f64; 3],
        amplitude_per_k: f64,
        time_constant_per_k: f64,
        oscillations: u32,
        centre: Centre,
    },
    /// Turn the hand to `count` orientations drawn uniformly on SO(3), one after another, each
    /// reached in `move_time` (min-jerk; 0 jumps) and held `hold_time`.
    RandomRotations {
        name: String,
        count: u32,
        move_time: f64,
        hold_time: f64,
        pivot: Pivot,
    },
    /// `count` episodes from the stage's start pose: a uniform random orientation plus a move of
    /// distance_per_k·k along a random unit axis, reached in `move_time` and held `hold_time`.
    /// With `drift` the move is re-added to the current hand position every step instead (the
    /// published code's behaviour).
    RandomRotateTranslate {
        name: String,
        count: u32,
        move_time: f64,
        hold_time: f64,
        distance_per_k: f64,
        pivot: Pivot,
        drift: bool,
    },
}

/// What an oscillation is centred on.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Centre {
    /// The hand target at the start of the stage.
    Fixed,
    /// The hand's current position, read every step (the published code: the hand drifts).
    CurrentHand,
}

/// The point that stays in place while the hand turns.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Pivot {
    /// The grasp centre between the fingertips.
    Tcp,
    /// The hand frame's origin at the flange (the published code).
    HandOrigin,
}

impl Stage {
    /// The stage's own name: its kind's, or the one a perturbation is given. Records carry
    /// [`Protocol::stage_names`], which tell a repeated name apart.
    pub fn name(&self) -> &str {
        match self {
            Stage::Close { .. } => "close",
            Stage::GravityOn { .. } => "gravity",
            Stage::Lift { .. } => "lift",
            Stage::Hold { .. } => "hold",
            Stage::ShakeTranslate { name, .. } | Stage::ShakeRotate { name, .. } => name,
            Stage::Squeeze { .. } => "squeeze",
            Stage::RampForce { .. } => "ramp",
            Stage::AttractTo { .. } => "lift",
            Stage::HoldUntil { .. } => "hold",
            Stage::Oscillate { name, .. } | Stage::RandomRotations { name, .. } | Stage::RandomRotateTranslate { name, .. } => name,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AxisFrame {
    Hand,
    World,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SuccessRule {
    /// Both fingers touch the object, and since the end of closing its COM moved less than
    /// `max_displacement` and it turned less than `max_rotation` (rad) in the hand frame.
    HeldInHand { max_displacement: f64, max_rotation: Option<f64> },
    /// SE(3)-DiffusionFields: hand origin to object origin closer than `max_distance`.
    HandObjectDistance { max_distance: f64 },
}

/// What a protocol is, as records, summaries and tables name it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProtocolId {
    pub name: String,
    pub version: u32,
    /// The preset of that name and version, unchanged.
    pub preset: bool,
    /// The first 12 hex digits of the SHA-256 of the protocol's JSON.
    pub hash: String,
}

impl ProtocolId {
    /// The name records carry: the preset's, or `custom:<name>` for anything else.
    pub fn record_name(&self) -> String {
        if self.preset { self.name.clone() } else { format!("custom:{}", self.name) }
    }

    /// The hash records carry: only a custom protocol's (a preset's name and version say it all).
    pub fn record_hash(&self) -> Option<String> {
        (!self.preset).then(|| self.hash.clone())
    }

    /// `lift v3`, or `custom:lift v3 #3fa2b1c04d5e`.
    pub fn label(&self) -> String {
        match self.record_hash() {
            None => format!("{} v{}", self.name, self.version),
            Some(hash) => format!("{} v{} #{hash}", self.record_name(), self.version),
        }
    }
}

/// The preset protocols' names.
pub const PRESETS: [&str; 5] = ["lift", "acronym", "se3dif", "full", "thesis"];

/// The preset calibrated to say what ACRONYM's FleX test would: the one whose agreement with
/// those labels is a fidelity (the others answer other questions; docs/protocol.md).
pub const FLEX_IMITATION: &str = "acronym";

impl Protocol {
    /// What the protocol is: a preset exactly as defined, or custom — a changed preset or a
    /// protocol of its own — named by its content hash, so that no record calls it a preset.
    pub fn id(&self) -> ProtocolId {
        let bytes = serde_json::to_vec(self).expect("a protocol serialises");
        let hash: String = Sha256::digest(&bytes)[..6].iter().map(|b| format!("{b:02x}")).collect();
        let preset = Protocol::preset(&self.name).is_some_and(|p| &p == self);
        ProtocolId { name: self.name.clone(), version: self.version, preset, hash }
    }

    pub fn preset(name: &str) -> Option<Protocol> {
        match name {
            "acronym" => Some(acronym()),
            "lift" => Some(lift()),
            "se3dif" => Some(se3dif()),
            "full" => Some(full()),
            "thesis" => Some(thesis()),
            _ => None,
        }
    }

    /// Refuses a protocol whose records could not say where a grasp failed, or a stage that
    /// cannot do what it says under this protocol's physics.
    pub fn check(&self) -> Result<(), String> {
        self.check_stage_names()?;
        self.check_finger_forces()
    }

    /// Under the `force_limited_position` finger drive the fingers' force is capped at the grip
    /// force (the servo saturates there), so a stage that sets another force would run as if it
    /// did not.
    fn check_finger_forces(&self) -> Result<(), String> {
        let FingerDrive::ForceLimitedPosition { .. } = self.physics.finger_drive else { return Ok(()) };
        let cap = self.grip_force;
        let sets_force = |stage: &Stage| match stage {
            Stage::Squeeze { force, .. } if *force != cap => Some(format!("sets {force} N")),
            Stage::RampForce { increment, .. } if *increment != 0.0 => Some(format!("raises the force by {increment} N a step")),
            _ => None,
        };
        match self.stage_ids().find_map(|(id, stage)| Some((id, sets_force(stage)?))) {
            Some((id, what)) => Err(format!(
                "stage `{}` {what} but finger drive `force_limited_position` caps the fingers' force at the grip force ({cap} N), \
                 so the stage would not reach the fingers: use finger drive `motor` for a force schedule, or drop the stage",
                self.stage_name(id)
            )),
            None => Ok(()),
        }
    }

    /// Reads a protocol file (JSON, the layout `mjgrasp protocol NAME` prints).
    pub fn from_file(path: &std::path::Path) -> anyhow::Result<Protocol> {
        use anyhow::Context;
        let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read protocol file", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}: not a valid protocol", path.display()))
    }
}

/// Contact settings shared by `acronym` and `lift`: stiff enough that the 2–200 g ACRONYM
/// objects neither sink into the fingers nor get ejected. At 2 ms, elliptic cones let the
/// fingers chatter on light objects (calibration: pooled balanced accuracy 0.63 → 0.73 at
/// 1 ms); torsional friction 0.02 m stands for the pads' contact patch (docs/protocol.md).
fn grasp_physics() -> Physics {
    Physics {
        timestep: 0.001,
        substeps: 1,
        cone: Cone::Elliptic,
        condim: 4,
        solref: [0.004, 1.0],
        solimp: [0.95, 0.99, 0.001],
        impratio: 1.0,
        sliding_friction: None,
        torsional_friction: 0.02,
        rolling_friction: 0.0001,
        finger_damping: 200.0,
        finger_drive: FingerDrive::Motor,
        weld_solref: [0.004, 1.0],
        max_finger_force: 200.0,
        object_density: None,
        solver_iterations: None,
        max_hull_vertices: None,
        noslip_iterations: None,
    }
}

/// Imitation of ACRONYM's FleX labelling: no gravity at any time, close to a force, shake
/// along the approach axis, then rotate about the finger-slide axis.
fn acronym() -> Protocol {
    Protocol {
        name: "acronym".into(),
        version: 7,
        description: "Imitation of ACRONYM's FleX labelling: floating hand, no gravity, close to a force \
                      threshold, shake along the approach axis then about the finger-slide axis; success = \
                      the object still touches both fingers and stayed in place in the hand frame."
            .into(),
        // Calibrated with a force motor and viscous fingers closing at F/damping = 0.1 m/s, and
        // contacts that stiffen as they press in (impedance 0.85 at first touch, 0.99 from 1 mm),
        // as a rubber pad does (Hertz: stiffness ∝ √depth). Shakes at 3 Hz agree as well as at
        // 2 Hz in two thirds of the steps. v5 caps the object's parts at 32 vertices: the same
        // agreement on 150 objects (validation 0.812, v4 0.814) at 0.85× the CPU per grasp.
        // v6, on the plane cuts' parts: pyramidal cones drop the wide grasps FleX drops, and
        // a 10 N grip keeps the narrow ones it keeps, so false positives and negatives come
        // out at equal rates. v7: grasps leave our hand by MuJoCo's soft-friction creep, as
        // fast in a plain hold as in the shakes (traced), so with softer friction (impratio
        // 0.35) they leave in about half the time: fingers closing at 0.1 m/s, one cycle per
        // shake, the same agreement in 0.55× the steps (docs/calibration.md).
        physics: Physics {
            cone: Cone::Pyramidal,
            impratio: 0.35,
            finger_damping: 100.0,
            finger_drive: FingerDrive::Motor,
            solimp: [0.85, 0.99, 0.001],
            max_hull_vertices: Some(32),
            ..grasp_physics()
        },
        grip_force: 10.0,
        start_penetration_tolerance: Some(0.002),
        check_contact_each_stage: true,
        stages: vec![
            Stage::Close { max_time: 0.5, settle_speed: 0.002, settle_time: 0.04 },
            Stage::ShakeTranslate {
                name: "shake_approach".into(),
                axis: [0.0, 0.0, 1.0],
                frame: AxisFrame::Hand,
                amplitude: 0.005,
                frequency: 3.0,
                cycles: 1.0,
            },
            Stage::ShakeRotate { name: "shake_rotate".into(), axis: [1.0, 0.0, 0.0], amplitude: 0.1, frequency: 3.0, cycles: 1.0 },
        ],
        success: SuccessRule::HeldInHand { max_displacement: 0.02, max_rotation: None },
        quality: None,
        robustness: Vec::new(),
        perturbation_scale: None,
        // MuJoCo lets grasps creep out of this hand (impratio 0.35), rapier's Coulomb friction
        // does not: three tenths of the friction agree best with MuJoCo's verdicts on 24
        // calibration objects (0.825; 1.0: 0.731, 0.5: 0.779, 0.2: 0.804; docs/engines.md).
        rapier: Some(RapierPhysics { friction_scale: 0.3, ..RapierPhysics::calibrated() }),
    }
}

/// What a user means by "held after lifting": close without gravity, gravity on (object
/// upright, mesh −z down), lift 15 cm, hold, shake.
fn lift() -> Protocol {
    Protocol {
        name: "lift".into(),
        version: 3,
        description: "Close without gravity, switch gravity on, hold 0.1 s, lift 15 cm in 0.5 s, hold 0.25 s, \
                      shake ±2 cm at 2 Hz vertically (one cycle); success = both fingers touch the object and \
                      its COM moved less than 3 cm in the hand frame."
            .into(),
        // Stiff friction (impratio 10) and a force-limited servo, so that a load below 2μF stays
        // in the hand and one above slips (tests/lift_physics.rs).
        physics: Physics {
            impratio: 10.0,
            // At 2 ms (v2) a closed grasp on a light object could jitter until the object was
            // thrown out: 19.8 % of v2's verdicts flip at 1 ms (docs/calibration.md, `lift` v3).
            timestep: 0.001,
            // Critical damping of the servo on a 15 g finger: 2·sqrt(kp·m).
            finger_damping: 17.0,
            finger_drive: FingerDrive::ForceLimitedPosition { speed: 0.1, kp: 5000.0, overshoot: 0.02 },
            ..grasp_physics()
        },
        grip_force: 20.0,
        start_penetration_tolerance: Some(0.002),
        check_contact_each_stage: true,
        stages: vec![
            Stage::Close { max_time: 0.8, settle_speed: 0.002, settle_time: 0.04 },
            Stage::GravityOn { g: 9.81 },
            Stage::Hold { duration: 0.1 },
            // Shorter than v2's (0.2 s, 0.75 s, 0.5 s, two cycles) to pay for the 1 ms step; peak
            // accelerations of 3.5 m/s² (minimum-jerk lift) and 3.2 m/s² (the shake).
            Stage::Lift { height: 0.15, duration: 0.5 },
            Stage::Hold { duration: 0.25 },
            Stage::ShakeTranslate {
                name: "shake_vertical".into(),
                axis: [0.0, 0.0, 1.0],
                frame: AxisFrame::World,
                amplitude: 0.02,
                frequency: 2.0,
                cycles: 1.0,
            },
        ],
        success: SuccessRule::HeldInHand { max_displacement: 0.03, max_rotation: None },
        quality: None,
        robustness: Vec::new(),
        perturbation_scale: None,
        rapier: Some(RapierPhysics::calibrated()),
    }
}

/// Faithful reproduction of SE(3)-DiffusionFields' Isaac Gym evaluator (notes §3a): 250 Hz,
/// gravity off, −0.6 N squeeze for 301 steps, +1 N per step for 101 steps, 301 steps toward a
/// point 1.1 m above the object's start; success = hand–object origins within 0.3 m.
fn se3dif() -> Protocol {
    Protocol {
        name: "se3dif".into(),
        version: 3,
        description: "Reproduction of the SE(3)-DiffusionFields Isaac Gym evaluator: 250 Hz, no gravity, \
                      force schedule 0.6 N → 100.6 N, lift toward world (0,0,2) with an object starting at \
                      z = 0.9, success = hand origin within 0.3 m of the object origin at step 700."
            .into(),
        physics: Physics {
            // 250 Hz control as in Isaac Gym, integrated in two 2 ms MuJoCo steps: at 4 ms the
            // stiffest stable contact (solref ≥ 2·dt) lets 100 N throw the object out.
            timestep: 0.002,
            substeps: 2,
            cone: Cone::Pyramidal,
            condim: 3,
            solref: [0.004, 1.0],
            solimp: [0.95, 0.99, 0.001],
            impratio: 1.0,
            sliding_friction: None,
            torsional_friction: 0.0,
            rolling_friction: 0.0,
            finger_damping: 2.0,
            finger_drive: FingerDrive::Motor,
            // Isaac Gym's attractor (5e5 N/m, 5e3 N·s/m on a 1 kg hand) is overdamped with a
            // 10 ms lag; a stiff weld shakes the object out at the start of the lift.
            weld_solref: [0.01, 1.0],
            max_finger_force: 200.0,
            // Isaac Gym's density 1000 (the evaluator sets no mass): 6.7× ACRONYM's mass.
            object_density: Some(1000.0),
            solver_iterations: None,
            max_hull_vertices: None,
            noslip_iterations: None,
        },
        grip_force: 0.6,
        start_penetration_tolerance: None,
        check_contact_each_stage: false,
        stages: vec![
            Stage::Squeeze { steps: 301, force: 0.6 },
            Stage::RampForce { steps: 101, increment: 1.0 },
            Stage::AttractTo { steps: 301, goal: [0.0, 0.0, 1.1], fraction: 0.05, kp: 1000.0, kd: 20.0 },
        ],
        success: SuccessRule::HandObjectDistance { max_distance: 0.3 },
        quality: None,
        robustness: Vec::new(),
        perturbation_scale: None,
        rapier: Some(RapierPhysics::calibrated()),
    }
}

/// The thesis's three force-closure tests and thresholds (notes §3b).
fn thesis_thresholds(matrix: MatrixForm, contacts: ContactSource, torque_length: TorqueLength) -> QualityParams {
    QualityParams {
        matrix,
        contacts,
        // MuJoCo's clusters where hull facets meet a pad are tenths of a millimetre apart.
        merge_distance: 0.001,
        merge_angle: 0.1,
        torque_length,
        hull_margin: 0.001,
        min_singular_value: 0.1,
        random_wrenches: 10,
        published_hull_points: 10,
        published_hull_box: 0.001,
    }
}

/// The thesis's perturbation tests as its text describes them, in seconds: each shake
/// oscillates about a fixed centre (A = 0.02k, τ = 0.04k s, i.e. T = 10k steps at 250 Hz),
/// rotations keep the grasp centre in place and are reached smoothly, translations happen once.
fn corrected_perturbations() -> Vec<Stage> {
    let shake = |name: &str, axis: [f64; 3]| Stage::Oscillate {
        name: name.into(),
        axis,
        amplitude_per_k: 0.02,
        time_constant_per_k: 0.04,
        oscillations: 5,
        centre: Centre::Fixed,
    };
    vec![
        shake("shake_x", [1.0, 0.0, 0.0]),
        shake("shake_y", [0.0, 1.0, 0.0]),
        shake("shake_z", [0.0, 0.0, 1.0]),
        Stage::Hold { duration: 0.2 },
        Stage::RandomRotations { name: "rotate".into(), count: 5, move_time: 0.4, hold_time: 0.2, pivot: Pivot::Tcp },
        Stage::Hold { duration: 0.2 },
        Stage::RandomRotateTranslate {
            name: "rotate_translate".into(),
            count: 5,
            move_time: 0.4,
            hold_time: 0.2,
            distance_per_k: 0.05,
            pivot: Pivot::Tcp,
            drift: false,
        },
    ]
}

/// `lift`, then the corrected perturbations and grasp analytics: what model comparisons use.
fn full() -> Protocol {
    Protocol {
        name: "full".into(),
        version: 3,
        description: "The lift protocol, then the thesis's perturbation tests as its text defines them (shakes \
                      along x, y, z about a fixed centre, five random orientations about the grasp centre, five \
                      random orientations with a 0.05k move), k ~ U[0.4, 0.8]; grasp matrix with 8-edge friction \
                      cones and soft-finger torsion on the finger contacts after the lift."
            .into(),
        quality: Some(thesis_thresholds(MatrixForm::FrictionCone { edges: 8, torsion: true }, ContactSource::Fingers, TorqueLength::ObjectRadius)),
        robustness: corrected_perturbations(),
        perturbation_scale: Some([0.4, 0.8]),
        ..lift()
    }
}

/// `se3dif`, then the published robustness code and metrics, to reproduce the thesis's tables.
fn thesis() -> Protocol {
    let shake = |name: &str, axis: [f64; 3]| Stage::Oscillate {
        name: name.into(),
        axis,
        amplitude_per_k: 0.05,
        time_constant_per_k: 0.04,
        oscillations: 5,
        centre: Centre::CurrentHand,
    };
    // 151 and 51 steps at 250 Hz.
    let (episode, pause) = (0.604, 0.204);
    Protocol {
        name: "thesis".into(),
        version: 2,
        description: "The se3dif protocol, then the thesis's published robustness code (shakes of A = 0.05k \
                      added to the current hand position, so the hand drifts; five absolute random orientations \
                      about the hand origin; five with a 0.05k move re-added every step) until step 3500, and \
                      its frictionless grasp matrix from all hand contacts at step 700, frame and skew bugs fixed."
            .into(),
        quality: Some(thesis_thresholds(MatrixForm::ThesisFrictionless, ContactSource::Hand, TorqueLength::Fixed { metres: 1.0 })),
        robustness: vec![
            shake("shake_x", [1.0, 0.0, 0.0]),
            shake("shake_y", [0.0, 1.0, 0.0]),
            shake("shake_z", [0.0, 0.0, 1.0]),
            Stage::Hold { duration: pause },
            Stage::RandomRotations { name: "rotate".into(), count: 5, move_time: 0.0, hold_time: episode, pivot: Pivot::HandOrigin },
            Stage::Hold { duration: pause },
            Stage::RandomRotateTranslate {
                name: "rotate_translate".into(),
                count: 5,
                move_time: 0.0,
                hold_time: episode,
                distance_per_k: 0.05,
                pivot: Pivot::HandOrigin,
                drift: true,
            },
            Stage::HoldUntil { step: 3500 },
        ],
        perturbation_scale: Some([0.4, 0.8]),
        ..se3dif()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_force_limited_drive_refuses_only_the_stages_that_set_another_force() {
        let full = Protocol::preset("full").unwrap();
        assert!(matches!(full.physics.finger_drive, FingerDrive::ForceLimitedPosition { .. }));
        let cap = full.grip_force;
        let with = |stage: Stage| {
            let mut protocol = full.clone();
            protocol.stages.push(stage);
            protocol.check()
        };
        assert_eq!(with(Stage::Squeeze { steps: 10, force: cap }), Ok(()), "the grip force itself is what the drive gives");
        assert!(with(Stage::Squeeze { steps: 10, force: cap + 1.0 }).unwrap_err().contains(&format!("sets {} N", cap + 1.0)));
        assert_eq!(with(Stage::RampForce { steps: 10, increment: 0.0 }), Ok(()), "a ramp of nothing changes no force");
        let refused = with(Stage::RampForce { steps: 10, increment: 0.5 }).unwrap_err();
        assert!(refused.contains("raises the force by 0.5 N a step but finger drive `force_limited_position` caps"), "{refused}");
    }
}
