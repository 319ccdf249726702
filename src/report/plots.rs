//! Plots of a model comparison, each as SVG and as a PNG of 300 pixels per inch (the SVG's 100
//! px/in, drawn at 3×): the EMD of every object per model, σ_min against wrench-space volume
//! (log–log, decade ticks) per model, the success rate per class with Wilson 95 % error bars and
//! each bar's n, and the failure stages per model (stacked shares). Legends list the series
//! drawn only. Text uses the bundled DejaVu Sans (assets/fonts), so nothing is needed from the
//! system.

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::report::paper::{ModelRow, ModelRun};
use crate::report::summary::RunSummary;

const FONT: &str = "sans-serif";
/// The figure in SVG pixels (100 per inch: 9 × 6 in).
const SIZE: (u32, u32) = (900, 600);
/// PNG pixels per SVG pixel: 300 per inch.
const PNG_SCALE: f64 = 3.0;

/// Sizes of text, margins and marks, in pixels of the backend drawn on.
#[derive(Clone, Copy)]
struct Px(f64);

impl Px {
    fn u(self, v: u32) -> u32 {
        (v as f64 * self.0).round() as u32
    }
    fn i(self, v: i32) -> i32 {
        (v as f64 * self.0).round() as i32
    }
    fn font(self, size: u32) -> (&'static str, u32) {
        (FONT, self.u(size))
    }
}

/// The data the plots need beyond the table rows.
pub struct PlotData {
    pub rows: Vec<ModelRow>,
    /// Per model: (object, EMD mean, dataset-baseline mean).
    pub emd: Vec<Vec<(String, f64, f64)>>,
    /// Per model: (σ_min, wrench-space volume) of its successful grasps with both > 0.
    pub sigma: Vec<Vec<(f64, f64)>>,
    /// Per model: its grasps, and its failed ones by stage.
    pub stages: Vec<(u64, std::collections::BTreeMap<String, u64>)>,
}

impl PlotData {
    /// The runs' data, their summaries already read.
    pub fn read(runs: &[ModelRun], summaries: &[RunSummary], rows: Vec<ModelRow>) -> Result<PlotData> {
        let mut emd = Vec::new();
        let mut sigma = Vec::new();
        let mut stages = Vec::new();
        for (run, summary) in runs.iter().zip(summaries) {
            stages.push((summary.total.grasps, summary.total.failed_stages.clone()));
            emd.push(summary.objects.iter().filter_map(|o| o.emd.as_ref().map(|e| (o.object.clone(), e.to_dataset.mean, e.dataset_baseline.mean))).collect());
            let mut points = Vec::new();
            crate::report::jsonl::for_each_record(&run.dir.join(crate::report::RESULTS_FILE), |r, _| {
                if let (true, Some(q)) = (r.success, &r.quality)
                    && q.sigma_min > 0.0
                    && q.wrench_space_volume > 0.0
                {
                    points.push((q.sigma_min, q.wrench_space_volume));
                }
                Ok(())
            })?;
            sigma.push(points);
        }
        Ok(PlotData { rows, emd, sigma, stages })
    }
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, bytes);
    });
}

/// The plots, by name in drawing order.
const PLOTS: [(&str, Plot); 4] = [("emd", Plot::Emd), ("sigma", Plot::Sigma), ("success_by_class", Plot::Classes), ("failure_stages", Plot::Stages)];

/// One plot drawn as SVG text (what the HTML report inlines).
pub struct SvgPlot {
    pub name: &'static str,
    pub svg: String,
}

/// Every plot there is something to draw for, as SVG.
pub fn svg_plots(data: &PlotData) -> Result<Vec<SvgPlot>> {
    register_font();
    let mut drawn = Vec::new();
    for (name, plot) in PLOTS {
        let mut svg = String::new();
        let has_data = {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            let has_data = plot.draw(data, &root, Px(1.0))?;
            root.present().map_err(|e| anyhow!("{name}.svg: {e}"))?;
            has_data
        };
        if has_data {
            drawn.push(SvgPlot { name, svg });
        }
    }
    Ok(drawn)
}

/// Writes every plot drawn (`svgs`, from [`svg_plots`]) as .svg and .png into `out`, removing an
/// earlier report's plot that has no data now; returns the files written.
pub fn write_plots(data: &PlotData, svgs: &[SvgPlot], out: &Path) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    for (name, plot) in PLOTS {
        let svg_path = out.join(format!("{name}.svg"));
        let png_path = out.join(format!("{name}.png"));
        let Some(drawn) = svgs.iter().find(|p| p.name == name) else {
            let _ = std::fs::remove_file(&svg_path);
            let _ = std::fs::remove_file(&png_path);
            continue;
        };
        crate::atomic::write_atomic(&svg_path, drawn.svg.as_bytes())?;
        {
            let px = Px(PNG_SCALE);
            let root = BitMapBackend::new(&png_path, (px.u(SIZE.0), px.u(SIZE.1))).into_drawing_area();
            plot.draw(data, &root, px)?;
            root.present().map_err(|e| anyhow!("{}: {e}", png_path.display()))?;
        }
        written.extend([png_path, svg_path]);
    }
    Ok(written)
}

