//! `compare --html`: the comparison as one offline page with the report's viewer — what differs
//! between the runs, the confusion matrix and agreement with intervals, the three-way table
//! against the labels, per class, per object and per outcome, and the disagreeing grasps, the
//! first of them replayed in each run that is a local mjgrasp folder and shown side by side.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::Result;

use super::page::{Chosen, ReplaySet, replay_sets};
use crate::geometry::decomposition::Isolation;
use crate::report::RESULTS_FILE;
use crate::report::compare::{Comparison, Disagreement, GroupAgreement, ReadSide, Side, estimate};
use crate::report::html::{PageReplay, close_page, escape, notes, open_page, replays_section};
use crate::report::jsonl::for_each_record;

/// A comparison page to write.
pub struct ComparePageRequest<'a> {
    pub comparison: &'a Comparison,
    pub a: &'a ReadSide,
    pub b: &'a ReadSide,
    /// The `.html` file; replays go into `replays/` beside it.
    pub out: &'a Path,
    /// Disagreeing grasps to replay (each in both runs where it can).
    pub replays: usize,
    pub cache: Option<PathBuf>,
}

pub struct ComparePageWritten {
    pub bytes: usize,
    pub replays: usize,
    pub notes: Vec<String>,
}

pub fn write_compare_page(request: &ComparePageRequest, worker: &Isolation) -> Result<ComparePageWritten> {
    let c = request.comparison;
    let chosen = choose_disagreements(&c.disagreements, request.replays);
    let names = [side_name("A", &c.a_side.engines), side_name("B", &c.b_side.engines)];
    let mut replay_notes = Vec::new();
    let mut sets = Vec::new();
    for (side, name) in [request.a, request.b].into_iter().zip(&names) {
        match &side.run {
            Some((run, summary)) => sets.push(ReplaySet { model: name, run, summary, chosen: records_of(run, &chosen)? }),
            None => replay_notes.push(format!("{name} is not a local mjgrasp run folder ({}): its verdicts are listed, not replayed", side.path.display())),
        }
    }
    let folder = request.out.parent().unwrap_or(Path::new(".")).join("replays");
    let (mut replays, failed) = replay_sets(&sets, &folder, request.cache.clone(), worker);
    replay_notes.extend(failed);
    pair_replays(&mut replays, &names);
    let mut html = String::with_capacity(4 << 20);
    let caption = format!("A: {} · B: {} · {} grasps in both", c.a.display(), c.b.display(), c.matched);
    open_page(&mut html, "mjgrasp comparison", &caption);
    runs_section(&mut html, c, &names);
    agreement_section(&mut html, c);
    three_way_section(&mut html, c);
    groups_section(&mut html, "classes", "By class", &c.by_class, false);
    groups_section(&mut html, "objects", "By object", &c.by_object, true);
    outcomes_section(&mut html, c);
    replays_section(&mut html, &replays, &replay_notes);
    disagreements_section(&mut html, c, &replays);
    close_page(&mut html, &replays);
    crate::atomic::write_atomic(request.out, html.as_bytes())?;
    Ok(ComparePageWritten { bytes: html.len(), replays: replays.len(), notes: replay_notes })
}

/// `A (mujoco)`, `B (rapier)`, or just `A` when the side does not name its engine.
fn side_name(letter: &str, engines: &[String]) -> String {
    match engines.first() {
        Some(e) => format!("{letter} ({})", e.split(' ').next().unwrap_or(e)),
        None => letter.into(),
    }
}

/// Up to `count` disagreements, one object after another in turn.
fn choose_disagreements(disagreements: &[Disagreement], count: usize) -> Vec<(String, usize)> {
    let mut by_object: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for d in disagreements {
        by_object.entry(&d.object).or_default().push(d.grasp_index);
    }
    let longest = by_object.values().map(Vec::len).max().unwrap_or(0);
    (0..longest).flat_map(|i| by_object.iter().filter_map(move |(o, g)| g.get(i).map(|g| (o.to_string(), *g)))).take(count).collect()
}

