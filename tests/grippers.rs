//! Objects from meshes and the bundled grippers by name: a mesh-only object with GraspGen-style
//! grasps for the Robotiq 2F-140 evaluates end to end with that gripper, and the frame matters;
//! each model's stroke, closed gap on a 10 mm rod and finger length; bad object specs and
//! gripper names are named in their errors.

mod common;

use std::path::Path;

use common::{mjgrasp, read_jsonl, stderr};
use mjgrasp::engine::{EngineKind, ObjectWorld};
use mjgrasp::geometry::decomposition::Decomposition;
use mjgrasp::geometry::mass::MassProperties;
use mjgrasp::geometry::pose::Pose;
use mjgrasp::protocol::Protocol;
use mjgrasp::scene::ObjectModel;
use mjgrasp::scene::gripper::{Gripper, MODELS};
use mjgrasp::sim::trial::run_trial;
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

fn eval(args: &[&str]) -> std::process::Output {
    mjgrasp(&[&["eval", "--quiet", "--decomposition", "vhacd", "--vhacd-resolution", "64"], args].concat())
}

fn success_rate(out: &Path) -> f64 {
    let records = read_jsonl(&out.join("grasps.jsonl"));
    records.iter().filter(|r| r["success"] == true).count() as f64 / records.len() as f64
}

#[test]
fn a_mesh_only_object_with_graspgen_grasps_for_the_2f_140_evaluates_with_that_gripper() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, yaml) = mjgrasp::demo::write_mesh_only_object(dir.path(), 12, 0).unwrap();
    let (spec, yaml) = (spec.to_str().unwrap(), yaml.to_str().unwrap());
    let named = dir.path().join("named");
    let run = eval(&["--mesh", spec, "--grasps", yaml, "--format", "graspgen", "--out", named.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(named.join("summary.json")).unwrap()).unwrap();
    assert!(summary["gripper"]["name"].as_str().unwrap().starts_with("robotiq-2f-140"), "the YAML names its gripper: {}", summary["gripper"]);
    assert_eq!(summary["objects"][0]["object"], "canister");
    assert_eq!(summary["objects"][0]["geometry"]["mass_source"], "mesh");
    let records = read_jsonl(&named.join("grasps.jsonl"));
    assert!(records.iter().all(|r| r["object"] == "canister" && r["class"] == "Canister" && r["score"] == 1.0));
    let held = success_rate(&named);
    assert!(held >= 0.75, "the 2F-140 held {:.0} % of its own grasps", 100.0 * held);

    // The same grasps with the Franka hand: refused, and when forced, they fail.
    let franka = dir.path().join("franka");
    let refused = eval(&["--mesh", spec, "--grasps", yaml, "--format", "graspgen", "--gripper", "franka", "--out", franka.to_str().unwrap()]);
    assert!(!refused.status.success());
    assert!(stderr(&refused).contains("canister.2f140.yaml is for gripper robotiq_2f_140, not franka: pass --force-gripper"), "{}", stderr(&refused));
    let forced = eval(&["--mesh", spec, "--grasps", yaml, "--format", "graspgen", "--gripper", "franka", "--force-gripper", "--out", franka.to_str().unwrap()]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    let held_by_franka = success_rate(&franka);
    assert!(held_by_franka < 0.25, "the Franka frame held {:.0} %: the frame must matter", 100.0 * held_by_franka);
    eprintln!("2F-140 grasps on the canister: 2F-140 {:.0} %, Franka {:.0} %", 100.0 * held, 100.0 * held_by_franka);

    // A protocol force outside a model's published range is run as given, warned about, and
    // recorded beside the range (acronym closes with 10 N; the 2F-85 is rated 20–235 N).
    let weak = dir.path().join("weak");
    let args = ["--mesh", spec, "--grasps", yaml, "--format", "graspgen", "--gripper", "robotiq-2f-85", "--force-gripper", "--protocol", "acronym"];
    let run = eval(&[&args[..], &["--sample", "1", "--out", weak.to_str().unwrap()]].concat());
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stderr(&run).contains("closes with 10 N per finger, outside the robotiq-2f-85's published 20–235 N"), "{}", stderr(&run));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(weak.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["gripper"]["force_range"], serde_json::json!([20.0, 235.0]));
    assert_eq!(summary["protocol"]["grip_force"], 10.0);

    // A named convention of another gripper is refused too.
    let cgdf = eval(&["--mesh", spec, "--grasps", yaml, "--format", "graspgen", "--convention", "cgdf", "--out", dir.path().join("c").to_str().unwrap()]);
    assert!(stderr(&cgdf).contains("convention cgdf is for gripper robotiq-2f-85 but"), "{}", stderr(&cgdf));
}

