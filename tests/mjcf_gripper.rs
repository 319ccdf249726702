//! Grippers written in MJCF (`--gripper mjcf:…`): a user's own (tests/fixtures/mjcf-gripper, a
//! stand-alone copy of the Franka hand with its fingers on one tendon) grasps as the bundled hand
//! does; interface files that name what the MJCF lacks are refused by name; the bundled Menagerie
//! 2F-85 opens its stroke, presses with the force the protocol asks for and runs deterministically.

mod common;

use std::path::{Path, PathBuf};

use common::{demo_dataset, mjgrasp, stderr};
use mjgrasp::engine::{Command, EngineKind, HandPart, ObjectWorld};
use mjgrasp::geometry::decomposition::Decomposition;
use mjgrasp::geometry::mass::MassProperties;
use mjgrasp::geometry::pose::Pose;
use mjgrasp::protocol::Protocol;
use mjgrasp::report::compare::{CompareOptions, compare};
use mjgrasp::scene::ObjectModel;
use mjgrasp::scene::gripper::Gripper;
use nalgebra::{Matrix3, Translation3, Vector3};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/mjcf-gripper/parallel_jaw.xml")
}

fn eval(data: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let args = [&["eval", "--dataset", data.to_str().unwrap(), "--protocol", "acronym", "--out", out.to_str().unwrap(), "--quiet"], extra].concat();
    mjgrasp(&args)
}

#[test]
fn a_users_mjcf_copy_of_the_franka_hand_gives_the_franka_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 12);
    let (franka, mjcf) = (dir.path().join("franka"), dir.path().join("mjcf"));
    let gripper = format!("mjcf:{}", fixture().display());
    let runs = [(&franka, vec![]), (&mjcf, vec!["--gripper", gripper.as_str()])].map(|(out, extra)| {
        let run = eval(&data, out, &extra);
        assert!(run.status.success(), "{}", stderr(&run));
        run
    });
    let mjcf_run = &runs[1];
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(mjcf.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["gripper"]["name"], "parallel_jaw (test fixture)");
    assert!(summary["gripper"]["spec"].as_str().unwrap().ends_with("parallel_jaw.mjgrasp.json"), "{}", summary["gripper"]);
    let roles: Vec<&str> = summary["input_files"].as_array().unwrap().iter().filter_map(|f| f["role"].as_str()).collect();
    assert!(roles.contains(&"gripper_spec") && roles.contains(&"gripper_mjcf"), "{roles:?}");
    assert_eq!(summary["gripper"]["protocol_not_applied"], serde_json::json!(["finger_damping: the MJCF's own joint damping acts"]));
    assert!(stderr(mjcf_run).contains("protocol acronym on parallel_jaw (test fixture): finger_damping: the MJCF's own joint damping acts"));
    let franka_summary: serde_json::Value = serde_json::from_slice(&std::fs::read(franka.join("summary.json")).unwrap()).unwrap();
    assert!(franka_summary["gripper"].get("protocol_not_applied").is_none(), "the bundled hands take the whole protocol");
    assert!(summary["total"]["success_rate"].as_f64().unwrap() > 0.3, "{}", summary["total"]);
    assert!(compare(&franka, &mjcf, CompareOptions::default()).is_err(), "two grippers must be asked for");
    let comparison = compare(&franka, &mjcf, CompareOptions { allow_different: true }).unwrap();
    let agreement = comparison.agreement.unwrap().accuracy;
    eprintln!("MJCF copy vs bundled Franka hand: agreement {agreement:.3} on {} grasps", comparison.matched);
    assert!(agreement >= 0.9, "{}", comparison.human(10));
}

/// The fixture copied into `dir` with its interface edited.
fn interface_with(dir: &Path, edit: impl Fn(&mut serde_json::Value)) -> PathBuf {
    let xml = dir.join("hand.xml");
    std::fs::copy(fixture(), &xml).unwrap();
    let mut interface: serde_json::Value = serde_json::from_slice(&std::fs::read(fixture().with_extension("mjgrasp.json")).unwrap()).unwrap();
    edit(&mut interface);
    std::fs::write(dir.join("hand.mjgrasp.json"), interface.to_string()).unwrap();
    xml
}

