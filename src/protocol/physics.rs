//! MuJoCo settings of a protocol: everything the compiled model depends on, in one struct.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Cone {
    Pyramidal,
    Elliptic,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Physics {
    /// Integration step, s.
    pub timestep: f64,
    /// MuJoCo steps per protocol (control) step; stage step counts are control steps.
    pub substeps: u32,
    pub cone: Cone,
    /// Contact dimensionality: 3 = sliding friction, 4 = plus torsional (soft finger).
    pub condim: u32,
    /// Contact and joint-limit softness (MuJoCo solref: time constant ≥ 2·timestep, damping ratio).
    pub solref: [f64; 2],
    pub solimp: [f64; 3],
    pub impratio: f64,
    /// Sliding friction coefficient for every contact; `None` takes the object's
    /// (`object/friction` of the h5, ACRONYM's 1.0).
    pub sliding_friction: Option<f64>,
    /// Torsional friction coefficient, m (torque per unit normal force).
    pub torsional_friction: f64,
    pub rolling_friction: f64,
    /// Viscous damping of each finger joint, N·s/m.
    pub finger_damping: f64,
    pub finger_drive: FingerDrive,
    /// Softness of the weld that makes the hand follow its mocap target.
    pub weld_solref: [f64; 2],
    /// Actuator limit of each finger motor, N.
    pub max_finger_force: f64,
    /// Object density, kg/m³, replacing the object's own mass and inertia (scaled to density ×
    /// mesh volume, COM kept); `None` keeps the h5's.
    #[serde(default)]
    pub object_density: Option<f64>,
    /// Iterations of MuJoCo's constraint solver per step; `None` (left out of the JSON): MuJoCo's
    /// default, 100. A convergence check doubles it (docs/calibration.md).
    #[serde(default, skip_serializing_if = "crate::layout::unset")]
    pub solver_iterations: Option<u32>,
    /// At most this many vertices on each convex part of the object (MuJoCo's `maxhullvert`):
    /// fewer vertices, a cheaper narrowphase; `None` (left out of the JSON): the parts as they are.
    #[serde(default, skip_serializing_if = "crate::layout::unset")]
    pub max_hull_vertices: Option<u32>,
    /// Iterations of MuJoCo's no-slip solver after the main one (`noslip_iterations`): friction
    /// that holds a load below μ·N without MuJoCo's soft creep; `None` (left out of the JSON): off.
    #[serde(default, skip_serializing_if = "crate::layout::unset")]
    pub noslip_iterations: Option<u32>,
}

impl Physics {
    /// Duration of one protocol (control) step, s.
    pub fn control_dt(&self) -> f64 {
        self.timestep * self.substeps as f64
    }
}

/// How the fingers are driven.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FingerDrive {
    /// A force command per step (the protocol's force schedule).
    Motor,
    /// A position servo (stiffness `kp`, N/m) whose target closes at `speed` (m/s) down to
    /// `overshoot` past fully closed, its force clamped to the grip force: the fingers close at
    /// a set speed, and once blocked the servo saturates, so they squeeze with exactly the grip
    /// force. (A velocity servo cannot do this: MuJoCo's implicit integration keeps its damping
    /// even while the force is clamped.)
    ForceLimitedPosition { speed: f64, kp: f64, overshoot: f64 },
}
