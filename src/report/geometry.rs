//! `mjgrasp report`'s geometry table: per object and decomposition setting of the runs, the
//! parts and how far they are from the mesh surface (docs/geometry.md), as Markdown and CSV.

use std::fmt::Write;
use std::path::Path;

use anyhow::Result;

use crate::geometry::surface_error::Distances;
use crate::report::summary::RunSummary;

/// One object under one decomposition setting.
struct Row {
    decomposition: String,
    object: String,
    parts: usize,
    volume_ratio: f64,
    excess: Option<Distances>,
    missing: Option<Distances>,
}

/// Writes `geometry.md` and `geometry.csv` into `out` for the objects of `summaries` (each object
/// and setting once, in first-seen order); returns the files written.
pub fn write_geometry_tables(summaries: &[RunSummary], out: &Path) -> Result<Vec<std::path::PathBuf>> {
    let mut rows: Vec<Row> = Vec::new();
    for s in summaries {
        let decomposition = serde_json::to_string(&s.decomposition)?;
        for o in &s.objects {
            if rows.iter().any(|r| r.decomposition == decomposition && r.object == o.object) {
                continue;
            }
            let error = o.geometry.surface_error;
            rows.push(Row {
                decomposition: decomposition.clone(),
                object: o.object.clone(),
                parts: o.geometry.hull_count,
                volume_ratio: o.geometry.hull_volume_ratio,
                excess: error.map(|e| e.excess),
                missing: error.map(|e| e.missing),
            });
        }
    }
    let mut md = String::from(
        "| decomposition | object | parts | hull/mesh volume | excess p50 / p95 / max (mm) | > 1 mm | missing p50 / p95 / max (mm) | > 1 mm |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "decomposition,object,parts,hull_volume_ratio,excess_p50_mm,excess_p95_mm,excess_max_mm,excess_beyond_1mm,missing_p50_mm,missing_p95_mm,missing_max_mm,missing_beyond_1mm\n",
    );
    let figures = |d: Option<Distances>| d.map_or("–".to_string(), |d| format!("{:.2} / {:.2} / {:.1}", d.p50_mm, d.p95_mm, d.max_mm));
    let share = |d: Option<Distances>| d.map_or("–".to_string(), |d| format!("{:.1} %", 100.0 * d.beyond_1mm));
    let numbers = |d: Option<Distances>| d.map_or(",,,".to_string(), |d| format!("{},{},{},{}", d.p50_mm, d.p95_mm, d.max_mm, d.beyond_1mm));
    for r in &rows {
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {:.3} | {} | {} | {} | {} |",
            r.decomposition,
            r.object,
            r.parts,
            r.volume_ratio,
            figures(r.excess),
            share(r.excess),
            figures(r.missing),
            share(r.missing)
        );
        let _ = writeln!(
            csv,
            "\"{}\",\"{}\",{},{},{},{}",
            r.decomposition.replace('"', "\"\""),
            r.object,
            r.parts,
            r.volume_ratio,
            numbers(r.excess),
            numbers(r.missing)
        );
    }
    let written = [(out.join("geometry.md"), md), (out.join("geometry.csv"), csv)];
    for (path, text) in &written {
        crate::atomic::write_atomic(path, text.as_bytes())?;
    }
    Ok(written.into_iter().map(|(p, _)| p).collect())
}
