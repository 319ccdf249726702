//! Honest outcomes: the exit status says whether everything, some or nothing was done; the
//! gripper is never guessed; a changed protocol is labelled custom wherever it is named; objects
//! in the wrong units, and grasps nowhere near their object, are refused with the likely cause; a
//! resume reads what it resumes (inputs by content, each grasp once); a report differences only
//! runs of the same settings; an empty shard is said.

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::{demo_dataset, mjgrasp, read_jsonl, stderr};
use mjgrasp::geometry::pose::Pose;

const QUICK: [&str; 6] = ["--decomposition", "vhacd", "--vhacd-resolution", "64", "--sample", "2"];

struct Fixture {
    dir: tempfile::TempDir,
    dataset: PathBuf,
}

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let dataset = demo_dataset(dir.path(), 3);
        Fixture { dir, dataset }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn object(&self, name: &str) -> String {
        self.dataset.join("grasps").join(format!("{name}.h5")).to_str().unwrap().to_string()
    }

    /// `mjgrasp eval` with a quick decomposition, a shared cache and `args`, into `out`.
    fn eval(&self, out: &str, args: &[&str]) -> Output {
        let cache = self.path("cache");
        let out = self.path(out);
        let mut all = vec!["eval", "--quiet", "--threads", "2", "--dataset", self.dataset.to_str().unwrap(), "--cache", cache.to_str().unwrap()];
        all.extend(["--out", out.to_str().unwrap()]);
        all.extend(QUICK);
        all.extend_from_slice(args);
        mjgrasp(&all)
    }

    fn summary(&self, out: &str) -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(self.path(out).join("summary.json")).unwrap()).unwrap()
    }

    fn write(&self, name: &str, bytes: &[u8]) -> String {
        let path = self.path(name);
        std::fs::write(&path, bytes).unwrap();
        path.to_str().unwrap().to_string()
    }
}

fn status(out: &Output) -> Option<i32> {
    out.status.code()
}

