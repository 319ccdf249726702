//! The second engine end to end, on the demo objects: `--engine rapier` records say so and are the
//! same bytes with 1 and 2 threads and after a kill -9 and resume (a second writer on the folder
//! refused meanwhile, the dead one's lock found and passed); a run of one engine does not
//! resume as the other; `compare` states what differs between two runs, refuses other geometry
//! unless asked, and reads another engine's CSV verdicts; `export-scene` writes the trials so that
//! the rapier world rebuilt from the file alone gives `--engine rapier`'s verdicts; a simulation
//! that blows up is a `sim_error` with the engine's own reason (MuJoCo's warnings read by name).

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{demo_dataset, mjgrasp, read_jsonl, stderr};
use mjgrasp::engine::Engine;
use mjgrasp::engine::recording::Recording;
use mjgrasp::export::neutral::{ExportedScene, read_commands};
use mjgrasp::sim::trial::run_trial;

fn eval_args<'a>(dataset: &'a Path, out: &'a Path, engine: &'a str, threads: &'a str) -> Vec<&'a str> {
    vec!["eval", "--dataset", dataset.to_str().unwrap(), "--engine", engine, "--threads", threads, "--seed", "3", "--out", out.to_str().unwrap(), "--quiet"]
}

fn eval(dataset: &Path, out: &Path, engine: &str, threads: &str) {
    let run = mjgrasp(&eval_args(dataset, out, engine, threads));
    assert!(run.status.success(), "{}", stderr(&run));
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn rapier_records_are_the_same_bytes_with_one_and_two_threads_and_after_a_kill_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 6);
    let (one, two, killed) = (dir.path().join("one"), dir.path().join("two"), dir.path().join("killed"));
    eval(&dataset, &one, "rapier", "1");
    eval(&dataset, &two, "rapier", "2");
    let bytes = std::fs::read(one.join("grasps.jsonl")).unwrap();
    assert_eq!(bytes, std::fs::read(two.join("grasps.jsonl")).unwrap(), "rapier records differ between 1 and 2 threads");
    let records = read_jsonl(&one.join("grasps.jsonl"));
    assert_eq!(records.len(), 30);
    assert!(records.iter().all(|r| r["engine"]["name"] == "rapier" && r["engine"]["version"] == mjgrasp::RAPIER_VERSION));
    assert!(records.iter().any(|r| r["success"] == true) && records.iter().any(|r| r["success"] == false), "one verdict everywhere");
    let summary = json(&one.join("summary.json"));
    assert_eq!(summary["engine"]["name"], "rapier");
    assert_eq!(summary["engine"]["rapier"]["friction_combine"], "max");
    assert_eq!(summary["engine"]["rapier"]["values_from"], "protocol");
    assert_eq!(json(&one.join("run.json"))["engine"], "rapier");
    let timings = read_jsonl(&one.join("timings.jsonl"));
    let objects: Vec<&serde_json::Value> = timings.iter().filter(|t| t["kind"] == "object").collect();
    assert!(objects.len() == 5 && objects.iter().all(|t| t["engine"]["name"] == "rapier"), "{objects:?}");

    // A real kill -9 in the middle of the run, then the same command: the same bytes.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mjgrasp")).args(eval_args(&dataset, &killed, "rapier", "1")).spawn().unwrap();
    let started = Instant::now();
    let lines = |p: &PathBuf| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    while lines(&killed.join("grasps.jsonl")) < 8 && started.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    // While it writes, a second writer on the folder is refused at once, naming the first.
    let second = mjgrasp(&eval_args(&dataset, &killed, "rapier", "1"));
    assert_eq!(second.status.code(), Some(2));
    assert!(
        stderr(&second).contains("another mjgrasp is writing to this folder") && stderr(&second).contains(&format!("pid {}", child.id())),
        "{}",
        stderr(&second)
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = lines(&killed.join("grasps.jsonl"));
    assert!((8..30).contains(&kept), "killed after {kept} records");
    let resumed = mjgrasp(&eval_args(&dataset, &killed, "rapier", "2"));
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    assert!(stderr(&resumed).contains("the lock of an earlier writer that ended without releasing it"), "{}", stderr(&resumed));
    assert_eq!(std::fs::read(killed.join("grasps.jsonl")).unwrap(), bytes, "a resumed rapier run differs from an unbroken one");

    // The folder is rapier's: MuJoCo does not resume it.
    let other = mjgrasp(&eval_args(&dataset, &one, "mujoco", "2"));
    assert!(!other.status.success());
    assert!(stderr(&other).contains("other settings (engine)"), "{}", stderr(&other));
}

