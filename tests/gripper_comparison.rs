//! The same grasp poses judged by the parallel-jaw `robotiq-2f-85` and by MuJoCo Menagerie's
//! 2F-85 with its four-bar linkage (`menagerie-robotiq-2f-85`): antipodal grasps for the 2F-85
//! from the demo's sampler, 100 on each ACRONYM dev object (none fit the demo canister, 90 mm
//! across), evaluated with `acronym` by both; their agreement, κ, and which grasps flip and at what opening. A
//! measurement of the parallel jaws' ±7 mm approximation, not a check: it runs on its own
//! (docs/grippers.md),
//!
//!     cargo test --release --test gripper_comparison -- --ignored --nocapture

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{acronym_root, mjgrasp, read_jsonl, stderr};
use mjgrasp::geometry::mesh::TriMesh;
use mjgrasp::report::compare::{CompareOptions, compare};
use mjgrasp::scene::gripper::{Gripper, Named};
use rand::SeedableRng;

const PER_OBJECT: usize = 100;

/// Writes `PER_OBJECT` sampled 2F-85 grasps of `mesh` as GraspGen YAML; returns its path.
fn sampled_grasps(mesh: &TriMesh, out: &Path, seed: u64) -> std::path::PathBuf {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let poses = mjgrasp::demo::sampler::sample_grasps(mesh, PER_OBJECT, &Gripper::Named(Named::Robotiq2f85), &mut rng);
    std::fs::write(out, mjgrasp::demo::isaac_grasp_yaml(&poses, "robotiq_2f_85")).unwrap();
    out.to_path_buf()
}

#[test]
#[ignore = "a measurement on the dev set (about 10 min on 2 cores): cargo test --release --test gripper_comparison -- --ignored --nocapture"]
fn the_parallel_jaw_2f85_against_menageries_linkage() {
    let root = acronym_root().expect("the ACRONYM dev set");
    let dir = tempfile::tempdir().unwrap();
    // Each object: (object file for eval, its mesh in the object's frame).
    let mut objects: Vec<(std::path::PathBuf, TriMesh)> = Vec::new();
    let mut h5s: Vec<_> = std::fs::read_dir(root.join("grasps")).unwrap().map(|e| e.unwrap().path()).collect();
    h5s.sort();
    for h5 in h5s {
        let loaded = mjgrasp::inputs::object::read_object(&h5, &root, mjgrasp::geometry::mass::ACRONYM_DENSITY, None, 0.0).unwrap();
        objects.push((h5, TriMesh::load(&loaded.source.mesh_path, loaded.source.scale).unwrap()));
    }
    // The demo canister is 90 mm across and 160 mm tall: no 2F-85 grasp fits it.
    let (canister, _) = mjgrasp::demo::write_mesh_only_object(&dir.path().join("demo"), 1, 0).unwrap();
    let canister_mesh = TriMesh::load(&canister.with_extension("stl"), 0.001).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    assert!(mjgrasp::demo::sampler::sample_grasps(&canister_mesh, PER_OBJECT, &Gripper::Named(Named::Robotiq2f85), &mut rng).is_empty());
    let (mut flips, mut totals, mut pooled) = (BTreeMap::<String, usize>::new(), [0usize; 2], [0usize; 4]);
    for (k, (object, mesh)) in objects.iter().enumerate() {
        let yaml = sampled_grasps(mesh, &dir.path().join(format!("{k}.yaml")), k as u64);
        let runs = ["robotiq-2f-85", "menagerie-robotiq-2f-85"].map(|gripper| {
            let out = dir.path().join(format!("{k}-{gripper}"));
            let mut args = vec!["eval", "--grasps", yaml.to_str().unwrap(), "--format", "graspgen", "--gripper", gripper, "--protocol", "acronym"];
            args.extend(["--out", out.to_str().unwrap(), "--quiet", "--threads", "2"]);
            let object = object.to_str().unwrap();
            args.extend(if object.ends_with(".json") { vec!["--mesh", object] } else { vec![object] });
            let run = mjgrasp(&args);
            assert!(run.status.success(), "{}", stderr(&run));
            out
        });
        let records = runs.clone().map(|out| read_jsonl(&out.join("grasps.jsonl")));
        for (a, b) in records[0].iter().zip(&records[1]) {
            assert_eq!(a["grasp_index"], b["grasp_index"]);
            totals[0] += 1;
            if a["success"] != b["success"] {
                totals[1] += 1;
                let side = |r: &serde_json::Value| match r["success"].as_bool() {
                    Some(true) => "held".to_string(),
                    _ => r["failed_stage"].as_str().unwrap_or("?").to_string(),
                };
                let gap = a["measurements"]["closed_gap"]
                    .as_f64()
                    .or(b["measurements"]["closed_gap"].as_f64())
                    .map_or("-".into(), |g| format!("{:.0}", (g * 1e3 / 20.0).floor() * 20.0));
                *flips.entry(format!("parallel {} / menagerie {} / gap {gap}+ mm", side(a), side(b))).or_default() += 1;
            }
        }
        for (a, b) in records[0].iter().zip(&records[1]) {
            let held = |r: &serde_json::Value| r["success"].as_bool() == Some(true);
            pooled[usize::from(held(a)) * 2 + usize::from(held(b))] += 1;
        }
        let c = compare(&runs[0], &runs[1], CompareOptions { allow_different: true }).unwrap();
        let success = |r: &[serde_json::Value]| r.iter().filter(|r| r["success"].as_bool() == Some(true)).count();
        eprintln!(
            "{:<62} n {:>3}  held {:>3} / {:>3}  agreement {:.3}  κ {}",
            object.file_stem().unwrap().to_string_lossy(),
            c.matched,
            success(&records[0]),
            success(&records[1]),
            c.agreement.as_ref().unwrap().accuracy,
            c.cohen_kappa.map_or("-".into(), |k| format!("{k:.3}"))
        );
    }
    // Pooled: [neither, menagerie only, parallel only, both] held.
    let n = pooled.iter().sum::<usize>() as f64;
    let observed = (pooled[0] + pooled[3]) as f64 / n;
    let (pa, pb) = ((pooled[2] + pooled[3]) as f64 / n, (pooled[1] + pooled[3]) as f64 / n);
    let chance = pa * pb + (1.0 - pa) * (1.0 - pb);
    eprintln!(
        "all: {} grasps, {} flip; agreement {observed:.3}, κ {:.3}; held by the parallel jaw {:.1} %, by Menagerie's {:.1} %",
        totals[0],
        totals[1],
        (observed - chance) / (1.0 - chance),
        100.0 * pa,
        100.0 * pb
    );
    for (why, n) in &flips {
        eprintln!("{n:>5}  {why}");
    }
}