/// A rod of `diameter` along the hand's y, squeezed by the `lift` protocol's close stage (20 N):
/// the pads' gap after closing.
fn closed_gap_on_rod(gripper: &Gripper, diameter: f64) -> f64 {
    let r = diameter / 2.0;
    let length = 0.06;
    // A 24-sided prism standing for the rod, along world y.
    let points: Vec<[f64; 3]> = (0..24)
        .flat_map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 24.0;
            [[r * a.cos(), -length / 2.0, r * a.sin()], [r * a.cos(), length / 2.0, r * a.sin()]]
        })
        .collect();
    let mass = 0.05;
    let inertia = Matrix3::from_diagonal(&Vector3::new(mass * length * length / 12.0, mass * r * r / 2.0, mass * length * length / 12.0));
    let mass_properties = MassProperties { mass, com: [0.0; 3], inertia };
    let hulls = Decomposition { hulls: vec![points] };
    let object = ObjectModel {
        name: "rod",
        hulls: &hulls,
        mass: &mass_properties,
        volume: std::f64::consts::PI * r * r * length,
        friction: 1.0,
        visual_mesh_file: None,
    };
    let mut protocol = Protocol::preset("lift").unwrap();
    protocol.stages.truncate(1);
    let mut engine = ObjectWorld::build(&object, &protocol, gripper, EngineKind::Mujoco).unwrap().instance();
    // Approach along world −z, fingers closing along world x, the TCP on the rod's axis.
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    let grasp = Pose::from_parts(Translation3::new(0.0, 0.0, engine.layout().tcp.z), rotation);
    let outcome = run_trial(engine.as_mut(), &protocol, &grasp, 0, u64::MAX);
    assert!(outcome.success, "{}: {outcome:?}", gripper.name());
    outcome.measurements.closed_gap.expect("closed")
}

#[test]
fn each_bundled_gripper_opens_its_stroke_and_closes_on_a_10_mm_rod() {
    eprintln!("{:<16} {:>11} {:>16} {:>14}", "gripper", "stroke mm", "gap on 10 mm rod", "finger mm");
    for (named, model) in &MODELS {
        let gripper = Gripper::Named(*named);
        let boxes = gripper.open_hand_boxes();
        let stroke = 2.0 * boxes.iter().filter(|(c, _)| c[0] > 0.0).map(|(c, h)| c[0] - h[0]).fold(f64::INFINITY, f64::min);
        // From the top of the palm (the boxes across the hand's middle) to the fingertip.
        let palm_top = boxes.iter().filter(|(c, h)| c[0] - h[0] < 0.0 && 0.0 < c[0] + h[0]).map(|(c, h)| c[2] + h[2]).fold(0.0, f64::max);
        let finger = model.fingertip_depth - palm_top;
        let gap = closed_gap_on_rod(&gripper, 0.010);
        eprintln!("{:<16} {:>11.1} {:>16.2} {:>14.1}", model.name, 1e3 * stroke, 1e3 * gap, 1e3 * finger);
        assert!((stroke - 2.0 * model.stroke).abs() < 1e-9);
        assert!((gap - 0.010).abs() < 0.0015, "{}: closed gap {gap} on a 10 mm rod", model.name);
    }
}

