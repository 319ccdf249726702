//! The scene of one object, built with MuJoCo's model editing (`MjSpec`). It starts from the
//! hand ([`super::hand`]: a bundled model's MJCF as MuJoCo parses it, a URDF gripper built from its
//! parts, or the mount an MJCF gripper is attached to, [`super::attach`]); everything else is added
//! element by element: the protocol's options, its contact on every hand and object geom, the
//! mocap target the hand is welded to, the object as a free body made of its convex parts, and the
//! fingers' actuators. So no geometry passes through MJCF text that mjgrasp writes, and
//! `mjgrasp scene` saves what MuJoCo holds.
//!
//! World frame = the object's scaled mesh frame at the start of a trial, so grasp poses from
//! ACRONYM files are hand poses in world coordinates unchanged. The model's gravity is zero: the
//! hand and fingers are gravity-compensated anyway, and protocols that want gravity apply m·g at
//! the object's COM through `xfrc_applied`, which keeps one compiled model valid for every stage.

use anyhow::{Result, anyhow};
use mujoco_rs::mujoco_c::{mjNEQDATA, mjtCone, mjtIntegrator};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_editing::{MjsBody, MjtMeshInertia, PositionConfig};

use super::contact::Contact;
use crate::geometry::pose::{Pose, mj_quat};
use crate::protocol::Protocol;
use crate::protocol::physics::{Cone, FingerDrive, Physics};
use crate::scene::ObjectModel;
use crate::scene::gripper::Gripper;
use crate::scene::names;

/// The object's colour, and the visual mesh's (an exported scene's, which never collides).
const OBJECT_RGBA: [f32; 4] = [0.8, 0.5, 0.2, 1.0];
const VISUAL_RGBA: [f32; 4] = [0.9, 0.9, 0.9, 0.4];
/// The hand collides with the object only: contype 2 / conaffinity 1 on the hand (its MJCF's),
/// the reverse on the object.
const OBJECT_CONTYPE: i32 = 1;
const OBJECT_CONAFFINITY: i32 = 2;

/// The spec of one scene for `protocol` with `gripper`; `hand_pose` is where the hand (and its
/// mocap target) start.
pub fn scene_spec(object: &ObjectModel, protocol: &Protocol, gripper: &Gripper, hand_pose: &Pose) -> Result<MjSpec> {
    let p = &protocol.physics;
    let mut spec = super::hand::hand_spec(gripper)?;
    spec.set_modelname(&format!("mjgrasp {}", object.name));
    set_options(&mut spec, p);
    let contact = Contact::of(p, object.friction);
    spec.geom_iter_mut().for_each(|geom| contact.give(geom));
    spec.joint_iter_mut().filter(|joint| joint.type_() != MjtJoint::mjJNT_FREE).for_each(|joint| contact.limit(joint));
    place_hand(&mut spec, hand_pose, p.finger_damping)?;
    add_object_meshes(&mut spec, object, p.max_hull_vertices);
    let world = spec.world_body_mut();
    add_overhead_light(world);
    add_target(world, hand_pose)?;
    add_object_body(world, object, p.object_density, &contact)?;
    weld_hand_to_target(&mut spec, p.weld_solref)?;
    match gripper.attached_mjcf() {
        Some(mjcf) => super::attach::attach(&mut spec, mjcf, protocol, &contact)?,
        None => add_finger_actuators(&mut spec, protocol)?,
    }
    Ok(spec)
}

/// The protocol's simulation options; angles in radians and limits inferred from ranges, as the
/// bundled hands are written.
fn set_options(spec: &mut MjSpec, p: &Physics) {
    let compiler = spec.compiler_mut();
    compiler.set_degree(false);
    compiler.set_autolimits(true);
    let option = spec.option_mut();
    option.timestep = p.timestep;
    option.integrator = mjtIntegrator::mjINT_IMPLICITFAST as i32;
    option.cone = match p.cone {
        Cone::Pyramidal => mjtCone::mjCONE_PYRAMIDAL,
        Cone::Elliptic => mjtCone::mjCONE_ELLIPTIC,
    } as i32;
    option.gravity = [0.0; 3];
    option.impratio = p.impratio;
    if let Some(n) = p.solver_iterations {
        option.iterations = n as i32;
    }
    if let Some(n) = p.noslip_iterations {
        option.noslip_iterations = n as i32;
    }
}

