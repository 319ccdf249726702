//! `mjgrasp report`: the thesis's Table 3.1/3.2 layout, one row per model — success, robust
//! absolute/relative, force closure absolute/relative, EMD — from the models' run folders.
//! Each export format is one [`TableExport`]; `EXPORTS` lists them.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

use crate::report::SUMMARY_FILE;
use crate::report::summary::RunSummary;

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
        let path = self.dir.join(SUMMARY_FILE);
        let text = std::fs::read_to_string(&path).with_context(|| format!("model {}: cannot read {}", self.name, path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}: not an mjgrasp summary", path.display()))
    }
}

/// A table row; shares are fractions, null when the protocol does not measure them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelRow {
    pub model: String,
    pub protocol: String,
    pub objects: usize,
    pub grasps: u64,
    pub success: f64,
    pub robust_absolute: Option<f64>,
    pub robust_relative: Option<f64>,
    pub force_closure_absolute: Option<f64>,
    pub force_closure_relative: Option<f64>,
    /// Mean over objects of the bootstrapped EMD to the dataset's good grasps, and of its std.
    pub emd_mean: Option<f64>,
    pub emd_std: Option<f64>,
    /// The same for the dataset-to-dataset baseline.
    pub emd_dataset_mean: Option<f64>,
    /// Success rate per object class.
    pub success_by_class: BTreeMap<String, f64>,
}

impl ModelRow {
    pub fn of(run: &ModelRun) -> Result<ModelRow> {
        let s = run.summary()?;
        let t = &s.total;
        let emd: Vec<_> = s.objects.iter().filter_map(|o| o.emd.as_ref()).collect();
        let mean = |values: Vec<f64>| (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64);
        let mut by_class: BTreeMap<String, (u64, u64)> = BTreeMap::new();
        for o in &s.objects {
            let entry = by_class.entry(o.class.clone()).or_default();
            entry.0 += o.tally.successes;
            entry.1 += o.tally.grasps;
        }
        Ok(ModelRow {
            model: run.name.clone(),
            protocol: format!("{} v{}", s.protocol.name, s.protocol.version),
            objects: s.objects.len(),
            grasps: t.grasps,
            success: t.success_rate,
            robust_absolute: t.robustness.as_ref().map(|r| r.absolute),
            robust_relative: t.robustness.as_ref().map(|r| r.relative),
            force_closure_absolute: t.force_closure.as_ref().map(|f| f.absolute),
            force_closure_relative: t.force_closure.as_ref().map(|f| f.relative),
            emd_mean: mean(emd.iter().map(|e| e.to_dataset.mean).collect()),
            emd_std: mean(emd.iter().map(|e| e.to_dataset.std).collect()),
            emd_dataset_mean: mean(emd.iter().map(|e| e.dataset_baseline.mean).collect()),
            success_by_class: by_class.into_iter().map(|(c, (ok, n))| (c, if n > 0 { ok as f64 / n as f64 } else { 0.0 })).collect(),
        })
    }

    /// The printed cells: model, success, robust abs/rel, FC abs/rel, EMD.
    fn cells(&self, percent: &str, plus_minus: &str) -> [String; 7] {
        let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.1}{percent}", 100.0 * v));
        let emd = match (self.emd_mean, self.emd_std) {
            (Some(m), Some(s)) => format!("{m:.3} {plus_minus} {s:.3}"),
            _ => "–".into(),
        };
        [
            self.model.clone(),
            pct(Some(self.success)),
            pct(self.robust_absolute),
            pct(self.robust_relative),
            pct(self.force_closure_absolute),
            pct(self.force_closure_relative),
            emd,
        ]
    }
}

const HEADERS: [&str; 7] = ["model", "success", "robust abs", "robust rel", "FC abs", "FC rel", "EMD"];

/// A table format.
pub trait TableExport {
    fn file_name(&self) -> &'static str;
    fn render(&self, rows: &[ModelRow]) -> Result<String>;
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

    fn render(&self, rows: &[ModelRow]) -> Result<String> {
        let mut out = format!("| {} |\n|{}\n", HEADERS.join(" | "), "---|".repeat(HEADERS.len()));
        for row in rows {
            let _ = writeln!(out, "| {} |", row.cells(" %", "±").join(" | "));
        }
        Ok(out)
    }
}

impl TableExport for Latex {
    fn file_name(&self) -> &'static str {
        "table.tex"
    }

    /// A booktabs table body (`\usepackage{booktabs}`).
    fn render(&self, rows: &[ModelRow]) -> Result<String> {
        let escape = |s: &str| s.replace('\\', "\\textbackslash{}").replace('_', "\\_").replace('%', "\\%").replace('&', "\\&");
        let mut out = String::from("\\begin{tabular}{lrrrrrr}\n\\toprule\n");
        let _ = writeln!(out, "Model & Success & Robust abs. & Robust rel. & FC abs. & FC rel. & EMD \\\\\n\\midrule");
        for row in rows {
            let cells = row.cells("\\%", "$\\pm$");
            let _ = writeln!(out, "{} & {} \\\\", escape(&cells[0]), cells[1..].join(" & "));
        }
        out.push_str("\\bottomrule\n\\end{tabular}\n");
        Ok(out)
    }
}

impl TableExport for Csv {
    fn file_name(&self) -> &'static str {
        "table.csv"
    }

    /// Plain numbers (fractions), empty where not measured.
    fn render(&self, rows: &[ModelRow]) -> Result<String> {
        let mut out =
            String::from("model,protocol,objects,grasps,success,robust_absolute,robust_relative,fc_absolute,fc_relative,emd_mean,emd_std,emd_dataset_mean\n");
        let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
        for r in rows {
            let quoted = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{}",
                quoted(&r.model),
                quoted(&r.protocol),
                r.objects,
                r.grasps,
                r.success,
                num(r.robust_absolute),
                num(r.robust_relative),
                num(r.force_closure_absolute),
                num(r.force_closure_relative),
                num(r.emd_mean),
                num(r.emd_std),
                num(r.emd_dataset_mean)
            );
        }
        Ok(out)
    }
}

impl TableExport for Json {
    fn file_name(&self) -> &'static str {
        "table.json"
    }

    fn render(&self, rows: &[ModelRow]) -> Result<String> {
        Ok(serde_json::to_string_pretty(rows)? + "\n")
    }
}

/// Writes every table format into `out`; returns the Markdown for the terminal.
pub fn write_tables(rows: &[ModelRow], out: &Path) -> Result<String> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    for export in EXPORTS {
        crate::atomic::write_atomic(&out.join(export.file_name()), export.render(rows)?.as_bytes())?;
    }
    Markdown.render(rows)
}
