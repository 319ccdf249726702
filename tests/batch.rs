//! Batch runs on the bundled demo objects: determinism across thread counts, resuming, the
//! record schema, and `mjgrasp scene` output that MuJoCo loads.

mod common;

use common::{demo_dataset, mjgrasp, read_jsonl, stderr};

fn eval(dataset: &std::path::Path, out: &std::path::Path, threads: &str, extra: &[&str]) {
    eval_protocol("lift", dataset, out, threads, extra);
}

fn eval_protocol(protocol: &str, dataset: &std::path::Path, out: &std::path::Path, threads: &str, extra: &[&str]) {
    let mut args = vec![
        "eval",
        "--dataset",
        dataset.to_str().unwrap(),
        "--protocol",
        protocol,
        "--threads",
        threads,
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let run = mjgrasp(&args);
    assert!(run.status.success(), "{}", stderr(&run));
}

#[test]
fn one_and_two_threads_give_identical_bytes_and_resume_completes_a_torn_run() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 12);
    let (one, two, torn) = (dir.path().join("t1"), dir.path().join("t2"), dir.path().join("torn"));
    eval(&dataset, &one, "1", &[]);
    eval(&dataset, &two, "2", &[]);
    let a = std::fs::read(one.join("grasps.jsonl")).unwrap();
    let b = std::fs::read(two.join("grasps.jsonl")).unwrap();
    assert_eq!(a, b, "per-grasp results differ between 1 and 2 threads");

    let records = read_jsonl(&one.join("grasps.jsonl"));
    assert_eq!(records.len(), 60);
    assert!(records.iter().any(|r| r["success"] == true), "no demo grasp held");
    for r in &records {
        for key in ["object", "grasp_index", "success", "protocol", "protocol_version", "seed", "mjgrasp_version", "mujoco_version"] {
            assert!(!r[key].is_null(), "record lacks {key}: {r}");
        }
        assert_eq!(r["success"] == true, r["failed_stage"].is_null());
    }

    // A run killed mid-write: half the lines and a torn one. Resuming finishes it identically.
    std::fs::create_dir_all(&torn).unwrap();
    let text = String::from_utf8(a.clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut partial = lines[..25].join("\n");
    partial.push('\n');
    partial.push_str(&lines[25][..40]);
    std::fs::write(torn.join("grasps.jsonl"), partial).unwrap();
    eval(&dataset, &torn, "2", &[]);
    assert_eq!(std::fs::read(torn.join("grasps.jsonl")).unwrap(), a);
    let s1: serde_json::Value = serde_json::from_slice(&std::fs::read(one.join("summary.json")).unwrap()).unwrap();
    let s2: serde_json::Value = serde_json::from_slice(&std::fs::read(torn.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s1["total"], s2["total"]);
    assert_eq!(s1["protocol"]["name"], "lift");
    assert_eq!(s1["seed"], 7);
}

#[test]
fn resuming_with_other_settings_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let out = dir.path().join("out");
    eval(&dataset, &out, "2", &[]);
    let run = mjgrasp(&["eval", "--dataset", dataset.to_str().unwrap(), "--protocol", "acronym", "--seed", "7", "--out", out.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("run.json: this folder holds a run with other settings (protocol)"), "{}", stderr(&run));
    // Settings that records do not carry are caught too.
    let run = mjgrasp(&["eval", "--dataset", dataset.to_str().unwrap(), "--seed", "7", "--sample", "1", "--out", out.to_str().unwrap()]);
    assert!(stderr(&run).contains("other settings (sample)"), "{}", stderr(&run));
    // Without the settings file (an older run), the records still tell.
    std::fs::remove_file(out.join("run.json")).unwrap();
    let run = mjgrasp(&["eval", "--dataset", dataset.to_str().unwrap(), "--protocol", "acronym", "--out", out.to_str().unwrap()]);
    assert!(stderr(&run).contains("holds results of another run"), "{}", stderr(&run));
    // Records of another mjgrasp version (whose results may differ) are not mixed in.
    let records = out.join("grasps.jsonl");
    let text = std::fs::read_to_string(&records).unwrap();
    std::fs::write(&records, text.replace(&format!("\"mjgrasp_version\":\"{}\"", env!("CARGO_PKG_VERSION")), "\"mjgrasp_version\":\"0.0.9\"")).unwrap();
    let _ = std::fs::remove_file(out.join("run.json"));
    let run = mjgrasp(&["eval", "--dataset", dataset.to_str().unwrap(), "--seed", "7", "--out", out.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("mjgrasp 0.0.9"), "{}", stderr(&run));
}

#[test]
fn exported_scene_loads_in_mujoco() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 3);
    let out = dir.path().join("scene");
    let h5 = dataset.join("grasps/Mug_demo_mug_1.0.h5");
    let run = mjgrasp(&["scene", h5.to_str().unwrap(), "--grasp", "2", "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let model = mujoco_rs::prelude::MjModel::from_xml(out.join("scene.xml")).expect("MuJoCo loads the exported scene");
    // Hand + two fingers + object + mocap target + world.
    assert_eq!(model.ffi().nbody, 6);
    let out_of_range = mjgrasp(&["scene", h5.to_str().unwrap(), "--grasp", "99", "--out", out.to_str().unwrap()]);
    assert!(stderr(&out_of_range).contains("grasp 99 does not exist"));
}

#[test]
fn full_protocol_perturbs_and_analyses_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 4);
    let (one, two) = (dir.path().join("t1"), dir.path().join("t2"));
    eval_protocol("full", &dataset, &one, "1", &[]);
    eval_protocol("full", &dataset, &two, "2", &[]);
    let a = std::fs::read(one.join("grasps.jsonl")).unwrap();
    assert_eq!(a, std::fs::read(two.join("grasps.jsonl")).unwrap(), "perturbations or analytics depend on threads");
    let records = read_jsonl(&one.join("grasps.jsonl"));
    assert!(records.iter().any(|r| r["robust"] == true), "no demo grasp survived the perturbations");
    for r in &records {
        assert_eq!(r["protocol"], "full");
        assert_eq!(r["robust"].is_boolean(), r["success"] == true, "robustness runs exactly after successes: {r}");
        if r["success"] == true {
            let q = &r["quality"];
            assert!(q["contacts"].as_u64().unwrap() >= 2, "a held grasp has contacts: {q}");
            assert!(q["sigma_min"].as_f64().unwrap().is_finite());
        }
    }
}

