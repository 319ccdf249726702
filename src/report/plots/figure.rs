//! The figure every plot shares: a single column's size, text sizes in points, the title and the
//! legend strip above the data.

use anyhow::{Result, anyhow};
use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// What a plot is drawn on: the SVG backend, the one drawing every format is rendered from.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// SVG user units per typographic point: 288 per inch, fine enough for hairlines and error-bar
/// caps on integer coordinates.
const UNITS_PER_PT: f64 = 4.0;
/// A paper's single column: 3.5 in wide.
pub const WIDTH_IN: f64 = 3.5;
pub const HEIGHT_IN: f64 = 2.625;
/// The figure in SVG user units.
pub const SIZE: (u32, u32) = ((WIDTH_IN * 72.0 * UNITS_PER_PT) as u32, (HEIGHT_IN * 72.0 * UNITS_PER_PT) as u32);

/// Text sizes, in points at the figure's printed size.
pub const TITLE_PT: f64 = 8.5;
pub const LABEL_PT: f64 = 8.0;
/// The smallest text: each bar's n. A journal's minimum is 6–7 pt.
pub const SMALL_PT: f64 = 7.0;

const FONT: &str = "sans-serif";

/// A length in points, in the backend's units.
pub fn pt(points: f64) -> i32 {
    (points * UNITS_PER_PT).round() as i32
}

/// [`pt`] for the builder's sizes, which are unsigned.
pub fn upt(points: f64) -> u32 {
    pt(points).max(0) as u32
}

/// plotters sizes a font by its line height, 1.24 em (its SVG backend writes size ÷ 1.24).
const LINE_PER_EM: f64 = 1.24;

/// The bundled font with an em of `points`.
pub fn font(points: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, points * LINE_PER_EM * UNITS_PER_PT).into_font())
}

pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, super::render::DEJAVU_SANS);
    });
}

/// The SVG with its printed size in inches (plotters writes its user units as pixels), so that it
/// prints at a column's width and scales in a page that sets its width.
pub fn physical_size(svg: &str) -> String {
    let drawn = format!("width=\"{}\" height=\"{}\"", SIZE.0, SIZE.1);
    svg.replacen(&drawn, &format!("width=\"{WIDTH_IN}in\" height=\"{HEIGHT_IN}in\""), 1)
}

pub fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plot: {e}")
}

/// A legend entry: its mark and label.
pub struct Key {
    pub label: String,
    pub colour: RGBColor,
    pub mark: Mark,
}

#[derive(Clone, Copy)]
pub enum Mark {
    Square,
    Dot,
    Cross,
}

/// Space around the figure's edges.
const EDGE_PT: f64 = 3.0;
/// A legend row's height, and the gap between its entries.
const KEY_ROW_PT: f64 = 10.0;
const KEY_GAP_PT: f64 = 7.0;
const SWATCH_PT: f64 = 5.5;

/// Draws the title and the legend (rows of keys, wrapped to the width) at the top of `root`;
/// returns the area below them, the chart's. The legend never shares space with data.
pub fn frame<'a>(root: &Area<'a>, title: &str, keys: &[Key]) -> Result<Area<'a>> {
    root.fill(&WHITE).map_err(err)?;
    let width = root.dim_in_pixel().0 as i32;
    let title_style = font(TITLE_PT).pos(Pos::new(HPos::Center, VPos::Top));
    root.draw(&Text::new(title.to_string(), (width / 2, pt(EDGE_PT)), title_style)).map_err(err)?;
    let rows = key_rows(root, keys, width - 2 * pt(EDGE_PT))?;
    let top = pt(EDGE_PT + TITLE_PT * 1.3);
    for (r, row) in rows.iter().enumerate() {
        let row_width: i32 = row.iter().map(|(_, w)| w).sum::<i32>() - pt(KEY_GAP_PT);
        let mut x = (width - row_width) / 2;
        let y = top + pt(KEY_ROW_PT * (r as f64 + 0.5));
        for (key, entry_width) in row {
            draw_key(root, key, x, y)?;
            x += entry_width;
        }
    }
    let used = top + pt(KEY_ROW_PT) * rows.len() as i32 + pt(2.0);
    Ok(root.split_vertically(used).1)
}

/// Keys laid out in rows that fit `width`, each with the width it takes (gap included).
fn key_rows<'k>(root: &Area<'_>, keys: &'k [Key], width: i32) -> Result<Vec<Vec<(&'k Key, i32)>>> {
    let mut rows: Vec<Vec<(&Key, i32)>> = Vec::new();
    let mut used = 0;
    for key in keys {
        let (text, _) = root.estimate_text_size(&key.label, &font(LABEL_PT)).map_err(err)?;
        let entry = pt(SWATCH_PT + 2.0 + KEY_GAP_PT) + text as i32;
        if rows.is_empty() || used + entry - pt(KEY_GAP_PT) > width {
            rows.push(Vec::new());
            used = 0;
        }
        rows.last_mut().expect("a row").push((key, entry));
        used += entry;
    }
    Ok(rows)
}

