//! V-HACD (parry3d-f64): voxelises the mesh, splits it by concavity, and takes each piece's exact
//! convex hull of the mesh points it holds (much tighter than the voxels' hulls).

use anyhow::Result;
use parry3d_f64::math::Vector;
use parry3d_f64::transformation::vhacd::{VHACD, VHACDParameters};
use serde::{Deserialize, Serialize};

use crate::geometry::mesh::TriMesh;

/// Keys left out (of a protocol-style JSON, a Python dict) take their defaults.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct VhacdParams {
    /// Voxel grid resolution along the longest side.
    pub resolution: u32,
    /// Concavity tolerated per part, as a fraction of the bounding-box diagonal.
    pub concavity: f64,
    pub max_hulls: u32,
}

impl Default for VhacdParams {
    /// Resolution 192: against FleX's labels, finer voxels scored better on the dev set as a whole
    /// (64 → 96 → 128 → 192: 0.794, 0.799, 0.808, 0.819; docs/calibration.md), at ~6 s per object
    /// instead of 0.6 s, once (cached). At 256 parry's V-HACD failed on one dev mug.
    fn default() -> Self {
        VhacdParams { resolution: 192, concavity: 0.01, max_hulls: 64 }
    }
}

impl VhacdParams {
    /// Ranges parry's V-HACD works in; `prefix` places the keys in their settings' JSON.
    pub fn check(&self, prefix: &str) -> Result<(), super::OutOfRange> {
        let out = |key: &str, value: String, rule| Err((format!("{prefix}{key}"), value, rule));
        if !(8..=1024).contains(&self.resolution) {
            return out("resolution", self.resolution.to_string(), "must be between 8 and 1024 voxels");
        }
        if !(self.concavity.is_finite() && self.concavity > 0.0 && self.concavity < 1.0) {
            return out("concavity", self.concavity.to_string(), "must be a fraction between 0 and 1");
        }
        if self.max_hulls == 0 {
            return out("max_hulls", "0".into(), "must be at least 1");
        }
        Ok(())
    }
}

pub fn decompose(mesh: &TriMesh, params: &VhacdParams) -> Result<Vec<Vec<[f64; 3]>>> {
    let points: Vec<Vector> = mesh.vertices.iter().map(|v| Vector::new(v[0], v[1], v[2])).collect();
    let vhacd_params = VHACDParameters { resolution: params.resolution, concavity: params.concavity, max_convex_hulls: params.max_hulls, ..Default::default() };
    let vhacd = VHACD::decompose(&vhacd_params, &points, &mesh.triangles, true);
    Ok(vhacd.compute_exact_convex_hulls(&points, &mesh.triangles).into_iter().map(|(vertices, _)| vertices.iter().map(|p| [p.x, p.y, p.z]).collect()).collect())
}
