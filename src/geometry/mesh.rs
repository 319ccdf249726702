//! Indexed triangle meshes in metres, and what the rest of the pipeline asks of them: validity,
//! bounds, watertightness, convex hulls, OBJ text. Reading them from files is
//! [`crate::inputs::mesh`]'s job.

use std::path::Path;

use anyhow::{Context, Result, bail};
use nalgebra::Vector3;

/// Closest distance from `p` to triangle `abc` (Ericson, Real-Time Collision Detection §5.1.5).
pub fn point_triangle_distance(p: &Vector3<f64>, [a, b, c]: [Vector3<f64>; 3]) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).norm();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).norm();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).norm();
    }
    let denom = 1.0 / (va + vb + vc);
    (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm()
}

/// An indexed triangle mesh in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Smallest bounding-box side accepted, in metres: below this no finger can hold the object.
pub const MIN_EXTENT: f64 = 1e-3;

impl TriMesh {
    /// SHA-256 (hex) of `tag`, the vertex and triangle bytes and `extra`: a cache key that
    /// changes with the mesh and with whatever `extra` holds (settings).
    pub fn digest(&self, tag: &[u8], extra: &[u8]) -> String {
        use sha2::{Digest, Sha256};
        let mut hasher = Sha256::new();
        hasher.update(tag);
        for v in &self.vertices {
            for c in v {
                hasher.update(c.to_le_bytes());
            }
        }
        for t in &self.triangles {
            for i in t {
                hasher.update(i.to_le_bytes());
            }
        }
        hasher.update(extra);
        hasher.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Checks indices, finiteness and size; see the module doc.
    pub fn validate(&self) -> Result<()> {
        if self.triangles.is_empty() {
            bail!("it has no triangles");
        }
        if self.vertices.iter().flatten().any(|c| !c.is_finite()) {
            bail!("it has NaN or infinite vertex coordinates");
        }
        let n = self.vertices.len() as u32;
        if let Some(t) = self.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
            bail!("triangle {t:?} indexes past its {n} vertices");
        }
        let (lo, hi) = self.bounds();
        let extent: Vec<f64> = (0..3).map(|i| hi[i] - lo[i]).collect();
        if extent.iter().any(|&e| e < MIN_EXTENT) {
            bail!("bounding box {:.4} × {:.4} × {:.4} m is flat or tiny (every side must be ≥ {MIN_EXTENT} m after scaling)", extent[0], extent[1], extent[2]);
        }
        Ok(())
    }

    /// Edges that do not have exactly two triangles (0 for a watertight mesh).
    pub fn open_edges(&self) -> usize {
        let mut edges = std::collections::HashMap::new();
        for t in &self.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
            }
        }
        edges.values().filter(|&&n| n != 2).count()
    }

    pub fn is_watertight(&self) -> bool {
        self.open_edges() == 0
    }

    /// Enclosed volume by signed tetrahedra, m³: negative when the triangles face inwards, about
    /// 0 when the mesh is flat.
    pub fn signed_volume(&self) -> f64 {
        let v = |i: u32| Vector3::from(self.vertices[i as usize]);
        self.triangles.iter().map(|&[a, b, c]| v(a).dot(&v(b).cross(&v(c)))).sum::<f64>() / 6.0
    }

    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        bounds(&self.vertices)
    }

    /// Each face's outward unit normal n and offset d (inside where n·p ≤ d), for a convex mesh,
    /// leaving out the faces whose doubled area is at most `min_doubled_area` (m²).
    pub fn face_planes(&self, min_doubled_area: f64) -> Vec<(Vector3<f64>, f64)> {
        self.triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|i| Vector3::from(self.vertices[i as usize]));
                let n = (b - a).cross(&(c - a));
                (n.norm() > min_doubled_area).then(|| (n.normalize(), n.normalize().dot(&a)))
            })
            .collect()
    }

    /// The convex hull of `points` as a closed mesh; its vertices are some of the points.
    pub fn convex_hull(points: &[[f64; 3]]) -> TriMesh {
        use parry3d_f64::math::Vector;
        let points: Vec<Vector> = points.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
        let (vertices, triangles) = parry3d_f64::transformation::convex_hull(&points);
        TriMesh { vertices: vertices.iter().map(|p| [p.x, p.y, p.z]).collect(), triangles }
    }

    /// The mesh as Wavefront OBJ text, coordinates in shortest round-trip decimals.
    pub fn obj_text(&self) -> String {
        use std::fmt::Write;
        let mut text = String::new();
        for v in &self.vertices {
            let _ = writeln!(text, "v {} {} {}", v[0], v[1], v[2]);
        }
        for t in &self.triangles {
            let _ = writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        text
    }

    /// Writes the mesh as a Wavefront OBJ (used for demo objects and exported scenes).
    pub fn write_obj(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.obj_text()).with_context(|| format!("{}: cannot write mesh", path.display()))
    }

    /// Axis-aligned boxes, each (centre, half size), as one mesh of closed boxes.
    pub fn boxes<'a>(boxes: impl IntoIterator<Item = &'a ([f64; 3], [f64; 3])>) -> TriMesh {
        const FACES: [[u32; 3]; 12] =
            [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]];
        let mut mesh = TriMesh { vertices: Vec::new(), triangles: Vec::new() };
        for (c, h) in boxes {
            let base = mesh.vertices.len() as u32;
            for corner in 0..8 {
                let sign = |bit: usize| if corner & (1 << bit) == 0 { -1.0 } else { 1.0 };
                mesh.vertices.push([c[0] + sign(2) * h[0], c[1] + sign(1) * h[1], c[2] + sign(0) * h[2]]);
            }
            mesh.triangles.extend(FACES.iter().map(|t| t.map(|i| base + i)));
        }
        mesh
    }
}

/// The axis-aligned bounding box of `points`, as (lowest, highest) corner.
pub fn bounds(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in points {
        for i in 0..3 {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    (lo, hi)
}
