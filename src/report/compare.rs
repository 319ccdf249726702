//! `mjgrasp compare A B`: two result files (or output folders) grasp by grasp — two protocols,
//! two versions, or another engine's results written in the record schema (only `object`,
//! `grasp_index`, `success` and optionally `failed_stage`, `label` and the protocol fields are read).

use std::collections::HashMap;
use std::fmt::Write;
use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::report::RESULTS_FILE;
use crate::report::agreement::{Agreement, Confusion};
use crate::report::stats::cohen_kappa;

/// The part of a record a comparison needs.
#[derive(Debug, Clone, Deserialize)]
struct Verdict {
    object: String,
    grasp_index: usize,
    success: bool,
    #[serde(default)]
    failed_stage: Option<String>,
    #[serde(default)]
    label: Option<bool>,
    #[serde(default)]
    protocol: Option<String>,
    #[serde(default)]
    protocol_version: Option<u32>,
    #[serde(default)]
    protocol_hash: Option<String>,
}

impl Verdict {
    /// `lift v3`, `custom:lift v3 #…`, or `unnamed` for records that do not say.
    fn protocol_label(&self) -> String {
        let Some(name) = &self.protocol else { return "unnamed".into() };
        let version = self.protocol_version.map_or(String::new(), |v| format!(" v{v}"));
        let hash = self.protocol_hash.as_ref().map_or(String::new(), |h| format!(" #{h}"));
        format!("{name}{version}{hash}")
    }
}

/// What one side of a comparison holds: its protocols and how many of its grasps carry a label.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Side {
    pub grasps: u64,
    /// Every protocol its records name, sorted.
    pub protocols: Vec<String>,
    pub labelled: u64,
}

impl Side {
    fn add(&mut self, v: &Verdict) {
        self.grasps += 1;
        self.labelled += u64::from(v.label.is_some());
        let label = v.protocol_label();
        if let Err(at) = self.protocols.binary_search(&label) {
            self.protocols.insert(at, label);
        }
    }

    fn human(&self) -> String {
        format!("protocol {} · {} of {} grasps labelled", self.protocols.join(", "), self.labelled, self.grasps)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disagreement {
    pub object: String,
    pub grasp_index: usize,
    pub a_success: bool,
    pub a_stage: Option<String>,
    pub b_success: bool,
    pub b_stage: Option<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    pub a: PathBuf,
    pub b: PathBuf,
    /// Protocols and label coverage of each side (absent before 0.3).
    #[serde(default)]
    pub a_side: Side,
    #[serde(default)]
    pub b_side: Side,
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
    pub disagreements: Vec<Disagreement>,
}

/// A results file, or an output folder holding one.
fn results_path(path: &Path) -> PathBuf {
    if path.is_dir() { path.join(RESULTS_FILE) } else { path.to_path_buf() }
}

fn read_verdicts(path: &Path, mut each: impl FnMut(Verdict)) -> Result<()> {
    let file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.with_context(|| format!("{}: cannot read", path.display()))?;
        if line.trim().is_empty() {
            continue;
        }
        let verdict: Verdict =
            serde_json::from_str(&line).with_context(|| format!("{}: line {} lacks object, grasp_index or success", path.display(), i + 1))?;
        each(verdict);
    }
    Ok(())
}

pub fn compare(a: &Path, b: &Path) -> Result<Comparison> {
    let (a, b) = (results_path(a), results_path(b));
    let mut first: HashMap<(String, usize), Verdict> = HashMap::new();
    let (mut a_side, mut b_side) = (Side::default(), Side::default());
    read_verdicts(&a, |v| {
        a_side.add(&v);
        first.insert((v.object.clone(), v.grasp_index), v);
    })?;
    let (mut confusion, mut matched, mut only_in_b, mut disagreements) = (Confusion::default(), 0, 0, Vec::new());
    read_verdicts(&b, |v| {
        b_side.add(&v);
        match first.remove(&(v.object.clone(), v.grasp_index)) {
            Some(x) => {
                matched += 1;
                confusion.add(x.success, v.success);
                if x.success != v.success {
                    disagreements.push(Disagreement {
                        object: v.object,
                        grasp_index: v.grasp_index,
                        a_success: x.success,
                        a_stage: x.failed_stage,
                        b_success: v.success,
                        b_stage: v.failed_stage,
                    });
                }
            }
            None => only_in_b += 1,
        }
    })?;
    if matched == 0 {
        bail!("{} and {} have no grasp in common (object, grasp_index)", a.display(), b.display());
    }
    disagreements.sort_by(|x, y| (&x.object, x.grasp_index).cmp(&(&y.object, y.grasp_index)));
    Ok(Comparison {
        only_in_a: first.len() as u64,
        a,
        b,
        a_side,
        b_side,
        matched,
        only_in_b,
        agreement: confusion.agreement(),
        cohen_kappa: cohen_kappa(&confusion),
        confusion,
        disagreements,
    })
}

impl Comparison {
    /// A few lines for the terminal, with the first `list` disagreements.
    pub fn human(&self, list: usize) -> String {
        let mut out = String::new();
        let c = &self.confusion;
        let _ = writeln!(out, "A: {} ({})\nB: {} ({})", self.a.display(), self.a_side.human(), self.b.display(), self.b_side.human());
        let _ = writeln!(out, "{} grasps in both ({} only in A, {} only in B)", self.matched, self.only_in_a, self.only_in_b);
        let _ = writeln!(out, "             B success  B failure");
        let _ = writeln!(out, "A success    {:>9}  {:>9}", c.true_positive, c.false_positive);
        let _ = writeln!(out, "A failure    {:>9}  {:>9}", c.false_negative, c.true_negative);
        let accuracy = self.agreement.map_or("-".into(), |a| format!("{:.3}", a.accuracy));
        let kappa = self.cohen_kappa.map_or("-".into(), |k| format!("{k:.3}"));
        let _ = writeln!(out, "agreement {accuracy} · Cohen's κ {kappa} · {} disagreements", self.disagreements.len());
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
