//! The run specification: what a user asks for — objects or a dataset, grasps with their format
//! and convention, a gripper, a protocol, decomposition settings, threads, sample, seed, shard,
//! output — validated in one place and resolved into the runs [`crate::batch::evaluate`]
//! executes. The CLI, the Python package and the demo only parse their input into a [`RunSpec`];
//! errors are [`SpecError`]s that each front end words in its own terms.

pub mod error;
pub mod strict;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::batch::{DEFAULT_STEP_BUDGET, EvalOptions, RunObserver};
use crate::engine::EngineKind;
use crate::geometry::cache::default_cache_dir;
use crate::geometry::decomposition::{DecompositionParams, Isolation};
use crate::geometry::mass::ACRONYM_DENSITY;
use crate::inputs::conventions::GraspFormat;
use crate::inputs::dataset::dataset_objects;
use crate::inputs::manifest::{GraspSets, Subset, read_manifest};
use crate::metrics::emd::EmdParams;
use crate::protocol::{Protocol, ProtocolId};
use crate::scene::gripper::{ChosenGripper, Gripper, Named};
use crate::shard::Shard;

pub use error::{NeutralNames, Setting, SettingNames, SpecError};

/// Where the protocol comes from.
#[derive(Debug, Clone)]
pub enum ProtocolSource {
    /// A preset by name (`lift`, `acronym`, …).
    Preset(String),
    /// A JSON file in the layout `mjgrasp protocol NAME` prints.
    File(PathBuf),
    /// The same layout as a JSON value (a Python dict).
    Value(serde_json::Value),
}

/// What a user asks for; [`RunSpec::new`] gives every setting its default.
#[derive(Clone)]
pub struct RunSpec {
    /// Resolves ACRONYM files' `object/file`; the source of objects when none are named.
    pub dataset: Option<PathBuf>,
    /// Object files: ACRONYM h5, meshes, object specs.
    pub objects: Vec<PathBuf>,
    /// `subset1`, `mugs` or a class list.
    pub subset: Option<String>,
    /// kg/m³ of an object given as a bare mesh.
    pub density: f64,
    /// A generated grasp set for the one named object.
    pub grasps: Option<PathBuf>,
    /// Grasp sets of several models (one run each).
    pub manifest: Option<PathBuf>,
    /// The grasp file's layout; `None`: recognised from its extension.
    pub format: Option<GraspFormat>,
    /// A named frame convention or a convention file.
    pub convention: Option<String>,
    /// A bundled gripper's name or a gripper spec file; `None`: the one the grasps are for.
    pub gripper: Option<String>,
    /// Judge grasps made for another gripper with `gripper` anyway.
    pub force_gripper: bool,
    pub protocol: ProtocolSource,
    /// The physics engine (`mujoco` unless asked).
    pub engine: EngineKind,
    pub decomposition: DecompositionParams,
    /// `None`: every core.
    pub threads: Option<usize>,
    pub seed: u64,
    pub sample: Option<usize>,
    pub emd: EmdParams,
    pub shard: Option<Shard>,
    pub step_budget: u64,
    pub out: PathBuf,
    /// `None`: `$MJGRASP_CACHE`, else `~/.cache/mjgrasp`.
    pub cache: Option<PathBuf>,
    pub isolation: Isolation,
    pub quiet: bool,
    pub observer: Option<Arc<dyn RunObserver>>,
}

impl RunSpec {
    /// A run into `out` with every default: the `lift` protocol, plane cuts' decomposition in this
    /// process, all cores, seed 0, every grasp.
    pub fn new(out: impl Into<PathBuf>) -> RunSpec {
        RunSpec {
            dataset: None,
            objects: Vec::new(),
            subset: None,
            density: ACRONYM_DENSITY,
            grasps: None,
            manifest: None,
            format: None,
            convention: None,
            gripper: None,
            force_gripper: false,
            protocol: ProtocolSource::Preset("lift".into()),
            engine: EngineKind::Mujoco,
            decomposition: DecompositionParams::default(),
            threads: None,
            seed: 0,
            sample: None,
            emd: EmdParams::default(),
            shard: None,
            step_budget: DEFAULT_STEP_BUDGET,
            out: out.into(),
            cache: None,
            isolation: Isolation::InProcess,
            quiet: false,
            observer: None,
        }
    }

