//! `mjgrasp scene`: one trial's scene as files that MuJoCo's own viewer opens.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::geometry::decomposition::DecompositionParams;
use crate::inputs::acronym::AcronymObject;
use crate::object::PreparedObject;
use crate::scene::gripper::Gripper;
use crate::scene::scene_xml;
use crate::sim::protocol::Protocol;

/// Writes `scene.xml` and `object.obj` into `out`; returns the scene's path.
pub fn export_scene(h5: &Path, dataset: &Path, grasp: usize, protocol: &Protocol, gripper: &Gripper, out: &Path, cache: Option<&Path>) -> Result<PathBuf> {
    let source = AcronymObject::read(h5, dataset)?;
    let Some(pose) = source.grasps.get(grasp).copied() else {
        bail!("{}: grasp {grasp} does not exist ({} grasps)", h5.display(), source.grasps.len());
    };
    let object = PreparedObject::load(source, &DecompositionParams::default(), cache)?;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    object.mesh.write_obj(&out.join("object.obj"))?;
    let xml = scene_xml(&object.model(Some("object.obj")), protocol, gripper, &pose);
    let path = out.join("scene.xml");
    std::fs::write(&path, xml).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(path)
}
