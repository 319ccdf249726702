//! The hand a scene starts from, as a spec whose world holds one free `hand` body in the grasp
//! frame with a `tcp` site: a bundled model's MJCF document (`mjcf/`) as MuJoCo parses it, a URDF
//! gripper built from its parts, or the mount an MJCF gripper is attached to ([`super::attach`]).

use anyhow::{Result, anyhow};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_editing::MjsBody;

use crate::scene::gripper::urdf::{UrdfGeometry, UrdfHand, UrdfPart};
use crate::scene::gripper::{Gripper, MjcfGripper};
use crate::scene::names;

/// The collision classes of the bundled hands (`mjcf/*.xml`), which a URDF gripper's geoms take:
/// the hand collides with the object only (contype 2, conaffinity 1; the object the reverse).
const HAND_CONTYPE: i32 = 2;
const HAND_CONAFFINITY: i32 = 1;
const PALM_RGBA: [f32; 4] = [0.85, 0.85, 0.9, 1.0];
const FINGER_RGBA: [f32; 4] = [0.25, 0.25, 0.3, 1.0];
/// The size the `tcp` site is drawn with, m.
const TCP_SITE_SIZE: f64 = 0.003;
/// An MJCF gripper's mount body's own mass and inertia, kg and kg·m² (small: the gripper's
/// bodies carry its mass).
const MOUNT_MASS: f64 = 0.05;
const MOUNT_INERTIA: f64 = 1e-5;

/// The hand of `gripper`'s scene.
pub(super) fn hand_spec(gripper: &Gripper) -> Result<MjSpec> {
    match gripper {
        Gripper::Named(named) => {
            MjSpec::from_xml_string(named.model().document).map_err(|e| anyhow!("gripper {}: MuJoCo rejected its MJCF: {e}", gripper.name()))
        }
        Gripper::Urdf(urdf) => urdf_hand(&urdf.hand, urdf.stroke).map_err(|e| anyhow!("gripper {}: {e}", gripper.name())),
        Gripper::Mjcf(mjcf) => Ok(mount_hand(mjcf)),
    }
}

/// A URDF gripper's hand: the base with its shapes and the `tcp` site, and each finger a body on
/// a slide joint whose value is its opening (`ref` at `stroke`: the parts are given open).
fn urdf_hand(hand: &UrdfHand, stroke: f64) -> Result<MjSpec> {
    let mut spec = MjSpec::new();
    add_meshes(&mut spec, &hand.base)?;
    for finger in hand.fingers.iter() {
        add_meshes(&mut spec, &finger.link)?;
    }
    let base = spec.world_body_mut().add_body();
    base.set_name(names::HAND)?;
    base.set_gravcomp(1.0);
    base.add_free_joint().set_name("hand_free")?;
    add_part(base, &hand.base, PALM_RGBA)?;
    let tcp = base.add_site();
    tcp.set_name(names::TCP_SITE)?;
    *tcp.pos_mut() = hand.tcp;
    tcp.size_mut()[0] = TCP_SITE_SIZE;
    for (finger, name) in hand.fingers.iter().zip([names::FINGER_LEFT, names::FINGER_RIGHT]) {
        let body = base.add_body();
        body.set_name(name)?;
        *body.pos_mut() = finger.pos;
        *body.quat_mut() = finger.quat;
        body.set_gravcomp(1.0);
        let joint = body.add_joint();
        joint.set_name(name)?;
        joint.set_type(MjtJoint::mjJNT_SLIDE);
        *joint.axis_mut() = finger.opening_axis;
        *joint.ref_mut() = stroke;
        *joint.range_mut() = [0.0, stroke];
        add_part(body, &finger.link, FINGER_RGBA)?;
    }
    Ok(spec)
}

/// The mesh assets of a part's mesh shapes, named as their geoms.
fn add_meshes(spec: &mut MjSpec, part: &UrdfPart) -> Result<()> {
    for shape in &part.shapes {
        if let UrdfGeometry::Mesh { file, scale } = &shape.geometry {
            let mesh = spec.add_mesh();
            mesh.set_name(&shape.name)?;
            mesh.set_file(&file.display().to_string());
            *mesh.scale_mut() = *scale;
        }
    }
    Ok(())
}

/// A part's inertial and collision shapes on `body`.
fn add_part(body: &mut MjsBody, part: &UrdfPart, rgba: [f32; 4]) -> Result<()> {
    *body.ipos_mut() = part.inertial.pos;
    body.set_mass(part.inertial.mass);
    *body.inertia_mut() = part.inertial.diagonal;
    body.set_explicitinertial(true);
    for shape in &part.shapes {
        let geom = body.add_geom();
        geom.set_name(&shape.name)?;
        geom.set_contype(HAND_CONTYPE);
        geom.set_conaffinity(HAND_CONAFFINITY);
        *geom.rgba_mut() = rgba;
        *geom.pos_mut() = shape.pos;
        *geom.quat_mut() = shape.quat;
        let (kind, size) = match &shape.geometry {
            UrdfGeometry::Box { half } => (MjtGeomBase::mjGEOM_BOX, *half),
            UrdfGeometry::Cylinder { radius, half_length } => (MjtGeomBase::mjGEOM_CYLINDER, [*radius, *half_length, 0.0]),
            UrdfGeometry::Capsule { radius, half_length } => (MjtGeomBase::mjGEOM_CAPSULE, [*radius, *half_length, 0.0]),
            UrdfGeometry::Sphere { radius } => (MjtGeomBase::mjGEOM_SPHERE, [*radius, 0.0, 0.0]),
            UrdfGeometry::Mesh { .. } => {
                geom.set_meshname(&shape.name);
                (MjtGeomBase::mjGEOM_MESH, [0.0; 3])
            }
        };
        geom.set_type(kind);
        *geom.size_mut() = size;
    }
    Ok(())
}

/// The hand of an MJCF gripper's scene: a free body in the grasp frame with the `tcp` site and
/// the frame the gripper's MJCF is attached to (its own bodies carry the mass).
fn mount_hand(gripper: &MjcfGripper) -> MjSpec {
    let mut spec = MjSpec::new();
    let hand = spec.world_body_mut().add_body();
    hand.with_name(names::HAND);
    hand.set_gravcomp(1.0);
    hand.add_free_joint().with_name("hand_free");
    hand.set_mass(MOUNT_MASS);
    *hand.inertia_mut() = [MOUNT_INERTIA; 3];
    hand.set_explicitinertial(true);
    let tcp = hand.add_site();
    tcp.with_name(names::TCP_SITE);
    *tcp.pos_mut() = gripper.tcp;
    tcp.size_mut()[0] = TCP_SITE_SIZE;
    let mount = hand.add_frame();
    mount.with_name(names::GRIPPER_MOUNT);
    *mount.pos_mut() = gripper.mount.pos;
    *mount.quat_mut() = gripper.mount.quat;
    spec
}
