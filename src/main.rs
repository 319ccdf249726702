//! The `mjgrasp` command line: a thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand};

use mjgrasp::batch::{DEFAULT_STEP_BUDGET, EvalOptions, Shard, dataset_objects, evaluate, object_stem};
use mjgrasp::inputs::manifest::{GraspSets, Subset, read_manifest};
use mjgrasp::geometry::decomposition::{DecompositionParams, default_cache_dir};
use mjgrasp::inputs::conventions::GraspFormat;
use mjgrasp::metrics::emd::EmdParams;
use mjgrasp::sim::protocol::{PRESETS, Protocol};

#[derive(Parser)]
#[command(name = "mjgrasp", version, about = "Deterministic MuJoCo evaluator for parallel-jaw grasps on ACRONYM objects")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate grasps and write per-grasp records (grasps.jsonl) and a summary (summary.json).
    Eval(EvalArgs),
    /// Write a self-contained MJCF of one trial, to open in MuJoCo's viewer.
    Scene(SceneArgs),
    /// Write the bundled demo data set (procedural objects, ACRONYM layout, sampled grasps).
    Demo {
        /// Output dataset root.
        #[arg(long)]
        out: PathBuf,
        /// Candidate grasps per object.
        #[arg(long, default_value_t = 40)]
        grasps: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Join the output folders of `eval --shard i/n` runs into the output of the whole run.
    Merge {
        /// The shards' output folders (all n of them, any order).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder for the merged grasps.jsonl and summary.json.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print a protocol's parameters as JSON.
    Protocol {
        #[arg(value_parser = PRESETS)]
        name: String,
    },
}

#[derive(clap::Args)]
struct EvalArgs {
    /// ACRONYM dataset root (holds grasps/ and meshes/).
    #[arg(long)]
    dataset: PathBuf,
    /// Protocol preset.
    #[arg(long, default_value = "lift", value_parser = PRESETS)]
    protocol: String,
    /// A protocol file (JSON, as `mjgrasp protocol NAME` prints it) instead of a preset.
    #[arg(long, value_name = "FILE", conflicts_with = "protocol")]
    protocol_file: Option<PathBuf>,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = default_threads())]
    threads: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder; an unfinished run in it is resumed.
    #[arg(long)]
    out: PathBuf,
    /// Evaluate this generated grasp set (.npy, .npz, .json, .csv, .h5) for the one named object.
    #[arg(long, conflicts_with = "manifest")]
    grasps: Option<PathBuf>,
    /// Evaluate the grasp sets of several models (JSON: model → object → file), each into
    /// OUT/<model>/.
    #[arg(long, value_name = "FILE")]
    manifest: Option<PathBuf>,
    /// Only these objects: `subset1` or `mugs` (the thesis's subsets) or a class list (Mug,Bowl).
    #[arg(long)]
    subset: Option<String>,
    /// Layout of the --grasps file (a generator's convention).
    #[arg(long, value_enum, default_value = "acronym")]
    format: GraspFormat,
    /// Evaluate at most N grasps per object (a seeded random subset).
    #[arg(long, value_name = "N")]
    sample: Option<usize>,
    #[command(flatten)]
    emd: EmdArgs,
    /// Evaluate only shard i of n: the objects at positions i, i+n, … (merge with `mjgrasp merge`).
    #[arg(long, value_name = "i/n", value_parser = parse_shard)]
    shard: Option<Shard>,
    /// Stop a trial after this many protocol steps, as a simulation error.
    #[arg(long, value_name = "STEPS", default_value_t = DEFAULT_STEP_BUDGET)]
    step_budget: u64,
    /// Decomposition cache folder [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
    #[arg(long)]
    cache: Option<PathBuf>,
    #[command(flatten)]
    decomposition: DecompositionArgs,
    /// No progress bar or progress lines.
    #[arg(long)]
    quiet: bool,
    /// ACRONYM files to evaluate [default: all grasps/*.h5 under --dataset].
    objects: Vec<PathBuf>,
}

/// EMD of a `--grasps` set to the dataset's good grasps (recorded in the summary).
#[derive(clap::Args)]
struct EmdArgs {
    /// Bootstrap episodes.
    #[arg(long, default_value_t = EmdParams::default().episodes)]
    emd_episodes: usize,
    /// Weight of the translation term (per metre).
    #[arg(long, default_value_t = 1.0)]
    emd_translation_weight: f64,
    /// Weight of the rotation term (1 − cos θ).
    #[arg(long, default_value_t = 1.0)]
    emd_rotation_weight: f64,
    /// Treat a grasp and its 180° turn about the approach axis as the same grasp.
    #[arg(long)]
    emd_symmetric: bool,
}

impl EmdArgs {
    fn params(&self) -> EmdParams {
        EmdParams {
            translation_weight: self.emd_translation_weight,
            rotation_weight: self.emd_rotation_weight,
            symmetric: self.emd_symmetric,
            episodes: self.emd_episodes,
        }
    }
}

