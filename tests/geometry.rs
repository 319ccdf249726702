//! Collision geometry: parts written with `mjgrasp hulls` and read back with `--hulls` give the
//! records of decomposing; bad part files are named; CoACD runs through its C library in a child
//! process, and a library that aborts costs each object, never the run; plane cuts cover the
//! surface; a cold open mesh announces its slow stages.

mod common;

use std::path::Path;
use std::process::Command;

use common::{acronym_root, demo_dataset, mjgrasp, read_jsonl, stderr};

fn eval(dataset: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    eval_ending(dataset, out, extra, 0)
}

/// Runs `eval`, checks its exit status (2: nothing evaluated) and returns the summary.
fn eval_ending(dataset: &Path, out: &Path, extra: &[&str], status: i32) -> serde_json::Value {
    let mut args = vec!["eval", "--dataset", dataset.to_str().unwrap(), "--threads", "2", "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let run = mjgrasp(&args);
    assert_eq!(run.status.code(), Some(status), "{}", stderr(&run));
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn parts_written_and_read_back_give_the_records_of_decomposing() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 4);
    let cache = dir.path().join("cache");
    let settings = ["--decomposition", "vhacd", "--vhacd-resolution", "64", "--cache", cache.to_str().unwrap()];
    let decomposed = dir.path().join("decomposed");
    let summary = eval(&dataset, &decomposed, &settings);

    let parts = dir.path().join("parts");
    let objects: Vec<String> = std::fs::read_dir(dataset.join("grasps")).unwrap().map(|e| e.unwrap().path().to_str().unwrap().to_string()).collect();
    let mut args = vec!["hulls", "--out", parts.to_str().unwrap()];
    args.extend_from_slice(&settings);
    args.extend(objects.iter().map(String::as_str));
    let run = mjgrasp(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    let index: serde_json::Value = serde_json::from_slice(&std::fs::read(parts.join("Mug_demo_mug_1.0/hulls.json")).unwrap()).unwrap();
    assert_eq!(index["decomposition"]["backend"], "vhacd");
    assert_eq!(index["decomposition"]["resolution"], 64);
    assert!(index["error"]["excess"]["p95_mm"].is_number() && index["parts"].as_array().unwrap().len() > 1, "{index}");

    let given = dir.path().join("given");
    let given_summary = eval(&dataset, &given, &["--hulls", parts.to_str().unwrap()]);
    assert_eq!(std::fs::read(decomposed.join("grasps.jsonl")).unwrap(), std::fs::read(given.join("grasps.jsonl")).unwrap());
    assert_eq!(given_summary["decomposition"]["backend"], "given");
    for (a, b) in summary["objects"].as_array().unwrap().iter().zip(given_summary["objects"].as_array().unwrap()) {
        let (mut a, mut b) = (a["geometry"].clone(), b["geometry"].clone());
        assert_eq!((a["parts_from"].take(), b["parts_from"].take()), ("vhacd".into(), "given".into()));
        assert_eq!(a, b, "the given parts measure as the computed ones");
    }
}

#[test]
fn bad_part_files_fail_their_object_by_name_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let parts = dir.path().join("parts");
    let box_parts = parts.join("Box_demo_box_1.0");
    std::fs::create_dir_all(&box_parts).unwrap();
    std::fs::write(box_parts.join("a.obj"), "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0.05 0.05 0\n").unwrap();
    let cylinder_parts = parts.join("Cylinder_demo_cylinder_1.0");
    std::fs::create_dir_all(&cylinder_parts).unwrap();
    std::fs::write(cylinder_parts.join("hulls.json"), "{\"parts\": 3}").unwrap();
    let summary = eval_ending(&dataset, &dir.path().join("out"), &["--hulls", parts.to_str().unwrap()], 2);
    let errors: Vec<String> = summary["errors"].as_array().unwrap().iter().map(|e| e["error"].as_str().unwrap().to_string()).collect();
    assert_eq!(errors.len(), 5, "{errors:?}");
    assert!(errors.iter().any(|e| e.contains("Box_demo_box_1.0/a.obj: the part is flat")), "{errors:?}");
    assert!(errors.iter().any(|e| e.contains("Cylinder_demo_cylinder_1.0/hulls.json: not a hull index")), "{errors:?}");
    assert!(errors.iter().any(|e| e.contains("Mug_demo_mug_1.0: no parts for this object")), "{errors:?}");
    let conflicting = mjgrasp(&[
        "eval",
        "--dataset",
        dataset.to_str().unwrap(),
        "--out",
        dir.path().join("x").to_str().unwrap(),
        "--hulls",
        parts.to_str().unwrap(),
        "--vhacd-resolution",
        "64",
    ]);
    assert!(stderr(&conflicting).contains("--hulls uses given parts: it takes no decomposition options"), "{}", stderr(&conflicting));
    let ignored = mjgrasp(&[
        "eval",
        "--dataset",
        dataset.to_str().unwrap(),
        "--out",
        dir.path().join("y").to_str().unwrap(),
        "--decomposition",
        "vhacd",
        "--coacd-threshold",
        "0.1",
    ]);
    assert!(stderr(&ignored).contains("--coacd-* options need --decomposition coacd or auto"), "{}", stderr(&ignored));
}

