//! CoACD (Wei et al. 2022, MIT licence), the decomposition most manipulation simulators use,
//! through the C API of the `lib_coacd.so` that its PyPI wheel `coacd==1.0.14` ships
//! (`scripts/fetch-coacd.sh` puts it in `third_party/coacd`). The library is opened at run time,
//! so a build needs no C++; the signature below is that wheel's (its `coacd/__init__.py` binds
//! the same 18 arguments). C++ can abort: run it through [`super::Isolation::ChildProcess`].

use std::ffi::{CString, c_char};
use std::path::PathBuf;
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};

use crate::geometry::mesh::TriMesh;

/// The wheel's library beside its bundled OpenMP (`$ORIGIN/../coacd.libs`).
const FETCHED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/third_party/coacd/coacd/lib_coacd.so");

/// `$MJGRASP_COACD_LIB`, else where `scripts/fetch-coacd.sh` puts it.
pub fn library_path() -> PathBuf {
    std::env::var_os("MJGRASP_COACD_LIB").map_or_else(|| PathBuf::from(FETCHED), PathBuf::from)
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Preprocess {
    /// Remesh to a manifold first only when the mesh is not one.
    Auto,
    On,
    Off,
}

/// CoACD's settings; the defaults are CoACD's own but for the tree search's iterations (30, not
/// 150: the same excess at a quarter of the time, docs/geometry.md), and keys left out take them.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct CoacdParams {
    /// Concavity threshold: smaller makes more, tighter parts.
    pub threshold: f64,
    /// At most this many parts (merged down to it); `None`: no limit.
    pub max_hulls: Option<u32>,
    pub preprocess: Preprocess,
    /// Voxel resolution of the manifold remeshing.
    pub preprocess_resolution: u32,
    /// Surface samples per part when measuring concavity.
    pub sample_resolution: u32,
    pub mcts_nodes: u32,
    pub mcts_iterations: u32,
    pub mcts_max_depth: u32,
    /// Merge parts whose union stays within the threshold.
    pub merge: bool,
    /// Decimate each part to at most this many vertices; `None`: keep them all.
    pub max_hull_vertices: Option<u32>,
    pub seed: u32,
}

impl Default for CoacdParams {
    fn default() -> Self {
        CoacdParams {
            threshold: 0.05,
            max_hulls: None,
            preprocess: Preprocess::Auto,
            preprocess_resolution: 50,
            sample_resolution: 2000,
            mcts_nodes: 20,
            mcts_iterations: 30,
            mcts_max_depth: 3,
            merge: true,
            max_hull_vertices: None,
            seed: 0,
        }
    }
}

impl CoacdParams {
    /// Ranges CoACD works in; `prefix` places the keys in their settings' JSON.
    pub fn check(&self, prefix: &str) -> Result<(), super::OutOfRange> {
        let out = |key: &str, value: String, rule| Err((format!("{prefix}{key}"), value, rule));
        if !(self.threshold.is_finite() && self.threshold > 0.0 && self.threshold <= 1.0) {
            return out("threshold", self.threshold.to_string(), "must be between 0 (exclusive) and 1");
        }
        let counts = [
            ("preprocess_resolution", self.preprocess_resolution),
            ("sample_resolution", self.sample_resolution),
            ("mcts_nodes", self.mcts_nodes),
            ("mcts_iterations", self.mcts_iterations),
            ("mcts_max_depth", self.mcts_max_depth),
        ];
        if let Some((key, _)) = counts.iter().find(|(_, v)| *v == 0) {
            return out(key, "0".into(), "must be at least 1");
        }
        if self.max_hulls == Some(0) {
            return out("max_hulls", "0".into(), "must be at least 1");
        }
        match self.max_hull_vertices {
            Some(n) if n < 4 => out("max_hull_vertices", n.to_string(), "must be at least 4 (a solid part)"),
            _ => Ok(()),
        }
    }
}

#[repr(C)]
struct CoacdMesh {
    vertices: *mut f64,
    vertex_count: u64,
    triangles: *mut i32,
    triangle_count: u64,
}

#[repr(C)]
struct CoacdMeshArray {
    meshes: *mut CoacdMesh,
    count: u64,
}

