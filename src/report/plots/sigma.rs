//! σ_min of the grasp matrix against the wrench-space volume of each successful grasp, log–log
//! with a tick per decade, a colour per model.

use anyhow::Result;
use plotters::prelude::*;

use super::PlotData;
use super::figure::{self, Area, Key, Mark, err, upt};
use super::palette;

/// The axis beyond its outer decades, in decades: no point sits on an axis, and the two axes' first
/// labels do not meet in the corner.
const PAD_DECADES: f64 = 0.15;

/// Whole decades around `values`, and a tick at each, so that labels below 1 exist.
fn decades(values: impl Iterator<Item = f64>) -> (std::ops::Range<f64>, Vec<f64>) {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil().max(lo.log10().floor() + 1.0) as i32);
    let range = 10f64.powf(first as f64 - PAD_DECADES)..10f64.powf(last as f64 + PAD_DECADES);
    (range, (first..=last).map(|k| 10f64.powi(k)).collect())
}

/// A decade in at most four characters (0.01, 0.1, 1, 10, 100, 1e3, 1e-3), so that the labels
/// and the axis title beside them fit the axis's margin.
fn decade_label(v: &f64) -> String {
    if (0.01..1000.0).contains(v) { format!("{v}") } else { format!("{v:.0e}") }
}

pub fn draw(data: &PlotData, root: &Area<'_>) -> Result<bool> {
    let all: Vec<(f64, f64)> = data.sigma.iter().flatten().copied().collect();
    if all.is_empty() {
        return Ok(false);
    }
    let drawn: Vec<usize> = (0..data.models.len()).filter(|&m| !data.sigma[m].is_empty()).collect();
    let keys: Vec<Key> =
        drawn.iter().map(|&m| Key { label: format!("{} (n={})", data.models[m], data.sigma[m].len()), colour: palette::model(m), mark: Mark::Dot }).collect();
    let area = figure::frame(root, "Grasp matrix: σ_min against wrench-space volume", &keys)?;
    let ((x_range, x_ticks), (y_range, y_ticks)) = (decades(all.iter().map(|p| p.0)), decades(all.iter().map(|p| p.1)));
    let mut chart = figure::chart(&area, x_range.log_scale().with_key_points(x_ticks), y_range.log_scale().with_key_points(y_ticks), (22.0, 30.0))?;
    figure::draw_mesh(chart.configure_mesh().x_desc("σ_min").y_desc("wrench-space volume").x_label_formatter(&decade_label).y_label_formatter(&decade_label))?;
    for &m in &drawn {
        let colour = palette::model(m);
        chart.draw_series(data.sigma[m].iter().map(|p| Circle::new(*p, upt(1.0), colour.mix(0.6).filled()))).map_err(err)?;
    }
    Ok(true)
}
