//! Model comparison end to end on data mjgrasp makes itself: three models of known quality are
//! evaluated from a manifest and reported; `compare` finds exactly the grasps two files differ in.

mod common;

use common::{mjgrasp, read_jsonl, stderr};

fn ok(args: &[&str]) -> String {
    let run = mjgrasp(args);
    assert!(run.status.success(), "mjgrasp {args:?}: {}", stderr(&run));
    String::from_utf8_lossy(&run.stdout).into_owned()
}

#[test]
fn good_noisy_and_random_models_rank_in_that_order() {
    let dir = tempfile::tempdir().unwrap();
    let (data, runs, report) = (dir.path().join("data"), dir.path().join("runs"), dir.path().join("report"));
    let manifest = ok(&["demo", "--out", data.to_str().unwrap(), "--grasps", "40", "--models"]);
    assert_eq!(manifest.lines().count(), 1, "--models prints its manifest alone: {manifest}");
    assert!(data.join("mesh-only/canister.json").is_file(), "--models writes the mesh-only object too");
    ok(&[
        "eval",
        "--dataset",
        data.to_str().unwrap(),
        "--manifest",
        manifest.trim(),
        "--protocol",
        "lift",
        "--emd-episodes",
        "200",
        "--out",
        runs.to_str().unwrap(),
        "--quiet",
    ]);
    let printed = ok(&["report", "--runs", runs.to_str().unwrap(), "--out", report.to_str().unwrap()]);
    assert!(printed.contains("| good |"), "{printed}");

    let table: serde_json::Value = serde_json::from_slice(&std::fs::read(report.join("table.json")).unwrap()).unwrap();
    let row = |model: &str| table["models"].as_array().unwrap().iter().find(|r| r["model"] == model).unwrap().clone();
    let (good, noisy, random) = (row("good"), row("noisy"), row("random"));
    let f = |r: &serde_json::Value, key: &str| if key == "success" { r[key]["rate"].as_f64().unwrap() } else { r[key].as_f64().unwrap() };
    eprintln!(
        "success {:.2} > {:.2} > {:.2}; EMD {:.3} < {:.3} < {:.3}",
        f(&good, "success"),
        f(&noisy, "success"),
        f(&random, "success"),
        f(&good, "emd_mean"),
        f(&noisy, "emd_mean"),
        f(&random, "emd_mean")
    );
    assert!(f(&good, "success") > f(&noisy, "success") && f(&noisy, "success") > f(&random, "success"));
    assert!(f(&good, "emd_mean") < f(&noisy, "emd_mean") && f(&noisy, "emd_mean") < f(&random, "emd_mean"));
    for r in [&good, &noisy, &random] {
        assert!(f(r, "emd_dataset_mean") > 0.0);
    }

    // Every row has its n and interval; every pair of models its difference with a bootstrap interval.
    for r in [&good, &noisy, &random] {
        let success = &r["success"];
        assert!(
            success["n"].as_u64().unwrap() > 0 && success["low"].as_f64().unwrap() <= f(r, "success") && f(r, "success") <= success["high"].as_f64().unwrap(),
            "{r}"
        );
    }
    let good_random = table["differences"].as_array().unwrap().iter().find(|d| d["a"] == "good" && d["b"] == "random").expect("good − random").clone();
    assert!(good_random["low"].as_f64().unwrap() > 0.0, "good beats random beyond the interval: {good_random}");
    assert!(table["caption"].as_str().unwrap().contains("protocol lift v3 · seed 0"), "{}", table["caption"]);
    assert!(printed.contains("| good | lift v3 |") && printed.contains("% ["), "{printed}");
    // lift does not imitate a labelling test (the rows that score against labels say so:
    // tests/acronym_dev.rs).
    assert!([&good, &noisy, &random].iter().all(|r| r["imitates_labels"] == false), "{good}");

    let tex = std::fs::read_to_string(report.join("table.tex")).unwrap();
    assert!(tex.contains("\\toprule") && tex.contains("good &"), "{tex}");
    let csv = std::fs::read_to_string(report.join("table.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    for plot in ["emd", "success_by_class"] {
        let png = std::fs::read(report.join(format!("{plot}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000, "{plot}.png");
        let svg = std::fs::read_to_string(report.join(format!("{plot}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("good"), "{plot}.svg");
        let pdf = std::fs::read(report.join(format!("{plot}.pdf"))).unwrap();
        assert!(pdf.starts_with(b"%PDF-") && pdf.len() > 5_000, "{plot}.pdf");
    }
}

#[test]
fn compare_lists_exactly_the_grasps_that_differ() {
    let dir = tempfile::tempdir().unwrap();
    let data = common::demo_dataset(dir.path(), 8);
    let a = dir.path().join("a");
    ok(&["eval", "--dataset", data.to_str().unwrap(), "--out", a.to_str().unwrap(), "--quiet"]);
    // B: A with three known verdicts flipped, written as another engine would (fewer fields).
    let records = read_jsonl(&a.join("grasps.jsonl"));
    let flipped = [(0usize, 1usize), (2, 5), (4, 7)];
    let objects: Vec<String> = {
        let mut o: Vec<String> = records.iter().map(|r| r["object"].as_str().unwrap().to_string()).collect();
        o.dedup();
        o
    };
    let b = dir.path().join("other-engine.jsonl");
    let lines: Vec<String> = records
        .iter()
        .map(|r| {
            let key = (r["object"].as_str().unwrap().to_string(), r["grasp_index"].as_u64().unwrap() as usize);
            let flip = flipped.iter().any(|&(o, i)| objects[o] == key.0 && i == key.1);
            let success = r["success"].as_bool().unwrap() != flip;
            serde_json::json!({"object": key.0, "grasp_index": key.1, "success": success, "failed_stage": if success { None } else { Some("dropped") }})
                .to_string()
        })
        .collect();
    std::fs::write(&b, lines.join("\n") + "\n").unwrap();

    let json = dir.path().join("comparison.json");
    let printed = ok(&["compare", a.to_str().unwrap(), b.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    assert!(printed.contains("40 grasps in both") && printed.contains("3 disagreements"), "{printed}");
    let comparison: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let mut listed: Vec<(String, u64)> = comparison["disagreements"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| (d["object"].as_str().unwrap().to_string(), d["grasp_index"].as_u64().unwrap()))
        .collect();
    listed.sort();
    let mut expected: Vec<(String, u64)> = flipped.iter().map(|&(o, i)| (objects[o].clone(), i as u64)).collect();
    expected.sort();
    assert_eq!(listed, expected);
    let accuracy = comparison["agreement"]["accuracy"].as_f64().unwrap();
    assert!((accuracy - 37.0 / 40.0).abs() < 1e-12);
    let kappa = comparison["cohen_kappa"].as_f64().unwrap();
    assert!(kappa > 0.0 && kappa < 1.0, "κ {kappa}");
}
