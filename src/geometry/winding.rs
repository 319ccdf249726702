//! The generalized winding number of a triangle mesh (Jacobson, Kavan and Sorkine-Hornung 2013):
//! the solid angle the mesh subtends at a point, over 4π — 1 inside a closed mesh, 0 outside,
//! varying smoothly across the holes of an open one. Summed over a bounding-volume tree whose far
//! nodes count as dipoles (Barill et al. 2018), so a query costs O(log n). It decides "inside the
//! mesh" for the surface error and the mass of meshes that are not watertight.

use nalgebra::Vector3;

use crate::geometry::mesh::TriMesh;

/// The generalized winding number of a triangle mesh, over a bounding-volume tree whose far
/// nodes are taken as dipoles (their area-weighted normal at their area-weighted centre).
pub struct WindingNumber {
    triangles: Vec<[Vector3<f64>; 3]>,
    nodes: Vec<Node>,
}

struct Node {
    centre: Vector3<f64>,
    /// Σ area × unit normal of the node's triangles.
    normal: Vector3<f64>,
    radius: f64,
    /// Leaf: triangles[start..end]; inner: children at `start` and `end`.
    start: usize,
    end: usize,
    leaf: bool,
}

/// Nodes farther than this many radii are taken as dipoles.
const FAR: f64 = 3.0;
const LEAF_SIZE: usize = 8;

impl WindingNumber {
    pub fn new(mesh: &TriMesh) -> Self {
        let vertices: Vec<Vector3<f64>> = mesh.vertices.iter().map(|v| Vector3::from(*v)).collect();
        let mut tris: Vec<[Vector3<f64>; 3]> = mesh.triangles.iter().map(|t| t.map(|i| vertices[i as usize])).collect();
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
                total += r.dot(&node.normal) / distance.powi(3);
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
    /// Whether no triangle comes within `radius` of `p`. Judged by the tree's bounding spheres,
    /// so `false` may be a near miss; `true` is certain.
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
                return false;
            }
            stack.extend([node.start, node.end]);
        }
        true
    }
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
    let index = nodes.len();
    nodes.push(Node { centre, normal, radius, start, end, leaf: true });
    if end - start > LEAF_SIZE {
        let centroids: Vec<Vector3<f64>> = slice.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let (lo, hi) = centroids.iter().fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), c| (lo.inf(c), hi.sup(c)));
        let axis = (hi - lo).imax();
        tris[start..end].sort_by(|x, y| (x[0][axis] + x[1][axis] + x[2][axis]).total_cmp(&(y[0][axis] + y[1][axis] + y[2][axis])));
        let mid = start + (end - start) / 2;
        let left = build(tris, start, mid, nodes);
        let right = build(tris, mid, end, nodes);
        nodes[index] = Node { centre, normal, radius, start: left, end: right, leaf: false };
    }
    index
}

/// Signed solid angle of triangle `t` seen from `p` (Van Oosterom & Strackee 1983).
fn solid_angle(p: &Vector3<f64>, t: &[Vector3<f64>; 3]) -> f64 {
    let (a, b, c) = (t[0] - p, t[1] - p, t[2] - p);
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let det = a.dot(&b.cross(&c));
    let denominator = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
    2.0 * det.atan2(denominator)
}

#[cfg(test)]
mod tests {
    use super::*;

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
