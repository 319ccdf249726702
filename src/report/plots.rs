//! Plots of a model comparison, each as PNG and SVG: the EMD of every object per model, σ_min
//! against wrench-space volume (log–log) per model, and the success rate per class. Text uses the
//! bundled DejaVu Sans (assets/fonts), so nothing is needed from the system.

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::report::paper::{ModelRow, ModelRun};

const FONT: &str = "sans-serif";
const SIZE: (u32, u32) = (900, 600);

/// The data the plots need beyond the table rows.
pub struct PlotData {
    pub rows: Vec<ModelRow>,
    /// Per model: (object, EMD mean, dataset-baseline mean).
    pub emd: Vec<Vec<(String, f64, f64)>>,
    /// Per model: (σ_min, wrench-space volume) of its successful grasps with both > 0.
    pub sigma: Vec<Vec<(f64, f64)>>,
}

impl PlotData {
    pub fn read(runs: &[ModelRun], rows: Vec<ModelRow>) -> Result<PlotData> {
        let mut emd = Vec::new();
        let mut sigma = Vec::new();
        for run in runs {
            let summary = run.summary()?;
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
        Ok(PlotData { rows, emd, sigma })
    }
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, bytes);
    });
}

/// Writes emd, sigma and success_by_class as .png and .svg into `out`; returns the files written.
pub fn write_plots(data: &PlotData, out: &Path) -> Result<Vec<std::path::PathBuf>> {
    register_font();
    let mut written = Vec::new();
    for (name, plot) in [("emd", Plot::Emd), ("sigma", Plot::Sigma), ("success_by_class", Plot::Classes)] {
        let svg_path = out.join(format!("{name}.svg"));
        let png_path = out.join(format!("{name}.png"));
        let drawn = {
            let root = SVGBackend::new(&svg_path, SIZE).into_drawing_area();
            let drawn = plot.draw(data, &root)?;
            root.present().map_err(|e| anyhow!("{}: {e}", svg_path.display()))?;
            drawn
        };
        if !drawn {
            let _ = std::fs::remove_file(&svg_path);
            continue;
        }
        {
            let root = BitMapBackend::new(&png_path, SIZE).into_drawing_area();
            plot.draw(data, &root)?;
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
}

impl Plot {
    /// Draws the plot; `false` when there is nothing to plot (e.g. no EMD without labels).
    fn draw<DB: DrawingBackend>(self, data: &PlotData, root: &DrawingArea<DB, Shift>) -> Result<bool>
    where
        DB::ErrorType: 'static,
    {
        match self {
            Plot::Emd => draw_emd(data, root),
            Plot::Sigma => draw_sigma(data, root),
            Plot::Classes => draw_classes(data, root),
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
fn draw_emd<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>) -> Result<bool>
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
        .caption("EMD to the dataset's good grasps per object (× dataset baseline)", (FONT, 24))
        .margin(20)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| names.get(x.round() as usize).cloned().unwrap_or_default())
        .y_desc("EMD")
        .label_style((FONT, 16))
        .draw()
        .map_err(err)?;
    for (i, objects) in data.emd.iter().enumerate() {
        let spread = |k: usize| i as f64 + 0.3 * ((k as f64 + 0.5) / objects.len().max(1) as f64 - 0.5);
        chart.draw_series(objects.iter().enumerate().map(|(k, (_, emd, _))| Circle::new((spread(k), *emd), 5, colour(i).filled()))).map_err(err)?;
        chart.draw_series(objects.iter().enumerate().map(|(k, (_, _, base))| Cross::new((spread(k), *base), 4, BLACK))).map_err(err)?;
    }
    Ok(true)
}

/// σ_min against wrench-space volume, log–log, one colour per model.
fn draw_sigma<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let all: Vec<(f64, f64)> = data.sigma.iter().flatten().copied().collect();
    if all.is_empty() {
        return Ok(false);
    }
    root.fill(&WHITE).map_err(err)?;
    let range = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = all.iter().map(f).fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        (lo / 2.0)..(hi * 2.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption("Grasp matrix: σ_min against wrench-space volume", (FONT, 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(range(|p| p.0).log_scale(), range(|p| p.1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("σ_min")
        .y_desc("wrench-space volume (product of σ)")
        .x_label_formatter(&|v| format!("{v:.2}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT, 16))
        .draw()
        .map_err(err)?;
    for (i, points) in data.sigma.iter().enumerate() {
        chart
            .draw_series(points.iter().map(|p| Circle::new(*p, 3, colour(i).mix(0.6).filled())))
            .map_err(err)?
            .label(data.rows[i].model.clone())
            .legend(move |(x, y)| Circle::new((x, y), 5, colour(i).filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).label_font((FONT, 16)).draw().map_err(err)?;
    Ok(true)
}

/// Success rate per class, one bar per model in each class group.
fn draw_classes<DB: DrawingBackend>(data: &PlotData, root: &DrawingArea<DB, Shift>) -> Result<bool>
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
        .caption("Success rate per class", (FONT, 24))
        .margin(20)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..(n_classes as f64 - 0.5), 0.0..100.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(n_classes)
        .x_label_formatter(&|x| classes.get(x.round() as usize).cloned().unwrap_or_default())
        .y_desc("success (%)")
        .label_style((FONT, 16))
        .draw()
        .map_err(err)?;
    let width = 0.8 / n_models as f64;
    for (m, row) in data.rows.iter().enumerate() {
        let bars = classes.iter().enumerate().filter_map(|(c, class)| {
            let rate = row.success_by_class.get(class)?.rate;
            let left = c as f64 - 0.4 + m as f64 * width;
            Some(Rectangle::new([(left, 0.0), (left + width * 0.9, 100.0 * rate)], colour(m).filled()))
        });
        chart.draw_series(bars).map_err(err)?.label(row.model.clone()).legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour(m).filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).label_font((FONT, 16)).draw().map_err(err)?;
    Ok(true)
}
