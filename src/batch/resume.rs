//! What makes a run resumable: the settings written when it starts (`run.json`), and the records
//! an interrupted run of the same settings already wrote.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::batch::EvalOptions;
use crate::engine::EngineKind;
use crate::geometry::decomposition::DecompositionParams;
use crate::inputs::conventions::FrameConvention;
use crate::inputs::fingerprint::{InputFile, InputRole, check_unchanged};
use crate::inputs::source::ObjectSource;
use crate::metrics::emd::EmdParams;
use crate::protocol::Protocol;
use crate::report::jsonl::for_each_record;
use crate::report::record::GraspRecord;
use crate::report::summary::TallyCounter;
use crate::scene::gripper::GripperInfo;
use crate::shard::Shard;

/// What an earlier, interrupted run in the output folder already finished, per object.
#[derive(Default)]
pub struct Finished {
    pub done: HashMap<String, HashSet<usize>>,
    pub counts: HashMap<String, TallyCounter>,
    /// Bytes of the results file that hold complete records.
    pub complete_bytes: u64,
}

impl Finished {
    pub fn read(path: &Path, options: &EvalOptions) -> Result<Finished> {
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

fn check_same_run(r: &GraspRecord, options: &EvalOptions, path: &Path) -> Result<()> {
    let id = &options.protocol_id;
    let same_protocol = r.protocol == id.record_name() && r.protocol_version == id.version && r.protocol_hash == id.record_hash();
    if !same_protocol || r.seed != options.seed || r.mjgrasp_version != crate::VERSION || r.engine != options.engine.info() {
        bail!(
            "{}: holds results of another run (protocol {} v{}, seed {}, mjgrasp {}, engine {} {}); resume with the same \
             settings and mjgrasp version or choose a new --out",
            path.display(),
            r.protocol,
            r.protocol_version,
            r.seed,
            r.mjgrasp_version,
            r.engine.name,
            r.engine.version
        );
    }
    Ok(())
}

/// Everything but the object list and the thread count that the records depend on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    pub protocol: Protocol,
    pub gripper: GripperInfo,
    /// Absent in runs before 0.12, which all ran on MuJoCo.
    #[serde(default)]
    pub engine: EngineKind,
    pub seed: u64,
    pub sample: Option<usize>,
    pub step_budget: u64,
    pub decomposition: DecompositionParams,
    pub density: f64,
    pub emd: EmdParams,
    pub shard: Option<Shard>,
    pub grasp_format: Option<String>,
    pub grasp_convention: Option<FrameConvention>,
    pub grasp_files: Option<BTreeMap<String, PathBuf>>,
}

impl RunSettings {
    pub fn of(o: &EvalOptions) -> Self {
        RunSettings {
            protocol: o.protocol.clone(),
            gripper: o.gripper.info(),
            engine: o.engine,
            seed: o.seed,
            sample: o.sample,
            step_budget: o.step_budget,
            decomposition: o.decomposition.clone(),
            density: o.density,
            emd: o.emd,
            shard: o.shard,
            grasp_format: o.grasp_sets.as_ref().map(|g| g.format.name().to_string()),
            grasp_convention: o.grasp_sets.as_ref().and_then(|g| g.convention.clone()),
            grasp_files: o.grasp_sets.as_ref().map(|g| g.files.clone()),
        }
    }

