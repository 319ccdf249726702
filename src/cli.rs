//! The command line's options, subcommand by subcommand (clap).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use mjgrasp::batch::{DEFAULT_STEP_BUDGET, Shard};
use mjgrasp::geometry::decomposition::DecompositionParams;
use mjgrasp::inputs::conventions::GraspFormat;
use mjgrasp::metrics::emd::EmdParams;
use mjgrasp::sim::protocol::PRESETS;

#[derive(Parser)]
#[command(name = "mjgrasp", version, about = "Deterministic MuJoCo evaluator for parallel-jaw grasps on ACRONYM objects")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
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
pub struct EvalArgs {
    /// ACRONYM dataset root (holds grasps/ and meshes/).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Protocol preset.
    #[arg(long, default_value = "lift", value_parser = PRESETS)]
    pub protocol: String,
    /// A protocol file (JSON, as `mjgrasp protocol NAME` prints it) instead of a preset.
    #[arg(long, value_name = "FILE", conflicts_with = "protocol")]
    pub protocol_file: Option<PathBuf>,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = default_threads())]
    pub threads: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder; an unfinished run in it is resumed.
    #[arg(long)]
    pub out: PathBuf,
    /// Evaluate this generated grasp set (.npy, .npz, .json, .csv, .h5) for the one named object.
    #[arg(long, conflicts_with = "manifest")]
    pub grasps: Option<PathBuf>,
    /// Evaluate the grasp sets of several models (JSON: model → object → file), each into
    /// OUT/<model>/.
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    /// A parallel-jaw gripper spec (JSON naming a URDF) instead of the bundled Franka hand.
    #[arg(long, value_name = "SPEC")]
    pub gripper: Option<PathBuf>,
    /// Only these objects: `subset1` or `mugs` (the thesis's subsets) or a class list (Mug,Bowl).
    #[arg(long)]
    pub subset: Option<String>,
    /// Layout of the --grasps file (a generator's convention).
    #[arg(long, value_enum, default_value = "acronym")]
    pub format: GraspFormat,
    /// The generator's gripper frame, when not ACRONYM's: a JSON frame-convention file.
    #[arg(long, value_name = "FILE")]
    pub convention: Option<PathBuf>,
    /// Evaluate at most N grasps per object (a seeded random subset).
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    #[command(flatten)]
    pub emd: EmdArgs,
    /// Evaluate only shard i of n: the objects at positions i, i+n, … (merge with `mjgrasp merge`).
    #[arg(long, value_name = "i/n", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Stop a trial after this many protocol steps, as a simulation error.
    #[arg(long, value_name = "STEPS", default_value_t = DEFAULT_STEP_BUDGET)]
    pub step_budget: u64,
    /// Decomposition cache folder [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub decomposition: DecompositionArgs,
    /// No progress bar or progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// ACRONYM files to evaluate [default: all grasps/*.h5 under --dataset].
    pub objects: Vec<PathBuf>,
}

/// EMD of a `--grasps` set to the dataset's good grasps (recorded in the summary).
#[derive(clap::Args)]
pub struct EmdArgs {
    /// Bootstrap episodes.
    #[arg(long, default_value_t = EmdParams::default().episodes)]
    pub emd_episodes: usize,
    /// Weight of the translation term (per metre).
    #[arg(long, default_value_t = 1.0)]
    pub emd_translation_weight: f64,
    /// Weight of the rotation term (1 − cos θ).
    #[arg(long, default_value_t = 1.0)]
    pub emd_rotation_weight: f64,
    /// Treat a grasp and its 180° turn about the approach axis as the same grasp.
    #[arg(long)]
    pub emd_symmetric: bool,
}

impl EmdArgs {
    pub fn params(&self) -> EmdParams {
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
pub struct DecompositionArgs {
    /// Voxel resolution along the object's longest side.
    #[arg(long, default_value_t = DecompositionParams::default().resolution)]
    pub vhacd_resolution: u32,
    /// Concavity tolerated per hull, as a fraction of the bounding-box diagonal.
    #[arg(long, default_value_t = DecompositionParams::default().concavity)]
    pub vhacd_concavity: f64,
    #[arg(long, default_value_t = DecompositionParams::default().max_hulls)]
    pub max_hulls: u32,
}

impl DecompositionArgs {
    pub fn params(&self) -> DecompositionParams {
        DecompositionParams { resolution: self.vhacd_resolution, concavity: self.vhacd_concavity, max_hulls: self.max_hulls }
    }
}

#[derive(clap::Args)]
pub struct SceneArgs {
    /// ACRONYM h5 file of the object.
    pub object: PathBuf,
    /// Dataset root that `object/file` is relative to [default: the h5's grandparent folder].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Row of the grasp to place the hand at.
    #[arg(long, default_value_t = 0)]
    pub grasp: usize,
    #[arg(long, default_value = "lift", value_parser = PRESETS)]
    pub protocol: String,
    /// Output folder for scene.xml and the object's mesh.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// A parallel-jaw gripper spec (JSON naming a URDF) instead of the bundled Franka hand.
    #[arg(long, value_name = "SPEC")]
    pub gripper: Option<PathBuf>,
}

pub fn parse_shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text).map_err(|e| e.to_string())
}

pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