    /// The runs this specification asks for — one, or one per model of a manifest, each into
    /// `out/<model>` — every setting checked.
    pub fn runs(&self) -> Result<Vec<EvalOptions>, SpecError> {
        let threads = threads(self.threads)?;
        at_least_one(Setting::Sample, self.sample.map(|n| n as u64))?;
        at_least_one(Setting::StepBudget, Some(self.step_budget))?;
        if !(self.density.is_finite() && self.density > 0.0) {
            return Err(SpecError::OutOfRange { setting: Setting::Density, value: self.density.to_string(), rule: "must be a positive number of kg/m³" });
        }
        check_decomposition(&self.decomposition)?;
        let (protocol, protocol_id) = self.protocol.resolve()?;
        let (root, objects) = self.objects()?;
        let base = EvalOptions {
            dataset_root: root,
            objects: objects.clone(),
            density: self.density,
            grasp_sets: None,
            protocol: protocol.clone(),
            protocol_id,
            protocol_file: match &self.protocol {
                ProtocolSource::File(path) => Some(path.clone()),
                _ => None,
            },
            gripper: ChosenGripper::default(),
            engine: self.engine,
            threads,
            seed: self.seed,
            sample: self.sample,
            emd: self.emd,
            shard: self.shard,
            step_budget: self.step_budget,
            out_dir: self.out.clone(),
            cache_dir: self.cache.clone().or_else(default_cache_dir),
            decomposition: self.decomposition.clone(),
            isolation: self.isolation.clone(),
            quiet: self.quiet,
            observer: self.observer.clone(),
        };
        let mut runs = match (&self.grasps, &self.manifest) {
            (Some(_), Some(_)) => return Err(SpecError::Conflict { setting: Setting::Grasps, other: Setting::Manifest, why: "give one of them" }),
            (Some(file), None) => {
                let [object] = objects.as_slice() else {
                    return Err(SpecError::Conflict { setting: Setting::Grasps, other: Setting::Objects, why: "a grasp file is for exactly one object" });
                };
                let format = grasp_format(file, self.format)?;
                let sets = GraspSets::for_object(object, file.clone(), format, self.convention.as_deref()).map_err(SpecError::invalid(Setting::Convention))?;
                vec![EvalOptions { grasp_sets: Some(sets), ..base }]
            }
            (None, Some(manifest)) => {
                let models = read_manifest(manifest).map_err(SpecError::invalid(Setting::Manifest))?;
                base.for_models(models, self.subset.is_none())
                    .map_err(|e| SpecError::Invalid { setting: Setting::Manifest, error: e.context(manifest.display().to_string()) })?
            }
            (None, None) => vec![base],
        };
        for run in &mut runs {
            run.gripper = choose_gripper(self.gripper.as_deref(), run.grasp_sets.as_ref(), self.force_gripper)?;
            run.protocol = run.gripper.gripper.runs(protocol.clone());
        }
        Ok(runs)
    }

    /// The dataset root and the objects, the subset applied.
    fn objects(&self) -> Result<(PathBuf, Vec<PathBuf>), SpecError> {
        let (root, objects) = resolve_objects(self.dataset.clone(), self.objects.clone())?;
        let Some(subset) = &self.subset else { return Ok((root, objects)) };
        let selected = Subset::parse(subset).select(&objects);
        if selected.is_empty() {
            return Err(SpecError::OutOfRange { setting: Setting::Subset, value: subset.clone(), rule: "no object of the run belongs to it" });
        }
        Ok((root, selected))
    }
}

/// What a preset name must be.
const PRESET_RULE: &str = "not a preset (lift, acronym, se3dif, full, thesis)";

