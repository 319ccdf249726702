//! Scenes as files for other programs: `mjgrasp scene` writes one trial's MJCF, which MuJoCo's
//! own viewer opens; `mjgrasp export-scene` ([`neutral`]) one object's trials for any engine.

pub mod neutral;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::engine::mujoco::scene::{saved_xml, scene_spec};
use crate::geometry::decomposition::Decomposer;
use crate::inputs::manifest::GraspSets;
use crate::inputs::object::read_object;
use crate::object::PreparedObject;
use crate::protocol::Protocol;
use crate::scene::gripper::Gripper;

/// One trial to write: an object file, the grasp file for it (else its own grasps), which row.
pub struct SceneRequest<'a> {
    pub object: &'a Path,
    pub dataset: &'a Path,
    pub grasps: Option<&'a GraspSets>,
    pub grasp: usize,
}

/// Writes `scene.xml` and `object.obj` into `out`; returns the scene's path.
pub fn export_scene(request: &SceneRequest, protocol: &Protocol, gripper: &Gripper, out: &Path, decomposer: &Decomposer) -> Result<PathBuf> {
    let density = crate::geometry::mass::ACRONYM_DENSITY;
    let loaded = read_object(request.object, request.dataset, density, request.grasps, gripper.fingertip_depth())?;
    let (source, grasp) = (loaded.source, request.grasp);
    let Some(pose) = source.grasps.get(grasp).copied() else {
        let file = request.grasps.and_then(|g| g.files.values().next()).map_or(request.object, PathBuf::as_path);
        bail!("{}: grasp {grasp} does not exist ({} grasps)", file.display(), source.grasps.len());
    };
    let object = PreparedObject::load(source, decomposer)?;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    object.mesh.write_obj(&out.join("object.obj"))?;
    let mut spec = scene_spec(&object.model(Some("object.obj")), protocol, gripper, &pose)?;
    let xml = saved_xml(&mut spec, out)?;
    if let Some(mjcf) = gripper.attached_mjcf() {
        copy_named_files(&xml, mjcf.mjcf.parent().unwrap_or(Path::new(".")), out)?;
    }
    let path = out.join("scene.xml");
    std::fs::write(&path, xml).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(path)
}

/// Copies beside the scene the files it names (`file="…"`, as MuJoCo writes an attached MJCF
/// gripper's meshes: by file name) that are not there yet, found under `source` (the gripper's
/// MJCF folder), so that the folder opens anywhere.
fn copy_named_files(xml: &str, source: &Path, out: &Path) -> Result<()> {
    let mut found = std::collections::BTreeMap::new();
    let mut folders = vec![source.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).with_context(|| format!("{}: cannot list", folder.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                folders.push(path);
            } else {
                found.entry(path.file_name().unwrap_or_default().to_os_string()).or_insert(path);
            }
        }
    }
    for name in xml.split(" file=\"").skip(1).filter_map(|rest| rest.split('"').next()) {
        let target = out.join(name);
        if target.exists() {
            continue;
        }
        let Some(from) = found.get(std::ffi::OsStr::new(name)) else { bail!("{name}: the scene names this file, and it is not under {}", source.display()) };
        std::fs::copy(from, &target).with_context(|| format!("{}: cannot copy to {}", from.display(), target.display()))?;
    }
    Ok(())
}
