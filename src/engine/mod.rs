//! The physics engines a trial can run on, behind one small interface ([`Engine`]): the protocol
//! stages (`sim::trial`) place the hand, command the fingers, step, and read poses and contacts;
//! they never name an engine. [`mujoco`] runs the compiled MJCF scene; [`rapier`] builds a rapier
//! world from the engine-neutral description of the same scene ([`crate::scene::neutral`]), so
//! both simulate the same parts, masses, friction and hand (docs/engines.md).

pub mod mujoco;
pub mod rapier;
pub mod recording;

use std::fmt;
use std::str::FromStr;

use anyhow::{Context, Result, bail};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::pose::Pose;
use crate::protocol::Protocol;
use crate::scene::ObjectModel;
use crate::scene::gripper::Gripper;
pub use crate::scene::neutral::Layout;

/// The engine of a run, as `--engine` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EngineKind {
    #[default]
    Mujoco,
    Rapier,
}

impl EngineKind {
    pub const ALL: [EngineKind; 2] = [EngineKind::Mujoco, EngineKind::Rapier];

    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Mujoco => "mujoco",
            EngineKind::Rapier => "rapier",
        }
    }

    /// The engine library's version this build links.
    pub fn version(self) -> &'static str {
        match self {
            EngineKind::Mujoco => crate::MUJOCO_VERSION,
            EngineKind::Rapier => crate::RAPIER_VERSION,
        }
    }

    /// What records and summaries carry about the engine.
    pub fn info(self) -> EngineInfo {
        EngineInfo { name: self.name().into(), version: self.version().into() }
    }
}

impl fmt::Display for EngineKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EngineKind {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> Result<Self> {
        match EngineKind::ALL.into_iter().find(|k| k.name() == text.trim().to_ascii_lowercase()) {
            Some(kind) => Ok(kind),
            None => bail!("unknown engine {text:?} (known: mujoco, rapier)"),
        }
    }
}

/// The engine that made a record: its name and library version.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EngineInfo {
    pub name: String,
    pub version: String,
}

impl EngineInfo {
    /// What a record written before engines were recorded (mjgrasp < 0.12) was made with.
    pub fn legacy_mujoco(version: &str) -> Self {
        EngineInfo { name: "mujoco".into(), version: version.into() }
    }
}

/// A finger's joint: its opening (m) and opening speed (m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerState {
    pub opening: f64,
    pub speed: f64,
}

/// Which part of the hand touches the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandPart {
    Palm,
    /// Finger 0 (left) or 1 (right).
    Finger(usize),
}

/// One hand–object contact in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandContact {
    pub part: HandPart,
    pub position: Point3<f64>,
    /// Unit normal pointing into the object.
    pub normal: Vector3<f64>,
    /// Normal force, N.
    pub normal_force: f64,
    /// Sliding and torsional friction coefficients of the contact.
    pub friction: [f64; 2],
}

/// One command of a protocol step: where the hand should be, what each finger's actuator gets
/// (a force in N for the motor drive, a target opening in m for the position drive — the same
/// meaning in every engine), and the force on the object's COM (gravity), N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub hand_target: Pose,
    pub fingers: [f64; 2],
    pub object_force: Vector3<f64>,
}

/// One simulated world of a worker: the interface the protocol stages drive.
pub trait Engine {
    fn layout(&self) -> &Layout;
    /// Back to the start of a trial: the hand (and its target) at `hand`, the fingers open, the
    /// object at rest at the world origin, contacts computed.
    fn reset(&mut self, hand: &Pose);
    /// Applies a command; it holds until the next one.
    fn command(&mut self, command: &Command);
    /// One integration step of the protocol's timestep.
    fn step(&mut self);
    fn hand_pose(&self) -> Pose;
    /// The object body's frame (its mesh's frame).
    fn object_frame(&self) -> Pose;
    /// The object's centre of mass, world frame.
    fn object_com(&self) -> Point3<f64>;
    fn fingers(&self) -> [FingerState; 2];
    /// Each body of an attached MJCF gripper in the hand frame, in the order of
    /// [`mujoco::World::drawn_hand_bodies`]; empty for slide fingers, which replays draw from
    /// their openings.
    fn hand_body_poses(&self) -> Vec<Pose>;
    /// Hand–object contacts now.
    fn contacts(&self) -> Vec<HandContact>;
    /// Contacts of each finger with the object (cheaper than [`Engine::contacts`]).
    fn finger_contacts(&self) -> [u32; 2];
    /// Deepest overlap between any hand shape and the object, m (0 when apart).
    fn max_penetration(&self) -> f64;
    /// Why the simulation can no longer be trusted, if it cannot: the engine's own warnings, a
    /// non-finite state, or a speed no grasp reaches.
    fn instability(&self) -> Option<String>;
}

