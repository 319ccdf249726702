//! `mjgrasp compare A B`: two runs grasp by grasp — two engines, two protocols or versions, or
//! another engine's verdicts (JSONL or CSV: only `object`, `grasp_index`, `success` and optionally
//! `failed_stage` are needed). It states what differs between the runs and refuses runs of
//! different geometry or grippers unless asked, because a disagreement between them says nothing
//! about the engines. Agreement comes with intervals over objects, per class, per object and per
//! failed stage, and against the dataset's labels where the grasps carry them (the three-way table).

pub mod sides;

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write;
use std::path::PathBuf;

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use crate::report::agreement::{Agreement, Confusion};
use crate::report::stats::{AgreementFigures, Estimate, Resampled, cohen_kappa};
pub use sides::{ReadSide, Side, Source, Verdict, read_side};

/// One way the two runs differ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    /// `engine`, `protocol`, `gripper`, `seed` or `geometry`.
    pub what: String,
    pub a: String,
    pub b: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disagreement {
    pub object: String,
    pub grasp_index: usize,
    #[serde(default)]
    pub class: Option<String>,
    pub a_success: bool,
    pub a_stage: Option<String>,
    #[serde(default)]
    pub a_reason: Option<String>,
    pub b_success: bool,
    pub b_stage: Option<String>,
    #[serde(default)]
    pub b_reason: Option<String>,
    /// The dataset's label, when the grasp carries one.
    #[serde(default)]
    pub label: Option<bool>,
}

/// Agreement over a group of grasps (a class, an object).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupAgreement {
    pub name: String,
    /// An object's class.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub class: Option<String>,
    pub confusion: Confusion,
    pub figures: AgreementFigures,
}

/// How often A's outcome (held, or the stage it lost the object at) met B's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutcomePair {
    pub a: String,
    pub b: String,
    pub grasps: u64,
}

/// The two runs against the dataset's labels, on the labelled grasps both evaluated.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ThreeWay {
    pub labelled: u64,
    /// Both runs and the label agree.
    pub all_agree: u64,
    /// The runs agree and the label differs: a question for the label or the geometry.
    pub runs_agree_label_differs: u64,
    /// The runs split and A sides with the label: an artefact of B (or of A's luck).
    pub split_a_matches_label: u64,
    pub split_b_matches_label: u64,
    /// Per class, the same four counts.
    pub by_class: Vec<ThreeWayRow>,
    pub a_vs_label: Option<AgreementFigures>,
    pub b_vs_label: Option<AgreementFigures>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ThreeWayRow {
    pub class: String,
    pub labelled: u64,
    pub all_agree: u64,
    pub runs_agree_label_differs: u64,
    pub split_a_matches_label: u64,
    pub split_b_matches_label: u64,
}

