//! Parts as files, to use another tool's decomposition or to give one's own to another engine:
//! `mjgrasp hulls` writes `DIR/<object>/part_000.obj …` with an index `hulls.json`, and
//! `--hulls DIR` reads `DIR/<object>/` back instead of decomposing. A folder without an index is
//! read too: its `*.obj` files, in name order, are the parts. Coordinates are in the object's
//! scaled mesh frame, metres, written so that they read back bit for bit.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};

use super::{Decomposition, DecompositionParams, Parts, hull_volume};
use crate::geometry::mesh::TriMesh;
use crate::geometry::surface_error::SurfaceError;

pub const INDEX: &str = "hulls.json";
const INDEX_FORMAT: &str = "mjgrasp.hull-files/1";

/// `hulls.json`: what made the parts and how far they are from the mesh.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HullIndex {
    pub format: String,
    pub object: String,
    pub decomposition: DecompositionParams,
    pub error: SurfaceError,
    /// Part files, relative to the index.
    pub parts: Vec<String>,
}

/// Writes `parts` of `object` into `dir` (created; earlier part files there are replaced).
pub fn write_parts(dir: &Path, object: &str, decomposition: &DecompositionParams, parts: &Parts) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let mut names = Vec::new();
    for (k, hull) in parts.hulls.hulls.iter().enumerate() {
        let name = format!("part_{k:03}.obj");
        let path = dir.join(&name);
        std::fs::write(&path, part_obj(hull)).with_context(|| format!("{}: cannot write", path.display()))?;
        names.push(name);
    }
    let index = HullIndex { format: INDEX_FORMAT.into(), object: object.into(), decomposition: decomposition.clone(), error: parts.error, parts: names };
    crate::atomic::write_atomic(&dir.join(INDEX), &serde_json::to_vec_pretty(&index)?)
}

/// One part as OBJ: its points as stored (shortest round-trip decimals), then its hull's faces.
fn part_obj(points: &[[f64; 3]]) -> String {
    let hull = TriMesh::convex_hull(points);
    // The hull's vertices are input points: index them in the list as written.
    let index_of = |v: &[f64; 3]| points.iter().position(|p| p == v).and_then(|k| u32::try_from(k).ok());
    let indices: Vec<Option<u32>> = hull.vertices.iter().map(index_of).collect();
    let triangles = hull.triangles.iter().filter_map(|t| match t.map(|i| indices[i as usize]) {
        [Some(a), Some(b), Some(c)] => Some([a, b, c]),
        _ => None,
    });
    TriMesh { vertices: points.to_vec(), triangles: triangles.collect() }.obj_text()
}

/// Reads the parts in `dir` (one object's folder).
pub fn read_parts(dir: &Path) -> Result<Decomposition> {
    if !dir.is_dir() {
        bail!("{}: no parts for this object (expected a folder with {INDEX} or OBJ part files)", dir.display());
    }
    let index_path = dir.join(INDEX);
    let files: Vec<std::path::PathBuf> = if index_path.is_file() {
        let text = std::fs::read(&index_path).with_context(|| format!("{}: cannot read", index_path.display()))?;
        let index: HullIndex = serde_json::from_slice(&text).with_context(|| format!("{}: not a hull index", index_path.display()))?;
        index.parts.iter().map(|p| dir.join(p)).collect()
    } else {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .with_context(|| format!("{}: cannot list", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")))
            .collect();
        files.sort();
        files
    };
    if files.is_empty() {
        bail!("{}: no part files", dir.display());
    }
    let hulls = files.iter().map(|f| read_part(f)).collect::<Result<Vec<_>>>()?;
    Ok(Decomposition { hulls })
}

/// One part file: its `v` lines, which must span a solid.
fn read_part(path: &Path) -> Result<Vec<[f64; 3]>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read part", path.display()))?;
    let mut points = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        let coords: Vec<f64> = words.take(3).map(str::parse).collect::<Result<_, _>>().map_err(|e| anyhow!("{}: line {}: {e}", path.display(), n + 1))?;
        match coords[..] {
            [x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) => points.push([x, y, z]),
            _ => bail!("{}: line {}: a vertex needs three finite coordinates", path.display(), n + 1),
        }
    }
    if points.len() < 4 {
        bail!("{}: a part needs at least 4 vertices, found {}", path.display(), points.len());
    }
    let volume = hull_volume(&points);
    if volume <= 1e-12 {
        bail!("{}: the part is flat (its hull encloses {volume:.1e} m³)", path.display());
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_written_read_back_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let hull = vec![[0.1, 0.2, 0.3], [0.1 + 1e-17, 0.0, 0.0], [1.0 / 3.0, 0.05, 0.0], [0.0, 0.0, 0.07], [0.02, 0.02, 0.02]];
        let mesh = crate::geometry::mesh::TriMesh { vertices: hull[..4].to_vec(), triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] };
        let parts =
            Parts { error: crate::geometry::surface_error::surface_error(&mesh, std::slice::from_ref(&hull)), hulls: Decomposition { hulls: vec![hull] } };
        write_parts(dir.path(), "thing", &DecompositionParams::default(), &parts).unwrap();
        assert_eq!(read_parts(dir.path()).unwrap(), parts.hulls);
        // Without the index, the OBJ files alone.
        std::fs::remove_file(dir.path().join(INDEX)).unwrap();
        assert_eq!(read_parts(dir.path()).unwrap(), parts.hulls);
    }

    #[test]
    fn bad_part_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let write = |text: &str| std::fs::write(dir.path().join("a.obj"), text).unwrap();
        let error = || format!("{:#}", read_parts(dir.path()).unwrap_err());
        write("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        assert!(error().contains("a.obj: a part needs at least 4 vertices, found 3"), "{}", error());
        write("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n");
        assert!(error().contains("a.obj: the part is flat"), "{}", error());
        write("v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 0 0 1\n");
        assert!(error().contains("a.obj: line 2: a vertex needs three finite coordinates"), "{}", error());
        write("v 0 0 zero\n");
        assert!(error().contains("a.obj: line 1:"), "{}", error());
        assert!(format!("{:#}", read_parts(&dir.path().join("missing")).unwrap_err()).contains("no parts for this object"));
    }
}