#[test]
fn coacd_decomposes_through_its_library_in_a_child_process() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 3);
    let bottle = dataset.join("grasps/Bottle_demo_bottle_1.0.h5");
    let summary =
        eval(&dataset, &dir.path().join("out"), &["--decomposition", "coacd", "--cache", dir.path().join("cache").to_str().unwrap(), bottle.to_str().unwrap()]);
    assert_eq!(summary["decomposition"]["backend"], "coacd");
    assert_eq!(summary["decomposition"]["threshold"], 0.05);
    let geometry = &summary["objects"][0]["geometry"];
    assert!(geometry["hull_count"].as_u64().unwrap() >= 1, "{geometry}");
    let error = &geometry["surface_error"];
    assert!(error["excess"]["p95_mm"].as_f64().unwrap() < 5.0 && error["missing"]["p95_mm"].as_f64().unwrap() < 1.0, "{error}");
    assert_eq!(read_jsonl(&dir.path().join("out/grasps.jsonl")).len(), 3);
}

#[test]
fn a_coacd_library_that_aborts_costs_each_object_not_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    // A stand-in for lib_coacd.so whose CoACD_run aborts, as C++ does on an internal error.
    let source = dir.path().join("abort.c");
    std::fs::write(
        &source,
        "#include <stdlib.h>\n#include <stdio.h>\nvoid CoACD_setLogLevel(const char *l) {}\nvoid CoACD_freeMeshArray(void) {}\n\
        void CoACD_run(void) { fprintf(stderr, \"terminate called: bad cut\\n\"); abort(); }\n",
    )
    .unwrap();
    let library = dir.path().join("lib_abort.so");
    let built = Command::new("gcc").args(["-shared", "-fPIC", "-o", library.to_str().unwrap(), source.to_str().unwrap()]).status().expect("gcc runs");
    assert!(built.success());
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_mjgrasp"))
        .args(["eval", "--dataset", dataset.to_str().unwrap(), "--decomposition", "coacd", "--threads", "2", "--quiet", "--out", out.to_str().unwrap()])
        .args(["--cache", dir.path().join("cache").to_str().unwrap()])
        .env("MJGRASP_COACD_LIB", &library)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2), "the run ends normally, nothing evaluated: {}", stderr(&run));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let errors = summary["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 5);
    for e in errors {
        let text = e["error"].as_str().unwrap();
        assert!(text.contains("meshes/") && text.contains(".obj: convex decomposition failed"), "names the mesh: {text}");
        assert!(text.contains("died from signal 6 (SIGABRT") && text.contains("terminate called: bad cut"), "{text}");
    }
    // A missing library is the machine's problem, not the mesh's: it is not kept in the cache.
    let bottle = dataset.join("grasps/Bottle_demo_bottle_1.0.h5");
    let prepare = |library: &Path| {
        Command::new(env!("CARGO_BIN_EXE_mjgrasp"))
            .args(["prepare", "--decomposition", "coacd", "--coacd-resolution", "500", "--cache", dir.path().join("cache").to_str().unwrap()])
            .arg(&bottle)
            .env("MJGRASP_COACD_LIB", library)
            .output()
            .unwrap()
    };
    let missing = prepare(&dir.path().join("no-such-lib.so"));
    assert!(stderr(&missing).contains("no-such-lib.so is missing"), "{}", stderr(&missing));
    let fetched = prepare(&mjgrasp::geometry::decomposition::coacd::library_path());
    assert!(fetched.status.success(), "the next run decomposes: {}", stderr(&fetched));
}