#[derive(Clone, Copy)]
enum Plot {
    Emd,
    Sigma,
    Classes,
    Stages,
}

impl Plot {
    /// Draws the plot; `false` when there is nothing to plot (e.g. no EMD without labels).
    fn draw<DB: DrawingBackend>(self, data: &PlotData, root: &DrawingArea<DB, Shift>, px: Px) -> Result<bool>
    where
        DB::ErrorType: 'static,
    {
        match self {
            Plot::Emd => draw_emd(data, root, px),
            Plot::Sigma => draw_sigma(data, root, px),
            Plot::Classes => draw_classes(data, root, px),
            Plot::Stages => draw_stages(data, root, px),
        }
    }
}

fn colour(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] =
        [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40), RGBColor(148, 103, 189), RGBColor(140, 86, 75)];
    PALETTE[i % PALETTE.len()]
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plot: {e}")
}

/// Every object's EMD per model (dots), the dataset baseline (crosses).
fn draw_emd<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>, px: Px) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let values: Vec<f64> = data.emd.iter().flatten().flat_map(|(_, a, b)| [*a, *b]).collect();
    if values.is_empty() {
        return Ok(false);
    }
    root.fill(&WHITE).map_err(err)?;
    let top = values.iter().cloned().fold(0.0, f64::max) * 1.1;
    let n = data.rows.len();
    let names: Vec<String> = data.rows.iter().map(|r| r.model.clone()).collect();
    let mut chart = ChartBuilder::on(root)
        .caption("EMD to the dataset's good grasps per object (× dataset baseline)", px.font(24))
        .margin(px.u(20))
        .x_label_area_size(px.u(40))
        .y_label_area_size(px.u(60))
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| names.get(x.round() as usize).cloned().unwrap_or_default())
        .y_desc("EMD")
        .label_style(px.font(16))
        .axis_desc_style(px.font(16))
        .draw()
        .map_err(err)?;
    for (i, objects) in data.emd.iter().enumerate() {
        let spread = |k: usize| i as f64 + 0.3 * ((k as f64 + 0.5) / objects.len().max(1) as f64 - 0.5);
        chart.draw_series(objects.iter().enumerate().map(|(k, (_, emd, _))| Circle::new((spread(k), *emd), px.u(5), colour(i).filled()))).map_err(err)?;
        chart.draw_series(objects.iter().enumerate().map(|(k, (_, _, base))| Cross::new((spread(k), *base), px.u(4), BLACK))).map_err(err)?;
    }
    Ok(true)
}

/// σ_min against wrench-space volume, log–log, one colour per model.
fn draw_sigma<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>, px: Px) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let all: Vec<(f64, f64)> = data.sigma.iter().flatten().copied().collect();
    if all.is_empty() {
        return Ok(false);
    }
    root.fill(&WHITE).map_err(err)?;
    // Whole decades, one tick each, so that labels below 1 exist and never crowd.
    let decades = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = all.iter().map(f).fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil().max(lo.log10().floor() + 1.0) as i32);
        (10f64.powi(first)..10f64.powi(last), (first..=last).map(|k| 10f64.powi(k)).collect::<Vec<f64>>())
    };
    let ((x_range, x_ticks), (y_range, y_ticks)) = (decades(|p| p.0), decades(|p| p.1));
    let mut chart = ChartBuilder::on(root)
        .caption("Grasp matrix: σ_min against wrench-space volume", px.font(24))
        .margin(px.u(20))
        .x_label_area_size(px.u(50))
        .y_label_area_size(px.u(80))
        .build_cartesian_2d(x_range.log_scale().with_key_points(x_ticks), y_range.log_scale().with_key_points(y_ticks))
        .map_err(err)?;
    let decade = |v: &f64| if (1e-3..1e4).contains(v) { format!("{v}") } else { format!("{v:.0e}") };
    chart
        .configure_mesh()
        .x_desc("σ_min")
        .y_desc("wrench-space volume (product of σ)")
        .x_label_formatter(&decade)
        .y_label_formatter(&decade)
        .label_style(px.font(16))
        .axis_desc_style(px.font(16))
        .draw()
        .map_err(err)?;
    for (i, points) in data.sigma.iter().enumerate().filter(|(_, points)| !points.is_empty()) {
        let dot = px.u(3);
        chart
            .draw_series(points.iter().map(|p| Circle::new(*p, dot, colour(i).mix(0.6).filled())))
            .map_err(err)?
            .label(format!("{} (n={})", data.rows[i].model, points.len()))
            .legend(move |(x, y)| Circle::new((x, y), dot + 2, colour(i).filled()));
    }
    legend(&mut chart, px, SeriesLabelPosition::LowerRight)?;
    Ok(true)
}

/// The series' legend: only the series drawn, its markers sized for the backend.
fn legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    px: Px,
    position: SeriesLabelPosition,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .legend_area_size(px.u(25))
        .margin(px.u(10))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(px.font(15))
        .draw()
        .map_err(err)
}