/// The run's records of the chosen grasps, in the chosen order.
fn records_of(run: &Path, chosen: &[(String, usize)]) -> Result<Vec<Chosen>> {
    let wanted: HashSet<&(String, usize)> = chosen.iter().collect();
    let mut found = HashMap::new();
    for_each_record(&run.join(RESULTS_FILE), |r, _| {
        let key = (r.object.clone(), r.grasp_index);
        if wanted.contains(&key) {
            found.insert(key, r);
        }
        Ok(())
    })?;
    Ok(chosen
        .iter()
        .filter_map(|key| found.remove(key))
        .map(|record| {
            let why = crate::replay::verdict(record.success, &record.failed_stage);
            Chosen { record, why }
        })
        .collect())
}

/// Orders the replays grasp by grasp, A's before B's, and points each at the other run's
/// replay of the same grasp.
fn pair_replays(replays: &mut [PageReplay], names: &[String; 2]) {
    replays.sort_by_key(|r| (r.object.clone(), r.grasp, usize::from(r.model != names[0])));
    for i in 0..replays.len() {
        let partner = (0..replays.len()).find(|&j| j != i && replays[j].object == replays[i].object && replays[j].grasp == replays[i].grasp);
        replays[i].pair = partner;
    }
}

fn runs_section(html: &mut String, c: &Comparison, names: &[String; 2]) {
    html.push_str("<section id=\"runs\">\n<h2>The two runs</h2>\n<table class=\"runs\">\n<thead><tr><th></th>");
    for name in names {
        let _ = write!(html, "<th>{}</th>", escape(name));
    }
    html.push_str("</tr></thead>\n<tbody>\n");
    let join = |l: &[String]| if l.is_empty() { "not stated".to_string() } else { l.join(", ") };
    let seeds = |s: &[u64]| if s.is_empty() { "not stated".to_string() } else { s.iter().map(u64::to_string).collect::<Vec<_>>().join(", ") };
    let source = |s: &Side| s.source.map_or("-".to_string(), |s| format!("{s:?}").to_lowercase());
    let rows: [(&str, String, String); 8] = [
        ("file", c.a.display().to_string(), c.b.display().to_string()),
        ("source", source(&c.a_side), source(&c.b_side)),
        ("engine", join(&c.a_side.engines), join(&c.b_side.engines)),
        ("protocol", join(&c.a_side.protocols), join(&c.b_side.protocols)),
        ("gripper", c.a_side.gripper.clone().unwrap_or("not stated".into()), c.b_side.gripper.clone().unwrap_or("not stated".into())),
        ("seed", seeds(&c.a_side.seeds), seeds(&c.b_side.seeds)),
        ("grasps (labelled)", format!("{} ({})", c.a_side.grasps, c.a_side.labelled), format!("{} ({})", c.b_side.grasps, c.b_side.labelled)),
        ("objects with a parts hash", c.a_side.parts.len().to_string(), c.b_side.parts.len().to_string()),
    ];
    for (what, a, b) in rows {
        let class = if c.differences.iter().any(|d| d.what == what) { " class=\"differs\"" } else { "" };
        let _ = writeln!(html, "<tr{class}><th>{}</th><td>{}</td><td>{}</td></tr>", escape(what), escape(&a), escape(&b));
    }
    html.push_str("</tbody>\n</table>\n");
    for d in &c.differences {
        let _ = writeln!(html, "<p class=\"differs\">Differs: {} — A {} · B {}</p>", escape(&d.what), escape(&d.a), escape(&d.b));
    }
    notes(html, &c.notes);
    let _ = writeln!(html, "<p class=\"note\">{} grasps in both, {} only in A, {} only in B.</p>\n</section>", c.matched, c.only_in_a, c.only_in_b);
}

