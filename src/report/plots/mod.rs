//! Plots of a model comparison, sized for a paper's single column (3.5 × 2.6 in, every label at
//! 7 pt or more): the EMD of every object per model, σ_min against wrench-space volume (log–log,
//! decade ticks) per model, the success rate per class with Wilson 95 % error bars and each bar's
//! n above it, and where grasps failed per model (failures only, stacked by stage). Each is drawn
//! once as SVG (plotters) and rendered from that SVG to a 300 dpi PNG (resvg) and a vector PDF
//! (svg2pdf), so the three files are one figure. Legends sit in a strip above the data, never on
//! it; models and stages keep one colour-blind-safe colour each in every report (`palette`).
//! Text uses the bundled DejaVu Sans (assets/fonts), so nothing is needed from the system.

mod classes;
mod emd;
mod figure;
mod palette;
mod render;
mod sigma;
mod stages;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use plotters::prelude::*;

use crate::report::paper::{ModelRow, ModelRun};
use crate::report::stats::Rate;
use crate::report::summary::RunSummary;

/// The data the plots draw.
pub struct PlotData {
    /// Model names, in the report's order.
    pub models: Vec<String>,
    /// Per model: its success rate per object class.
    pub success_by_class: Vec<BTreeMap<String, Rate>>,
    /// Per model: (object, EMD mean, dataset-baseline mean).
    pub emd: Vec<Vec<(String, f64, f64)>>,
    /// Per model: (σ_min, wrench-space volume) of its successful grasps with both finite and > 0.
    pub sigma: Vec<Vec<(f64, f64)>>,
    /// Per model: its grasps, and its failed ones by stage.
    pub stages: Vec<(u64, BTreeMap<String, u64>)>,
}

impl PlotData {
    /// The runs' data, their summaries already read.
    pub fn read(runs: &[ModelRun], summaries: &[RunSummary], rows: Vec<ModelRow>) -> Result<PlotData> {
        let mut emd = Vec::new();
        let mut sigma = Vec::new();
        let mut stages = Vec::new();
        for (run, summary) in runs.iter().zip(summaries) {
            stages.push((summary.total.grasps, summary.total.failed_stages.clone()));
            let finite = |e: &&crate::report::summary::EmdReport| e.to_dataset.mean.is_finite() && e.dataset_baseline.mean.is_finite();
            emd.push(
                summary
                    .objects
                    .iter()
                    .filter_map(|o| o.emd.as_ref().filter(|e| finite(e)).map(|e| (o.object.clone(), e.to_dataset.mean, e.dataset_baseline.mean)))
                    .collect(),
            );
            let mut points = Vec::new();
            crate::report::jsonl::for_each_record(&run.dir.join(crate::report::RESULTS_FILE), |r, _| {
                if let (true, Some(q)) = (r.success, &r.quality)
                    && q.sigma_min > 0.0
                    && q.wrench_space_volume > 0.0
                    && q.sigma_min.is_finite()
                    && q.wrench_space_volume.is_finite()
                {
                    points.push((q.sigma_min, q.wrench_space_volume));
                }
                Ok(())
            })?;
            sigma.push(points);
        }
        let models = rows.iter().map(|r| r.model.clone()).collect();
        let success_by_class = rows.into_iter().map(|r| r.success_by_class).collect();
        Ok(PlotData { models, success_by_class, emd, sigma, stages })
    }
}

/// The plots, by name in drawing order.
const PLOTS: [(&str, Plot); 4] = [("emd", Plot::Emd), ("sigma", Plot::Sigma), ("success_by_class", Plot::Classes), ("failure_stages", Plot::Stages)];

/// The files written per plot, beside each other.
const FORMATS: [&str; 3] = ["svg", "png", "pdf"];

#[derive(Clone, Copy)]
enum Plot {
    Emd,
    Sigma,
    Classes,
    Stages,
}

impl Plot {
    /// Draws the plot; `false` when there is nothing to plot (e.g. no EMD without labels).
    fn draw(self, data: &PlotData, root: &figure::Area) -> Result<bool> {
        match self {
            Plot::Emd => emd::draw(data, root),
            Plot::Sigma => sigma::draw(data, root),
            Plot::Classes => classes::draw(data, root),
            Plot::Stages => stages::draw(data, root),
        }
    }
}

/// One plot drawn as SVG text (what the HTML report inlines and the other formats render).
pub struct SvgPlot {
    pub name: &'static str,
    pub svg: String,
}

/// Every plot there is something to draw for, as SVG.
pub fn svg_plots(data: &PlotData) -> Result<Vec<SvgPlot>> {
    figure::register_font();
    let mut drawn = Vec::new();
    for (name, plot) in PLOTS {
        let mut svg = String::new();
        let has_data = {
            let root = SVGBackend::with_string(&mut svg, figure::SIZE).into_drawing_area();
            let has_data = plot.draw(data, &root)?;
            root.present().map_err(|e| anyhow!("{name}.svg: {e}"))?;
            has_data
        };
        if has_data {
            drawn.push(SvgPlot { name, svg: figure::physical_size(&svg) });
        }
    }
    Ok(drawn)
}

/// Writes every plot drawn (`svgs`, from [`svg_plots`]) as .svg, .png and .pdf into `out`,
/// removing an earlier report's plot that has no data now; returns the files written.
pub fn write_plots(svgs: &[SvgPlot], out: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (name, _) in PLOTS {
        let paths = FORMATS.map(|ext| out.join(format!("{name}.{ext}")));
        let Some(drawn) = svgs.iter().find(|p| p.name == name) else {
            for path in &paths {
                let _ = std::fs::remove_file(path);
            }
            continue;
        };
        let figure = render::Figure::parse(&drawn.svg).map_err(|e| anyhow!("{name}.svg: {e}"))?;
        let [svg, png, pdf] = &paths;
        crate::atomic::write_atomic(svg, drawn.svg.as_bytes())?;
        crate::atomic::write_atomic(png, &figure.png().map_err(|e| anyhow!("{}: {e}", png.display()))?)?;
        crate::atomic::write_atomic(pdf, &figure.pdf().map_err(|e| anyhow!("{}: {e}", pdf.display()))?)?;
        written.extend(paths);
    }
    Ok(written)
}

#[cfg(test)]
mod tests;
