//! An MJCF gripper attached into the scene with MuJoCo's model editing: the scene's hand is a
//! free body with a mount frame (`hand::mount_hand`), the gripper's MJCF is parsed into a spec whose
//! whole content (bodies, joints, tendons, equality constraints, actuators, contact exclusions,
//! defaults) is attached to that frame under the prefix `gripper/`, and then only the interface's
//! choices are applied: the closing actuator driven as the protocol drives fingers, and (with
//! `contact: protocol`) the gripper colliding under the protocol's contact. The MJCF's simulation
//! options (`<option>`) give way to the protocol's.

use anyhow::{Result, anyhow, bail};
use mujoco_rs::mujoco_c::{mjtBias, mjtGain, mjtLimited};
use mujoco_rs::prelude::*;

use super::contact::Contact;
use super::{MechanismIds, World};
use crate::engine::Engine;
use crate::geometry::pose::Pose;
use crate::protocol::Protocol;
use crate::protocol::physics::FingerDrive;
use crate::scene::gripper::mjcf::{GripperContact, MjcfGripper, PREFIX};
use crate::scene::names;

/// How far the pads may open from the interface's `stroke` in the MJCF's reference pose, m.
const STROKE_TOLERANCE: f64 = 0.002;

/// Attaches `gripper`'s MJCF whole into the mount frame of `spec`'s hand, with the interface's
/// choices applied: the protocol's `contact` on its colliding geoms (with `contact: protocol`),
/// and its closing actuator driven as the protocol drives fingers.
pub(super) fn attach(spec: &mut MjSpec, gripper: &MjcfGripper, protocol: &Protocol, contact: &Contact) -> Result<()> {
    let mut hand = MjSpec::from_xml(&gripper.mjcf).map_err(|e| anyhow!("{}: MuJoCo cannot read this MJCF: {e}", gripper.mjcf.display()))?;
    check_names(&hand, gripper)?;
    // The protocol's physics is the scene's: the MJCF's <option> (the Menagerie 2F-85 asks for
    // elliptic cones and impratio 10) gives way to it, as MuJoCo's attach would keep it anyway.
    *hand.option_mut() = spec.option().clone();
    if gripper.contact == GripperContact::Protocol {
        hand.geom_iter_mut().filter(|g| g.contype() != 0 || g.conaffinity() != 0).for_each(|geom| contact.give(geom));
    }
    let mount = spec.frame_mut(names::GRIPPER_MOUNT).ok_or_else(|| anyhow!("scene has no frame named {}", names::GRIPPER_MOUNT))?;
    mount.attach_by_deep_copy(&mut hand, PREFIX, "").map_err(|e| anyhow!("{}: MuJoCo cannot attach this gripper: {e}", gripper.mjcf.display()))?;
    drive(spec, gripper, protocol)
}

/// Where the attached gripper's pads, actuator and bodies are in the compiled `model`.
pub(super) fn mechanism(model: &MjModel, gripper: &MjcfGripper, protocol: &Protocol) -> Result<MechanismIds> {
    let geom = |name: &String| model.name_to_id(MjtObjBase::mjOBJ_GEOM, &MjcfGripper::scene_name(name)).ok_or_else(|| gripper.missing("pad geom", name));
    let pads = [gripper.pads[0].iter().map(geom).collect::<Result<Vec<_>>>()?, gripper.pads[1].iter().map(geom).collect::<Result<Vec<_>>>()?];
    let actuator = model
        .name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &MjcfGripper::scene_name(&gripper.actuator.name))
        .ok_or_else(|| gripper.missing("actuator", &gripper.actuator.name))?;
    let hand_body = model.name_to_id(MjtObjBase::mjOBJ_BODY, names::HAND).ok_or_else(|| anyhow!("scene has no body named {}", names::HAND))?;
    let roots = model.body_rootid();
    let bodies = (0..roots.len()).filter(|&b| b != hand_body && roots[b] as usize == hand_body).collect();
    Ok(MechanismIds {
        pads,
        actuator,
        open_ctrl: gripper.actuator.open,
        closed_ctrl: gripper.actuator.closed,
        pad_force_per_unit: gripper.actuator.pad_force_per_unit,
        motor: matches!(protocol.physics.finger_drive, FingerDrive::Motor),
        stroke: gripper.stroke,
        bodies,
    })
}

/// Refuses an interface that names an actuator or a pad the MJCF does not have.
fn check_names(hand: &MjSpec, gripper: &MjcfGripper) -> Result<()> {
    if hand.actuator(&gripper.actuator.name).is_none() {
        return Err(gripper.missing("actuator", &gripper.actuator.name));
    }
    if let Some(pad) = gripper.pads.iter().flatten().find(|pad| hand.geom(pad).is_none()) {
        return Err(gripper.missing("pad geom", pad));
    }
    Ok(())
}

/// Sets the closing actuator up for the protocol's finger drive.
/// A `motor` drive commands a force each step, so the actuator becomes a force motor (gain 1,
/// no bias) whose limit is the protocol's finger-force cap; a `force_limited_position` drive keeps
/// the gripper's own servo, its force capped where the pads press with the grip force.
fn drive(spec: &mut MjSpec, gripper: &MjcfGripper, protocol: &Protocol) -> Result<()> {
    let name = MjcfGripper::scene_name(&gripper.actuator.name);
    let actuator = spec.actuator_mut(&name).ok_or_else(|| gripper.missing("actuator", &gripper.actuator.name))?;
    let per_unit = gripper.actuator.pad_force_per_unit;
    match protocol.physics.finger_drive {
        FingerDrive::Motor => {
            let limit = protocol.physics.max_finger_force / per_unit;
            let mut gain = [0.0; 10];
            gain[0] = 1.0;
            *actuator.gainprm_mut() = gain;
            *actuator.biasprm_mut() = [0.0; 10];
            actuator.set_gaintype(mjtGain::mjGAIN_FIXED);
            actuator.set_biastype(mjtBias::mjBIAS_NONE);
            *actuator.ctrlrange_mut() = [-limit, limit];
            actuator.set_ctrllimited(mjtLimited::mjLIMITED_TRUE);
            actuator.set_forcelimited(mjtLimited::mjLIMITED_FALSE);
        }
        FingerDrive::ForceLimitedPosition { .. } => {
            let cap = protocol.grip_force / per_unit;
            *actuator.forcerange_mut() = [-cap, cap];
            actuator.set_forcelimited(mjtLimited::mjLIMITED_TRUE);
        }
    }
    Ok(())
}

/// Refuses an interface whose `stroke` is not what its pads open to in the MJCF's reference pose,
/// or whose finger 0 is not on the grasp frame's +x side.
pub fn check_stroke(world: &World, gripper: &MjcfGripper) -> Result<()> {
    let mut engine = world.instance();
    engine.reset(&Pose::identity());
    let openings = engine.fingers().map(|f| f.opening);
    if openings.iter().any(|o| (o - gripper.stroke).abs() > STROKE_TOLERANCE) {
        bail!(
            "{}: the stroke is {:.1} mm per finger, but in the MJCF's reference pose the pads of finger 0 (+x) and finger 1 (−x) \
             are {:.1} and {:.1} mm from the grasp frame's centre plane (check `stroke`, `mount` and the order of `pads`)",
            gripper.interface.display(),
            gripper.stroke * 1e3,
            openings[0] * 1e3,
            openings[1] * 1e3
        );
    }
    Ok(())
}