/// Puts the hand's free body at `pose` and damps the slide fingers (an MJCF gripper's joints keep
/// their own damping).
fn place_hand(spec: &mut MjSpec, pose: &Pose, finger_damping: f64) -> Result<()> {
    let hand = spec.world_body_mut().child_mut(names::HAND).ok_or_else(|| anyhow!("the gripper's MJCF has no body named {}", names::HAND))?;
    *hand.pos_mut() = pose.translation.vector.into();
    *hand.quat_mut() = mj_quat(&pose.rotation);
    for finger in [names::FINGER_LEFT, names::FINGER_RIGHT] {
        if let Some(joint) = spec.joint_mut(finger) {
            joint.damping_mut()[0] = finger_damping;
        }
    }
    Ok(())
}

/// A light from above, for MuJoCo's viewer.
fn add_overhead_light(world: &mut MjsBody) {
    let light = world.add_light();
    *light.pos_mut() = [0.0, 0.0, 1.5];
    *light.dir_mut() = [0.0, 0.0, -1.0];
    light.set_type(MjtLightType::mjLIGHT_DIRECTIONAL);
}

/// The mocap body the hand is welded to, at `pose`.
fn add_target(world: &mut MjsBody, pose: &Pose) -> Result<()> {
    let target = world.add_body();
    target.set_name(names::TARGET)?;
    target.set_mocap(true);
    *target.pos_mut() = pose.translation.vector.into();
    *target.quat_mut() = mj_quat(&pose.rotation);
    Ok(())
}

/// One mesh per convex part (MuJoCo takes each part's hull), and the visual mesh of an exported
/// scene.
fn add_object_meshes(spec: &mut MjSpec, object: &ObjectModel, max_hull_vertices: Option<u32>) {
    for (k, hull) in object.hulls.hulls.iter().enumerate() {
        let mesh = spec.add_mesh();
        mesh.with_name(&hull_name(k));
        mesh.set_inertia(MjtMeshInertia::mjMESH_INERTIA_SHELL);
        if let Some(n) = max_hull_vertices {
            mesh.set_maxhullvert(n as i32);
        }
        let vertices: Vec<f32> = hull.iter().flatten().map(|&v| v as f32).collect();
        mesh.set_uservert(&vertices);
    }
    if let Some(file) = object.visual_mesh_file {
        let mesh = spec.add_mesh();
        mesh.with_name("visual");
        mesh.set_file(file);
        mesh.set_inertia(MjtMeshInertia::mjMESH_INERTIA_SHELL);
    }
}

fn hull_name(k: usize) -> String {
    format!("hull{k}")
}

/// The object: a free body with the mesh's mass properties (with `density`, scaled to density ×
/// mesh volume) and a geom per convex part.
fn add_object_body(world: &mut MjsBody, object: &ObjectModel, density: Option<f64>, contact: &Contact) -> Result<()> {
    let m = object.mass;
    let scale = density.map_or(1.0, |rho| rho * object.volume / m.mass);
    let i = &(m.inertia * scale);
    let body = world.add_body();
    body.set_name(names::OBJECT)?;
    body.add_free_joint().set_name("object_free")?;
    *body.ipos_mut() = m.com;
    body.set_mass(m.mass * scale);
    *body.fullinertia_mut() = [i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]];
    body.set_explicitinertial(true);
    for k in 0..object.hulls.hulls.len() {
        let geom = body.add_geom();
        geom.set_name(&hull_name(k))?;
        geom.set_type(MjtGeomBase::mjGEOM_MESH);
        geom.set_meshname(&hull_name(k));
        geom.set_contype(OBJECT_CONTYPE);
        geom.set_conaffinity(OBJECT_CONAFFINITY);
        *geom.rgba_mut() = OBJECT_RGBA;
        contact.give(geom);
    }
    if object.visual_mesh_file.is_some() {
        let geom = body.add_geom();
        geom.set_name("visual")?;
        geom.set_type(MjtGeomBase::mjGEOM_MESH);
        geom.set_meshname("visual");
        geom.set_contype(0);
        geom.set_conaffinity(0);
        geom.set_group(2);
        *geom.rgba_mut() = VISUAL_RGBA;
    }
    Ok(())
}

