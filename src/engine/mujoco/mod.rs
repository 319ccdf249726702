//! MuJoCo: the scene built with MuJoCo's model editing ([`scene`]), compiled once ([`World`],
//! shared by the workers), and a worker's simulation state over it ([`MujocoEngine`]). The hand
//! is a free body welded (softly) to a mocap target; the fingers are slide joints driven by the
//! protocol's actuators, or the pads of an MJCF gripper ([`attach`]) moved by its own actuator;
//! gravity acts on the object only, through `xfrc_applied`. [`neutral`] reads the scene for
//! other engines, [`drawn`] an MJCF gripper's bodies for replays.

pub mod attach;
pub mod contact;
pub mod drawn;
pub mod hand;
pub mod neutral;
pub mod scene;

use std::sync::Arc;

use anyhow::{Result, anyhow};
use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_logging::{log_config, set_log_config};
use nalgebra::{Point3, Vector3};

use super::{Command, DIVERGING_SPEED, Engine, FingerState, HandContact, HandPart, Layout};
use crate::geometry::pose::{Pose, mj_quat, pose_from_mj};
use crate::protocol::Protocol;
use crate::scene::gripper::Gripper;
use crate::scene::names;

/// Where things live in the compiled model.
#[derive(Debug, Clone)]
pub struct Ids {
    pub hand_body: usize,
    pub object_body: usize,
    pub hand_qpos: usize,
    pub object_qpos: usize,
    pub mocap: usize,
    pub fingers: FingerIds,
}

/// How the fingers move and are driven.
#[derive(Debug, Clone)]
pub enum FingerIds {
    /// Two fingers on slide joints whose value is each finger's opening, one actuator each.
    Slides(SlideIds),
    /// An attached MJCF gripper ([`attach`]): pads moved by its own mechanism, one actuator.
    Mechanism(Box<MechanismIds>),
}

#[derive(Debug, Clone)]
pub struct SlideIds {
    pub bodies: [usize; 2],
    pub joints: [usize; 2],
    pub qpos: [usize; 2],
    pub dof: [usize; 2],
    pub actuators: [usize; 2],
}

/// An MJCF gripper's pads and the actuator that closes them.
#[derive(Debug, Clone)]
pub struct MechanismIds {
    /// Pad geoms of finger 0 (+x) and finger 1 (−x).
    pub pads: [Vec<usize>; 2],
    pub actuator: usize,
    /// Controls of the open and the closed hand (position drive).
    pub open_ctrl: f64,
    pub closed_ctrl: f64,
    /// Pad normal force per unit of actuator force.
    pub pad_force_per_unit: f64,
    /// Whether the actuator is a force motor (the protocol's `motor` drive) or the gripper's own
    /// servo, its force capped at the grip force.
    pub motor: bool,
    pub stroke: f64,
    /// Every body of the gripper below the hand body (replays draw them).
    pub bodies: Vec<usize>,
}

/// A worker's simulation state over a shared model.
pub type Data = MjData<Arc<MjModel>>;

/// One compiled model, shared read-only by every worker (`MjModel` is `Sync`).
pub struct World {
    pub model: Arc<MjModel>,
    pub ids: Ids,
    pub layout: Layout,
}

impl World {
    /// The compiled scene of `spec` (from [`scene::scene_spec`]), with an MJCF gripper's
    /// mechanism found in it.
    pub fn compile(mut spec: MjSpec, gripper: &Gripper, protocol: &Protocol) -> Result<Self> {
        keep_mujoco_messages_on_the_console();
        let model = spec.compile().map_err(|e| match gripper.attached_mjcf() {
            Some(mjcf) => anyhow!("{}: MuJoCo cannot compile the scene with this gripper: {e}", mjcf.interface.display()),
            None => anyhow!("MuJoCo rejected the scene: {e}"),
        })?;
        let mechanism = gripper.attached_mjcf().map(|mjcf| attach::mechanism(&model, mjcf, protocol)).transpose()?;
        World::from_model(model, mechanism)
    }

    fn from_model(model: MjModel, mechanism: Option<MechanismIds>) -> Result<Self> {
        let ids = Ids::find(&model, mechanism)?;
        let tcp_site = model.name_to_id(MjtObjBase::mjOBJ_SITE, names::TCP_SITE).ok_or_else(|| anyhow!("scene has no site named {}", names::TCP_SITE))?;
        let tcp = model.site_pos()[tcp_site];
        let open_width = match &ids.fingers {
            FingerIds::Slides(slides) => model.jnt_range()[slides.joints[0]][1],
            FingerIds::Mechanism(m) => m.stroke,
        };
        let layout = Layout {
            tcp: Vector3::new(tcp[0], tcp[1], tcp[2]),
            open_width,
            object_mass: model.body_mass()[ids.object_body],
            object_radius: bounding_radius(&model, ids.object_body),
        };
        Ok(Self { model: Arc::new(model), ids, layout })
    }

