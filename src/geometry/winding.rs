//! The generalized winding number of a triangle mesh (Jacobson, Kavan and Sorkine-Hornung 2013):
//! the solid angle the mesh subtends at a point, over 4π — 1 inside a closed mesh, 0 outside,
//! varying smoothly across the holes of an open one. Summed over a bounding-volume tree whose far
//! nodes count as their Taylor expansion to second order (Barill et al. 2018, "Fast Winding
//! Numbers for Soups and Clouds"), so a query costs O(log n). It decides "inside the mesh" for the
//! surface error, the decomposition and the mass of meshes that are not watertight.

use nalgebra::{Matrix3, Vector3};

use crate::geometry::mesh::{TriMesh, point_triangle_distance};

/// The generalized winding number of a triangle mesh, over a bounding-volume tree whose far
/// nodes are taken as their expansion about their area-weighted centre: the dipole (their
/// area-weighted normal) and its first correction (how the normals spread about the centre).
pub struct WindingNumber {
    triangles: Vec<[Vector3<f64>; 3]>,
    nodes: Vec<Node>,
}

struct Node {
    centre: Vector3<f64>,
    /// Σ area × unit normal of the node's triangles.
    normal: Vector3<f64>,
    /// Σ (area × unit normal) ⊗ (centroid − centre): the second-order term's moments.
    spread: Matrix3<f64>,
    radius: f64,
    /// Leaf: triangles[start..end]; inner: children at `start` and `end`.
    start: usize,
    end: usize,
    leaf: bool,
}

/// Nodes farther than this many radii are taken as their expansion (Barill et al.'s β; at 2 the
/// second-order expansion errs by about (1/2)³ of the node's share).
const FAR: f64 = 2.0;
const LEAF_SIZE: usize = 4;

impl WindingNumber {
    pub fn new(mesh: &TriMesh) -> Self {
        let vertices: Vec<Vector3<f64>> = mesh.vertices.iter().map(|v| Vector3::from(*v)).collect();
        let mut tris = split_long_triangles(mesh.triangles.iter().map(|t| t.map(|i| vertices[i as usize])).collect());
        let mut nodes = Vec::new();
        if !tris.is_empty() {
            let len = tris.len();
            build(&mut tris, 0, len, &mut nodes);
        }
        WindingNumber { triangles: tris, nodes }
    }

    /// Near 1 inside a closed mesh, 0 outside; in between across the holes of an open one.
    pub fn at(&self, p: &Vector3<f64>) -> f64 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let mut total = 0.0;
        let mut stack = vec![0usize];
        while let Some(k) = stack.pop() {
            let node = &self.nodes[k];
            let r = node.centre - p;
            let distance = r.norm();
            if distance > FAR * node.radius {
                total += far_field(node, &r, distance);
            } else if node.leaf {
                total += self.triangles[node.start..node.end].iter().map(|t| solid_angle(p, t)).sum::<f64>();
            } else {
                stack.extend([node.start, node.end]);
            }
        }
        total / (4.0 * std::f64::consts::PI)
    }
}

impl WindingNumber {
    /// The winding number summed over every triangle exactly, without the tree: the reference
    /// the tests hold [`WindingNumber::at`] to.
    #[cfg(test)]
    pub(crate) fn exact_at(&self, p: &Vector3<f64>) -> f64 {
        self.triangles.iter().map(|t| solid_angle_by(p, t, f64::atan2)).sum::<f64>() / (4.0 * std::f64::consts::PI)
    }

    /// Whether no triangle comes within `radius` of `p`: the tree's bounding spheres rule out
    /// the far ones and the leaves' triangles are measured.
    pub fn clear_of(&self, p: &Vector3<f64>, radius: f64) -> bool {
        if self.nodes.is_empty() {
            return true;
        }
        let mut stack = vec![0usize];
        while let Some(k) = stack.pop() {
            let node = &self.nodes[k];
            if (node.centre - p).norm() >= node.radius + radius {
                continue;
            }
            if node.leaf {
                if self.triangles[node.start..node.end].iter().any(|t| point_triangle_distance(p, *t) < radius) {
                    return false;
                }
                continue;
            }
            stack.extend([node.start, node.end]);
        }
        true
    }
}

