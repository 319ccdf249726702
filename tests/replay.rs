//! `mjgrasp replay`: a recorded trial simulated again ends as its record says, and its
//! trajectory is an animated glTF binary that a glTF reader opens — object, hand and fingers
//! moving through every stage; a record that the replay does not reproduce is an error.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{acronym_root, demo_dataset, mjgrasp, read_jsonl, stderr};

const QUICK: [&str; 4] = ["--decomposition", "vhacd", "--vhacd-resolution", "64"];

/// Replays `grasp` of `object` from `run` into `out`; returns the status and stdout.
fn replay(run: &Path, object: &Path, grasp: u64, out: &Path, cache: &Path) -> (Option<i32>, String, String) {
    let grasp = grasp.to_string();
    let args = ["replay", run.to_str().unwrap(), object.to_str().unwrap(), &grasp, "--out", out.to_str().unwrap(), "--cache", cache.to_str().unwrap()];
    let done = mjgrasp(&args);
    (done.status.code(), String::from_utf8_lossy(&done.stdout).into_owned(), stderr(&done))
}

/// Up to `per_stage` records of each failed stage and of successes, in record order.
fn across_stages(records: &[serde_json::Value], per_stage: usize) -> Vec<serde_json::Value> {
    let mut taken: BTreeMap<String, usize> = BTreeMap::new();
    records
        .iter()
        .filter(|r| {
            let stage = r["failed_stage"].as_str().unwrap_or("held").to_string();
            let n = taken.entry(stage).or_default();
            *n += 1;
            *n <= per_stage
        })
        .cloned()
        .collect()
}

fn check_glb(path: &Path, record: &serde_json::Value) {
    let bytes = std::fs::read(path).unwrap();
    let gltf = gltf::Gltf::from_slice(&bytes).expect("a glTF binary");
    let names: Vec<&str> = gltf.nodes().filter_map(|n| n.name()).collect();
    for part in ["object", "hand", "finger_left", "finger_right"] {
        assert!(names.contains(&part), "{names:?}");
    }
    let animation = gltf.animations().next().expect("one animation");
    assert_eq!(animation.channels().count(), 8, "translation and rotation of four parts");
    let scene = gltf.default_scene().expect("a scene");
    let extras: serde_json::Value = serde_json::from_str(scene.extras().as_ref().expect("extras").get()).unwrap();
    let replayed = &extras["mjgrasp"];
    assert_eq!((&replayed["success"], &replayed["failed_stage"]), (&record["success"], &record["failed_stage"]));
    let stages: Vec<&str> = replayed["stages"].as_array().unwrap().iter().map(|s| s["stage"].as_str().unwrap()).collect();
    assert_eq!((stages.first(), stages.last()), (Some(&"start"), Some(&"end")), "{stages:?}");
    if record["failed_stage"] != "start_penetration" {
        assert!(stages.contains(&"close"), "a trial that starts closes: {stages:?}");
    }
}

#[test]
fn replays_end_as_their_records_and_write_an_animated_glb() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 6);
    let (run, cache) = (dir.path().join("run"), dir.path().join("cache"));
    let eval = mjgrasp(
        &[&["eval", "--quiet", "--dataset", dataset.to_str().unwrap(), "--out", run.to_str().unwrap(), "--cache", cache.to_str().unwrap()][..], &QUICK]
            .concat(),
    );
    assert_eq!(eval.status.code(), Some(0), "{}", stderr(&eval));
    let records = read_jsonl(&run.join("grasps.jsonl"));
    let chosen = across_stages(&records, 2);
    assert!(chosen.iter().any(|r| r["success"] == true) && chosen.iter().any(|r| r["success"] == false), "successes and failures");
    for record in &chosen {
        let object = dataset.join("grasps").join(format!("{}.h5", record["object"].as_str().unwrap()));
        let grasp = record["grasp_index"].as_u64().unwrap();
        let out = dir.path().join(format!("{}-{grasp}.glb", record["object"].as_str().unwrap()));
        let (status, stdout, err) = replay(&run, &object, grasp, &out, &cache);
        assert_eq!(status, Some(0), "{err}");
        assert!(stdout.contains("as recorded"), "{stdout}");
        check_glb(&out, record);
    }

    // A record the simulation does not reproduce is refused, naming both verdicts.
    let first = &records[0];
    let mut lines: Vec<String> = std::fs::read_to_string(run.join("grasps.jsonl")).unwrap().lines().map(String::from).collect();
    let mut tampered = first.clone();
    tampered["success"] = (!first["success"].as_bool().unwrap()).into();
    tampered["failed_stage"] = if first["success"] == true { "lift".into() } else { serde_json::Value::Null };
    lines[0] = serde_json::to_string(&tampered).unwrap();
    std::fs::write(run.join("grasps.jsonl"), lines.join("\n") + "\n").unwrap();
    let object = dataset.join("grasps").join(format!("{}.h5", first["object"].as_str().unwrap()));
    let (status, _, err) = replay(&run, &object, first["grasp_index"].as_u64().unwrap(), &dir.path().join("x.glb"), &cache);
    assert_eq!(status, Some(2), "{err}");
    assert!(err.contains("the replay ended") && err.contains("but the record says"), "{err}");

    // A grasp the run has no record of: the error lists the ones it has.
    let mut held: Vec<u64> = records.iter().filter(|r| r["object"] == first["object"]).map(|r| r["grasp_index"].as_u64().unwrap()).collect();
    held.sort();
    let absent = held.last().unwrap() + 1000;
    let (status, _, err) = replay(&run, &object, absent, &dir.path().join("y.glb"), &cache);
    assert_eq!(status, Some(2), "{err}");
    let list = held.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
    assert!(err.contains(&format!("no record of grasp {absent} of object")) && err.contains(&format!("this run has grasps {list} of that object")), "{err}");
}

#[test]
fn dev_mug_replays_reproduce_every_failed_stage_of_acronym() {
    let Some(root) = acronym_root() else {
        eprintln!("skipped: no ACRONYM dev set (set MJGRASP_ACRONYM)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mug = root.join("grasps").join(format!("{}.h5", common::MUG));
    let (run, cache) = (dir.path().join("run"), dir.path().join("cache"));
    let eval = mjgrasp(
        &[
            &[
                "eval",
                "--quiet",
                "--protocol",
                "acronym",
                "--sample",
                "40",
                "--out",
                run.to_str().unwrap(),
                "--cache",
                cache.to_str().unwrap(),
                mug.to_str().unwrap(),
            ][..],
            &QUICK,
        ]
        .concat(),
    );
    assert_eq!(eval.status.code(), Some(0), "{}", stderr(&eval));
    for record in across_stages(&read_jsonl(&run.join("grasps.jsonl")), 1) {
        let grasp = record["grasp_index"].as_u64().unwrap();
        let out = dir.path().join(format!("mug-{grasp}.glb"));
        let (status, _, err) = replay(&run, &mug, grasp, &out, &cache);
        assert_eq!(status, Some(0), "{err}");
        check_glb(&out, &record);
    }
}