    pub fn new_data(&self) -> Data {
        MjData::new(Arc::clone(&self.model))
    }

    pub fn instance(&self) -> MujocoEngine {
        MujocoEngine { data: self.new_data(), ids: self.ids.clone(), layout: self.layout.clone(), pads: [FingerState::default(); 2] }
    }
}

/// MuJoCo prints its warnings on stderr and, by default, also appends them to MUJOCO_LOG.TXT in
/// the working directory — a stray file in the user's folder (or repository) for every run with a
/// diverging trial. The trial already records the warning; stderr keeps the console copy.
fn keep_mujoco_messages_on_the_console() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    // SAFETY: every use of MuJoCo starts by compiling a model here, so no thread reads the log
    // configuration while the first caller writes it (`call_once` holds the others).
    ONCE.call_once(|| unsafe { set_log_config(log_config().with_logto_file(false)) });
}

/// Hands freed heap pages back to the system. A worker moving to the next object frees the last
/// one's `MjData` (its arena is 14 MB of which a trial touches a few) and the compiler frees its
/// scratch; glibc keeps such pages resident when other allocations sit above them, so over
/// hundreds of objects a run's memory would creep up by that much per object.
pub fn release_freed_memory() {
    // SAFETY: malloc_trim only releases memory that no allocation uses.
    unsafe {
        libc::malloc_trim(0);
    }
}

impl Ids {
    fn find(model: &MjModel, mechanism: Option<MechanismIds>) -> Result<Self> {
        let id = |kind: MjtObjBase, name: &str| model.name_to_id(kind, name).ok_or_else(|| anyhow!("scene has no {kind:?} named {name}"));
        let body = |name| id(MjtObjBase::mjOBJ_BODY, name);
        let joint = |name| id(MjtObjBase::mjOBJ_JOINT, name);
        let qpos = |j: usize| model.jnt_qposadr()[j] as usize;
        let dof = |j: usize| model.jnt_dofadr()[j] as usize;
        let hand_free = joint("hand_free")?;
        let object_free = joint("object_free")?;
        let target = body(names::TARGET)?;
        let fingers = match mechanism {
            Some(m) => FingerIds::Mechanism(Box::new(m)),
            None => {
                let joints = [joint(names::FINGER_LEFT)?, joint(names::FINGER_RIGHT)?];
                FingerIds::Slides(SlideIds {
                    bodies: [body(names::FINGER_LEFT)?, body(names::FINGER_RIGHT)?],
                    joints,
                    qpos: joints.map(qpos),
                    dof: joints.map(dof),
                    actuators: [id(MjtObjBase::mjOBJ_ACTUATOR, names::FINGER_LEFT)?, id(MjtObjBase::mjOBJ_ACTUATOR, names::FINGER_RIGHT)?],
                })
            }
        };
        Ok(Self {
            hand_body: body(names::HAND)?,
            object_body: body(names::OBJECT)?,
            hand_qpos: qpos(hand_free),
            object_qpos: qpos(object_free),
            mocap: model.body_mocapid()[target] as usize,
            fingers,
        })
    }
}

/// From MuJoCo's per-geom bounding spheres: the largest |geom centre − COM| + geom radius.
fn bounding_radius(model: &MjModel, body: usize) -> f64 {
    let com = Vector3::from(model.body_ipos()[body]);
    let (bodies, positions, radii, contype) = (model.geom_bodyid(), model.geom_pos(), model.geom_rbound(), model.geom_contype());
    (0..bodies.len())
        .filter(|&g| bodies[g] as usize == body && contype[g] != 0)
        .map(|g| (Vector3::from(positions[g]) - com).norm() + radii[g])
        .fold(0.0, f64::max)
}

/// The MuJoCo warnings that mean a step's result cannot be trusted, with what records call them
/// (`mjtWarning` of MuJoCo 3.17; `mjWARN_INERTIA` is a compile-time matter and never fires here).
const UNSTABLE_WARNINGS: [(mjtWarning, &str); 6] = [
    (mjtWarning::mjWARN_CONTACTFULL, "contact buffer full"),
    (mjtWarning::mjWARN_CNSTRFULL, "constraint buffer full"),
    (mjtWarning::mjWARN_BADQPOS, "bad qpos (NaN, Inf or huge value)"),
    (mjtWarning::mjWARN_BADQVEL, "bad qvel (NaN, Inf or huge value)"),
    (mjtWarning::mjWARN_BADQACC, "bad qacc (NaN, Inf or huge value)"),
    (mjtWarning::mjWARN_BADCTRL, "bad ctrl (NaN, Inf or huge value)"),
];

