//! A run's work for the [`crate::pipeline`]: preparing an object (read, decompose, compile) and
//! simulating one of its grasps; and the sink that writes records and timings in input order and
//! counts them for the summary.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use rand::SeedableRng;

use crate::batch::{EvalOptions, grasp_seed, resume::Finished, select};
use crate::engine::mujoco::release_freed_memory;
use crate::engine::{Engine, ObjectWorld};
use crate::geometry::decomposition::Decomposer;
use crate::geometry::placement::{Placement, likely_cause};
use crate::geometry::pose::Pose;
use crate::inputs::dataset::object_stem;
use crate::inputs::object::{Loaded, read_object};
use crate::metrics::emd::{emd_dataset_baseline, emd_to_dataset};
use crate::object::{GeometryStats, PreparedObject};
use crate::pipeline::{Job, Prepared, Sink};
use crate::progress::Progress;
use crate::report::jsonl::{RecordWriter, encode};
use crate::report::record::{GraspRecord, RecordContext};
use crate::report::summary::{EmdReport, ObjectError, ObjectSummary, TallyCounter};
use crate::report::timings::{GraspTiming, ObjectTiming, TimingRow, TimingsWriter};
use crate::sim::trial::run_trial;

/// Records written between two flushes (a killed run loses at most these).
const WRITE_BATCH: usize = 256;

pub struct TrialJob<'a> {
    pub options: &'a EvalOptions,
    pub objects: &'a [PathBuf],
    pub finished: &'a Finished,
    pub decomposer: &'a Decomposer,
}

/// What the trials of one object share.
pub struct ObjectWork {
    world: ObjectWorld,
    grasps: Vec<Pose>,
    labels: Option<Vec<bool>>,
    scores: Option<Vec<f64>>,
    /// Grasp rows still to simulate, in input order.
    todo: Vec<usize>,
    context: RecordContext,
}

/// What the summary needs of an object once its trials are written.
pub struct ObjectDone {
    name: String,
    class: String,
    geometry: GeometryStats,
    emd: Option<EmdReport>,
    placement: Option<Placement>,
    timing: ObjectTiming,
}

pub struct Trial {
    record: GraspRecord,
    line: String,
    timing: GraspTiming,
}

