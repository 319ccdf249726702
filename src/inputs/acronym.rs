//! ACRONYM grasp files (`grasps/<Class>_<id>_<scale>.h5`): object description, grasp poses and the
//! FleX labels, read with hdf5-pure. Extra keys are tolerated; missing required ones are errors
//! that name the file and the key.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use hdf5_pure::File;
use nalgebra::Matrix3;

use crate::geometry::mass::{ACRONYM_DENSITY, MassProperties};
use crate::geometry::pose::{Pose, RowMajor, poses_from_rows};
use crate::inputs::source::{MassSpec, ObjectSource};

/// Reads an ACRONYM file; `object/file` is resolved against `dataset_root`.
pub fn read_acronym(h5_path: &Path, dataset_root: &Path) -> Result<ObjectSource> {
    let file = open_h5(h5_path)?;
    let ctx = |key: &str| format!("{}: {key}", h5_path.display());
    let name = h5_path.file_stem().and_then(|s| s.to_str()).ok_or_else(|| anyhow!("{}: file name is not UTF-8", h5_path.display()))?.to_string();
    let class = name.split('_').next().unwrap_or(&name).to_string();
    let mesh_rel = read_string(&file, "object/file").with_context(|| ctx("object/file"))?;
    let mesh_path = dataset_root.join(&mesh_rel);
    let scale = read_scalar(&file, "object/scale").with_context(|| ctx("object/scale"))?;
    if !(scale.is_finite() && scale > 0.0) {
        bail!("{}: object/scale is {scale}, expected a positive number", h5_path.display());
    }
    let friction = if has(&file, "object/friction") { read_scalar(&file, "object/friction").with_context(|| ctx("object/friction"))? } else { 1.0 };
    let mass_properties = read_mass_properties(&file).with_context(|| ctx("object/mass|com|inertia"))?;
    let (rows, shape) = read_f64(&file, "grasps/transforms").with_context(|| ctx("grasps/transforms"))?;
    let grasps = poses_from_rows(&rows, &shape).with_context(|| ctx("grasps/transforms"))?;
    let labels = if has(&file, "grasps/qualities/flex/object_in_gripper") {
        let labels = read_labels(&file).with_context(|| ctx("grasps/qualities/flex/object_in_gripper"))?;
        if labels.len() != grasps.len() {
            bail!("{}: grasps/qualities/flex/object_in_gripper has {} entries for {} grasps", h5_path.display(), labels.len(), grasps.len());
        }
        Some(labels)
    } else {
        None
    };
    Ok(ObjectSource {
        name,
        class,
        file: h5_path.to_path_buf(),
        mesh_path,
        scale,
        friction,
        mass: mass_properties.map_or(MassSpec::at_density(ACRONYM_DENSITY), MassSpec::given),
        up: nalgebra::Rotation3::identity(),
        grasps,
        labels,
    })
}

/// The mesh an ACRONYM file names, resolved against `dataset_root` (nothing else is read).
pub fn mesh_file(h5_path: &Path, dataset_root: &Path) -> Result<std::path::PathBuf> {
    let file = open_h5(h5_path)?;
    let mesh_rel = read_string(&file, "object/file").with_context(|| format!("{}: object/file", h5_path.display()))?;
    Ok(dataset_root.join(mesh_rel))
}

/// What [`write_acronym_h5`] stores: the keys of an ACRONYM file mjgrasp itself produces.
pub struct AcronymFileContents<'a> {
    pub mesh_file: &'a str,
    pub scale: f64,
    pub mass_properties: &'a MassProperties,
    pub volume: f64,
    pub density: f64,
    pub friction: f64,
    pub grasps: &'a [Pose],
    pub labels: Option<&'a [bool]>,
}

/// Writes an ACRONYM-layout h5 file (the bundled demo objects use it).
pub fn write_acronym_h5(path: &Path, contents: &AcronymFileContents) -> Result<()> {
    let mut builder = hdf5_pure::FileBuilder::new();
    let mp = contents.mass_properties;
    let mut object = builder.create_group("object");
    object.create_dataset("file").with_vlen_strings(&[contents.mesh_file]).with_shape(&[]);
    let inertia: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| mp.inertia[(r, c)])).collect();
    for (key, values, shape) in [
        ("scale", vec![contents.scale], vec![]),
        ("mass", vec![mp.mass], vec![]),
        ("com", mp.com.to_vec(), vec![3]),
        ("inertia", inertia, vec![3, 3]),
        ("volume", vec![contents.volume], vec![]),
        ("density", vec![contents.density], vec![]),
        ("friction", vec![contents.friction], vec![]),
    ] {
        object.create_dataset(key).with_f64_data(&values).with_shape(&shape);
    }
    builder.add_group(object.finish());
    let mut gripper = builder.create_group("gripper");
    gripper.create_dataset("type").with_vlen_strings(&["panda"]).with_shape(&[]);
    gripper.create_dataset("configuration").with_f64_data(&[0.04]).with_shape(&[1]);
    builder.add_group(gripper.finish());
    let mut grasps = builder.create_group("grasps");
    let rows: Vec<f64> = contents.grasps.iter().flat_map(|p| p.to_row_major()).collect();
    let n = contents.grasps.len() as u64;
    grasps.create_dataset("transforms").with_f64_data(&rows).with_shape(&[n, 4, 4]);
    if let Some(labels) = contents.labels {
        let values: Vec<i64> = labels.iter().map(|&l| l as i64).collect();
        let mut qualities = grasps.create_group("qualities");
        let mut flex = qualities.create_group("flex");
        flex.create_dataset("object_in_gripper").with_i64_data(&values).with_shape(&[n]);
        qualities.add_group(flex.finish());
        grasps.add_group(qualities.finish());
    }
    builder.add_group(grasps.finish());
    builder.write(path).map_err(|e| anyhow!("{}: cannot write HDF5: {e}", path.display()))
}