/// A worker's MuJoCo state for one object.
pub struct MujocoEngine {
    data: Data,
    ids: Ids,
    layout: Layout,
    /// An MJCF gripper's pad openings and their speeds, updated each step.
    pads: [FingerState; 2],
}

impl MujocoEngine {
    fn body_pose(&self, body: usize) -> Pose {
        pose_from_mj(&self.data.xpos()[body], &self.data.xquat()[body])
    }

    /// Which hand part a geom is, if it is one: a finger's body or pad, else any body of the hand.
    fn hand_part(&self, geom: usize) -> Option<HandPart> {
        let model = self.data.model();
        let body = model.geom_bodyid()[geom] as usize;
        let finger = match &self.ids.fingers {
            FingerIds::Slides(slides) => slides.bodies.iter().position(|&f| f == body),
            FingerIds::Mechanism(m) => m.pads.iter().position(|pads| pads.contains(&geom)),
        };
        match finger {
            Some(i) => Some(HandPart::Finger(i)),
            None => (model.body_rootid()[body] as usize == self.ids.hand_body).then_some(HandPart::Palm),
        }
    }

    /// The hand part and object side of each hand–object contact, by contact index.
    fn hand_object_contacts(&self) -> impl Iterator<Item = (usize, HandPart, usize)> + '_ {
        let geom_body = self.data.model().geom_bodyid();
        self.data.contact().iter().enumerate().filter_map(move |(i, c)| {
            let geoms = [c.geom[0] as usize, c.geom[1] as usize];
            let object_side = geoms.iter().position(|&g| geom_body[g] as usize == self.ids.object_body)?;
            let part = self.hand_part(geoms[1 - object_side])?;
            Some((i, part, object_side))
        })
    }

    /// An MJCF gripper's pad openings now: each finger's distance from the grasp frame's y–z plane
    /// to its pads' innermost face (the pads' bounding boxes, turned into the hand frame).
    fn pad_openings(&self, pads: &[Vec<usize>; 2]) -> [f64; 2] {
        let hand = self.body_pose(self.ids.hand_body);
        let to_hand = hand.rotation.inverse().to_rotation_matrix();
        let (positions, orientations, boxes) = (self.data.geom_xpos(), self.data.geom_xmat(), self.data.model().geom_aabb());
        [0, 1].map(|i| {
            let side = if i == 0 { 1.0 } else { -1.0 };
            pads[i]
                .iter()
                .map(|&g| {
                    let rotation = to_hand * nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_row_slice(&orientations[g]));
                    let aabb = boxes[g];
                    let centre = hand.inverse_transform_point(&Point3::from(positions[g])) + rotation * Vector3::new(aabb[0], aabb[1], aabb[2]);
                    let reach = (0..3).map(|j| rotation[(0, j)].abs() * aabb[3 + j]).sum::<f64>();
                    side * centre.x - reach
                })
                .fold(f64::INFINITY, f64::min)
        })
    }

    /// Updates the pad openings and their speeds after `dt` seconds (0 at a reset).
    fn track_pads(&mut self, dt: f64) {
        let FingerIds::Mechanism(m) = &self.ids.fingers else { return };
        let now = self.pad_openings(&m.pads);
        self.pads = [0, 1].map(|i| FingerState { opening: now[i], speed: if dt > 0.0 { (now[i] - self.pads[i].opening) / dt } else { 0.0 } });
    }

    /// The control of an MJCF gripper's actuator for a command's finger values: a closing force
    /// (motor drive) or a target opening (position drive), the mean of the two fingers'.
    fn mechanism_ctrl(m: &MechanismIds, fingers: [f64; 2]) -> f64 {
        let value = (fingers[0] + fingers[1]) / 2.0;
        let closing = (m.closed_ctrl - m.open_ctrl).signum();
        if m.motor {
            // A finger value is a force that opens it: the actuator gets the closing force.
            closing * -value / m.pad_force_per_unit
        } else {
            m.closed_ctrl + (m.open_ctrl - m.closed_ctrl) * (value / m.stroke).clamp(0.0, 1.0)
        }
    }
}