#[test]
fn auto_keeps_vhacd_parts_within_the_error_target_and_takes_coacd_for_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let (bottle, bowl) = (dataset.join("grasps/Bottle_demo_bottle_1.0.h5"), dataset.join("grasps/Bowl_demo_bowl_1.0.h5"));
    let summary = eval(
        &dataset,
        &dir.path().join("out"),
        &[
            "--decomposition",
            "auto",
            "--excess-target-mm",
            "1",
            "--vhacd-resolution",
            "64",
            "--coacd-preprocess-resolution",
            "30",
            "--coacd-mcts-iterations",
            "30",
            "--coacd-resolution",
            "500",
            "--cache",
            dir.path().join("cache").to_str().unwrap(),
            bottle.to_str().unwrap(),
            bowl.to_str().unwrap(),
        ],
    );
    assert_eq!(summary["decomposition"]["backend"], "auto");
    let objects = summary["objects"].as_array().unwrap();
    let excess = |o: &serde_json::Value| o["geometry"]["surface_error"]["excess"]["p95_mm"].as_f64().unwrap();
    assert_eq!(objects[0]["geometry"]["parts_from"], "vhacd", "{}", objects[0]["geometry"]);
    assert!(excess(&objects[0]) <= 1.0);
    assert_eq!(objects[1]["geometry"]["parts_from"], "coacd", "the bowl's V-HACD parts stick out: {}", objects[1]["geometry"]);
    let refused = mjgrasp(&[
        "eval",
        "--dataset",
        dataset.to_str().unwrap(),
        "--out",
        dir.path().join("x").to_str().unwrap(),
        "--decomposition",
        "coacd",
        "--excess-target-mm",
        "2",
    ]);
    assert!(stderr(&refused).contains("--excess-target-mm needs --decomposition auto"), "{}", stderr(&refused));
}

#[test]
fn the_default_plane_cuts_hug_the_bowl_closer_than_v_hacd_and_miss_none_of_it() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let bowl = dataset.join("grasps/Bowl_demo_bowl_1.0.h5");
    let geometry = |name: &str, flags: &[&str]| {
        let cache = dir.path().join("cache");
        let summary = eval(&dataset, &dir.path().join(name), &[flags, &["--cache", cache.to_str().unwrap(), bowl.to_str().unwrap()]].concat());
        (summary["decomposition"].clone(), summary["objects"][0]["geometry"].clone())
    };
    let (_, vhacd) = geometry("vhacd", &["--decomposition", "vhacd"]);
    let (settings, cuts) = geometry("cuts", &["--max-hulls", "40"]);
    let recorded = (settings["backend"].as_str(), settings["tolerance_mm"].as_f64(), settings["max_excess_mm"].as_f64(), settings["max_hulls"].as_u64());
    assert_eq!(recorded, (Some("cuts"), Some(1.0), Some(3.0), Some(40)));
    let error = |g: &serde_json::Value, way: &str, at: &str| g["surface_error"][way][at].as_f64().unwrap();
    assert!(error(&cuts, "excess", "p95_mm") < error(&vhacd, "excess", "p95_mm"), "cuts {cuts}, V-HACD {vhacd}");
    assert!(error(&cuts, "missing", "max_mm") < 1e-6, "{cuts}");
    assert!(cuts["hull_count"].as_u64().unwrap() <= 40, "{cuts}");
}

