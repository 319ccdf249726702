//! Where a grasp set puts the hand's closing region relative to the object: the check that
//! catches grasps in other units or another frame before anything is simulated, as the mesh's
//! extent check does for meshes (docs/formats.md, "Units and frames").
//!
//! A grasp's closing point is its frame's origin moved `closing_depth` along the approach axis
//! (+z): where the fingertips meet. Its distance to the object is 0 inside the mesh's bounding
//! box (a cavity or a rim is within reach), else the distance to the nearest surface point. A
//! grasp is *far* when that distance exceeds the hand's full opening: no finger could touch the
//! object without moving the hand.

use nalgebra::{Point3, Vector3};
use parry3d_f64::query::PointQuery;
use serde::{Deserialize, Serialize};

use crate::geometry::mesh::TriMesh;
use crate::geometry::pose::Pose;

/// A median distance beyond this, m, and the set is refused: no real source comes near it (the
/// farthest, random poses around the object, have medians of 0.12–0.16 m), while a set in
/// millimetres puts the hand tens of metres away (docs/formats.md, "Units and frames").
pub const MAX_MEDIAN_DISTANCE_M: f64 = 1.0;

/// More than this share of an object's grasps out of reach is said (and recorded) as a warning:
/// a poor grasp set, or one in a frame offset from the gripper's. Real good sources stay below
/// 0.07; random poses reach 0.75–0.88.
pub const WARN_FAR_SHARE: f64 = 0.5;

/// How an object's grasps sit relative to it (recorded per object in summary.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Grasps looked at: every grasp of the object's set.
    pub grasps: usize,
    /// Of them, farther from the object than the hand opens.
    pub far: usize,
    /// Median distance from a grasp's closing point to the object, m.
    pub median_distance_m: f64,
    /// The hand's full opening the distances are held against, m.
    pub reach_m: f64,
    /// Said when most grasps are out of reach (the set was still evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warning: Option<String>,
}

impl Placement {
    /// How far from the object `poses` (in the mesh's frame) put the closing point.
    pub fn of(mesh: &TriMesh, poses: &[Pose], closing_depth: f64, reach: f64) -> Option<Placement> {
        let surface = Surface::new(mesh)?;
        let mut distances: Vec<f64> = poses.iter().map(|p| surface.distance(&closing_point(p, closing_depth))).collect();
        if distances.is_empty() {
            return None;
        }
        let far = distances.iter().filter(|d| **d > reach).count();
        distances.sort_by(f64::total_cmp);
        let mut placement = Placement { grasps: poses.len(), far, median_distance_m: distances[distances.len() / 2], reach_m: reach, warning: None };
        if placement.far_share() > WARN_FAR_SHARE && !placement.implausible() {
            placement.warning = Some(format!(
                "{} of {} grasps put the fingertips farther from the object than the hand opens ({:.0} mm; median {:.3} m): a poor grasp \
                 set, or grasps in another frame or convention (--convention)?",
                placement.far,
                placement.grasps,
                1000.0 * reach,
                placement.median_distance_m
            ));
        }
        Some(placement)
    }

    pub fn far_share(&self) -> f64 {
        self.far as f64 / self.grasps as f64
    }

    /// Whether the set as a whole is nowhere near the object: it cannot be what was meant.
    pub fn implausible(&self) -> bool {
        self.median_distance_m > MAX_MEDIAN_DISTANCE_M
    }
}

/// The likely cause of an implausible set: the usual unit factors are tried on the translations
/// and, of those that bring most grasps within reach, the one that leaves the fewest out is named (the larger factor on a tie:
/// centimetres scaled as millimetres would land near the object's centre too).
pub fn likely_cause(mesh: &TriMesh, poses: &[Pose], closing_depth: f64, reach: f64) -> String {
    let mut best: Option<(f64, &str, f64)> = None;
    for (factor, unit) in [(0.0254, "inches"), (0.01, "centimetres"), (0.001, "millimetres")] {
        let scaled: Vec<Pose> = poses.iter().map(|p| Pose::from_parts((p.translation.vector * factor).into(), p.rotation)).collect();
        let Some(placement) = Placement::of(mesh, &scaled, closing_depth, reach) else { continue };
        if placement.far_share() <= WARN_FAR_SHARE && best.is_none_or(|b| placement.far_share() < b.2) {
            best = Some((factor, unit, placement.far_share()));
        }
    }
    match best {
        Some((factor, unit, _)) => format!("are the grasp translations in {unit}? scaled by {factor} they would reach the object"),
        None => "is the grasp file in another frame, or for another object?".into(),
    }
}

