//! The protocol's contact as MuJoCo's scene elements take it (shared by the scene and an
//! attached MJCF gripper).

use mujoco_rs::wrappers::mj_editing::{MjsGeom, MjsJoint};

use crate::protocol::physics::Physics;

/// The protocol's contact: how every hand and object geom collides, and how joint limits give
/// (with the same solver reference and impedance).
pub struct Contact {
    friction: [f64; 3],
    solref: [f64; 2],
    solimp: [f64; 3],
    condim: i32,
}

impl Contact {
    /// `object_friction` is the object's sliding friction unless the protocol sets one.
    pub fn of(p: &Physics, object_friction: f64) -> Self {
        Self {
            friction: [p.sliding_friction.unwrap_or(object_friction), p.torsional_friction, p.rolling_friction],
            solref: p.solref,
            solimp: p.solimp,
            condim: p.condim as i32,
        }
    }

    /// Gives `geom` the protocol's contact, at priority 0 (the solimp's transition width and power
    /// stay MuJoCo's).
    pub fn give(&self, geom: &mut MjsGeom) {
        *geom.friction_mut() = self.friction;
        *geom.solref_mut() = self.solref;
        geom.solimp_mut()[..3].copy_from_slice(&self.solimp);
        geom.set_condim(self.condim);
        geom.set_priority(0);
    }

    /// Gives a limited joint's limit the protocol's solver reference and impedance.
    pub fn limit(&self, joint: &mut MjsJoint) {
        *joint.solref_limit_mut() = self.solref;
        joint.solimp_limit_mut()[..3].copy_from_slice(&self.solimp);
    }
}
