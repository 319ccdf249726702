//! `mjgrasp compare A B`: two result files (or output folders) grasp by grasp — two protocols,
//! two versions, or another engine's results written in the record schema (only `object`,
//! `grasp_index`, `success` and optionally `failed_stage` are read).

use std::collections::HashMap;
use std::fmt::Write;
use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::report::RESULTS_FILE;
use crate::report::agreement::{Agreement, Confusion};

/// The part of a record a comparison needs.
#[derive(Debug, Clone, Deserialize)]
struct Verdict {
    object: String,
    grasp_index: usize,
    success: bool,
    #[serde(default)]
    failed_stage: Option<String>,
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
    read_verdicts(&a, |v| {
        first.insert((v.object.clone(), v.grasp_index), v);
    })?;
    let (mut confusion, mut matched, mut only_in_b, mut disagreements) = (Confusion::default(), 0, 0, Vec::new());
    read_verdicts(&b, |v| match first.remove(&(v.object.clone(), v.grasp_index)) {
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
    })?;
    if matched == 0 {
        bail!("{} and {} have no grasp in common (object, grasp_index)", a.display(), b.display());
    }
    disagreements.sort_by(|x, y| (&x.object, x.grasp_index).cmp(&(&y.object, y.grasp_index)));
    Ok(Comparison {
        only_in_a: first.len() as u64,
        a,
        b,
        matched,
        only_in_b,
        agreement: confusion.agreement(),
        cohen_kappa: cohen_kappa(&confusion),
        confusion,
        disagreements,
    })
}

/// κ = (p_o − p_e) / (1 − p_e), p_e the agreement expected from the two success rates alone.
pub fn cohen_kappa(c: &Confusion) -> Option<f64> {
    let n = c.total() as f64;
    if n == 0.0 {
        return None;
    }
    let observed = (c.true_positive + c.true_negative) as f64 / n;
    let a_yes = (c.true_positive + c.false_positive) as f64 / n;
    let b_yes = (c.true_positive + c.false_negative) as f64 / n;
    let chance = a_yes * b_yes + (1.0 - a_yes) * (1.0 - b_yes);
    (chance < 1.0).then(|| (observed - chance) / (1.0 - chance))
}

impl Comparison {
    /// A few lines for the terminal, with the first `list` disagreements.
    pub fn human(&self, list: usize) -> String {
        let mut out = String::new();
        let c = &self.confusion;
        let _ = writeln!(out, "A: {}\nB: {}", self.a.display(), self.b.display());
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