/// A triangle's longest edge may be this many times the mesh's typical edge before it is split.
const LONGEST_EDGE: f64 = 2.0;

/// The triangles with every long one bisected (longest edge first) until no edge is longer than
/// [`LONGEST_EDGE`] typical edges, the typical edge being that of an equilateral triangle of the
/// mean area. Solid angles add over the halves exactly, so the winding number is unchanged; but
/// the slivers CAD exports fan across a face (on the GraspGen example a tenth of the triangles
/// are 4 to 55 times its median edge) give the tree's nodes bounding spheres as wide as the
/// object, and then no node is far from any query and every query visits most of the mesh.
fn split_long_triangles(triangles: Vec<[Vector3<f64>; 3]>) -> Vec<[Vector3<f64>; 3]> {
    if triangles.is_empty() {
        return triangles;
    }
    let area: f64 = triangles.iter().map(|[a, b, c]| (b - a).cross(&(c - a)).norm() / 2.0).sum();
    let typical_edge = (4.0 * area / triangles.len() as f64 / 3f64.sqrt()).sqrt();
    let longest = LONGEST_EDGE * typical_edge;
    if longest <= 0.0 {
        return triangles;
    }
    let mut split = Vec::with_capacity(triangles.len());
    let mut pending = triangles;
    pending.reverse();
    while let Some(t) = pending.pop() {
        let edges = [0, 1, 2].map(|k| (t[(k + 1) % 3] - t[k]).norm());
        let k = (0..3).max_by(|&x, &y| edges[x].total_cmp(&edges[y])).expect("three edges");
        if edges[k] <= longest {
            split.push(t);
            continue;
        }
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let middle = (a + b) / 2.0;
        pending.extend([[middle, b, c], [a, middle, c]]);
    }
    split
}

/// Builds the node for `tris[start..end]`, its children first; returns its index.
fn build(tris: &mut [[Vector3<f64>; 3]], start: usize, end: usize, nodes: &mut Vec<Node>) -> usize {
    let slice = &tris[start..end];
    let (mut area, mut weighted, mut normal) = (0.0, Vector3::zeros(), Vector3::zeros());
    for [a, b, c] in slice {
        let n = (b - a).cross(&(c - a)) / 2.0;
        area += n.norm();
        weighted += (a + b + c) / 3.0 * n.norm();
        normal += n;
    }
    let centre = if area > 0.0 { weighted / area } else { slice.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).sum::<Vector3<f64>>() / slice.len() as f64 };
    let radius = slice.iter().flatten().map(|v| (v - centre).norm()).fold(0.0, f64::max);
    // ∫ over a triangle of (x − centre) dA is its area times (centroid − centre), exactly.
    let spread = slice.iter().map(|[a, b, c]| (b - a).cross(&(c - a)) / 2.0 * ((a + b + c) / 3.0 - centre).transpose()).sum();
    let index = nodes.len();
    nodes.push(Node { centre, normal, spread, radius, start, end, leaf: true });
    if end - start > LEAF_SIZE {
        let centroids: Vec<Vector3<f64>> = slice.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let (lo, hi) = centroids.iter().fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), c| (lo.inf(c), hi.sup(c)));
        let axis = (hi - lo).imax();
        tris[start..end].sort_by(|x, y| (x[0][axis] + x[1][axis] + x[2][axis]).total_cmp(&(y[0][axis] + y[1][axis] + y[2][axis])));
        let mid = start + (end - start) / 2;
        let left = build(tris, start, mid, nodes);
        let right = build(tris, mid, end, nodes);
        nodes[index] = Node { centre, normal, spread, radius, start: left, end: right, leaf: false };
    }
    index
}

/// A far node's solid angle seen from the query at `centre − r`: Σ_t a_t n_t · K(x_t − p) with
/// K(r) = r/|r|³, expanded about the centre to second order, K(r + δ) ≈ K(r) + J(r) δ with the
/// symmetric J = I/|r|³ − 3 r rᵀ/|r|⁵, so the correction is tr(J · spread).
fn far_field(node: &Node, r: &Vector3<f64>, distance: f64) -> f64 {
    let inverse3 = distance.powi(-3);
    let dipole = r.dot(&node.normal) * inverse3;
    let correction = node.spread.trace() * inverse3 - 3.0 * r.dot(&(node.spread * r)) * inverse3 / (distance * distance);
    dipole + correction
}

