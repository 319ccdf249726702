//! How far an object's collision parts are from its surface, both ways, in millimetres
//! (docs/geometry.md):
//! - **excess**: points sampled on the parts' outer surface — the surface of their union: a
//!   point strictly inside another part lies on a face between parts and is dropped — that lie
//!   outside the mesh volume, measured to the mesh surface (0 for points inside the mesh);
//! - **missing**: points sampled on the mesh surface that lie outside every part, measured to
//!   the nearest part (0 for points inside a part).
//!
//! "Outside the mesh" is decided by the generalized winding number (Jacobson et al. 2013): the
//! solid angle the mesh subtends at the point over 4π, outside below ½. For a closed mesh it is
//! exactly the inside/outside of its volume; for an open one (holes, missing caps) it fills the
//! holes smoothly instead of letting one gap turn the whole mesh inside out. It is evaluated over
//! a bounding-volume tree with the far-field (dipole) approximation of Barill et al. 2018, so large
//! scans cost O(log n) per point. Sampling is area-weighted and seeded, so figures repeat; the
//! points are then measured in parallel, on the threads of the rayon pool the call runs in.

use nalgebra::Vector3;
use parry3d_f64::math::Vector as PVector;
use parry3d_f64::query::PointQuery;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geometry::mesh::TriMesh;
use crate::geometry::mesh::point_triangle_distance;
use crate::geometry::winding::WindingNumber;

/// Points sampled each way.
pub const SAMPLES: usize = 8192;
const SEED: u64 = 0x006d_6a67_7261_7370;
/// A point this far inside another part is not on the union's surface, m.
const INSIDE_TOLERANCE: f64 = 1e-7;

/// A distance distribution over the sampled points, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Distances {
    pub p50_mm: f64,
    pub p95_mm: f64,
    pub max_mm: f64,
    /// Share of the points farther than 1 mm.
    pub beyond_1mm: f64,
}

impl Distances {
    fn of(mut metres: Vec<f64>) -> Distances {
        if metres.is_empty() {
            return Distances { p50_mm: 0.0, p95_mm: 0.0, max_mm: 0.0, beyond_1mm: 0.0 };
        }
        metres.sort_by(f64::total_cmp);
        // Nearest rank: the smallest value with at least q of the points at or below it.
        let rank = |q: f64| metres[((q * metres.len() as f64).ceil() as usize).clamp(1, metres.len()) - 1] * 1e3;
        let beyond = metres.iter().filter(|&&d| d > 1e-3).count() as f64 / metres.len() as f64;
        Distances { p50_mm: rank(0.5), p95_mm: rank(0.95), max_mm: metres[metres.len() - 1] * 1e3, beyond_1mm: beyond }
    }
}

/// Both directions of the error, and what they were measured on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SurfaceError {
    pub excess: Distances,
    pub missing: Distances,
    /// Points sampled on each side (the excess side keeps those on the union's surface).
    pub samples: usize,
    /// Every mesh edge has exactly two triangles.
    pub watertight: bool,
}

/// A convex part: its hull's triangles and face planes.
struct Part {
    vertices: Vec<Vector3<f64>>,
    triangles: Vec<[u32; 3]>,
    /// Outward unit normal and offset: inside when n·p ≤ d everywhere.
    planes: Vec<(Vector3<f64>, f64)>,
    centre: Vector3<f64>,
    radius: f64,
}

impl Part {
    fn new(points: &[[f64; 3]]) -> Option<Part> {
        let hull = TriMesh::convex_hull(points);
        // Faces below 1e-18 m² (doubled) have normals too noisy to measure a distance by.
        let planes = hull.face_planes(1e-18);
        let TriMesh { vertices, triangles } = hull;
        let vertices: Vec<Vector3<f64>> = vertices.into_iter().map(Vector3::from).collect();
        if planes.len() < 4 {
            return None;
        }
        let centre = vertices.iter().sum::<Vector3<f64>>() / vertices.len() as f64;
        let radius = vertices.iter().map(|v| (v - centre).norm()).fold(0.0, f64::max);
        Some(Part { vertices, triangles, planes, centre, radius })
    }

    /// How far `p` lies outside the part's planes (≤ 0 inside).
    fn outside_by(&self, p: &Vector3<f64>) -> f64 {
        self.planes.iter().map(|(n, d)| n.dot(p) - d).fold(f64::NEG_INFINITY, f64::max)
    }

    /// Distance from an outside point to the part (its nearest boundary triangle).
    fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.triangles.iter().map(|t| point_triangle_distance(p, t.map(|i| self.vertices[i as usize]))).fold(f64::INFINITY, f64::min)
    }
}

