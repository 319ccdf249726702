//! What the simulation shows: contacts, poses and distances the stages and the verdict read.

use nalgebra::{Point3, Translation3, Vector3};

use super::{Frame, Sim};
use crate::geometry::pose::{Pose, pose_from_mj};
use crate::metrics::contact::Contact;
use crate::metrics::quality::ContactSource;

impl Sim<'_, '_> {
    /// Hand–object contacts for the analytics, about the object's COM in its frame.
    pub(super) fn contacts(&self, source: ContactSource) -> Vec<Contact> {
        let ids = &self.world.ids;
        let geom_body = self.world.model.geom_bodyid();
        let hand: Vec<usize> = match source {
            ContactSource::Fingers => ids.finger_bodies.to_vec(),
            ContactSource::Hand => vec![ids.hand_body, ids.finger_bodies[0], ids.finger_bodies[1]],
        };
        let b = ids.object_body;
        let frame = pose_from_mj(&self.data.xpos()[b], &self.data.xquat()[b]);
        let com = Point3::from(self.data.xipos()[b]);
        let mut contacts = Vec::new();
        for (i, c) in self.data.contact().iter().enumerate() {
            let bodies = [geom_body[c.geom[0] as usize] as usize, geom_body[c.geom[1] as usize] as usize];
            let Some(object_side) = bodies.iter().position(|&body| body == b) else { continue };
            if !hand.contains(&bodies[1 - object_side]) {
                continue;
            }
            // MuJoCo's normal points from the first geom to the second; ours into the object.
            let sign = if object_side == 1 { 1.0 } else { -1.0 };
            let normal = Vector3::new(c.frame[0], c.frame[1], c.frame[2]) * sign;
            let torsion = if c.dim >= 4 { c.friction[1] } else { 0.0 };
            let force = self.data.contact_force(i)[0];
            contacts.push(Contact::from_world(Point3::from(c.pos), normal, &frame, com, [c.friction[0], torsion], force));
        }
        contacts
    }

    /// The object touches neither finger and the fingers have closed on nothing: with the
    /// fingers pressed shut, nothing can come back between them.
    pub(super) fn object_gone(&self) -> bool {
        /// Total finger opening, m, below which nothing is between the fingers.
        const SHUT: f64 = 1e-3;
        self.finger_gap() < SHUT && self.finger_contacts() == [0, 0]
    }

    /// Distance between the fingers' pads, m (the sum of the finger joints' openings).
    pub(super) fn finger_gap(&self) -> f64 {
        let q = self.data.qpos();
        self.world.ids.finger_qpos.iter().map(|&a| q[a]).sum()
    }

    /// Number of contacts of each finger with the object.
    pub(super) fn finger_contacts(&self) -> [u32; 2] {
        let ids = &self.world.ids;
        let geom_body = self.world.model.geom_bodyid();
        let mut count = [0; 2];
        for c in self.data.contact() {
            let bodies = [geom_body[c.geom[0] as usize] as usize, geom_body[c.geom[1] as usize] as usize];
            if !bodies.contains(&ids.object_body) {
                continue;
            }
            for (i, &finger) in ids.finger_bodies.iter().enumerate() {
                if bodies.contains(&finger) {
                    count[i] += 1;
                }
            }
        }
        count
    }

    /// Deepest penetration between any hand geom and the object, m (0 when apart).
    pub(super) fn max_penetration(&self) -> f64 {
        let object = self.world.ids.object_body;
        let geom_body = self.world.model.geom_bodyid();
        self.data
            .contact()
            .iter()
            .filter(|c| [c.geom[0], c.geom[1]].iter().any(|&g| geom_body[g as usize] as usize == object))
            .map(|c| -c.dist)
            .fold(0.0, f64::max)
    }

    pub(super) fn hand_pose(&self) -> Pose {
        let b = self.world.ids.hand_body;
        pose_from_mj(&self.data.xpos()[b], &self.data.xquat()[b])
    }

    /// Object pose with its origin at the COM (so displacement measures the COM).
    pub(super) fn object_com_pose(&self) -> Pose {
        let b = self.world.ids.object_body;
        let frame = pose_from_mj(&self.data.xpos()[b], &self.data.xquat()[b]);
        let com = self.data.xipos()[b];
        Pose::from_parts(Translation3::new(com[0], com[1], com[2]), frame.rotation)
    }

    pub(super) fn hand_object_distance(&self) -> f64 {
        let xpos = self.data.xpos();
        let (h, o) = (xpos[self.world.ids.hand_body], xpos[self.world.ids.object_body]);
        ((h[0] - o[0]).powi(2) + (h[1] - o[1]).powi(2) + (h[2] - o[2]).powi(2)).sqrt()
    }

    /// Adds the current state to the trajectory being recorded.
    pub(super) fn record_frame(&mut self) {
        let q = self.data.qpos();
        let b = self.world.ids.object_body;
        let frame = Frame {
            time: self.steps as f64 * self.protocol.physics.control_dt(),
            stage: self.stage.to_string(),
            hand: self.hand_pose(),
            object: pose_from_mj(&self.data.xpos()[b], &self.data.xquat()[b]),
            fingers: self.world.ids.finger_qpos.map(|a| q[a]),
            contacts: self.finger_contacts(),
        };
        if let Some((_, frames)) = &mut self.trace {
            frames.push(frame);
        }
    }
}
