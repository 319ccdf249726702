//! Run manifests and dataset subsets: which grasp file of which model goes with which object,
//! and the object subsets of the thesis (notes §3e).
//!
//! A manifest is JSON; paths are relative to the manifest's folder:
//! ```json
//! {"models": {"se3dif": {"format": "acronym", "grasps": {"Mug_10f6…_0.00026…": "se3dif/mug0.npy"}}}}
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Deserialize;

use crate::inputs::conventions::{FrameConvention, GraspFormat};

/// One model's grasp files, by object stem.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSets {
    pub format: GraspFormat,
    /// The generator's own gripper frame, when it is not ACRONYM's.
    pub convention: Option<FrameConvention>,
    pub files: BTreeMap<String, PathBuf>,
}

impl GraspSets {
    /// One grasp file for one object; `convention` names a preset or a JSON file.
    pub fn for_object(object: &Path, file: PathBuf, format: GraspFormat, convention: Option<&str>) -> Result<GraspSets> {
        let convention = convention.map(FrameConvention::resolve).transpose()?;
        Ok(GraspSets { format, convention, files: [(crate::inputs::dataset::object_stem(object), file)].into() })
    }

    /// Which gripper these grasps say they were made for, and who says so: the convention's
    /// gripper, and each grasp file that names one (GraspGen YAML's `gripper`).
    pub fn gripper_claims(&self) -> Result<Vec<(String, String)>> {
        let mut claims: Vec<(String, String)> = Vec::new();
        if let Some(convention) = &self.convention
            && let Some(gripper) = &convention.gripper
        {
            claims.push((gripper.clone(), format!("convention {}", convention.name)));
        }
        for file in self.files.values() {
            if let Some(gripper) = crate::inputs::grasp_file::named_gripper(file, self.format)? {
                claims.push((gripper, file.display().to_string()));
            }
        }
        Ok(claims)
    }
}

#[derive(Deserialize)]
struct ManifestFile {
    models: BTreeMap<String, ModelEntry>,
}

#[derive(Deserialize)]
struct ModelEntry {
    #[serde(default = "acronym")]
    format: GraspFormat,
    /// A frame-convention file (see [`FrameConvention`]).
    #[serde(default)]
    convention: Option<PathBuf>,
    grasps: BTreeMap<String, PathBuf>,
}

fn acronym() -> GraspFormat {
    GraspFormat::Acronym
}

/// Reads a manifest: model name → its grasp sets, files resolved and checked to exist.
pub fn read_manifest(path: &Path) -> Result<BTreeMap<String, GraspSets>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read manifest", path.display()))?;
    let manifest: ManifestFile = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a manifest ({{\"models\": {{name: {{\"grasps\": {{object: file}}}}}}}})", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut models = BTreeMap::new();
    for (name, entry) in manifest.models {
        if name.is_empty() || name.contains(['/', '\\']) {
            bail!("{}: model name {name:?} cannot name an output folder", path.display());
        }
        let mut files = BTreeMap::new();
        for (object, file) in entry.grasps {
            let file = base.join(file);
            if !file.is_file() {
                bail!("{}: model {name}, object {object}: {} not found", path.display(), file.display());
            }
            files.insert(object, file);
        }
        let convention = entry
            .convention
            .map(|c| if base.join(&c).is_file() { FrameConvention::read(&base.join(c)) } else { FrameConvention::resolve(&c.to_string_lossy()) })
            .transpose()?;
        models.insert(name, GraspSets { format: entry.format, convention, files });
    }
    Ok(models)
}

/// A named selection of a dataset's objects.
#[derive(Debug, Clone, PartialEq)]
pub enum Subset {
    /// The thesis's subset 1: 15 classes, the first five objects of each (sorted file names;
    /// Camera's fifth is its sixth).
    Subset1,
    /// Every Mug.
    Mugs,
    /// Every object of these classes.
    Classes(Vec<String>),
}

const SUBSET1_CLASSES: [&str; 15] =
    ["Mug", "CerealBox", "WineBottle", "Plant", "Knife", "PSP", "Spoon", "Camera", "WineGlass", "Teacup", "ToyFigure", "Hat", "Book", "Ring", "Hammer"];

impl Subset {
    /// `subset1`, `mugs`, or a comma-separated class list.
    pub fn parse(text: &str) -> Subset {
        match text {
            "subset1" => Subset::Subset1,
            "mugs" => Subset::Mugs,
            classes => Subset::Classes(classes.split(',').map(|c| c.trim().to_string()).filter(|c| !c.is_empty()).collect()),
        }
    }

    /// The selected objects of `objects` (h5 paths named `<Class>_<id>_<scale>.h5`), in order.
    pub fn select(&self, objects: &[PathBuf]) -> Vec<PathBuf> {
        let class_of = |p: &PathBuf| p.file_stem().and_then(|s| s.to_str()).and_then(|s| s.split('_').next()).unwrap_or("").to_string();
        match self {
            Subset::Mugs => objects.iter().filter(|p| class_of(p) == "Mug").cloned().collect(),
            Subset::Classes(classes) => objects.iter().filter(|p| classes.contains(&class_of(p))).cloned().collect(),
            Subset::Subset1 => {
                let mut sorted = objects.to_vec();
                sorted.sort_by_key(|p| p.file_name().map(|n| n.to_os_string()));
                let mut chosen = Vec::new();
                for class in SUBSET1_CLASSES {
                    let of_class: Vec<&PathBuf> = sorted.iter().filter(|p| class_of(p) == class).collect();
                    let ids: &[usize] = if class == "Camera" { &[0, 1, 2, 3, 5] } else { &[0, 1, 2, 3, 4] };
                    chosen.extend(ids.iter().filter_map(|&i| of_class.get(i)).map(|p| (*p).clone()));
                }
                chosen
            }
        }
    }
}
