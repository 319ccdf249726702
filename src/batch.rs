//! Batch evaluation: objects one after another, each object's grasps in parallel on a rayon
//! pool with one `MjData` per worker over the object's shared `MjModel`. Results are written in
//! input order, batch by batch, and counted as they are written, so the output does not depend
//! on the thread count, memory does not grow with the run, and a killed run resumes where it
//! stopped.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rand::SeedableRng;
use rand::seq::index::sample;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geometry::decomposition::DecompositionParams;
use crate::inputs::acronym::AcronymObject;
use crate::inputs::manifest::GraspSets;
use crate::scene::gripper::Gripper;
use crate::inputs::grasp_file::read_grasp_file_as;
use crate::metrics::emd::{EmdParams, emd_dataset_baseline, emd_to_dataset};
use crate::object::{GeometryStats, PreparedObject};
use crate::progress::Progress;
use crate::report::jsonl::{RecordWriter, for_each_record};
use crate::report::record::{GraspRecord, RecordContext};
use crate::report::summary::{EmdReport, ObjectError, ObjectSummary, RunSummary, TallyCounter};
use crate::sim::protocol::Protocol;
use crate::sim::trial::run_trial;

/// Grasps simulated between two writes of the results file.
const WRITE_BATCH: usize = 256;

#[derive(Clone)]
pub struct EvalOptions {
    pub dataset_root: PathBuf,
    /// ACRONYM h5 files to evaluate.
    pub objects: Vec<PathBuf>,
    /// Generated grasp sets to evaluate instead of the dataset grasps, by object stem; objects
    /// without one are refused.
    pub grasp_sets: Option<GraspSets>,
    pub protocol: Protocol,
    /// The hand; a URDF gripper's grip force replaces the protocol's (see [`effective_protocol`]).
    pub gripper: Gripper,
    pub threads: usize,
    pub seed: u64,
    /// At most this many grasps per object, a seeded random subset in input order.
    pub sample: Option<usize>,
    /// EMD of a generated set (`grasp_sets`) against the object's labelled-good dataset grasps.
    pub emd: EmdParams,
    /// Evaluate only this shard of the objects.
    pub shard: Option<Shard>,
    /// Protocol steps after which a trial is stopped as a simulation error.
    pub step_budget: u64,
    pub out_dir: PathBuf,
    pub cache_dir: Option<PathBuf>,
    pub decomposition: DecompositionParams,
    pub quiet: bool,
}

impl EvalOptions {
    /// One run per model of a manifest, each into `out_dir/<model>` over the objects it has
    /// grasps for. With `strict`, a model naming an object outside `objects` is an error.
    pub fn for_models(&self, models: std::collections::BTreeMap<String, GraspSets>, strict: bool) -> Result<Vec<EvalOptions>> {
        let known: HashSet<String> = self.objects.iter().map(|h5| object_stem(h5)).collect();
        models
            .into_iter()
            .map(|(model, sets)| {
                if let Some(missing) = sets.files.keys().find(|o| strict && !known.contains(*o)) {
                    bail!("model {model}: object {missing} is not among the objects to evaluate");
                }
                Ok(EvalOptions {
                    objects: self.objects.iter().filter(|h5| sets.files.contains_key(&object_stem(h5))).cloned().collect(),
                    out_dir: self.out_dir.join(&model),
                    grasp_sets: Some(sets),
                    ..self.clone()
                })
            })
            .collect()
    }
}

/// Far above any preset's length (`thesis` runs 3500 steps, `full` about 7000).
pub const DEFAULT_STEP_BUDGET: u64 = 100_000;

pub const RESULTS_FILE: &str = "grasps.jsonl";
/// The settings a run's results depend on, written when it starts and compared on resume.
pub const SETTINGS_FILE: &str = "run.json";
pub const SUMMARY_FILE: &str = "summary.json";

/// Shard `index` of `count`: the objects whose position in the run's object list is
/// `index` modulo `count` (objects are never split, so each shard is a complete run).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `i/n` with 0 ≤ i < n.
    pub fn parse(text: &str) -> Result<Shard> {
        let parsed = text.split_once('/').and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if index < count => Ok(Shard { index, count }),
            _ => bail!("--shard {text}: expected i/n with 0 ≤ i < n, e.g. 0/4"),
        }
    }

    pub fn select<T: Clone>(&self, items: &[T]) -> Vec<T> {
        items.iter().skip(self.index).step_by(self.count).cloned().collect()
    }
}