fn draw_key(root: &Area<'_>, key: &Key, x: i32, y: i32) -> Result<()> {
    let half = pt(SWATCH_PT / 2.0);
    let centre = (x + half, y);
    match key.mark {
        Mark::Square => root.draw(&Rectangle::new([(x, y - half), (x + 2 * half, y + half)], key.colour.filled())),
        Mark::Dot => root.draw(&Circle::new(centre, half, key.colour.filled())),
        Mark::Cross => root.draw(&Cross::new(centre, half, key.colour.stroke_width(upt(0.6)))),
    }
    .map_err(err)?;
    let style = font(LABEL_PT).pos(Pos::new(HPos::Left, VPos::Center));
    root.draw(&Text::new(key.label.clone(), (x + pt(SWATCH_PT + 2.0), y), style)).map_err(err)
}

/// A chart on the SVG backend over the x and y coordinates.
pub type Chart<'b, 'a, X, Y> = ChartContext<'b, SVGBackend<'a>, Cartesian2d<X, Y>>;

/// The chart under the title and legend, with room for the axes' labels: `labels_pt` below and
/// to the left.
pub fn chart<'b, 'a, X: AsRangedCoord, Y: AsRangedCoord>(
    area: &'b Area<'a>,
    x: X,
    y: Y,
    (below_pt, left_pt): (f64, f64),
) -> Result<Chart<'b, 'a, X::CoordDescType, Y::CoordDescType>> {
    ChartBuilder::on(area)
        .margin_top(upt(2.0))
        .margin_left(upt(EDGE_PT))
        .margin_right(upt(EDGE_PT * 2.0))
        .margin_bottom(upt(EDGE_PT))
        .x_label_area_size(upt(below_pt))
        .y_label_area_size(upt(left_pt))
        .build_cartesian_2d(x, y)
        .map_err(err)
}

/// The height of a category axis's labels under a chart.
pub const X_LABELS_PT: f64 = 13.0;

/// Categories (models, classes) at 0, 1, …, n − 1, half a slot of room at either end. Asked for
/// `n` labels, plotters puts them at the whole numbers; [`category`] names them.
pub fn categories(n: usize) -> std::ops::Range<f64> {
    -0.5..n as f64 - 0.5
}

/// The name of the category at tick `x`, none between categories.
pub fn category<S: ToString>(names: &[S], x: f64) -> String {
    match (x - x.round()).abs() < 1e-6 {
        true => names.get(x.round() as usize).map(|n| n.to_string()).unwrap_or_default(),
        false => String::new(),
    }
}

/// Draws a chart's axes in the figures' one look: tick labels and axis titles at the label size,
/// faint horizontal grid lines only, after what the plot set on `mesh` (its labels, titles).
pub fn draw_mesh<X, Y>(mesh: &mut MeshStyle<'_, '_, X, Y, SVGBackend<'_>>) -> Result<()>
where
    X: Ranged + ValueFormatter<<X as Ranged>::ValueType>,
    Y: Ranged + ValueFormatter<<Y as Ranged>::ValueType>,
{
    let labels = font(LABEL_PT);
    mesh.label_style(labels.clone())
        .axis_desc_style(labels)
        .bold_line_style(RGBColor(0xDD, 0xDD, 0xDD).stroke_width(upt(0.4)))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.stroke_width(upt(0.6)))
        .draw()
        .map_err(err)
}

/// Draws the axes of a chart over categories (`names` at 0, 1, …, n − 1; see [`categories`]) and
/// a linear y axis titled `y_desc`, its labels written by `y_label` (plotters' own without).
pub fn draw_category_mesh<S: ToString>(
    chart: &mut Chart<'_, '_, RangedCoordf64, RangedCoordf64>,
    names: &[S],
    y_desc: &str,
    y_label: Option<&dyn Fn(&f64) -> String>,
) -> Result<()> {
    let area = chart.plotting_area();
    // A slot less a gap between neighbours' names.
    let width = 0.9 * area.dim_in_pixel().0 as f64 / names.len().max(1) as f64;
    let names: Vec<String> = names.iter().map(|n| fit_width(area, &n.to_string(), width)).collect::<Result<_>>()?;
    let x_label = |x: &f64| category(&names, *x);
    let mut mesh = chart.configure_mesh();
    mesh.disable_x_mesh().x_labels(names.len()).x_label_formatter(&x_label).y_labels(6).y_desc(y_desc);
    if let Some(y_label) = y_label {
        mesh.y_label_formatter(y_label);
    }
    draw_mesh(&mut mesh)
}

/// A category's name cut in the middle until it measures at most `width` backend units at the
/// label size, so that neighbours' names never run into each other (three characters at least).
fn fit_width<C: plotters::coord::CoordTranslate>(area: &DrawingArea<SVGBackend<'_>, C>, name: &str, width: f64) -> Result<String> {
    let font = font(LABEL_PT);
    let mut chars = name.chars().count();
    loop {
        let cut = crate::notice::fit(name, chars);
        if chars <= 3 || area.estimate_text_size(&cut, &font).map_err(err)?.0 as f64 <= width {
            return Ok(cut);
        }
        chars -= 1;
    }
}