/// V-HACD settings (recorded in the summary).
#[derive(clap::Args)]
struct DecompositionArgs {
    /// Voxel resolution along the object's longest side.
    #[arg(long, default_value_t = DecompositionParams::default().resolution)]
    vhacd_resolution: u32,
    /// Concavity tolerated per hull, as a fraction of the bounding-box diagonal.
    #[arg(long, default_value_t = DecompositionParams::default().concavity)]
    vhacd_concavity: f64,
    #[arg(long, default_value_t = DecompositionParams::default().max_hulls)]
    max_hulls: u32,
}

impl DecompositionArgs {
    fn params(&self) -> DecompositionParams {
        DecompositionParams { resolution: self.vhacd_resolution, concavity: self.vhacd_concavity, max_hulls: self.max_hulls }
    }
}

#[derive(clap::Args)]
struct SceneArgs {
    /// ACRONYM h5 file of the object.
    object: PathBuf,
    /// Dataset root that `object/file` is relative to [default: the h5's grandparent folder].
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Row of the grasp to place the hand at.
    #[arg(long, default_value_t = 0)]
    grasp: usize,
    #[arg(long, default_value = "lift", value_parser = PRESETS)]
    protocol: String,
    /// Output folder for scene.xml and the object's mesh.
    #[arg(long)]
    out: PathBuf,
    #[arg(long)]
    cache: Option<PathBuf>,
}

fn parse_shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text).map_err(|e| e.to_string())
}

fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn protocol(name: &str) -> Result<Protocol> {
    Protocol::preset(name).ok_or_else(|| anyhow!("unknown protocol {name}"))
}

fn eval(args: EvalArgs) -> Result<()> {
    let mut objects = if args.objects.is_empty() { dataset_objects(&args.dataset)? } else { args.objects.clone() };
    if let Some(subset) = &args.subset {
        objects = Subset::parse(subset).select(&objects);
        if objects.is_empty() {
            anyhow::bail!("--subset {subset}: no object of {} belongs to it", args.dataset.display());
        }
    }
    let base = EvalOptions {
        dataset_root: args.dataset.clone(),
        objects: objects.clone(),
        grasp_sets: None,
        protocol: match &args.protocol_file {
            Some(file) => Protocol::from_file(file)?,
            None => protocol(&args.protocol)?,
        },
        threads: args.threads.max(1),
        seed: args.seed,
        sample: args.sample,
        emd: args.emd.params(),
        shard: args.shard,
        step_budget: args.step_budget,
        out_dir: args.out.clone(),
        cache_dir: args.cache.clone().or_else(default_cache_dir),
        decomposition: args.decomposition.params(),
        quiet: args.quiet,
    };
    // One run per model: each into its own folder, over the objects it has grasps for.
    let runs: Vec<EvalOptions> = match (&args.grasps, &args.manifest) {
        (Some(file), _) => {
            let [object] = objects.as_slice() else { anyhow::bail!("--grasps evaluates one object: name exactly one OBJECT.h5") };
            let files = [(object_stem(object), file.clone())].into();
            vec![EvalOptions { grasp_sets: Some(GraspSets { format: args.format, files }), ..base }]
        }
        (None, Some(manifest)) => read_manifest(manifest)?
            .into_iter()
            .map(|(model, sets)| {
                let known: Vec<String> = objects.iter().map(|h5| object_stem(h5)).collect();
                if let Some(missing) = sets.files.keys().find(|o| args.subset.is_none() && !known.contains(o)) {
                    anyhow::bail!("{}: model {model}: object {missing} is not among the objects to evaluate", manifest.display());
                }
                Ok(EvalOptions {
                objects: objects.iter().filter(|h5| sets.files.contains_key(&object_stem(h5))).cloned().collect(),
                out_dir: args.out.join(&model),
                grasp_sets: Some(sets),
                ..base.clone()
            })
            })
            .collect::<Result<_>>()?,
        (None, None) => vec![base],
    };
    for options in &runs {
        let summary = evaluate(options)?;
        print!("{}", summary.human());
        println!("results: {}", options.out_dir.display());
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Eval(args) => eval(args),
        Command::Scene(args) => {
            let dataset = match args.dataset {
                Some(d) => d,
                None => args.object.parent().and_then(|p| p.parent()).map(PathBuf::from).context("cannot infer --dataset")?,
            };
            let written = mjgrasp::scene::export::export_scene(
                &args.object,
                &dataset,
                args.grasp,
                &protocol(&args.protocol)?,
                &args.out,
                args.cache.or_else(default_cache_dir).as_deref(),
            )?;
            println!("{}", written.display());
            Ok(())
        }
        Command::Demo { out, grasps, seed } => {
            for h5 in mjgrasp::demo::write_demo_dataset(&out, grasps, seed)? {
                println!("{}", h5.display());
            }
            Ok(())
        }
        Command::Merge { shards, out } => {
            let summary = mjgrasp::merge::merge(&shards, &out)?;
            print!("{}", summary.human());
            println!("results: {}", out.display());
            Ok(())
        }
        Command::Protocol { name } => {
            println!("{}", serde_json::to_string_pretty(&protocol(&name)?)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mjgrasp: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
