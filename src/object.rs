//! An object made ready to simulate: mesh, parts and mass properties, from its file.

use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::engine::{EngineKind, ObjectWorld};
use crate::geometry::cache::HullCache;
use crate::geometry::decomposition::{Candidate, Decomposer, Decomposition};
use crate::geometry::mass::MassProperties;
use crate::geometry::mass::{cached_winding_mass_properties, mesh_mass_properties};
use crate::geometry::mesh::TriMesh;
use crate::geometry::surface_error::SurfaceError;
use crate::inputs::source::ObjectSource;
use crate::protocol::Protocol;
use crate::scene::ObjectModel;
use crate::scene::gripper::Gripper;

pub struct PreparedObject {
    pub source: ObjectSource,
    /// In the simulation frame (scaled, turned up).
    pub mesh: TriMesh,
    pub hulls: Decomposition,
    pub mass: MassProperties,
    pub geometry: GeometryStats,
    pub timings: LoadTimings,
}

/// What loading took beside reading (reported in `timings.jsonl`).
#[derive(Debug, Clone, Copy)]
pub struct LoadTimings {
    pub decomposition_seconds: f64,
    pub decomposition_cached: bool,
}

/// Where an object's mass properties came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassOrigin {
    /// All of mass, COM and inertia given by the object's file (ACRONYM's `object/*`, a spec).
    #[default]
    File,
    /// Integrated over the closed mesh (the file's mass or density; its COM or inertia if given).
    Mesh,
    /// The mesh is not watertight: integrated over the volume its winding number encloses.
    WindingNumber,
}

/// How well the parts stand for the mesh, and where the mass came from; reported per object.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GeometryStats {
    pub hull_count: usize,
    pub mesh_volume: f64,
    /// Summed part volume ÷ mesh volume (≥ 1: parts over-cover concave regions and overlap).
    pub hull_volume_ratio: f64,
    #[serde(default)]
    pub mass_source: MassOrigin,
    /// The object's mass, kg (absent before 0.3).
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Its bounding box in the simulation frame, m (absent before 0.3).
    #[serde(default)]
    pub extents_m: Option<[f64; 3]>,
    /// The backend that made the parts (`auto` chooses per object): vhacd, coacd or given.
    #[serde(default)]
    pub parts_from: String,
    /// `auto`: the backends it measured and their excess p95, mm (absent before 0.3.1).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub auto_tried: Vec<Candidate>,
    /// How far the parts are from the mesh surface, both ways, mm (absent before 0.2).
    #[serde(default)]
    pub surface_error: Option<SurfaceError>,
    /// SHA-256 of the convex parts' vertices (16 hex digits): two runs simulated the same
    /// geometry exactly when their hashes match (absent before 0.12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts_hash: Option<String>,
}

impl PreparedObject {
    pub fn load(source: ObjectSource, decomposer: &Decomposer) -> Result<Self> {
        let mut mesh = TriMesh::load(&source.mesh_path, source.scale).with_context(|| format!("object {} (from {})", source.name, source.file.display()))?;
        for v in &mut mesh.vertices {
            *v = (source.up * nalgebra::Vector3::from(*v)).into();
        }
        let extents_m = holdable_extents(&mesh, &source)?;
        let (mesh_volume, mass, mass_source) = mass_properties(&source, &mesh, &decomposer.cache)?;
        let started = Instant::now();
        let decomposed = decomposer.parts(&mesh, &source.name).with_context(|| format!("{}: convex decomposition failed", source.mesh_path.display()))?;
        let (parts, decomposition_cached) = (decomposed.parts, decomposed.cached);
        let hulls = parts.hulls;
        let timings = LoadTimings { decomposition_seconds: started.elapsed().as_secs_f64(), decomposition_cached };
        let geometry = GeometryStats {
            hull_count: hulls.hulls.len(),
            mesh_volume,
            hull_volume_ratio: hulls.hull_volume() / mesh_volume,
            mass_source,
            mass_kg: Some(mass.mass),
            extents_m: Some(extents_m),
            parts_from: decomposed.backend.into(),
            auto_tried: decomposed.tried,
            surface_error: Some(parts.error),
            parts_hash: Some(hulls.content_hash()),
        };
        Ok(Self { source, mesh, hulls, mass, geometry, timings })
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

    /// The scene for `protocol`, `gripper` and `engine` (crate::engine::ObjectWorld::build).
    pub fn world(&self, protocol: &Protocol, gripper: &Gripper, engine: EngineKind) -> Result<ObjectWorld> {
        ObjectWorld::build(&self.model(None), protocol, gripper, engine).with_context(|| format!("object {}", self.source.name))
    }
}

/// The largest side an object may have, m: ten times the widest bundled stroke and more. A mesh
/// beyond it is almost always in other units (a 100 mm cube written as 100 units is 100 m).
pub const MAX_EXTENT: f64 = 5.0;

/// The bounding box's sides, refused when no hand could hold an object that large, with the
/// likely cause.
fn holdable_extents(mesh: &TriMesh, source: &ObjectSource) -> Result<[f64; 3]> {
    let (lo, hi) = mesh.bounds();
    let extents = [0, 1, 2].map(|i| hi[i] - lo[i]);
    let largest = extents.iter().copied().fold(0.0, f64::max);
    if largest > MAX_EXTENT {
        let hint = if largest >= 100.0 {
            "is the mesh in millimetres? give the object a scale of 0.001"
        } else if largest > 10.0 {
            "is the mesh in millimetres, centimetres or inches? give the object a scale of 0.001, 0.01 or 0.0254"
        } else {
            "is the mesh in centimetres or inches? give the object a scale of 0.01 or 0.0254"
        };
        anyhow::bail!(
            "{}: the object measures {:.3} × {:.3} × {:.3} m at scale {}, larger than any hand holds (at most {MAX_EXTENT} m): {hint} \
             (an object spec's \"scale\")",
            source.mesh_path.display(),
            extents[0],
            extents[1],
            extents[2],
            source.scale
        );
    }
    Ok(extents)
}

/// The mesh's volume and the object's mass properties: what the file gives, the rest from the
/// mesh — by signed tetrahedra when it is closed; over its winding number, with a warning, when not
/// (that integral is kept in `cache`).
fn mass_properties(source: &ObjectSource, mesh: &TriMesh, cache: &HullCache) -> Result<(f64, MassProperties, MassOrigin)> {
    let degenerate = || format!("{}: degenerate mesh", source.mesh_path.display());
    let watertight = mesh.is_watertight();
    let (volume, unit) = if watertight {
        mesh_mass_properties(mesh, 1.0).with_context(degenerate)?
    } else {
        cached_winding_mass_properties(mesh, cache, &source.name).with_context(degenerate)?
    };
    if let Some(given) = source.mass.complete() {
        return Ok((volume, given, MassOrigin::File));
    }
    if !watertight {
        eprintln!(
            "mjgrasp: warning: {}: the mesh is not watertight ({} open edges); its mass properties are integrated over the \
             volume its winding number encloses ({:.3e} m³; docs/formats.md)",
            source.mesh_path.display(),
            mesh.open_edges(),
            volume
        );
    }
    let density = source.mass.mass.map_or_else(|| source.mass.density.expect("a density when no mass"), |m| m / volume);
    let mass =
        MassProperties { mass: density * volume, com: source.mass.com.unwrap_or(unit.com), inertia: source.mass.inertia.unwrap_or(unit.inertia * density) };
    Ok((volume, mass, if watertight { MassOrigin::Mesh } else { MassOrigin::WindingNumber }))
}