/// Signed solid angle of triangle `t` seen from `p` (Van Oosterom & Strackee 1983).
fn solid_angle(p: &Vector3<f64>, t: &[Vector3<f64>; 3]) -> f64 {
    solid_angle_by(p, t, fast_atan2)
}

/// The same with the `atan2` given: the tests' exact reference takes the standard one.
#[inline(always)]
fn solid_angle_by(p: &Vector3<f64>, t: &[Vector3<f64>; 3], atan2: fn(f64, f64) -> f64) -> f64 {
    let (a, b, c) = (t[0] - p, t[1] - p, t[2] - p);
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let det = a.dot(&b.cross(&c));
    let denominator = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
    2.0 * atan2(det, denominator)
}

/// atan2 by range reduction to [0, 1] and the odd polynomial of Abramowitz and Stegun 4.4.49
/// (|error| ≤ 2e-8 rad): the queries near a surface spend most of their time in atan2, and over
/// the ~10³ triangles such a query measures this adds up to 10⁻⁵ of a winding number, a hundredth
/// of what the far nodes' expansion leaves.
fn fast_atan2(y: f64, x: f64) -> f64 {
    const COEFFICIENTS: [f64; 8] = [-0.3333314528, 0.1999355085, -0.1420889944, 0.1065626393, -0.0752896400, 0.0429096138, -0.0161657367, 0.0028662257];
    let (ax, ay) = (x.abs(), y.abs());
    let (small, large) = if ay > ax { (ax, ay) } else { (ay, ax) };
    if large == 0.0 {
        return 0.0;
    }
    let t = small / large;
    let t2 = t * t;
    let mut atan = t * (1.0 + t2 * COEFFICIENTS.iter().rev().fold(0.0, |sum, c| sum * t2 + c));
    if ay > ax {
        atan = std::f64::consts::FRAC_PI_2 - atan;
    }
    if x < 0.0 {
        atan = std::f64::consts::PI - atan;
    }
    if y < 0.0 { -atan } else { atan }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points spread over a box around `mesh` from a fixed seed.
    fn points_around(mesh: &TriMesh, count: usize) -> Vec<Vector3<f64>> {
        use rand::{Rng, SeedableRng};
        let (lo, hi) = mesh.bounds();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        (0..count).map(|_| Vector3::from([0, 1, 2].map(|i| lo[i] - 0.01 + rng.random::<f64>() * (hi[i] - lo[i] + 0.02)))).collect()
    }

    /// A 10 × 10 cm square plate, 2 cm thick, whose top is a fan of 200 slivers from one corner
    /// (as CAD exports a flat face), the fan's triangles as long as the plate.
    fn plate_with_a_fan() -> TriMesh {
        let mut mesh = crate::demo::shapes::box_mesh(0.1, 0.1, 0.02);
        // Replace the top (+z) face's two triangles by a fan around the corner (−x, −y).
        let top = 0.02;
        mesh.triangles.retain(|t| !t.iter().all(|&i| (mesh.vertices[i as usize][2] - top).abs() < 1e-12));
        let corner = mesh.vertices.len() as u32;
        mesh.vertices.push([-0.05, -0.05, top]);
        let rim: Vec<[f64; 3]> =
            (0..=100).map(|k| [-0.05 + 0.1 * k as f64 / 100.0, 0.05, top]).chain((0..100).rev().map(|k| [0.05, -0.05 + 0.1 * k as f64 / 100.0, top])).collect();
        let first = mesh.vertices.len() as u32;
        mesh.vertices.extend(&rim);
        for k in 0..rim.len() as u32 - 1 {
            mesh.triangles.push([corner, first + k + 1, first + k]);
        }
        mesh
    }

    #[test]
    fn the_tree_agrees_with_every_triangles_exact_solid_angle_on_open_and_sliver_meshes() {
        let mut open_bowl = crate::demo::shapes::vessel(0.05, 0.07, 0.025, 0.004);
        open_bowl.triangles = open_bowl.triangles.iter().enumerate().filter(|(i, _)| i % 7 != 3).map(|(_, t)| *t).collect();
        for mesh in [open_bowl, plate_with_a_fan()] {
            let w = WindingNumber::new(&mesh);
            let mut worst: f64 = 0.0;
            for p in points_around(&mesh, 2000) {
                let (fast, exact) = (w.at(&p), w.exact_at(&p));
                worst = worst.max((fast - exact).abs());
                if (exact - 0.5).abs() > 0.01 {
                    assert_eq!(fast >= 0.5, exact >= 0.5, "{p:?}: {fast} against {exact}");
                }
            }
            // The expansion errs most beside a flat face whose nodes are barely far (0.011 here,
            // beside the fan), and never across ½ but within a hundredth of it (checked above).
            assert!(worst < 2e-2, "{worst}");
        }
    }

    #[test]
    fn slivers_are_split_into_halves_that_keep_the_surface_and_the_winding_number() {
        let mesh = plate_with_a_fan();
        let w = WindingNumber::new(&mesh);
        assert!(w.triangles.len() > mesh.triangles.len(), "the fan's slivers are split");
        let area = |tris: &[[Vector3<f64>; 3]]| tris.iter().map(|[a, b, c]| (b - a).cross(&(c - a)).norm() / 2.0).sum::<f64>();
        let original: Vec<[Vector3<f64>; 3]> = mesh.triangles.iter().map(|t| t.map(|i| Vector3::from(mesh.vertices[i as usize]))).collect();
        assert!((area(&w.triangles) - area(&original)).abs() < 1e-12);
        let longest = |tris: &[[Vector3<f64>; 3]]| tris.iter().flat_map(|t| [0, 1, 2].map(|k| (t[(k + 1) % 3] - t[k]).norm())).fold(0.0, f64::max);
        assert!(longest(&original) > 0.1 && longest(&w.triangles) < 0.05, "{} → {}", longest(&original), longest(&w.triangles));
        let inside = Vector3::new(0.0, 0.0, 0.01);
        assert!((w.exact_at(&inside) - 1.0).abs() < 1e-9);
        // Without the split, every leaf of the fan would be as wide as the plate.
        let widest_leaf = w.nodes.iter().filter(|n| n.leaf).map(|n| n.radius).fold(0.0, f64::max);
        assert!(widest_leaf < 0.05, "{widest_leaf}");
    }

    #[test]
    fn the_fast_atan2_is_within_its_bound_of_the_exact_one_in_every_quadrant() {
        let mut worst: f64 = 0.0;
        for i in 0..4000 {
            let angle = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 4000.0 + 1e-4;
            for radius in [1e-9, 1.0, 1e6] {
                let (y, x) = (radius * angle.sin(), radius * angle.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 3e-8, "{worst}");
        assert_eq!(fast_atan2(0.0, 0.0), 0.0);
        assert!((fast_atan2(0.0, -1.0) - std::f64::consts::PI).abs() < 1e-12);
        assert!((fast_atan2(-1.0, 0.0) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn the_winding_number_is_one_inside_and_zero_outside_also_far_away() {
        // A cylinder of 48 segments: enough triangles for the tree to have far nodes.
        let mesh = crate::demo::shapes::cylinder(0.03, 0.12);
        let w = WindingNumber::new(&mesh);
        assert!(w.nodes.len() > 10);
        let centre = Vector3::new(0.0, 0.0, 0.06);
        // Exact would be 1; the far nodes' dipoles are first-order approximations.
        assert!((w.at(&centre) - 1.0).abs() < 1e-2, "{}", w.at(&centre));
        assert!(w.at(&Vector3::new(0.0295, 0.0, 0.06)) > 0.9);
        assert!(w.at(&Vector3::new(0.0305, 0.0, 0.06)) < 0.1);
        assert!(w.at(&Vector3::new(3.0, 1.0, 2.0)).abs() < 1e-3);
        assert!(!w.clear_of(&Vector3::new(0.0305, 0.0, 0.06), 0.01));
        assert!(w.clear_of(&Vector3::new(0.2, 0.0, 0.06), 0.05));
        assert!(w.clear_of(&Vector3::new(3.0, 1.0, 2.0), 1.0));
    }
}
