//! Triangle meshes from OBJ (tobj, which triangulates polygons), STL (stl_io), PLY (ply-rs-bw,
//! ASCII and binary; polygons fanned into triangles) and glTF/GLB (gltf: every triangle
//! primitive of the default scene, with its nodes' transforms), scaled into metres and checked
//! for what would break a simulation: no triangles, non-finite vertices, indices out of range,
//! and degenerate shapes (flat, or smaller than a millimetre).

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};

use crate::geometry::mesh::TriMesh;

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
            Some("ply") => load_ply(path),
            Some("glb" | "gltf") => load_gltf(path),
            _ => bail!("{}: unsupported mesh format (expected .obj, .stl, .ply, .glb or .gltf)", path.display()),
        }?;
        for v in &mut mesh.vertices {
            for c in v.iter_mut() {
                *c *= scale;
            }
        }
        mesh.validate().with_context(|| format!("{}: degenerate mesh", path.display()))?;
        Ok(mesh)
    }
}

fn load_obj(path: &Path) -> Result<TriMesh> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| anyhow!("{}: cannot parse OBJ: {e}", path.display()))?;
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

fn load_ply(path: &Path) -> Result<TriMesh> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let mut file = std::io::BufReader::new(std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?);
    let ply = Parser::<DefaultElement>::new().read_ply(&mut file).map_err(|e| anyhow!("{}: cannot parse PLY: {e}", path.display()))?;
    let number = |p: &Property| -> Option<f64> {
        match *p {
            Property::Float(v) => Some(v as f64),
            Property::Double(v) => Some(v),
            Property::Int(v) => Some(v as f64),
            Property::UInt(v) => Some(v as f64),
            Property::Short(v) => Some(v as f64),
            Property::UShort(v) => Some(v as f64),
            Property::Char(v) => Some(v as f64),
            Property::UChar(v) => Some(v as f64),
            _ => None,
        }
    };
    let vertices = ply.payload.get("vertex").ok_or_else(|| anyhow!("{}: PLY without a vertex element", path.display()))?;
    let vertices = vertices
        .iter()
        .enumerate()
        .map(|(n, v)| {
            let c = |k: &str| v.get(k).and_then(number).ok_or_else(|| anyhow!("{}: vertex {n} has no numeric {k}", path.display()));
            Ok([c("x")?, c("y")?, c("z")?])
        })
        .collect::<Result<Vec<_>>>()?;
    let faces = ply.payload.get("face").ok_or_else(|| anyhow!("{}: PLY without a face element", path.display()))?;
    let mut triangles = Vec::new();
    for (n, face) in faces.iter().enumerate() {
        let list = face.get("vertex_indices").or_else(|| face.get("vertex_index"));
        let indices: Vec<u32> = match list {
            Some(Property::ListInt(l)) => l.iter().map(|&i| i as u32).collect(),
            Some(Property::ListUInt(l)) => l.clone(),
            Some(Property::ListShort(l)) => l.iter().map(|&i| i as u32).collect(),
            Some(Property::ListUShort(l)) => l.iter().map(|&i| i as u32).collect(),
            Some(Property::ListUChar(l)) => l.iter().map(|&i| i as u32).collect(),
            Some(Property::ListChar(l)) => l.iter().map(|&i| i as u32).collect(),
            _ => bail!("{}: face {n} has no vertex_indices list", path.display()),
        };
        // A polygon as a fan of triangles.
        triangles.extend((1..indices.len().saturating_sub(1)).map(|k| [indices[0], indices[k], indices[k + 1]]));
    }
    Ok(TriMesh { vertices, triangles })
}

fn load_gltf(path: &Path) -> Result<TriMesh> {
    let (document, buffers, _) = gltf::import(path).map_err(|e| anyhow!("{}: cannot read glTF: {e}", path.display()))?;
    let scene = document.default_scene().or_else(|| document.scenes().next()).ok_or_else(|| anyhow!("{}: glTF without a scene", path.display()))?;
    let mut mesh = TriMesh { vertices: Vec::new(), triangles: Vec::new() };
    let mut stack: Vec<(gltf::Node, nalgebra::Matrix4<f64>)> = scene.nodes().map(|n| (n, nalgebra::Matrix4::identity())).collect();
    while let Some((node, parent)) = stack.pop() {
        let local = nalgebra::Matrix4::from_fn(|r, c| node.transform().matrix()[c][r] as f64);
        let world = parent * local;
        stack.extend(node.children().map(|child| (child, world)));
        let Some(node_mesh) = node.mesh() else { continue };
        for primitive in node_mesh.primitives().filter(|p| p.mode() == gltf::mesh::Mode::Triangles) {
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let base = mesh.vertices.len() as u32;
            let positions = reader.read_positions().ok_or_else(|| anyhow!("{}: a primitive without positions", path.display()))?;
            mesh.vertices.extend(positions.map(|p| {
                let v = world * nalgebra::Vector4::new(p[0] as f64, p[1] as f64, p[2] as f64, 1.0);
                [v.x, v.y, v.z]
            }));
            let count = mesh.vertices.len() as u32 - base;
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..count).collect(),
            };
            mesh.triangles.extend(indices.chunks_exact(3).map(|t| [t[0] + base, t[1] + base, t[2] + base]));
        }
    }
    Ok(mesh)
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
