//! A parallel-jaw gripper described by a URDF and a small spec file, turned into the MJCF shape
//! of the bundled grippers — a free `hand` body whose frame is the grasp frame, two fingers on
//! slide joints whose value is each finger's opening (0 closed … stroke open), and a `tcp` site.
//!
//! The spec (JSON, paths relative to it):
//! ```json
//! {"name": "my_gripper", "urdf": "gripper.urdf", "base_link": "base",
//!  "fingers": ["left_joint", "right_joint"], "open": "upper", "stroke": 0.04,
//!  "grasp_frame": {"xyz": [0, 0, 0], "rpy": [0, 0, 0]}, "tcp": [0, 0, 0.1034], "grip_force": 20}
//! ```
//! `grasp_frame` is the pose of the frame grasps are given in, in the base link; `open` says which
//! joint limit is the open one; `tcp` (in the grasp frame) is where the fingertips meet.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::geometry::pose::mj_quat;
use crate::scene::names;

/// A URDF gripper compiled to an MJCF body template.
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
    /// The hand body with `@HAND_POS@`, `@HAND_QUAT@` and `@FINGER_DAMPING@` tokens.
    pub(super) body: String,
    /// `<mesh>` assets the body uses.
    pub(super) assets: String,
}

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
        |(body, assets)| UrdfGripper {
            name: spec.name.clone(),
            spec: spec_path.to_path_buf(),
            urdf: urdf_path.clone(),
            grip_force: spec.grip_force,
            stroke: spec.stroke,
            tcp_depth: spec.tcp[2],
            body,
            assets,
        },
    )
}

fn compile(spec: &Spec, robot: &urdf_rs::Robot, urdf_dir: &Path) -> Result<(String, String)> {
    let link = |name: &str| robot.links.iter().find(|l| l.name == name).ok_or_else(|| anyhow!("the URDF has no link {name}"));
    let base = link(&spec.base_link)?;
    let grasp = isometry(spec.grasp_frame.xyz, spec.grasp_frame.rpy);
    let to_grasp = grasp.inverse();
    let mut assets = String::new();
    let mut body = String::new();
    let _ = writeln!(body, r#"<body name="{}" pos="@HAND_POS@" quat="@HAND_QUAT@" gravcomp="1">"#, names::HAND);
    let _ = writeln!(body, r#"  <freejoint name="hand_free"/>"#);
    write_inertial(&mut body, &base.inertial, &to_grasp, "  ", 0.5);
    write_geoms(&mut body, &mut assets, base, &to_grasp, "hand", urdf_dir, "  ")?;
    let _ = writeln!(body, r#"  <site name="{}" pos="{} {} {}" size="0.003"/>"#, names::TCP_SITE, spec.tcp[0], spec.tcp[1], spec.tcp[2]);
    for (joint_name, finger) in spec.fingers.iter().zip([names::FINGER_LEFT, names::FINGER_RIGHT]) {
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
        let t = open.translation.vector;
        let q = mj_quat(&open.rotation).map(|v| v.to_string()).join(" ");
        // The joint axis is given in the joint frame, which the finger body keeps.
        let a = opening_axis;
        let _ = writeln!(body, r#"  <body name="{finger}" pos="{} {} {}" quat="{q}" gravcomp="1">"#, t.x, t.y, t.z);
        let _ = writeln!(
            body,
            r#"    <joint name="{finger}" type="slide" axis="{} {} {}" ref="{s}" range="0 {s}" damping="@FINGER_DAMPING@"/>"#,
            a.x,
            a.y,
            a.z,
            s = spec.stroke
        );
        let child = link(&joint.child.link)?;
        write_inertial(&mut body, &child.inertial, &Isometry3::identity(), "    ", 0.02);
        write_geoms(&mut body, &mut assets, child, &Isometry3::identity(), "finger", urdf_dir, "    ")?;
        let _ = writeln!(body, "  </body>");
    }
    let _ = writeln!(body, "</body>");
    Ok((body, assets))
}

/// The link's inertial (rotated inertia axes are kept as given: the URDF's inertial rpy is
/// ignored); a massless link gets `default_mass` spread over a 2 cm sphere.
fn write_inertial(body: &mut String, inertial: &urdf_rs::Inertial, frame: &Isometry3<f64>, indent: &str, default_mass: f64) {
    let pos = frame * nalgebra::Point3::from(inertial.origin.xyz.0);
    let i = &inertial.inertia;
    let (mass, diag) = if inertial.mass.value > 0.0 {
        (inertial.mass.value, [i.ixx.max(1e-8), i.iyy.max(1e-8), i.izz.max(1e-8)])
    } else {
        (default_mass, [0.4 * default_mass * 0.01f64.powi(2); 3])
    };
    let _ = writeln!(body, r#"{indent}<inertial pos="{} {} {}" mass="{mass}" diaginertia="{} {} {}"/>"#, pos.x, pos.y, pos.z, diag[0], diag[1], diag[2]);
}

fn write_geoms(body: &mut String, assets: &mut String, link: &urdf_rs::Link, frame: &Isometry3<f64>, class: &str, urdf_dir: &Path, indent: &str) -> Result<()> {
    if link.collision.is_empty() {
        bail!("link {} has no collision geometry", link.name);
    }
    for (k, collision) in link.collision.iter().enumerate() {
        let pose = frame * urdf_isometry(&collision.origin);
        let t = pose.translation.vector;
        let placement = format!(r#"pos="{} {} {}" quat="{}""#, t.x, t.y, t.z, mj_quat(&pose.rotation).map(|v| v.to_string()).join(" "));
        let shape = match &collision.geometry {
            urdf_rs::Geometry::Box { size } => format!(r#"type="box" size="{} {} {}""#, size.0[0] / 2.0, size.0[1] / 2.0, size.0[2] / 2.0),
            urdf_rs::Geometry::Cylinder { radius, length } => format!(r#"type="cylinder" size="{radius} {}""#, length / 2.0),
            urdf_rs::Geometry::Capsule { radius, length } => format!(r#"type="capsule" size="{radius} {}""#, length / 2.0),
            urdf_rs::Geometry::Sphere { radius } => format!(r#"type="sphere" size="{radius}""#),
            urdf_rs::Geometry::Mesh { filename, scale } => {
                if filename.contains("://") {
                    bail!("link {}: mesh {filename}: only paths relative to the URDF are supported", link.name);
                }
                let file = urdf_dir.join(filename);
                if !file.is_file() {
                    bail!("link {}: mesh {} not found", link.name, file.display());
                }
                let s = scale.map_or([1.0; 3], |v| v.0);
                let mesh = format!("{}_{}_{k}", class, link.name);
                let _ = writeln!(assets, r#"    <mesh name="{mesh}" file="{}" scale="{} {} {}"/>"#, file.display(), s[0], s[1], s[2]);
                format!(r#"type="mesh" mesh="{mesh}""#)
            }
        };
        let _ = writeln!(body, r#"{indent}<geom name="{}_{}_{k}" class="{class}" {shape} {placement}/>"#, class, link.name);
    }
    Ok(())
}