#[test]
fn an_interface_that_names_what_the_mjcf_lacks_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 2);
    let refused = |xml: &Path| {
        let run = eval(&data, &dir.path().join("out"), &["--gripper", &format!("mjcf:{}", xml.display())]);
        assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
        stderr(&run)
    };
    let interface = dir.path().join("hand.mjgrasp.json").display().to_string();
    let xml = dir.path().join("hand.xml").display().to_string();
    let e = refused(&interface_with(dir.path(), |i| i["actuator"]["name"] = "squeeze".into()));
    assert!(e.contains(&format!("{interface}: actuator \"squeeze\" is not in {xml}")), "{e}");
    let e = refused(&interface_with(dir.path(), |i| i["pads"][1][0] = "pad_middle".into()));
    assert!(e.contains(&format!("{interface}: pad geom \"pad_middle\" is not in {xml}")), "{e}");
    let e = refused(&interface_with(dir.path(), |i| i["stroke"] = 0.03.into()));
    assert!(
        e.contains("the stroke is 30.0 mm per finger, but in the MJCF's reference pose the pads of finger 0 (+x) and finger 1 (−x) are 40.0 and 40.0 mm"),
        "{e}"
    );
    let e = refused(&interface_with(dir.path(), |i| i["pads"].as_array_mut().unwrap().reverse()));
    assert!(e.contains("are -65.2 and -65.2 mm"), "{e}");
    std::fs::remove_file(dir.path().join("hand.mjgrasp.json")).unwrap();
    let e = refused(Path::new(&xml));
    assert!(e.contains(&format!("{xml}: no interface file {interface} beside it")), "{e}");
    assert!(!dir.path().join("out/grasps.jsonl").exists() || std::fs::read(dir.path().join("out/grasps.jsonl")).unwrap().is_empty());
}

#[test]
fn rapier_refuses_a_gripper_with_a_mechanism_naming_what_it_lacks() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 2);
    let run = eval(&data, &dir.path().join("out"), &["--gripper", &format!("mjcf:{}", fixture().display()), "--engine", "rapier"]);
    assert_ne!(run.status.code(), Some(0));
    let e = stderr(&run);
    assert!(e.contains("an MJCF gripper cannot run on this engine") && e.contains("1 tendon") && e.contains("--engine mujoco"), "{e}");
}

/// A box `width` wide (along the hand's x), 60 mm long and 10 mm tall, its centre at depth
/// `depth` in the hand frame, squeezed for 0.6 s by `protocol`'s close: each pad's normal force.
fn pad_forces_on_box(gripper: &Gripper, protocol: Protocol, width: f64, depth: f64) -> [f64; 2] {
    let corners: Vec<[f64; 3]> = (0..8).map(|k| [[-0.5, 0.5][k & 1] * width, [-0.03, 0.03][(k >> 1) & 1], [-0.005, 0.005][k >> 2]]).collect();
    let hulls = Decomposition { hulls: vec![corners] };
    let mass = MassProperties { mass: 0.1, com: [0.0; 3], inertia: Matrix3::identity() * 4e-5 };
    let object = ObjectModel { name: "box", hulls: &hulls, mass: &mass, volume: 6e-6 * width, friction: 1.0, visual_mesh_file: None };
    let protocol = gripper.runs(protocol);
    let mut engine = ObjectWorld::build(&object, &protocol, gripper, EngineKind::Mujoco).unwrap().instance();
    let hand = Pose::from_parts(Translation3::new(0.0, 0.0, -depth), nalgebra::UnitQuaternion::identity());
    engine.reset(&hand);
    assert!(engine.fingers().iter().all(|f| (f.opening - gripper.stroke()).abs() < 0.002), "{:?}", engine.fingers());
    let force = protocol.grip_force;
    for _ in 0..(0.6 / protocol.physics.timestep) as usize {
        // Force commands under the motor drive, a closing target under the position drive.
        let fingers = match protocol.physics.finger_drive {
            mjgrasp::protocol::physics::FingerDrive::Motor => [-force; 2],
            mjgrasp::protocol::physics::FingerDrive::ForceLimitedPosition { overshoot, .. } => [-overshoot; 2],
        };
        engine.command(&Command { hand_target: hand, fingers, object_force: Vector3::zeros() });
        engine.step();
    }
    let contacts = engine.contacts();
    [0, 1].map(|i| contacts.iter().filter(|c| c.part == HandPart::Finger(i)).map(|c| c.normal_force).sum())
}