type Run = unsafe extern "C" fn(
    input: *const CoacdMesh,
    threshold: f64,
    max_convex_hull: i32,
    preprocess_mode: i32,
    preprocess_resolution: i32,
    sample_resolution: i32,
    mcts_nodes: i32,
    mcts_iterations: i32,
    mcts_max_depth: i32,
    pca: bool,
    merge: bool,
    decimate: bool,
    max_ch_vertex: i32,
    extrude: bool,
    extrude_margin: f64,
    apx_mode: i32,
    seed: u32,
    real_metric: bool,
) -> CoacdMeshArray;
type Free = unsafe extern "C" fn(CoacdMeshArray);
type SetLogLevel = unsafe extern "C" fn(*const c_char);

/// The library, loaded once: it is never unloaded (its OpenMP threads outlive a call).
pub(super) fn library() -> Result<&'static libloading::Library> {
    static LIBRARY: OnceLock<libloading::Library> = OnceLock::new();
    if let Some(library) = LIBRARY.get() {
        return Ok(library);
    }
    let path = library_path();
    if !path.is_file() {
        bail!("CoACD's library {} is missing: run scripts/fetch-coacd.sh (or set MJGRASP_COACD_LIB)", path.display());
    }
    // SAFETY: loading runs the library's initialisers, CoACD's and its OpenMP's.
    let library = unsafe { libloading::Library::new(&path) }.with_context(|| format!("{}: cannot load CoACD", path.display()))?;
    Ok(LIBRARY.get_or_init(|| library))
}

fn int(value: u32, name: &str) -> Result<i32> {
    i32::try_from(value).map_err(|_| anyhow!("CoACD {name} {value} is too large"))
}

/// Decomposes `mesh` with CoACD in this process.
pub fn decompose(mesh: &TriMesh, params: &CoacdParams) -> Result<Vec<Vec<[f64; 3]>>> {
    if !(params.threshold > 0.0 && params.threshold <= 1.0) {
        bail!("CoACD threshold {} is outside (0, 1]", params.threshold);
    }
    let library = library()?;
    // SAFETY: the library is CoACD 1.0.14's; the symbols are declared with its signatures.
    let (run, free, set_log_level) =
        unsafe { (library.get::<Run>(b"CoACD_run\0")?, library.get::<Free>(b"CoACD_freeMeshArray\0")?, library.get::<SetLogLevel>(b"CoACD_setLogLevel\0")?) };
    let mut vertices: Vec<f64> = mesh.vertices.iter().flatten().copied().collect();
    let mut triangles: Vec<i32> = mesh.triangles.iter().flatten().map(|&i| i as i32).collect();
    let input = CoacdMesh {
        vertices: vertices.as_mut_ptr(),
        vertex_count: mesh.vertices.len() as u64,
        triangles: triangles.as_mut_ptr(),
        triangle_count: mesh.triangles.len() as u64,
    };
    let level = CString::new("error").expect("no NUL");
    let preprocess = match params.preprocess {
        Preprocess::Auto => 0,
        Preprocess::On => 1,
        Preprocess::Off => 2,
    };
    // SAFETY: `input` points at buffers that outlive the call; the result is read, then freed
    // by the library that allocated it.
    let parts = unsafe {
        set_log_level(level.as_ptr());
        let result = run(
            &input,
            params.threshold,
            params.max_hulls.map_or(Ok(-1), |n| int(n, "max_hulls"))?,
            preprocess,
            int(params.preprocess_resolution, "preprocess_resolution")?,
            int(params.sample_resolution, "sample_resolution")?,
            int(params.mcts_nodes, "mcts_nodes")?,
            int(params.mcts_iterations, "mcts_iterations")?,
            int(params.mcts_max_depth, "mcts_max_depth")?,
            false,
            params.merge,
            params.max_hull_vertices.is_some(),
            params.max_hull_vertices.map_or(Ok(256), |n| int(n, "max_hull_vertices"))?,
            false,
            0.01,
            0,
            params.seed,
            false,
        );
        let meshes = if result.count == 0 { &[][..] } else { std::slice::from_raw_parts(result.meshes, result.count as usize) };
        let parts: Vec<Vec<[f64; 3]>> = meshes
            .iter()
            .filter(|m| m.vertex_count > 0)
            .map(|m| std::slice::from_raw_parts(m.vertices, 3 * m.vertex_count as usize).chunks_exact(3).map(|v| [v[0], v[1], v[2]]).collect())
            .collect();
        free(result);
        parts
    };
    Ok(parts)
}
