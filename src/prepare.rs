//! `mjgrasp prepare`: fills the hull cache for a dataset's objects in parallel, ahead of (or
//! apart from) the evaluations that will read it, and says what each object's geometry is.
//! It runs on the same [`crate::pipeline`] as `eval`, with objects that have no trials.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;

use crate::geometry::decomposition::Decomposer;
use crate::inputs::dataset::object_stem;
use crate::inputs::source::ObjectSource;
use crate::object::{GeometryStats, PreparedObject};
use crate::pipeline::{Job, Prepared, Sink};

pub struct PrepareOptions {
    pub dataset_root: PathBuf,
    /// The objects (already restricted to a shard).
    pub objects: Vec<PathBuf>,
    pub threads: usize,
    /// Density of objects given as a bare mesh, kg/m³.
    pub density: f64,
    pub decomposer: Decomposer,
}

/// One object's preparation: how long it took and what its hulls are.
#[derive(Debug, Clone)]
pub struct PreparedReport {
    pub object: String,
    pub seconds: f64,
    pub cached: bool,
    pub geometry: GeometryStats,
}

/// What `prepare` did in all.
#[derive(Debug, Clone)]
pub struct PrepareTotals {
    pub objects: usize,
    pub failed: usize,
    pub wall_seconds: f64,
    /// Sum of the per-object times.
    pub object_seconds: f64,
}

struct Decompose<'a>(&'a PrepareOptions);

impl Job for Decompose<'_> {
    type Shared = ();
    type Info = PreparedReport;
    type Worker = ();
    type Output = ();

    fn prepare(&self, index: usize) -> Result<Prepared<(), PreparedReport>> {
        let options = self.0;
        let started = Instant::now();
        let source = ObjectSource::read(&options.objects[index], &options.dataset_root, options.density)?;
        let object = PreparedObject::load(source, &options.decomposer)?;
        let report = PreparedReport {
            object: object.source.name.clone(),
            seconds: started.elapsed().as_secs_f64(),
            cached: object.timings.decomposition_cached,
            geometry: object.geometry,
        };
        Ok(Prepared { shared: (), info: report, items: 0 })
    }

    fn worker(&self, _: &()) {}

    fn run(&self, _: &(), _: &mut (), _: usize) {}
}

struct Report<'a, F> {
    options: &'a PrepareOptions,
    each: F,
    totals: PrepareTotals,
}

impl<F: FnMut(Result<&PreparedReport, (String, anyhow::Error)>)> Sink<Decompose<'_>> for Report<'_, F> {
    fn item(&mut self, _: usize, _: usize, _: ()) -> Result<()> {
        Ok(())
    }

    fn object(&mut self, object: usize, result: Result<PreparedReport>) -> Result<()> {
        self.totals.objects += 1;
        match result {
            Ok(report) => {
                self.totals.object_seconds += report.seconds;
                (self.each)(Ok(&report));
            }
            Err(e) => {
                self.totals.failed += 1;
                (self.each)(Err((object_stem(&self.options.objects[object]), e)));
            }
        }
        Ok(())
    }
}

/// Prepares every object on `options.threads` workers; `each` hears of every object in input
/// order (its report, or its name and error).
pub fn prepare(options: &PrepareOptions, each: impl FnMut(Result<&PreparedReport, (String, anyhow::Error)>)) -> Result<PrepareTotals> {
    let started = Instant::now();
    let totals = PrepareTotals { objects: 0, failed: 0, wall_seconds: 0.0, object_seconds: 0.0 };
    let mut report = Report { options, each, totals };
    crate::pipeline::run(&Decompose(options), options.objects.len(), options.threads, &mut report)?;
    Ok(PrepareTotals { wall_seconds: started.elapsed().as_secs_f64(), ..report.totals })
}
