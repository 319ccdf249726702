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

/// Merges contacts closer than `distance` whose normals differ by less than `angle` (rad) into
/// one at their force-weighted centre carrying their summed force. MuJoCo reports clusters a
/// fraction of a millimetre apart where the object's hull facets meet a pad; as separate
/// contacts they add nothing to the wrench space but near-duplicate columns.
pub fn merge_nearby(contacts: &[Contact], distance: f64, angle: f64) -> Vec<Contact> {
    let mut merged: Vec<(Contact, f64)> = Vec::new(); // (contact, summed weight)
    for c in contacts {
        let weight = c.normal_force.max(1e-9);
        let close =
            merged.iter_mut().find(|(m, _)| (m.position - c.position).norm() < distance && m.normal.angle(&c.normal) < angle && m.friction == c.friction);
        match close {
            Some((m, total)) => {
                let sum = *total + weight;
                m.position = (m.position * *total + c.position * weight) / sum;
                m.normal = (m.normal * *total + c.normal * weight).normalize();
                m.torsional_friction = m.torsional_friction.max(c.torsional_friction);
                m.normal_force += c.normal_force;
                *total = sum;
            }
            None => merged.push((*c, weight)),
        }
    }
    merged.into_iter().map(|(c, _)| c).collect()
}
