//! MJCF scene generation: the hand (a bundled gripper of `mjcf/` or a URDF one, [`gripper`]; an
//! MJCF gripper is attached into it when the scene is compiled, `engine::mujoco::attach`), a
//! mocap target it is welded to, and the object as a free body made of its convex parts.
//!
//! World frame = the object's scaled mesh frame at the start of a trial, so grasp poses from
//! ACRONYM files are hand poses in world coordinates unchanged. The model's gravity is zero: the
//! hand and fingers are gravity-compensated anyway, and protocols that want gravity apply m·g at
//! the object's COM through `xfrc_applied`, which keeps one compiled model valid for every stage.

pub mod gripper;
pub mod names;
pub mod neutral;

use std::fmt::Write;

use crate::geometry::decomposition::Decomposition;
use crate::geometry::mass::MassProperties;
use crate::geometry::pose::{Pose, mj_quat};
use crate::protocol::Protocol;
use crate::protocol::physics::FingerDrive;
use crate::scene::gripper::Gripper;

/// The object as the simulator sees it.
pub struct ObjectModel<'a> {
    pub name: &'a str,
    pub hulls: &'a Decomposition,
    pub mass: &'a MassProperties,
    /// Mesh volume, m³ (for protocols that set the object's density).
    pub volume: f64,
    pub friction: f64,
    /// A visual mesh file to reference (exported scenes only); it never collides.
    pub visual_mesh_file: Option<&'a str>,
}

