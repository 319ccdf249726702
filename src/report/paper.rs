//! `mjgrasp report`: the thesis's Table 3.1/3.2 layout, one row per model — success, robust
//! absolute/relative, force closure absolute/relative, EMD — from the models' run folders.
//! Each export format is one [`TableExport`]; `EXPORTS` lists them.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

use crate::report::SUMMARY_FILE;
use crate::report::agreement::Confusion;
use crate::report::stats::{Difference, LabelAgreement, PairedObject, Rate, bootstrap_difference};
use crate::report::summary::{ObjectError, RunSummary};

/// One model's run: a name and its output folder.
#[derive(Debug, Clone)]
pub struct ModelRun {
    pub name: String,
    pub dir: PathBuf,
}

impl ModelRun {
    /// `name=folder`, or a folder named after the model.
    pub fn parse(text: &str) -> ModelRun {
        match text.split_once('=') {
            Some((name, dir)) => ModelRun { name: name.into(), dir: dir.into() },
            None => {
                let dir = PathBuf::from(text);
                let name = dir.file_name().map_or_else(|| text.to_string(), |n| n.to_string_lossy().into_owned());
                ModelRun { name, dir }
            }
        }
    }

    /// Every subfolder of `dir` that holds a finished run, sorted, named after the folder.
    pub fn discover(dir: &Path) -> Result<Vec<ModelRun>> {
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("{}: cannot list", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join(SUMMARY_FILE).is_file())
            .collect();
        found.sort();
        Ok(found.iter().map(|p| ModelRun::parse(&p.to_string_lossy())).collect())
    }

    pub fn summary(&self) -> Result<RunSummary> {
        RunSummary::read(&self.dir.join(SUMMARY_FILE)).with_context(|| format!("model {}", self.name))
    }
}

/// A table row; shares are fractions, null when the protocol does not measure them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelRow {
    pub model: String,
    /// `lift v3`, or `custom:lift v3 #…`.
    pub protocol: String,
    pub seed: u64,
    pub gripper: String,
    pub mjgrasp_version: String,
    pub mujoco_version: String,
    /// The engine that ran the trials: `mujoco 3.17.0`, `rapier 0.36.1`.
    pub engine: String,
    /// Objects evaluated.
    pub objects: usize,
    /// Objects that could not be evaluated: in no figure of the row, listed under the table.
    pub failed_objects: Vec<ObjectError>,
    pub grasps: u64,
    /// Pooled over the objects evaluated, with its n and Wilson 95 % interval.
    pub success: Rate,
    /// Against the dataset's labels, where the grasps have them.
    pub labels: Option<LabelAgreement>,
    /// The gripper those labels were made for, when the row's gripper was forced over it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub labels_for: Option<String>,
    /// Whether the protocol imitates the labels' test (`acronym` against FleX): only then is the
    /// agreement a fidelity, and the tables say so where it is not.
    pub imitates_labels: bool,
    pub robust_absolute: Option<f64>,
    pub robust_relative: Option<f64>,
    pub force_closure_absolute: Option<f64>,
    pub force_closure_relative: Option<f64>,
    /// Mean over objects of the bootstrapped EMD to the dataset's good grasps, and of its std.
    pub emd_mean: Option<f64>,
    pub emd_std: Option<f64>,
    /// The same for the dataset-to-dataset baseline.
    pub emd_dataset_mean: Option<f64>,
    /// Success rate per object class, with n and interval.
    pub success_by_class: BTreeMap<String, Rate>,
    /// (successes, grasps) per object, for differences between models.
    #[serde(skip)]
    pub per_object: BTreeMap<String, (u64, u64)>,
    /// What another row must share for a difference with this one to be computed.
    #[serde(skip)]
    pub basis: Basis,
}