#[test]
fn bad_object_specs_and_gripper_names_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, yaml) = mjgrasp::demo::write_mesh_only_object(dir.path(), 2, 0).unwrap();
    let yaml = yaml.to_str().unwrap();
    let good: serde_json::Value = serde_json::from_slice(&std::fs::read(&spec).unwrap()).unwrap();
    let try_spec = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| -> String {
        let mut value = good.clone();
        edit(&mut value);
        let path = spec.parent().unwrap().join(format!("{name}.json"));
        std::fs::write(&path, serde_json::to_vec(&value).unwrap()).unwrap();
        let out = eval(&["--mesh", path.to_str().unwrap(), "--grasps", yaml, "--format", "graspgen", "--out", dir.path().join(name).to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "a bad object fails itself, and the run says nothing was evaluated: {}", stderr(&out));
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join(name).join("summary.json")).unwrap()).unwrap();
        summary["errors"][0]["error"].as_str().unwrap_or_else(|| panic!("{name}: no error in {summary}")).to_string()
    };
    let e = try_spec("missing", &|v| v["mesh"] = "nowhere.stl".into());
    assert!(e.contains("missing.json: mesh") && e.contains("nowhere.stl not found"), "{e}");
    let e = try_spec("weightless", &|v| {
        v.as_object_mut().unwrap().remove("density");
        v["mass"] = 0.0.into();
    });
    assert!(e.contains("weightless.json: `mass` is 0; it must be a positive number"), "{e}");
    let e = try_spec("negative", &|v| v["density"] = (-300.0).into());
    assert!(e.contains("negative.json: `density` is -300; it must be a positive number"), "{e}");
    let e = try_spec("both", &|v| v["mass"] = 0.2.into());
    assert!(e.contains("both.json: give `mass` or `density`, not both"), "{e}");
    let e = try_spec("typo", &|v| v["desnity"] = 300.0.into());
    assert!(e.contains("typo.json: not an object spec") && e.contains("unknown field `desnity`"), "{e}");
    let e = try_spec("sideways", &|v| v["up"] = "north".into());
    assert!(e.contains("sideways.json: `up` is \"north\""), "{e}");
    // JSON has no NaN: a spec that writes one is not JSON, and says where.
    let nan = spec.parent().unwrap().join("nan.json");
    std::fs::write(&nan, std::fs::read_to_string(&spec).unwrap().replace("0.001", "NaN")).unwrap();
    let out = eval(&["--mesh", nan.to_str().unwrap(), "--grasps", yaml, "--format", "graspgen", "--out", dir.path().join("nan").to_str().unwrap()]);
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("nan/summary.json")).unwrap()).unwrap();
    let e = summary["errors"][0]["error"].as_str().unwrap();
    assert!(out.status.code() == Some(2) && e.contains("nan.json: not an object spec"), "{e}");

    let unknown = eval(&[
        "--mesh",
        spec.to_str().unwrap(),
        "--grasps",
        yaml,
        "--format",
        "graspgen",
        "--gripper",
        "robotiq-3f",
        "--out",
        dir.path().join("u").to_str().unwrap(),
    ]);
    assert!(
        stderr(&unknown).contains("--gripper: robotiq-3f: not a bundled gripper (franka, robotiq-2f-85, robotiq-2f-140, menagerie-robotiq-2f-85)"),
        "{}",
        stderr(&unknown)
    );
    let no_grasps = eval(&["--mesh", spec.to_str().unwrap(), "--out", dir.path().join("g").to_str().unwrap()]);
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("g/summary.json")).unwrap()).unwrap();
    assert!(no_grasps.status.code() == Some(2) && summary["errors"][0]["error"].as_str().unwrap().contains("has no grasps of its own"), "{summary}");
}

