//! MuJoCo: the compiled MJCF scene ([`World`], shared by the workers) and a worker's simulation
//! state over it ([`MujocoEngine`]). The hand is a free body welded (softly) to a mocap target;
//! the fingers are slide joints driven by the protocol's actuators; gravity acts on the object
//! only, through `xfrc_applied` (crate::scene). [`neutral`] reads the scene for other engines.

pub mod neutral;

use std::sync::Arc;

use anyhow::{Result, anyhow};
use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_logging::{log_config, set_log_config};
use nalgebra::{Point3, Vector3};

use super::{Command, DIVERGING_SPEED, Engine, FingerState, HandContact, HandPart, Layout};
use crate::geometry::pose::{Pose, mj_quat, pose_from_mj};
use crate::scene::names;

/// Where things live in the compiled model.
#[derive(Debug, Clone)]
pub struct Ids {
    pub hand_body: usize,
    pub object_body: usize,
    pub finger_bodies: [usize; 2],
    pub finger_joints: [usize; 2],
    pub hand_qpos: usize,
    pub object_qpos: usize,
    pub finger_qpos: [usize; 2],
    pub finger_dof: [usize; 2],
    pub actuators: [usize; 2],
    pub mocap: usize,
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
    pub fn from_xml(xml: &str) -> Result<Self> {
        keep_mujoco_messages_on_the_console();
        let model = MjModel::from_xml_string(xml).map_err(|e| anyhow!("MuJoCo rejected the scene: {e}"))?;
        let ids = Ids::find(&model)?;
        let tcp_site = model.name_to_id(MjtObjBase::mjOBJ_SITE, names::TCP_SITE).ok_or_else(|| anyhow!("scene has no site named {}", names::TCP_SITE))?;
        let tcp = model.site_pos()[tcp_site];
        let layout = Layout {
            tcp: Vector3::new(tcp[0], tcp[1], tcp[2]),
            open_width: model.jnt_range()[ids.finger_joints[0]][1],
            object_mass: model.body_mass()[ids.object_body],
            object_radius: bounding_radius(&model, ids.object_body),
        };
        Ok(Self { model: Arc::new(model), ids, layout })
    }

    pub fn new_data(&self) -> Data {
        MjData::new(Arc::clone(&self.model))
    }

    pub fn instance(&self) -> MujocoEngine {
        MujocoEngine { data: self.new_data(), ids: self.ids.clone(), layout: self.layout.clone() }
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
    fn find(model: &MjModel) -> Result<Self> {
        let id = |kind: MjtObjBase, name: &str| model.name_to_id(kind, name).ok_or_else(|| anyhow!("scene has no {kind:?} named {name}"));
        let body = |name| id(MjtObjBase::mjOBJ_BODY, name);
        let joint = |name| id(MjtObjBase::mjOBJ_JOINT, name);
        let qpos = |j: usize| model.jnt_qposadr()[j] as usize;
        let dof = |j: usize| model.jnt_dofadr()[j] as usize;
        let hand_free = joint("hand_free")?;
        let object_free = joint("object_free")?;
        let fingers = [joint(names::FINGER_LEFT)?, joint(names::FINGER_RIGHT)?];
        let target = body(names::TARGET)?;
        Ok(Self {
            hand_body: body(names::HAND)?,
            object_body: body(names::OBJECT)?,
            finger_bodies: [body(names::FINGER_LEFT)?, body(names::FINGER_RIGHT)?],
            finger_joints: fingers,
            hand_qpos: qpos(hand_free),
            object_qpos: qpos(object_free),
            finger_qpos: fingers.map(qpos),
            finger_dof: fingers.map(dof),
            actuators: [id(MjtObjBase::mjOBJ_ACTUATOR, names::FINGER_LEFT)?, id(MjtObjBase::mjOBJ_ACTUATOR, names::FINGER_RIGHT)?],
            mocap: model.body_mocapid()[target] as usize,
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
}

impl MujocoEngine {
    fn body_pose(&self, body: usize) -> Pose {
        pose_from_mj(&self.data.xpos()[body], &self.data.xquat()[body])
    }

    /// Which hand part a body is, if it is one.
    fn hand_part(&self, body: usize) -> Option<HandPart> {
        if body == self.ids.hand_body {
            return Some(HandPart::Palm);
        }
        self.ids.finger_bodies.iter().position(|&f| f == body).map(HandPart::Finger)
    }

    /// The hand part and object side of each hand–object contact, by contact index.
    fn hand_object_contacts(&self) -> impl Iterator<Item = (usize, HandPart, usize)> + '_ {
        let geom_body = self.data.model().geom_bodyid();
        self.data.contact().iter().enumerate().filter_map(move |(i, c)| {
            let bodies = [geom_body[c.geom[0] as usize] as usize, geom_body[c.geom[1] as usize] as usize];
            let object_side = bodies.iter().position(|&b| b == self.ids.object_body)?;
            let part = self.hand_part(bodies[1 - object_side])?;
            Some((i, part, object_side))
        })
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
        for &adr in &ids.finger_qpos {
            qpos[adr] = self.layout.open_width;
        }
        self.data.mocap_pos_mut()[ids.mocap] = [t.x, t.y, t.z];
        self.data.mocap_quat_mut()[ids.mocap] = q;
        self.data.forward();
    }

    fn command(&mut self, command: &Command) {
        let ids = &self.ids;
        let t = command.hand_target.translation.vector;
        self.data.mocap_pos_mut()[ids.mocap] = [t.x, t.y, t.z];
        self.data.mocap_quat_mut()[ids.mocap] = mj_quat(&command.hand_target.rotation);
        let ctrl = self.data.ctrl_mut();
        for i in 0..2 {
            ctrl[ids.actuators[i]] = command.fingers[i];
        }
        let f = command.object_force;
        self.data.xfrc_applied_mut()[ids.object_body] = [f.x, f.y, f.z, 0.0, 0.0, 0.0];
    }

    fn step(&mut self) {
        self.data.step();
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
        let (q, v) = (self.data.qpos(), self.data.qvel());
        [0, 1].map(|i| FingerState { opening: q[self.ids.finger_qpos[i]], speed: v[self.ids.finger_dof[i]] })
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
