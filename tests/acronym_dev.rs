//! On the real ACRONYM dev set (../shared/acronym): labels are read and compared, and every
//! protocol runs end to end on the sample mug. Skipped, loudly, when the data is absent.

mod common;

use common::{MUG, acronym_root, mjgrasp, read_jsonl, stderr};

fn run(protocol: &str, sample: &str) -> Option<(serde_json::Value, Vec<serde_json::Value>)> {
    run_on(MUG, &["--protocol", protocol], sample)
}

/// `eval` on one dev object with `protocol_args` (`--protocol NAME` or `--protocol-file F`).
fn run_on(object: &str, protocol_args: &[&str], sample: &str) -> Option<(serde_json::Value, Vec<serde_json::Value>)> {
    let Some(root) = acronym_root() else {
        eprintln!("skipped: no ACRONYM dev set (set MJGRASP_ACRONYM)");
        return None;
    };
    let out = tempfile::tempdir().unwrap();
    let h5 = root.join("grasps").join(format!("{object}.h5"));
    let (root, out_dir, h5) = (root.to_str().unwrap(), out.path().to_str().unwrap(), h5.to_str().unwrap());
    let mut args = vec!["eval", "--dataset", root, "--sample", sample, "--out", out_dir, "--quiet", h5];
    args.extend_from_slice(protocol_args);
    let result = mjgrasp(&args);
    assert!(result.status.success(), "{}", stderr(&result));
    let summary = serde_json::from_slice(&std::fs::read(out.path().join("summary.json")).unwrap()).unwrap();
    Some((summary, read_jsonl(&out.path().join("grasps.jsonl"))))
}

#[test]
fn acronym_protocol_agrees_with_flex_labels_on_the_mug() {
    let Some((summary, records)) = run("acronym", "60") else { return };
    assert_eq!(records.len(), 60);
    assert!(records.iter().all(|r| r["label"].is_boolean()), "labels missing from records");
    let agreement = &summary["objects"][0]["agreement"];
    let confusion = &agreement["confusion"];
    let total: u64 = ["true_positive", "false_positive", "true_negative", "false_negative"].iter().map(|k| confusion[k].as_u64().unwrap()).sum();
    assert_eq!(total, 60);
    let balanced = agreement["balanced_accuracy"].as_f64().unwrap();
    eprintln!("mug, 60 grasps: balanced accuracy {balanced:.3}");
    // v7 scores 0.974 on this sample, v6 0.923 on 0.7's merged cuts (0.883 on 0.6's), v5 0.923, v4 0.935 (0.881 on the
    // whole mug), v3 0.961, v2 0.935; v1's sharp-edged fingertips 0.868.
    assert!(balanced > 0.85, "balanced accuracy {balanced}");
    let geometry = &summary["objects"][0]["geometry"];
    assert!(geometry["hull_count"].as_u64().unwrap() > 4, "the mug must be decomposed: {geometry}");
}

/// A mug on which `lift` v2's 2 ms step let closed grasps jitter until the mug was thrown out:
/// 15 of these 40 verdicts flipped at 1 ms.
const JITTERY_MUG: &str = "Mug_187859d3c3a2fd23f54e1b6f41fdd78a_0.026361220901560414";

#[test]
fn lift_verdicts_keep_at_half_the_timestep() {
    let mut halved = mjgrasp::protocol::Protocol::preset("lift").unwrap();
    halved.physics.timestep /= 2.0;
    let file = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(file.path(), serde_json::to_vec(&halved).unwrap()).unwrap();
    let Some((_, preset)) = run_on(JITTERY_MUG, &["--protocol", "lift"], "40") else { return };
    let (_, fine) = run_on(JITTERY_MUG, &["--protocol-file", file.path().to_str().unwrap()], "40").unwrap();
    let verdicts = |records: &[serde_json::Value]| -> std::collections::BTreeMap<u64, bool> {
        records.iter().map(|r| (r["grasp_index"].as_u64().unwrap(), r["success"].as_bool().unwrap())).collect()
    };
    let (preset, fine) = (verdicts(&preset), verdicts(&fine));
    assert_eq!((preset.len(), preset.keys().collect::<Vec<_>>()), (40, fine.keys().collect()));
    let flipped = preset.iter().filter(|(grasp, held)| fine[grasp] != **held).count();
    let held = preset.values().filter(|held| **held).count();
    eprintln!("lift on mug 1878, 40 grasps: {held} held, {flipped} verdicts flip at half the timestep");
    // v3 (1 ms): 39 held, none flips; v2 (2 ms): 23 held, 15 flipped.
    assert!(held >= 30 && flipped <= 2, "{held} held, {flipped} flipped");
}