impl Job for TrialJob<'_> {
    type Shared = ObjectWork;
    type Info = ObjectDone;
    type Worker = Box<dyn Engine>;
    type Output = Trial;

    fn prepare(&self, index: usize) -> Result<Prepared<ObjectWork, ObjectDone>> {
        let options = self.options;
        let h5 = &self.objects[index];
        let started = Instant::now();
        let fingertip = options.gripper.gripper.fingertip_depth();
        let Loaded { source, scores, dataset_good } = read_object(h5, &options.dataset_root, options.density, options.grasp_sets.as_ref(), fingertip)?;
        let (name, class) = (source.name.clone(), source.class.clone());
        if source.grasps.is_empty() {
            anyhow::bail!("{}: no grasp to evaluate", options.grasp_sets.as_ref().and_then(|s| s.files.get(&name)).unwrap_or(h5).display());
        }
        let selected = select(source.grasps.len(), options.sample, options.seed);
        let done = self.finished.done.get(&name);
        let todo: Vec<usize> = selected.iter().copied().filter(|i| done.is_none_or(|d| !d.contains(i))).collect();
        let object = PreparedObject::load(source, self.decomposer)?;
        let placement = plausible_placement(&object, options, h5)?;
        let read_seconds = started.elapsed().as_secs_f64() - object.timings.decomposition_seconds;
        let compile_started = Instant::now();
        let world = object.world(&options.protocol, &options.gripper.gripper, options.engine)?;
        release_freed_memory();
        let compile_seconds = compile_started.elapsed().as_secs_f64();
        let evaluated: Vec<Pose> = selected.iter().map(|&i| object.source.grasps[i]).collect();
        let emd = (!dataset_good.is_empty()).then(|| emd_report(&evaluated, &dataset_good, options, &name)).transpose()?;
        let timing = ObjectTiming {
            object: name.clone(),
            read_seconds,
            decomposition_seconds: object.timings.decomposition_seconds,
            decomposition_cached: object.timings.decomposition_cached,
            compile_seconds,
            grasps: todo.len(),
            engine: options.engine.info(),
        };
        let context = RecordContext {
            object: name.clone(),
            class: class.clone(),
            protocol: options.protocol_id.record_name(),
            protocol_version: options.protocol_id.version,
            protocol_hash: options.protocol_id.record_hash(),
            seed: options.seed,
            engine: options.engine.info(),
        };
        let items = todo.len();
        let PreparedObject { source, geometry, .. } = object;
        let work = ObjectWork { world, grasps: source.grasps, labels: source.labels, scores, todo, context };
        Ok(Prepared { shared: work, info: ObjectDone { name, class, geometry, emd, placement, timing }, items })
    }

    fn worker(&self, work: &ObjectWork) -> Box<dyn Engine> {
        release_freed_memory();
        work.world.instance()
    }

    fn run(&self, work: &ObjectWork, engine: &mut Box<dyn Engine>, item: usize) -> Trial {
        let options = self.options;
        let i = work.todo[item];
        let seed = grasp_seed(options.seed, &work.context.object, i);
        let started = Instant::now();
        let outcome = run_trial(engine.as_mut(), &options.protocol, &work.grasps[i], seed, options.step_budget);
        let seconds = started.elapsed().as_secs_f64();
        let score = work.scores.as_ref().map(|s| s[i]);
        let record = GraspRecord::from_outcome(outcome, &options.protocol, &work.context, i, work.labels.as_ref().map(|l| l[i]), score);
        let line = encode(&record).expect("a record serialises");
        let timing = GraspTiming { object: work.context.object.clone(), grasp_index: i, seconds, steps: record.steps };
        Trial { record, line, timing }
    }
}

/// Where the object's grasps put the hand: refused, with the likely cause, when the set as a
/// whole is nowhere near the object (other units, another frame, another object); said and
/// recorded when most grasps are out of reach.
fn plausible_placement(object: &PreparedObject, options: &EvalOptions, file: &std::path::Path) -> Result<Option<Placement>> {
    let gripper = &options.gripper.gripper;
    let (depth, reach) = (gripper.fingertip_depth(), 2.0 * gripper.stroke());
    let grasps = &object.source.grasps;
    let Some(placement) = Placement::of(&object.mesh, grasps, depth, reach) else { return Ok(None) };
    let grasp_file = options.grasp_sets.as_ref().and_then(|s| s.files.get(&object.source.name)).map_or(file, |g| g.as_path());
    if placement.implausible() {
        anyhow::bail!(
            "{}: the grasps put the fingertips a median {:.3} m from the object ({} of {} beyond the hand's {:.0} mm opening): {}",
            grasp_file.display(),
            placement.median_distance_m,
            placement.far,
            placement.grasps,
            1000.0 * reach,
            likely_cause(&object.mesh, grasps, depth, reach)
        );
    }
    if let Some(warning) = &placement.warning {
        eprintln!("mjgrasp: warning: {}: {warning}", grasp_file.display());
    }
    Ok(Some(placement))
}

/// EMD of the evaluated generated grasps to the dataset's good grasps, and the dataset-to-dataset
/// baseline for the same number of grasps.
fn emd_report(set: &[Pose], good: &[Pose], options: &EvalOptions, name: &str) -> Result<EmdReport> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(grasp_seed(options.seed, name, usize::MAX));
    let to_dataset = emd_to_dataset(set, good, &options.emd, &mut rng).map_err(anyhow::Error::msg)?;
    let dataset_baseline = emd_dataset_baseline(good, set.len(), &options.emd, &mut rng).map_err(anyhow::Error::msg)?;
    Ok(EmdReport { params: options.emd, to_dataset, dataset_baseline, dataset_grasps: good.len() })
}