/// What two runs must agree on for the difference between their success rates to measure the
/// models, not the settings: protocol (name, version, hash), gripper (name, and a spec's content),
/// decomposition settings, mjgrasp and MuJoCo versions.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Basis {
    settings: [(&'static str, String); 5],
}

impl Basis {
    pub fn of(s: &RunSummary) -> Basis {
        let spec_hash = s.input_files.iter().find(|f| f.role == crate::inputs::fingerprint::InputRole::GripperSpec).map(|f| &f.sha256[..12]);
        let gripper = match spec_hash {
            Some(hash) => format!("{} #{hash}", short_gripper(&s.gripper.name)),
            None => short_gripper(&s.gripper.name).to_string(),
        };
        Basis {
            settings: [
                ("protocol", s.protocol_label()),
                ("gripper", gripper),
                ("decomposition", serde_json::to_string(&s.decomposition).unwrap_or_default()),
                ("mjgrasp", s.mjgrasp_version.clone()),
                ("MuJoCo", s.mujoco_version.clone()),
            ],
        }
    }

    /// The settings `other` differs in, each with both values: `protocol (lift v3, acronym v7)`.
    pub fn differences(&self, other: &Basis) -> Vec<String> {
        self.settings.iter().zip(&other.settings).filter(|(a, b)| a.1 != b.1).map(|(a, b)| format!("{} ({}, {})", a.0, a.1, b.1)).collect()
    }
}

impl ModelRow {
    /// The row of a run (its `summary`) that evaluated at least one object.
    pub fn of(run: &ModelRun, s: &RunSummary) -> Result<ModelRow> {
        let t = &s.total;
        let success = Rate::of(t.successes, t.grasps).with_context(|| format!("model {}: no grasp evaluated", run.name))?;
        let emd: Vec<_> = s.objects.iter().filter_map(|o| o.emd.as_ref()).collect();
        let mean = |values: Vec<f64>| (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64);
        let mut by_class: BTreeMap<String, (u64, u64)> = BTreeMap::new();
        for o in &s.objects {
            let entry = by_class.entry(o.class.clone()).or_default();
            entry.0 += o.tally.successes;
            entry.1 += o.tally.grasps;
        }
        let mut confusion = Confusion::default();
        for o in &s.objects {
            confusion.merge(&o.tally.agreement.map(|a| a.confusion).unwrap_or_default());
        }
        Ok(ModelRow {
            model: run.name.clone(),
            protocol: s.protocol_label(),
            seed: s.seed,
            gripper: s.gripper.name.clone(),
            mjgrasp_version: s.mjgrasp_version.clone(),
            mujoco_version: s.mujoco_version.clone(),
            engine: s.engine.as_ref().map_or_else(|| format!("mujoco {}", s.mujoco_version), |e| format!("{} {}", e.info.name, e.info.version)),
            objects: s.objects.len(),
            failed_objects: s.errors.clone(),
            grasps: t.grasps,
            success,
            labels: LabelAgreement::of(&confusion),
            labels_for: s.gripper.labels_for.clone(),
            imitates_labels: s.protocol.name == crate::protocol::FLEX_IMITATION,
            robust_absolute: t.robustness.as_ref().map(|r| r.absolute),
            robust_relative: t.robustness.as_ref().map(|r| r.relative),
            force_closure_absolute: t.force_closure.as_ref().map(|f| f.absolute),
            force_closure_relative: t.force_closure.as_ref().map(|f| f.relative),
            emd_mean: mean(emd.iter().map(|e| e.to_dataset.mean).collect()),
            emd_std: mean(emd.iter().map(|e| e.to_dataset.std).collect()),
            emd_dataset_mean: mean(emd.iter().map(|e| e.dataset_baseline.mean).collect()),
            success_by_class: by_class.into_iter().filter_map(|(c, (ok, n))| Some((c, Rate::of(ok, n)?))).collect(),
            per_object: s.objects.iter().map(|o| (o.object.clone(), (o.tally.successes, o.tally.grasps))).collect(),
            basis: Basis::of(s),
        })
    }

    /// The printed cells, in [`Table::headers`]' order (the gripper's only with `gripper`).
    pub(crate) fn cells(&self, percent: &str, plus_minus: &str, gripper: bool) -> Vec<String> {
        let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.1}{percent}", 100.0 * v));
        let emd = match (self.emd_mean, self.emd_std) {
            (Some(m), Some(s)) => format!("{m:.3} {plus_minus} {s:.3}"),
            _ => "–".into(),
        };
        let objects = match self.failed_objects.len() {
            0 => self.objects.to_string(),
            failed => format!("{} ({failed} failed)", self.objects),
        };
        let agreement = self.labels.map_or("–".into(), |l| {
            let balanced = l.balanced_accuracy.map_or("–".into(), |b| format!("{b:.3}"));
            let kappa = l.cohen_kappa.map_or("–".into(), |k| format!("{k:.3}"));
            let scored_against = self.labels_for.as_ref().map_or(String::new(), |g| format!(", {g}'s labels"));
            let not_fidelity = if self.imitates_labels { "" } else { ", not a FleX imitation" };
            format!("{balanced} / {kappa} (n={}{scored_against}{not_fidelity})", l.n)
        });
        // A row of another engine than MuJoCo says so beside its protocol.
        let protocol = if self.engine.starts_with("mujoco ") { self.protocol.clone() } else { format!("{} on {}", self.protocol, self.engine) };
        let mut cells = vec![
            self.model.clone(),
            protocol,
            objects,
            self.grasps.to_string(),
            interval(&self.success, percent),
            agreement,
            pct(self.robust_absolute),
            pct(self.robust_relative),
            format!("{} / {}", pct(self.force_closure_absolute), pct(self.force_closure_relative)),
            emd,
        ];
        if gripper {
            cells.insert(GRIPPER_COLUMN, short_gripper(&self.gripper).to_string());
        }
        cells
    }
}

