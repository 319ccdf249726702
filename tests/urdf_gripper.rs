//! A second gripper built from a URDF fixture (tests/fixtures/gripper): it compiles into the
//! scene, grasps like the primitive Franka hand it copies, and bad specs are refused by name.

mod common;

use std::path::{Path, PathBuf};

use common::{demo_dataset, mjgrasp, stderr};
use mjgrasp::report::compare::{CompareOptions, compare};
use mjgrasp::scene::gripper::urdf::read_urdf_gripper;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gripper/two_finger.json")
}

#[test]
fn a_urdf_copy_of_the_franka_hand_gives_the_franka_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let data = demo_dataset(dir.path(), 12);
    let (franka, urdf) = (dir.path().join("franka"), dir.path().join("urdf"));
    for (out, extra) in [(&franka, None), (&urdf, Some(fixture()))] {
        let mut args = vec!["eval".to_string(), "--dataset".into(), data.display().to_string(), "--out".into(), out.display().to_string(), "--quiet".into()];
        if let Some(spec) = extra {
            // ACRONYM's grasps are the Franka hand's: another gripper, even a copy, is forced.
            args.extend(["--gripper".into(), spec.display().to_string(), "--force-gripper".into()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = mjgrasp(&args);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(urdf.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["gripper"]["name"], "two_finger (test fixture)");
    assert!(summary["total"]["success_rate"].as_f64().unwrap() > 0.5);
    // Two grippers on purpose: the comparison must be asked to accept that.
    assert!(compare(&franka, &urdf, CompareOptions::default()).is_err());
    let comparison = compare(&franka, &urdf, CompareOptions { allow_different: true }).unwrap();
    let agreement = comparison.agreement.unwrap().accuracy;
    eprintln!("URDF gripper vs Franka hand: agreement {agreement:.3} on {} grasps", comparison.matched);
    assert!(agreement >= 0.9, "{}", comparison.human(10));
}

fn spec_with(dir: &Path, edit: impl Fn(&mut serde_json::Value), urdf_edit: impl Fn(String) -> String) -> PathBuf {
    let source = fixture();
    let folder = source.parent().unwrap();
    let mut spec: serde_json::Value = serde_json::from_slice(&std::fs::read(&source).unwrap()).unwrap();
    edit(&mut spec);
    std::fs::write(dir.join("gripper.urdf"), urdf_edit(std::fs::read_to_string(folder.join("two_finger.urdf")).unwrap())).unwrap();
    std::fs::copy(folder.join("pad.obj"), dir.join("pad.obj")).unwrap();
    spec["urdf"] = "gripper.urdf".into();
    let path = dir.join("gripper.json");
    std::fs::write(&path, spec.to_string()).unwrap();
    path
}

#[test]
fn bad_gripper_specs_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let error = |spec: PathBuf| format!("{:#}", read_urdf_gripper(&spec).unwrap_err());
    assert!(read_urdf_gripper(&spec_with(dir.path(), |_| {}, |u| u)).is_ok());

    let e = error(spec_with(dir.path(), |s| s["fingers"][1] = "no_such_joint".into(), |u| u));
    assert!(e.contains("gripper.json") && e.contains("no joint no_such_joint"), "{e}");
    let e = error(spec_with(dir.path(), |_| {}, |u| u.replacen(r#"name="right_joint" type="prismatic""#, r#"name="right_joint" type="revolute""#, 1)));
    assert!(e.contains("right_joint is not prismatic"), "{e}");
    let e = error(spec_with(dir.path(), |s| s["stroke"] = 0.08.into(), |u| u));
    assert!(e.contains("less than the stroke"), "{e}");
    let e = error(spec_with(dir.path(), |_| {}, |u| u.replace("pad.obj", "missing.obj")));
    assert!(e.contains("missing.obj not found"), "{e}");
    let e = error(spec_with(dir.path(), |_| {}, |u| u.replace("<robot", "<robbot")));
    assert!(e.contains("not a readable URDF"), "{e}");
}
