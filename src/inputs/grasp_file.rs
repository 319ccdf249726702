//! Generated grasp sets, in ACRONYM's gripper frame and metres:
//! - `.h5`: an ACRONYM file (its `grasps/transforms`);
//! - `.npy`: one `[N, 4, 4]` float32/float64 array;
//! - `.npz`: the array named `grasps` (else `transforms`, else the only array in the archive);
//! - `.json`: `{"grasps": [[[4×4]], …], "scores": [..]?}` or a bare list of 4×4 matrices
//!   (documented in docs/formats.md).
//!
//! Other generators' layouts are read with a [`GraspFormat`] preset ([`read_grasp_file_as`]):
//! rows in `.npy`/`.npz`, `.csv` or `.json` (a list of rows). Every pose is validated (see [`crate::geometry::pose`]); errors name the file and the grasp.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use ndarray::{Array3, ArrayD};
use ndarray_npy::{NpzReader, ReadNpyExt};
use serde::Deserialize;

use crate::geometry::pose::{Pose, poses_from_rows};
use crate::inputs::conventions::{GraspFormat, convert_rows, isaac_grasp_gripper, isaac_grasp_rows};

/// A grasp set with optional per-grasp confidence scores.
#[derive(Debug, Clone)]
pub struct GraspSet {
    pub poses: Vec<Pose>,
    pub scores: Option<Vec<f64>>,
    /// The gripper the file says its grasps are for (GraspGen YAML's `gripper`), if it says.
    pub gripper: Option<String>,
}