#[test]
fn the_menagerie_2f85_presses_with_the_force_the_protocol_asks_for_across_its_stroke() {
    let gripper = Gripper::from_arg("menagerie-robotiq-2f-85").unwrap();
    assert!(gripper.answers_to("robotiq_2f_85"), "GraspGen's name for the 2F-85");
    eprintln!("{:<8} {:>9} {:>9} {:>9}", "protocol", "width mm", "asked N", "pads N");
    for protocol in ["acronym", "lift"] {
        let asked = gripper.runs(Protocol::preset(protocol).unwrap()).grip_force;
        for width in [0.02, 0.04, 0.06, 0.076] {
            let forces = pad_forces_on_box(&gripper, Protocol::preset(protocol).unwrap(), width, 0.145);
            eprintln!("{protocol:<8} {:>9.0} {asked:>9.1} {:>9.2}", width * 1e3, (forces[0] + forces[1]) / 2.0);
            assert!((forces[0] - forces[1]).abs() < 0.05 * asked, "{protocol}, {width}: {forces:?}");
            assert!(forces.iter().all(|f| (f - asked).abs() < 0.25 * asked), "{protocol}, {width} m: pads press {forces:?} N for {asked} N");
        }
    }
}

#[test]
fn the_menagerie_2f85_reaches_its_published_force_range() {
    // Menagerie's own servo stops at a tendon force of 5 (about 53 N at the pads); capped by the
    // protocol it presses with the grip force asked, across the published 20–235 N.
    let gripper = Gripper::from_arg("menagerie-robotiq-2f-85").unwrap();
    eprintln!("{:>9} {:>9}", "asked N", "pads N");
    for asked in [20.0, 60.0, 120.0, 235.0] {
        let mut protocol = Protocol::preset("lift").unwrap();
        protocol.grip_force = asked;
        let forces = pad_forces_on_box(&gripper, protocol, 0.04, 0.145);
        eprintln!("{asked:>9.0} {:>9.1}", (forces[0] + forces[1]) / 2.0);
        assert!(forces.iter().all(|f| (f - asked).abs() < 0.25 * asked), "{asked} N asked: pads press {forces:?} N");
    }
}

#[test]
fn every_preset_runs_on_an_mjcf_gripper() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 3);
    let gripper = format!("mjcf:{}", fixture().display());
    for protocol in ["lift", "acronym", "se3dif", "full", "thesis"] {
        let out = dir.path().join(protocol);
        let run =
            mjgrasp(&["eval", "--dataset", data.to_str().unwrap(), "--protocol", protocol, "--gripper", &gripper, "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(run.status.success(), "{protocol}: {}", stderr(&run));
        let records = common::read_jsonl(&out.join("grasps.jsonl"));
        assert!(records.iter().all(|r| r["failed_stage"] != "sim_error"), "{protocol}: {records:?}");
        assert!(records.iter().any(|r| r["success"] == true), "{protocol}: no grasp held");
    }
}

#[test]
fn a_run_with_an_mjcf_gripper_resumes_and_refuses_a_changed_interface() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 2);
    let xml = interface_with(dir.path(), |_| {});
    let out = dir.path().join("run");
    let gripper = format!("mjcf:{}", xml.display());
    let first = eval(&data, &out, &["--gripper", &gripper]);
    assert!(first.status.success(), "{}", stderr(&first));
    let records = std::fs::read_to_string(out.join("grasps.jsonl")).unwrap();
    let again = eval(&data, &out, &["--gripper", &gripper]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(std::fs::read_to_string(out.join("grasps.jsonl")).unwrap(), records, "a finished run resumes to the same records");
    interface_with(dir.path(), |i| i["tcp"][2] = 0.11.into());
    let changed = eval(&data, &out, &["--gripper", &gripper]);
    assert_eq!(changed.status.code(), Some(2), "{}", stderr(&changed));
    assert!(stderr(&changed).contains("hand.mjgrasp.json: the gripper spec changed since this run began"), "{}", stderr(&changed));
}

#[test]
fn the_menagerie_2f85_runs_the_same_on_one_thread_and_two() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 6);
    let records = |threads: &str| {
        let out = dir.path().join(format!("t{threads}"));
        let run = eval(&data, &out, &["--gripper", "menagerie-robotiq-2f-85", "--force-gripper", "--threads", threads]);
        assert!(run.status.success(), "{}", stderr(&run));
        std::fs::read_to_string(out.join("grasps.jsonl")).unwrap()
    };
    let one = records("1");
    assert!(one.lines().count() >= 6, "{one}");
    assert_eq!(one, records("2"));
}

