//! An object to evaluate, whatever file describes it (docs/formats.md):
//! - an ACRONYM grasp file (`.h5`): mesh, scale, mass properties, friction, grasps and labels;
//! - a mesh (`.obj`, `.stl`, `.ply`, `.glb`, `.gltf`) in metres, +z up, mass from the mesh at the
//!   default density;
//! - an object spec (`.json`): a mesh with its scale, mass or density, friction, optional COM and
//!   inertia, and which axis is up.
//!
//! Objects read from a mesh or a spec carry no grasps: they come from a grasp file. Their name is
//! the file's stem; the class is the spec's `class`, else the stem up to its first `_`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Deserialize;

use crate::geometry::mass::ACRONYM_DENSITY;
use crate::geometry::pose::Pose;
use crate::inputs::grasp_file::read_grasp_file_as;
use crate::inputs::manifest::GraspSets;
use crate::inputs::source::{DEFAULT_FRICTION, MESH_EXTENSIONS, MassSpec, ObjectSource, extension};

// The readers live here, with the formats they dispatch to; the type is in `source` so that the
// formats can build it without importing their dispatcher.
impl ObjectSource {
    /// Reads any object file; `dataset_root` resolves an ACRONYM file's `object/file`, `density`
    /// gives a bare mesh its mass.
    pub fn read(file: &Path, dataset_root: &Path, density: f64) -> Result<ObjectSource> {
        match extension(file).as_deref() {
            Some("h5") => crate::inputs::acronym::read_acronym(file, dataset_root),
            Some("json") => read_spec(file),
            Some(e) if MESH_EXTENSIONS.contains(&e) => from_mesh(file, density),
            _ => bail!("{}: not an object file (expected .h5, a mesh: .{}, or an object spec .json)", file.display(), MESH_EXTENSIONS.join(", .")),
        }
    }

    /// The mesh an object file names (an ACRONYM file's `object/file`, a spec's `mesh`), read
    /// without the rest of the file; `None` for a bare mesh.
    pub fn named_mesh(file: &Path, dataset_root: &Path) -> Result<Option<PathBuf>> {
        match extension(file).as_deref() {
            Some("h5") => crate::inputs::acronym::mesh_file(file, dataset_root).map(Some),
            Some("json") => read_spec(file).map(|spec| Some(spec.mesh_path)),
            _ => Ok(None),
        }
    }
}

/// An object with the grasps to evaluate on it.
pub struct Loaded {
    /// Its `grasps` are the ones to evaluate, in the simulation frame.
    pub source: ObjectSource,
    /// The generator's confidences, for a grasp file that has them.
    pub scores: Option<Vec<f64>>,
    /// For a grasp file: the object file's own labelled-good grasps (for the EMD).
    pub dataset_good: Vec<Pose>,
}

/// Reads an object file and, when `sets` holds a grasp file for it, that file's grasps in place
/// of its own (turned by the sets' convention and into the simulation frame; GraspNet rows placed
/// by `fingertip_depth`). An object without grasps of its own needs a grasp file.
pub fn read_object(path: &Path, dataset_root: &Path, density: f64, sets: Option<&GraspSets>, fingertip_depth: f64) -> Result<Loaded> {
    let mut source = ObjectSource::read(path, dataset_root, density)?;
    let Some(sets) = sets else {
        if source.grasps.is_empty() && source.labels.is_none() {
            bail!("{}: the object has no grasps of its own: give a grasp file (--grasps, or a manifest)", path.display());
        }
        return Ok(Loaded { source, scores: None, dataset_good: Vec::new() });
    };
    let stem = crate::inputs::dataset::object_stem(path);
    let file = sets.files.get(&stem).ok_or_else(|| anyhow!("{}: no grasp file given for this object", path.display()))?;
    let mut set = read_grasp_file_as(file, sets.format, fingertip_depth)?;
    if let Some(convention) = &sets.convention {
        convention.apply(&mut set.poses).with_context(|| format!("{}: convention {}", file.display(), convention.name))?;
    }
    let dataset_good = match &source.labels {
        Some(labels) => source.grasps.iter().zip(labels).filter(|(_, good)| **good).map(|(g, _)| *g).collect(),
        None => Vec::new(),
    };
    source.grasps = set.poses.iter().map(|p| source.pose_in_simulation(p)).collect();
    source.labels = None;
    Ok(Loaded { source, scores: set.scores, dataset_good })
}

fn stem(file: &Path) -> Result<String> {
    file.file_stem().and_then(|s| s.to_str()).map(str::to_string).ok_or_else(|| anyhow!("{}: file name is not UTF-8", file.display()))
}

fn class_of(name: &str) -> String {
    name.split('_').next().unwrap_or(name).to_string()
}

fn from_mesh(file: &Path, density: f64) -> Result<ObjectSource> {
    if !file.is_file() {
        bail!("{}: no such mesh file", file.display());
    }
    if !(density.is_finite() && density > 0.0) {
        bail!("--density {density}: must be a positive number (kg/m³)");
    }
    let name = stem(file)?;
    Ok(ObjectSource {
        class: class_of(&name),
        name,
        file: file.to_path_buf(),
        mesh_path: file.to_path_buf(),
        scale: 1.0,
        friction: DEFAULT_FRICTION,
        mass: MassSpec::at_density(density),
        up: Rotation3::identity(),
        grasps: Vec::new(),
        labels: None,
    })
}

