//! What the simulation shows: contacts, poses and distances the stages and the verdict read,
//! from whichever engine runs the trial.

use nalgebra::Translation3;

use super::{Frame, Sim};
use crate::engine::HandPart;
use crate::geometry::pose::Pose;
use crate::metrics::contact::Contact;
use crate::metrics::quality::ContactSource;

impl Sim<'_, '_> {
    /// Hand–object contacts for the analytics, about the object's COM in its frame.
    pub(super) fn contacts(&self, source: ContactSource) -> Vec<Contact> {
        let frame = self.engine.object_frame();
        let com = self.engine.object_com();
        self.engine
            .contacts()
            .into_iter()
            .filter(|c| source == ContactSource::Hand || matches!(c.part, HandPart::Finger(_)))
            .map(|c| Contact::from_world(c.position, c.normal, &frame, com, c.friction, c.normal_force))
            .collect()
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
        self.engine.fingers().iter().map(|f| f.opening).sum()
    }

    /// Number of contacts of each finger with the object.
    pub(super) fn finger_contacts(&self) -> [u32; 2] {
        self.engine.finger_contacts()
    }

    /// Deepest penetration between any hand shape and the object, m (0 when apart).
    pub(super) fn max_penetration(&self) -> f64 {
        self.engine.max_penetration()
    }

    pub(super) fn hand_pose(&self) -> Pose {
        self.engine.hand_pose()
    }

    /// Object pose with its origin at the COM (so displacement measures the COM).
    pub(super) fn object_com_pose(&self) -> Pose {
        let com = self.engine.object_com();
        Pose::from_parts(Translation3::from(com.coords), self.engine.object_frame().rotation)
    }

    pub(super) fn hand_object_distance(&self) -> f64 {
        (self.engine.hand_pose().translation.vector - self.engine.object_frame().translation.vector).norm()
    }

    /// Adds the current state to the trajectory being recorded.
    pub(super) fn record_frame(&mut self) {
        let frame = Frame {
            time: self.steps as f64 * self.protocol.physics.control_dt(),
            running: self.running,
            hand: self.hand_pose(),
            object: self.engine.object_frame(),
            fingers: self.engine.fingers().map(|f| f.opening),
            bodies: self.engine.hand_body_poses(),
            contacts: self.finger_contacts(),
        };
        if let Some((_, frames)) = &mut self.trace {
            frames.push(frame);
        }
    }
}
