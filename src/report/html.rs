//! `report --html` and `eval --html`: one self-contained page that works offline — the model
//! table with its intervals and differences, the plots (inline SVG), every object's row (sortable
//! and filterable), and a 3D viewer of chosen replays (play, pause, a time slider, the stage).
//! three.js's modules (scripts/fetch-three.sh) are inlined as `data:` URLs of an import map, and
//! each replay's `.glb` as base64; the page's own script and style are in assets/report/.

use std::fmt::Write;

use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use serde::Serialize;

use crate::report::paper::{Table, interval};
use crate::report::plots::SvgPlot;
use crate::report::summary::{ObjectSummary, RunSummary};

const STYLE: &str = include_str!("../../assets/report/page.css");
/// Collects the page's errors before anything else runs (a browser test reads them).
const ERRORS_SCRIPT: &str = include_str!("../../assets/report/errors.js");
const TABLES_SCRIPT: &str = include_str!("../../assets/report/tables.js");
const VIEWER_SCRIPT: &str = include_str!("../../assets/report/viewer.js");

/// three.js's modules by the specifier the page imports them with.
const THREE_MODULES: [(&str, &str); 5] = [
    ("three/core", include_str!(concat!(env!("MJGRASP_THREE_DIR"), "/three.core.min.js"))),
    ("three", include_str!(concat!(env!("MJGRASP_THREE_DIR"), "/three.module.min.js"))),
    ("three/addons/utils/BufferGeometryUtils.js", include_str!(concat!(env!("MJGRASP_THREE_DIR"), "/BufferGeometryUtils.js"))),
    ("three/addons/loaders/GLTFLoader.js", include_str!(concat!(env!("MJGRASP_THREE_DIR"), "/GLTFLoader.js"))),
    ("three/addons/controls/OrbitControls.js", include_str!(concat!(env!("MJGRASP_THREE_DIR"), "/OrbitControls.js"))),
];
const THREE_VERSION: &str = include_str!(concat!(env!("MJGRASP_THREE_DIR"), "/VERSION"));

/// One replayed trial the page shows.
#[derive(Debug, Clone, Serialize)]
pub struct PageReplay {
    pub model: String,
    pub object: String,
    pub grasp: usize,
    /// Why it was chosen: `held, labelled bad`, `failed at lift`, …
    pub why: String,
    pub success: bool,
    pub failed_stage: Option<String>,
    pub reason: Option<String>,
    pub label: Option<bool>,
    /// The `.glb`, base64.
    pub glb: String,
    /// The replay shown beside this one (the other run's trial of the same grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pair: Option<usize>,
}

impl PageReplay {
    pub fn glb_base64(bytes: &[u8]) -> String {
        BASE64.encode(bytes)
    }
}

/// Everything the page shows.
pub struct Page<'a> {
    pub table: &'a Table,
    /// Each model's name and summary, in the table's order.
    pub runs: Vec<(&'a str, &'a RunSummary)>,
    pub plots: &'a [SvgPlot],
    pub replays: &'a [PageReplay],
    /// Replays that were chosen but could not be made, said on the page.
    pub replay_notes: &'a [String],
}

/// The page's HTML.
pub fn render(page: &Page) -> String {
    let mut html = String::with_capacity(2 << 20);
    open_page(&mut html, "mjgrasp report", &page.table.caption);
    models_section(&mut html, page.table);
    replays_section(&mut html, page.replays, page.replay_notes);
    plots_section(&mut html, page.plots);
    objects_section(&mut html, &page.runs);
    close_page(&mut html, page.replays);
    html
}

/// The head (style, error collector, import map) and the page's title and caption.
pub(crate) fn open_page(html: &mut String, title: &str, caption: &str) {
    let _ = write!(
        html,
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>\n{STYLE}</style>\n<script>\n{ERRORS_SCRIPT}</script>\n<script type=\"importmap\">\n{}\n</script>\n</head>\n<body>\n",
        escape(title),
        import_map()
    );
    let _ = write!(html, "<header>\n<h1>{}</h1>\n<p class=\"caption\">{}</p>\n</header>\n", escape(title), escape(caption));
}