#[test]
fn the_exit_status_says_whether_all_some_or_none_was_evaluated() {
    let f = Fixture::new();
    let (bx, broken) = (f.object("Box_demo_box_1.0"), f.write("Broken_x_1.0.h5", b"not an hdf5 file"));
    let all = f.eval("all", &[&bx]);
    assert_eq!(status(&all), Some(0), "{}", stderr(&all));

    let some = f.eval("some", &[&bx, &broken]);
    assert_eq!(status(&some), Some(1), "{}", stderr(&some));
    assert!(stderr(&some).contains("Broken_x_1.0.h5: not a readable HDF5 file"), "{}", stderr(&some));
    assert_eq!(read_jsonl(&f.path("some/grasps.jsonl")).len(), 2, "the good object's results are kept");
    assert_eq!(f.summary("some")["errors"][0]["object"], "Broken_x_1.0");

    // Grasps that are all rejected: nothing evaluated.
    let nan = f.path("nan.npy");
    mjgrasp::inputs::grasp_file::write_npy_values(&nan, &[f64::NAN; 16], 1).unwrap();
    let none = f.eval("none", &["--grasps", nan.to_str().unwrap(), &bx]);
    assert_eq!(status(&none), Some(2), "{}", stderr(&none));
    assert!(stderr(&none).contains("nan.npy: invalid grasp file: grasp 0: matrix has NaN"), "{}", stderr(&none));

    // `report` leaves the run that evaluated nothing out and says so; alone, it has nothing to report.
    let report = |out: &str, runs: &[&str]| {
        let mut args = vec!["report".to_string(), "--out".into(), f.path(out).to_str().unwrap().into()];
        args.extend(runs.iter().map(|r| format!("{r}={}", f.path(r).display())));
        mjgrasp(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let mixed = report("report-mixed", &["all", "none"]);
    assert_eq!(status(&mixed), Some(1), "{}", stderr(&mixed));
    assert!(stderr(&mixed).contains("model none: nothing evaluated (1 objects failed): left out"), "{}", stderr(&mixed));
    assert!(!std::fs::read_to_string(f.path("report-mixed/table.md")).unwrap().contains("| none"), "no 0 % row");
    let nothing_reported = report("report-none", &["none"]);
    assert_eq!(status(&nothing_reported), Some(2));
    assert!(stderr(&nothing_reported).ends_with("mjgrasp: error: no model run evaluated any object: nothing to report\n"), "{}", stderr(&nothing_reported));

    // `prepare` and `hulls` count their failures the same way.
    let cache = f.path("cache");
    let prepare = mjgrasp(&["prepare", "--cache", cache.to_str().unwrap(), "--decomposition", "vhacd", "--vhacd-resolution", "64", &bx, &broken]);
    assert_eq!(status(&prepare), Some(1), "{}", stderr(&prepare));
    let hulls = mjgrasp(&[
        "hulls",
        "--out",
        f.path("hulls").to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
        "--decomposition",
        "vhacd",
        "--vhacd-resolution",
        "64",
        &broken,
    ]);
    assert_eq!(status(&hulls), Some(2), "{}", stderr(&hulls));
    assert!(stderr(&hulls).ends_with("mjgrasp: error: no object was decomposed\n"), "each command says what it did not do: {}", stderr(&hulls));
    assert!(stderr(&none).ends_with("mjgrasp: error: nothing was evaluated\n"), "{}", stderr(&none));
}

#[test]
fn a_gripper_is_never_guessed_and_the_summary_says_why_it_was_chosen() {
    let f = Fixture::new();
    let (spec, yaml) = mjgrasp::demo::write_mesh_only_object(&f.path("mesh-only"), 2, 0).unwrap();
    let text = std::fs::read_to_string(&yaml).unwrap();
    let unnamed = f.write("unnamed.yaml", text.lines().filter(|l| !l.starts_with("gripper:")).collect::<Vec<_>>().join("\n").as_bytes());
    let (spec, yaml) = (spec.to_str().unwrap(), yaml.to_str().unwrap());

    let refused = f.eval("refused", &["--mesh", spec, "--grasps", &unnamed]);
    assert_eq!(status(&refused), Some(2));
    assert!(stderr(&refused).contains("unnamed.yaml: graspgen grasps do not say which gripper they were made for: pass --gripper"), "{}", stderr(&refused));
    assert!(!f.path("refused/grasps.jsonl").exists(), "refused before anything ran");

    let asked = f.eval("asked", &["--mesh", spec, "--grasps", &unnamed, "--gripper", "robotiq-2f-140"]);
    assert_eq!(status(&asked), Some(0), "{}", stderr(&asked));
    assert_eq!(f.summary("asked")["gripper"]["chosen_by"], "requested");

    // The format comes from the extension, the gripper from the file that names it.
    let named = f.eval("named", &["--mesh", spec, "--grasps", yaml]);
    assert_eq!(status(&named), Some(0), "{}", stderr(&named));
    let gripper = &f.summary("named")["gripper"];
    assert!(gripper["name"].as_str().unwrap().starts_with("robotiq-2f-140") && gripper["chosen_by"] == format!("named by {yaml}"), "{gripper}");

    let dataset = f.eval("dataset", &[&f.object("Box_demo_box_1.0")]);
    assert_eq!(status(&dataset), Some(0));
    assert_eq!(f.summary("dataset")["gripper"]["chosen_by"], "the dataset's own grasps (ACRONYM's Franka hand)");
}

#[test]
fn a_changed_protocol_is_custom_in_records_summary_terminal_and_resume() {
    let f = Fixture::new();
    let bx = f.object("Box_demo_box_1.0");
    let mut protocol: serde_json::Value = serde_json::to_value(mjgrasp::protocol::Protocol::preset("lift").unwrap()).unwrap();
    protocol["grip_force"] = 30.0.into();
    let file = f.write("lift-30N.json", &serde_json::to_vec(&protocol).unwrap());
    let custom = f.eval("custom", &["--protocol-file", &file, &bx]);
    assert_eq!(status(&custom), Some(0), "{}", stderr(&custom));
    let summary = f.summary("custom");
    let hash = summary["protocol_id"]["hash"].as_str().unwrap().to_string();
    assert_eq!((summary["protocol_id"]["preset"].as_bool(), hash.len()), (Some(false), 12));
    for record in read_jsonl(&f.path("custom/grasps.jsonl")) {
        assert_eq!((record["protocol"].as_str(), record["protocol_hash"].as_str()), (Some("custom:lift"), Some(hash.as_str())));
    }
    assert!(String::from_utf8_lossy(&custom.stdout).contains(&format!("protocol custom:lift v3 #{hash}")));

    // The preset is not the custom protocol: resuming one over the other is refused.
    let over = f.eval("custom", &[&bx]);
    assert_eq!(status(&over), Some(2));
    assert!(stderr(&over).contains("holds a run with other settings (protocol)"), "{}", stderr(&over));

    // The preset, written out unchanged, is the preset; its records carry no hash.
    let same = f.write("lift.json", &serde_json::to_vec(&mjgrasp::protocol::Protocol::preset("lift").unwrap()).unwrap());
    assert_eq!(status(&f.eval("preset", &["--protocol-file", &same, &bx])), Some(0));
    let record = &read_jsonl(&f.path("preset/grasps.jsonl"))[0];
    assert_eq!((record["protocol"].as_str(), record.get("protocol_hash")), (Some("lift"), None));
}

#[test]
fn a_shard_that_failed_is_said_by_its_status_and_by_the_merge() {
    let f = Fixture::new();
    let (bx, mug, broken) = (f.object("Box_demo_box_1.0"), f.object("Mug_demo_mug_1.0"), f.write("Broken_x_1.0.h5", b"not hdf5"));
    let objects = [bx.as_str(), broken.as_str(), mug.as_str()];
    let whole = f.eval("whole", &objects);
    assert_eq!(status(&whole), Some(1), "{}", stderr(&whole));
    // Shard 0 of 2 holds the box and the mug; shard 1 only the broken object.
    let shard = |i: &str| f.eval(&format!("shard{i}"), &[&["--shard", &format!("{i}/2")][..], &objects].concat());
    assert_eq!(status(&shard("0")), Some(0));
    assert_eq!(status(&shard("1")), Some(2), "nothing evaluated in that shard");
    let (s0, s1, out) = (f.path("shard0"), f.path("shard1"), f.path("merged"));
    let merged = mjgrasp(&["merge", "--out", out.to_str().unwrap(), s0.to_str().unwrap(), s1.to_str().unwrap()]);
    assert_eq!(status(&merged), Some(1), "the merge says an object failed: {}", stderr(&merged));
    assert_eq!(std::fs::read(out.join("grasps.jsonl")).unwrap(), std::fs::read(f.path("whole/grasps.jsonl")).unwrap());
    assert_eq!(f.summary("merged")["errors"], f.summary("whole")["errors"]);
}

#[test]
fn merge_refuses_shards_of_two_protocols() {
    let f = Fixture::new();
    let lift = f.write("lift-30N.json", &{
        let mut p = serde_json::to_value(mjgrasp::protocol::Protocol::preset("lift").unwrap()).unwrap();
        p["grip_force"] = 30.0.into();
        serde_json::to_vec(&p).unwrap()
    });
    assert_eq!(status(&f.eval("s0", &["--shard", "0/2"])), Some(0));
    assert_eq!(status(&f.eval("s1", &["--shard", "1/2", "--protocol-file", &lift])), Some(0));
    let (s0, s1, out) = (f.path("s0"), f.path("s1"), f.path("merged"));
    let mixed = mjgrasp(&["merge", "--out", out.to_str().unwrap(), s0.to_str().unwrap(), s1.to_str().unwrap()]);
    assert_eq!(status(&mixed), Some(2));
    assert!(stderr(&mixed).contains("another run than"), "{}", stderr(&mixed));
}

#[test]
fn an_object_in_millimetres_is_refused_with_the_likely_cause_and_sizes_are_recorded() {
    let f = Fixture::new();
    let mut cube = String::new();
    for (x, y, z) in [(0, 0, 0), (0, 0, 1), (0, 1, 0), (0, 1, 1), (1, 0, 0), (1, 0, 1), (1, 1, 0), (1, 1, 1)] {
        cube += &format!("v {} {} {}\n", 100 * x, 100 * y, 100 * z);
    }
    cube += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
    let mesh = f.write("cube_mm.obj", cube.as_bytes());
    let grasps = f.path("grasps.npy");
    mjgrasp::inputs::grasp_file::write_npy(&grasps, &[Pose::identity()]).unwrap();
    let refused = f.eval("mm", &["--mesh", &mesh, "--grasps", grasps.to_str().unwrap()]);
    assert_eq!(status(&refused), Some(2));
    let e = stderr(&refused);
    assert!(
        e.contains("cube_mm.obj: the object measures 100.000 × 100.000 × 100.000 m")
            && e.contains("is the mesh in millimetres? give the object a scale of 0.001"),
        "{e}"
    );

    // 20 units: millimetres are as likely as centimetres or inches.
    let small = f.write("cube_20.obj", cube.replace("100", "20").as_bytes());
    let e = stderr(&f.eval("small", &["--mesh", &small, "--grasps", grasps.to_str().unwrap()]));
    assert!(e.contains("is the mesh in millimetres, centimetres or inches? give the object a scale of 0.001, 0.01 or 0.0254"), "{e}");

    let spec = f.write("cube.json", br#"{"mesh": "cube_mm.obj", "scale": 0.001, "density": 150}"#);
    let held = f.eval("cube", &["--mesh", &spec, "--grasps", grasps.to_str().unwrap()]);
    assert_eq!(status(&held), Some(0), "{}", stderr(&held));
    let geometry = &f.summary("cube")["objects"][0]["geometry"];
    assert!((geometry["mass_kg"].as_f64().unwrap() - 0.15).abs() < 1e-9, "{geometry}");
    assert_eq!(geometry["extents_m"], serde_json::json!([0.1, 0.1, 0.1]));
}

/// The object's own grasps, as a generated grasp file in the ACRONYM frame.
fn own_grasps(f: &Fixture, object: &str, file: &str, edit: impl Fn(&mut Pose)) -> String {
    let source = mjgrasp::inputs::source::ObjectSource::read(std::path::Path::new(&f.object(object)), &f.dataset, 150.0).unwrap();
    let mut poses = source.grasps;
    poses.iter_mut().for_each(edit);
    let path = f.path(file);
    mjgrasp::inputs::grasp_file::write_npy(&path, &poses).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn a_resume_over_a_changed_input_file_is_refused_naming_it_and_both_hashes() {
    let f = Fixture::new();
    let mug = f.object("Mug_demo_mug_1.0");
    let grasps = own_grasps(&f, "Mug_demo_mug_1.0", "grasps.npy", |_| {});
    let first = f.eval("run", &["--grasps", &grasps, &mug]);
    assert_eq!(status(&first), Some(0), "{}", stderr(&first));
    let hash = mjgrasp::inputs::fingerprint::sha256_file(std::path::Path::new(&grasps)).unwrap();
    let files = f.summary("run")["input_files"].clone();
    let roles: Vec<&str> = files.as_array().unwrap().iter().map(|i| i["role"].as_str().unwrap()).collect();
    assert_eq!(roles, ["object", "mesh", "grasps"], "{files}");
    assert_eq!(files[2]["sha256"], hash.as_str());
    let settings: serde_json::Value = serde_json::from_slice(&std::fs::read(f.path("run/run.json")).unwrap()).unwrap();
    assert_eq!(settings["input_files"], files, "run.json keeps what the summary says");

    // A new checkpoint of the model, written over the same file.
    let records = std::fs::read(f.path("run/grasps.jsonl")).unwrap();
    own_grasps(&f, "Mug_demo_mug_1.0", "grasps.npy", |p| p.translation.vector.x += 0.001);
    let changed = mjgrasp::inputs::fingerprint::sha256_file(std::path::Path::new(&grasps)).unwrap();
    let resumed = f.eval("run", &["--grasps", &grasps, &mug]);
    assert_eq!(status(&resumed), Some(2));
    let e = stderr(&resumed);
    assert!(e.contains(&format!("grasps.npy: the grasp file of Mug_demo_mug_1.0 changed since this run began (sha256 {hash} then, {changed} now)")), "{e}");
    assert_eq!(std::fs::read(f.path("run/grasps.jsonl")).unwrap(), records, "the records are left as they were");
}

#[test]
fn a_folder_never_counts_a_grasp_twice() {
    let f = Fixture::new();
    let bx = f.object("Box_demo_box_1.0");
    assert_eq!(status(&f.eval("run", &[&bx])), Some(0));
    let results = f.path("run/grasps.jsonl");
    let text = std::fs::read_to_string(&results).unwrap();
    let first = text.lines().next().unwrap().to_string();
    // Written twice, byte for byte (a writer of an older version): dropped, said, counted once.
    std::fs::write(&results, format!("{text}{first}\n")).unwrap();
    std::fs::remove_file(f.path("run/summary.json")).unwrap();
    let again = f.eval("run", &[&bx]);
    assert_eq!(status(&again), Some(0), "{}", stderr(&again));
    assert!(stderr(&again).contains("grasps.jsonl: 1 repeated record(s) dropped, each byte-identical to its grasp's first (line 3 repeats line 1)"));
    assert_eq!(f.summary("run")["total"]["grasps"], 2);
    // Another result for the same grasp: which one is right cannot be told.
    let other = first.replacen("\"steps\":", "\"steps\":1", 1);
    std::fs::write(&results, format!("{text}{other}\n")).unwrap();
    let refused = f.eval("run", &[&bx]);
    assert_eq!(status(&refused), Some(2));
    assert!(stderr(&refused).contains("grasps.jsonl: line 3 is a second record of object Box_demo_box_1.0 grasp"), "{}", stderr(&refused));
}

#[test]
fn report_computes_differences_only_between_runs_of_the_same_settings() {
    let f = Fixture::new();
    // Labelled, so that label agreement is scored.
    let labels = [("Box_demo_box_1.0", vec![true, false, true]), ("Mug_demo_mug_1.0", vec![true, true, false])];
    let labels = labels.into_iter().map(|(o, l)| (o.to_string(), l)).collect();
    mjgrasp::demo::write_demo_dataset_labelled(&f.dataset, 3, 0, &labels).unwrap();
    let (bx, mug) = (f.object("Box_demo_box_1.0"), f.object("Mug_demo_mug_1.0"));
    assert_eq!(status(&f.eval("lift", &[&bx, &mug])), Some(0));
    assert_eq!(status(&f.eval("acronym", &["--protocol", "acronym", &bx, &mug])), Some(0));
    let report = |out: &str, runs: &[&str], extra: &[&str]| {
        let mut args = vec!["report".to_string(), "--out".into(), f.path(out).to_str().unwrap().into()];
        args.extend(runs.iter().map(|r| format!("{r}={}", f.path(r).display())));
        args.extend(extra.iter().map(|e| e.to_string()));
        let output = mjgrasp(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(status(&output), Some(0), "{}", stderr(&output));
        let json: serde_json::Value = serde_json::from_slice(&std::fs::read(f.path(out).join("table.json")).unwrap()).unwrap();
        (std::fs::read_to_string(f.path(out).join("table.md")).unwrap(), json)
    };
    let (md, json) = report("refused", &["lift", "acronym"], &[]);
    assert!(md.contains("| lift − acronym | – | not computed: the runs differ in protocol (lift v3, acronym v7) |"), "{md}");
    assert_eq!((json["differences"].as_array().unwrap().len(), json["not_computed"].as_array().unwrap().len()), (0, 1));
    let (md, json) = report("allowed", &["lift", "acronym"], &["--allow-different"]);
    assert_eq!(json["differences"].as_array().unwrap().len(), 1);
    assert!(md.lines().next().unwrap().ends_with("differences computed between runs of different protocol (--allow-different)"), "{md}");

    // ACRONYM's grasps are the Franka hand's: another gripper only when forced, and its label
    // agreement is marked as scored against the Franka hand's labels.
    let swapped = f.eval("robotiq", &["--gripper", "robotiq-2f-85", &bx, &mug]);
    assert_eq!(status(&swapped), Some(2));
    assert!(stderr(&swapped).contains("ACRONYM's grasp data is for gripper franka, not robotiq-2f-85: pass --force-gripper"), "{}", stderr(&swapped));
    let forced = f.eval("robotiq", &["--gripper", "robotiq-2f-85", "--force-gripper", &bx, &mug]);
    assert_eq!(status(&forced), Some(0), "{}", stderr(&forced));
    assert_eq!(f.summary("robotiq")["gripper"]["labels_for"], "franka");
    assert!(String::from_utf8_lossy(&forced.stdout).contains("against labels made for franka's grasps (--force-gripper)"));
    let (md, _) = report("grippers", &["lift", "robotiq"], &[]);
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| ")).collect();
    assert!(rows[0].starts_with("| model | protocol | gripper | objects |"), "{md}");
    assert!(rows[2].starts_with("| robotiq | lift v3 | robotiq-2f-85 v1 |") && rows[2].contains("(n=4, franka's labels, not a FleX imitation)"), "{md}");
    assert!(md.contains("not computed: the runs differ in gripper (franka v2, robotiq-2f-85 v1)"), "{md}");
}

#[test]
fn grasps_nowhere_near_the_object_are_refused_with_the_likely_unit_and_poor_ones_are_said() {
    let f = Fixture::new();
    let mug = f.object("Mug_demo_mug_1.0");
    let millimetres = own_grasps(&f, "Mug_demo_mug_1.0", "mm.npy", |p| p.translation.vector *= 1000.0);
    let refused = f.eval("mm", &["--grasps", &millimetres, &mug]);
    assert_eq!(status(&refused), Some(2));
    let e = stderr(&refused);
    assert!(e.contains("mm.npy: the grasps put the fingertips a median") && e.contains("are the grasp translations in millimetres? scaled by 0.001"), "{e}");
    assert_eq!(f.summary("mm")["errors"][0]["object"], "Mug_demo_mug_1.0");

    let beside = own_grasps(&f, "Mug_demo_mug_1.0", "beside.npy", |p| p.translation.vector.x += 0.4);
    let warned = f.eval("beside", &["--grasps", &beside, &mug]);
    assert_eq!(status(&warned), Some(0), "a poor grasp set is evaluated: {}", stderr(&warned));
    assert!(stderr(&warned).contains("beside.npy: 3 of 3 grasps put the fingertips farther from the object than the hand opens"), "{}", stderr(&warned));
    let placement = &f.summary("beside")["objects"][0]["placement"];
    assert!(placement["warning"].as_str().is_some_and(|w| w.contains("a poor grasp set")), "{placement}");

    let own = f.eval("own", &[&mug]);
    assert_eq!(status(&own), Some(0));
    let placement = &f.summary("own")["objects"][0]["placement"];
    assert!(placement["far"] == 0 && placement.get("warning").is_none(), "{placement}");
}

#[test]
fn a_shard_without_objects_says_so_exits_0_and_merges() {
    let f = Fixture::new();
    let (bx, mug) = (f.object("Box_demo_box_1.0"), f.object("Mug_demo_mug_1.0"));
    let shard = |i: usize| f.eval(&format!("shard{i}"), &["--shard", &format!("{i}/3"), &bx, &mug]);
    let empty = shard(2);
    assert_eq!(status(&empty), Some(0), "{}", stderr(&empty));
    assert!(String::from_utf8_lossy(&empty.stdout).contains("shard 2/3 holds no object: the run has fewer objects than shards"));
    let summary = f.summary("shard2");
    assert!(summary["inputs"].as_array().unwrap().is_empty() && summary["errors"].as_array().unwrap().is_empty(), "{summary}");
    assert_eq!((status(&shard(0)), status(&shard(1))), (Some(0), Some(0)));
    let whole = f.eval("whole", &[&bx, &mug]);
    assert_eq!(status(&whole), Some(0));
    let dirs: Vec<String> = (0..3).map(|i| f.path(&format!("shard{i}")).to_str().unwrap().to_string()).collect();
    let out = f.path("merged");
    let merged = mjgrasp(&["merge", "--out", out.to_str().unwrap(), &dirs[0], &dirs[1], &dirs[2]]);
    assert_eq!(status(&merged), Some(0), "{}", stderr(&merged));
    assert_eq!(std::fs::read(out.join("grasps.jsonl")).unwrap(), std::fs::read(f.path("whole/grasps.jsonl")).unwrap());
}