/// The soft weld that carries the hand with its mocap target, at no offset.
fn weld_hand_to_target(spec: &mut MjSpec, solref: [f64; 2]) -> Result<()> {
    let weld = spec.add_equality();
    weld.set_name("hand_to_target")?;
    weld.set_type(MjtEq::mjEQ_WELD);
    weld.set_objtype(MjtObjBase::mjOBJ_BODY);
    weld.set_name1(names::TARGET);
    weld.set_name2(names::HAND);
    // Anchor 0, relative pose identity (position 3..6, quaternion 6..10), torque scale 1.
    let mut data = [0.0; mjNEQDATA as usize];
    data[6] = 1.0;
    data[10] = 1.0;
    *weld.data_mut() = data;
    *weld.solref_mut() = solref;
    Ok(())
}

/// The slide fingers' actuators, as the protocol drives them: a force motor each (`motor`), or a
/// position servo capped at the grip force (`force_limited_position`).
fn add_finger_actuators(spec: &mut MjSpec, protocol: &Protocol) -> Result<()> {
    for finger in [names::FINGER_LEFT, names::FINGER_RIGHT] {
        let actuator = spec.add_actuator();
        actuator.set_name(finger)?;
        actuator.set_trntype(MjtTrn::mjTRN_JOINT);
        actuator.set_target(finger);
        match protocol.physics.finger_drive {
            FingerDrive::Motor => {
                actuator.set_to_motor();
                let limit = protocol.physics.max_finger_force;
                *actuator.ctrlrange_mut() = [-limit, limit];
            }
            FingerDrive::ForceLimitedPosition { kp, .. } => {
                actuator.set_to_position(PositionConfig { kp, ..Default::default() })?;
                *actuator.forcerange_mut() = [-protocol.grip_force, protocol.grip_force];
            }
        }
    }
    Ok(())
}

/// Significant digits MuJoCo writes numbers with when it saves: enough that every double (and
/// float) reads back as itself, so the saved scene runs as the one mjgrasp ran (MuJoCo's own
/// default is 6).
const SAVED_DIGITS: std::ffi::c_int = 17;

unsafe extern "C" {
    /// MuJoCo 3.17's setting of the digits `mj_saveXML` writes (`xml_util.cc`; not in mujoco-rs's
    /// bindings). mujoco-rs pins MuJoCo to 3.17.0, whose library exports it.
    fn _mjPRIVATE__set_xml_precision(precision: std::ffi::c_int);
}

