//! The engine-neutral description of one object's trials: every collision shape of the hand, its
//! fingers and the object (primitives, and convex hulls as MuJoCo collides them), masses and
//! inertias, the finger joints with their limits and damping, friction, the TCP and the timestep.
//!
//! It is read from the compiled MuJoCo model of the scene (`engine::mujoco::neutral`), so that
//! another engine gets exactly the geometry MuJoCo collides; `mjgrasp export-scene` writes it.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::geometry::pose::{Pose, mj_quat, pose_from_mj};

/// What a trial knows of the hand and object, whatever the engine.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// TCP position in the hand frame, m.
    pub tcp: Vector3<f64>,
    /// Each finger's opening when open (the upper end of its joint range), m.
    pub open_width: f64,
    pub object_mass: f64,
    /// Radius of the sphere about the object's COM that holds all its collision shapes, m.
    pub object_radius: f64,
}

/// A pose relative to a parent frame: position (m) and quaternion (w, x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalPose {
    pub position: [f64; 3],
    pub quaternion: [f64; 4],
}

impl LocalPose {
    pub fn of(pose: &Pose) -> Self {
        LocalPose { position: pose.translation.vector.into(), quaternion: mj_quat(&pose.rotation) }
    }

    /// The pose it describes.
    pub fn pose(&self) -> Pose {
        pose_from_mj(&self.position, &self.quaternion)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ShapeKind {
    /// Half extents, m.
    Box {
        half_extents: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    /// Along the shape frame's z axis.
    Capsule {
        radius: f64,
        half_length: f64,
    },
    /// Along the shape frame's z axis.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    /// The convex hull of these points (shape frame).
    ConvexHull {
        points: Vec<[f64; 3]>,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// The MJCF geom's name, or `geom<N>`.
    pub name: String,
    pub kind: ShapeKind,
    /// In the body's frame.
    pub pose: LocalPose,
    /// Sliding friction coefficient; a contact takes the larger of its two shapes' (MuJoCo's rule).
    pub friction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Inertial {
    pub mass: f64,
    /// Principal frame of inertia in the body frame: its origin is the COM.
    pub frame: LocalPose,
    /// Principal moments, kg·m².
    pub principal_inertia: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub inertial: Inertial,
    pub shapes: Vec<Shape>,
}

/// A finger on a slide joint of the hand, its value the finger's opening.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finger {
    pub body: Body,
    /// The finger body's frame in the hand frame at the joint's reference value (`open`).
    pub frame_at_reference: LocalPose,
    /// The slide axis in the finger's frame (a unit vector); a larger value opens.
    pub axis: [f64; 3],
    /// The joint value at which `frame_at_reference` holds, m.
    pub reference: f64,
    /// Joint limits, m.
    pub range: [f64; 2],
    /// Viscous damping of the joint, N·s/m.
    pub damping: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NeutralScene {
    /// Integration step, s.
    pub timestep: f64,
    /// The hand body; its frame is the grasp frame. It follows the protocol's hand target.
    pub hand: Body,
    /// Left (0), right (1).
    pub fingers: [Finger; 2],
    /// The object: its frame is the world frame at the start of a trial.
    pub object: Body,
    /// TCP in the hand frame, m.
    pub tcp: [f64; 3],
    pub object_radius: f64,
}

impl NeutralScene {
    /// What the protocol stages need to know of this scene.
    pub fn layout(&self) -> Layout {
        Layout { tcp: self.tcp.into(), open_width: self.fingers[0].range[1], object_mass: self.object.inertial.mass, object_radius: self.object_radius }
    }
}