/// All `grasps/*.h5` (and `grasps/<Class>/*.h5`) under a dataset root, sorted.
pub fn dataset_objects(root: &Path) -> Result<Vec<PathBuf>> {
    let dir = root.join("grasps");
    let mut files = Vec::new();
    let entries = std::fs::read_dir(&dir).with_context(|| format!("{}: not an ACRONYM dataset (no grasps/ folder)", root.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.is_dir() {
            for inner in std::fs::read_dir(&path)? {
                let inner = inner?.path();
                if inner.extension().is_some_and(|e| e == "h5") {
                    files.push(inner);
                }
            }
        } else if path.extension().is_some_and(|e| e == "h5") {
            files.push(path);
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("{}: no .h5 files", dir.display());
    }
    Ok(files)
}

/// The object name a file stands for (its stem), also when it cannot be read.
pub fn object_stem(h5: &Path) -> String {
    h5.file_stem().map_or_else(|| h5.display().to_string(), |s| s.to_string_lossy().into_owned())
}

/// What an earlier, interrupted run in the output folder already finished, per object.
#[derive(Default)]
struct Finished {
    done: HashMap<String, HashSet<usize>>,
    counts: HashMap<String, TallyCounter>,
    /// Bytes of the results file that hold complete records.
    complete_bytes: u64,
}

impl Finished {
    fn read(path: &Path, options: &EvalOptions) -> Result<Finished> {
        let mut finished = Finished::default();
        finished.complete_bytes = for_each_record(path, |r, _| {
            check_same_run(&r, options, path)?;
            finished.done.entry(r.object.clone()).or_default().insert(r.grasp_index);
            finished.counts.entry(r.object.clone()).or_insert_with(|| TallyCounter::for_protocol(&options.protocol)).add(&r);
            Ok(())
        })?;
        Ok(finished)
    }
}

pub fn evaluate(options: &EvalOptions) -> Result<RunSummary> {
    if let Some(sets) = &options.grasp_sets {
        if let Some(h5) = options.objects.iter().find(|h5| !sets.files.contains_key(&object_stem(h5))) {
            bail!("{}: no generated grasp set given for this object", h5.display());
        }
    }
    std::fs::create_dir_all(&options.out_dir).with_context(|| format!("{}: cannot create", options.out_dir.display()))?;
    RunSettings::of(options).check_or_write(&options.out_dir.join(SETTINGS_FILE))?;
    let results_path = options.out_dir.join(RESULTS_FILE);
    let mut finished = Finished::read(&results_path, options)?;
    let mut writer = RecordWriter::resume(&results_path, finished.complete_bytes)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads).build()?;
    let objects = options.shard.map_or_else(|| options.objects.clone(), |s| s.select(&options.objects));
    let progress = Progress::new(options.quiet, objects.len());
    let mut summaries = Vec::new();
    let mut errors = Vec::new();
    let mut total = TallyCounter::for_protocol(&options.protocol);
    for (n, h5) in objects.iter().enumerate() {
        let stem = object_stem(h5);
        let done = finished.done.remove(&stem).unwrap_or_default();
        let mut counts = finished.counts.remove(&stem).unwrap_or_else(|| TallyCounter::for_protocol(&options.protocol));
        // A panic in a dependency (decomposition, a reader) costs this object only.
        let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            evaluate_object(h5, options, &done, &mut counts, &pool, &mut writer, &progress, n)
        }));
        let result = attempt.unwrap_or_else(|panic| Err(anyhow::anyhow!("{}: internal error: {}", h5.display(), panic_message(&panic))));
        match result {
            Ok(ObjectDone { name, class, geometry, emd }) => {
                total.merge(&counts);
                summaries.push(ObjectSummary { object: name, class, tally: counts.tally(), geometry, emd });
            }
            Err(e) => {
                // Errors are not progress: shown even with --quiet.
                eprintln!("[{}/{}] error: {e:#}", n + 1, objects.len());
                errors.push(ObjectError { object: stem, error: format!("{e:#}") });
            }
        }
    }
    let summary = RunSummary {
        schema: crate::report::summary::SUMMARY_SCHEMA.into(),
        mjgrasp_version: crate::VERSION.into(),
        mujoco_version: crate::MUJOCO_VERSION.into(),
        seed: options.seed,
        protocol: options.protocol.clone(),
        gripper: options.gripper.info(),
        decomposition: options.decomposition.clone(),
        shard: options.shard,
        inputs: objects.iter().map(|h5| object_stem(h5)).collect(),
        total: total.tally(),
        objects: summaries,
        errors,
    };
    summary.write(&options.out_dir.join(SUMMARY_FILE))?;
    Ok(summary)
}