#[test]
fn the_scene_of_a_menagerie_2f85_trial_opens_in_mujoco_from_its_own_folder() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 2);
    let (out, moved) = (dir.path().join("scene"), dir.path().join("moved"));
    let object = data.join("grasps/Box_demo_box_1.0.h5");
    let run = mjgrasp(&["scene", object.to_str().unwrap(), "--grasp", "0", "--gripper", "menagerie-robotiq-2f-85", "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    // Self-contained: the meshes travel with the scene.
    std::fs::rename(&out, &moved).unwrap();
    let model = mujoco_rs::prelude::MjModel::from_xml(moved.join("scene.xml")).expect("MuJoCo opens the written scene");
    assert!(model.name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_ACTUATOR, "gripper/fingers_actuator").is_some());
    assert_eq!(model.ffi().neq, 4, "the hand's weld and the Menagerie linkage's three equality constraints");
}

/// The pad centre's height along the approach axis over the stroke, from Robotiq's URDF four-bar
/// (docs/grippers.md, "The four-bar approximation"): (gap between the pads, height), mm.
const URDF_2F85_PAD_HEIGHT: [(f64, f64); 7] = [(0.0, 144.4), (9.0, 144.4), (22.0, 144.2), (43.0, 142.1), (65.0, 137.7), (77.0, 133.7), (85.0, 130.3)];

fn urdf_pad_height(gap: f64) -> f64 {
    let k = URDF_2F85_PAD_HEIGHT.windows(2).position(|w| gap <= w[1].0).unwrap_or(URDF_2F85_PAD_HEIGHT.len() - 2);
    let [(g0, z0), (g1, z1)] = [URDF_2F85_PAD_HEIGHT[k], URDF_2F85_PAD_HEIGHT[k + 1]];
    z0 + (z1 - z0) * (gap - g0) / (g1 - g0)
}

#[test]
fn the_menagerie_2f85_pads_rise_as_robotiqs_four_bar_does() {
    use mujoco_rs::prelude::*;
    let gripper = Gripper::from_arg("menagerie-robotiq-2f-85").unwrap();
    let protocol = gripper.runs(Protocol::preset("lift").unwrap());
    let corners: Vec<[f64; 3]> = (0..8).map(|k| [0, 1, 2].map(|a| if k >> a & 1 == 1 { 0.01 } else { -0.01 })).collect();
    let hulls = Decomposition { hulls: vec![corners] };
    let mass = MassProperties { mass: 0.1, com: [0.0; 3], inertia: Matrix3::identity() * 4e-5 };
    let object = ObjectModel { name: "far", hulls: &hulls, mass: &mass, volume: 8e-6, friction: 1.0, visual_mesh_file: None };
    // The hand a metre from the object, free to close on nothing.
    let hand = Pose::from_parts(Translation3::new(1.0, 0.0, 0.0), nalgebra::UnitQuaternion::identity());
    let spec = mjgrasp::engine::mujoco::scene::scene_spec(&object, &protocol, &gripper, &hand).unwrap();
    let world = mjgrasp::engine::mujoco::World::compile(spec, &gripper, &protocol).unwrap();
    let model = &world.model;
    let id = |kind, name: &str| model.name_to_id(kind, name).unwrap_or_else(|| panic!("{name}"));
    let actuator = id(MjtObjBase::mjOBJ_ACTUATOR, "gripper/fingers_actuator");
    let pads = [["gripper/right_pad1", "gripper/right_pad2"], ["gripper/left_pad1", "gripper/left_pad2"]].map(|p| p.map(|g| id(MjtObjBase::mjOBJ_GEOM, g)));
    let mut data = world.new_data();
    eprintln!("{:>6} {:>8} {:>12} {:>12} {:>8}", "ctrl", "gap mm", "pad z mm", "URDF z mm", "Δ mm");
    let mut worst: f64 = 0.0;
    for ctrl in [0.0, 40.0, 80.0, 120.0, 160.0, 200.0, 230.0, 255.0] {
        data.reset();
        data.ctrl_mut()[actuator] = ctrl;
        for _ in 0..2000 {
            data.step();
        }
        let centre = |f: usize| pads[f].iter().map(|&g| Vector3::from(data.geom_xpos()[g])).sum::<Vector3<f64>>() / 2.0 - hand.translation.vector;
        let (right, left) = (centre(0), centre(1));
        // The pad boxes' inner faces are 4 mm from their centres (half the box's thickness).
        let gap = 1e3 * (right.x - left.x - 2.0 * 0.004);
        let z = 1e3 * (right.z + left.z) / 2.0;
        let reference = urdf_pad_height(gap.max(0.0));
        eprintln!("{ctrl:>6.0} {gap:>8.1} {z:>12.1} {reference:>12.1} {:>8.2}", z - reference);
        worst = worst.max((z - reference).abs());
    }
    assert!(worst < 1.0, "the pad centre strays {worst:.2} mm from the URDF's four-bar");
}

