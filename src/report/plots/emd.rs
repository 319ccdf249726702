//! Every object's EMD to the dataset's good grasps, per model (dots), beside the dataset's own
//! baseline for that object (crosses).

use anyhow::Result;
use plotters::prelude::*;

use super::PlotData;
use super::figure::{self, Area, Key, Mark, err, upt};
use super::palette;

pub fn draw(data: &PlotData, root: &Area<'_>) -> Result<bool> {
    let values: Vec<f64> = data.emd.iter().flatten().flat_map(|(_, a, b)| [*a, *b]).collect();
    if values.is_empty() {
        return Ok(false);
    }
    let drawn: Vec<usize> = (0..data.models.len()).filter(|&m| !data.emd[m].is_empty()).collect();
    let mut keys: Vec<Key> = drawn.iter().map(|&m| Key { label: data.models[m].clone(), colour: palette::model(m), mark: Mark::Dot }).collect();
    keys.push(Key { label: "dataset baseline".into(), colour: BLACK, mark: Mark::Cross });
    let area = figure::frame(root, "EMD to the dataset's good grasps, per object", &keys)?;
    let top = values.iter().cloned().fold(0.0, f64::max) * 1.1;
    let n = data.models.len();
    let mut chart = figure::chart(&area, figure::categories(n), 0.0..top, (figure::X_LABELS_PT, 26.0))?;
    figure::draw_category_mesh(&mut chart, &data.models, "EMD", None)?;
    for &m in &drawn {
        let objects = &data.emd[m];
        let spread = |k: usize| m as f64 + 0.3 * ((k as f64 + 0.5) / objects.len() as f64 - 0.5);
        let colour = palette::model(m);
        chart.draw_series(objects.iter().enumerate().map(|(k, (_, emd, _))| Circle::new((spread(k), *emd), upt(1.6), colour.filled()))).map_err(err)?;
        chart
            .draw_series(objects.iter().enumerate().map(|(k, (_, _, base))| Cross::new((spread(k), *base), upt(1.4), BLACK.stroke_width(upt(0.5)))))
            .map_err(err)?;
    }
    Ok(true)
}