#[test]
fn the_terminal_and_the_report_say_lifts_label_agreement_is_not_a_fidelity_and_acronyms_is() {
    let Some(root) = acronym_root() else { return };
    let h5 = root.join("grasps").join(format!("{MUG}.h5"));
    let runs = tempfile::tempdir().unwrap();
    for (protocol, warned) in [("lift", true), ("acronym", false)] {
        let out = runs.path().join(protocol);
        let args = ["eval", "--dataset", root.to_str().unwrap(), "--sample", "4", "--protocol", protocol, "--out", out.to_str().unwrap(), "--quiet"];
        let done = mjgrasp(&[&args[..], &[h5.to_str().unwrap()]].concat());
        assert!(done.status.success(), "{}", stderr(&done));
        let text = String::from_utf8_lossy(&done.stdout);
        assert!(text.contains("bal.acc."), "{text}");
        // Rates with their interval, agreement with its n and chance levels.
        assert!(text.contains("success [95 % CI]") && text.contains("% ["), "{text}");
        assert!(text.contains("labels, n=4: bal.acc.") && text.contains("(chance 0.5)") && text.contains("κ"), "{text}");
        let said = text.contains(&format!("{protocol} is not a FleX imitation, so this is not its fidelity (--protocol acronym is)"));
        assert_eq!(said, warned, "{protocol}: {text}");
    }
    let report = runs.path().join("report");
    let done = mjgrasp(&["report", "--runs", runs.path().to_str().unwrap(), "--out", report.to_str().unwrap(), "--html", "--replays", "1"]);
    assert!(done.status.success(), "{}", stderr(&done));
    let table = std::fs::read_to_string(report.join("table.md")).unwrap();
    let row = |model: &str| table.lines().find(|l| l.starts_with(&format!("| {model} |"))).unwrap_or_else(|| panic!("{model}: {table}")).to_string();
    assert!(row("lift").contains("(n=4, not a FleX imitation)"), "{table}");
    assert!(row("acronym").contains("(n=4)"), "{table}");
    // The page says it above the objects' agreement columns, naming the protocol that is not one.
    let page = std::fs::read_to_string(report.join("report.html")).unwrap();
    let note = page.split("id=\"agreement-note\">").nth(1).and_then(|rest| rest.split("</p>").next()).expect("the page's agreement note");
    assert!(note.contains("lift is not a FleX imitation") && !note.contains("acronym,"), "{note}");
}

#[test]
fn se3dif_protocol_runs_on_the_mug() {
    let Some((summary, records)) = run("se3dif", "30") else { return };
    assert_eq!(records.len(), 30);
    assert!(records.iter().all(|r| r["steps"] == 703 || r["failed_stage"] == "sim_error"));
    let rate = summary["total"]["success_rate"].as_f64().unwrap();
    eprintln!("se3dif on the mug, 30 grasps: success rate {:.1} %", 100.0 * rate);
    assert!(rate > 0.0, "se3dif held no grasp of the mug");
    assert!(records.iter().all(|r| r["measurements"]["hand_object_distance"].is_number()));
}

