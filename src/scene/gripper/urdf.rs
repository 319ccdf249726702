//! A parallel-jaw gripper described by a URDF and a small spec file, read into the shape of the
//! bundled grippers — a free `hand` body whose frame is the grasp frame, two fingers on slide
//! joints whose value is each finger's opening (0 closed … stroke open), and a `tcp` site — as
//! plain data ([`UrdfHand`]) that MuJoCo's scene builds element by element
//! (`engine::mujoco::hand`).
//!
//! The spec (JSON, paths relative to it):
//! ```json
//! {"name": "my_gripper", "urdf": "gripper.urdf", "base_link": "base",
//!  "fingers": ["left_joint", "right_joint"], "open": "upper", "stroke": 0.04,
//!  "grasp_frame": {"xyz": [0, 0, 0], "rpy": [0, 0, 0]}, "tcp": [0, 0, 0.1034], "grip_force": 20}
//! ```
//! `grasp_frame` is the pose of the frame grasps are given in, in the base link; `open` says which
//! joint limit is the open one; `tcp` (in the grasp frame) is where the fingertips meet.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::geometry::pose::mj_quat;

/// A URDF gripper, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfGripper {
    pub name: String,
    pub spec: PathBuf,
    /// The URDF the spec names.
    pub urdf: PathBuf,
    pub grip_force: f64,
    /// Each finger's opening, m.
    pub stroke: f64,
    /// Where the fingertips meet, along the approach axis of the grasp frame, m.
    pub tcp_depth: f64,
    /// The hand in the grasp frame, as the scene builds it.
    pub hand: UrdfHand,
}

/// The hand's base (the grasp frame's body) and its two fingers with each open by the stroke.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfHand {
    pub base: UrdfPart,
    /// Where the fingertips meet, in the grasp frame.
    pub tcp: [f64; 3],
    pub fingers: Box<[UrdfFinger; 2]>,
}

/// A finger: its link's frame with the finger open, in the grasp frame, and the direction it
/// opens along (in that frame).
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfFinger {
    pub pos: [f64; 3],
    pub quat: [f64; 4],
    pub opening_axis: [f64; 3],
    pub link: UrdfPart,
}

/// One link's mass and collision shapes, in its body's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfPart {
    pub inertial: UrdfInertial,
    pub shapes: Vec<UrdfShape>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct UrdfInertial {
    pub pos: [f64; 3],
    pub mass: f64,
    /// Principal moments, kg·m², about axes aligned with the body's.
    pub diagonal: [f64; 3],
}

#[derive(Debug, Clone, PartialEq)]
pub struct UrdfShape {
    pub name: String,
    pub geometry: UrdfGeometry,
    pub pos: [f64; 3],
    pub quat: [f64; 4],
}

/// A collision shape as MuJoCo sizes it (half extents and half lengths).
#[derive(Debug, Clone, PartialEq)]
pub enum UrdfGeometry {
    Box { half: [f64; 3] },
    Cylinder { radius: f64, half_length: f64 },
    Capsule { radius: f64, half_length: f64 },
    Sphere { radius: f64 },
    Mesh { file: PathBuf, scale: [f64; 3] },
}

/// Masses given to a massless base link and finger link, kg.
const BASE_DEFAULT_MASS: f64 = 0.5;
const FINGER_DEFAULT_MASS: f64 = 0.02;

