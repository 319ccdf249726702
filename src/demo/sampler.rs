//! A simple antipodal grasp sampler for the demo objects, for any bundled gripper: pick a surface
//! point, cast a ray through the object along its inward normal, keep pairs that fit the open
//! hand and whose normals lie within the friction cone of the closing line, place the pads on
//! them with a random approach direction, and drop hands whose open geometry overlaps the mesh.

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;

use crate::geometry::mesh::TriMesh;
use crate::geometry::pose::Pose;
use crate::scene::gripper::Gripper;

/// Half-angle of the accepted friction cone (μ ≈ 0.5).
const CONE: f64 = 0.45;
/// Grasp centres lie this band of the pads' height, from their bottom (0) to the fingertip (1):
/// on the Franka hand, whose pads span z 0.0946–0.1122, z 0.097–0.108.
const DEPTH_BAND: (f64, f64) = (0.14, 0.76);

/// The grasp-centre depths along the approach axis for `boxes` of an open hand opening `stroke`
/// per finger: the band of the boxes whose face is at the stroke (pads and tips).
fn depths(boxes: &[([f64; 3], [f64; 3])], stroke: f64) -> (f64, f64) {
    let pads = boxes.iter().filter(|(c, h)| (c[0] - h[0] - stroke).abs() < 1e-9);
    let (low, high) = pads.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (c, h)| (lo.min(c[2] - h[2]), hi.max(c[2] + h[2])));
    (low + DEPTH_BAND.0 * (high - low), low + DEPTH_BAND.1 * (high - low))
}

/// Up to `count` grasps of `mesh` for a bundled `gripper` (its open geometry and stroke).
pub fn sample_grasps(mesh: &TriMesh, count: usize, gripper: &Gripper, rng: &mut impl Rng) -> Vec<Pose> {
    let boxes = gripper.open_hand_boxes();
    let open_width = gripper.stroke();
    let depth = depths(&boxes, open_width);
    let areas: Vec<f64> = mesh.triangles.iter().map(|t| normal_and_area(mesh, t).1).collect();
    let total: f64 = areas.iter().sum();
    let mut grasps = Vec::with_capacity(count);
    for _ in 0..count * 200 {
        if grasps.len() == count {
            break;
        }
        let tri = pick_weighted(&areas, total, rng);
        let (normal, _) = normal_and_area(mesh, &mesh.triangles[tri]);
        let p = point_in_triangle(mesh, tri, rng);
        let Some((q, exit_normal)) = exit_point(mesh, &(p - normal * 1e-6), &(-normal)) else { continue };
        let width = (q - p).norm();
        if width > 2.0 * open_width - 0.004 || width < 0.002 {
            continue;
        }
        let axis = (q - p) / width;
        if normal.dot(&-axis).acos() > CONE || exit_normal.dot(&axis).acos() > CONE {
            continue;
        }
        let pose = hand_pose((p + q) / 2.0, axis, rng.random_range(0.0..std::f64::consts::TAU), rng.random_range(depth.0..depth.1));
        if !open_hand_overlaps(mesh, &pose, &boxes) {
            grasps.push(pose);
        }
    }
    grasps
}

/// Hand pose with fingers closing along `axis` through `centre`, approach turned by `spin`.
fn hand_pose(centre: Vector3<f64>, axis: Vector3<f64>, spin: f64, depth: f64) -> Pose {
    let helper = if axis.z.abs() < 0.9 { Vector3::z() } else { Vector3::x() };
    let start = axis.cross(&helper).normalize();
    let approach = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), spin) * start;
    let y = approach.cross(&axis);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[axis, y, approach]));
    let origin = centre - approach * depth;
    Pose::from_parts(Translation3::from(origin), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// Whether any mesh vertex or triangle centre lies inside the open hand's boxes.
fn open_hand_overlaps(mesh: &TriMesh, pose: &Pose, boxes: &[([f64; 3], [f64; 3])]) -> bool {
    let inverse = pose.inverse();
    let centres = mesh.triangles.iter().map(|t| {
        let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i as usize]));
        (a + b + c) / 3.0
    });
    mesh.vertices.iter().map(|v| Vector3::from(*v)).chain(centres).any(|v| {
        let local = inverse.transform_point(&v.into());
        boxes.iter().any(|(c, h)| (0..3).all(|i| (local[i] - c[i]).abs() < h[i]))
    })
}

