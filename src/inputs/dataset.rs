//! The objects of a dataset folder: an ACRONYM layout (`grasps/*.h5`, `grasps/<Class>/*.h5`), or
//! a folder of meshes and object specs.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// All `grasps/*.h5` (and `grasps/<Class>/*.h5`) under a dataset root, sorted; for a folder
/// without `grasps/`, its meshes and object specs.
pub fn dataset_objects(root: &Path) -> Result<Vec<PathBuf>> {
    let dir = root.join("grasps");
    if !dir.is_dir() && root.is_dir() {
        return mesh_objects(root);
    }
    let mut files = Vec::new();
    let entries = std::fs::read_dir(&dir).with_context(|| format!("{}: not an ACRONYM dataset (no grasps/ folder)", root.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.is_dir() {
            for inner in std::fs::read_dir(&path)? {
                let inner = inner?.path();
                if inner.extension().is_some_and(|e| e == "h5") {
                    files.push(inner);
                }
            }
        } else if path.extension().is_some_and(|e| e == "h5") {
            files.push(path);
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("{}: no .h5 files", dir.display());
    }
    Ok(files)
}

fn mesh_objects(root: &Path) -> Result<Vec<PathBuf>> {
    use crate::inputs::source::{MESH_EXTENSIONS, extension};
    let mut files: Vec<PathBuf> = std::fs::read_dir(root)
        .with_context(|| format!("{}: cannot list", root.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| extension(p).is_some_and(|e| e == "json" || MESH_EXTENSIONS.contains(&e.as_str())))
        .collect();
    files.sort();
    // A mesh that a spec beside it describes is that spec's object, not one of its own.
    let described: Vec<PathBuf> = files.iter().filter(|f| extension(f).as_deref() == Some("json")).filter_map(|spec| spec_mesh(spec)).collect();
    files.retain(|f| !described.iter().any(|d| d == f));
    if files.is_empty() {
        bail!("{}: neither an ACRONYM dataset (grasps/) nor a folder of meshes or object specs", root.display());
    }
    Ok(files)
}

/// The mesh an object spec names, if it reads as one.
fn spec_mesh(spec: &Path) -> Option<PathBuf> {
    let value: serde_json::Value = serde_json::from_slice(&std::fs::read(spec).ok()?).ok()?;
    Some(spec.parent()?.join(value.get("mesh")?.as_str()?))
}

/// The object name a file stands for (its stem), also when it cannot be read.
pub fn object_stem(file: &Path) -> String {
    file.file_stem().map_or_else(|| file.display().to_string(), |s| s.to_string_lossy().into_owned())
}
