//! `mjgrasp prepare` and the hull cache it fills: processes racing on one cache decompose each
//! object once and leave only valid entries, a killed owner's decomposition is taken over, `eval`
//! never decomposes what the cache holds, a read-only cache works, a corrupt entry is said and
//! replaced. The demo objects at a coarse resolution keep it quick.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};

use common::{demo_dataset, mjgrasp, read_jsonl, stderr};

const RESOLUTION: &str = "64";

fn prepare(dataset: &Path, cache: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_mjgrasp"));
    command.args([
        "prepare",
        "--dataset",
        dataset.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
        "--threads",
        "1",
        "--decomposition",
        "vhacd",
        "--vhacd-resolution",
        RESOLUTION,
    ]);
    command
}

fn eval_args<'a>(dataset: &'a Path, cache: &'a Path, out: &'a Path) -> Vec<&'a str> {
    vec![
        "eval",
        "--dataset",
        dataset.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--decomposition",
        "vhacd",
        "--vhacd-resolution",
        RESOLUTION,
        "--threads",
        "2",
        "--quiet",
    ]
}

fn eval(dataset: &Path, cache: &Path, out: &Path) -> Output {
    let run = mjgrasp(&eval_args(dataset, cache, out));
    assert!(run.status.success(), "{}", stderr(&run));
    run
}

/// Every file under the cache: (name, contents).
fn cache_files(cache: &Path) -> Vec<(String, serde_json::Value)> {
    let mut files = Vec::new();
    for folder in std::fs::read_dir(cache.join("hulls")).unwrap() {
        for entry in std::fs::read_dir(folder.unwrap().path()).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read(&path).unwrap();
            let json = serde_json::from_slice(&text).unwrap_or_else(|e| panic!("{}: torn or invalid entry: {e}", path.display()));
            files.push((path.file_name().unwrap().to_string_lossy().into_owned(), json));
        }
    }
    files
}

fn decomposition_cached(run: &Path) -> Vec<bool> {
    read_jsonl(&run.join("timings.jsonl")).iter().filter(|r| r["kind"] == "object").map(|r| r["decomposition_cached"].as_bool().unwrap()).collect()
}

#[test]
fn two_prepare_processes_racing_on_one_cache_leave_only_valid_entries() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let cache = dir.path().join("cache");
    // Same objects in the same order: both compute and write every entry at about the same time.
    let racers: Vec<_> = (0..2).map(|_| prepare(&dataset, &cache).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()).collect();
    let (mut computed, mut announced) = (0, 0);
    for racer in racers {
        let out = racer.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("5 objects (0 failed)"), "{text}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("unusable cache entry"), "a racer read a torn entry");
        computed += text.matches(" computed\n").count();
        announced += String::from_utf8_lossy(&out.stderr).matches(": decomposed into ").count();
    }
    assert_eq!(computed, 5, "each object decomposed once by the two processes together");
    assert_eq!(announced, 5, "each decomposition announced with its time by the process that made it");
    let files = cache_files(&cache);
    assert_eq!(files.len(), 5, "one entry per demo object, no temporaries: {:?}", files.iter().map(|f| &f.0).collect::<Vec<_>>());
    for (name, entry) in &files {
        assert!(name.ends_with(".json") && name.len() == 64 + 5, "{name}");
        assert_eq!(entry["format"], "mjgrasp.hulls/3");
        assert!(!entry["hulls"]["hulls"].as_array().unwrap().is_empty());
        assert!(entry["error"]["excess"]["p95_mm"].is_number(), "the surface error is kept with the parts: {entry}");
    }
    let again = prepare(&dataset, &cache).output().unwrap();
    assert_eq!(String::from_utf8_lossy(&again.stdout).matches(" cached\n").count(), 5);
    let quiet = prepare(&dataset, &dir.path().join("quiet-cache")).arg("--quiet").output().unwrap();
    assert_eq!(String::from_utf8_lossy(&quiet.stdout).matches(" computed\n").count(), 5);
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains("decompos"), "--quiet: {}", String::from_utf8_lossy(&quiet.stderr));

    // eval finds everything in the cache and gives what a run without it gives.
    let (warm, cold) = (dir.path().join("warm"), dir.path().join("cold"));
    eval(&dataset, &cache, &warm);
    assert_eq!(decomposition_cached(&warm), [true; 5]);
    eval(&dataset, &dir.path().join("empty-cache"), &cold);
    assert_eq!(decomposition_cached(&cold), [false; 5]);
    assert_eq!(std::fs::read(warm.join("grasps.jsonl")).unwrap(), std::fs::read(cold.join("grasps.jsonl")).unwrap());
}

/// Runs `mjgrasp args` with `cache` read-only: a read-only bind mount when we are root (root
/// ignores permissions), the folder's write permission removed otherwise.
fn with_read_only_cache(cache: &Path, args: &[&str]) -> Output {
    let binary = env!("CARGO_BIN_EXE_mjgrasp");
    // SAFETY: geteuid only reads the process's credentials.
    if unsafe { libc::geteuid() } == 0 {
        let script = r#"mount --bind "$1" "$1" && mount -o remount,bind,ro "$1" && shift && exec "$@""#;
        let out = Command::new("unshare").args(["--mount", "sh", "-c", script, "sh", cache.to_str().unwrap(), binary]).args(args).output().unwrap();
        assert!(!stderr(&out).contains("mount:"), "cannot make a read-only mount: {}", stderr(&out));
        out
    } else {
        let set = |mode| Command::new("chmod").args(["-R", mode, cache.to_str().unwrap()]).status().unwrap();
        set("a-w");
        let out = Command::new(binary).args(args).output().unwrap();
        set("u+w");
        out
    }
}

