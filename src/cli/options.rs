//! The command line's options, subcommand by subcommand (clap).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use mjgrasp::batch::DEFAULT_STEP_BUDGET;
use mjgrasp::geometry::decomposition::{AutoParams, CoacdParams, CutsParams, DecompositionParams, Preprocess, VhacdParams};
use mjgrasp::inputs::conventions::GraspFormat;
use mjgrasp::metrics::emd::EmdParams;
use mjgrasp::protocol::PRESETS;
use mjgrasp::shard::Shard;
use mjgrasp::spec::{Setting, SettingNames};

#[derive(Parser)]
#[command(name = "mjgrasp", version = mjgrasp::VERSION_LINE, about = "Deterministic MuJoCo evaluator for parallel-jaw grasps on ACRONYM objects")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate grasps and write per-grasp records (grasps.jsonl) and a summary (summary.json).
    Eval(Box<EvalArgs>),
    /// Fill the hull cache for a dataset's objects in parallel (what `eval` would decompose).
    Prepare(PrepareArgs),
    /// Predict a run's wall time and utilisation on other worker counts from its timings.jsonl.
    Schedule {
        /// An output folder of `eval` (it holds timings.jsonl).
        run: PathBuf,
        /// Worker counts to predict, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2, 4, 8, 16, 32, 64])]
        workers: Vec<usize>,
        /// Predict for N objects like the run's (its objects repeated in order), e.g. a whole dataset.
        #[arg(long, value_name = "N")]
        objects: Option<usize>,
    },
    /// Write a self-contained MJCF of one trial, to open in MuJoCo's viewer.
    Scene(SceneArgs),
    /// Write one object's trials for another engine: scene.json (the engine-neutral world, the
    /// protocol, each grasp's start pose, seed and verdict), the mesh and convex parts as OBJ, and
    /// each trial's commands as CSV (docs/engines.md).
    ExportScene(ExportSceneArgs),
    /// Simulate one recorded trial again (the run's protocol, gripper, seed and geometry), check
    /// its verdict against the record, and write its trajectory as an animated glTF (.glb).
    Replay(ReplayArgs),
    /// Write objects' collision parts as OBJ files with a JSON index (read back with --hulls).
    Hulls(HullsArgs),
    /// Decompose one mesh for a parent mjgrasp process (its isolation boundary; not for users).
    #[command(hide = true)]
    DecomposeWorker {
        /// The request file the parent wrote: the mesh and the backend's settings.
        #[arg(long)]
        request: PathBuf,
        /// Where to write the parts (or the backend's failure) for the parent.
        #[arg(long)]
        response: PathBuf,
    },
    /// Write the bundled demo data set: procedural objects in the ACRONYM layout with sampled
    /// grasps, and a mesh-only object (OUT/mesh-only: STL, object spec, 2F-140 grasps as YAML).
    Demo {
        /// Output dataset root.
        #[arg(long)]
        out: PathBuf,
        /// Candidate grasps per object.
        #[arg(long, default_value_t = 40)]
        grasps: usize,
        /// The seed of the grasp sampler (the same seed writes the same data set).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also label the grasps with the `lift` protocol and write three models of known quality
        /// (the good grasps, noisy copies, random poses) with a manifest under OUT/models, beside the
        /// mesh-only object; prints only the manifest's path.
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
    /// Paper tables (Markdown, LaTeX, CSV, JSON) and plots (SVG, PNG, PDF) comparing models' runs.
    Report {
        /// Model runs: `name=folder`, or folders named after their model.
        models: Vec<String>,
        /// Every subfolder of this folder that holds a run (as `eval --manifest` writes them).
        #[arg(long, value_name = "DIR")]
        runs: Option<PathBuf>,
        /// Output folder for the tables and plots.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        html: HtmlArgs,
        /// Decomposition cache the replays read [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Compute differences between runs that differ in protocol, gripper, decomposition or
        /// versions too (the caption says so); otherwise the table says why it has none.
        #[arg(long)]
        allow_different: bool,
    },
    /// Compare two runs grasp by grasp: output folders, records files, or another engine's
    /// verdicts as JSONL or CSV (docs/schema.md). Runs of different geometry or grippers are
    /// refused unless --allow-different.
    Compare {
        /// The first run: an output folder, a records file, or verdicts as JSONL or CSV.
        a: PathBuf,
        /// The second run, as A; differences are B − A.
        b: PathBuf,
        /// Also write the whole comparison, every disagreement included, as JSON.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Disagreements listed on the terminal.
        #[arg(long, default_value_t = 20)]
        list: usize,
        /// Compare runs whose grippers or convex parts differ (a disagreement then mixes the
        /// engines with the scenes).
        #[arg(long)]
        allow_different: bool,
        /// Also write the comparison as one offline HTML page, with the first disagreeing grasps
        /// replayed in each run that is a local output folder, side by side.
        #[arg(long, value_name = "FILE")]
        html: Option<PathBuf>,
        /// Disagreeing grasps replayed on the page.
        #[arg(long, value_name = "N", default_value_t = 8, requires = "html")]
        replays: usize,
        /// Decomposition cache the replays read [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
        #[arg(long)]
        cache: Option<PathBuf>,
    },
    /// Print a protocol's parameters as JSON.
    Protocol {
        /// The preset to print.
        #[arg(value_parser = PRESETS)]
        name: String,
    },
}

