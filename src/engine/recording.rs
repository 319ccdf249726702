//! An engine that records the commands the protocol stages give another: the hand target, the
//! finger commands and the object force in force at every step — a trial's inputs as a time
//! series, for `mjgrasp export-scene`.

use nalgebra::Point3;

use super::{Command, Engine, FingerState, HandContact, Layout};
use crate::geometry::pose::Pose;

/// Wraps `inner`; every `step` appends the command in force.
pub struct Recording<'a> {
    inner: &'a mut dyn Engine,
    current: Option<Command>,
    pub steps: Vec<Command>,
}

impl<'a> Recording<'a> {
    pub fn new(inner: &'a mut dyn Engine) -> Self {
        Recording { inner, current: None, steps: Vec::new() }
    }
}

impl Engine for Recording<'_> {
    fn layout(&self) -> &Layout {
        self.inner.layout()
    }

    fn reset(&mut self, hand: &Pose) {
        self.steps.clear();
        self.current = None;
        self.inner.reset(hand);
    }

    fn command(&mut self, command: &Command) {
        self.current = Some(*command);
        self.inner.command(command);
    }

    fn step(&mut self) {
        if let Some(command) = self.current {
            self.steps.push(command);
        }
        self.inner.step();
    }

    fn hand_pose(&self) -> Pose {
        self.inner.hand_pose()
    }

    fn object_frame(&self) -> Pose {
        self.inner.object_frame()
    }

    fn object_com(&self) -> Point3<f64> {
        self.inner.object_com()
    }

    fn fingers(&self) -> [FingerState; 2] {
        self.inner.fingers()
    }

    fn hand_body_poses(&self) -> Vec<Pose> {
        self.inner.hand_body_poses()
    }

    fn contacts(&self) -> Vec<HandContact> {
        self.inner.contacts()
    }

    fn finger_contacts(&self) -> [u32; 2] {
        self.inner.finger_contacts()
    }

    fn max_penetration(&self) -> f64 {
        self.inner.max_penetration()
    }

    fn instability(&self) -> Option<String> {
        self.inner.instability()
    }
}