/// A gripper's name and version without its description: `franka v2`.
fn short_gripper(name: &str) -> &str {
    name.split(" (").next().unwrap_or(name)
}

/// `72.5 % [68.1, 76.5]`.
pub(crate) fn interval(r: &Rate, percent: &str) -> String {
    format!("{:.1}{percent} [{:.1}, {:.1}]", 100.0 * r.rate, 100.0 * r.low, 100.0 * r.high)
}

const HEADERS: [&str; 10] =
    ["model", "protocol", "objects", "grasps", "success [95 % CI]", "bal. acc. / κ vs labels", "robust abs", "robust rel", "FC abs / rel", "EMD"];

/// Where the gripper column goes when the rows differ in it: after the protocol.
const GRIPPER_COLUMN: usize = 2;

/// Resamples of the bootstrap over objects for differences between models, and its seed.
pub const DIFFERENCE_RESAMPLES: usize = 1000;
pub const DIFFERENCE_SEED: u64 = 0;

/// Model A's pooled success rate minus B's over the objects both evaluated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelDifference {
    pub a: String,
    pub b: String,
    #[serde(flatten)]
    pub difference: Difference,
}

impl ModelDifference {
    /// `+4.5 pp [-1.0, +9.5]`.
    pub(crate) fn cell(&self) -> String {
        let f = &self.difference;
        format!("{:+.1} pp [{:+.1}, {:+.1}]", 100.0 * f.difference, 100.0 * f.low, 100.0 * f.high)
    }
}

/// Everything a report's tables show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// Protocol, seed, gripper and versions when the rows share them, and how intervals are made.
    pub caption: String,
    pub models: Vec<ModelRow>,
    /// Every pair of models with two or more objects in common, in row order.
    pub differences: Vec<ModelDifference>,
    /// The pairs with fewer, said.
    pub unpaired: Vec<String>,
    /// Pairs of runs whose settings differ: no difference computed, and why (unless asked for).
    pub not_computed: Vec<NotComputed>,
    /// Model runs that evaluated nothing, left out (never a 0 % row).
    pub left_out: Vec<String>,
}

/// A pair of rows whose difference is not computed, and the settings they differ in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NotComputed {
    pub a: String,
    pub b: String,
    pub differ_in: Vec<String>,
}

impl NotComputed {
    pub(crate) fn cell(&self) -> String {
        format!("not computed: the runs differ in {}", self.differ_in.join(", "))
    }
}

impl Table {
    /// The table of `models`; a difference between two runs whose settings differ ([`Basis`]) is
    /// computed only with `allow_different`, which the caption then says.
    pub fn new(models: Vec<ModelRow>, left_out: Vec<String>, allow_different: bool) -> Table {
        let (mut differences, mut unpaired, mut not_computed) = (Vec::new(), Vec::new(), Vec::new());
        let mut compared_anyway: Vec<String> = Vec::new();
        for (i, a) in models.iter().enumerate() {
            for b in &models[i + 1..] {
                let differ_in = a.basis.differences(&b.basis);
                if !differ_in.is_empty() {
                    if !allow_different {
                        not_computed.push(NotComputed { a: a.model.clone(), b: b.model.clone(), differ_in });
                        continue;
                    }
                    compared_anyway.extend(differ_in.iter().map(|d| d.split(" (").next().unwrap_or(d).to_string()));
                }
                let paired: Vec<PairedObject> =
                    a.per_object.iter().filter_map(|(object, &counts)| Some(PairedObject { a: counts, b: *b.per_object.get(object)? })).collect();
                match bootstrap_difference(&paired, DIFFERENCE_RESAMPLES, DIFFERENCE_SEED) {
                    Some(difference) => differences.push(ModelDifference { a: a.model.clone(), b: b.model.clone(), difference }),
                    None => unpaired.push(format!(
                        "{} − {}: {} in common, too few for an interval over objects.",
                        a.model,
                        b.model,
                        match paired.len() {
                            0 => "no object".to_string(),
                            n => crate::notice::plural(n, "object"),
                        }
                    )),
                }
            }
        }
        compared_anyway.sort();
        compared_anyway.dedup();
        let mut caption = caption(&models);
        if !compared_anyway.is_empty() {
            caption.push_str(&format!(" · differences computed between runs of different {} (--allow-different)", compared_anyway.join(", ")));
        }
        Table { caption, models, differences, unpaired, not_computed, left_out }
    }

