//! Generated grasp sets, in ACRONYM's gripper frame and metres:
//! - `.h5`: an ACRONYM file (its `grasps/transforms`);
//! - `.npy`: one `[N, 4, 4]` float32/float64 array;
//! - `.npz`: the array named `grasps` (else `transforms`, else the only array in the archive);
//! - `.json`: `{"grasps": [[[4×4]], …], "scores": [..]?}` or a bare list of 4×4 matrices
//!   (documented in docs/formats.md).
//! Every pose is validated (see [`crate::geometry::pose`]); errors name the file and the grasp.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use ndarray::{Array3, ArrayD};
use ndarray_npy::{NpzReader, ReadNpyExt};
use serde::Deserialize;

use crate::geometry::pose::{Pose, poses_from_rows};

/// A grasp set with optional per-grasp confidence scores.
#[derive(Debug, Clone)]
pub struct GraspSet {
    pub poses: Vec<Pose>,
    pub scores: Option<Vec<f64>>,
}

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
            let object = crate::inputs::acronym::AcronymObject::read(path, root)?;
            Ok(GraspSet { poses: object.grasps, scores: None })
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
    let open = || File::open(path).map(BufReader::new);
    let array = match ArrayD::<f64>::read_npy(open()?) {
        Ok(a) => a,
        Err(_) => ArrayD::<f32>::read_npy(open()?)
            .map_err(|e| anyhow!("not a float32/float64 .npy array: {e}"))?
            .mapv(f64::from),
    };
    Ok(GraspSet { poses: from_array(array)?, scores: None })
}

fn read_npz(path: &Path) -> Result<GraspSet> {
    let mut npz = NpzReader::new(File::open(path)?).map_err(|e| anyhow!("not a .npz archive: {e}"))?;
    let names = npz.names().map_err(|e| anyhow!("{e}"))?;
    let pick = |stem: &str| names.iter().find(|n| n.trim_end_matches(".npy") == stem).cloned();
    let name = pick("grasps")
        .or_else(|| pick("transforms"))
        .or_else(|| (names.len() == 1).then(|| names[0].clone()))
        .ok_or_else(|| anyhow!("no array named `grasps` or `transforms` among {names:?}"))?;
    let array: ArrayD<f64> = match npz.by_name::<ndarray::OwnedRepr<f64>, _>(&name) {
        Ok(a) => a,
        Err(_) => npz
            .by_name::<ndarray::OwnedRepr<f32>, ndarray::IxDyn>(&name)
            .map_err(|e| anyhow!("array `{name}` is not float32/float64: {e}"))?
            .mapv(f64::from),
    };
    let scores = match pick("scores") {
        Some(n) => Some(npz.by_name::<ndarray::OwnedRepr<f64>, ndarray::Ix1>(&n).map_err(|e| anyhow!("`{n}`: {e}"))?.to_vec()),
        None => None,
    };
    let poses = from_array(array).with_context(|| format!("array `{name}`"))?;
    check_scores(&scores, poses.len())?;
    Ok(GraspSet { poses, scores })
}

#[derive(Deserialize)]
#[serde(untagged)]
enum JsonGrasps {
    Object { grasps: Vec<[[f64; 4]; 4]>, #[serde(default)] scores: Option<Vec<f64>> },
    Bare(Vec<[[f64; 4]; 4]>),
}

fn read_json(path: &Path) -> Result<GraspSet> {
    let text = std::fs::read_to_string(path)?;
    let parsed: JsonGrasps = serde_json::from_str(&text)
        .map_err(|e| anyhow!("expected {{\"grasps\": [4×4 matrices]}} or a list of 4×4 matrices: {e}"))?;
    let (matrices, scores) = match parsed {
        JsonGrasps::Object { grasps, scores } => (grasps, scores),
        JsonGrasps::Bare(grasps) => (grasps, None),
    };
    let values: Vec<f64> = matrices.iter().flatten().flatten().copied().collect();
    let poses = poses_from_rows(&values, &[matrices.len(), 4, 4])?;
    check_scores(&scores, poses.len())?;
    Ok(GraspSet { poses, scores })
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
    let array = Array3::from_shape_vec((poses.len(), 4, 4), values)?;
    ndarray_npy::write_npy(path, &array).map_err(|e| anyhow!("{}: cannot write: {e}", path.display()))
}