/// Success rate per class, one bar per model in each class group.
fn draw_classes<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>, px: Px) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let mut classes: Vec<String> = data.rows.iter().flat_map(|r| r.success_by_class.keys().cloned()).collect();
    classes.sort();
    classes.dedup();
    if classes.is_empty() {
        return Ok(false);
    }
    root.fill(&WHITE).map_err(err)?;
    let (n_classes, n_models) = (classes.len(), data.rows.len());
    let mut chart = ChartBuilder::on(root)
        .caption("Success rate per class (Wilson 95 % intervals; n above each bar)", px.font(24))
        .margin(px.u(20))
        .x_label_area_size(px.u(40))
        .y_label_area_size(px.u(60))
        .build_cartesian_2d(-0.5..(n_classes as f64 - 0.5), 0.0..110.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(n_classes)
        .x_label_formatter(&|x| classes.get(x.round() as usize).cloned().unwrap_or_default())
        .y_desc("success (%)")
        .y_labels(6)
        .y_label_formatter(&|v| if *v <= 100.0 { format!("{v:.0}") } else { String::new() })
        .label_style(px.font(16))
        .axis_desc_style(px.font(16))
        .draw()
        .map_err(err)?;
    let width = 0.8 / n_models as f64;
    for (m, row) in data.rows.iter().enumerate().filter(|(_, row)| !row.success_by_class.is_empty()) {
        let bar = |c: usize| c as f64 - 0.4 + m as f64 * width;
        let rates: Vec<(usize, crate::report::stats::Rate)> =
            classes.iter().enumerate().filter_map(|(c, class)| Some((c, *row.success_by_class.get(class)?))).collect();
        let (size, legend) = (px.i(5), px.i(10));
        chart
            .draw_series(rates.iter().map(|(c, r)| Rectangle::new([(bar(*c), 0.0), (bar(*c) + width * 0.9, 100.0 * r.rate)], colour(m).filled())))
            .map_err(err)?
            .label(row.model.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - size), (x + legend, y + size)], colour(m).filled()));
        let middle = |c: usize| bar(c) + width * 0.45;
        chart
            .draw_series(
                rates
                    .iter()
                    .map(|(c, r)| ErrorBar::new_vertical(middle(*c), 100.0 * r.low, 100.0 * r.rate, 100.0 * r.high, BLACK.stroke_width(px.u(1)), px.u(6))),
            )
            .map_err(err)?;
        chart.draw_series(rates.iter().map(|(c, r)| Text::new(format!("{}", r.n), (bar(*c), 100.0 * r.high + 2.5), px.font(11)))).map_err(err)?;
    }
    legend(&mut chart, px, SeriesLabelPosition::UpperRight)?;
    Ok(true)
}

/// Each model's grasps as shares: held, then failed by stage, stacked.
fn draw_stages<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>, px: Px) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let mut stages: Vec<String> = data.stages.iter().flat_map(|(_, s)| s.keys().cloned()).collect();
    stages.sort();
    stages.dedup();
    if data.stages.iter().all(|(grasps, _)| *grasps == 0) {
        return Ok(false);
    }
    root.fill(&WHITE).map_err(err)?;
    let names: Vec<String> = data.rows.iter().map(|r| r.model.clone()).collect();
    let n = names.len();
    let mut chart = ChartBuilder::on(root)
        .caption("Where grasps failed, per model (share of its grasps)", px.font(24))
        .margin(px.u(20))
        .x_label_area_size(px.u(40))
        .y_label_area_size(px.u(60))
        // Room on the right for the legend, beside the bars.
        .build_cartesian_2d(-0.5..(n as f64 + 0.4), 0.0..100.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(n + 1)
        .x_label_formatter(&|x| names.get(x.round() as usize).cloned().unwrap_or_default())
        .y_desc("grasps (%)")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(px.font(16))
        .axis_desc_style(px.font(16))
        .draw()
        .map_err(err)?;
    let held: Vec<f64> = data.stages.iter().map(|(grasps, failed)| *grasps as f64 - failed.values().sum::<u64>() as f64).collect();
    let segments = std::iter::once(("held".to_string(), held))
        .chain(stages.iter().map(|stage| (stage.clone(), data.stages.iter().map(|(_, failed)| failed.get(stage).copied().unwrap_or(0) as f64).collect())));
    let mut bottom = vec![0.0; n];
    let size = px.i(5);
    for (k, (stage, counts)) in segments.enumerate() {
        if counts.iter().all(|&c| c == 0.0) {
            continue;
        }
        let bars: Vec<Rectangle<(f64, f64)>> = (0..n)
            .filter(|&m| data.stages[m].0 > 0)
            .map(|m| {
                let share = 100.0 * counts[m] / data.stages[m].0 as f64;
                let bar = Rectangle::new([(m as f64 - 0.35, bottom[m]), (m as f64 + 0.35, bottom[m] + share)], colour(k).filled());
                bottom[m] += share;
                bar
            })
            .collect();
        chart.draw_series(bars).map_err(err)?.label(stage).legend(move |(x, y)| Rectangle::new([(x, y - size), (x + 2 * size, y + size)], colour(k).filled()));
    }
    legend(&mut chart, px, SeriesLabelPosition::UpperRight)?;
    Ok(true)
}