fn open_h5(path: &Path) -> Result<File> {
    if !path.is_file() {
        bail!("{}: no such file", path.display());
    }
    File::open(path).map_err(|e| anyhow!("{}: not a readable HDF5 file: {e}", path.display()))
}

fn has(file: &File, key: &str) -> bool {
    file.dataset(key).is_ok()
}

/// More elements than any ACRONYM dataset could hold (a million grasps is 16 M): a corrupt size
/// field, refused before the reader allocates for it (found by `tests/fuzz_inputs.rs`: a flipped
/// byte made hdf5-pure ask for 1.7 EB and the allocator abort the process).
const MAX_DATASET_ELEMENTS: u64 = 1 << 27;

/// A dataset whose declared size is plausible.
fn dataset(file: &File, key: &str) -> Result<hdf5_pure::Dataset> {
    let ds = file.dataset(key).map_err(|e| anyhow!("missing or unreadable dataset: {e}"))?;
    let shape = ds.shape().map_err(|e| anyhow!("unreadable shape: {e}"))?;
    let elements = shape.iter().try_fold(1u64, |n, &d| n.checked_mul(d));
    match elements {
        Some(n) if n <= MAX_DATASET_ELEMENTS => Ok(ds),
        _ => bail!("dataset declares shape {shape:?}, more than {MAX_DATASET_ELEMENTS} elements (corrupt file?)"),
    }
}

/// Reads a numeric dataset as f64 with its shape.
pub(crate) fn read_f64(file: &File, key: &str) -> Result<(Vec<f64>, Vec<usize>)> {
    let ds = dataset(file, key)?;
    let shape: Vec<usize> = ds.shape().map_err(|e| anyhow!("{e}"))?.iter().map(|&d| d as usize).collect();
    let values = ds.read_f64().map_err(|e| anyhow!("not a float dataset: {e}"))?;
    Ok((values, shape))
}

fn read_scalar(file: &File, key: &str) -> Result<f64> {
    let (values, _) = read_f64(file, key)?;
    match values.as_slice() {
        [v] => Ok(*v),
        _ => bail!("expected one number, found {}", values.len()),
    }
}

fn read_string(file: &File, key: &str) -> Result<String> {
    let ds = dataset(file, key)?;
    let strings = ds.read_string().map_err(|e| anyhow!("not a string dataset: {e}"))?;
    strings.into_iter().next().ok_or_else(|| anyhow!("empty string dataset"))
}

fn read_labels(file: &File) -> Result<Vec<bool>> {
    let ds = dataset(file, "grasps/qualities/flex/object_in_gripper")?;
    let values = ds.read_i64().map_err(|e| anyhow!("not an integer dataset: {e}"))?;
    values
        .iter()
        .map(|&v| match v {
            0 => Ok(false),
            1 => Ok(true),
            other => bail!("label {other} is neither 0 nor 1"),
        })
        .collect()
}

fn read_mass_properties(file: &File) -> Result<Option<MassProperties>> {
    let keys = ["object/mass", "object/com", "object/inertia"];
    if !keys.iter().all(|k| has(file, k)) {
        return Ok(None);
    }
    let mass = read_scalar(file, "object/mass")?;
    let (com, _) = read_f64(file, "object/com")?;
    let (inertia, _) = read_f64(file, "object/inertia")?;
    if com.len() != 3 || inertia.len() != 9 {
        bail!("object/com must hold 3 numbers and object/inertia 9");
    }
    if !(mass.is_finite() && mass > 0.0) || com.iter().chain(&inertia).any(|v| !v.is_finite()) {
        bail!("mass {mass}, com or inertia is not a finite positive value");
    }
    Ok(Some(MassProperties { mass, com: [com[0], com[1], com[2]], inertia: Matrix3::from_row_slice(&inertia) }))
}