    /// Whether the rows differ in gripper (the tables then have a gripper column).
    pub(crate) fn grippers_differ(&self) -> bool {
        self.models.windows(2).any(|w| w[0].gripper != w[1].gripper)
    }

    /// The column headers of the rows' [`ModelRow::cells`].
    pub(crate) fn headers(&self) -> Vec<&'static str> {
        let mut headers = HEADERS.to_vec();
        if self.grippers_differ() {
            headers.insert(GRIPPER_COLUMN, "gripper");
        }
        headers
    }

    pub(crate) fn row_cells(&self, row: &ModelRow, percent: &str, plus_minus: &str) -> Vec<String> {
        row.cells(percent, plus_minus, self.grippers_differ())
    }

    /// Every pair's line of the difference table: (pair, objects, cell).
    pub(crate) fn difference_lines(&self) -> Vec<(String, String, String)> {
        let computed = self.differences.iter().map(|d| (format!("{} − {}", d.a, d.b), d.difference.objects.to_string(), d.cell()));
        computed.chain(self.not_computed.iter().map(|n| (format!("{} − {}", n.a, n.b), "–".to_string(), n.cell()))).collect()
    }

    /// The notes under a table: failed objects and runs left out.
    pub(crate) fn notes(&self) -> Vec<String> {
        let mut notes: Vec<String> = self.left_out.iter().map(|m| format!("Left out: model {m} evaluated no object.")).collect();
        notes.extend(self.unpaired.iter().map(|u| format!("Difference {u}")));
        for row in &self.models {
            for e in &row.failed_objects {
                notes.push(format!("Model {}: object {} failed and is in no figure ({}).", row.model, e.object, e.error.lines().next().unwrap_or("")));
            }
        }
        notes
    }
}

/// What every row shares, said once; what differs is in the rows' own columns.
fn caption(rows: &[ModelRow]) -> String {
    let shared = |value: &dyn Fn(&ModelRow) -> String, what: &str| {
        let first = rows.first().map(value).unwrap_or_default();
        if rows.iter().all(|r| value(r) == first) { format!("{what} {first}") } else { format!("{what}: per row") }
    };
    [
        shared(&|r| r.protocol.clone(), "protocol"),
        shared(&|r| r.seed.to_string(), "seed"),
        shared(&|r| r.gripper.clone(), "gripper"),
        shared(&|r| r.mjgrasp_version.clone(), "mjgrasp"),
        shared(&|r| r.engine.clone(), "engine"),
        format!("95 % intervals: Wilson for rates, bootstrap over objects for differences ({DIFFERENCE_RESAMPLES} resamples, seed {DIFFERENCE_SEED})"),
    ]
    .join(" · ")
}

/// A table format.
pub trait TableExport {
    fn file_name(&self) -> &'static str;
    fn render(&self, table: &Table) -> Result<String>;
}

pub struct Markdown;
pub struct Latex;
pub struct Csv;
pub struct Json;

/// Every table format `mjgrasp report` writes.
pub const EXPORTS: [&dyn TableExport; 4] = [&Markdown, &Latex, &Csv, &Json];

impl TableExport for Markdown {
    fn file_name(&self) -> &'static str {
        "table.md"
    }

    fn render(&self, table: &Table) -> Result<String> {
        let headers = table.headers();
        let mut out = format!("{}\n\n| {} |\n|{}\n", table.caption, headers.join(" | "), "---|".repeat(headers.len()));
        for row in &table.models {
            let _ = writeln!(out, "| {} |", table.row_cells(row, " %", "±").join(" | "));
        }
        let lines = table.difference_lines();
        if !lines.is_empty() {
            out.push_str("\n| difference | objects | success A − B [95 % CI] |\n|---|---|---|\n");
            for (pair, objects, cell) in lines {
                let _ = writeln!(out, "| {pair} | {objects} | {cell} |");
            }
        }
        for note in table.notes() {
            let _ = write!(out, "\n{note}\n");
        }
        Ok(out)
    }
}