#[test]
fn a_read_only_cache_is_read_and_an_empty_one_is_said_and_bypassed() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let (cache, empty) = (dir.path().join("cache"), dir.path().join("empty"));
    assert!(prepare(&dataset, &cache).status().unwrap().success());
    std::fs::create_dir_all(&empty).unwrap();
    let reference = dir.path().join("reference");
    eval(&dataset, &dir.path().join("writable"), &reference);

    let (warm, cold) = (dir.path().join("warm"), dir.path().join("cold"));
    let out = with_read_only_cache(&cache, &eval_args(&dataset, &cache, &warm));
    assert!(out.status.success() && !stderr(&out).contains("warning"), "{}", stderr(&out));
    assert_eq!(decomposition_cached(&warm), [true; 5]);
    let out = with_read_only_cache(&empty, &eval_args(&dataset, &empty, &cold));
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stderr(&out).matches("cannot be written").count(), 1, "said once: {}", stderr(&out));
    assert!(stderr(&out).contains(empty.to_str().unwrap()), "{}", stderr(&out));
    for run in [&warm, &cold] {
        assert_eq!(std::fs::read(run.join("grasps.jsonl")).unwrap(), std::fs::read(reference.join("grasps.jsonl")).unwrap());
    }
}

#[test]
fn a_corrupt_cache_entry_is_said_and_decomposed_again() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let cache = dir.path().join("cache");
    let box_h5 = dataset.join("grasps/Box_demo_box_1.0.h5");
    let mut command = prepare(&dataset, &cache);
    assert!(command.arg(&box_h5).status().unwrap().success());
    let (name, _) = cache_files(&cache).pop().unwrap();
    let entry = cache.join("hulls").join(&name[..2]).join(&name);
    let good = std::fs::read(&entry).unwrap();
    std::fs::write(&entry, &good[..good.len() / 2]).unwrap();
    let out = prepare(&dataset, &cache).arg(&box_h5).output().unwrap();
    assert!(stderr(&out).contains(&format!("{}: unusable cache entry", entry.display())), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("computed"));
    assert_eq!(std::fs::read(&entry).unwrap(), good, "the entry is rewritten whole");
}

/// `prepare` of the demo bowl with CoACD (a second or more: long enough to be caught holding its lock).
fn prepare_bowl_with_coacd(dataset: &Path, cache: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_mjgrasp"));
    let bowl = dataset.join("grasps/Bowl_demo_bowl_1.0.h5");
    command.args(["prepare", "--cache", cache.to_str().unwrap(), "--decomposition", "coacd", "--coacd-preprocess-resolution", "40"]);
    command.args(["--coacd-mcts-iterations", "80", bowl.to_str().unwrap()]).stdout(Stdio::piped()).stderr(Stdio::piped());
    command
}

/// Waits until a lock file under `cache` names `pid` (its owner holds it from then on).
fn wait_for_lock(cache: &Path, pid: u32) {
    for _ in 0..400 {
        let locks = std::fs::read_dir(cache.join("locks")).into_iter().flatten().flatten();
        if locks.into_iter().any(|e| std::fs::read_to_string(e.path()).is_ok_and(|t| t.trim() == pid.to_string())) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    panic!("process {pid} never took a lock under {}", cache.display());
}

#[test]
fn a_process_waits_for_another_decomposing_the_same_entry_and_takes_over_from_a_killed_one() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);

    // Waiting: the second process reads what the first computed.
    let cache = dir.path().join("cache");
    let owner = prepare_bowl_with_coacd(&dataset, &cache).spawn().unwrap();
    let owner_pid = owner.id();
    wait_for_lock(&cache, owner_pid);
    let waiter = prepare_bowl_with_coacd(&dataset, &cache).output().unwrap();
    let owner = owner.wait_with_output().unwrap();
    assert!(owner.status.success() && waiter.status.success(), "{}", String::from_utf8_lossy(&waiter.stderr));
    assert!(String::from_utf8_lossy(&owner.stdout).contains(" computed\n"));
    assert!(
        String::from_utf8_lossy(&waiter.stderr).contains(&format!("process {owner_pid} is decomposing it into the cache; waiting for it")),
        "{}",
        String::from_utf8_lossy(&waiter.stderr)
    );
    assert!(String::from_utf8_lossy(&waiter.stdout).contains(" cached\n"), "decomposed once: {}", String::from_utf8_lossy(&waiter.stdout));

    // A killed owner: its lock dies with it, and the next process decomposes at once.
    let cache = dir.path().join("cache-killed");
    let mut owner = prepare_bowl_with_coacd(&dataset, &cache).spawn().unwrap();
    wait_for_lock(&cache, owner.id());
    owner.kill().unwrap();
    owner.wait().unwrap();
    let started = std::time::Instant::now();
    let next = prepare_bowl_with_coacd(&dataset, &cache).output().unwrap();
    assert!(next.status.success(), "{}", String::from_utf8_lossy(&next.stderr));
    assert!(String::from_utf8_lossy(&next.stdout).contains(" computed\n"), "{}", String::from_utf8_lossy(&next.stdout));
    assert!(!String::from_utf8_lossy(&next.stderr).contains("waiting"), "a dead owner is not waited for");
    eprintln!("took over a killed owner's decomposition and finished in {:.1} s", started.elapsed().as_secs_f64());
}
