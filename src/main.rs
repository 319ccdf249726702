//! The `mjgrasp` command line: a thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand};

use mjgrasp::batch::{DEFAULT_STEP_BUDGET, EvalOptions, Shard, dataset_objects, evaluate, object_stem};
use mjgrasp::inputs::manifest::{GraspSets, Subset, read_manifest};
use mjgrasp::report::paper::{ModelRow, ModelRun, write_tables};
use mjgrasp::scene::gripper::{Gripper, read_gripper};
use mjgrasp::report::plots::{PlotData, write_plots};
use mjgrasp::geometry::decomposition::{DecompositionParams, default_cache_dir};
use mjgrasp::inputs::conventions::{FrameConvention, GraspFormat};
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
        /// Also label the grasps with the `lift` protocol and write three models of known quality
        /// (the good grasps, noisy copies, random poses) with a manifest under OUT/models.
        #[arg(long)]
        models: bool,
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
    /// Paper tables (Markdown, LaTeX, CSV, JSON) and plots (PNG, SVG) comparing models' runs.
    Report {
        /// Model runs: `name=folder`, or folders named after their model.
        models: Vec<String>,
        /// Every subfolder of this folder that holds a run (as `eval --manifest` writes them).
        #[arg(long, value_name = "DIR")]
        runs: Option<PathBuf>,
        /// Output folder for the tables and plots.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compare two result files (or output folders) grasp by grasp.
    Compare {
        a: PathBuf,
        b: PathBuf,
        /// Also write the whole comparison, every disagreement included, as JSON.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Disagreements listed on the terminal.
        #[arg(long, default_value_t = 20)]
        list: usize,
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
    /// A parallel-jaw gripper spec (JSON naming a URDF) instead of the bundled Franka hand.
    #[arg(long, value_name = "SPEC")]
    gripper: Option<PathBuf>,
    /// Only these objects: `subset1` or `mugs` (the thesis's subsets) or a class list (Mug,Bowl).
    #[arg(long)]
    subset: Option<String>,
    /// Layout of the --grasps file (a generator's convention).
    #[arg(long, value_enum, default_value = "acronym")]
    format: GraspFormat,
    /// The generator's gripper frame, when not ACRONYM's: a JSON frame-convention file.
    #[arg(long, value_name = "FILE")]
    convention: Option<PathBuf>,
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
    /// A parallel-jaw gripper spec (JSON naming a URDF) instead of the bundled Franka hand.
    #[arg(long, value_name = "SPEC")]
    gripper: Option<PathBuf>,
}

/// The bundled Franka hand, or the URDF gripper of a spec file.
fn gripper(spec: Option<&std::path::Path>) -> Result<Gripper> {
    spec.map_or(Ok(Gripper::Franka), read_gripper)
}

/// A URDF gripper closes with its own force.
fn with_grip_force(mut protocol: Protocol, gripper: &Gripper) -> Protocol {
    if let Some(force) = gripper.info().grip_force {
        protocol.grip_force = force;
    }
    protocol
}

fn parse_shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text).map_err(|e| e.to_string())
}

/// Writes to stdout; a closed pipe (`mjgrasp … | head`) ends the program quietly instead of panicking.
fn write_stdout(args: std::fmt::Arguments) {
    use std::io::Write;
    if let Err(e) = std::io::stdout().write_fmt(args) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("mjgrasp: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

macro_rules! out {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*)) };
}

macro_rules! outln {
    ($($arg:tt)*) => { write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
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
    let hand = gripper(args.gripper.as_deref())?;
    let chosen = match &args.protocol_file {
        Some(file) => Protocol::from_file(file)?,
        None => protocol(&args.protocol)?,
    };
    let base = EvalOptions {
        dataset_root: args.dataset.clone(),
        objects: objects.clone(),
        grasp_sets: None,
        protocol: with_grip_force(chosen, &hand),
        gripper: hand,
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
            let convention = args.convention.as_deref().map(FrameConvention::read).transpose()?;
            vec![EvalOptions { grasp_sets: Some(GraspSets { format: args.format, convention, files }), ..base }]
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
        out!("{}", summary.human());
        outln!("results: {}", options.out_dir.display());
    }
    Ok(())
}

fn report(models: Vec<String>, runs: Option<PathBuf>, out: &std::path::Path) -> Result<()> {
    let mut list: Vec<ModelRun> = models.iter().map(|m| ModelRun::parse(m)).collect();
    if let Some(dir) = runs {
        let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
            .with_context(|| format!("{}: cannot list", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join(mjgrasp::batch::SUMMARY_FILE).is_file())
            .collect();
        found.sort();
        list.extend(found.iter().map(|p| ModelRun::parse(&p.to_string_lossy())));
    }
    if list.is_empty() {
        anyhow::bail!("report needs model runs: name=folder arguments or --runs DIR");
    }
    let rows = list.iter().map(ModelRow::of).collect::<Result<Vec<_>>>()?;
    out!("{}", write_tables(&rows, out)?);
    let plots = write_plots(&PlotData::read(&list, rows)?, out)?;
    outln!("tables: {}/table.{{md,tex,csv,json}}", out.display());
    for p in plots {
        outln!("plot: {}", p.display());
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
            let hand = gripper(args.gripper.as_deref())?;
            let written = mjgrasp::scene::export::export_scene(
                &args.object,
                &dataset,
                args.grasp,
                &with_grip_force(protocol(&args.protocol)?, &hand),
                &hand,
                &args.out,
                args.cache.or_else(default_cache_dir).as_deref(),
            )?;
            outln!("{}", written.display());
            Ok(())
        }
        Command::Demo { out, grasps, seed, models } => {
            if models {
                let manifest = mjgrasp::demo::models::write_demo_models(&out, grasps, seed, &protocol("lift")?, default_threads(), default_cache_dir())?;
                outln!("{}", manifest.display());
                return Ok(());
            }
            for h5 in mjgrasp::demo::write_demo_dataset(&out, grasps, seed)? {
                outln!("{}", h5.display());
            }
            Ok(())
        }
        Command::Merge { shards, out } => {
            let summary = mjgrasp::merge::merge(&shards, &out)?;
            out!("{}", summary.human());
            outln!("results: {}", out.display());
            Ok(())
        }
        Command::Report { models, runs, out } => report(models, runs, &out),
        Command::Compare { a, b, json, list } => {
            let comparison = mjgrasp::report::compare::compare(&a, &b)?;
            out!("{}", comparison.human(list));
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_vec_pretty(&comparison)?).with_context(|| format!("{}: cannot write", path.display()))?;
            }
            Ok(())
        }
        Command::Protocol { name } => {
            outln!("{}", serde_json::to_string_pretty(&protocol(&name)?)?);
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
