//! A compiled scene and the indices the protocol stages read and drive.

use std::sync::Arc;

use anyhow::{Result, anyhow};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_logging::{log_config, set_log_config};
use nalgebra::Vector3;

use crate::scene::names;

/// Where things live in the compiled model.
#[derive(Debug, Clone)]
pub struct Ids {
    pub hand_body: usize,
    pub object_body: usize,
    pub finger_bodies: [usize; 2],
    pub hand_qpos: usize,
    pub object_qpos: usize,
    pub finger_qpos: [usize; 2],
    pub finger_dof: [usize; 2],
    pub actuators: [usize; 2],
    pub mocap: usize,
    /// TCP position in the hand frame.
    pub tcp: Vector3<f64>,
}

/// A worker's simulation state over a shared model.
pub type Data = MjData<Arc<MjModel>>;

/// One compiled model, shared read-only by every worker (`MjModel` is `Sync`).
pub struct World {
    pub model: Arc<MjModel>,
    pub ids: Ids,
    pub object_mass: f64,
    /// Radius of the sphere about the object's COM that holds all its collision geoms, m.
    pub object_radius: f64,
    /// Each finger's opening when open (the upper end of its joint range), m.
    pub open_width: f64,
}

impl World {
    pub fn from_xml(xml: &str) -> Result<Self> {
        keep_mujoco_messages_on_the_console();
        let model = MjModel::from_xml_string(xml).map_err(|e| anyhow!("MuJoCo rejected the scene: {e}"))?;
        let ids = Ids::find(&model)?;
        let object_mass = model.body_mass()[ids.object_body];
        let object_radius = bounding_radius(&model, ids.object_body);
        let finger_joint = model.name_to_id(MjtObjBase::mjOBJ_JOINT, names::FINGER_LEFT).ok_or_else(|| anyhow!("scene has no finger joint"))?;
        let open_width = model.jnt_range()[finger_joint][1];
        Ok(Self { model: Arc::new(model), ids, object_mass, object_radius, open_width })
    }

    pub fn new_data(&self) -> Data {
        MjData::new(Arc::clone(&self.model))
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
        let tcp_site = id(MjtObjBase::mjOBJ_SITE, names::TCP_SITE)?;
        let tcp = model.site_pos()[tcp_site];
        Ok(Self {
            hand_body: body(names::HAND)?,
            object_body: body(names::OBJECT)?,
            finger_bodies: [body(names::FINGER_LEFT)?, body(names::FINGER_RIGHT)?],
            hand_qpos: qpos(hand_free),
            object_qpos: qpos(object_free),
            finger_qpos: fingers.map(qpos),
            finger_dof: fingers.map(dof),
            actuators: [id(MjtObjBase::mjOBJ_ACTUATOR, names::FINGER_LEFT)?, id(MjtObjBase::mjOBJ_ACTUATOR, names::FINGER_RIGHT)?],
            mocap: model.body_mocapid()[target] as usize,
            tcp: Vector3::new(tcp[0], tcp[1], tcp[2]),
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