#[test]
fn a_replay_of_a_users_mjcf_gripper_draws_each_of_its_bodies() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 2);
    let out = dir.path().join("run");
    let run = eval(&data, &out, &["--gripper", &format!("mjcf:{}", fixture().display())]);
    assert!(run.status.success(), "{}", stderr(&run));
    let glb = dir.path().join("box.glb");
    let object = data.join("grasps/Box_demo_box_1.0.h5");
    let replay = mjgrasp(&["replay", out.to_str().unwrap(), object.to_str().unwrap(), "0", "--out", glb.to_str().unwrap()]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let (document, _, _) = gltf::import(&glb).expect("a valid glTF");
    let names: Vec<String> = document.nodes().filter_map(|n| n.name().map(String::from)).collect();
    for body in ["gripper/palm", "gripper/left", "gripper/right", "object"] {
        assert!(names.iter().any(|n| n == body), "{body} is drawn: {names:?}");
    }
    // Each body moves by its own poses.
    let animation = document.animations().next().expect("an animation");
    assert!(animation.channels().any(|c| c.target().node().name() == Some("gripper/left")), "the left finger is animated");
}

/// The Menagerie 2F-85 with `contact` in its interface, from a copy of the bundled interface.
fn menagerie_with_contact(dir: &Path, contact: &str) -> Gripper {
    let bundled = Gripper::from_arg("menagerie-robotiq-2f-85").unwrap();
    let mjcf = bundled.attached_mjcf().unwrap().mjcf.clone();
    let mut interface: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(bundled.info().spec.unwrap()).unwrap()).unwrap();
    interface["mjcf"] = mjcf.display().to_string().into();
    interface["contact"] = contact.into();
    let path = dir.join(format!("menagerie-{contact}.json"));
    std::fs::write(&path, interface.to_string()).unwrap();
    Gripper::from_arg(&format!("mjcf:{}", path.display())).unwrap()
}

#[test]
fn the_protocols_contact_replaces_the_menagerie_pads_own_only_when_the_interface_says_so() {
    use mujoco_rs::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let protocol = Protocol::preset("acronym").unwrap();
    let corners: Vec<[f64; 3]> = (0..8).map(|k| [0, 1, 2].map(|a| if k >> a & 1 == 1 { 0.01 } else { -0.01 })).collect();
    let hulls = Decomposition { hulls: vec![corners] };
    let mass = MassProperties { mass: 0.1, com: [0.0; 3], inertia: Matrix3::identity() * 4e-5 };
    // An object friction of 0.3: the protocol's contact takes the object's.
    let object = ObjectModel { name: "cube", hulls: &hulls, mass: &mass, volume: 8e-6, friction: 0.3, visual_mesh_file: None };
    let far = Pose::from_parts(Translation3::new(1.0, 0.0, 0.0), nalgebra::UnitQuaternion::identity());
    let pad = |contact: &str| {
        let gripper = menagerie_with_contact(dir.path(), contact);
        let spec = mjgrasp::engine::mujoco::scene::scene_spec(&object, &protocol, &gripper, &far).unwrap();
        let world = mjgrasp::engine::mujoco::World::compile(spec, &gripper, &protocol).unwrap();
        let g = world.model.name_to_id(MjtObjBase::mjOBJ_GEOM, "gripper/right_pad1").unwrap();
        (world.model.geom_friction()[g][0], world.model.geom_priority()[g], world.model.geom_solref()[g][0])
    };
    assert_eq!(pad("model"), (0.7, 1, 0.004), "Menagerie's own pad: friction 0.7, priority 1, solref 0.004");
    assert_eq!(pad("protocol"), (0.3, 0, protocol.physics.solref[0]));
}

#[test]
fn a_thin_wall_across_the_menagerie_pads_seam_is_pressed_with_the_grip_force_under_either_contact() {
    let dir = tempfile::tempdir().unwrap();
    // A 2 mm wall with the seam between the pad boxes (the pads' middle) at its middle.
    let forces =
        ["model", "protocol"].map(|contact| pad_forces_on_box(&menagerie_with_contact(dir.path(), contact), Protocol::preset("lift").unwrap(), 0.002, 0.144));
    eprintln!("2 mm wall across the seam, lift (20 N): model contact {:?} N, protocol contact {:?} N", forces[0], forces[1]);
    for f in forces.iter().flatten() {
        assert!((f - 20.0).abs() < 0.25 * 20.0, "{forces:?}");
    }
    assert!((forces[0][0] - forces[1][0]).abs() < 0.01 * forces[1][0], "{forces:?}");
}