/// Writes records and timings in input order and counts them.
pub struct RunWriter<'a> {
    pub options: &'a EvalOptions,
    pub objects: &'a [PathBuf],
    /// Counts of records an interrupted run wrote, by object.
    pub earlier_counts: HashMap<String, TallyCounter>,
    pub records: RecordWriter,
    pub timings: TimingsWriter,
    pub progress: Progress,
    unflushed: usize,
    /// The object being written and its counts so far.
    current: Option<(usize, TallyCounter)>,
    simulated: usize,
    pub total: TallyCounter,
    pub summaries: Vec<ObjectSummary>,
    pub errors: Vec<ObjectError>,
}

impl<'a> RunWriter<'a> {
    pub fn new(
        options: &'a EvalOptions,
        objects: &'a [PathBuf],
        earlier_counts: HashMap<String, TallyCounter>,
        records: RecordWriter,
        timings: TimingsWriter,
    ) -> Self {
        RunWriter {
            options,
            objects,
            earlier_counts,
            records,
            timings,
            progress: Progress::new(options.quiet, objects.len()),
            unflushed: 0,
            current: None,
            simulated: 0,
            total: TallyCounter::for_protocol(&options.protocol),
            summaries: Vec::new(),
            errors: Vec::new(),
        }
    }

    fn counts(&mut self, object: usize) -> &mut TallyCounter {
        if self.current.as_ref().is_none_or(|(o, _)| *o != object) {
            let stem = object_stem(&self.objects[object]);
            let counts = self.earlier_counts.remove(&stem).unwrap_or_else(|| TallyCounter::for_protocol(&self.options.protocol));
            self.current = Some((object, counts));
            self.simulated = 0;
        }
        &mut self.current.as_mut().expect("set above").1
    }

    fn flush(&mut self) -> Result<()> {
        self.records.flush()?;
        self.timings.flush()?;
        self.unflushed = 0;
        Ok(())
    }
}

impl Sink<TrialJob<'_>> for RunWriter<'_> {
    fn item(&mut self, object: usize, _: usize, trial: Trial) -> Result<()> {
        self.records.write_line(&trial.line)?;
        self.timings.write(&TimingRow::Grasp(trial.timing))?;
        self.counts(object).add(&trial.record);
        self.simulated += 1;
        self.unflushed += 1;
        if self.unflushed >= WRITE_BATCH {
            self.flush()?;
        }
        Ok(())
    }

    fn object(&mut self, object: usize, result: Result<ObjectDone>) -> Result<()> {
        let counts = std::mem::take(self.counts(object));
        let simulated = self.simulated;
        self.current = None;
        match result {
            Ok(done) => {
                self.timings.write(&TimingRow::Object(done.timing))?;
                let tally = counts.tally();
                self.progress.object_done(
                    object,
                    &done.name,
                    &format!("{}, {:.1}% success ({simulated} simulated)", crate::notice::plural(tally.grasps, "grasp"), 100.0 * tally.success_rate),
                );
                self.total.merge(&counts);
                self.summaries.push(ObjectSummary {
                    object: done.name,
                    class: done.class,
                    tally,
                    geometry: done.geometry,
                    emd: done.emd,
                    placement: done.placement,
                });
            }
            Err(e) => {
                let stem = object_stem(&self.objects[object]);
                self.progress.object_failed(object, &format!("{e:#}"));
                self.errors.push(ObjectError { object: stem, error: format!("{e:#}") });
            }
        }
        self.flush()
    }

    fn object_prepared(&mut self, items: usize) {
        self.progress.add_grasps(items);
    }

    fn item_finished(&mut self) {
        self.progress.grasp_done();
    }

    fn poll(&mut self) -> Result<()> {
        let Some(observer) = &self.options.observer else { return Ok(()) };
        observer.progress(self.progress.done(), self.progress.known());
        if observer.should_stop() {
            anyhow::bail!("interrupted: the run stopped after {} grasps (what they wrote is kept)", self.progress.done());
        }
        Ok(())
    }
}