impl ThreeWayRow {
    fn add(&mut self, a: bool, b: bool, label: bool) {
        self.labelled += 1;
        match (a == b, a == label) {
            (true, true) => self.all_agree += 1,
            (true, false) => self.runs_agree_label_differs += 1,
            (false, true) => self.split_a_matches_label += 1,
            (false, false) => self.split_b_matches_label += 1,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    pub a: PathBuf,
    pub b: PathBuf,
    /// What each side is: source, engines, protocols, seeds, gripper, label coverage.
    #[serde(default)]
    pub a_side: Side,
    #[serde(default)]
    pub b_side: Side,
    /// How the two runs differ (engine, protocol, gripper, seed, geometry by the parts' hash).
    #[serde(default)]
    pub differences: Vec<Difference>,
    /// What the comparison could not check, or was told to accept.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Grasps in both.
    pub matched: u64,
    pub only_in_a: u64,
    pub only_in_b: u64,
    /// B's verdicts taken as the reference: a true positive = success in both.
    pub confusion: Confusion,
    /// Share of matched grasps with the same verdict, and balanced accuracy of A against B.
    pub agreement: Option<Agreement>,
    /// Cohen's κ; null when chance agreement is 1 (one verdict everywhere in both).
    pub cohen_kappa: Option<f64>,
    /// Accuracy, balanced accuracy and κ with 95 % intervals over objects.
    #[serde(default)]
    pub figures: Option<AgreementFigures>,
    #[serde(default)]
    pub by_class: Vec<GroupAgreement>,
    /// Intervals over each object's grasps.
    #[serde(default)]
    pub by_object: Vec<GroupAgreement>,
    /// Every pair of outcomes, most frequent first: where each run lost the object.
    #[serde(default)]
    pub by_outcome: Vec<OutcomePair>,
    /// Against the labels, when grasps carry them.
    #[serde(default)]
    pub three_way: Option<ThreeWay>,
    pub disagreements: Vec<Disagreement>,
}

/// What a comparison may accept.
#[derive(Debug, Clone, Copy, Default)]
pub struct CompareOptions {
    /// Compare runs of different geometry or grippers.
    pub allow_different: bool,
}

/// Compares two runs (folders, records files or verdict files).
pub fn compare(a: &std::path::Path, b: &std::path::Path, options: CompareOptions) -> Result<Comparison> {
    compare_sides(&read_side(a)?, &read_side(b)?, options)
}

pub fn compare_sides(a: &ReadSide, b: &ReadSide, options: CompareOptions) -> Result<Comparison> {
    let by_key: HashMap<(&str, usize), &Verdict> = a.verdicts.iter().map(|v| ((v.object.as_str(), v.grasp_index), v)).collect();
    let pairs: Vec<(&Verdict, &Verdict)> = b.verdicts.iter().filter_map(|y| by_key.get(&(y.object.as_str(), y.grasp_index)).map(|x| (*x, y))).collect();
    if pairs.is_empty() {
        bail!("{} and {} have no grasp in common (object, grasp_index)", a.path.display(), b.path.display());
    }
    let objects: Vec<&str> = {
        let mut o: Vec<&str> = pairs.iter().map(|(x, _)| x.object.as_str()).collect();
        o.sort_unstable();
        o.dedup();
        o
    };
    let (differences, mut notes, refusal) = differences(&a.side, &b.side, &objects);
    if let Some(refusal) = refusal {
        if !options.allow_different {
            bail!(
                "{} and {}: {refusal}, so a disagreement would not be the engines' alone; pass --allow-different to compare them anyway",
                a.path.display(),
                b.path.display()
            );
        }
        notes.push(format!("{refusal}: compared as asked (--allow-different)"));
    }
    let matched = pairs.len() as u64;
    let mut confusion = Confusion::default();
    pairs.iter().for_each(|(x, y)| confusion.add(x.success, y.success));
    let class_of = |x: &Verdict, y: &Verdict| x.class.clone().or_else(|| y.class.clone()).unwrap_or_else(|| "unknown".into());
    let mut per_object: BTreeMap<&str, (String, Vec<Confusion>)> = BTreeMap::new();
    for (x, y) in &pairs {
        let entry = per_object.entry(x.object.as_str()).or_insert_with(|| (class_of(x, y), Vec::new()));
        let mut one = Confusion::default();
        one.add(x.success, y.success);
        entry.1.push(one);
    }
    let pooled = |grasps: &[Confusion]| {
        let mut c = Confusion::default();
        grasps.iter().for_each(|g| c.merge(g));
        c
    };
    let by_object: Vec<GroupAgreement> =
        per_object.iter().map(|(object, (class, grasps))| group(object, Some(class.clone()), pooled(grasps), grasps, Resampled::Grasps)).collect();
    let mut per_class: BTreeMap<&str, Vec<Confusion>> = BTreeMap::new();
    for o in &by_object {
        per_class.entry(o.class.as_deref().unwrap_or("unknown")).or_default().push(o.confusion);
    }
    let by_class = per_class.iter().map(|(class, objects)| group(class, None, pooled(objects), objects, Resampled::Objects)).collect();
    let object_units: Vec<Confusion> = by_object.iter().map(|o| o.confusion).collect();
    let disagreements = pairs
        .iter()
        .filter(|(x, y)| x.success != y.success)
        .map(|(x, y)| Disagreement {
            object: x.object.clone(),
            grasp_index: x.grasp_index,
            class: x.class.clone().or_else(|| y.class.clone()),
            a_success: x.success,
            a_stage: x.failed_stage.clone(),
            a_reason: x.reason.clone(),
            b_success: y.success,
            b_stage: y.failed_stage.clone(),
            b_reason: y.reason.clone(),
            label: x.label.or(y.label),
        })
        .collect::<Vec<_>>();
    let mut disagreements = disagreements;
    disagreements.sort_by(|x, y| (&x.object, x.grasp_index).cmp(&(&y.object, y.grasp_index)));
    Ok(Comparison {
        a: a.path.clone(),
        b: b.path.clone(),
        a_side: a.side.clone(),
        b_side: b.side.clone(),
        differences,
        notes,
        matched,
        only_in_a: a.verdicts.len() as u64 - matched,
        only_in_b: b.verdicts.len() as u64 - matched,
        agreement: confusion.agreement(),
        cohen_kappa: cohen_kappa(&confusion),
        confusion,
        figures: AgreementFigures::of(&object_units, Resampled::Objects),
        by_class,
        by_object,
        by_outcome: outcome_pairs(&pairs),
        three_way: three_way(&pairs, class_of),
        disagreements,
    })
}

fn group(name: &str, class: Option<String>, confusion: Confusion, units: &[Confusion], resampled: Resampled) -> GroupAgreement {
    let figures = AgreementFigures::of(units, resampled).expect("a group has grasps");
    GroupAgreement { name: name.to_string(), class, confusion, figures }
}

/// The ways the sides differ, notes on what could not be checked, and why the comparison means
/// nothing if it does not (different geometry or grippers).
fn differences(a: &Side, b: &Side, objects: &[&str]) -> (Vec<Difference>, Vec<String>, Option<String>) {
    let mut differences = Vec::new();
    let mut notes = Vec::new();
    let stated = |list: &[String]| if list.is_empty() { "not stated".to_string() } else { list.join(", ") };
    let mut differ = |what: &str, x: String, y: String| {
        if x != y {
            differences.push(Difference { what: what.into(), a: x, b: y });
        }
    };
    differ("engine", stated(&a.engines), stated(&b.engines));
    differ("protocol", stated(&a.protocols), stated(&b.protocols));
    let seeds = |s: &Side| stated(&s.seeds.iter().map(u64::to_string).collect::<Vec<_>>());
    differ("seed", seeds(a), seeds(b));
    let gripper = |s: &Side| s.gripper.clone().unwrap_or_else(|| "not stated".into());
    differ("gripper", gripper(a), gripper(b));
    let stated_one = |value: &Option<String>| value.clone().unwrap_or_else(|| "not stated".into());
    differ("decomposition", stated_one(&a.decomposition), stated_one(&b.decomposition));
    differ("mjgrasp", stated_one(&a.mjgrasp_version), stated_one(&b.mjgrasp_version));
    let mut refusals = Vec::new();
    let mut refuse_if_stated_and_different = |what: &str, x: Option<&String>, y: Option<&String>| {
        if let (Some(x), Some(y)) = (x, y)
            && x != y
        {
            refusals.push(format!("they ran different {what} ({x}, {y})"));
        }
    };
    refuse_if_stated_and_different("grippers", a.gripper.as_ref(), b.gripper.as_ref());
    let one = |list: &[String]| (list.len() == 1).then(|| list[0].clone());
    refuse_if_stated_and_different("protocols", one(&a.protocols).filter(|p| p != "unnamed").as_ref(), one(&b.protocols).filter(|p| p != "unnamed").as_ref());
    refuse_if_stated_and_different("decomposition settings", a.decomposition.as_ref(), b.decomposition.as_ref());
    refuse_if_stated_and_different("mjgrasp versions", a.mjgrasp_version.as_ref(), b.mjgrasp_version.as_ref());
    // Two engines are what a comparison is for; two MuJoCo versions are not.
    let mujoco = |s: &Side| one(&s.engines).filter(|e| e.starts_with("mujoco "));
    refuse_if_stated_and_different("MuJoCo versions", mujoco(a).as_ref(), mujoco(b).as_ref());
    if a.protocols.len() > 1 || b.protocols.len() > 1 {
        refusals.push(format!("a side mixes protocols ({}; {})", a.protocols.join(", "), b.protocols.join(", ")));
    }
    let hashed: Vec<&str> = objects.iter().copied().filter(|o| a.parts.contains_key(*o) && b.parts.contains_key(*o)).collect();
    let changed: Vec<&str> = hashed.iter().copied().filter(|o| a.parts[*o] != b.parts[*o]).collect();
    if !changed.is_empty() {
        let names = changed.iter().take(3).copied().collect::<Vec<_>>().join(", ");
        let more = if changed.len() > 3 { format!(" and {} more", changed.len() - 3) } else { String::new() };
        differences.push(Difference {
            what: "geometry".into(),
            a: format!("{} objects' parts", hashed.len()),
            b: format!("{} of them differ: {names}{more}", changed.len()),
        });
        refusals.push(format!("the convex parts of {} of {} objects differ ({names}{more})", changed.len(), hashed.len()));
    }
    if hashed.len() < objects.len() {
        let side = if a.parts.is_empty() && b.parts.is_empty() {
            "neither side states"
        } else if a.parts.is_empty() || !objects.iter().all(|o| a.parts.contains_key(*o)) {
            "A does not state"
        } else {
            "B does not state"
        };
        notes.push(format!(
            "geometry not checked for {} of {} objects: {side} its parts (only an mjgrasp run folder does; an external engine \
             should rebuild them from `mjgrasp export-scene`)",
            objects.len() - hashed.len(),
            objects.len()
        ));
    }
    let refusal = (!refusals.is_empty()).then(|| refusals.join("; "));
    (differences, notes, refusal)
}

fn outcome_pairs(pairs: &[(&Verdict, &Verdict)]) -> Vec<OutcomePair> {
    let mut counts: BTreeMap<(&str, &str), u64> = BTreeMap::new();
    for (x, y) in pairs {
        *counts.entry((x.outcome(), y.outcome())).or_default() += 1;
    }
    let mut list: Vec<OutcomePair> = counts.into_iter().map(|((a, b), grasps)| OutcomePair { a: a.into(), b: b.into(), grasps }).collect();
    list.sort_by(|x, y| y.grasps.cmp(&x.grasps).then_with(|| (&x.a, &x.b).cmp(&(&y.a, &y.b))));
    list
}

fn three_way(pairs: &[(&Verdict, &Verdict)], class_of: impl Fn(&Verdict, &Verdict) -> String) -> Option<ThreeWay> {
    let mut total = ThreeWayRow::default();
    let mut classes: BTreeMap<String, ThreeWayRow> = BTreeMap::new();
    let mut against: [BTreeMap<&str, Confusion>; 2] = Default::default();
    for (x, y) in pairs {
        let Some(label) = x.label.or(y.label) else { continue };
        total.add(x.success, y.success, label);
        let row = classes.entry(class_of(x, y)).or_insert_with_key(|class| ThreeWayRow { class: class.clone(), ..Default::default() });
        row.add(x.success, y.success, label);
        against[0].entry(x.object.as_str()).or_default().add(x.success, label);
        against[1].entry(x.object.as_str()).or_default().add(y.success, label);
    }
    if total.labelled == 0 {
        return None;
    }
    let [a_vs, b_vs] = against.map(|objects| AgreementFigures::of(&objects.into_values().collect::<Vec<_>>(), Resampled::Objects));
    Some(ThreeWay {
        labelled: total.labelled,
        all_agree: total.all_agree,
        runs_agree_label_differs: total.runs_agree_label_differs,
        split_a_matches_label: total.split_a_matches_label,
        split_b_matches_label: total.split_b_matches_label,
        by_class: classes.into_values().collect(),
        a_vs_label: a_vs,
        b_vs_label: b_vs,
    })
}

/// `0.912 [0.880, 0.940]`, or `-`.
pub fn estimate(e: Option<&Estimate>) -> String {
    match e {
        Some(Estimate { value, interval: Some([low, high]) }) => format!("{value:.3} [{low:.3}, {high:.3}]"),
        Some(Estimate { value, interval: None }) => format!("{value:.3}"),
        None => "-".into(),
    }
}

impl Comparison {
    /// A few lines for the terminal, with the first `list` disagreements.
    pub fn human(&self, list: usize) -> String {
        let mut out = String::new();
        let c = &self.confusion;
        let _ = writeln!(out, "A: {} ({})\nB: {} ({})", self.a.display(), self.a_side.human(), self.b.display(), self.b_side.human());
        for d in &self.differences {
            let _ = writeln!(out, "differs: {}: A {} · B {}", d.what, d.a, d.b);
        }
        for note in &self.notes {
            let _ = writeln!(out, "note: {note}");
        }
        let _ = writeln!(out, "{} grasps in both ({} only in A, {} only in B)", self.matched, self.only_in_a, self.only_in_b);
        let _ = writeln!(out, "             B success  B failure");
        let _ = writeln!(out, "A success    {:>9}  {:>9}", c.true_positive, c.false_positive);
        let _ = writeln!(out, "A failure    {:>9}  {:>9}", c.false_negative, c.true_negative);
        let accuracy = self.agreement.map_or("-".into(), |a| format!("{:.3}", a.accuracy));
        let kappa = self.cohen_kappa.map_or("-".into(), |k| format!("{k:.3}"));
        let _ = writeln!(out, "agreement {accuracy} · Cohen's κ {kappa} · {} disagreements", self.disagreements.len());
        if let Some(f) = &self.figures {
            let _ = writeln!(
                out,
                "95 % intervals over {} objects: agreement {} · balanced accuracy {} · κ {}",
                f.units,
                estimate(Some(&f.accuracy)),
                estimate(f.balanced_accuracy.as_ref()),
                estimate(f.cohen_kappa.as_ref())
            );
        }
        if self.by_class.len() > 1 {
            for g in &self.by_class {
                let _ = writeln!(
                    out,
                    "  {:<16} {:>6} grasps  agreement {}  κ {}",
                    g.name,
                    g.figures.grasps,
                    estimate(Some(&g.figures.accuracy)),
                    estimate(g.figures.cohen_kappa.as_ref())
                );
            }
        }
        if let Some(t) = &self.three_way {
            let _ = writeln!(
                out,
                "against the labels ({} grasps): all agree {} · runs agree, label differs {} · runs split: A sides with the label {}, B {}",
                t.labelled, t.all_agree, t.runs_agree_label_differs, t.split_a_matches_label, t.split_b_matches_label
            );
            let bal = |f: &Option<AgreementFigures>| estimate(f.as_ref().and_then(|f| f.balanced_accuracy.as_ref()));
            let _ = writeln!(
                out,
                "  balanced accuracy against the labels: A {} · B {}; of A's {} disagreements with the labels, {} are runs' splits",
                bal(&t.a_vs_label),
                bal(&t.b_vs_label),
                t.runs_agree_label_differs + t.split_b_matches_label,
                t.split_b_matches_label
            );
        }
        let split: Vec<String> = self.by_outcome.iter().filter(|p| p.a != p.b).take(5).map(|p| format!("A {} / B {}: {}", p.a, p.b, p.grasps)).collect();
        if !split.is_empty() {
            let _ = writeln!(out, "where the outcomes differ most: {}", split.join(" · "));
        }
        for d in self.disagreements.iter().take(list) {
            let verdict = |ok: bool, stage: &Option<String>| if ok { "success".to_string() } else { format!("failed at {}", stage.as_deref().unwrap_or("?")) };
            let _ = writeln!(out, "  {} #{}: A {}, B {}", d.object, d.grasp_index, verdict(d.a_success, &d.a_stage), verdict(d.b_success, &d.b_stage));
        }
        if self.disagreements.len() > list {
            let _ = writeln!(out, "  … {} more (--json for all)", self.disagreements.len() - list);
        }
        out
    }
}