fn closing_point(pose: &Pose, closing_depth: f64) -> Point3<f64> {
    pose * Point3::from(Vector3::new(0.0, 0.0, closing_depth))
}

/// The mesh's surface and bounding box.
struct Surface {
    mesh: parry3d_f64::shape::TriMesh,
    low: Vector3<f64>,
    high: Vector3<f64>,
}

impl Surface {
    fn new(mesh: &TriMesh) -> Option<Surface> {
        let vertices = mesh.vertices.iter().map(|v| parry3d_f64::math::Vector::new(v[0], v[1], v[2])).collect();
        let parry = parry3d_f64::shape::TriMesh::new(vertices, mesh.triangles.clone()).ok()?;
        let (low, high) = mesh.bounds();
        Some(Surface { mesh: parry, low: Vector3::from(low), high: Vector3::from(high) })
    }

    fn distance(&self, p: &Point3<f64>) -> f64 {
        let inside_box = (0..3).all(|i| p[i] >= self.low[i] && p[i] <= self.high[i]);
        if inside_box { 0.0 } else { self.mesh.distance_to_local_point(parry3d_f64::math::Vector::new(p.x, p.y, p.z), false) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// A 4 cm cube at the origin.
    fn cube() -> TriMesh {
        let h = 0.02;
        let vertices = (0..8).map(|i| [if i & 1 == 0 { -h } else { h }, if i & 2 == 0 { -h } else { h }, if i & 4 == 0 { -h } else { h }]).collect();
        let triangles =
            vec![[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]];
        TriMesh { vertices, triangles }
    }

    /// Top-down grasps whose fingertips meet at the cube's centre, shifted by `offset`.
    fn grasps(offset: [f64; 3], n: usize) -> Vec<Pose> {
        let down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        (0..n).map(|i| Pose::from_parts(Translation3::new(offset[0] + 0.001 * i as f64, offset[1], offset[2] + 0.1), down)).collect()
    }

    #[test]
    fn grasps_on_the_object_are_near_and_millimetres_are_named() {
        let (depth, reach) = (0.1, 0.08);
        let good = Placement::of(&cube(), &grasps([0.0; 3], 10), depth, reach).unwrap();
        assert_eq!((good.far, good.median_distance_m), (0, 0.0));
        let beside = Placement::of(&cube(), &grasps([0.05, 0.0, 0.0], 10), depth, reach).unwrap();
        assert!(beside.far == 0 && (beside.median_distance_m - 0.035).abs() < 1e-9, "{beside:?}");
        let mm: Vec<Pose> = grasps([0.01, 0.0, 0.0], 10).iter().map(|p| Pose::from_parts((p.translation.vector * 1000.0).into(), p.rotation)).collect();
        let placement = Placement::of(&cube(), &mm, depth, reach).unwrap();
        assert!(placement.implausible() && placement.median_distance_m > 10.0, "{placement:?}");
        assert!(likely_cause(&cube(), &mm, depth, reach).contains("in millimetres?"));
        let centimetres: Vec<Pose> = mm.iter().map(|p| Pose::from_parts((p.translation.vector * 0.1).into(), p.rotation)).collect();
        assert!(likely_cause(&cube(), &centimetres, depth, reach).contains("in centimetres?"));
        let out_of_reach = Placement::of(&cube(), &grasps([0.3, 0.0, 0.0], 10), depth, reach).unwrap();
        assert!(!out_of_reach.implausible() && out_of_reach.warning.as_deref().is_some_and(|w| w.contains("10 of 10 grasps")), "{out_of_reach:?}");
        // Approaching away from the object, 3 m above it: no unit brings the fingertips near.
        let elsewhere: Vec<Pose> = (0..10).map(|i| Pose::translation(0.001 * i as f64, 0.0, 3.0)).collect();
        assert!(Placement::of(&cube(), &elsewhere, depth, reach).unwrap().implausible());
        assert!(likely_cause(&cube(), &elsewhere, depth, reach).contains("another frame, or for another object"));
    }
}
