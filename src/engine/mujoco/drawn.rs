//! An attached MJCF gripper's bodies as replays draw them: each body's surface in its own frame,
//! read from the compiled model (its visual geoms where it has them, else its collision geoms;
//! meshes as MuJoCo compiled them, primitives by their boxes).

use nalgebra::Point3;

use super::{FingerIds, World};
use crate::geometry::mesh::TriMesh;
use crate::geometry::pose::{Pose, pose_from_mj};
use mujoco_rs::prelude::*;

/// One body of an MJCF gripper: its name and surface in the body frame.
pub struct DrawnBody {
    pub name: String,
    pub mesh: TriMesh,
}

impl World {
    /// The bodies of an attached MJCF gripper, in the order of
    /// [`super::MujocoEngine::hand_body_poses`]; empty for slide fingers.
    pub fn drawn_hand_bodies(&self) -> Vec<DrawnBody> {
        let FingerIds::Mechanism(m) = &self.ids.fingers else { return Vec::new() };
        let model = &*self.model;
        m.bodies
            .iter()
            .map(|&b| DrawnBody { name: model.id_to_name(MjtObjBase::mjOBJ_BODY, b).unwrap_or_default().to_string(), mesh: body_surface(model, b) })
            .collect()
    }
}

/// The surface of body `b`'s visual geoms (collision-free ones), or of its colliding geoms when
/// it has none.
fn body_surface(model: &MjModel, b: usize) -> TriMesh {
    let geoms: Vec<usize> = (0..model.ffi().ngeom as usize).filter(|&g| model.geom_bodyid()[g] as usize == b).collect();
    let visual = |g: &usize| model.geom_contype()[*g] == 0 && model.geom_conaffinity()[*g] == 0;
    let drawn: Vec<usize> = if geoms.iter().any(visual) { geoms.iter().copied().filter(visual).collect() } else { geoms };
    let mut surface = TriMesh { vertices: Vec::new(), triangles: Vec::new() };
    for g in drawn {
        if let Some(part) = geom_surface(model, g) {
            let placement = pose_from_mj(&model.geom_pos()[g], &model.geom_quat()[g]);
            append(&mut surface, &part, &placement);
        }
    }
    surface
}

/// A geom's surface in its own frame: a mesh as compiled, a primitive as its bounding box.
fn geom_surface(model: &MjModel, g: usize) -> Option<TriMesh> {
    let size = model.geom_size()[g];
    let half = match model.geom_type()[g] {
        MjtGeomBase::mjGEOM_MESH => return Some(compiled_mesh(model, model.geom_dataid()[g] as usize)),
        MjtGeomBase::mjGEOM_BOX | MjtGeomBase::mjGEOM_ELLIPSOID => size,
        MjtGeomBase::mjGEOM_SPHERE => [size[0]; 3],
        MjtGeomBase::mjGEOM_CAPSULE => [size[0], size[0], size[1] + size[0]],
        MjtGeomBase::mjGEOM_CYLINDER => [size[0], size[0], size[1]],
        _ => return None,
    };
    Some(TriMesh::boxes(&[([0.0; 3], half)]))
}

fn compiled_mesh(model: &MjModel, mesh: usize) -> TriMesh {
    let (v0, nv) = (model.mesh_vertadr()[mesh] as usize, model.mesh_vertnum()[mesh] as usize);
    let (f0, nf) = (model.mesh_faceadr()[mesh] as usize, model.mesh_facenum()[mesh] as usize);
    TriMesh {
        vertices: model.mesh_vert()[v0..v0 + nv].iter().map(|v| v.map(f64::from)).collect(),
        triangles: model.mesh_face()[f0..f0 + nf].iter().map(|f| f.map(|i| i as u32)).collect(),
    }
}

/// Adds `part`, placed by `placement`, to `surface`.
fn append(surface: &mut TriMesh, part: &TriMesh, placement: &Pose) {
    let offset = surface.vertices.len() as u32;
    surface.vertices.extend(part.vertices.iter().map(|v| {
        let p = placement * Point3::from(*v);
        [p.x, p.y, p.z]
    }));
    surface.triangles.extend(part.triangles.iter().map(|t| t.map(|i| i + offset)));
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    use super::*;

    #[test]
    fn a_placed_part_keeps_its_triangles_and_moves_its_vertices() {
        let mut surface = TriMesh::boxes(&[([0.0; 3], [0.01; 3])]);
        let part = TriMesh::boxes(&[([0.0; 3], [0.01; 3])]);
        let placement = Pose::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3));
        append(&mut surface, &part, &placement);
        assert_eq!(surface.triangles.len(), 2 * part.triangles.len());
        assert!(surface.triangles[part.triangles.len()..].iter().flatten().all(|&i| i as usize >= part.vertices.len()));
        let centre = surface.vertices[part.vertices.len()..].iter().fold([0.0; 3], |c, v| [c[0] + v[0], c[1] + v[1], c[2] + v[2]]);
        assert!((centre[0] / part.vertices.len() as f64 - 0.1).abs() < 1e-12);
    }
}
