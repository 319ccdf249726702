//! Triangle meshes from OBJ (tobj, which triangulates polygons) and STL (stl_io), scaled into
//! metres and checked for what would break a simulation: no triangles, non-finite vertices,
//! indices out of range, and degenerate shapes (flat, or smaller than a millimetre).

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};

/// An indexed triangle mesh in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Smallest bounding-box side accepted, in metres: below this no finger can hold the object.
pub const MIN_EXTENT: f64 = 1e-3;

impl TriMesh {
    /// Loads an OBJ or STL file and multiplies its vertices by `scale`.
    pub fn load(path: &Path, scale: f64) -> Result<Self> {
        if !path.is_file() {
            bail!("{}: mesh file not found", path.display());
        }
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let mut mesh = match ext.as_deref() {
            Some("obj") => load_obj(path),
            Some("stl") => load_stl(path),
            _ => bail!("{}: unsupported mesh format (expected .obj or .stl)", path.display()),
        }?;
        for v in &mut mesh.vertices {
            for c in v.iter_mut() {
                *c *= scale;
            }
        }
        mesh.validate().with_context(|| format!("{}: degenerate mesh", path.display()))?;
        Ok(mesh)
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
            bail!(
                "bounding box {:.4} × {:.4} × {:.4} m is flat or tiny (every side must be ≥ {MIN_EXTENT} m after scaling)",
                extent[0],
                extent[1],
                extent[2]
            );
        }
        Ok(())
    }

    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for i in 0..3 {
                lo[i] = lo[i].min(v[i]);
                hi[i] = hi[i].max(v[i]);
            }
        }
        (lo, hi)
    }

    /// Writes the mesh as a Wavefront OBJ (used for demo objects and exported scenes).
    pub fn write_obj(&self, path: &Path) -> Result<()> {
        use std::fmt::Write;
        let mut text = String::new();
        for v in &self.vertices {
            writeln!(text, "v {} {} {}", v[0], v[1], v[2])?;
        }
        for t in &self.triangles {
            writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        std::fs::write(path, text).with_context(|| format!("{}: cannot write mesh", path.display()))
    }
}

fn load_obj(path: &Path) -> Result<TriMesh> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _materials) =
        tobj::load_obj(path, &options).map_err(|e| anyhow!("{}: cannot parse OBJ: {e}", path.display()))?;
    let mut mesh = TriMesh { vertices: Vec::new(), triangles: Vec::new() };
    for model in models {
        let base = mesh.vertices.len() as u32;
        let m = model.mesh;
        mesh.vertices.extend(m.positions.chunks_exact(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]));
        mesh.triangles.extend(m.indices.chunks_exact(3).map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
    Ok(mesh)
}

fn load_stl(path: &Path) -> Result<TriMesh> {
    let mut file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let stl = stl_io::read_stl(&mut file).map_err(|e| anyhow!("{}: cannot parse STL: {e}", path.display()))?;
    Ok(TriMesh {
        vertices: stl.vertices.iter().map(|v| [v[0] as f64, v[1] as f64, v[2] as f64]).collect(),
        triangles: stl.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z_extent: f64) -> TriMesh {
        TriMesh {
            vertices: vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, z_extent]],
            triangles: vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
        }
    }

    #[test]
    fn flat_mesh_is_rejected() {
        assert!(square(0.0).validate().unwrap_err().to_string().contains("flat or tiny"));
        assert!(square(0.05).validate().is_ok());
    }

    #[test]
    fn bad_index_is_rejected() {
        let mut mesh = square(0.05);
        mesh.triangles.push([0, 1, 9]);
        assert!(mesh.validate().unwrap_err().to_string().contains("indexes past"));
    }
}