/// The scene as one MJCF file that MuJoCo's viewer opens (what `mjgrasp scene` writes); files it
/// names are relative to `folder`.
pub fn saved_xml(spec: &mut MjSpec, folder: &std::path::Path) -> Result<String> {
    spec.set_modelfiledir(&format!("{}/", folder.display()));
    spec.compile().map_err(|e| anyhow!("MuJoCo cannot compile the scene: {e}"))?;
    // SAFETY: a plain setter of one integer that only mj_saveXML reads; a scene is saved by one
    // thread, with no simulation running.
    unsafe { _mjPRIVATE__set_xml_precision(SAVED_DIGITS) };
    spec.save_xml_string(1 << 26).map_err(|e| anyhow!("MuJoCo cannot write the scene: {e}"))
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Translation3, UnitQuaternion};

    use super::*;
    use crate::engine::mujoco::{FingerIds, World};
    use crate::geometry::decomposition::Decomposition;
    use crate::geometry::mass::MassProperties;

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
        let gripper = Gripper::default();
        World::compile(scene_spec(&object, &protocol, &gripper, &Pose::identity()).unwrap(), &gripper, &protocol).unwrap()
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
        let (protocol, gripper) = (Protocol::preset("lift").unwrap(), Gripper::default());
        let mut spec = scene_spec(&object, &protocol, &gripper, &Pose::identity()).unwrap();
        spec.geom_mut("pad_left").expect("the pad is in the scene").set_type(MjtGeomBase::mjGEOM_ELLIPSOID);
        let error = crate::engine::mujoco::neutral::neutral_scene(&World::compile(spec, &gripper, &protocol).unwrap()).unwrap_err().to_string();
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

    /// A tetrahedron of `friction` at an awkward pose's reach, with the Robotiq 2F-85 of `protocol`.
    fn tetrahedron_scene(protocol: &Protocol, friction: f64) -> (MjSpec, Gripper) {
        let hulls = Decomposition { hulls: vec![vec![[0.0, 0.0, 0.0], [0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]]] };
        let mass = MassProperties { mass: 0.1, com: [0.005; 3], inertia: Matrix3::identity() * 4e-5 };
        let object = ObjectModel { name: "tet", hulls: &hulls, mass: &mass, volume: 1e-6, friction, visual_mesh_file: None };
        let pose = Pose::from_parts(Translation3::new(0.0123456789, -0.0987654321, 0.2), UnitQuaternion::from_euler_angles(0.1, -0.7, 2.3));
        let gripper = Gripper::from_arg("robotiq-2f-85").unwrap();
        (scene_spec(&object, protocol, &gripper, &pose).unwrap(), gripper)
    }

    #[test]
    fn every_geom_collides_under_the_protocols_contact_and_the_fingers_take_its_damping() {
        let protocol = Protocol::preset("lift").unwrap();
        let p = &protocol.physics;
        let (spec, gripper) = tetrahedron_scene(&protocol, 0.3);
        let world = World::compile(spec, &gripper, &protocol).unwrap();
        let model = &world.model;
        assert_eq!(model.ngeom(), 6, "housing, two pads, two finger bodies, one object part");
        for g in 0..model.ngeom() as usize {
            assert_eq!(model.geom_friction()[g], [0.3, p.torsional_friction, p.rolling_friction], "geom {g}");
            assert_eq!((model.geom_solref()[g], model.geom_condim()[g]), (p.solref, p.condim as i32), "geom {g}");
            assert_eq!(model.geom_solimp()[g][..3], p.solimp, "geom {g}");
        }
        let FingerIds::Slides(slides) = &world.ids.fingers else { panic!("the 2F-85 has slide fingers") };
        for joint in slides.joints {
            assert_eq!(model.jnt_solref()[joint], p.solref);
            assert_eq!(model.dof_damping()[model.jnt_dofadr()[joint] as usize], p.finger_damping);
        }
        let hand = world.ids.hand_body;
        assert_eq!(model.body_pos()[hand], [0.0123456789, -0.0987654321, 0.2]);
    }

    #[test]
    fn a_saved_scene_compiles_to_the_model_mjgrasp_runs() {
        let protocol = Protocol::preset("acronym").unwrap();
        let (mut spec, gripper) = tetrahedron_scene(&protocol, 1.0);
        let folder = tempfile::tempdir().unwrap();
        let xml = saved_xml(&mut spec, folder.path()).unwrap();
        let (run, saved) = (World::compile(spec, &gripper, &protocol).unwrap().model, MjModel::from_xml_string(&xml).unwrap());
        let by_name = |model: &MjModel, name: &str| model.name_to_id(MjtObjBase::mjOBJ_BODY, name).unwrap();
        for body in [names::HAND, names::TARGET, names::OBJECT] {
            let (a, b) = (by_name(&run, body), by_name(&saved, body));
            assert_eq!((run.body_pos()[a], run.body_quat()[a]), (saved.body_pos()[b], saved.body_quat()[b]), "{body}");
        }
        assert_eq!(run.mesh_vert(), saved.mesh_vert());
        assert_eq!(run.actuator_forcerange(), saved.actuator_forcerange());
    }
}