/// Writes the MJCF of one scene for `protocol` with `gripper`. `hand_pose` is where the hand (and
/// its mocap target) start.
pub fn scene_xml(object: &ObjectModel, protocol: &Protocol, gripper: &Gripper, hand_pose: &Pose) -> String {
    let mut xml = String::new();
    let p = &protocol.physics;
    let pos = hand_pose.translation.vector;
    let pos = format!("{} {} {}", pos.x, pos.y, pos.z);
    let quat = mj_quat(&hand_pose.rotation).map(|v| v.to_string()).join(" ");
    let sliding = p.sliding_friction.unwrap_or(object.friction);
    let friction = format!("{sliding} {} {}", p.torsional_friction, p.rolling_friction);
    let contact = format!(
        "solref=\"{} {}\" solimp=\"{} {} {}\" condim=\"{}\" friction=\"{friction}\"",
        p.solref[0], p.solref[1], p.solimp[0], p.solimp[1], p.solimp[2], p.condim
    );
    let _ = write!(
        xml,
        r#"<mujoco model="mjgrasp {name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{dt}" integrator="implicitfast" cone="{cone}" gravity="0 0 0" impratio="{impratio}"{iterations}{noslip}/>
  <default>
    <geom {contact}/>
    <joint solreflimit="{sr0} {sr1}" solimplimit="{si0} {si1} {si2}"/>
    <default class="hand"><geom contype="2" conaffinity="1" rgba="0.85 0.85 0.9 1"/></default>
    <default class="finger"><geom contype="2" conaffinity="1" rgba="0.25 0.25 0.3 1"/></default>
    <default class="object"><geom type="mesh" contype="1" conaffinity="2" rgba="0.8 0.5 0.2 1"/></default>
  </default>
  <asset>
"#,
        name = object.name,
        dt = p.timestep,
        cone = p.cone.mjcf(),
        impratio = p.impratio,
        iterations = p.solver_iterations.map_or(String::new(), |n| format!(r#" iterations="{n}""#)),
        noslip = p.noslip_iterations.map_or(String::new(), |n| format!(r#" noslip_iterations="{n}""#)),
        sr0 = p.solref[0],
        sr1 = p.solref[1],
        si0 = p.solimp[0],
        si1 = p.solimp[1],
        si2 = p.solimp[2],
    );
    let max_hull_vertices = p.max_hull_vertices.map_or(String::new(), |n| format!(r#" maxhullvert="{n}""#));
    for (i, hull) in object.hulls.hulls.iter().enumerate() {
        let vertices: Vec<String> = hull.iter().map(|v| format!("{} {} {}", v[0], v[1], v[2])).collect();
        let _ = writeln!(xml, r#"    <mesh name="hull{i}" inertia="shell"{max_hull_vertices} vertex="{}"/>"#, vertices.join("  "));
    }
    if let Some(file) = object.visual_mesh_file {
        let _ = writeln!(xml, r#"    <mesh name="visual" file="{file}" inertia="shell"/>"#);
    }
    xml.push_str(gripper.assets());
    let _ = writeln!(xml, "  </asset>\n  <worldbody>");
    let _ = writeln!(xml, r#"    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>"#);
    let _ = writeln!(xml, r#"    <body name="{}" mocap="true" pos="{pos}" quat="{quat}"/>"#, names::TARGET);
    let hand = gripper.body_template().replace("@HAND_POS@", &pos).replace("@HAND_QUAT@", &quat).replace("@FINGER_DAMPING@", &p.finger_damping.to_string());
    for line in hand.trim().lines() {
        let _ = writeln!(xml, "    {line}");
    }
    write_object_body(&mut xml, object, protocol.physics.object_density);
    let _ = write!(
        xml,
        r#"  </worldbody>
  <equality>
    <weld name="hand_to_target" body1="{target}" body2="hand" relpose="0 0 0 1 0 0 0" solref="{w0} {w1}"/>
  </equality>
  <actuator>
{actuators}  </actuator>
</mujoco>
"#,
        target = names::TARGET,
        w0 = p.weld_solref[0],
        w1 = p.weld_solref[1],
        actuators = finger_actuators(protocol, gripper),
    );
    xml
}

/// The slide fingers' actuators; none for an MJCF gripper, which brings its own.
fn finger_actuators(protocol: &Protocol, gripper: &Gripper) -> String {
    if gripper.attached_mjcf().is_some() {
        return String::new();
    }
    let fmax = protocol.physics.max_finger_force;
    [names::FINGER_LEFT, names::FINGER_RIGHT]
        .iter()
        .map(|finger| match protocol.physics.finger_drive {
            FingerDrive::Motor => format!("    <motor name=\"{finger}\" joint=\"{finger}\" ctrlrange=\"-{fmax} {fmax}\"/>\n"),
            FingerDrive::ForceLimitedPosition { kp, .. } => {
                format!("    <position name=\"{finger}\" joint=\"{finger}\" kp=\"{kp}\" forcerange=\"-{f} {f}\"/>\n", f = protocol.grip_force)
            }
        })
        .collect()
}

/// The object body; with `density`, mass and inertia are scaled to density × mesh volume.
fn write_object_body(xml: &mut String, object: &ObjectModel, density: Option<f64>) {
    let m = object.mass;
    let scale = density.map_or(1.0, |rho| rho * object.volume / m.mass);
    let i = &(m.inertia * scale);
    let _ = writeln!(xml, r#"    <body name="{}">"#, names::OBJECT);
    let _ = writeln!(xml, r#"      <freejoint name="object_free"/>"#);
    let _ = writeln!(
        xml,
        r#"      <inertial pos="{} {} {}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
        m.com[0],
        m.com[1],
        m.com[2],
        m.mass * scale,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)]
    );
    for k in 0..object.hulls.hulls.len() {
        let _ = writeln!(xml, r#"      <geom name="hull{k}" class="object" mesh="hull{k}"/>"#);
    }
    if object.visual_mesh_file.is_some() {
        let _ = writeln!(xml, r#"      <geom name="visual" type="mesh" mesh="visual" contype="0" conaffinity="0" group="2" rgba="0.9 0.9 0.9 0.4"/>"#);
    }
    let _ = writeln!(xml, "    </body>");
}

#[cfg(test)]
mod tests {
    use nalgebra::Matrix3;

    use mujoco_rs::prelude::MjtObjBase;

    use super::*;
    use crate::engine::mujoco::World;

    /// How many spheres `compiled_spheres` stacks into its object.
    const SPHERES: usize = 2;

    /// `SPHERES` 3 cm spheres, 5 cm apart, of 200 hull vertices each (a Fibonacci lattice),
    /// compiled as the object of `acronym` with `edit` applied to the protocol.
    fn compiled_spheres(edit: impl FnOnce(&mut Protocol)) -> World {
        let sphere: Vec<[f64; 3]> = (0..200)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / 200.0;
                let (r, phi) = ((1.0 - z * z).sqrt(), i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt()));
                [0.03 * r * phi.cos(), 0.03 * r * phi.sin(), 0.03 * z]
            })
            .collect();
        let hulls = Decomposition { hulls: (0..SPHERES).map(|k| sphere.iter().map(|p| [p[0], p[1], p[2] + 0.05 * k as f64]).collect()).collect() };
        let mass = MassProperties { mass: 0.1, com: [0.0; 3], inertia: Matrix3::identity() * 4e-5 };
        let object = ObjectModel { name: "ball", hulls: &hulls, mass: &mass, volume: 1e-4, friction: 1.0, visual_mesh_file: None };
        let mut protocol = Protocol::preset("acronym").unwrap();
        edit(&mut protocol);
        World::from_xml(&scene_xml(&object, &protocol, &Gripper::default(), &Pose::identity())).unwrap()
    }

    #[test]
    fn the_neutral_scene_holds_what_mujoco_collides_and_refuses_a_shape_it_cannot_describe() {
        let world = compiled_spheres(|_| {});
        let scene = crate::engine::mujoco::neutral::neutral_scene(&world).unwrap();
        assert_eq!(scene.object.shapes.len(), SPHERES);
        assert!((scene.object.inertial.mass - 0.1).abs() < 1e-12);
        assert_eq!(scene.fingers[0].damping, Protocol::preset("acronym").unwrap().physics.finger_damping);
        assert!(scene.fingers.iter().all(|f| f.body.shapes.iter().any(|s| s.name.starts_with("pad_"))));
        // An ellipsoid pad: MuJoCo collides it, the neutral scene (and rapier) cannot take it.
        let hulls = Decomposition { hulls: vec![vec![[0.0, 0.0, 0.0], [0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]]] };
        let mass = MassProperties { mass: 0.1, com: [0.005; 3], inertia: Matrix3::identity() * 4e-5 };
        let object = ObjectModel { name: "tet", hulls: &hulls, mass: &mass, volume: 1e-6, friction: 1.0, visual_mesh_file: None };
        let xml = scene_xml(&object, &Protocol::preset("lift").unwrap(), &Gripper::default(), &Pose::identity());
        let edited = xml.replacen("name=\"pad_left\" class=\"finger\" type=\"box\"", "name=\"pad_left\" class=\"finger\" type=\"ellipsoid\"", 1);
        assert_ne!(edited, xml, "the pad is in the scene");
        let error = crate::engine::mujoco::neutral::neutral_scene(&World::from_xml(&edited).unwrap()).unwrap_err().to_string();
        assert!(error.contains("pad_left") && error.contains("ellipsoid"), "{error}");
    }

    /// Vertices of each object hull in the compiled model's convex-hull graphs.
    fn compiled_hull_vertices(max_hull_vertices: Option<u32>) -> Vec<i32> {
        let world = compiled_spheres(|p| p.physics.max_hull_vertices = max_hull_vertices);
        let model = &world.model;
        let mesh = |k: usize| model.name_to_id(MjtObjBase::mjOBJ_MESH, &format!("hull{k}")).expect("hull mesh");
        // A hull graph starts with its vertex count.
        (0..SPHERES).map(|k| model.mesh_graph()[model.mesh_graphadr()[mesh(k)] as usize]).collect()
    }

    #[test]
    fn max_hull_vertices_caps_every_part_of_the_object() {
        let (uncapped, capped) = (compiled_hull_vertices(None), compiled_hull_vertices(Some(16)));
        assert!(uncapped.iter().all(|&n| n == 200), "{uncapped:?}");
        assert!(capped.iter().all(|&n| n <= 16), "{capped:?}");
    }

    #[test]
    fn noslip_iterations_reach_the_compiled_model_only_when_asked() {
        let noslip = |n: Option<u32>| compiled_spheres(|p| p.physics.noslip_iterations = n).model.ffi().opt.noslip_iterations;
        assert_eq!((noslip(None), noslip(Some(10))), (0, 10));
    }
}
