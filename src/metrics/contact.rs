//! A contact on the object, in the object's frame with the origin at its centre of mass.

use nalgebra::{Isometry3, Point3, Vector3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact point relative to the COM, object frame, m.
    pub position: Vector3<f64>,
    /// Unit normal pointing into the object: the direction the finger pushes.
    pub normal: Vector3<f64>,
    /// Sliding friction coefficient μ.
    pub friction: f64,
    /// Torsional friction coefficient (m): the largest torque about the normal per newton of
    /// normal force; 0 for a point contact.
    pub torsional_friction: f64,
    /// Normal force the simulation computed, N.
    pub normal_force: f64,
}

impl Contact {
    /// A contact given in the world frame, re-expressed about the COM in the object frame, so
    /// that metrics do not depend on where the object is or how it is turned.
    pub fn from_world(
        point: Point3<f64>,
        normal: Vector3<f64>,
        object_frame: &Isometry3<f64>,
        com_world: Point3<f64>,
        friction: [f64; 2],
        normal_force: f64,
    ) -> Self {
        let to_object = object_frame.rotation.inverse();
        Contact {
            position: to_object * (point - com_world),
            normal: (to_object * normal).normalize(),
            friction: friction[0],
            torsional_friction: friction[1],
            normal_force,
        }
    }
}
