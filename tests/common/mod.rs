//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn mjgrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mjgrasp")).args(args).output().expect("mjgrasp runs")
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The ACRONYM dev set: $MJGRASP_ACRONYM, else ../shared/acronym beside the repository. Tests
/// that need it skip without it on a developer's machine; under CI (`CI=true`), where the data
/// is always laid beside the clone, its absence fails them instead of letting them pass unrun.
pub fn acronym_root() -> Option<PathBuf> {
    let root = std::env::var_os("MJGRASP_ACRONYM").map(PathBuf::from).unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/acronym"));
    let found = root.join("grasps").is_dir();
    if !found && std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true but the ACRONYM dev set is not at {} (set MJGRASP_ACRONYM)", root.display());
    }
    found.then_some(root)
}

pub const MUG: &str = "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903";

/// Writes the demo data set with `grasps` grasps per object into `dir`.
pub fn demo_dataset(dir: &Path, grasps: usize) -> PathBuf {
    let root = dir.join("dataset");
    mjgrasp::demo::write_demo_dataset(&root, grasps, 0).expect("demo data set");
    root
}

/// A run's summary without its `timing` block, the one part that differs between equal runs.
pub fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).expect("summary.json")).expect("JSON");
    let timing = summary.as_object_mut().expect("an object").remove("timing");
    assert!(timing.is_some_and(|t| t["wall_seconds"].as_f64().is_some_and(|w| w > 0.0)), "summary without timing");
    summary
}

pub fn read_jsonl(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path).expect("results file").lines().map(|l| serde_json::from_str(l).expect("JSON line")).collect()
}