impl ProtocolSource {
    /// The protocol and what it is: a preset as defined, or custom (named, hashed).
    pub fn resolve(&self) -> Result<(Protocol, ProtocolId), SpecError> {
        let protocol = match self {
            ProtocolSource::Preset(name) => {
                Protocol::preset(name).ok_or_else(|| SpecError::OutOfRange { setting: Setting::Protocol, value: name.clone(), rule: PRESET_RULE })?
            }
            ProtocolSource::File(path) => {
                let read = || -> anyhow::Result<serde_json::Value> {
                    let text = std::fs::read_to_string(path)?;
                    Ok(serde_json::from_str(&text)?)
                };
                let value = read().map_err(|e| SpecError::Invalid {
                    setting: Setting::Protocol,
                    error: e.context(format!("{}: cannot read protocol file", path.display())),
                })?;
                strict::from_value(value, Setting::Protocol).map_err(|e| e.in_file(path))?
            }
            ProtocolSource::Value(value) => strict::from_value(value.clone(), Setting::Protocol)?,
        };
        protocol.check().map_err(|why| {
            let error = anyhow::anyhow!(why);
            let error = match self {
                ProtocolSource::File(path) => error.context(format!("{}: protocol {}", path.display(), protocol.name)),
                _ => error.context(format!("protocol {}", protocol.name)),
            };
            SpecError::Invalid { setting: Setting::Protocol, error }
        })?;
        let id = protocol.id();
        Ok((protocol, id))
    }
}

/// A decomposition given as JSON (`{"backend": "coacd", "threshold": 0.05}`): keys checked, ranges checked.
pub fn decomposition_from_json(value: serde_json::Value) -> Result<DecompositionParams, SpecError> {
    let params = strict::from_value(value, Setting::Decomposition)?;
    check_decomposition(&params)?;
    Ok(params)
}

fn check_decomposition(params: &DecompositionParams) -> Result<(), SpecError> {
    params.check().map_err(|(key, value, rule)| SpecError::KeyOutOfRange { setting: Setting::Decomposition, key, value, rule })
}

/// Worker threads: `None` is every core; 0 is refused.
pub fn threads(requested: Option<usize>) -> Result<usize, SpecError> {
    at_least_one(Setting::Threads, requested.map(|n| n as u64))?;
    Ok(requested.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())))
}

fn at_least_one(setting: Setting, value: Option<u64>) -> Result<(), SpecError> {
    match value {
        Some(0) => Err(SpecError::OutOfRange { setting, value: "0".into(), rule: "must be at least 1" }),
        _ => Ok(()),
    }
}

/// The dataset root and the objects: those named (an ACRONYM file's mesh resolves against the
/// dataset, else the folder its h5 sits in: `ROOT/grasps/X.h5`), else every object of the dataset.
pub fn resolve_objects(dataset: Option<PathBuf>, named: Vec<PathBuf>) -> Result<(PathBuf, Vec<PathBuf>), SpecError> {
    let first_h5 = named.iter().find(|o| o.extension().is_some_and(|e| e == "h5"));
    let inferred = first_h5.and_then(|h5| h5.parent()?.parent().map(Path::to_path_buf));
    match (dataset, named.is_empty()) {
        (Some(root), true) => {
            let objects = dataset_objects(&root).map_err(SpecError::invalid(Setting::Dataset))?;
            Ok((root, objects))
        }
        (Some(root), false) => Ok((root, named)),
        (None, false) => Ok((inferred.unwrap_or_else(|| PathBuf::from(".")), named)),
        (None, true) => Err(SpecError::NoObjects { why: "no object to evaluate: name the objects, or the dataset they are in".into() }),
    }
}

/// The grasp file's layout: as given, else by its extension (`.yaml` GraspGen's, `.csv` rows of
/// position and quaternion, `.npy`/`.npz`/`.json`/`.h5` ACRONYM's matrices).
pub fn grasp_format(file: &Path, given: Option<GraspFormat>) -> Result<GraspFormat, SpecError> {
    if let Some(format) = given {
        return Ok(format);
    }
    let extension = file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("yaml" | "yml") => Ok(GraspFormat::Graspgen),
        Some("csv") => Ok(GraspFormat::PoseQuat),
        Some("npy" | "npz" | "json" | "h5") => Ok(GraspFormat::Acronym),
        _ => Err(SpecError::FormatUnknown { file: file.to_path_buf() }),
    }
}

