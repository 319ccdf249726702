//! What an object file says about its object, whichever format it came in: the type every
//! reader in `inputs` builds ([`crate::inputs::object`] dispatches to them).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3};

use crate::geometry::mass::MassProperties;
use crate::geometry::pose::Pose;

/// ACRONYM's friction coefficient, the default for objects without one.
pub const DEFAULT_FRICTION: f64 = 1.0;

/// The mesh file extensions an object can be given as.
pub const MESH_EXTENSIONS: [&str; 5] = ["obj", "stl", "ply", "glb", "gltf"];

/// What is known of an object's mass; the rest comes from its mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MassSpec {
    pub mass: Option<f64>,
    pub density: Option<f64>,
    pub com: Option<[f64; 3]>,
    /// About the COM, in the object's frame.
    pub inertia: Option<Matrix3<f64>>,
}

impl MassSpec {
    pub fn given(mp: MassProperties) -> Self {
        MassSpec { mass: Some(mp.mass), density: None, com: Some(mp.com), inertia: Some(mp.inertia) }
    }

    pub fn at_density(density: f64) -> Self {
        MassSpec { mass: None, density: Some(density), com: None, inertia: None }
    }

    /// Mass, COM and inertia all given: nothing is taken from the mesh.
    pub fn complete(&self) -> Option<MassProperties> {
        Some(MassProperties { mass: self.mass?, com: self.com?, inertia: self.inertia? })
    }
}

/// Everything an object's file says about it (and, for an ACRONYM file, its grasps).
#[derive(Debug, Clone)]
pub struct ObjectSource {
    /// The file's stem, e.g. `Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903`.
    pub name: String,
    pub class: String,
    /// The file the object was read from (h5, mesh or spec).
    pub file: PathBuf,
    pub mesh_path: PathBuf,
    /// Multiplies the mesh's coordinates (into metres).
    pub scale: f64,
    pub friction: f64,
    pub mass: MassSpec,
    /// Turns the file's frame into the simulation's, whose +z is up (identity for ACRONYM).
    pub up: Rotation3<f64>,
    pub grasps: Vec<Pose>,
    /// `grasps/qualities/flex/object_in_gripper`, when present.
    pub labels: Option<Vec<bool>>,
}

impl ObjectSource {
    /// A grasp pose given in the object file's frame, in the simulation's.
    pub fn pose_in_simulation(&self, pose: &Pose) -> Pose {
        nalgebra::Isometry3::from_parts(nalgebra::Translation3::identity(), self.up.into()) * pose
    }
}

/// A file's extension, lower-cased.
pub fn extension(file: &Path) -> Option<String> {
    file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}
