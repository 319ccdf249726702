//! Scenes as files for other programs: `mjgrasp scene` writes one trial's MJCF, which MuJoCo's
//! own viewer opens; `mjgrasp export-scene` ([`neutral`]) one object's trials for any engine.

pub mod neutral;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::geometry::decomposition::Decomposer;
use crate::inputs::manifest::GraspSets;
use crate::inputs::object::read_object;
use crate::object::PreparedObject;
use crate::protocol::Protocol;
use crate::scene::gripper::Gripper;
use crate::scene::scene_xml;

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
    let xml = scene_xml(&object.model(Some("object.obj")), protocol, gripper, &pose);
    let path = out.join("scene.xml");
    std::fs::write(&path, xml).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(path)
}