fn agreement_section(html: &mut String, c: &Comparison) {
    let m = &c.confusion;
    let _ = write!(
        html,
        "<section id=\"agreement\">\n<h2>Agreement</h2>\n<table class=\"confusion\" id=\"confusion\">\n<thead><tr><th></th><th>B held</th><th>B failed</th></tr></thead>\n\
         <tbody>\n<tr><th>A held</th><td>{}</td><td>{}</td></tr>\n<tr><th>A failed</th><td>{}</td><td>{}</td></tr>\n</tbody>\n</table>\n",
        m.true_positive, m.false_positive, m.false_negative, m.true_negative
    );
    if let Some(f) = &c.figures {
        let _ = write!(
            html,
            "<table class=\"figures\" id=\"figures\">\n<thead><tr><th>accuracy</th><th>balanced accuracy (B as reference)</th><th>Cohen's κ</th></tr></thead>\n\
             <tbody><tr><td>{}</td><td>{}</td><td>{}</td></tr></tbody>\n</table>\n\
             <p class=\"note\">95 % percentile bootstrap intervals over the {} objects ({} resamples, seed {}).</p>\n",
            estimate(Some(&f.accuracy)),
            estimate(f.balanced_accuracy.as_ref()),
            estimate(f.cohen_kappa.as_ref()),
            f.units,
            crate::report::stats::AGREEMENT_RESAMPLES,
            crate::report::stats::AGREEMENT_SEED
        );
    }
    html.push_str("</section>\n");
}

fn three_way_section(html: &mut String, c: &Comparison) {
    html.push_str("<section id=\"three-way\">\n<h2>Against the dataset's labels</h2>\n");
    let Some(t) = &c.three_way else {
        html.push_str("<p class=\"note\">No grasp in either run carries a label.</p>\n</section>\n");
        return;
    };
    html.push_str(
        "<table class=\"three-way\" id=\"three-way-table\">\n<thead><tr><th>class</th><th>labelled</th><th>all three agree</th>\
         <th>runs agree, label differs</th><th>runs split, A = label</th><th>runs split, B = label</th></tr></thead>\n<tbody>\n",
    );
    let row = |html: &mut String, class: &str, n: u64, all: u64, label: u64, a: u64, b: u64| {
        let _ = writeln!(html, "<tr><td>{}</td><td>{n}</td><td>{all}</td><td>{label}</td><td>{a}</td><td>{b}</td></tr>", escape(class));
    };
    for r in &t.by_class {
        row(html, &r.class, r.labelled, r.all_agree, r.runs_agree_label_differs, r.split_a_matches_label, r.split_b_matches_label);
    }
    row(html, "all", t.labelled, t.all_agree, t.runs_agree_label_differs, t.split_a_matches_label, t.split_b_matches_label);
    html.push_str("</tbody>\n</table>\n");
    let bal = |f: &Option<crate::report::stats::AgreementFigures>| estimate(f.as_ref().and_then(|f| f.balanced_accuracy.as_ref()));
    let _ = writeln!(
        html,
        "<p>Balanced accuracy against the labels: A {} · B {}. Of A's {} disagreements with the labels, {} are splits between the runs \
         (an engine question); {} the runs share (a label or geometry question).</p>\n</section>",
        bal(&t.a_vs_label),
        bal(&t.b_vs_label),
        t.runs_agree_label_differs + t.split_b_matches_label,
        t.split_b_matches_label,
        t.runs_agree_label_differs
    );
}