#[test]
fn thesis_protocol_gives_table_3_1_numbers_on_the_mug() {
    let Some((summary, records)) = run("thesis", "30") else { return };
    for r in &records {
        let k = r["k"].as_f64().unwrap();
        assert!((0.4..=0.8).contains(&k), "k {k}");
        assert!(r["quality"].is_object(), "se3dif reaches step 700 for every grasp: {r}");
        if r["success"] == true {
            assert!(r["robust"].is_boolean());
            assert!(r["steps"] == 3500 || r["robust_failed_stage"] == "sim_error", "{r}");
        } else {
            assert!(r["robust"].is_null());
        }
    }
    let total = &summary["total"];
    let (robust, closure) = (&total["robustness"], &total["force_closure"]);
    let success = total["success_rate"].as_f64().unwrap();
    eprintln!(
        "thesis on the mug, 30 grasps: success {:.1} %, robust abs {:.1} % rel {:.1} %, FC abs {:.1} % rel {:.1} % (published rule rel {:.1} %)",
        100.0 * success,
        100.0 * robust["absolute"].as_f64().unwrap(),
        100.0 * robust["relative"].as_f64().unwrap(),
        100.0 * closure["absolute"].as_f64().unwrap(),
        100.0 * closure["relative"].as_f64().unwrap(),
        100.0 * closure["published_relative"].as_f64().unwrap()
    );
    // docs/protocol.md's figures for `thesis` on this mug: all 2 000 grasps, and the counts of
    // these 30. A perturbation that does nothing makes robust ≈ success, far outside both.
    let counts = [(total["successes"].as_u64().unwrap(), 22), (robust["robust"].as_u64().unwrap(), 2), (closure["in_closure"].as_u64().unwrap(), 9)];
    for ((count, documented), name) in counts.into_iter().zip(["held", "robust", "in force closure"]) {
        assert!(count.abs_diff(documented) <= 2, "{count} of 30 {name}; docs/protocol.md says {documented}");
    }
    let rates = [
        ("success", success, 0.7035),
        ("robust", robust["absolute"].as_f64().unwrap(), 0.07),
        ("robust of successes", robust["relative"].as_f64().unwrap(), 0.0995),
        ("force closure", closure["absolute"].as_f64().unwrap(), 0.231),
        ("force closure of successes", closure["relative"].as_f64().unwrap(), 0.3284),
        ("published force closure of successes", closure["published_relative"].as_f64().unwrap(), 0.064),
    ];
    for (name, rate, documented) in rates {
        let n = if name.ends_with("of successes") { total["successes"].as_f64().unwrap() } else { 30.0 };
        let (low, high) = wilson(rate, n, 3.29);
        assert!(
            (low..=high).contains(&documented),
            "{name} {rate:.3} on {n} grasps: its 99.9 % interval [{low:.3}, {high:.3}] misses the documented {documented}"
        );
    }
}

/// Wilson score interval of a rate `p` observed on `n` trials, `z` standard errors wide.
fn wilson(p: f64, n: f64, z: f64) -> (f64, f64) {
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    (centre - half, centre + half)
}

/// The closing disturbs the object as FleX's did: our per-grasp closing rotation follows the
/// file's own `object_motion_during_closing_angular` (r = 0.70 on this sample; 0.3–0.7 per dev
/// object, 0.5 pooled, on 100 grasps each).
#[test]
fn closing_rotation_follows_flex_closing_motion() {
    let Some((_, records)) = run("acronym", "60") else { return };
    let h5 = acronym_root().unwrap().join("grasps").join(format!("{MUG}.h5"));
    let file = hdf5_pure::File::open(&h5).unwrap();
    let flex = file.dataset("grasps/qualities/flex/object_motion_during_closing_angular").unwrap().read_f64().unwrap();
    let pairs: Vec<(f64, f64)> =
        records.iter().filter_map(|r| Some((r["measurements"]["closing_rotation"].as_f64()?, flex[r["grasp_index"].as_u64()? as usize]))).collect();
    assert!(pairs.len() > 50, "closing rotation missing: {} of 60 records have it", pairs.len());
    let r = pearson(&pairs);
    eprintln!("mug, 60 grasps: closing rotation vs FleX's, r = {r:.2}");
    assert!(r > 0.4, "closing rotation does not follow FleX's: r = {r}");
}

fn pearson(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len() as f64;
    let (mx, my) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let cov: f64 = pairs.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let (vx, vy): (f64, f64) = (pairs.iter().map(|p| (p.0 - mx).powi(2)).sum(), pairs.iter().map(|p| (p.1 - my).powi(2)).sum());
    cov / (vx * vy).sqrt()
}