/// Everything but the object list and the thread count that the records depend on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RunSettings {
    protocol: Protocol,
    gripper: crate::scene::gripper::GripperInfo,
    seed: u64,
    sample: Option<usize>,
    step_budget: u64,
    decomposition: DecompositionParams,
    emd: EmdParams,
    shard: Option<Shard>,
    grasp_format: Option<String>,
    grasp_convention: Option<crate::inputs::conventions::FrameConvention>,
    grasp_files: Option<std::collections::BTreeMap<String, PathBuf>>,
}

impl RunSettings {
    fn of(o: &EvalOptions) -> Self {
        RunSettings {
            protocol: o.protocol.clone(),
            gripper: o.gripper.info(),
            seed: o.seed,
            sample: o.sample,
            step_budget: o.step_budget,
            decomposition: o.decomposition.clone(),
            emd: o.emd,
            shard: o.shard,
            grasp_format: o.grasp_sets.as_ref().map(|g| g.format.name().to_string()),
            grasp_convention: o.grasp_sets.as_ref().and_then(|g| g.convention.clone()),
            grasp_files: o.grasp_sets.as_ref().map(|g| g.files.clone()),
        }
    }

    /// Writes the settings of a new run; for a resumed one, refuses other settings.
    fn check_or_write(&self, path: &Path) -> Result<()> {
        let json = serde_json::to_value(self)?;
        match std::fs::read(path) {
            Ok(bytes) => {
                let earlier: serde_json::Value = serde_json::from_slice(&bytes).with_context(|| format!("{}: unreadable run settings", path.display()))?;
                let differing: Vec<&String> = json.as_object().expect("a struct").iter().filter(|(k, v)| earlier.get(*k) != Some(v)).map(|(k, _)| k).collect();
                if !differing.is_empty() {
                    bail!(
                        "{}: this folder holds a run with other settings ({}); resume with the same command or choose a new --out",
                        path.display(),
                        differing.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(", ")
                    );
                }
                Ok(())
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => crate::atomic::write_atomic(path, &serde_json::to_vec_pretty(&json)?),
            Err(e) => Err(anyhow::anyhow!("{}: cannot read: {e}", path.display())),
        }
    }
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_else(|| "panic".into())
}

fn check_same_run(r: &GraspRecord, options: &EvalOptions, path: &Path) -> Result<()> {
    let same_protocol = r.protocol == options.protocol.name && r.protocol_version == options.protocol.version;
    if !same_protocol || r.seed != options.seed || r.mjgrasp_version != crate::VERSION {
        bail!(
            "{}: holds results of another run (protocol {} v{}, seed {}, mjgrasp {}); resume with the same settings and \
             mjgrasp version or choose a new --out",
            path.display(),
            r.protocol,
            r.protocol_version,
            r.seed,
            r.mjgrasp_version
        );
    }
    Ok(())
}

struct ObjectDone {
    name: String,
    class: String,
    geometry: GeometryStats,
    emd: Option<EmdReport>,
}

/// Evaluates the grasps of one object that are not in `done`, writing and counting their records.
#[allow(clippy::too_many_arguments)]
fn evaluate_object(
    h5: &Path,
    options: &EvalOptions,
    done: &HashSet<usize>,
    counts: &mut TallyCounter,
    pool: &rayon::ThreadPool,
    writer: &mut RecordWriter,
    progress: &Progress,
    position: usize,
) -> Result<ObjectDone> {
    let mut source = AcronymObject::read(h5, &options.dataset_root)?;
    let mut scores = None;
    let mut dataset_good = Vec::new();
    if let Some(sets) = &options.grasp_sets {
        let file = &sets.files[&object_stem(h5)];
        let mut set = read_grasp_file_as(file, sets.format)?;
        if let Some(convention) = &sets.convention {
            convention.apply(&mut set.poses).with_context(|| format!("{}: convention {}", file.display(), convention.name))?;
        }
        if let Some(labels) = &source.labels {
            dataset_good = source.grasps.iter().zip(labels).filter(|(_, good)| **good).map(|(g, _)| *g).collect();
        }
        source.grasps = set.poses;
        source.labels = None;
        scores = set.scores;
    }
    let (name, class) = (source.name.clone(), source.class.clone());
    let selected = select(source.grasps.len(), options.sample, options.seed);
    let todo: Vec<usize> = selected.iter().copied().filter(|i| !done.contains(i)).collect();
    let object = PreparedObject::load(source, &options.decomposition, options.cache_dir.as_deref())?;
    let world = object.world(&options.protocol, &options.gripper)?;
    let context = RecordContext {
        object: name.clone(),
        class: class.clone(),
        protocol: options.protocol.name.clone(),
        protocol_version: options.protocol.version,
        seed: options.seed,
    };
    let (grasps, labels) = (&object.source.grasps, object.source.labels.as_deref());
    let mut shown = progress.object(position, &name, todo.len());
    let mut simulated = 0;
    for batch in todo.chunks(WRITE_BATCH) {
        let bar = shown.bar();
        let records: Vec<GraspRecord> = pool.install(|| {
            batch
                .par_iter()
                .map_init(
                    || world.new_data(),
                    |data, &i| {
                        let seed = grasp_seed(options.seed, &name, i);
                        let outcome = run_trial(&world, data, &options.protocol, &grasps[i], seed, options.step_budget);
                        if let Some(bar) = bar {
                            bar.inc(1);
                        }
                        let score = scores.as_ref().map(|s: &Vec<f64>| s[i]);
                        GraspRecord::from_outcome(outcome, &context, i, labels.map(|l| l[i]), score)
                    },
                )
                .collect()
        });
        writer.write_batch(&records)?;
        records.iter().for_each(|r| counts.add(r));
        simulated += records.len();
        shown.batch_done(simulated);
    }
    let tally = counts.tally();
    let line = shown.finish(&format!("{} grasps, {:.1}% success", tally.grasps, 100.0 * tally.success_rate), simulated);
    progress.line(&line);
    let evaluated: Vec<_> = selected.iter().map(|&i| grasps[i]).collect();
    let emd = (!dataset_good.is_empty()).then(|| emd_report(&evaluated, &dataset_good, options, &name)).transpose()?;
    Ok(ObjectDone { name, class, geometry: object.geometry, emd })
}

/// EMD of the evaluated generated grasps to the dataset's good grasps, and the dataset-to-dataset
/// baseline for the same number of grasps.
fn emd_report(set: &[crate::geometry::pose::Pose], good: &[crate::geometry::pose::Pose], options: &EvalOptions, name: &str) -> Result<EmdReport> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(grasp_seed(options.seed, name, usize::MAX));
    let to_dataset = emd_to_dataset(set, good, &options.emd, &mut rng).map_err(anyhow::Error::msg)?;
    let dataset_baseline = emd_dataset_baseline(good, set.len(), &options.emd, &mut rng).map_err(anyhow::Error::msg)?;
    Ok(EmdReport { params: options.emd, to_dataset, dataset_baseline, dataset_grasps: good.len() })
}

/// The seed of one grasp's trial: from the run seed, the object and the row, so that a grasp
/// draws the same perturbations whatever else runs, on any thread, resumed or not.
pub fn grasp_seed(run_seed: u64, object: &str, grasp_index: usize) -> u64 {
    use sha2::{Digest, Sha256};
    let digest = Sha256::new()
        .chain_update(run_seed.to_le_bytes())
        .chain_update(object.as_bytes())
        .chain_update((grasp_index as u64).to_le_bytes())
        .finalize();
    u64::from_le_bytes(digest[..8].try_into().expect("8 bytes"))
}

/// Grasp rows to evaluate: all, or a seeded random subset of `sample`, in input order.
pub fn select(count: usize, sample_size: Option<usize>, seed: u64) -> Vec<usize> {
    match sample_size {
        Some(k) if k < count => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut picked = sample(&mut rng, count, k).into_vec();
            picked.sort_unstable();
            picked
        }
        _ => (0..count).collect(),
    }
}