#[test]
fn the_cuts_of_a_real_bowl_on_half_their_budget_miss_none_of_it() {
    let Some(root) = acronym_root() else {
        eprintln!("skipped: no ACRONYM dev set (set MJGRASP_ACRONYM)");
        return;
    };
    // 0.6's cuts missed up to 8.8 mm of this bowl at 32 parts: the hull of a thin curved piece dropped points.
    let name = "Bowl_38af522494d535151f6a5b0146bf3030_0.006110386860678404";
    let dir = tempfile::tempdir().unwrap();
    let (bowl, cache, out) = (root.join(format!("grasps/{name}.h5")), dir.path().join("cache"), dir.path().join("parts"));
    let run = mjgrasp(&["hulls", "--max-hulls", "32", "--cache", cache.to_str().unwrap(), "--out", out.to_str().unwrap(), bowl.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let index: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join(name).join("hulls.json")).unwrap()).unwrap();
    assert_eq!(index["parts"].as_array().unwrap().len(), 32, "{index}");
    assert!(index["error"]["missing"]["max_mm"].as_f64().unwrap() < 1e-6, "{}", index["error"]);
}

/// The decomposition workers of a process, by their command line.
fn workers_of(parent: u32) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            // Field 4 of stat, after the parenthesised name, is the parent's pid.
            let ppid = stat.rsplit_once(") ").and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
            String::from_utf8_lossy(&cmdline).contains("decompose-worker") && ppid == Some(parent)
        })
        .collect()
}

#[test]
fn a_killed_run_takes_its_decomposition_workers_along() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 1);
    let bowl = dataset.join("grasps/Bowl_demo_bowl_1.0.h5");
    let mut run = Command::new(env!("CARGO_BIN_EXE_mjgrasp"))
        .args(["prepare", "--decomposition", "coacd", "--threads", "1", "--cache", dir.path().join("cache").to_str().unwrap(), bowl.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let workers = loop {
        let found = workers_of(run.id());
        if !found.is_empty() || started.elapsed().as_secs() > 20 {
            break found;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(workers.len(), 1, "CoACD on the demo bowl runs in one worker");
    run.kill().unwrap(); // SIGKILL: no chance to clean up
    run.wait().unwrap();
    let alive = |pid: u32| std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "));
    let killed = std::time::Instant::now();
    while alive(workers[0]) && killed.elapsed().as_secs() < 5 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(!alive(workers[0]), "the worker outlived its killed parent");
}

#[test]
fn a_cold_open_mesh_announces_its_mass_and_decomposition_with_their_times_and_a_warm_one_is_silent() {
    let dir = tempfile::tempdir().unwrap();
    // A canister with a hole in its wall: not watertight, so its mass is integrated.
    let mut mesh = mjgrasp::demo::shapes::cylinder(0.03, 0.12);
    mesh.triangles.remove(mesh.triangles.len() / 2);
    let mesh_file = dir.path().join("holed.obj");
    mesh.write_obj(&mesh_file).unwrap();
    let grasps = dir.path().join("grasps.json");
    std::fs::write(&grasps, "[[[1,0,0,0],[0,1,0,0],[0,0,1,-0.07],[0,0,0,1]]]").unwrap();
    let run = |cache: &str, out: &str, quiet: bool| {
        let (cache, out) = (dir.path().join(cache), dir.path().join(out));
        let mut args = vec!["eval", "--mesh", mesh_file.to_str().unwrap(), "--grasps", grasps.to_str().unwrap(), "--format", "acronym"];
        args.extend(["--gripper", "franka", "--cache", cache.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        if quiet {
            args.push("--quiet");
        }
        let done = mjgrasp(&args);
        assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
        stderr(&done)
    };
    let cold = run("cache", "cold", false);
    for line in ["holed: mass by winding number (", "holed: mass integrated in ", "holed: decomposing with cuts (", "holed: decomposed into "] {
        assert!(cold.contains(line), "{line:?} missing from:\n{cold}");
    }
    assert!(cold.lines().any(|l| l.contains("decomposed into") && l.ends_with(" s")), "the decomposition's time: {cold}");
    let warm = run("cache", "warm", false);
    assert!(!warm.contains("mass by winding number") && !warm.contains("decomposing with"), "a warm cache has no cold stages: {warm}");
    let quiet = run("other-cache", "quiet", true);
    assert!(!quiet.contains("decomposing with") && !quiet.contains("mass integrated"), "--quiet: {quiet}");
}
