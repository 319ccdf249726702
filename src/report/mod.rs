//! Reports: per-grasp records (JSONL), run summaries (JSON), timings, agreement with labels,
//! comparisons, paper tables and plots.

pub mod agreement;
pub mod compare;
pub mod geometry;
pub mod html;
pub mod jsonl;
pub mod paper;
pub mod plots;
pub mod record;
pub mod stats;
pub mod summary;
pub mod timings;

/// The files of a run's output folder.
pub const RESULTS_FILE: &str = "grasps.jsonl";
/// The settings a run's results depend on, written when it starts and compared on resume.
pub const SETTINGS_FILE: &str = "run.json";
pub const SUMMARY_FILE: &str = "summary.json";
/// The HTML report of `report --html` and `eval --html`.
pub const HTML_FILE: &str = "report.html";