impl TableExport for Latex {
    fn file_name(&self) -> &'static str {
        "table.tex"
    }

    /// A booktabs table with its caption (`\usepackage{booktabs}`).
    fn render(&self, table: &Table) -> Result<String> {
        let escape = |s: &str| s.replace('\\', "\\textbackslash{}").replace('_', "\\_").replace('%', "\\%").replace('&', "\\&").replace('#', "\\#");
        let headers = table.headers();
        let texts = if table.grippers_differ() { 3 } else { 2 };
        let columns = format!("{}{}", "l".repeat(texts), "r".repeat(headers.len() - texts));
        let mut out = format!("\\begin{{table}}\n\\caption{{{}}}\n\\begin{{tabular}}{{{columns}}}\n\\toprule\n", escape(&table.caption));
        let _ = writeln!(out, "{} \\\\\n\\midrule", headers.iter().map(|h| escape(h)).collect::<Vec<_>>().join(" & "));
        for row in &table.models {
            let cells = table.row_cells(row, "\\%", "$\\pm$");
            let names: Vec<String> = cells[..texts].iter().map(|c| escape(c)).collect();
            let _ = writeln!(out, "{} & {} \\\\", names.join(" & "), cells[texts..].join(" & ").replace("κ", "$\\kappa$"));
        }
        out.push_str("\\bottomrule\n\\end{tabular}\n");
        let lines = table.difference_lines();
        if !lines.is_empty() {
            out.push_str("\\\\[1ex]\n\\begin{tabular}{lrl}\n\\toprule\ndifference & objects & success A $-$ B [95 \\% CI] \\\\\n\\midrule\n");
            for (pair, objects, cell) in lines {
                let _ = writeln!(out, "{} & {objects} & {} \\\\", escape(&pair), escape(&cell));
            }
            out.push_str("\\bottomrule\n\\end{tabular}\n");
        }
        for note in table.notes() {
            let _ = writeln!(out, "\\\\ \\footnotesize {}", escape(&note));
        }
        out.push_str("\\end{table}\n");
        Ok(out)
    }
}

impl TableExport for Csv {
    fn file_name(&self) -> &'static str {
        "table.csv"
    }

    /// Plain numbers (fractions), empty where not measured.
    fn render(&self, table: &Table) -> Result<String> {
        let mut out = String::from(
            "model,protocol,seed,gripper,mjgrasp_version,mujoco_version,objects,failed_objects,grasps,success,success_low,success_high,\
             labelled,balanced_accuracy,precision,recall,cohen_kappa,robust_absolute,robust_relative,fc_absolute,fc_relative,emd_mean,emd_std,emd_dataset_mean,engine\n",
        );
        let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
        let quoted = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
        for r in &table.models {
            let l = r.labels.as_ref();
            let fields = [
                quoted(&r.model),
                quoted(&r.protocol),
                r.seed.to_string(),
                quoted(&r.gripper),
                quoted(&r.mjgrasp_version),
                quoted(&r.mujoco_version),
                r.objects.to_string(),
                r.failed_objects.len().to_string(),
                r.grasps.to_string(),
                r.success.rate.to_string(),
                r.success.low.to_string(),
                r.success.high.to_string(),
                l.map_or(String::new(), |l| l.n.to_string()),
                num(l.and_then(|l| l.balanced_accuracy)),
                num(l.and_then(|l| l.precision).map(|p| p.rate)),
                num(l.and_then(|l| l.recall).map(|p| p.rate)),
                num(l.and_then(|l| l.cohen_kappa)),
                num(r.robust_absolute),
                num(r.robust_relative),
                num(r.force_closure_absolute),
                num(r.force_closure_relative),
                num(r.emd_mean),
                num(r.emd_std),
                num(r.emd_dataset_mean),
                quoted(&r.engine),
            ];
            let _ = writeln!(out, "{}", fields.join(","));
        }
        Ok(out)
    }
}

impl TableExport for Json {
    fn file_name(&self) -> &'static str {
        "table.json"
    }

    fn render(&self, table: &Table) -> Result<String> {
        Ok(serde_json::to_string_pretty(table)? + "\n")
    }
}

/// Writes every table format into `out`; returns the Markdown for the terminal.
pub fn write_tables(table: &Table, out: &Path) -> Result<String> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    for export in EXPORTS {
        crate::atomic::write_atomic(&out.join(export.file_name()), export.render(table)?.as_bytes())?;
    }
    Markdown.render(table)
}