#[test]
fn records_are_the_same_cold_and_warm_and_timings_are_kept_apart() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 6);
    let cache = dir.path().join("cache");
    let (cold, warm) = (dir.path().join("cold"), dir.path().join("warm"));
    let flags = ["--cache", cache.to_str().unwrap(), "--decomposition", "vhacd", "--vhacd-resolution", "64"];
    eval(&dataset, &cold, "1", &flags);
    eval(&dataset, &warm, "2", &flags);
    assert_eq!(std::fs::read(cold.join("grasps.jsonl")).unwrap(), std::fs::read(warm.join("grasps.jsonl")).unwrap());
    for (run, threads, cached) in [(&cold, 1, false), (&warm, 2, true)] {
        let rows = read_jsonl(&run.join("timings.jsonl"));
        let grasps: Vec<_> = rows.iter().filter(|r| r["kind"] == "grasp").collect();
        let objects: Vec<_> = rows.iter().filter(|r| r["kind"] == "object").collect();
        assert_eq!((grasps.len(), objects.len()), (30, 5));
        assert!(grasps.iter().all(|g| g["seconds"].as_f64().unwrap() > 0.0 && g["steps"].is_u64()));
        assert!(grasps.iter().any(|g| g["steps"].as_u64().unwrap() > 0));
        assert!(objects.iter().all(|o| o["decomposition_cached"] == cached && o["grasps"] == 6), "{objects:?}");
        let timing = common::summary_without_timing(run);
        assert!(timing["timing"].is_null());
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
        let t = &summary["timing"];
        assert_eq!(t["threads"], threads);
        let utilisation = t["utilisation"].as_f64().unwrap();
        assert!(utilisation > 0.0 && utilisation < 1.5, "{t}");
    }

    // The model on one worker: every measured second, one after another.
    let out = mjgrasp(&["schedule", warm.to_str().unwrap(), "--workers", "1,2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let rows = read_jsonl(&warm.join("timings.jsonl"));
    let measured: f64 = rows
        .iter()
        .map(|r| {
            if r["kind"] == "grasp" {
                r["seconds"].as_f64().unwrap()
            } else {
                ["read_seconds", "decomposition_seconds", "compile_seconds"].iter().map(|k| r[k].as_f64().unwrap()).sum()
            }
        })
        .sum();
    let one = text.lines().find(|l| l.trim_start().starts_with("1 ")).unwrap_or_else(|| panic!("{text}"));
    let wall: f64 = one.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!((wall - measured).abs() < 0.051, "1 worker: {wall} s predicted, {measured} s measured\n{text}");
}