impl Engine for MujocoEngine {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn reset(&mut self, hand: &Pose) {
        self.data.reset();
        let ids = &self.ids;
        let t = hand.translation.vector;
        let q = mj_quat(&hand.rotation);
        let qpos = self.data.qpos_mut();
        qpos[ids.hand_qpos..ids.hand_qpos + 3].copy_from_slice(&[t.x, t.y, t.z]);
        qpos[ids.hand_qpos + 3..ids.hand_qpos + 7].copy_from_slice(&q);
        match &ids.fingers {
            FingerIds::Slides(slides) => slides.qpos.iter().for_each(|&adr| qpos[adr] = self.layout.open_width),
            // The MJCF's own reference pose (qpos0), which the interface's stroke was checked on.
            FingerIds::Mechanism(m) => self.data.ctrl_mut()[m.actuator] = if m.motor { 0.0 } else { m.open_ctrl },
        }
        self.data.mocap_pos_mut()[ids.mocap] = [t.x, t.y, t.z];
        self.data.mocap_quat_mut()[ids.mocap] = q;
        self.data.forward();
        self.track_pads(0.0);
    }

    fn command(&mut self, command: &Command) {
        let ids = &self.ids;
        let t = command.hand_target.translation.vector;
        self.data.mocap_pos_mut()[ids.mocap] = [t.x, t.y, t.z];
        self.data.mocap_quat_mut()[ids.mocap] = mj_quat(&command.hand_target.rotation);
        let ctrl = self.data.ctrl_mut();
        match &ids.fingers {
            FingerIds::Slides(slides) => (0..2).for_each(|i| ctrl[slides.actuators[i]] = command.fingers[i]),
            FingerIds::Mechanism(m) => ctrl[m.actuator] = MujocoEngine::mechanism_ctrl(m, command.fingers),
        }
        let f = command.object_force;
        self.data.xfrc_applied_mut()[ids.object_body] = [f.x, f.y, f.z, 0.0, 0.0, 0.0];
    }

    fn step(&mut self) {
        self.data.step();
        self.track_pads(self.data.model().opt().timestep);
    }

    fn hand_pose(&self) -> Pose {
        self.body_pose(self.ids.hand_body)
    }

    fn object_frame(&self) -> Pose {
        self.body_pose(self.ids.object_body)
    }

    fn object_com(&self) -> Point3<f64> {
        Point3::from(self.data.xipos()[self.ids.object_body])
    }

    fn fingers(&self) -> [FingerState; 2] {
        match &self.ids.fingers {
            FingerIds::Slides(slides) => {
                let (q, v) = (self.data.qpos(), self.data.qvel());
                [0, 1].map(|i| FingerState { opening: q[slides.qpos[i]], speed: v[slides.dof[i]] })
            }
            FingerIds::Mechanism(_) => self.pads,
        }
    }

    fn hand_body_poses(&self) -> Vec<Pose> {
        let FingerIds::Mechanism(m) = &self.ids.fingers else { return Vec::new() };
        let hand = self.body_pose(self.ids.hand_body).inverse();
        m.bodies.iter().map(|&b| hand * self.body_pose(b)).collect()
    }

    fn contacts(&self) -> Vec<HandContact> {
        let contacts = self.data.contact();
        self.hand_object_contacts()
            .map(|(i, part, object_side)| {
                let c = &contacts[i];
                // MuJoCo's normal points from the first geom to the second; ours into the object.
                let sign = if object_side == 1 { 1.0 } else { -1.0 };
                let torsion = if c.dim >= 4 { c.friction[1] } else { 0.0 };
                HandContact {
                    part,
                    position: Point3::from(c.pos),
                    normal: Vector3::new(c.frame[0], c.frame[1], c.frame[2]) * sign,
                    normal_force: self.data.contact_force(i)[0],
                    friction: [c.friction[0], torsion],
                }
            })
            .collect()
    }

    fn finger_contacts(&self) -> [u32; 2] {
        let mut count = [0; 2];
        for (_, part, _) in self.hand_object_contacts() {
            if let HandPart::Finger(i) = part {
                count[i] += 1;
            }
        }
        count
    }

    fn max_penetration(&self) -> f64 {
        let contacts = self.data.contact();
        self.hand_object_contacts().map(|(i, _, _)| -contacts[i].dist).fold(0.0, f64::max)
    }

    fn instability(&self) -> Option<String> {
        let warnings = &self.data.ffi().warning;
        if let Some((_, name)) = UNSTABLE_WARNINGS.iter().find(|(w, _)| warnings[*w as usize].number > 0) {
            return Some(format!("MuJoCo warning: {name}"));
        }
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        if qpos.iter().chain(qvel).any(|v| !v.is_finite()) {
            return Some("non-finite state".into());
        }
        qvel.iter().find(|v| v.abs() > DIVERGING_SPEED).map(|v| format!("diverging: a speed of {v:.3e}"))
    }
}