fn groups_section(html: &mut String, id: &str, title: &str, groups: &[GroupAgreement], with_class: bool) {
    let _ =
        write!(html, "<section id=\"{id}\">\n<h2>{title}</h2>\n<table class=\"sortable\" id=\"{id}-table\">\n<thead><tr><th data-numeric=\"false\">name</th>");
    if with_class {
        html.push_str("<th data-numeric=\"false\">class</th>");
    }
    html.push_str("<th data-numeric=\"true\">grasps</th><th data-numeric=\"true\">disagree</th><th data-numeric=\"true\">agreement [95 % CI]</th><th data-numeric=\"true\">κ [95 % CI]</th></tr></thead>\n<tbody>\n");
    for g in groups {
        let disagree = g.confusion.false_positive + g.confusion.false_negative;
        let _ = write!(html, "<tr><td>{}</td>", escape(&g.name));
        if with_class {
            let _ = write!(html, "<td>{}</td>", escape(g.class.as_deref().unwrap_or("")));
        }
        let kappa = g.figures.cohen_kappa.as_ref();
        let _ = writeln!(
            html,
            "<td data-sort=\"{}\">{}</td><td data-sort=\"{disagree}\">{disagree}</td><td data-sort=\"{}\">{}</td><td data-sort=\"{}\">{}</td></tr>",
            g.figures.grasps,
            g.figures.grasps,
            g.figures.accuracy.value,
            estimate(Some(&g.figures.accuracy)),
            kappa.map_or(-2.0, |k| k.value),
            estimate(kappa)
        );
    }
    let unit = if with_class { "each object's grasps" } else { "each class's objects" };
    let _ = writeln!(html, "</tbody>\n</table>\n<p class=\"note\">Intervals resample {unit}.</p>\n</section>");
}

fn outcomes_section(html: &mut String, c: &Comparison) {
    html.push_str("<section id=\"outcomes\">\n<h2>Where each run lost the object</h2>\n<table class=\"outcomes\" id=\"outcomes-table\">\n<thead><tr><th>A</th><th>B</th><th>grasps</th></tr></thead>\n<tbody>\n");
    for p in &c.by_outcome {
        let class = if p.a != p.b { " class=\"differs\"" } else { "" };
        let _ = writeln!(html, "<tr{class}><td>{}</td><td>{}</td><td>{}</td></tr>", escape(&p.a), escape(&p.b), p.grasps);
    }
    html.push_str("</tbody>\n</table>\n</section>\n");
}

fn disagreements_section(html: &mut String, c: &Comparison, replays: &[PageReplay]) {
    let _ = write!(
        html,
        "<section id=\"disagreements\">\n<h2>Disagreeing grasps ({})</h2>\n<table class=\"sortable\" id=\"disagreement-table\">\n<thead><tr>\
         <th data-numeric=\"false\">object</th><th data-numeric=\"true\">grasp</th><th data-numeric=\"false\">class</th><th data-numeric=\"false\">A</th>\
         <th data-numeric=\"false\">B</th><th data-numeric=\"false\">label</th><th data-numeric=\"false\">replay</th></tr></thead>\n<tbody>\n",
        c.disagreements.len()
    );
    let verdict = |ok: bool, stage: &Option<String>, reason: &Option<String>| match (ok, stage, reason) {
        (true, _, _) => "held".to_string(),
        (false, Some(s), Some(r)) => format!("failed at {s}: {r}"),
        (false, s, _) => format!("failed at {}", s.as_deref().unwrap_or("?")),
    };
    for d in &c.disagreements {
        let replay = replays.iter().position(|r| r.object == d.object && r.grasp == d.grasp_index);
        let link = replay.map_or("–".to_string(), |i| format!("<a href=\"#replay={i}\" data-open-replay=\"{i}\">watch</a>"));
        let label = d.label.map_or("–", |l| if l { "good" } else { "bad" });
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td data-sort=\"{}\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{label}</td><td>{link}</td></tr>",
            escape(&d.object),
            d.grasp_index,
            d.grasp_index,
            escape(d.class.as_deref().unwrap_or("")),
            escape(&verdict(d.a_success, &d.a_stage, &d.a_reason)),
            escape(&verdict(d.b_success, &d.b_stage, &d.b_reason))
        );
    }
    html.push_str("</tbody>\n</table>\n</section>\n");
}