/// Speeds above this (m/s or rad/s) mean a diverging simulation; ejected objects reach tens.
pub const DIVERGING_SPEED: f64 = 1e3;

/// The compiled scene of one object for the chosen engine, shared read-only by the workers; each
/// worker makes its own [`Engine`] from it.
pub enum ObjectWorld {
    Mujoco(mujoco::World),
    Rapier(rapier::RapierWorld),
}

impl ObjectWorld {
    /// The scene of `object` for `engine`: MuJoCo's compiled model, or a rapier world built from
    /// its engine-neutral description (the same shapes, masses and friction). The hand starts at
    /// the origin; trials move it.
    pub fn build(object: &ObjectModel, protocol: &Protocol, gripper: &Gripper, engine: EngineKind) -> Result<ObjectWorld> {
        let mujoco = mujoco::World::compile(mujoco::scene::scene_spec(object, protocol, gripper, &Pose::identity())?, gripper, protocol)?;
        Ok(match engine {
            EngineKind::Mujoco => ObjectWorld::Mujoco(mujoco),
            EngineKind::Rapier => {
                let scene = mujoco::neutral::neutral_scene(&mujoco).with_context(|| format!("gripper {} on rapier", gripper.name()))?;
                ObjectWorld::Rapier(rapier::RapierWorld::new(scene, protocol)?)
            }
        })
    }

    /// Refuses, before a run writes anything, an MJCF gripper whose interface does not fit its
    /// MJCF (a name it lacks, a stroke its pads do not open to) or that `engine` cannot run: it
    /// is compiled into a scene with a small cube. The parallel-jaw models need no check (their
    /// MJCF is written by mjgrasp).
    pub fn check_gripper(gripper: &Gripper, protocol: &Protocol, engine: EngineKind) -> Result<()> {
        let Some(mjcf) = gripper.attached_mjcf() else { return Ok(()) };
        let cube = crate::geometry::decomposition::Decomposition {
            hulls: vec![(0..8).map(|k| [0, 1, 2].map(|axis| if k >> axis & 1 == 1 { 0.01 } else { -0.01 })).collect()],
        };
        let mass = crate::geometry::mass::MassProperties { mass: 0.01, com: [0.0; 3], inertia: nalgebra::Matrix3::identity() * 1e-6 };
        let object = ObjectModel { name: "check", hulls: &cube, mass: &mass, volume: 8e-6, friction: 1.0, visual_mesh_file: None };
        match ObjectWorld::build(&object, protocol, gripper, engine)? {
            ObjectWorld::Mujoco(world) => mujoco::attach::check_stroke(&world, mjcf),
            // Not reached: the engine-neutral scene refuses an MJCF gripper.
            ObjectWorld::Rapier(_) => Ok(()),
        }
    }

    /// An attached MJCF gripper's bodies as replays draw them (none for slide fingers).
    pub fn drawn_hand_bodies(&self) -> Vec<mujoco::drawn::DrawnBody> {
        match self {
            ObjectWorld::Mujoco(world) => world.drawn_hand_bodies(),
            ObjectWorld::Rapier(_) => Vec::new(),
        }
    }

    /// A worker's own engine over this scene.
    pub fn instance(&self) -> Box<dyn Engine> {
        match self {
            ObjectWorld::Mujoco(world) => Box::new(world.instance()),
            ObjectWorld::Rapier(world) => Box::new(world.instance()),
        }
    }
}
