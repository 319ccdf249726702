//! rapier's own values of a protocol: what `--engine rapier` cannot take from MuJoCo's physics
//! block because the two solvers differ (docs/engines.md). Each preset carries the values
//! calibrated for it, versioned with it; a protocol file without the block runs on
//! [`RapierPhysics::calibrated`], and the run's summary says so.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RapierPhysics {
    /// Solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Projected Gauss–Seidel sweeps within each solver iteration.
    pub internal_pgs_iterations: usize,
    /// Friction solved in the biased (penetration-correcting) pass too, not only in the relaxation:
    /// a squeezed object otherwise creeps between the fingers while its contacts are corrected.
    pub friction_in_bias_pass: bool,
    /// Damping ratio of rapier's soft contacts (their frequency comes from the protocol's
    /// `solref` time constant).
    pub contact_damping_ratio: f64,
    /// Every shape's sliding friction coefficient times this: 1, but where a preset's verdicts
    /// rest on MuJoCo's soft friction, which lets a held object creep out (`acronym`'s impratio).
    #[serde(default = "unscaled")]
    pub friction_scale: f64,
}

pub(crate) fn unscaled() -> f64 {
    1.0
}

impl RapierPhysics {
    /// Chosen on the demo objects against MuJoCo's `lift` verdicts, within the Coulomb slip
    /// boundary test's 5 % (docs/engines.md has the sweep): rapier's default 4 iterations let
    /// grasps slip that MuJoCo holds (33 of 100 held, MuJoCo 85); 8 iterations of 2 sweeps with
    /// friction in the biased pass hold 87 and agree on 98.
    pub fn calibrated() -> Self {
        RapierPhysics { solver_iterations: 8, internal_pgs_iterations: 2, friction_in_bias_pass: true, contact_damping_ratio: 5.0, friction_scale: 1.0 }
    }
}