#[test]
fn compare_across_engines_states_the_differences_refuses_other_geometry_and_reads_csv_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 4);
    let (mujoco, rapier) = (dir.path().join("mujoco"), dir.path().join("rapier"));
    eval(&dataset, &mujoco, "mujoco", "2");
    eval(&dataset, &rapier, "rapier", "2");
    let report = dir.path().join("compare.json");
    let run = mjgrasp(&["compare", mujoco.to_str().unwrap(), rapier.to_str().unwrap(), "--json", report.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let comparison = json(&report);
    let differences: Vec<&str> = comparison["differences"].as_array().unwrap().iter().map(|d| d["what"].as_str().unwrap()).collect();
    assert_eq!(differences, ["engine"], "{comparison}");
    assert_eq!(comparison["matched"], 20);
    assert_eq!(comparison["by_class"].as_array().unwrap().len(), 5);
    assert!(comparison["figures"]["accuracy"]["interval"].is_array());
    assert!(comparison["notes"].as_array().unwrap().is_empty(), "both runs state their geometry: {comparison}");

    // The paper table names the engine of each row.
    let tables = dir.path().join("tables");
    let a = format!("mujoco={}", mujoco.display());
    let b = format!("rapier={}", rapier.display());
    let run = mjgrasp(&["report", &a, &b, "--out", tables.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let table = json(&tables.join("table.json"));
    assert!(table["caption"].as_str().unwrap().contains("engine: per row"), "{}", table["caption"]);
    let markdown = std::fs::read_to_string(tables.join("table.md")).unwrap();
    assert!(
        markdown.contains("| mujoco | lift v3 |") && markdown.contains(&format!("| rapier | lift v3 on rapier {} |", mjgrasp::RAPIER_VERSION)),
        "{markdown}"
    );

    // Another decomposition of one object: the comparison would mix engines and geometry.
    let summary_path = rapier.join("summary.json");
    let mut summary = json(&summary_path);
    summary["objects"][1]["geometry"]["parts_hash"] = "0000000000000000".into();
    std::fs::write(&summary_path, summary.to_string()).unwrap();
    let refused = mjgrasp(&["compare", mujoco.to_str().unwrap(), rapier.to_str().unwrap()]);
    assert!(!refused.status.success());
    let object = summary["objects"][1]["object"].as_str().unwrap();
    assert!(stderr(&refused).contains("convex parts of 1 of 5 objects differ") && stderr(&refused).contains(object), "{}", stderr(&refused));
    assert!(stderr(&refused).contains("--allow-different"), "{}", stderr(&refused));
    let allowed = mjgrasp(&["compare", mujoco.to_str().unwrap(), rapier.to_str().unwrap(), "--allow-different"]);
    assert!(allowed.status.success(), "{}", stderr(&allowed));

    // A user's own engine: 20 verdicts as CSV, three of them flipped against the MuJoCo run.
    let records = read_jsonl(&mujoco.join("grasps.jsonl"));
    let mut csv = String::from("object,grasp_index,success,failed_stage\n");
    for (i, r) in records.iter().enumerate() {
        let success = (r["success"] == true) != [2, 9, 15].contains(&i);
        let stage = if success { "" } else { "lift" };
        csv.push_str(&format!("{},{},{},{stage}\n", r["object"].as_str().unwrap(), r["grasp_index"], success));
    }
    let external = dir.path().join("mine.csv");
    std::fs::write(&external, csv).unwrap();
    let report = dir.path().join("external.json");
    let run = mjgrasp(&["compare", mujoco.to_str().unwrap(), external.to_str().unwrap(), "--json", report.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let comparison = json(&report);
    let listed: Vec<(String, u64)> =
        comparison["disagreements"].as_array().unwrap().iter().map(|d| (d["object"].as_str().unwrap().into(), d["grasp_index"].as_u64().unwrap())).collect();
    let mut expected: Vec<(String, u64)> =
        [2, 9, 15].iter().map(|&i| (records[i]["object"].as_str().unwrap().into(), records[i]["grasp_index"].as_u64().unwrap())).collect();
    expected.sort();
    assert_eq!(listed, expected);
    assert_eq!(comparison["b_side"]["source"], "csv");
    assert!(comparison["notes"][0].as_str().unwrap().contains("geometry not checked"), "{comparison}");

    // A CSV without the success column names the file and what it lacks.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "object,grasp_index,held\nx,1,true\n").unwrap();
    let run = mjgrasp(&["compare", mujoco.to_str().unwrap(), bad.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("bad.csv") && stderr(&run).contains("object, grasp_index and success"), "{}", stderr(&run));
}

#[test]
fn the_rapier_world_rebuilt_from_an_export_gives_the_engines_verdicts_and_commands_replay_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 6);
    let h5 = dataset.join("grasps/Mug_demo_mug_1.0.h5");
    let (run, export) = (dir.path().join("run"), dir.path().join("export"));
    let evaluated = mjgrasp(&["eval", h5.to_str().unwrap(), "--engine", "rapier", "--seed", "3", "--out", run.to_str().unwrap(), "--quiet"]);
    assert!(evaluated.status.success(), "{}", stderr(&evaluated));
    let exported = mjgrasp(&["export-scene", h5.to_str().unwrap(), "--engine", "rapier", "--seed", "3", "--out", export.to_str().unwrap()]);
    assert!(exported.status.success(), "{}", stderr(&exported));
    assert!(export.join("object.obj").is_file() && export.join("object_parts.obj").is_file());

    let scene = ExportedScene::read(&export.join("scene.json")).unwrap();
    assert_eq!(scene.grasps.len(), 6);
    let world = scene.rapier_world().unwrap();
    let records = read_jsonl(&run.join("grasps.jsonl"));
    for grasp in &scene.grasps {
        let record = records.iter().find(|r| r["grasp_index"] == grasp.grasp_index).unwrap();
        let mut engine = world.instance();
        let outcome = run_trial(&mut engine, &scene.protocol, &grasp.hand_start.pose(), grasp.seed, 1_000_000);
        let stage = outcome.failure.as_ref().map(|f| scene.protocol.failure_name(f.at));
        assert_eq!((outcome.success, stage.as_deref()), (record["success"] == true, record["failed_stage"].as_str()), "grasp {}", grasp.grasp_index);

        // The commands, replayed open loop into a fresh world, end where the trial ended.
        let commands = read_commands(&export.join(&grasp.commands)).unwrap();
        assert_eq!(commands.len() as u64, grasp.steps * u64::from(scene.protocol.physics.substeps), "grasp {}", grasp.grasp_index);
        let mut recorded = world.instance();
        let mut recording = Recording::new(&mut recorded);
        run_trial(&mut recording, &scene.protocol, &grasp.hand_start.pose(), grasp.seed, 1_000_000);
        let mut replayed = world.instance();
        replayed.reset(&grasp.hand_start.pose());
        for command in &commands {
            replayed.command(command);
            replayed.step();
        }
        assert_eq!(replayed.object_frame(), recorded.object_frame(), "grasp {}: the open-loop replay drifted", grasp.grasp_index);
    }
}

#[test]
fn a_simulation_that_blows_up_is_a_sim_error_named_by_each_engine() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    // lift with a gravity of 1e30 m/s²: MuJoCo warns of a huge acceleration, rapier's state diverges.
    let printed = mjgrasp(&["protocol", "lift"]);
    let mut protocol: serde_json::Value = serde_json::from_slice(&printed.stdout).unwrap();
    for stage in protocol["stages"].as_array_mut().unwrap() {
        if stage["kind"] == "gravity_on" {
            stage["g"] = 1e30.into();
        }
    }
    let file = dir.path().join("huge-gravity.json");
    std::fs::write(&file, protocol.to_string()).unwrap();
    for (engine, reason) in [("mujoco", "MuJoCo warning: bad qacc (NaN, Inf or huge value) at step "), ("rapier", "diverging: a speed of ")] {
        let out = dir.path().join(engine);
        let args =
            ["eval", "--dataset", dataset.to_str().unwrap(), "--protocol-file", file.to_str().unwrap(), "--engine", engine, "--out", out.to_str().unwrap()];
        let run = mjgrasp(&args);
        assert!(run.status.success(), "{}", stderr(&run));
        let records = read_jsonl(&out.join("grasps.jsonl"));
        let errors: Vec<&str> = records.iter().filter(|r| r["failed_stage"] == "sim_error").map(|r| r["reason"].as_str().unwrap()).collect();
        assert!(!errors.is_empty(), "{engine}: no grasp ended in a sim error: {records:?}");
        assert!(errors.iter().all(|e| e.starts_with(reason)), "{engine}: {errors:?}");
    }
}