/// Measures the error of `parts` (point lists whose convex hulls are the parts) against `mesh`.
pub fn surface_error(mesh: &TriMesh, parts: &[Vec<[f64; 3]>]) -> SurfaceError {
    let parts: Vec<Part> = parts.iter().filter_map(|p| Part::new(p)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let vertices: Vec<Vector3<f64>> = mesh.vertices.iter().map(|v| Vector3::from(*v)).collect();
    let winding = WindingNumber::new(mesh);
    let surface = parry_mesh(mesh);

    let part_faces: Vec<(usize, [Vector3<f64>; 3])> =
        parts.iter().enumerate().flat_map(|(k, p)| p.triangles.iter().map(move |t| (k, t.map(|i| p.vertices[i as usize])))).collect();
    let excess: Vec<f64> = sample_triangles(&part_faces, SAMPLES, &mut rng)
        .into_par_iter()
        .filter(|(k, p)| !parts.iter().enumerate().any(|(j, other)| j != *k && other.outside_by(p) < -INSIDE_TOLERANCE))
        .map(|(_, p)| match &surface {
            Some(s) if winding.at(&p) < 0.5 => s.distance_to_local_point(PVector::new(p.x, p.y, p.z), false),
            _ => 0.0,
        })
        .collect();

    let mesh_faces: Vec<(usize, [Vector3<f64>; 3])> = mesh.triangles.iter().map(|t| (0, t.map(|i| vertices[i as usize]))).collect();
    let missing: Vec<f64> = sample_triangles(&mesh_faces, SAMPLES, &mut rng).into_par_iter().map(|(_, p)| distance_to_parts(&parts, &p)).collect();
    SurfaceError { excess: Distances::of(excess), missing: Distances::of(missing), samples: SAMPLES, watertight: mesh.is_watertight() }
}

fn parry_mesh(mesh: &TriMesh) -> Option<parry3d_f64::shape::TriMesh> {
    let vertices = mesh.vertices.iter().map(|v| PVector::new(v[0], v[1], v[2])).collect();
    parry3d_f64::shape::TriMesh::new(vertices, mesh.triangles.clone()).ok()
}

/// 0 inside a part, else the distance to the nearest one.
fn distance_to_parts(parts: &[Part], p: &Vector3<f64>) -> f64 {
    if parts.iter().any(|part| part.outside_by(p) <= 0.0) {
        return 0.0;
    }
    let mut order: Vec<(f64, &Part)> = parts.iter().map(|part| ((p - part.centre).norm() - part.radius, part)).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    for (lower_bound, part) in order {
        if lower_bound >= best {
            break;
        }
        best = best.min(part.distance(p));
    }
    best
}

/// `n` points on the triangles, area-weighted, each with its triangle's tag.
pub(crate) fn sample_triangles(faces: &[(usize, [Vector3<f64>; 3])], n: usize, rng: &mut ChaCha8Rng) -> Vec<(usize, Vector3<f64>)> {
    let mut cumulative = Vec::with_capacity(faces.len());
    let mut total = 0.0;
    for (_, [a, b, c]) in faces {
        total += (b - a).cross(&(c - a)).norm() / 2.0;
        cumulative.push(total);
    }
    if total <= 0.0 {
        return Vec::new();
    }
    (0..n)
        .map(|_| {
            let pick = rng.random_range(0.0..total);
            let k = cumulative.partition_point(|&c| c <= pick).min(faces.len() - 1);
            let (tag, [a, b, c]) = faces[k];
            let (mut u, mut v): (f64, f64) = (rng.random(), rng.random());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            (tag, a + (b - a) * u + (c - a) * v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(lo: f64, hi: f64) -> TriMesh {
        TriMesh {
            vertices: corners([lo; 3], [hi; 3]),
            triangles: vec![[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]],
        }
    }

    fn corners(lo: [f64; 3], hi: [f64; 3]) -> Vec<[f64; 3]> {
        (0..8).map(|i| [0, 1, 2].map(|a| if i >> a & 1 == 0 { lo[a] } else { hi[a] })).collect()
    }

    #[test]
    fn parts_equal_to_the_mesh_have_no_error_and_shifted_parts_have_the_shift() {
        let mesh = cube(0.0, 0.04);
        let exact = surface_error(&mesh, &[corners([0.0; 3], [0.04; 3])]);
        assert!(exact.excess.max_mm < 1e-6 && exact.missing.max_mm < 1e-6, "{exact:?}");
        assert!(exact.watertight);
        // Two halves: the face between them is not outer surface, so no excess appears.
        let halves = [corners([0.0; 3], [0.02, 0.04, 0.04]), corners([0.02, 0.0, 0.0], [0.04; 3])];
        let split = surface_error(&mesh, &halves);
        assert!(split.excess.max_mm < 1e-6 && split.missing.max_mm < 1e-6, "{split:?}");
        // A part 2 mm too tall: its top lies 2 mm out (1/6 of its surface, more with the sides).
        let tall = surface_error(&mesh, &[corners([0.0; 3], [0.04, 0.04, 0.042])]);
        assert!((tall.excess.max_mm - 2.0).abs() < 1e-6, "{tall:?}");
        assert!(tall.excess.beyond_1mm > 0.12 && tall.excess.beyond_1mm < 0.25, "{tall:?}");
        assert!(tall.missing.max_mm < 1e-6);
        // A part 3 mm short: the mesh's top face is 3 mm from it.
        let short = surface_error(&mesh, &[corners([0.0; 3], [0.04, 0.04, 0.037])]);
        assert!((short.missing.max_mm - 3.0).abs() < 1e-6, "{short:?}");
        assert!(short.excess.max_mm < 1e-6);
    }

    #[test]
    fn an_open_mesh_is_not_watertight_and_still_measured() {
        let mut mesh = cube(0.0, 0.04);
        mesh.triangles.truncate(10);
        // A part 0.1 mm inside the cube: its side under the missing face counts as inside.
        let error = surface_error(&mesh, &[corners([0.0001; 3], [0.0399; 3])]);
        assert!(!error.watertight);
        assert!(error.excess.max_mm < 1e-6, "the winding number fills the missing face: {error:?}");
        assert!((error.missing.p50_mm - 0.1).abs() < 1e-6, "{error:?}");
    }
}