fn normal_and_area(mesh: &TriMesh, t: &[u32; 3]) -> (Vector3<f64>, f64) {
    let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i as usize]));
    let n = (b - a).cross(&(c - a));
    let norm = n.norm();
    (if norm > 0.0 { n / norm } else { Vector3::z() }, 0.5 * norm)
}

fn pick_weighted(weights: &[f64], total: f64, rng: &mut impl Rng) -> usize {
    let mut x = rng.random_range(0.0..total);
    for (i, w) in weights.iter().enumerate() {
        if x < *w {
            return i;
        }
        x -= w;
    }
    weights.len() - 1
}

fn point_in_triangle(mesh: &TriMesh, tri: usize, rng: &mut impl Rng) -> Vector3<f64> {
    let [a, b, c] = mesh.triangles[tri].map(|i| Vector3::from(mesh.vertices[i as usize]));
    let (mut u, mut v): (f64, f64) = (rng.random(), rng.random());
    if u + v > 1.0 {
        (u, v) = (1.0 - u, 1.0 - v);
    }
    a + (b - a) * u + (c - a) * v
}

/// First crossing of the ray with the mesh (Möller–Trumbore): point and that triangle's normal.
fn exit_point(mesh: &TriMesh, origin: &Vector3<f64>, dir: &Vector3<f64>) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let mut best: Option<(f64, usize)> = None;
    for (i, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|k| Vector3::from(mesh.vertices[k as usize]));
        let (e1, e2) = (b - a, c - a);
        let h = dir.cross(&e2);
        let det = e1.dot(&h);
        if det.abs() < 1e-14 {
            continue;
        }
        let s = origin - a;
        let u = s.dot(&h) / det;
        let q = s.cross(&e1);
        let v = dir.dot(&q) / det;
        let t_hit = e2.dot(&q) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t_hit > 1e-5 && best.is_none_or(|(bt, _)| t_hit < bt) {
            best = Some((t_hit, i));
        }
    }
    best.map(|(t, i)| (origin + dir * t, normal_and_area(mesh, &mesh.triangles[i]).0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::shapes::box_mesh;
    use rand::SeedableRng;

    fn franka() -> Gripper {
        Gripper::Named(crate::scene::gripper::Named::Franka)
    }

    #[test]
    fn hand_boxes_come_from_the_mjcf_and_place_the_franka_grasps_on_its_pads() {
        let boxes = franka().open_hand_boxes();
        let (low, high) = depths(&boxes, 0.04);
        assert!((low - 0.097).abs() < 1e-4 && (high - 0.108).abs() < 1e-4, "{low} {high}");
        assert_eq!(boxes.len(), 10, "palm, palm bar, and pad, tip, tip back and body of each finger");
        assert!(boxes.contains(&([0.04715, 0.0, 0.1009], [0.00715, 0.0087, 0.0063])));
        let tip = boxes.iter().find(|(c, _)| c[0] == 0.045).expect("the left fingertip capsule");
        for (got, want) in tip.1.iter().zip([0.005, 0.0087, 0.005]) {
            assert!((got - want).abs() < 1e-12, "capsule bounding box {:?}", tip.1);
        }
    }

    #[test]
    fn box_grasps_close_across_the_box_without_overlap() {
        let mesh = box_mesh(0.05, 0.05, 0.1);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let grasps = sample_grasps(&mesh, 20, &franka(), &mut rng);
        assert_eq!(grasps.len(), 20);
        for g in &grasps {
            assert!(!open_hand_overlaps(&mesh, g, &franka().open_hand_boxes()));
            // Closing axis (hand x) is along a box face normal: ±x or ±y of the object.
            let x = g.rotation * Vector3::x();
            assert!(x.x.abs().max(x.y.abs()) > (CONE).cos() - 1e-9, "{x}");
        }
    }
}