#[test]
fn ply_and_gltf_meshes_read_as_the_obj_does() {
    use mjgrasp::geometry::mesh::TriMesh;
    let dir = tempfile::tempdir().unwrap();
    let mesh = mjgrasp::demo::shapes::box_mesh(0.05, 0.06, 0.1);
    let obj = dir.path().join("box.obj");
    mesh.write_obj(&obj).unwrap();
    // PLY (ASCII), the box's faces as quads split by the reader.
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len()
    );
    for v in &mesh.vertices {
        ply.push_str(&format!("{} {} {}\n", v[0], v[1], v[2]));
    }
    for t in &mesh.triangles {
        ply.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
    }
    std::fs::write(dir.path().join("box.ply"), ply).unwrap();
    // glTF with an external buffer: f32 positions then u32 indices, under a translated node.
    let mut bin: Vec<u8> = mesh.vertices.iter().flatten().flat_map(|&c| (c as f32).to_le_bytes()).collect();
    let positions = bin.len();
    bin.extend(mesh.triangles.iter().flatten().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.path().join("box.bin"), &bin).unwrap();
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [0.0, 0.0, 0.01]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"uri": "box.bin", "byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": positions}, {"buffer": 0, "byteOffset": positions, "byteLength": bin.len() - positions}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": mesh.vertices.len(), "type": "VEC3", "min": [-0.025, -0.03, 0.0], "max": [0.025, 0.03, 0.1]},
            {"bufferView": 1, "componentType": 5125, "count": 3 * mesh.triangles.len(), "type": "SCALAR"}
        ]
    });
    std::fs::write(dir.path().join("box.gltf"), serde_json::to_vec(&gltf).unwrap()).unwrap();
    let reference = TriMesh::load(&obj, 1.0).unwrap();
    let volume = |m: &TriMesh| mjgrasp::geometry::mass::mesh_mass_properties(m, 1.0).unwrap().0;
    for name in ["box.ply", "box.gltf"] {
        let read = TriMesh::load(&dir.path().join(name), 1.0).unwrap();
        // OBJ readers renumber vertices: compare the triangles by their corners.
        let corners = |m: &TriMesh| {
            let mut c: Vec<Vec<[i64; 3]>> =
                m.triangles.iter().map(|t| t.iter().map(|&i| m.vertices[i as usize].map(|x| (x * 1e6).round() as i64)).collect()).collect();
            c.sort();
            c
        };
        let shifted = |m: &TriMesh, dz: f64| TriMesh { vertices: m.vertices.iter().map(|v| [v[0], v[1], v[2] - dz]).collect(), triangles: m.triangles.clone() };
        let dz = if name == "box.gltf" { 0.01 } else { 0.0 };
        assert_eq!(corners(&shifted(&read, dz)), corners(&reference), "{name}");
        assert!((volume(&read) - volume(&reference)).abs() < 1e-9, "{name}");
        assert!((read.bounds().0[2] - reference.bounds().0[2] - dz).abs() < 1e-7, "{name}: the node's transform applies");
    }
    let bad = dir.path().join("bad.ply");
    std::fs::write(&bad, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n").unwrap();
    assert!(format!("{:#}", TriMesh::load(&bad, 1.0).unwrap_err()).contains("bad.ply"));
}

#[test]
fn a_folder_of_meshes_with_a_manifest_is_a_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, _) = mjgrasp::demo::write_mesh_only_object(dir.path(), 4, 0).unwrap();
    let folder = spec.parent().unwrap();
    let manifest = folder.join("manifest.json");
    std::fs::write(&manifest, r#"{"models": {"sampler": {"format": "graspgen", "grasps": {"canister": "canister.2f140.yaml"}}}}"#).unwrap();
    let out = dir.path().join("runs");
    let run = eval(&["--dataset", folder.to_str().unwrap(), "--manifest", manifest.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let records = read_jsonl(&out.join("sampler/grasps.jsonl"));
    assert_eq!(records.len(), 4, "the spec is the object; its STL is not a second one");
    assert!(records.iter().all(|r| r["object"] == "canister"));
}