/// The gripper to judge a grasp set with, and why: the requested one (refused when the grasps
/// were made for another, unless `force`, and then their labels are marked as another gripper's);
/// else the one the grasps name (a GraspGen YAML's `gripper:`, a convention's); else the Franka
/// hand where the format fixes it — ACRONYM's own grasps and its `[N,4,4]` frame, GraspLDM's
/// (trained on ACRONYM); otherwise it is not guessed.
pub fn choose_gripper(requested: Option<&str>, sets: Option<&GraspSets>, force: bool) -> Result<ChosenGripper, SpecError> {
    let named = match sets {
        Some(sets) => made_for(sets)?,
        None => None,
    };
    let fixed = named.clone().map(|(name, source)| (name, source.clone(), format!("named by {source}"))).or_else(|| franka_by_format(sets));
    if let Some(text) = requested {
        let gripper = Gripper::from_arg(text).map_err(SpecError::invalid(Setting::Gripper))?;
        return match fixed {
            Some((name, source, _)) if !gripper.answers_to(&name) => {
                if !force {
                    return Err(SpecError::GripperMismatch { source, made_for: name, chosen: gripper.name().into() });
                }
                Ok(ChosenGripper { chosen_by: format!("requested over {name}, whose grasps these are (forced)"), labels_for: Some(name), gripper })
            }
            _ => Ok(ChosenGripper { gripper, chosen_by: "requested".into(), labels_for: None }),
        };
    }
    match (named, fixed) {
        (Some((name, source)), _) => {
            let gripper = Named::find(&name).ok_or_else(|| SpecError::GripperNotBundled { source: source.clone(), name: name.clone() })?;
            Ok(ChosenGripper { gripper: Gripper::Named(gripper), chosen_by: format!("named by {source}"), labels_for: None })
        }
        (None, Some((_, _, chosen_by))) => Ok(ChosenGripper { gripper: Gripper::default(), chosen_by, labels_for: None }),
        (None, None) => {
            let sets = sets.expect("grasps without a set are ACRONYM's own");
            let file = sets.files.values().next().cloned().unwrap_or_default();
            Err(SpecError::GripperUnknown { file, format: sets.format.name() })
        }
    }
}

/// The Franka hand, where the grasps' format fixes it: (gripper, who says so, why it was chosen).
fn franka_by_format(sets: Option<&GraspSets>) -> Option<(String, String, String)> {
    let franka = || Gripper::default().name().to_string();
    match sets {
        None => Some((franka(), "ACRONYM's grasp data".into(), "the dataset's own grasps (ACRONYM's Franka hand)".into())),
        Some(sets) if sets.convention.is_none() && matches!(sets.format, GraspFormat::Acronym | GraspFormat::Graspldm) => {
            let file = sets.files.values().next().map(|f| f.display().to_string()).unwrap_or_default();
            Some((franka(), format!("{file} ({} format)", sets.format.name()), format!("the {} format (ACRONYM's Franka hand frame)", sets.format.name())))
        }
        Some(_) => None,
    }
}