/// The footer, the replays' data and the scripts that sort tables and drive the viewer.
pub(crate) fn close_page(html: &mut String, replays: &[PageReplay]) {
    let replays = serde_json::to_string(replays).expect("replays serialise");
    let _ = write!(
        html,
        "<footer>Written by mjgrasp {} (MuJoCo {}, rapier {}); viewer: three.js {}.</footer>\n\
         <script type=\"application/json\" id=\"mjgrasp-replays\">{}</script>\n<script>\n{TABLES_SCRIPT}</script>\n<script type=\"module\">\n{VIEWER_SCRIPT}</script>\n</body>\n</html>\n",
        crate::VERSION,
        crate::MUJOCO_VERSION,
        crate::RAPIER_VERSION,
        THREE_VERSION.trim(),
        script_safe(&replays)
    );
}

/// The import map that resolves the viewer's imports to the inlined modules.
fn import_map() -> String {
    let imports: serde_json::Map<String, serde_json::Value> =
        THREE_MODULES.iter().map(|(name, source)| (name.to_string(), format!("data:text/javascript;base64,{}", BASE64.encode(source)).into())).collect();
    serde_json::json!({ "imports": imports }).to_string()
}

fn models_section(html: &mut String, table: &Table) {
    html.push_str("<section id=\"models\">\n<h2>Models</h2>\n<table class=\"models\">\n<thead><tr>");
    for h in table.headers() {
        let _ = write!(html, "<th>{}</th>", escape(h));
    }
    html.push_str("</tr></thead>\n<tbody>\n");
    for row in &table.models {
        html.push_str("<tr>");
        for cell in table.row_cells(row, " %", "±") {
            let _ = write!(html, "<td>{}</td>", escape(&cell));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</tbody>\n</table>\n");
    let lines = table.difference_lines();
    if !lines.is_empty() {
        html.push_str("<table class=\"differences\">\n<thead><tr><th>difference</th><th>objects</th><th>success A − B [95 % CI]</th></tr></thead>\n<tbody>\n");
        for (pair, objects, cell) in lines {
            let _ = writeln!(html, "<tr><td>{}</td><td>{objects}</td><td>{}</td></tr>", escape(&pair), escape(&cell));
        }
        html.push_str("</tbody>\n</table>\n");
    }
    notes(html, &table.notes());
    html.push_str("</section>\n");
}

/// The viewer and the list of replays it shows (a replay with a `pair` is shown beside it).
pub(crate) fn replays_section(html: &mut String, replays: &[PageReplay], replay_notes: &[String]) {
    html.push_str("<section id=\"replays\">\n<h2>Replays</h2>\n");
    if replays.is_empty() {
        html.push_str("<p class=\"note\">No replay on this page.</p>\n");
        notes(html, replay_notes);
        html.push_str("</section>\n");
        return;
    }
    html.push_str(
        "<div class=\"viewer\" id=\"viewer\">\n<canvas id=\"viewer-canvas\" width=\"800\" height=\"450\"></canvas>\n\
         <div class=\"controls\"><button id=\"play\" type=\"button\">Play</button>\
         <input id=\"time\" type=\"range\" min=\"0\" max=\"1\" step=\"0.001\" value=\"0\" aria-label=\"time\">\
         <span id=\"clock\">0.00 s</span></div>\n<div class=\"stage-bar\" id=\"stage-bar\"></div>\n\
         <p class=\"status\"><span id=\"title\">Choose a replay below.</span> · stage <b id=\"stage\">–</b> · contacts <span id=\"contacts\">–</span></p>\n</div>\n",
    );
    html.push_str(
        "<table class=\"replays\" id=\"replay-list\">\n<thead><tr><th>#</th><th>model</th><th>object</th><th>grasp</th><th>chosen as</th><th>verdict</th><th>label</th></tr></thead>\n<tbody>\n",
    );
    for (i, r) in replays.iter().enumerate() {
        let verdict = match (&r.failed_stage, &r.reason) {
            (None, _) => "held".to_string(),
            (Some(stage), Some(reason)) => format!("failed at {stage}: {reason}"),
            (Some(stage), None) => format!("failed at {stage}"),
        };
        let label = r.label.map_or("–", |l| if l { "good" } else { "bad" });
        let _ = writeln!(
            html,
            "<tr data-replay=\"{i}\" tabindex=\"0\"><td>{i}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{label}</td></tr>",
            escape(&r.model),
            escape(&r.object),
            r.grasp,
            escape(&r.why),
            escape(&verdict)
        );
    }
    html.push_str("</tbody>\n</table>\n");
    notes(html, replay_notes);
    html.push_str("</section>\n");
}

fn plots_section(html: &mut String, plots: &[SvgPlot]) {
    if plots.is_empty() {
        return;
    }
    html.push_str("<section id=\"plots\">\n<h2>Plots</h2>\n<div class=\"plots\">\n");
    for plot in plots {
        let _ = writeln!(html, "<figure id=\"plot-{}\">{}<figcaption>{}</figcaption></figure>", plot.name, inline_svg(&plot.svg), plot.name.replace('_', " "));
    }
    html.push_str("</div>\n</section>\n");
}

/// Headers of the object table and whether the column sorts as numbers.
const OBJECT_HEADERS: [(&str, bool); 11] = [
    ("model", false),
    ("object", false),
    ("class", false),
    ("grasps", true),
    ("success [95 % CI]", true),
    ("labelled", true),
    ("bal. acc.", true),
    ("κ", true),
    ("most failed at", false),
    ("parts", true),
    ("parts from", false),
];

fn objects_section(html: &mut String, runs: &[(&str, &RunSummary)]) {
    html.push_str("<section id=\"objects\">\n<h2>Objects</h2>\n");
    if let Some(note) = agreement_note(runs) {
        let _ = writeln!(html, "<p class=\"note\" id=\"agreement-note\">{}</p>", escape(&note));
    }
    html.push_str("<p class=\"filter\"><input id=\"object-filter\" type=\"search\" placeholder=\"filter rows\" aria-label=\"filter rows\"> <span id=\"object-count\"></span></p>\n<table class=\"objects sortable\" id=\"object-table\">\n<thead><tr>");
    for (h, numeric) in OBJECT_HEADERS {
        let _ = write!(html, "<th data-numeric=\"{numeric}\">{}</th>", escape(h));
    }
    html.push_str("</tr></thead>\n<tbody>\n");
    for (model, summary) in runs {
        for o in &summary.objects {
            object_row(html, model, o);
        }
        for e in &summary.errors {
            let _ = writeln!(
                html,
                "<tr class=\"failed\"><td>{}</td><td>{}</td><td></td><td data-sort=\"-1\">–</td><td data-sort=\"-1\" colspan=\"7\">failed, left out: {}</td></tr>",
                escape(model),
                escape(&e.object),
                escape(e.error.lines().next().unwrap_or(""))
            );
        }
    }
    html.push_str("</tbody>\n</table>\n</section>\n");
}

/// What the agreement columns mean for runs whose protocol is not the FleX imitation: their
/// balanced accuracy and κ against FleX's labels are no fidelity figure.
fn agreement_note(runs: &[(&str, &RunSummary)]) -> Option<String> {
    let mut others: Vec<&str> = runs
        .iter()
        .filter(|(_, s)| s.protocol.name != crate::protocol::FLEX_IMITATION && s.objects.iter().any(|o| o.tally.labels.is_some()))
        .map(|(_, s)| s.protocol.name.as_str())
        .collect();
    others.sort();
    others.dedup();
    (!others.is_empty()).then(|| {
        format!(
            "bal. acc. and κ compare verdicts with the dataset's labels; {} is not a FleX imitation, so they are not its fidelity to FleX (--protocol {} is).",
            others.join(", "),
            crate::protocol::FLEX_IMITATION
        )
    })
}

fn object_row(html: &mut String, model: &str, o: &ObjectSummary) {
    let t = &o.tally;
    let number = |v: Option<f64>, digits: usize| match v {
        Some(v) => format!("<td data-sort=\"{v}\">{v:.digits$}</td>"),
        None => "<td data-sort=\"-1\">–</td>".into(),
    };
    let success = match &t.success {
        Some(rate) => format!("<td data-sort=\"{}\">{}</td>", rate.rate, escape(&interval(rate, " %"))),
        None => "<td data-sort=\"-1\">–</td>".into(),
    };
    let labels = t.labels.as_ref();
    let most_failed =
        t.failed_stages.iter().max_by_key(|(stage, n)| (**n, std::cmp::Reverse(stage.as_str()))).map_or("–".into(), |(s, n)| format!("{s} ({n})"));
    let _ = writeln!(
        html,
        "<tr><td>{}</td><td>{}</td><td>{}</td><td data-sort=\"{}\">{}</td>{success}<td data-sort=\"{}\">{}</td>{}{}<td>{}</td><td data-sort=\"{}\">{}</td><td>{}</td></tr>",
        escape(model),
        escape(&o.object),
        escape(&o.class),
        t.grasps,
        t.grasps,
        labels.map_or(0, |l| l.n),
        labels.map_or("–".into(), |l| l.n.to_string()),
        number(labels.and_then(|l| l.balanced_accuracy), 3),
        number(labels.and_then(|l| l.cohen_kappa), 3),
        escape(&most_failed),
        o.geometry.hull_count,
        o.geometry.hull_count,
        escape(&o.geometry.parts_from)
    );
}

/// An SVG document as an element of the page (an XML declaration is not allowed there).
fn inline_svg(svg: &str) -> &str {
    let svg = svg.trim();
    match svg.strip_prefix("<?xml").and_then(|rest| rest.split_once("?>")) {
        Some((_, element)) => element.trim_start(),
        None => svg,
    }
}

pub(crate) fn notes(html: &mut String, notes: &[String]) {
    for note in notes {
        let _ = writeln!(html, "<p class=\"note\">{}</p>", escape(note));
    }
}

pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// JSON inside a `<script>` element: no `</` that would close it.
fn script_safe(json: &str) -> String {
    json.replace("</", "<\\/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_script_ends() {
        assert_eq!(escape("<a href=\"x\">&</a>"), "&lt;a href=&quot;x&quot;&gt;&amp;&lt;/a&gt;");
        assert_eq!(script_safe(r#"{"x":"</script>"}"#), r#"{"x":"<\/script>"}"#);
        assert_eq!(inline_svg("<?xml version=\"1.0\"?>\n<svg/>\n"), "<svg/>");
        assert_eq!(inline_svg("<svg/>"), "<svg/>");
    }

    #[test]
    fn import_map_resolves_every_module_the_viewer_imports() {
        let map: serde_json::Value = serde_json::from_str(&import_map()).unwrap();
        for import in ["three", "three/addons/loaders/GLTFLoader.js", "three/addons/controls/OrbitControls.js"] {
            assert!(VIEWER_SCRIPT.contains(&format!("from '{import}'")), "viewer imports {import}");
            let url = map["imports"][import].as_str().unwrap();
            let source = BASE64.decode(url.trim_start_matches("data:text/javascript;base64,")).unwrap();
            assert!(source.len() > 10_000, "{import} is inlined");
        }
        // No inlined module imports a path relative to its own (data:) URL.
        for (name, source) in THREE_MODULES {
            assert!(!source.contains("from\"./") && !source.contains("from '../"), "{name} has a relative import");
        }
    }
}
