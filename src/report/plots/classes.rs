//! The success rate per object class: a bar per model in each class, its Wilson 95 % interval,
//! its n above it (upright where it is wider than the bar, left to the table where even that does
//! not fit).

use anyhow::Result;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotData;
use super::figure::{self, Area, Key, Mark, err, pt, upt};
use super::palette;

/// The share of a class's width its bars take, and of a bar's slot its bar.
const GROUP: f64 = 0.8;
const BAR: f64 = 0.9;
/// Between the top of an error bar and its n.
const N_GAP_PT: f64 = 1.5;
const Y_LABELS_PT: f64 = 30.0;

pub fn draw(data: &PlotData, root: &Area<'_>) -> Result<bool> {
    let mut classes: Vec<&String> = data.success_by_class.iter().flat_map(|m| m.keys()).collect();
    classes.sort();
    classes.dedup();
    if classes.is_empty() {
        return Ok(false);
    }
    let drawn: Vec<usize> = (0..data.models.len()).filter(|&m| !data.success_by_class[m].is_empty()).collect();
    let keys: Vec<Key> = drawn.iter().map(|&m| Key { label: data.models[m].clone(), colour: palette::model(m), mark: Mark::Square }).collect();
    // Each bar's n lies above it where it fits the bar, upright where it fits only its slot,
    // and is left to the table where bars are narrower than a line of text.
    let slot = GROUP / data.models.len() as f64;
    let width_px = root.dim_in_pixel().0 as f64 - pt(Y_LABELS_PT + 9.0) as f64;
    let (slot_px, bar_px) = (width_px / classes.len() as f64 * slot, width_px / classes.len() as f64 * slot * BAR);
    let small = figure::font(figure::SMALL_PT);
    let mut widest = 0;
    for rate in data.success_by_class.iter().flat_map(|m| m.values()) {
        widest = widest.max(root.estimate_text_size(&rate.n.to_string(), &small).map_err(err)?.0 as i32);
    }
    let line_px = pt(figure::SMALL_PT * 1.2);
    let n_labels = match (widest as f64 <= bar_px, line_px as f64 <= 0.95 * slot_px) {
        (true, _) => Some(small.pos(Pos::new(HPos::Center, VPos::Bottom))),
        (false, true) => Some(small.transform(FontTransform::Rotate270).pos(Pos::new(HPos::Left, VPos::Center))),
        (false, false) => None,
    };
    let title = if n_labels.is_some() { "Success per class (Wilson 95 %, n above bars)" } else { "Success per class (Wilson 95 %; n in the table)" };
    let area = figure::frame(root, title, &keys)?;
    let label_px = match (&n_labels, widest as f64 <= bar_px) {
        (None, _) => 0,
        (Some(_), true) => line_px + pt(N_GAP_PT),
        (Some(_), false) => widest + pt(N_GAP_PT),
    };
    // The axis goes on above 100 % by what the tallest n needs over a full bar.
    let plot_px = area.dim_in_pixel().1 as f64 - pt(figure::X_LABELS_PT + 2.0 + 3.0) as f64;
    let top = 100.0 * plot_px / (plot_px - label_px as f64 - pt(1.0) as f64);

    let mut chart = figure::chart(&area, figure::categories(classes.len()), 0.0..top, (figure::X_LABELS_PT, Y_LABELS_PT))?;
    // Above 100 % the axis only makes room for the n labels: no tick there.
    figure::draw_category_mesh(&mut chart, &classes, "success (%)", Some(&|v| if *v <= 100.0 + 1e-9 { format!("{v:.0}") } else { String::new() }))?;
    for &m in &drawn {
        let left = |c: usize| c as f64 - GROUP / 2.0 + m as f64 * slot + slot * (1.0 - BAR) / 2.0;
        let middle = |c: usize| left(c) + slot * BAR / 2.0;
        let rates: Vec<(usize, crate::report::stats::Rate)> =
            classes.iter().enumerate().filter_map(|(c, class)| Some((c, *data.success_by_class[m].get(*class)?))).collect();
        let colour = palette::model(m);
        chart
            .draw_series(rates.iter().map(|(c, r)| Rectangle::new([(left(*c), 0.0), (left(*c) + slot * BAR, 100.0 * r.rate)], colour.filled())))
            .map_err(err)?;
        let whisker = BLACK.stroke_width(upt(0.6));
        let cap = upt(2.0).min((bar_px * 0.6) as u32);
        chart
            .draw_series(rates.iter().map(|(c, r)| ErrorBar::new_vertical(middle(*c), 100.0 * r.low, 100.0 * r.rate, 100.0 * r.high, whisker, cap)))
            .map_err(err)?;
        if let Some(style) = &n_labels {
            chart
                .draw_series(
                    rates.iter().map(|(c, r)| EmptyElement::at((middle(*c), 100.0 * r.high)) + Text::new(r.n.to_string(), (0, -pt(N_GAP_PT)), style.clone())),
                )
                .map_err(err)?;
        }
    }
    Ok(true)
}
