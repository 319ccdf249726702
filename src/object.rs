//! An object made ready to simulate: mesh, hulls and mass properties, from an ACRONYM file.

use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::geometry::decomposition::{Decomposition, DecompositionParams};
use crate::geometry::mass::{ACRONYM_DENSITY, mesh_mass_properties};
use crate::geometry::pose::Pose;
use crate::inputs::acronym::{AcronymObject, MassProperties};
use crate::inputs::mesh::TriMesh;
use crate::scene::gripper::Gripper;
use crate::scene::{ObjectModel, scene_xml};
use crate::sim::protocol::Protocol;
use crate::sim::world::World;

pub struct PreparedObject {
    pub source: AcronymObject,
    pub mesh: TriMesh,
    pub hulls: Decomposition,
    pub mass: MassProperties,
    pub geometry: GeometryStats,
}

/// How well the hulls stand for the mesh; reported per object.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GeometryStats {
    pub hull_count: usize,
    pub mesh_volume: f64,
    /// Summed hull volume ÷ mesh volume (≥ 1: hulls over-cover concave parts and overlap).
    pub hull_volume_ratio: f64,
    /// Whether mass, COM and inertia came from the h5 (else from the mesh at density 150).
    pub mass_from_h5: bool,
}

impl PreparedObject {
    pub fn load(source: AcronymObject, params: &DecompositionParams, cache_dir: Option<&Path>) -> Result<Self> {
        let mesh = TriMesh::load(&source.mesh_path, source.scale)
            .with_context(|| format!("object {} (from {})", source.name, source.h5_path.display()))?;
        let (mesh_volume, mesh_mass) = mesh_mass_properties(&mesh, ACRONYM_DENSITY)
            .with_context(|| format!("{}: degenerate mesh", source.mesh_path.display()))?;
        let hulls = Decomposition::of_mesh(&mesh, params, cache_dir)
            .with_context(|| format!("{}: convex decomposition failed", source.mesh_path.display()))?;
        let mass_from_h5 = source.mass_properties.is_some();
        let mass = source.mass_properties.clone().unwrap_or(mesh_mass);
        let geometry = GeometryStats {
            hull_count: hulls.hulls.len(),
            mesh_volume,
            hull_volume_ratio: hulls.hull_volume() / mesh_volume,
            mass_from_h5,
        };
        Ok(Self { source, mesh, hulls, mass, geometry })
    }

    pub fn model<'a>(&'a self, visual_mesh_file: Option<&'a str>) -> ObjectModel<'a> {
        ObjectModel {
            name: &self.source.name,
            hulls: &self.hulls,
            mass: &self.mass,
            volume: self.geometry.mesh_volume,
            friction: self.source.friction,
            visual_mesh_file,
        }
    }

    /// Compiles the scene for `protocol` and `gripper` with the hand at the origin (trials move it).
    pub fn world(&self, protocol: &Protocol, gripper: &Gripper) -> Result<World> {
        let xml = scene_xml(&self.model(None), protocol, gripper, &Pose::identity());
        World::from_xml(&xml).with_context(|| format!("object {}", self.source.name))
    }
}