    /// The settings a run wrote when it started.
    pub fn read(path: &Path) -> Result<RunSettings> {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read (is it a run's output folder?)", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}: not the run settings of this mjgrasp", path.display()))
    }

    /// The run's generated grasp sets, when it had them.
    pub fn grasp_sets(&self) -> Result<Option<crate::inputs::manifest::GraspSets>> {
        let Some(files) = &self.grasp_files else { return Ok(None) };
        let name = self.grasp_format.as_deref().unwrap_or("acronym");
        let format = serde_json::from_value(serde_json::Value::String(name.into())).with_context(|| format!("grasp format {name}"))?;
        Ok(Some(crate::inputs::manifest::GraspSets { format, convention: self.grasp_convention.clone(), files: files.clone() }))
    }

    /// Writes the settings of a new run and the hashes of its `inputs`; for a resumed one,
    /// refuses other settings or an input file whose bytes changed, and keeps the hashes of the
    /// files it adds (objects added to the run). Returns every input file the folder's records
    /// come from.
    pub fn check_or_write(&self, path: &Path, inputs: Vec<InputFile>) -> Result<Vec<InputFile>> {
        let mut json = serde_json::to_value(self)?;
        let inputs = match std::fs::read(path) {
            Ok(bytes) => {
                let mut earlier: serde_json::Value = serde_json::from_slice(&bytes).with_context(|| format!("{}: unreadable run settings", path.display()))?;
                let earlier_inputs: Vec<InputFile> = match earlier.as_object_mut().and_then(|o| o.remove(INPUT_FILES)) {
                    Some(value) => serde_json::from_value(value).with_context(|| format!("{}: unreadable {INPUT_FILES}", path.display()))?,
                    None => {
                        bail!("{}: this folder holds a run of an earlier mjgrasp, which kept no hashes of its input files; choose a new --out", path.display())
                    }
                };
                self.check_same(path, &json, &earlier)?;
                let union = check_unchanged(&earlier_inputs, &inputs)?;
                if union == earlier_inputs {
                    return Ok(union);
                }
                union
            }
            // In one order however the run began: a resumed run's summary is an uninterrupted one's.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => check_unchanged(&[], &inputs)?,
            Err(e) => return Err(anyhow::anyhow!("{}: cannot read: {e}", path.display())),
        };
        json.as_object_mut().expect("a struct").insert(INPUT_FILES.into(), serde_json::to_value(&inputs)?);
        crate::atomic::write_atomic(path, &serde_json::to_vec_pretty(&json)?)?;
        Ok(inputs)
    }

    fn check_same(&self, path: &Path, json: &serde_json::Value, earlier: &serde_json::Value) -> Result<()> {
        let differing: Vec<&String> = json.as_object().expect("a struct").iter().filter(|(k, v)| earlier.get(k) != Some(*v)).map(|(k, _)| k).collect();
        if !differing.is_empty() {
            bail!(
                "{}: this folder holds a run with other settings ({}); resume with the same command or choose a new --out",
                path.display(),
                differing.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(", ")
            );
        }
        Ok(())
    }
}

/// The key of `run.json` that holds the input files' hashes.
const INPUT_FILES: &str = "input_files";

/// Every file the records of `objects` depend on, hashed: the run's protocol, convention and
/// gripper files, and each object's file, the mesh it names and its generated grasp file. An
/// object file that cannot be read is left for the object's own error (a run never stops for one
/// object).
pub fn run_inputs(options: &EvalOptions, objects: &[PathBuf]) -> Result<Vec<InputFile>> {
    use rayon::prelude::*;
    let mut run_files: Vec<(InputRole, PathBuf)> = options.gripper.gripper.files();
    run_files.extend(options.protocol_file.clone().map(|f| (InputRole::Protocol, f)));
    run_files.extend(options.grasp_sets.as_ref().and_then(|s| s.convention.as_ref()?.file.clone()).map(|f| (InputRole::Convention, f)));
    let mut inputs: Vec<InputFile> = run_files.iter().map(|(role, file)| InputFile::read(*role, None, file)).collect::<Result<_>>()?;
    let per_object: Vec<Vec<InputFile>> = objects
        .par_iter()
        .map(|object| {
            let stem = crate::inputs::dataset::object_stem(object);
            let mut files = vec![(InputRole::Object, object.clone())];
            files.extend(ObjectSource::named_mesh(object, &options.dataset_root).ok().flatten().map(|mesh| (InputRole::Mesh, mesh)));
            files.extend(options.grasp_sets.as_ref().and_then(|s| s.files.get(&stem)).map(|g| (InputRole::Grasps, g.clone())));
            files.iter().filter_map(|(role, file)| InputFile::read(*role, Some(&stem), file).ok()).collect()
        })
        .collect();
    inputs.extend(per_object.into_iter().flatten());
    Ok(inputs)
}
