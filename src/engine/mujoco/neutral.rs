//! The neutral scene read from the compiled MuJoCo model of a scene, so that another engine gets
//! exactly the geometry MuJoCo collides: the object's parts after MuJoCo's hull (and
//! `maxhullvert`), the gripper's geoms after MJCF defaults and URDF conversion. What the model
//! holds and no other engine can take (a shape type, a joint that is not a slide) is refused
//! here, naming it.

use anyhow::{Result, bail};
use mujoco_rs::prelude::*;

use super::{FingerIds, World};
use crate::notice::plural;
use crate::scene::neutral::{Body, Finger, Inertial, LocalPose, NeutralScene, Shape, ShapeKind};

/// The scene of `world`'s compiled model.
pub fn neutral_scene(world: &World) -> Result<NeutralScene> {
    let model = &*world.model;
    let ids = &world.ids;
    let FingerIds::Slides(slides) = &ids.fingers else {
        bail!("{}", mechanism_lacks(model));
    };
    let body = |b: usize| read_body(model, b);
    let finger = |i: usize| -> Result<Finger> {
        let (b, j) = (slides.bodies[i], slides.joints[i]);
        if model.jnt_type()[j] != MjtJoint::mjJNT_SLIDE {
            bail!("finger joint {j} is not a slide joint: only slide fingers can be described for another engine");
        }
        if model.body_parentid()[b] as usize != ids.hand_body {
            bail!("finger body {b} does not hang from the hand body");
        }
        let dof = model.jnt_dofadr()[j] as usize;
        Ok(Finger {
            body: body(b)?,
            frame_at_reference: LocalPose { position: model.body_pos()[b], quaternion: model.body_quat()[b] },
            axis: model.jnt_axis()[j],
            reference: model.qpos0()[model.jnt_qposadr()[j] as usize],
            range: model.jnt_range()[j],
            damping: model.dof_damping()[dof],
        })
    };
    Ok(NeutralScene {
        timestep: model.opt().timestep,
        hand: body(ids.hand_body)?,
        fingers: [finger(0)?, finger(1)?],
        object: body(ids.object_body)?,
        tcp: world.layout.tcp.into(),
        object_radius: world.layout.object_radius,
    })
}

fn read_body(model: &MjModel, body: usize) -> Result<Body> {
    let inertial = Inertial {
        mass: model.body_mass()[body],
        frame: LocalPose { position: model.body_ipos()[body], quaternion: model.body_iquat()[body] },
        principal_inertia: model.body_inertia()[body],
    };
    let colliding = |g: usize| model.geom_contype()[g] != 0 || model.geom_conaffinity()[g] != 0;
    let shapes = (0..model.geom_bodyid().len())
        .filter(|&g| model.geom_bodyid()[g] as usize == body && colliding(g))
        .map(|g| read_shape(model, g))
        .collect::<Result<_>>()?;
    Ok(Body { inertial, shapes })
}

fn read_shape(model: &MjModel, geom: usize) -> Result<Shape> {
    let name = model.id_to_name(MjtObjBase::mjOBJ_GEOM, geom).map_or_else(|| format!("geom{geom}"), str::to_string);
    let size = model.geom_size()[geom];
    let kind = match model.geom_type()[geom] {
        MjtGeomBase::mjGEOM_BOX => ShapeKind::Box { half_extents: size },
        MjtGeomBase::mjGEOM_SPHERE => ShapeKind::Sphere { radius: size[0] },
        MjtGeomBase::mjGEOM_CAPSULE => ShapeKind::Capsule { radius: size[0], half_length: size[1] },
        MjtGeomBase::mjGEOM_CYLINDER => ShapeKind::Cylinder { radius: size[0], half_length: size[1] },
        MjtGeomBase::mjGEOM_MESH => ShapeKind::ConvexHull { points: hull_points(model, model.geom_dataid()[geom] as usize) },
        other => {
            let kind = format!("{other:?}").trim_start_matches("mjGEOM_").to_lowercase();
            bail!("geom {name:?} is a {kind}, which the neutral scene (and so the rapier engine) cannot represent")
        }
    };
    Ok(Shape {
        name,
        kind,
        pose: LocalPose { position: model.geom_pos()[geom], quaternion: model.geom_quat()[geom] },
        friction: model.geom_friction()[geom][0],
    })
}

/// The vertices of a mesh's convex hull as MuJoCo collides it: its hull graph's vertices (after
/// `maxhullvert`), or all of the mesh's vertices when it has no graph.
fn hull_points(model: &MjModel, mesh: usize) -> Vec<[f64; 3]> {
    let (start, count) = (model.mesh_vertadr()[mesh] as usize, model.mesh_vertnum()[mesh] as usize);
    let vertices = &model.mesh_vert()[start..start + count];
    let as_f64 = |v: &[f32; 3]| v.map(f64::from);
    let graph_start = model.mesh_graphadr()[mesh];
    if graph_start < 0 {
        return vertices.iter().map(as_f64).collect();
    }
    // A hull graph: numvert, numface, vert_edgeadr[numvert], vert_globalid[numvert], …
    let graph = &model.mesh_graph()[graph_start as usize..];
    let hull_vertices = graph[0] as usize;
    graph[2 + hull_vertices..2 + 2 * hull_vertices].iter().map(|&id| as_f64(&vertices[id as usize])).collect()
}

/// What an MJCF gripper has that the neutral scene (two slide fingers on a free hand) lacks.
fn mechanism_lacks(model: &MjModel) -> String {
    let counts = model.ffi();
    let mut has = vec![format!("{} besides the hand's and the object's", plural(counts.njnt - 2, "joint"))];
    if counts.neq > 1 {
        has.push(format!("{} closing its linkage", plural(counts.neq - 1, "equality constraint")));
    }
    if counts.ntendon > 0 {
        has.push(plural(counts.ntendon, "tendon"));
    }
    format!(
        "an MJCF gripper cannot run on this engine: the engine-neutral scene has two fingers on slide joints, and this gripper has {} \
         (run it with --engine mujoco)",
        has.join(", ")
    )
}
