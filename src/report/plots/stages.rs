//! Where grasps failed: per model, its failures as shares of all its grasps, stacked by stage in
//! the order a trial meets them. The axis ends just above the largest total; a report without a
//! failure has no such plot.

use anyhow::Result;
use plotters::prelude::*;

use super::PlotData;
use super::figure::{self, Area, Key, Mark, err};
use super::palette;

pub fn draw(data: &PlotData, root: &Area<'_>) -> Result<bool> {
    if data.stages.iter().all(|(grasps, _)| *grasps == 0) {
        return Ok(false);
    }
    let mut stages: Vec<&String> = data.stages.iter().flat_map(|(_, failed)| failed.iter().filter(|(_, n)| **n > 0).map(|(s, _)| s)).collect();
    stages.sort_by_key(|s| palette::stage_order(s));
    stages.dedup();
    if stages.is_empty() {
        return Ok(false);
    }
    let share = |m: usize, stage: &str| {
        let (grasps, failed) = &data.stages[m];
        if *grasps == 0 { 0.0 } else { 100.0 * failed.get(stage).copied().unwrap_or(0) as f64 / *grasps as f64 }
    };
    let n = data.models.len();
    let largest = (0..n).map(|m| stages.iter().map(|s| share(m, s)).sum::<f64>()).fold(0.0, f64::max);
    // Whole tens, at least one: a run that failed 3 % of its grasps is not drawn on 0–100.
    // (less a hair: a sum of shares such as 20.000000000000004 is 20 %)
    let top = ((largest / 10.0 - 1e-9).ceil() * 10.0).clamp(10.0, 100.0);

    let keys: Vec<Key> = stages.iter().map(|s| Key { label: s.to_string(), colour: palette::stage(s), mark: Mark::Square }).collect();
    let area = figure::frame(root, "Failures by stage (% of each model's grasps)", &keys)?;
    let mut chart = figure::chart(&area, figure::categories(n), 0.0..top, (figure::X_LABELS_PT, 24.0))?;
    figure::draw_category_mesh(&mut chart, &data.models, "failed (%)", Some(&|v| format!("{v:.0}")))?;
    let mut bottom = vec![0.0; n];
    for stage in &stages {
        let colour = palette::stage(stage);
        let bars: Vec<Rectangle<(f64, f64)>> = (0..n)
            .filter(|&m| share(m, stage) > 0.0)
            .map(|m| {
                let bar = Rectangle::new([(m as f64 - 0.3, bottom[m]), (m as f64 + 0.3, bottom[m] + share(m, stage))], colour.filled());
                bottom[m] += share(m, stage);
                bar
            })
            .collect();
        chart.draw_series(bars).map_err(err)?;
    }
    Ok(true)
}
