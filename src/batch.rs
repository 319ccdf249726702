//! Batch evaluation: objects one after another, each object's grasps in parallel on a rayon
//! pool with one `MjData` per worker over the object's shared `MjModel`. Results are written in
//! input order, batch by batch, so the output does not depend on the thread count and a killed
//! run resumes where it stopped.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rand::SeedableRng;
use rand::seq::index::sample;
use rayon::prelude::*;

use crate::geometry::decomposition::DecompositionParams;
use crate::inputs::acronym::AcronymObject;
use crate::inputs::grasp_file::read_grasp_file;
use crate::object::PreparedObject;
use crate::report::jsonl::{RecordWriter, keys, read_records};
use crate::report::record::{GraspRecord, RecordContext};
use crate::report::summary::{ObjectError, ObjectSummary, RunSummary, Tally};
use crate::sim::protocol::Protocol;
use crate::sim::trial::run_trial;

/// Grasps simulated between two writes of the results file.
const WRITE_BATCH: usize = 256;

pub struct EvalOptions {
    pub dataset_root: PathBuf,
    /// ACRONYM h5 files to evaluate.
    pub objects: Vec<PathBuf>,
    /// Evaluate this grasp file instead of the dataset grasps (needs exactly one object).
    pub grasps_file: Option<PathBuf>,
    pub protocol: Protocol,
    pub threads: usize,
    pub seed: u64,
    /// At most this many grasps per object, a seeded random subset in input order.
    pub sample: Option<usize>,
    pub out_dir: PathBuf,
    pub cache_dir: Option<PathBuf>,
    pub decomposition: DecompositionParams,
    pub quiet: bool,
}

pub const RESULTS_FILE: &str = "grasps.jsonl";
pub const SUMMARY_FILE: &str = "summary.json";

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

pub fn evaluate(options: &EvalOptions) -> Result<RunSummary> {
    if options.grasps_file.is_some() && options.objects.len() != 1 {
        bail!("--grasps evaluates one object: name exactly one OBJECT.h5");
    }
    std::fs::create_dir_all(&options.out_dir).with_context(|| format!("{}: cannot create", options.out_dir.display()))?;
    let results_path = options.out_dir.join(RESULTS_FILE);
    let existing = read_records(&results_path)?;
    check_same_run(&existing, options, &results_path)?;
    let done = keys(&existing);
    let mut writer = RecordWriter::resume(&results_path, &existing)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads).build()?;
    let mut records = existing;
    let mut summaries = Vec::new();
    let mut errors = Vec::new();
    for (n, h5) in options.objects.iter().enumerate() {
        let started = Instant::now();
        let mut fresh = Vec::new();
        let result = evaluate_object(h5, options, &done, &pool, &mut writer, &mut fresh);
        let new_count = fresh.len();
        records.extend(fresh);
        match result {
            Ok((name, class, geometry)) => {
                let tally = Tally::of(records.iter().filter(|r| r.object == name));
                if !options.quiet {
                    let rate = new_count as f64 / started.elapsed().as_secs_f64();
                    eprintln!(
                        "[{}/{}] {name}: {} grasps, {:.1}% success ({new_count} simulated, {rate:.1} grasps/s)",
                        n + 1,
                        options.objects.len(),
                        tally.grasps,
                        100.0 * tally.success_rate
                    );
                }
                summaries.push(ObjectSummary { object: name, class, tally, geometry });
            }
            Err(e) => {
                let object = h5.file_stem().map_or_else(|| h5.display().to_string(), |s| s.to_string_lossy().into_owned());
                eprintln!("[{}/{}] error: {e:#}", n + 1, options.objects.len());
                errors.push(ObjectError { object, error: format!("{e:#}") });
            }
        }
    }
    let summary = RunSummary {
        schema: crate::report::summary::SUMMARY_SCHEMA,
        mjgrasp_version: crate::VERSION,
        mujoco_version: crate::MUJOCO_VERSION,
        seed: options.seed,
        protocol: options.protocol.clone(),
        decomposition: options.decomposition.clone(),
        total: Tally::of(records.iter().filter(|r| summaries.iter().any(|s| s.object == r.object))),
        objects: summaries,
        errors,
    };
    summary.write(&options.out_dir.join(SUMMARY_FILE))?;
    Ok(summary)
}

fn check_same_run(existing: &[GraspRecord], options: &EvalOptions, path: &Path) -> Result<()> {
    if let Some(r) = existing.iter().find(|r| {
        r.protocol != options.protocol.name || r.protocol_version != options.protocol.version || r.seed != options.seed
    }) {
        bail!(
            "{}: holds results of another run (protocol {} v{}, seed {}); resume with the same settings or choose a new --out",
            path.display(),
            r.protocol,
            r.protocol_version,
            r.seed
        );
    }
    Ok(())
}

type ObjectIdentity = (String, String, crate::object::GeometryStats);


/// Evaluates the grasps of one object that are not yet in `done`, appending their records.
fn evaluate_object(
    h5: &Path,
    options: &EvalOptions,
    done: &std::collections::HashSet<(String, usize)>,
    pool: &rayon::ThreadPool,
    writer: &mut RecordWriter,
    fresh: &mut Vec<GraspRecord>,
) -> Result<ObjectIdentity> {
    let mut source = AcronymObject::read(h5, &options.dataset_root)?;
    let mut scores = None;
    if let Some(file) = &options.grasps_file {
        let set = read_grasp_file(file)?;
        source.grasps = set.poses;
        source.labels = None;
        scores = set.scores;
    }
    let (name, class) = (source.name.clone(), source.class.clone());
    let indices = select(source.grasps.len(), options.sample, options.seed);
    let todo: Vec<usize> = indices.into_iter().filter(|&i| !done.contains(&(name.clone(), i))).collect();
    let object = PreparedObject::load(source, &options.decomposition, options.cache_dir.as_deref())?;
    let world = object.world(&options.protocol)?;
    let context = RecordContext {
        object: name.clone(),
        class: class.clone(),
        protocol: options.protocol.name.clone(),
        protocol_version: options.protocol.version,
        seed: options.seed,
    };
    let grasps = &object.source.grasps;
    if todo.is_empty() {
        return Ok((name, class, object.geometry));
    }
    let labels = object.source.labels.as_deref();
    for batch in todo.chunks(WRITE_BATCH) {
        let records: Vec<GraspRecord> = pool.install(|| {
            batch
                .par_iter()
                .map_init(
                    || world.new_data(),
                    |data, &i| {
                        let outcome = run_trial(&world, data, &options.protocol, &grasps[i], grasp_seed(options.seed, &name, i));
                        let label = labels.map(|l| l[i]);
                        let score = scores.as_ref().map(|s: &Vec<f64>| s[i]);
                        GraspRecord::from_outcome(outcome, &context, i, label, score)
                    },
                )
                .collect()
        });
        writer.write_batch(&records)?;
        fresh.extend(records);
    }
    Ok((name, class, object.geometry))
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