#[derive(Deserialize)]
struct Spec {
    name: String,
    urdf: PathBuf,
    base_link: String,
    fingers: [String; 2],
    open: OpenLimit,
    stroke: f64,
    #[serde(default)]
    grasp_frame: Frame,
    tcp: [f64; 3],
    grip_force: f64,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum OpenLimit {
    Upper,
    Lower,
}

#[derive(Deserialize, Default)]
struct Frame {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

fn isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

fn urdf_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    isometry(pose.xyz.0, pose.rpy.0)
}

/// Reads a gripper spec and its URDF.
pub fn read_urdf_gripper(spec_path: &Path) -> Result<UrdfGripper> {
    let text = std::fs::read_to_string(spec_path).with_context(|| format!("{}: cannot read gripper spec", spec_path.display()))?;
    let spec: Spec = serde_json::from_str(&text).with_context(|| format!("{}: not a gripper spec", spec_path.display()))?;
    let base = spec_path.parent().unwrap_or(Path::new("."));
    let urdf_path = base.join(&spec.urdf);
    let robot = urdf_rs::read_file(&urdf_path).map_err(|e| anyhow!("{}: not a readable URDF: {e}", urdf_path.display()))?;
    compile(&spec, &robot, urdf_path.parent().unwrap_or(Path::new("."))).with_context(|| format!("gripper {} ({})", spec.name, spec_path.display())).map(
        |hand| UrdfGripper {
            name: spec.name.clone(),
            spec: spec_path.to_path_buf(),
            urdf: urdf_path.clone(),
            grip_force: spec.grip_force,
            stroke: spec.stroke,
            tcp_depth: spec.tcp[2],
            hand,
        },
    )
}

fn compile(spec: &Spec, robot: &urdf_rs::Robot, urdf_dir: &Path) -> Result<UrdfHand> {
    let link = |name: &str| robot.links.iter().find(|l| l.name == name).ok_or_else(|| anyhow!("the URDF has no link {name}"));
    let base = link(&spec.base_link)?;
    let grasp = isometry(spec.grasp_frame.xyz, spec.grasp_frame.rpy);
    let to_grasp = grasp.inverse();
    let mut fingers = Vec::with_capacity(2);
    for joint_name in &spec.fingers {
        let joint = robot.joints.iter().find(|j| &j.name == joint_name).ok_or_else(|| anyhow!("the URDF has no joint {joint_name}"))?;
        if joint.joint_type != urdf_rs::JointType::Prismatic {
            bail!("joint {joint_name} is not prismatic");
        }
        if joint.parent.link != spec.base_link {
            bail!("joint {joint_name} hangs from {}, not from the base link {}", joint.parent.link, spec.base_link);
        }
        let (lower, upper) = (joint.limit.lower, joint.limit.upper);
        if (upper - lower).partial_cmp(&(spec.stroke - 1e-9)).is_none_or(std::cmp::Ordering::is_lt) || spec.stroke <= 0.0 {
            bail!("joint {joint_name} moves {lower}…{upper}, less than the stroke {}", spec.stroke);
        }
        let axis = Vector3::from(joint.axis.xyz.0).normalize();
        let (open_q, opening_axis) = match spec.open {
            OpenLimit::Upper => (lower + spec.stroke, axis),
            OpenLimit::Lower => (upper - spec.stroke, -axis),
        };
        // The finger link's frame with the finger open, in the grasp frame.
        let open = to_grasp * urdf_isometry(&joint.origin) * Translation3::from(axis * open_q);
        let child = link(&joint.child.link)?;
        fingers.push(UrdfFinger {
            pos: open.translation.vector.into(),
            quat: mj_quat(&open.rotation),
            // The joint axis is given in the joint frame, which the finger body keeps.
            opening_axis: opening_axis.into(),
            link: part(child, &Isometry3::identity(), "finger", urdf_dir, FINGER_DEFAULT_MASS)?,
        });
    }
    let fingers: [UrdfFinger; 2] = fingers.try_into().unwrap_or_else(|_| unreachable!("a spec names two finger joints"));
    Ok(UrdfHand { base: part(base, &to_grasp, "hand", urdf_dir, BASE_DEFAULT_MASS)?, tcp: spec.tcp, fingers: Box::new(fingers) })
}

/// A link's inertial and collision shapes in `frame`, its geoms named `{class}_{link}_{k}`.
fn part(link: &urdf_rs::Link, frame: &Isometry3<f64>, class: &str, urdf_dir: &Path, default_mass: f64) -> Result<UrdfPart> {
    if link.collision.is_empty() {
        bail!("link {} has no collision geometry", link.name);
    }
    let shapes = link.collision.iter().enumerate().map(|(k, collision)| shape(link, k, collision, frame, class, urdf_dir)).collect::<Result<_>>()?;
    Ok(UrdfPart { inertial: inertial(&link.inertial, frame, default_mass), shapes })
}

/// The link's inertial (rotated inertia axes are kept as given: the URDF's inertial rpy is
/// ignored); a massless link gets `default_mass` spread over a 2 cm sphere.
fn inertial(inertial: &urdf_rs::Inertial, frame: &Isometry3<f64>, default_mass: f64) -> UrdfInertial {
    let pos = frame * nalgebra::Point3::from(inertial.origin.xyz.0);
    let i = &inertial.inertia;
    let (mass, diagonal) = if inertial.mass.value > 0.0 {
        (inertial.mass.value, [i.ixx.max(1e-8), i.iyy.max(1e-8), i.izz.max(1e-8)])
    } else {
        (default_mass, [0.4 * default_mass * 0.01f64.powi(2); 3])
    };
    UrdfInertial { pos: pos.coords.into(), mass, diagonal }
}

fn shape(link: &urdf_rs::Link, k: usize, collision: &urdf_rs::Collision, frame: &Isometry3<f64>, class: &str, urdf_dir: &Path) -> Result<UrdfShape> {
    let pose = frame * urdf_isometry(&collision.origin);
    let geometry = match &collision.geometry {
        urdf_rs::Geometry::Box { size } => UrdfGeometry::Box { half: size.0.map(|s| s / 2.0) },
        urdf_rs::Geometry::Cylinder { radius, length } => UrdfGeometry::Cylinder { radius: *radius, half_length: length / 2.0 },
        urdf_rs::Geometry::Capsule { radius, length } => UrdfGeometry::Capsule { radius: *radius, half_length: length / 2.0 },
        urdf_rs::Geometry::Sphere { radius } => UrdfGeometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            if filename.contains("://") {
                bail!("link {}: mesh {filename}: only paths relative to the URDF are supported", link.name);
            }
            let file = urdf_dir.join(filename);
            if !file.is_file() {
                bail!("link {}: mesh {} not found", link.name, file.display());
            }
            UrdfGeometry::Mesh { file, scale: scale.map_or([1.0; 3], |v| v.0) }
        }
    };
    Ok(UrdfShape { name: format!("{}_{}_{k}", class, link.name), geometry, pos: pose.translation.vector.into(), quat: mj_quat(&pose.rotation) })
}