impl Command {
    /// What the command says when it did none of its work (exit status 2), in its own words.
    pub fn nothing_done(&self) -> &'static str {
        match self {
            Command::Prepare(_) | Command::Hulls(_) => "no object was decomposed",
            _ => "nothing was evaluated",
        }
    }
}

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Dataset root: an ACRONYM layout (grasps/*.h5, meshes/) or a folder of meshes and object
    /// specs [default: the named objects; an h5's grandparent folder resolves its mesh].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// An object given as a mesh (.obj, .stl, .ply, .glb, .gltf) or an object spec (.json);
    /// repeatable, as the positional OBJECTS.
    #[arg(long, value_name = "FILE")]
    pub mesh: Vec<PathBuf>,
    /// Density of objects given as a bare mesh, kg/m³ (ACRONYM's).
    #[arg(long, default_value_t = mjgrasp::geometry::mass::ACRONYM_DENSITY)]
    pub density: f64,
    /// Protocol preset.
    #[arg(long, default_value = "lift", value_parser = PRESETS)]
    pub protocol: String,
    /// A protocol file (JSON, as `mjgrasp protocol NAME` prints it) instead of a preset.
    #[arg(long, value_name = "FILE", conflicts_with = "protocol")]
    pub protocol_file: Option<PathBuf>,
    /// Physics engine: MuJoCo, or rapier on the same scene (docs/engines.md).
    #[arg(long, default_value = "mujoco", value_parser = ["mujoco", "rapier"])]
    pub engine: String,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = default_threads())]
    pub threads: usize,
    /// The run's seed: which grasps --sample takes, and each grasp's perturbations (a grasp's
    /// verdict depends on the seed, never on the threads or the order).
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
    #[command(flatten)]
    pub gripper: GripperArgs,
    /// Only these objects: `subset1` or `mugs` (the thesis's subsets) or a class list (Mug,Bowl).
    #[arg(long)]
    pub subset: Option<String>,
    /// Layout of the --grasps file (a generator's convention) [default: from its extension: .yaml
    /// graspgen, .csv pose-quat, .npy/.npz/.json/.h5 acronym].
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// The generator's gripper frame, when not the gripper's own: a named convention (acronym,
    /// graspgen-franka-panda, graspgen-robotiq-2f-85, graspgen-robotiq-2f-140, cgdf) or a JSON file.
    #[arg(long, value_name = "NAME|FILE")]
    pub convention: Option<String>,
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
    #[command(flatten)]
    pub html: HtmlArgs,
    /// Object files to evaluate: ACRONYM .h5, meshes, object specs [default: all under --dataset].
    pub objects: Vec<PathBuf>,
}

/// Which hand judges the grasps.
#[derive(clap::Args)]
pub struct HtmlArgs {
    /// Also write report.html: one self-contained page with the tables, the plots, every object's
    /// row (sortable, filterable) and a 3D viewer of chosen replays.
    #[arg(long)]
    pub html: bool,
    /// Replays on the page: disagreements with labels, failures of each stage, successes.
    #[arg(long, value_name = "N", default_value_t = 20, requires = "html")]
    pub replays: usize,
}

#[derive(clap::Args)]
pub struct GripperArgs {
    /// franka, robotiq-2f-85, robotiq-2f-140, menagerie-robotiq-2f-85, mjcf:FILE (an MJCF
    /// gripper with its interface file; docs/grippers.md), or a gripper spec (JSON naming a URDF)
    /// [default: the gripper the grasps name; franka for ACRONYM's grasps and the acronym and
    /// graspldm formats; otherwise required].
    #[arg(long, value_name = "NAME|SPEC")]
    pub gripper: Option<String>,
    /// Evaluate grasps made for another gripper (their file or convention says which) with this one.
    #[arg(long)]
    pub force_gripper: bool,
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

/// Layout of a grasp file: the library's [`GraspFormat`] as a flag's values (the library's types
/// carry no command-line derives; these mirror them, their names the same as in run specs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// `[N,4,4]` homogeneous matrices in the ACRONYM frame (SE(3)-DiffusionFields, CGDF, GraspLDM's matrices).
    Acronym,
    /// `[N,6]` rows of translation and modified Rodrigues parameters.
    Graspldm,
    /// `[N,17]` GraspNet-1Billion rows.
    Graspnet,
    /// GraspGen's `isaac_grasp` YAML.
    Graspgen,
    /// `[N,7|8]` rows of position, quaternion (w first) and an optional score.
    PoseQuat,
}

impl From<FormatArg> for GraspFormat {
    fn from(format: FormatArg) -> Self {
        match format {
            FormatArg::Acronym => GraspFormat::Acronym,
            FormatArg::Graspldm => GraspFormat::Graspldm,
            FormatArg::Graspnet => GraspFormat::Graspnet,
            FormatArg::Graspgen => GraspFormat::Graspgen,
            FormatArg::PoseQuat => GraspFormat::PoseQuat,
        }
    }
}

/// CoACD's remeshing choice ([`Preprocess`]) as a flag's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PreprocessArg {
    /// Remesh to a manifold first only when the mesh is not one.
    Auto,
    On,
    Off,
}

impl From<PreprocessArg> for Preprocess {
    fn from(preprocess: PreprocessArg) -> Self {
        match preprocess {
            PreprocessArg::Auto => Preprocess::Auto,
            PreprocessArg::On => Preprocess::On,
            PreprocessArg::Off => Preprocess::Off,
        }
    }
}

/// Which decomposition backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// V-HACD (parry3d-f64).
    Vhacd,
    /// CoACD (its C library, fetched by scripts/fetch-coacd.sh).
    Coacd,
    /// Plane cuts of the surface, each piece's exact hull, until every part is within --cuts-tolerance-mm
    /// (seconds where CoACD takes minutes; docs/geometry.md).
    Cuts,
    /// V-HACD; CoACD where V-HACD misses --excess-target-mm and CoACD is closer to the surface.
    Auto,
}

/// Where an object's collision parts come from (recorded in the summary and run.json).
#[derive(clap::Args)]
pub struct DecompositionArgs {
    /// The decomposition backend [default: cuts].
    #[arg(long, value_enum)]
    pub decomposition: Option<Backend>,
    /// Use the parts in DIR/<object>/ (as `mjgrasp hulls` writes them, or OBJ files of another
    /// tool) instead of decomposing.
    #[arg(long, value_name = "DIR")]
    pub hulls: Option<PathBuf>,
    /// At most this many parts [default: 64 for V-HACD and cuts, no limit for CoACD].
    #[arg(long)]
    pub max_hulls: Option<u32>,
    /// auto: the excess p95 (mm) V-HACD's parts may have before CoACD is used [default: 3].
    #[arg(long, value_name = "MM")]
    pub excess_target_mm: Option<f64>,
    /// V-HACD: voxel resolution along the object's longest side [default: 192].
    #[arg(long)]
    pub vhacd_resolution: Option<u32>,
    /// V-HACD: concavity tolerated per part, as a fraction of the bounding-box diagonal [default: 0.01].
    #[arg(long)]
    pub vhacd_concavity: Option<f64>,
    /// Cuts: a part is cut again while its excess p95 is above this [default: 1 mm].
    #[arg(long, value_name = "MM")]
    pub cuts_tolerance_mm: Option<f64>,
    /// Cuts: … or while any point sampled on its hull sticks out more than this [default: 3 mm].
    #[arg(long, value_name = "MM")]
    pub cuts_max_excess_mm: Option<f64>,
    /// CoACD: concavity threshold, smaller gives more and tighter parts [default: 0.05].
    #[arg(long)]
    pub coacd_threshold: Option<f64>,
    /// CoACD: remesh to a manifold first [default: auto].
    #[arg(long, value_enum)]
    pub coacd_preprocess: Option<PreprocessArg>,
    /// CoACD: voxel resolution of that remeshing [default: 50].
    #[arg(long)]
    pub coacd_preprocess_resolution: Option<u32>,
    /// CoACD: surface samples per part when measuring concavity [default: 2000].
    #[arg(long)]
    pub coacd_resolution: Option<u32>,
    /// CoACD: Monte-Carlo tree search iterations [default: 30].
    #[arg(long)]
    pub coacd_mcts_iterations: Option<u32>,
    /// CoACD: child nodes (candidate cuts) per node of its tree search [default: 20].
    #[arg(long)]
    pub coacd_mcts_nodes: Option<u32>,
    /// CoACD: depth of its tree search, in cuts [default: 3].
    #[arg(long)]
    pub coacd_mcts_depth: Option<u32>,
    /// CoACD: decimate each part to at most N vertices [default: no decimation].
    #[arg(long, value_name = "N")]
    pub coacd_max_hull_vertices: Option<u32>,
}

impl DecompositionArgs {
    /// The settings; options of a backend not in use are refused rather than ignored.
    pub fn params(&self) -> Result<DecompositionParams, String> {
        let coacd_given = self.coacd_threshold.is_some()
            || self.coacd_preprocess.is_some()
            || self.coacd_preprocess_resolution.is_some()
            || self.coacd_resolution.is_some()
            || self.coacd_mcts_iterations.is_some()
            || self.coacd_mcts_nodes.is_some()
            || self.coacd_mcts_depth.is_some()
            || self.coacd_max_hull_vertices.is_some();
        let vhacd_given = self.vhacd_resolution.is_some() || self.vhacd_concavity.is_some();
        let cuts_given = self.cuts_tolerance_mm.is_some() || self.cuts_max_excess_mm.is_some();
        if let Some(dir) = &self.hulls {
            if coacd_given || vhacd_given || cuts_given || self.max_hulls.is_some() || self.excess_target_mm.is_some() || self.decomposition.is_some() {
                return Err("--hulls uses given parts: it takes no decomposition options".into());
            }
            return Ok(DecompositionParams::Given { dir: dir.clone() });
        }
        let default = || Backend::from_str(DecompositionParams::default().backend(), false).expect("the library's default backend is a CLI choice");
        let backend = self.decomposition.unwrap_or_else(default);
        if self.excess_target_mm.is_some() && backend != Backend::Auto {
            return Err("--excess-target-mm needs --decomposition auto".into());
        }
        match backend {
            Backend::Vhacd | Backend::Cuts if coacd_given => Err("--coacd-* options need --decomposition coacd or auto".into()),
            Backend::Coacd | Backend::Cuts if vhacd_given => Err("--vhacd-* options need --decomposition vhacd or auto".into()),
            Backend::Vhacd | Backend::Coacd | Backend::Auto if cuts_given => Err("--cuts-* options need --decomposition cuts".into()),
            Backend::Vhacd => Ok(DecompositionParams::Vhacd(self.vhacd())),
            Backend::Coacd => Ok(DecompositionParams::Coacd(self.coacd())),
            Backend::Cuts => Ok(DecompositionParams::Cuts(self.cuts())),
            Backend::Auto => Ok(DecompositionParams::Auto(AutoParams {
                target_excess_p95_mm: self.excess_target_mm.unwrap_or(AutoParams::default().target_excess_p95_mm),
                vhacd: self.vhacd(),
                coacd: self.coacd(),
            })),
        }
    }

    fn vhacd(&self) -> VhacdParams {
        let d = VhacdParams::default();
        VhacdParams {
            resolution: self.vhacd_resolution.unwrap_or(d.resolution),
            concavity: self.vhacd_concavity.unwrap_or(d.concavity),
            max_hulls: self.max_hulls.unwrap_or(d.max_hulls),
        }
    }

    fn cuts(&self) -> CutsParams {
        let d = CutsParams::default();
        CutsParams {
            tolerance_mm: self.cuts_tolerance_mm.unwrap_or(d.tolerance_mm),
            max_excess_mm: self.cuts_max_excess_mm.unwrap_or(d.max_excess_mm),
            max_hulls: self.max_hulls.unwrap_or(d.max_hulls),
        }
    }

    fn coacd(&self) -> CoacdParams {
        let d = CoacdParams::default();
        CoacdParams {
            threshold: self.coacd_threshold.unwrap_or(d.threshold),
            max_hulls: self.max_hulls.or(d.max_hulls),
            preprocess: self.coacd_preprocess.map_or(d.preprocess, Into::into),
            preprocess_resolution: self.coacd_preprocess_resolution.unwrap_or(d.preprocess_resolution),
            sample_resolution: self.coacd_resolution.unwrap_or(d.sample_resolution),
            mcts_iterations: self.coacd_mcts_iterations.unwrap_or(d.mcts_iterations),
            mcts_nodes: self.coacd_mcts_nodes.unwrap_or(d.mcts_nodes),
            mcts_max_depth: self.coacd_mcts_depth.unwrap_or(d.mcts_max_depth),
            max_hull_vertices: self.coacd_max_hull_vertices.or(d.max_hull_vertices),
            ..d
        }
    }
}

#[derive(clap::Args)]
pub struct PrepareArgs {
    /// ACRONYM dataset root [default: each h5's grandparent folder].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Prepare only shard i of n: the objects at positions i, i+n, … (as `eval --shard`).
    #[arg(long, value_name = "i/n", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Objects decomposed at once (the parts do not depend on it).
    #[arg(long, default_value_t = default_threads())]
    pub threads: usize,
    /// Decomposition cache folder [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub decomposition: DecompositionArgs,
    /// No notices of the cold stages on stderr (the table and errors still print).
    #[arg(long)]
    pub quiet: bool,
    /// ACRONYM files to prepare [default: all grasps/*.h5 under --dataset].
    pub objects: Vec<PathBuf>,
}

#[derive(clap::Args)]
pub struct ExportSceneArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Export a seeded subset of N grasps, the ones `eval --sample N --seed` evaluates
    /// [default: every grasp; each trial's commands are a CSV of about 0.2 MB].
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    /// The seed that chooses the subset, as `eval --seed`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The engine whose trials issue the commands and verdicts in the export.
    #[arg(long, default_value = "mujoco", value_parser = ["mujoco", "rapier"])]
    pub engine: String,
}

#[derive(clap::Args)]
pub struct SceneArgs {
    /// The object: an ACRONYM .h5, a mesh or an object spec.
    pub object: PathBuf,
    /// A grasp file for the object (required for a mesh or spec), as `eval --grasps`.
    #[arg(long)]
    pub grasps: Option<PathBuf>,
    /// Layout of the --grasps file [default: from its extension, as `eval --format`].
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// The generator's gripper frame, as `eval --convention`.
    #[arg(long, value_name = "NAME|FILE")]
    pub convention: Option<String>,
    /// Dataset root that `object/file` is relative to [default: the h5's grandparent folder].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Row of the grasp to place the hand at.
    #[arg(long, default_value_t = 0)]
    pub grasp: usize,
    /// Protocol preset whose scene settings (timestep, contacts, hand) the scene takes.
    #[arg(long, default_value = "lift", value_parser = PRESETS)]
    pub protocol: String,
    /// Output folder for scene.xml and the object's mesh.
    #[arg(long)]
    pub out: PathBuf,
    /// Decomposition cache folder [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// franka, robotiq-2f-85, robotiq-2f-140, menagerie-robotiq-2f-85, mjcf:FILE (an MJCF
    /// gripper with its interface file), or a gripper spec (JSON naming a URDF).
    #[arg(long, value_name = "NAME|SPEC")]
    pub gripper: Option<String>,
    #[command(flatten)]
    pub decomposition: DecompositionArgs,
}

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// The run's output folder (it holds run.json and grasps.jsonl).
    pub run: PathBuf,
    /// The object file the run evaluated (an ACRONYM .h5, a mesh or an object spec).
    pub object: PathBuf,
    /// The grasp's row in its input (the record's grasp_index).
    pub grasp: usize,
    /// The .glb to write [default: RUN/replays/<object>-<grasp>.glb].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Dataset root that `object/file` is relative to [default: the h5's grandparent folder].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Frames per second of the trajectory.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Decomposition cache folder [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct HullsArgs {
    /// ACRONYM files whose parts to write.
    #[arg(required = true)]
    pub objects: Vec<PathBuf>,
    /// Dataset root [default: each h5's grandparent folder].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Output folder: DIR/<object>/part_NNN.obj and DIR/<object>/hulls.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Decomposition cache folder [default: $MJGRASP_CACHE or ~/.cache/mjgrasp].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub decomposition: DecompositionArgs,
}

/// How the command line names the settings of a run specification in its messages.
pub struct CliNames;

impl CliNames {
    fn flag(setting: Setting) -> &'static str {
        match setting {
            Setting::Objects => "OBJECTS",
            Setting::Dataset => "--dataset",
            Setting::Subset => "--subset",
            Setting::Grasps => "--grasps",
            Setting::Manifest => "--manifest",
            Setting::Format => "--format",
            Setting::Convention => "--convention",
            Setting::Gripper => "--gripper",
            Setting::ForceGripper => "--force-gripper",
            Setting::Protocol => "--protocol-file",
            Setting::Decomposition => "--decomposition",
            Setting::Threads => "--threads",
            Setting::Sample => "--sample",
            Setting::Density => "--density",
            Setting::StepBudget => "--step-budget",
            Setting::Out => "--out",
        }
    }

    /// The flag that sets a decomposition key, by the key's last part.
    fn decomposition_flag(key: &str) -> Option<&'static str> {
        Some(match key.rsplit('.').next()? {
            "resolution" => "--vhacd-resolution",
            "concavity" => "--vhacd-concavity",
            "max_hulls" => "--max-hulls",
            "target_excess_p95_mm" => "--excess-target-mm",
            "tolerance_mm" => "--cuts-tolerance-mm",
            "max_excess_mm" => "--cuts-max-excess-mm",
            "threshold" => "--coacd-threshold",
            "preprocess_resolution" => "--coacd-preprocess-resolution",
            "sample_resolution" => "--coacd-resolution",
            "mcts_iterations" => "--coacd-mcts-iterations",
            "mcts_nodes" => "--coacd-mcts-nodes",
            "mcts_max_depth" => "--coacd-mcts-depth",
            "max_hull_vertices" => "--coacd-max-hull-vertices",
            _ => return None,
        })
    }
}

impl SettingNames for CliNames {
    fn name(&self, setting: Setting) -> String {
        Self::flag(setting).into()
    }
    fn with_value(&self, setting: Setting, value: &str) -> String {
        format!("{} {value}", Self::flag(setting))
    }
    fn switched_on(&self, setting: Setting) -> String {
        Self::flag(setting).into()
    }
    fn key_with_value(&self, setting: Setting, key: &str, value: &str) -> String {
        match (setting, Self::decomposition_flag(key)) {
            (Setting::Decomposition, Some(flag)) => format!("{flag} {value}"),
            _ => format!("{} ({key} {value})", Self::flag(setting)),
        }
    }
}

pub fn parse_shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text).map_err(|e| e.to_string())
}

pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Parser)]
    struct Decomposition {
        #[command(flatten)]
        args: DecompositionArgs,
    }

    fn params(flags: &[&str]) -> Result<DecompositionParams, String> {
        Decomposition::try_parse_from(std::iter::once("mjgrasp").chain(flags.iter().copied())).unwrap().args.params()
    }

    /// Every option and argument of every command, with the command's path.
    fn every_argument(command: &clap::Command, path: &str, found: &mut Vec<(String, clap::Arg)>) {
        for arg in command.get_arguments() {
            found.push((path.to_string(), arg.clone()));
        }
        for sub in command.get_subcommands() {
            every_argument(sub, &format!("{path} {}", sub.get_name()), found);
        }
    }

    /// The flag's value that means `format`: a match over the library's variants, so that a new
    /// one cannot be left out of the command line.
    fn format_flag(format: GraspFormat) -> FormatArg {
        match format {
            GraspFormat::Acronym => FormatArg::Acronym,
            GraspFormat::Graspldm => FormatArg::Graspldm,
            GraspFormat::Graspnet => FormatArg::Graspnet,
            GraspFormat::Graspgen => FormatArg::Graspgen,
            GraspFormat::PoseQuat => FormatArg::PoseQuat,
        }
    }

    fn preprocess_flag(preprocess: Preprocess) -> PreprocessArg {
        match preprocess {
            Preprocess::Auto => PreprocessArg::Auto,
            Preprocess::On => PreprocessArg::On,
            Preprocess::Off => PreprocessArg::Off,
        }
    }

    /// A flag's value as clap spells it, and the library's value as a run spec spells it.
    fn names<F: ValueEnum, L: serde::Serialize>(flag: F, library: L) -> (String, String) {
        let spec = serde_json::to_value(library).unwrap().as_str().unwrap().to_string();
        (flag.to_possible_value().unwrap().get_name().to_string(), spec)
    }

    #[test]
    fn the_flags_values_are_the_library_values_under_the_run_specs_names() {
        for &flag in FormatArg::value_variants() {
            let format = GraspFormat::from(flag);
            assert_eq!(format_flag(format), flag);
            let (clap_name, spec_name) = names(flag, format);
            assert_eq!(clap_name, spec_name);
            assert_eq!(clap_name, format.name());
        }
        for &flag in PreprocessArg::value_variants() {
            let preprocess = Preprocess::from(flag);
            assert_eq!(preprocess_flag(preprocess), flag);
            let (clap_name, spec_name) = names(flag, preprocess);
            assert_eq!(clap_name, spec_name);
        }
    }

    #[test]
    fn every_flag_has_a_help_line_that_does_not_repeat_its_default() {
        use clap::CommandFactory;
        let mut found = Vec::new();
        every_argument(&Cli::command(), "mjgrasp", &mut found);
        assert!(found.len() > 100, "{} arguments", found.len());
        let mut faults = Vec::new();
        for (path, arg) in &found {
            let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
            if help.trim().is_empty() {
                faults.push(format!("{path} --{}: no help line", arg.get_id()));
            }
            // clap prints a given default itself; the text saying it again reads it twice.
            let long = arg.get_long_help().map(|h| h.to_string()).unwrap_or_default();
            if !arg.get_default_values().is_empty() && (help.contains("[default:") || long.contains("[default:")) {
                faults.push(format!("{path} --{}: its default twice", arg.get_id()));
            }
        }
        assert!(faults.is_empty(), "{}", faults.join("\n"));
    }

    #[test]
    fn no_decomposition_flag_gives_the_library_default() {
        assert_eq!(params(&[]), Ok(DecompositionParams::default()));
    }

    #[test]
    fn every_coacd_flag_reaches_its_setting_and_is_refused_without_coacd() {
        let flags = ["--coacd-mcts-iterations", "9", "--coacd-mcts-nodes", "7", "--coacd-mcts-depth", "2", "--coacd-resolution", "500"];
        let Ok(DecompositionParams::Auto(auto)) = params(&[&["--decomposition", "auto"], &flags[..]].concat()) else { panic!("auto expected") };
        let expected = CoacdParams { mcts_iterations: 9, mcts_nodes: 7, mcts_max_depth: 2, sample_resolution: 500, ..CoacdParams::default() };
        assert_eq!(auto.coacd, expected);
        // The default backend (cuts) refuses them as a named one does.
        for backend in [&["--decomposition", "vhacd"][..], &["--decomposition", "cuts"], &[]] {
            for pair in flags.chunks(2) {
                let refused = params(&[backend, pair].concat());
                assert_eq!(refused, Err("--coacd-* options need --decomposition coacd or auto".into()), "{backend:?} {pair:?}");
            }
        }
    }

    #[test]
    fn the_cuts_flags_reach_their_backend_and_no_other() {
        let cuts = params(&["--decomposition", "cuts", "--cuts-tolerance-mm", "2", "--cuts-max-excess-mm", "5", "--max-hulls", "40"]);
        assert_eq!(cuts, Ok(DecompositionParams::Cuts(CutsParams { tolerance_mm: 2.0, max_excess_mm: 5.0, max_hulls: 40 })));
        assert_eq!(
            params(&["--cuts-tolerance-mm", "2"]),
            Ok(DecompositionParams::Cuts(CutsParams { tolerance_mm: 2.0, ..CutsParams::default() })),
            "cuts is the default"
        );
        for backend in ["vhacd", "coacd", "auto"] {
            for flag in ["--cuts-tolerance-mm", "--cuts-max-excess-mm"] {
                assert_eq!(params(&["--decomposition", backend, flag, "2"]), Err("--cuts-* options need --decomposition cuts".into()), "{backend} {flag}");
            }
        }
    }
}