/// The gripper the grasps were made for and who says so; sources that disagree are an error.
fn made_for(sets: &GraspSets) -> Result<Option<(String, String)>, SpecError> {
    let claims = sets.gripper_claims().map_err(SpecError::invalid(Setting::Grasps))?;
    let Some(first) = claims.first().cloned() else { return Ok(None) };
    let same = |a: &str, b: &str| match (Named::find(a), Named::find(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a.eq_ignore_ascii_case(b),
    };
    match claims.iter().find(|(g, _)| !same(g, &first.0)) {
        Some(other) => Err(SpecError::GripperClaimsDisagree { first, second: other.clone() }),
        None => Ok(Some(first)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::PRESETS;

    #[test]
    fn zero_threads_and_samples_are_refused_and_none_means_every_core() {
        assert!(threads(None).unwrap() >= 1);
        assert_eq!(threads(Some(0)).unwrap_err().to_string(), "threads 0: must be at least 1");
        let mut spec = RunSpec::new("out");
        spec.objects = vec!["x.h5".into()];
        spec.sample = Some(0);
        assert_eq!(spec.runs().err().unwrap().to_string(), "sample 0: must be at least 1");
    }

    #[test]
    fn a_cuts_decomposition_from_json_is_read_and_checked() {
        let cuts = decomposition_from_json(serde_json::json!({"backend": "cuts", "tolerance_mm": 2.0})).unwrap();
        assert_eq!(cuts, DecompositionParams::Cuts(crate::geometry::decomposition::CutsParams { tolerance_mm: 2.0, ..Default::default() }));
        for key in ["tolerance_mm", "max_excess_mm"] {
            let e = decomposition_from_json(serde_json::json!({"backend": "cuts", key: 0.0})).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("must be a positive number of mm"), "{e}");
        }
        assert!(decomposition_from_json(serde_json::json!({"backend": "cuts", "tolerance": 2.0})).is_err(), "an unknown key is refused");
    }

    #[test]
    fn an_unknown_preset_is_refused_naming_every_preset() {
        assert!(PRESETS.iter().all(|p| PRESET_RULE.contains(p)));
        let e = ProtocolSource::Preset("lift2".into()).resolve().unwrap_err().to_string();
        assert_eq!(e, format!("protocol lift2: {PRESET_RULE}"));
    }

    #[test]
    fn a_force_the_finger_drive_cannot_apply_is_refused_and_every_preset_passes() {
        for name in PRESETS {
            assert_eq!(Protocol::preset(name).unwrap().check(), Ok(()), "{name}");
        }
        let mut lift = serde_json::to_value(Protocol::preset("lift").unwrap()).unwrap();
        lift["stages"].as_array_mut().unwrap().push(serde_json::json!({"kind": "squeeze", "steps": 10, "force": 40.0}));
        let e = ProtocolSource::Value(lift).resolve().unwrap_err().to_string();
        assert!(e.contains("stage `squeeze` sets 40 N but finger drive `force_limited_position` caps the fingers' force at the grip force"), "{e}");
    }

    #[test]
    fn the_format_comes_from_the_extension_or_is_asked_for() {
        assert_eq!(grasp_format(Path::new("g.YAML"), None).unwrap(), GraspFormat::Graspgen);
        assert_eq!(grasp_format(Path::new("g.npy"), None).unwrap(), GraspFormat::Acronym);
        assert_eq!(grasp_format(Path::new("g.txt"), Some(GraspFormat::PoseQuat)).unwrap(), GraspFormat::PoseQuat);
        let e = grasp_format(Path::new("dir/g.txt"), None).unwrap_err().to_string();
        assert!(e.starts_with("dir/g.txt: cannot tell the grasp format") && e.contains("pass format"), "{e}");
    }

    #[test]
    fn a_gripper_is_never_guessed_for_grasps_that_do_not_name_one() {
        let sets = |format| GraspSets { format, convention: None, files: [("o".to_string(), PathBuf::from("g.csv"))].into() };
        let e = choose_gripper(None, Some(&sets(GraspFormat::PoseQuat)), false).unwrap_err().to_string();
        assert!(e.contains("g.csv: pose-quat grasps do not say which gripper") && e.contains("pass gripper"), "{e}");
        let franka = choose_gripper(None, Some(&sets(GraspFormat::Acronym)), false).unwrap();
        assert_eq!((franka.gripper.name(), franka.chosen_by.as_str()), ("franka", "the acronym format (ACRONYM's Franka hand frame)"));
        let asked = choose_gripper(Some("robotiq-2f-85"), Some(&sets(GraspFormat::PoseQuat)), false).unwrap();
        assert_eq!((asked.gripper.name(), asked.chosen_by.as_str()), ("robotiq-2f-85", "requested"));
    }
}
