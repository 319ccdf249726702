//! Batch evaluation: every (object, grasp) of a run on one [`crate::pipeline`] — objects prepared
//! ahead and concurrently with other objects' trials, one engine instance per worker over each
//! object's shared compiled scene (crate::engine). Records are written in input order as they come and counted as they are
//! written, so the output does not depend on the thread count, memory does not grow with the run,
//! and a killed run resumes where it stopped.

mod job;
pub mod resume;

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rand::SeedableRng;
use rand::seq::index::sample;

use crate::engine::EngineKind;
use crate::geometry::cache::HullCache;
use crate::geometry::decomposition::{Decomposer, DecompositionParams, Isolation};
use crate::inputs::dataset::object_stem;
use crate::inputs::manifest::GraspSets;
use crate::metrics::emd::EmdParams;
use crate::protocol::{Protocol, ProtocolId};
use crate::report::jsonl::RecordWriter;
use crate::report::summary::RunSummary;
use crate::report::timings::{RunClock, TIMINGS_FILE, TimingsWriter};
use crate::report::{RESULTS_FILE, SETTINGS_FILE, SUMMARY_FILE};
use crate::scene::gripper::ChosenGripper;
use crate::shard::Shard;

use job::{RunWriter, TrialJob};
use resume::{Finished, RunSettings};

#[derive(Clone)]
pub struct EvalOptions {
    /// Resolves ACRONYM files' `object/file`.
    pub dataset_root: PathBuf,
    /// Object files to evaluate: ACRONYM h5, meshes or object specs.
    pub objects: Vec<PathBuf>,
    /// Density of objects given as a bare mesh, kg/m³.
    pub density: f64,
    /// Generated grasp sets to evaluate instead of the dataset grasps, by object stem; objects
    /// without one are refused.
    pub grasp_sets: Option<GraspSets>,
    /// The protocol as the gripper runs it (a URDF gripper's grip force replaces the protocol's).
    pub protocol: Protocol,
    /// What the protocol is, as given (before the gripper's changes): records name it.
    pub protocol_id: ProtocolId,
    /// The file the protocol was read from, when not a preset (its hash is kept with the run).
    pub protocol_file: Option<PathBuf>,
    /// The hand, and why it judges these grasps.
    pub gripper: ChosenGripper,
    /// The physics engine every trial runs on.
    pub engine: EngineKind,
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
    /// Where decompositions run (the CLI: in child processes of its own binary).
    pub isolation: Isolation,
    pub quiet: bool,
    /// Told of progress and asked whether to stop, from the writing thread (the Python package).
    pub observer: Option<std::sync::Arc<dyn RunObserver>>,
}

/// Watches a run from its writing thread.
pub trait RunObserver: Send + Sync {
    /// `done` of the `total` grasps known so far have been simulated.
    fn progress(&self, done: usize, total: usize);
    /// Asked about every 100 ms; `true` stops the run once the trials in flight are done
    /// (what they wrote is kept: the run resumes).
    fn should_stop(&self) -> bool;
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

pub fn evaluate(options: &EvalOptions) -> Result<RunSummary> {
    if let Some(sets) = &options.grasp_sets
        && let Some(h5) = options.objects.iter().find(|h5| !sets.files.contains_key(&object_stem(h5)))
    {
        bail!("{}: no generated grasp set given for this object", h5.display());
    }
    crate::engine::ObjectWorld::check_gripper(&options.gripper.gripper, &options.protocol, options.engine)?;
    let clock = RunClock::start();
    std::fs::create_dir_all(&options.out_dir).with_context(|| format!("{}: cannot create", options.out_dir.display()))?;
    // Held until the summary is written: no second writer doubles the records.
    let _lock = crate::folder_lock::lock_folder(&options.out_dir)?;
    let objects = crate::shard::select(options.shard, &options.objects);
    let inputs = resume::run_inputs(options, &objects)?;
    let inputs = RunSettings::of(options).check_or_write(&options.out_dir.join(SETTINGS_FILE), inputs)?;
    let results_path = options.out_dir.join(RESULTS_FILE);
    let mut finished = Finished::read(&results_path, options)?;
    let records = RecordWriter::resume(&results_path, finished.complete_bytes)?;
    let timings = TimingsWriter::open(&options.out_dir.join(TIMINGS_FILE))?;
    let decomposer = Decomposer::new(options.decomposition.clone(), options.isolation.clone(), HullCache::new(options.cache_dir.clone()), options.threads);
    let mut writer = RunWriter::new(options, &objects, std::mem::take(&mut finished.counts), records, timings);
    let job = TrialJob { options, objects: &objects, finished: &finished, decomposer: &decomposer };
    crate::pipeline::run(&job, objects.len(), options.threads, &mut writer)?;
    writer.progress.finish();
    let summary = RunSummary {
        schema: crate::report::summary::SUMMARY_SCHEMA.into(),
        mjgrasp_version: crate::VERSION.into(),
        mujoco_version: crate::MUJOCO_VERSION.into(),
        engine: Some(crate::report::summary::EngineSummary::of(options.engine, &options.protocol)),
        seed: options.seed,
        protocol: options.protocol.clone(),
        protocol_id: Some(options.protocol_id.clone()),
        gripper: options.gripper.info(),
        decomposition: options.decomposition.clone(),
        shard: options.shard,
        inputs: objects.iter().map(|h5| object_stem(h5)).collect(),
        sources: objects.iter().map(|file| (object_stem(file), absolute(file))).collect(),
        dataset: Some(absolute(&options.dataset_root)),
        input_files: inputs,
        total: writer.total.tally(),
        objects: writer.summaries,
        errors: writer.errors,
        timing: Some(clock.timing(options.threads)),
    };
    summary.write(&options.out_dir.join(SUMMARY_FILE))?;
    Ok(summary)
}

/// `path` from the root, as the run found it (unchanged if the working folder cannot be read).
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The seed of one grasp's trial: from the run seed, the object and the row, so that a grasp
/// draws the same perturbations whatever else runs, on any thread, resumed or not.
pub fn grasp_seed(run_seed: u64, object: &str, grasp_index: usize) -> u64 {
    use sha2::{Digest, Sha256};
    let digest = Sha256::new().chain_update(run_seed.to_le_bytes()).chain_update(object.as_bytes()).chain_update((grasp_index as u64).to_le_bytes()).finalize();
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
