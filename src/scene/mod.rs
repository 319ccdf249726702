//! What a scene is made of, for any engine: the object as the simulator sees it
//! ([`ObjectModel`]), the hand ([`gripper`]: a bundled model of `mjcf/`, a URDF one, or an MJCF
//! gripper with its interface), the names both sides share ([`names`]) and the engine-neutral
//! description other engines are built from ([`neutral`]). MuJoCo's scene is built from these
//! with its model editing, `engine::mujoco::scene`.

pub mod gripper;
pub mod names;
pub mod neutral;

use crate::geometry::decomposition::Decomposition;
use crate::geometry::mass::MassProperties;

/// The object as the simulator sees it.
pub struct ObjectModel<'a> {
    pub name: &'a str,
    pub hulls: &'a Decomposition,
    pub mass: &'a MassProperties,
    /// Mesh volume, m³ (for protocols that set the object's density).
    pub volume: f64,
    pub friction: f64,
    /// A visual mesh file to reference (exported scenes only); it never collides.
    pub visual_mesh_file: Option<&'a str>,
}
