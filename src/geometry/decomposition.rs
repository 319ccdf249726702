//! Convex decomposition of object meshes with parry3d-f64's V-HACD, cached on disk.
//!
//! MuJoCo collides a mesh geom through its convex hull, so a concave object (a mug's cavity, a
//! bowl) needs several hulls. The cache key is a SHA-256 of the mesh's vertex and triangle bytes
//! and of the parameters, so a changed mesh or setting never reuses a stale result.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use parry3d_f64::math::Vector;
use parry3d_f64::transformation::vhacd::{VHACD, VHACDParameters};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::inputs::mesh::TriMesh;

/// The decomposition settings, recorded in every report.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct DecompositionParams {
    /// Voxel grid resolution along the longest side.
    pub resolution: u32,
    /// Concavity tolerated per part, as a fraction of the bounding-box diagonal.
    pub concavity: f64,
    pub max_hulls: u32,
}

impl Default for DecompositionParams {
    /// Resolution 192: against FleX's labels, finer voxels scored better on the dev set as a whole
    /// (64 → 96 → 128 → 192: 0.794, 0.799, 0.808, 0.819; docs/protocol.md), at ~6 s per object
    /// instead of 0.6 s, once (cached). At 256 parry's V-HACD failed on one dev mug.
    fn default() -> Self {
        Self { resolution: 192, concavity: 0.01, max_hulls: 64 }
    }
}

/// Convex parts of one object: each hull is a vertex list (MuJoCo rebuilds the hull itself).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Decomposition {
    pub hulls: Vec<Vec<[f64; 3]>>,
}

impl Decomposition {
    /// Decomposes `mesh`, reading from or writing to `cache_dir` when given.
    pub fn of_mesh(mesh: &TriMesh, params: &DecompositionParams, cache_dir: Option<&Path>) -> Result<Self> {
        let path = cache_dir.map(|dir| dir.join(format!("{}.json", cache_key(mesh, params))));
        if let Some(cached) = path.as_deref().and_then(read_cached) {
            return Ok(cached);
        }
        let decomposition = decompose(mesh, params)?;
        if let Some(path) = path {
            write_cached(&path, &decomposition)?;
        }
        Ok(decomposition)
    }

    /// Sum of the hulls' volumes (they overlap, so this bounds the union from above).
    pub fn hull_volume(&self) -> f64 {
        self.hulls.iter().map(|h| hull_volume(h)).sum()
    }
}

fn decompose(mesh: &TriMesh, params: &DecompositionParams) -> Result<Decomposition> {
    let points: Vec<Vector> = mesh.vertices.iter().map(|v| Vector::new(v[0], v[1], v[2])).collect();
    let vhacd_params = VHACDParameters {
        resolution: params.resolution,
        concavity: params.concavity,
        max_convex_hulls: params.max_hulls,
        ..Default::default()
    };
    let vhacd = VHACD::decompose(&vhacd_params, &points, &mesh.triangles, true);
    let hulls: Vec<Vec<[f64; 3]>> = vhacd
        .compute_exact_convex_hulls(&points, &mesh.triangles)
        .into_iter()
        .map(|(vertices, _)| vertices.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>())
        .filter(|h: &Vec<[f64; 3]>| h.len() >= 4 && hull_volume(h) > 1e-12)
        .collect();
    if hulls.is_empty() {
        bail!("convex decomposition produced no solid part");
    }
    Ok(Decomposition { hulls })
}

fn hull_volume(points: &[[f64; 3]]) -> f64 {
    let pts: Vec<Vector> = points.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
    let (vertices, triangles) = parry3d_f64::transformation::convex_hull(&pts);
    let mesh = TriMesh {
        vertices: vertices.iter().map(|p| [p.x, p.y, p.z]).collect(),
        triangles,
    };
    crate::geometry::mass::mesh_mass_properties(&mesh, 1.0).map(|(v, _)| v).unwrap_or(0.0)
}

fn cache_key(mesh: &TriMesh, params: &DecompositionParams) -> String {
    let mut hasher = Sha256::new();
    hasher.update(b"mjgrasp-vhacd-v1");
    for v in &mesh.vertices {
        for c in v {
            hasher.update(c.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        for i in t {
            hasher.update(i.to_le_bytes());
        }
    }
    hasher.update(serde_json::to_vec(params).expect("params serialise"));
    hasher.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn read_cached(path: &Path) -> Option<Decomposition> {
    let text = std::fs::read(path).ok()?;
    serde_json::from_slice(&text).ok()
}

fn write_cached(path: &Path, decomposition: &Decomposition) -> Result<()> {
    let dir = path.parent().expect("cache file has a directory");
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create cache directory", dir.display()))?;
    // Atomic, so a killed run never leaves a truncated cache entry.
    crate::atomic::write_atomic(path, &serde_json::to_vec(decomposition)?)
}

/// Default cache folder: `$MJGRASP_CACHE`, else `$XDG_CACHE_HOME/mjgrasp`, else `~/.cache/mjgrasp`.
pub fn default_cache_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("MJGRASP_CACHE") {
        return Some(PathBuf::from(dir));
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("mjgrasp"))
}