/// The gripper a grasp file names for its grasps, without reading them all (for planning a run).
pub fn named_gripper(path: &Path, format: GraspFormat) -> Result<Option<String>> {
    if format != GraspFormat::Graspgen {
        return Ok(None);
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read grasp file", path.display()))?;
    isaac_grasp_gripper(&text).with_context(|| format!("{}: invalid graspgen grasp file", path.display()))
}

/// Reads a grasp set in the given layout; GraspNet rows are placed by the gripper's
/// `fingertip_depth` (m along the approach axis).
pub fn read_grasp_file_as(path: &Path, format: GraspFormat, fingertip_depth: f64) -> Result<GraspSet> {
    if format == GraspFormat::Acronym {
        return read_grasp_file(path);
    }
    if !path.is_file() {
        bail!("{}: grasp file not found", path.display());
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if format == GraspFormat::Graspgen {
        let set = std::fs::read_to_string(path).map_err(anyhow::Error::from).and_then(|text| {
            let rows = isaac_grasp_rows(&text)?;
            let n = rows.len();
            let (poses, scores) = convert_rows(GraspFormat::PoseQuat, &rows.concat(), &[n, 8], fingertip_depth)?;
            Ok(GraspSet { poses, scores, gripper: isaac_grasp_gripper(&text)? })
        });
        return set.with_context(|| format!("{}: invalid graspgen grasp file", path.display()));
    }
    let rows = match ext.as_deref() {
        Some("npy") => read_npy_array(path),
        Some("npz") => read_npz_array(path).map(|(a, _, _)| a),
        Some("csv") => read_csv_rows(path),
        Some("json") => read_json_rows(path),
        _ => Err(anyhow!("unsupported file type for format {} (expected .npy, .npz, .csv or .json)", format.name())),
    };
    rows.and_then(|array| {
        let shape = array.shape().to_vec();
        let values: Vec<f64> = array.iter().copied().collect();
        let (poses, scores) = convert_rows(format, &values, &shape, fingertip_depth)?;
        Ok(GraspSet { poses, scores, gripper: None })
    })
    .with_context(|| format!("{}: invalid {} grasp file", path.display(), format.name()))
}

/// Reads a grasp set of ACRONYM `[N,4,4]` matrices.
pub fn read_grasp_file(path: &Path) -> Result<GraspSet> {
    if !path.is_file() {
        bail!("{}: grasp file not found", path.display());
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let result = match ext.as_deref() {
        Some("npy") => read_npy(path),
        Some("npz") => read_npz(path),
        Some("json") => read_json(path),
        Some("h5") | Some("hdf5") => {
            let root = path.parent().unwrap_or(Path::new("."));
            let object = crate::inputs::acronym::read_acronym(path, root)?;
            Ok(GraspSet { poses: object.grasps, scores: None, gripper: None })
        }
        _ => bail!("unsupported grasp file type (expected .npy, .npz, .json or .h5)"),
    };
    result.with_context(|| format!("{}: invalid grasp file", path.display()))
}

fn from_array(array: ArrayD<f64>) -> Result<Vec<Pose>> {
    let shape = array.shape().to_vec();
    let values: Vec<f64> = array.iter().copied().collect();
    poses_from_rows(&values, &shape)
}

fn read_npy(path: &Path) -> Result<GraspSet> {
    Ok(GraspSet { poses: from_array(read_npy_array(path)?)?, scores: None, gripper: None })
}

fn read_npy_array(path: &Path) -> Result<ArrayD<f64>> {
    let open = || File::open(path).map(BufReader::new);
    let array = match ArrayD::<f64>::read_npy(open()?) {
        Ok(a) => a,
        Err(_) => ArrayD::<f32>::read_npy(open()?).map_err(|e| anyhow!("not a float32/float64 .npy array: {e}"))?.mapv(f64::from),
    };
    Ok(array)
}

fn read_npz(path: &Path) -> Result<GraspSet> {
    let (array, name, scores) = read_npz_array(path)?;
    let poses = from_array(array).with_context(|| format!("array `{name}`"))?;
    check_scores(&scores, poses.len())?;
    Ok(GraspSet { poses, scores, gripper: None })
}

/// The grasp array of an archive, its name, and its `scores` when present.
fn read_npz_array(path: &Path) -> Result<(ArrayD<f64>, String, Option<Vec<f64>>)> {
    let mut npz = NpzReader::new(File::open(path)?).map_err(|e| anyhow!("not a .npz archive: {e}"))?;
    let names = npz.names().map_err(|e| anyhow!("{e}"))?;
    let pick = |stem: &str| names.iter().find(|n| n.trim_end_matches(".npy") == stem).cloned();
    let name = pick("grasps")
        .or_else(|| pick("transforms"))
        .or_else(|| (names.len() == 1).then(|| names[0].clone()))
        .ok_or_else(|| anyhow!("no array named `grasps` or `transforms` among {names:?}"))?;
    let array: ArrayD<f64> = match npz.by_name::<ndarray::OwnedRepr<f64>, _>(&name) {
        Ok(a) => a,
        Err(_) => {
            npz.by_name::<ndarray::OwnedRepr<f32>, ndarray::IxDyn>(&name).map_err(|e| anyhow!("array `{name}` is not float32/float64: {e}"))?.mapv(f64::from)
        }
    };
    let scores = match pick("scores") {
        Some(n) => Some(npz.by_name::<ndarray::OwnedRepr<f64>, ndarray::Ix1>(&n).map_err(|e| anyhow!("`{n}`: {e}"))?.to_vec()),
        None => None,
    };
    Ok((array, name, scores))
}

/// Comma-separated rows of numbers; a first record that is not numeric is a header. Rows of other
/// widths are read as they are, so that [`rows_to_array`] names the row that differs.
fn read_csv_rows(path: &Path) -> Result<ArrayD<f64>> {
    let mut reader = csv::ReaderBuilder::new().has_headers(false).flexible(true).trim(csv::Trim::All).from_path(path)?;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record?;
        let line = record.position().map_or(i as u64 + 1, |p| p.line());
        match record.iter().map(str::parse::<f64>).collect::<Result<Vec<f64>, _>>() {
            Ok(row) => rows.push(row),
            Err(_) if i == 0 => continue,
            Err(e) => bail!("line {line}: {e}"),
        }
    }
    rows_to_array(rows)
}

fn read_json_rows(path: &Path) -> Result<ArrayD<f64>> {
    let rows: Vec<Vec<f64>> = serde_json::from_str(&std::fs::read_to_string(path)?).map_err(|e| anyhow!("expected a list of rows of numbers: {e}"))?;
    rows_to_array(rows)
}

fn rows_to_array(rows: Vec<Vec<f64>>) -> Result<ArrayD<f64>> {
    let width = rows.first().map_or(0, Vec::len);
    if let Some(i) = rows.iter().position(|r| r.len() != width) {
        bail!("row {i} has {} values, the first has {width}", rows[i].len());
    }
    let n = rows.len();
    Ok(ArrayD::from_shape_vec(vec![n, width], rows.into_iter().flatten().collect())?)
}

#[derive(Deserialize)]
#[serde(untagged)]
enum JsonGrasps {
    Object {
        grasps: Vec<[[f64; 4]; 4]>,
        #[serde(default)]
        scores: Option<Vec<f64>>,
    },
    Bare(Vec<[[f64; 4]; 4]>),
}

fn read_json(path: &Path) -> Result<GraspSet> {
    let text = std::fs::read_to_string(path)?;
    let parsed: JsonGrasps = serde_json::from_str(&text).map_err(|e| anyhow!("expected {{\"grasps\": [4×4 matrices]}} or a list of 4×4 matrices: {e}"))?;
    let (matrices, scores) = match parsed {
        JsonGrasps::Object { grasps, scores } => (grasps, scores),
        JsonGrasps::Bare(grasps) => (grasps, None),
    };
    let values: Vec<f64> = matrices.iter().flatten().flatten().copied().collect();
    let poses = poses_from_rows(&values, &[matrices.len(), 4, 4])?;
    check_scores(&scores, poses.len())?;
    Ok(GraspSet { poses, scores, gripper: None })
}

fn check_scores(scores: &Option<Vec<f64>>, n: usize) -> Result<()> {
    match scores {
        Some(s) if s.len() != n => bail!("{} scores for {n} grasps", s.len()),
        _ => Ok(()),
    }
}

/// Writes poses as a `[N, 4, 4]` float64 `.npy` (tests and the demo use it).
pub fn write_npy(path: &Path, poses: &[Pose]) -> Result<()> {
    use crate::geometry::pose::RowMajor;
    let values: Vec<f64> = poses.iter().flat_map(|p| p.to_row_major()).collect();
    write_npy_values(path, &values, poses.len())
}

/// Writes `count` row-major 4×4 matrices as an `[N, 4, 4]` float64 `.npy`, values unchanged.
pub fn write_npy_values(path: &Path, values: &[f64], count: usize) -> Result<()> {
    let array = Array3::from_shape_vec((count, 4, 4), values.to_vec())?;
    ndarray_npy::write_npy(path, &array).map_err(|e| anyhow!("{}: cannot write: {e}", path.display()))
}