/// An object spec file (docs/formats.md); unknown keys are refused, to catch typos.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    /// Relative to the spec.
    mesh: PathBuf,
    #[serde(default = "one")]
    scale: f64,
    mass: Option<f64>,
    density: Option<f64>,
    friction: Option<f64>,
    com: Option<[f64; 3]>,
    /// `[[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]` about the COM, kg·m².
    inertia: Option<[[f64; 3]; 3]>,
    /// `+x`, `-x`, `+y`, `-y`, `+z` (default) or `-z`: the mesh axis that points up.
    up: Option<String>,
    class: Option<String>,
}

fn one() -> f64 {
    1.0
}

fn read_spec(file: &Path) -> Result<ObjectSource> {
    let text = std::fs::read_to_string(file).with_context(|| format!("{}: cannot read object spec", file.display()))?;
    let spec: Spec = serde_json::from_str(&text).with_context(|| format!("{}: not an object spec", file.display()))?;
    let bad = |what: String| anyhow!("{}: {what}", file.display());
    let mesh_path = file.parent().unwrap_or(Path::new(".")).join(&spec.mesh);
    if !mesh_path.is_file() {
        return Err(bad(format!("mesh {} not found", mesh_path.display())));
    }
    if !MESH_EXTENSIONS.contains(&extension(&mesh_path).unwrap_or_default().as_str()) {
        return Err(bad(format!("mesh {}: expected .{}", mesh_path.display(), MESH_EXTENSIONS.join(", ."))));
    }
    let positive = |value: Option<f64>, key: &str| match value {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(bad(format!("`{key}` is {v}; it must be a positive number"))),
        _ => Ok(value),
    };
    let scale = positive(Some(spec.scale), "scale")?.expect("given");
    let mass = positive(spec.mass, "mass")?;
    let density = positive(spec.density, "density")?;
    let friction = positive(spec.friction, "friction")?.unwrap_or(DEFAULT_FRICTION);
    if mass.is_some() && density.is_some() {
        return Err(bad("give `mass` or `density`, not both".into()));
    }
    if spec.com.is_some_and(|c| c.iter().any(|v| !v.is_finite())) {
        return Err(bad("`com` must be three finite numbers (m)".into()));
    }
    let inertia = spec.inertia.map(|rows| Matrix3::from_fn(|r, c| rows[r][c]));
    if let Some(i) = &inertia {
        let symmetric = (i - i.transpose()).abs().max() <= 1e-12 * i.abs().max();
        let eigen = i.symmetric_eigenvalues();
        if !symmetric || eigen.iter().any(|e| !(e.is_finite() && *e > 0.0)) {
            return Err(bad("`inertia` must be a symmetric positive definite 3×3 matrix (kg·m² about the COM)".into()));
        }
    }
    let up = up_rotation(spec.up.as_deref().unwrap_or("+z")).map_err(|e| bad(e.to_string()))?;
    let name = stem(file)?;
    let to_frame = |v: [f64; 3]| -> [f64; 3] { (up * Vector3::from(v)).into() };
    Ok(ObjectSource {
        class: spec.class.unwrap_or_else(|| class_of(&name)),
        name,
        file: file.to_path_buf(),
        mesh_path,
        scale,
        friction,
        mass: MassSpec {
            mass,
            density: if mass.is_none() { Some(density.unwrap_or(ACRONYM_DENSITY)) } else { None },
            com: spec.com.map(to_frame),
            inertia: inertia.map(|i| up.matrix() * i * up.matrix().transpose()),
        },
        up,
        grasps: Vec::new(),
        labels: None,
    })
}

/// The rotation that turns `axis` (`+x` … `-z`) into +z.
fn up_rotation(axis: &str) -> Result<Rotation3<f64>> {
    use std::f64::consts::FRAC_PI_2;
    let (x, y) = (Vector3::x_axis(), Vector3::y_axis());
    Ok(match axis {
        "+z" => Rotation3::identity(),
        "-z" => Rotation3::from_axis_angle(&x, std::f64::consts::PI),
        "+y" => Rotation3::from_axis_angle(&x, FRAC_PI_2),
        "-y" => Rotation3::from_axis_angle(&x, -FRAC_PI_2),
        "+x" => Rotation3::from_axis_angle(&y, -FRAC_PI_2),
        "-x" => Rotation3::from_axis_angle(&y, FRAC_PI_2),
        other => bail!("`up` is {other:?}; expected one of +x, -x, +y, -y, +z, -z"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_up_axis_is_turned_to_plus_z() {
        for (axis, v) in [("+x", Vector3::x()), ("-x", -Vector3::x()), ("+y", Vector3::y()), ("-y", -Vector3::y()), ("+z", Vector3::z()), ("-z", -Vector3::z())]
        {
            let turned = up_rotation(axis).unwrap() * v;
            assert!((turned - Vector3::z()).norm() < 1e-12, "{axis}: {turned}");
        }
        assert!(up_rotation("up").is_err());
    }
}
