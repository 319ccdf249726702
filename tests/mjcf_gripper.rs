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
    for (out, extra) in [(&franka, vec![]), (&mjcf, vec!["--gripper", gripper.as_str()])] {
        let run = eval(&data, out, &extra);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(mjcf.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["gripper"]["name"], "parallel_jaw (test fixture)");
    assert!(summary["gripper"]["spec"].as_str().unwrap().ends_with("parallel_jaw.mjgrasp.json"), "{}", summary["gripper"]);
    let roles: Vec<&str> = summary["input_files"].as_array().unwrap().iter().filter_map(|f| f["role"].as_str()).collect();
    assert!(roles.contains(&"gripper_spec") && roles.contains(&"gripper_mjcf"), "{roles:?}");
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
fn pad_forces_on_box(gripper: &Gripper, protocol: &str, width: f64, depth: f64) -> [f64; 2] {
    let corners: Vec<[f64; 3]> = (0..8).map(|k| [[-0.5, 0.5][k & 1] * width, [-0.03, 0.03][(k >> 1) & 1], [-0.005, 0.005][k >> 2]]).collect();
    let hulls = Decomposition { hulls: vec![corners] };
    let mass = MassProperties { mass: 0.1, com: [0.0; 3], inertia: Matrix3::identity() * 4e-5 };
    let object = ObjectModel { name: "box", hulls: &hulls, mass: &mass, volume: 6e-6 * width, friction: 1.0, visual_mesh_file: None };
    let protocol = gripper.runs(Protocol::preset(protocol).unwrap());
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
            let forces = pad_forces_on_box(&gripper, protocol, width, 0.145);
            eprintln!("{protocol:<8} {:>9.0} {asked:>9.1} {:>9.2}", width * 1e3, (forces[0] + forces[1]) / 2.0);
            assert!((forces[0] - forces[1]).abs() < 0.05 * asked, "{protocol}, {width}: {forces:?}");
            assert!(forces.iter().all(|f| (f - asked).abs() < 0.25 * asked), "{protocol}, {width} m: pads press {forces:?} N for {asked} N");
        }
    }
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
