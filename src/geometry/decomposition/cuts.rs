//! Plane cuts: the mesh's surface cut by planes, recursively, each piece's part the exact convex
//! hull of its clipped triangles — until every part sticks out of the object by at most a
//! tolerance, or the part budget is spent. The tolerance bounds a part's excess p95 and the
//! farthest of its samples: a small region can stick out far (a bottle's neck inside the cone of
//! its shoulders) where fingers grasp it, and p95 over the whole part does not see it.
//!
//! Why it covers the object: a piece is the surface inside a convex cell (the cuts that made it),
//! and the object's solid inside that cell is bounded by that surface and by the cut faces, whose
//! rims are the clipped triangles' new edges. The hull of the piece's points holds that boundary,
//! so it holds the solid (a hull that drops points is refused): no part ever misses surface, and
//! the parts only add excess.
//!
//! Each step cuts the part that sticks out most (how many times its tolerance its excess is —
//! measured as the surface error measures it — times its hull's area), choosing among planes
//! across the piece's principal and coordinate axes the one whose halves stick out least.
//! Touching pieces that one part fits within the tolerance are then merged, and the parts freed
//! go to the pieces still above it: fewer parts within the same tolerance, so cheaper MuJoCo
//! steps. It is CoACD's idea (Wei et al. 2022) without its tree search and remeshing, so it
//! costs seconds where CoACD takes minutes; its error and agreement against CoACD's are in
//! docs/geometry.md.
//!
//! A piece's samples are drawn from a seed of its own hull, so a piece measures the same whoever
//! measures it and when: the candidate cuts and merges are measured in parallel, on the threads
//! of the rayon pool the call runs in, and the parts do not depend on how many there are.

use anyhow::{Result, bail};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use parry3d_f64::math::Vector as PVector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::TriMeshFlags;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::geometry::mesh::{self, TriMesh};
use crate::geometry::surface_error::sample_triangles;
use crate::geometry::winding::WindingNumber;

/// Keys left out take their defaults.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct CutsParams {
    /// A part is cut again while its excess p95 is above this, mm.
    pub tolerance_mm: f64,
    /// … or while any of its samples sticks out more than this, mm.
    pub max_excess_mm: f64,
    pub max_hulls: u32,
}

impl Default for CutsParams {
    fn default() -> Self {
        CutsParams { tolerance_mm: 1.0, max_excess_mm: MAX_EXCESS_MM, max_hulls: 64 }
    }
}

impl CutsParams {
    pub fn check(&self, prefix: &str) -> Result<(), super::OutOfRange> {
        for (key, mm) in [("tolerance_mm", self.tolerance_mm), ("max_excess_mm", self.max_excess_mm)] {
            if !(mm.is_finite() && mm > 0.0) {
                return Err((format!("{prefix}{key}"), mm.to_string(), "must be a positive number of mm"));
            }
        }
        if self.max_hulls == 0 {
            return Err((format!("{prefix}max_hulls"), "0".into(), "must be at least 1"));
        }
        Ok(())
    }
}

/// The default bound on a part's farthest sample, mm (docs/geometry.md, "Bounded excess").
const MAX_EXCESS_MM: f64 = 3.0;
/// Points sampled on a candidate part's hull to measure its excess.
const SAMPLES_PER_PART: usize = 160;
/// Points this close to an open mesh (m) count as on it: their excess is their distance, inside
/// or not (a thousandth of the 1 mm tolerance).
const ON_SURFACE: f64 = 1e-6;
/// Faces whose centres are measured besides the samples, the widest first.
const WIDEST_FACES: usize = 16;
/// Cut positions along each axis, as fractions of the piece's extent.
const CUT_FRACTIONS: [f64; 3] = [0.3, 0.5, 0.7];
/// Prefixed to a hull's coordinates to seed its samples.
const SEED_TAG: &[u8] = b"mjgrasp-cuts-samples";
/// Smaller pieces are slivers of a cut along a face, not parts: 1 mm³.
const MIN_PART_VOLUME: f64 = 1e-9;
/// Rounds of cutting and merging; each after the first re-spends what the merges freed.
const MERGE_ROUNDS: usize = 4;
/// Parts' boxes this close count as touching, m.
const TOUCH_GAP: f64 = 1e-4;
/// How far outside a part's hull a point of its piece may lie, m.
const HOLD_SLACK: f64 = 1e-9;
/// Points tested together against a hull's plane, and the margin by which their box must clear
/// it, m: far above the rounding of a dot product of metres, far below `HOLD_SLACK`.
const CLUSTER_POINTS: usize = 16;
const BOX_ROUNDING: f64 = 1e-12;

type Triangle = [Vector3<f64>; 3];

/// A piece of the surface and its part.
struct Piece {
    triangles: Vec<Triangle>,
    hull: Vec<[f64; 3]>,
    /// The part's excess p95 and its farthest sample's, m.
    excess: f64,
    worst: f64,
    area: f64,
}

/// How far a part may stick out, m.
#[derive(Clone, Copy)]
struct Tolerance {
    p95: f64,
    worst: f64,
}

impl Tolerance {
    /// How many times its tolerance a piece's part sticks out, by its worse measure.
    fn overshoot(&self, piece: &Piece) -> f64 {
        (piece.excess / self.p95).max(piece.worst / self.worst)
    }

    fn fits(&self, piece: &Piece) -> bool {
        self.overshoot(piece) <= 1.0
    }

    /// What cutting a piece is worth: how far its part sticks out, over how much surface.
    fn badness(&self, piece: &Piece) -> f64 {
        self.overshoot(piece) * piece.area
    }
}

/// Measures a part's excess against the object as `surface_error` does, on fewer points: 0
/// inside the object, else the distance to its surface. Inside is judged by the surface's
/// pseudo-normals (Bærentzen and Aanæs 2005: free with the distance query) on a closed mesh, and
/// on an open one wherever its holes are too far to matter, else by the winding number.
///
/// Why the holes' distance decides: the winding number of an open mesh is that of the mesh with
/// its holes closed (0 or 1, the side the pseudo-normals tell) less the solid angle of each hole
/// over 4π, and a hole spans less solid angle than a sphere holding its rim. So where the holes'
/// spheres together span less than a quarter of a winding number, both tests say the same. On the
/// GraspGen example (20 000 triangles, 111 open edges) a winding query costs ~800 tree nodes, and
/// asking it for every sample made nine tenths of the decomposition's time.
struct Judge {
    winding: Option<WindingNumber>,
    surface: parry3d_f64::shape::TriMesh,
    /// The spheres (centre, radius) holding each connected run of edges that are open or not
    /// used once each way (holes' rims, seams between triangles wound opposite ways, fins).
    holes: Vec<(Vector3<f64>, f64)>,
}

/// Where the holes may move the winding number by this much, it is asked (the margin the mass
/// integral also keeps from ½).
const HOLE_MARGIN: f64 = 0.25;

impl Judge {
    fn new(mesh: &TriMesh) -> Result<Judge> {
        let vertices = mesh.vertices.iter().map(|v| PVector::new(v[0], v[1], v[2])).collect();
        // Pseudo-normals need outward triangles: a mesh wound inwards has a negative volume.
        let inwards = mesh.signed_volume() < 0.0;
        let triangles = mesh.triangles.iter().map(|&[a, b, c]| if inwards { [a, c, b] } else { [a, b, c] }).collect();
        let flags = TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES;
        let Ok(surface) = parry3d_f64::shape::TriMesh::with_flags(vertices, triangles, flags) else {
            bail!("the mesh cannot be indexed for distance queries");
        };
        let winding = (!mesh.is_watertight()).then(|| WindingNumber::new(mesh));
        let holes = if winding.is_some() { hole_spheres(surface.vertices(), surface.indices()) } else { Vec::new() };
        Ok(Judge { winding, surface, holes })
    }

    /// At most how far the holes move the winding number at `p` from its closed mesh's 0 or 1:
    /// the sum over the holes of the solid angle of their spheres, over 4π (1 inside one).
    fn holes_share(&self, p: &Vector3<f64>) -> f64 {
        self.holes
            .iter()
            .map(|(centre, radius)| {
                let distance = (p - centre).norm();
                if distance <= *radius { 1.0 } else { (1.0 - (1.0 - (radius / distance).powi(2)).sqrt()) / 2.0 }
            })
            .sum()
    }

    fn piece(&self, triangles: Vec<Triangle>) -> Option<Piece> {
        let points = distinct_points(&triangles);
        let hull = TriMesh::convex_hull(&points);
        let faces: Vec<(usize, Triangle)> = hull.triangles.iter().map(|t| (0, t.map(|i| Vector3::from(hull.vertices[i as usize])))).collect();
        let areas: Vec<f64> = faces.iter().map(|(_, f)| triangle_area(f)).collect();
        let area: f64 = areas.iter().sum();
        // A flat piece (a cut along a face of the mesh) makes no solid part.
        if faces.len() < 4 || hull.signed_volume().abs() < MIN_PART_VOLUME {
            return None;
        }
        // Nearly coplanar points can lead the hull to drop some, and its part would miss surface.
        if !holds(&hull, &points) {
            return None;
        }
        let mut excess: Vec<f64> =
            sample_triangles(&faces, SAMPLES_PER_PART, &mut samples_rng(&hull.vertices)).iter().map(|(_, p)| self.excess_at(p)).collect();
        excess.sort_by(f64::total_cmp);
        let p95 = excess[(0.95 * excess.len() as f64).ceil() as usize - 1];
        let worst = self.widest_faces_excess(&faces, &areas).max(excess[excess.len() - 1]);
        Some(Piece { triangles, hull: hull.vertices, excess: p95, worst, area })
    }

    /// The farthest excess at the centres of the hull's widest faces. A part that spans a
    /// concavity (a neck inside its shoulders' cone) sticks out most across its widest faces,
    /// where a few random samples may all miss the spot: these points do not depend on luck.
    fn widest_faces_excess(&self, faces: &[(usize, Triangle)], areas: &[f64]) -> f64 {
        let mut faces: Vec<(f64, &Triangle)> = areas.iter().copied().zip(faces.iter().map(|(_, f)| f)).collect();
        if faces.len() > WIDEST_FACES {
            faces.select_nth_unstable_by(WIDEST_FACES, |a, b| b.0.total_cmp(&a.0));
        }
        faces.iter().take(WIDEST_FACES).map(|(_, [a, b, c])| self.excess_at(&((a + b + c) / 3.0))).fold(0.0, f64::max)
    }

    /// How far `p` lies outside the solid, m (0 inside), inside judged as [`Judge`] says. Where the
    /// winding number is asked, a point within [`ON_SURFACE`] of the surface is not asked: its
    /// excess is that small whichever side it is on, and there the winding number, near ½, is
    /// costliest.
    fn excess_at(&self, p: &Vector3<f64>) -> f64 {
        let point = PVector::new(p.x, p.y, p.z);
        let projection = self.surface.project_local_point(point, false);
        let distance = (point - projection.point).length();
        let inside = match &self.winding {
            Some(winding) if self.holes_share(p) >= HOLE_MARGIN => distance > ON_SURFACE && winding.at(p) >= 0.5,
            _ => projection.is_inside,
        };
        if inside { 0.0 } else { distance }
    }
}

/// The spheres holding each connected run of the edges that are not used exactly once each
/// way: centred on the run's bounding box, through its farthest vertex.
fn hole_spheres(vertices: &[PVector], triangles: &[[u32; 3]]) -> Vec<(Vector3<f64>, f64)> {
    let mut uses: std::collections::BTreeMap<(u32, u32), (u32, u32)> = std::collections::BTreeMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let entry = uses.entry((a.min(b), a.max(b))).or_default();
            if a < b { entry.0 += 1 } else { entry.1 += 1 }
        }
    }
    // Union-find over the vertices of the edges that are not (1, 1).
    let mut parent: std::collections::BTreeMap<u32, u32> = std::collections::BTreeMap::new();
    fn root(parent: &mut std::collections::BTreeMap<u32, u32>, v: u32) -> u32 {
        let up = *parent.entry(v).or_insert(v);
        if up == v {
            v
        } else {
            let top = root(parent, up);
            parent.insert(v, top);
            top
        }
    }
    for (&(a, b), _) in uses.iter().filter(|(_, uses)| **uses != (1, 1)) {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent.insert(ra.max(rb), ra.min(rb));
    }
    let mut runs: std::collections::BTreeMap<u32, Vec<Vector3<f64>>> = std::collections::BTreeMap::new();
    for v in parent.keys().copied().collect::<Vec<_>>() {
        let p = vertices[v as usize];
        runs.entry(root(&mut parent, v)).or_default().push(Vector3::new(p.x, p.y, p.z));
    }
    runs.into_values()
        .map(|points| {
            let (lo, hi) = points.iter().fold((points[0], points[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
            let centre = (lo + hi) / 2.0;
            (centre, points.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max))
        })
        .collect()
}

/// The triangles' corners, each once, in a fixed order. Most corners are shared by several
/// triangles, so they are first kept once by their bits (in the order they come, which keeps the
/// sort's choice among points equal but for a zero's sign): sorting a large piece's corners was a
/// fifth of decomposing a 20 000-triangle mesh.
fn distinct_points(triangles: &[Triangle]) -> Vec<[f64; 3]> {
    let mut seen = std::collections::HashSet::with_capacity(triangles.len() * 2);
    let mut points: Vec<[f64; 3]> = triangles.iter().flatten().map(|v| [v.x, v.y, v.z]).filter(|p| seen.insert(p.map(f64::to_bits))).collect();
    points.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    points.dedup();
    points
}

/// What a part is stored as, to be built again by its hull (MuJoCo, the surface error): its
/// hull's vertices, or all its piece's points where parry's hull of those vertices folds over
/// (nearly coplanar ones) and drops some — the piece's points made the hull that held them.
fn stored_part(piece: Piece) -> Vec<[f64; 3]> {
    if holds(&TriMesh::convex_hull(&piece.hull), &piece.hull) { piece.hull } else { distinct_points(&piece.triangles) }
}

/// The random source of a hull's samples, seeded by its vertices.
fn samples_rng(hull: &[[f64; 3]]) -> ChaCha8Rng {
    let mut hasher = Sha256::new();
    hasher.update(SEED_TAG);
    for c in hull.iter().flatten() {
        hasher.update(c.to_le_bytes());
    }
    ChaCha8Rng::from_seed(hasher.finalize().into())
}

/// The parts of `mesh`, each a point list whose convex hull is the part.
pub fn decompose(mesh: &TriMesh, params: &CutsParams) -> Result<Vec<Vec<[f64; 3]>>> {
    let judge = Judge::new(mesh)?;
    let triangles: Vec<Triangle> = mesh.triangles.iter().map(|t| t.map(|i| Vector3::from(mesh.vertices[i as usize]))).collect();
    let Some(whole) = judge.piece(triangles) else { bail!("the mesh has no solid hull") };
    let tolerance = Tolerance { p95: params.tolerance_mm * 1e-3, worst: params.max_excess_mm * 1e-3 };
    let mut pieces = vec![whole];
    // Cutting leaves neighbours that one part would fit as well; merging them frees budget for
    // the pieces still above tolerance, until no merge frees any.
    for _ in 0..MERGE_ROUNDS {
        pieces = cut(pieces, &judge, tolerance, params.max_hulls as usize);
        let count = pieces.len();
        pieces = merge(pieces, &judge, tolerance);
        if pieces.len() == count || pieces.iter().all(|p| tolerance.fits(p)) {
            break;
        }
    }
    Ok(pieces.into_iter().map(stored_part).collect())
}

/// Cuts the piece that sticks out most, again and again, until every piece is within
/// `tolerance` or there are `budget` pieces.
fn cut(mut pending: Vec<Piece>, judge: &Judge, tolerance: Tolerance, budget: usize) -> Vec<Piece> {
    let mut done = Vec::new();
    while let Some(worst) = pending.iter().enumerate().max_by(|a, b| tolerance.badness(a.1).total_cmp(&tolerance.badness(b.1))).map(|(k, _)| k) {
        let piece = pending.swap_remove(worst);
        if tolerance.fits(&piece) || done.len() + pending.len() + 2 > budget {
            done.push(piece);
            continue;
        }
        match best_cut(&piece, judge, tolerance) {
            Some(halves) => pending.extend(halves),
            None => done.push(piece),
        }
    }
    done
}

/// Joins pairs of touching pieces whose joint part is within `tolerance`, the closest-fitting
/// pair first, until no pair is.
fn merge(pieces: Vec<Piece>, judge: &Judge, tolerance: Tolerance) -> Vec<Piece> {
    let mut live: Vec<Option<(Piece, Bounds)>> = pieces
        .into_iter()
        .map(|p| {
            let b = Bounds::of(&p.hull);
            Some((p, b))
        })
        .collect();
    // Joint parts of touching pairs within tolerance, by index; a pair that fails stays failed.
    let mut joints: Vec<(usize, usize, Piece)> = Vec::new();
    for j in 0..live.len() {
        joints.extend(joints_with(&live, j, judge, tolerance));
    }
    while let Some(best) = joints.iter().enumerate().min_by(|a, b| tolerance.overshoot(&a.1.2).total_cmp(&tolerance.overshoot(&b.1.2))).map(|(k, _)| k) {
        let (i, j, joint) = joints.swap_remove(best);
        live[i] = None;
        live[j] = None;
        joints.retain(|&(a, b, _)| a != i && a != j && b != i && b != j);
        let bounds = Bounds::of(&joint.hull);
        live.push(Some((joint, bounds)));
        joints.extend(joints_with(&live, live.len() - 1, judge, tolerance));
    }
    live.into_iter().flatten().map(|(p, _)| p).collect()
}

/// The joint parts within tolerance of piece `j` with each live piece before it that it touches.
fn joints_with(live: &[Option<(Piece, Bounds)>], j: usize, judge: &Judge, tolerance: Tolerance) -> Vec<(usize, usize, Piece)> {
    let Some((b, b_bounds)) = &live[j] else { return Vec::new() };
    live[..j]
        .par_iter()
        .enumerate()
        .filter_map(|(i, entry)| {
            let (a, _) = entry.as_ref().filter(|(_, a_bounds)| a_bounds.touches(b_bounds))?;
            let triangles = a.triangles.iter().chain(&b.triangles).copied().collect();
            judge.piece(triangles).filter(|p| tolerance.fits(p)).map(|joint| (i, j, joint))
        })
        .collect()
}

/// Whether every point lies inside the hull, to `HOLD_SLACK`. Every face with a normal counts,
/// slivers too: where parry's hull of nearly coplanar points folds over and drops points, the
/// slivers are the faces that show it (skipping those below 1e-18 m², as the surface error does,
/// let parts through that miss 4–6 mm of two calibration objects).
///
/// It is the costliest test of a piece, so the points go in clusters of neighbours: a plane that
/// a cluster's box lies inside of by more than rounding holds all its points, with the same
/// answer as testing each of them.
fn holds(hull: &TriMesh, points: &[[f64; 3]]) -> bool {
    let planes = hull.face_planes(f64::MIN_POSITIVE);
    let inside = |p: &[f64; 3], (n, d): &(Vector3<f64>, f64)| n.dot(&Vector3::from(*p)) - d <= HOLD_SLACK;
    let mut clustered = points.to_vec();
    cluster(&mut clustered);
    clustered.chunks(CLUSTER_POINTS).all(|cluster| {
        let Bounds { lo, hi } = Bounds::of(cluster);
        let (centre, half) = ((hi + lo) / 2.0, (hi - lo) / 2.0);
        planes.iter().all(|plane @ (n, d)| n.dot(&centre) + n.abs().dot(&half) - d <= HOLD_SLACK - BOX_ROUNDING || cluster.iter().all(|p| inside(p, plane)))
    })
}

/// Orders `points` so that each run of `CLUSTER_POINTS` is a cluster of neighbours, halving them
/// across their widest extent at a whole number of runs.
fn cluster(points: &mut [[f64; 3]]) {
    let runs = points.len().div_ceil(CLUSTER_POINTS);
    if runs < 2 {
        return;
    }
    let (lo, hi) = mesh::bounds(points);
    let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
    let middle = runs / 2 * CLUSTER_POINTS;
    points.select_nth_unstable_by(middle, |a, b| a[axis].total_cmp(&b[axis]));
    let (below, above) = points.split_at_mut(middle);
    cluster(below);
    cluster(above);
}

/// A part's axis-aligned bounding box, m.
struct Bounds {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl Bounds {
    fn of(points: &[[f64; 3]]) -> Bounds {
        let (lo, hi) = mesh::bounds(points);
        Bounds { lo: lo.into(), hi: hi.into() }
    }

    /// Overlapping or apart by at most `TOUCH_GAP`: pieces of one cut share its plane.
    fn touches(&self, other: &Bounds) -> bool {
        (0..3).all(|k| self.lo[k] <= other.hi[k] + TOUCH_GAP && other.lo[k] <= self.hi[k] + TOUCH_GAP)
    }
}

/// The two pieces of the candidate cut whose parts stick out least in all (overshoot × area).
fn best_cut(piece: &Piece, judge: &Judge, tolerance: Tolerance) -> Option<[Piece; 2]> {
    let planes: Vec<(Vector3<f64>, f64)> = cut_axes(&piece.triangles)
        .into_iter()
        .flat_map(|axis| {
            let (lo, hi) =
                piece.triangles.iter().flatten().map(|v| v.dot(&axis)).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(d), hi.max(d)));
            CUT_FRACTIONS.map(|fraction| (axis, lo + fraction * (hi - lo)))
        })
        .collect();
    let halves: Vec<Option<[Piece; 2]>> = planes
        .par_iter()
        .map(|(axis, offset)| {
            let (below, above) = clip(&piece.triangles, axis, *offset);
            Some([judge.piece(below)?, judge.piece(above)?])
        })
        .collect();
    // The first of the cheapest, in the planes' order.
    let mut best: Option<(f64, [Piece; 2])> = None;
    for [below, above] in halves.into_iter().flatten() {
        let cost = tolerance.badness(&below) + tolerance.badness(&above);
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((cost, [below, above]));
        }
    }
    best.map(|(_, halves)| halves)
}

/// The piece's principal axes (of its vertices' spread) and the coordinate axes.
fn cut_axes(triangles: &[Triangle]) -> Vec<Vector3<f64>> {
    let n = (triangles.len() * 3) as f64;
    let mean = triangles.iter().flatten().sum::<Vector3<f64>>() / n;
    let spread = triangles.iter().flatten().fold(Matrix3::zeros(), |m, v| m + (v - mean) * (v - mean).transpose()) / n;
    let principal = SymmetricEigen::new(spread).eigenvectors;
    let mut axes: Vec<Vector3<f64>> = principal.column_iter().map(|c| c.normalize()).collect();
    axes.extend([Vector3::x(), Vector3::y(), Vector3::z()]);
    axes
}

/// The triangles' parts below and above the plane `axis · p = offset`; a triangle the plane
/// crosses is cut along it, and both sides get the cut's points.
fn clip(triangles: &[Triangle], axis: &Vector3<f64>, offset: f64) -> (Vec<Triangle>, Vec<Triangle>) {
    let (mut below, mut above) = (Vec::new(), Vec::new());
    for t in triangles {
        let d = t.map(|v| v.dot(axis) - offset);
        let (on_or_below, on_or_above) = (d.iter().all(|&x| x <= 0.0), d.iter().all(|&x| x >= 0.0));
        if on_or_below || on_or_above {
            // A triangle in the plane bounds both sides.
            if on_or_below {
                below.push(*t);
            }
            if on_or_above {
                above.push(*t);
            }
        } else {
            fan(&polygon_side(t, &d, -1.0), &mut below);
            fan(&polygon_side(t, &d, 1.0), &mut above);
        }
    }
    (below, above)
}

/// The polygon of triangle `t` on the side where `sign · d ≥ 0`.
fn polygon_side(t: &Triangle, d: &[f64; 3], sign: f64) -> Vec<Vector3<f64>> {
    let mut polygon = Vec::with_capacity(4);
    for i in 0..3 {
        let j = (i + 1) % 3;
        let (di, dj) = (sign * d[i], sign * d[j]);
        if di >= 0.0 {
            polygon.push(t[i]);
        }
        if (di > 0.0 && dj < 0.0) || (di < 0.0 && dj > 0.0) {
            polygon.push(crossing(t[i], d[i], t[j], d[j]));
        }
    }
    polygon
}

/// Where the edge a–b meets the plane, computed from the lexicographically smaller end so that
/// both triangles sharing the edge get the same point, to the bit.
fn crossing(a: Vector3<f64>, da: f64, b: Vector3<f64>, db: f64) -> Vector3<f64> {
    let ((a, da), (b, db)) = if a.as_slice() <= b.as_slice() { ((a, da), (b, db)) } else { ((b, db), (a, da)) };
    a + (b - a) * (da / (da - db))
}

fn fan(polygon: &[Vector3<f64>], out: &mut Vec<Triangle>) {
    for k in 1..polygon.len().saturating_sub(1) {
        out.push([polygon[0], polygon[k], polygon[k + 1]]);
    }
}

fn triangle_area([a, b, c]: &Triangle) -> f64 {
    (b - a).cross(&(c - a)).norm() / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::shapes;
    use crate::geometry::surface_error::surface_error;

    #[test]
    fn an_open_meshs_inside_is_the_winding_numbers_whether_pseudo_normals_or_the_winding_number_judge_it() {
        use rand::{Rng, SeedableRng};
        // A vessel with one wall triangle (8 cm tall) missing and one without its bottom: on both,
        // pseudo-normals judge the points farther from the hole than 1.15 times its sphere's
        // radius (three quarters of these), the winding number the others.
        let wall_hole = {
            let mut mesh = shapes::vessel(0.05, 0.07, 0.08, 0.006);
            mesh.triangles.remove(mesh.triangles.len() / 3);
            mesh
        };
        let no_bottom = {
            let mut mesh = shapes::vessel(0.05, 0.07, 0.08, 0.006);
            mesh.triangles.retain(|t| t.iter().any(|&i| mesh.vertices[i as usize][2] > 1e-9));
            mesh
        };
        for mesh in [wall_hole, no_bottom] {
            let judge = Judge::new(&mesh).unwrap();
            let winding = judge.winding.as_ref().expect("the mesh is open");
            let (lo, hi) = mesh.bounds();
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let (mut by_pseudo_normals, mut checked) = (0, 0);
            for _ in 0..3000 {
                let p = Vector3::from([0, 1, 2].map(|i| lo[i] + rng.random::<f64>() * (hi[i] - lo[i])));
                by_pseudo_normals += (judge.holes_share(&p) < HOLE_MARGIN) as usize;
                let exact = winding.exact_at(&p);
                if (exact - 0.5).abs() < 0.01 {
                    continue;
                }
                checked += 1;
                let distance = judge.surface.distance_to_local_point(PVector::new(p.x, p.y, p.z), false);
                let expected = if exact >= 0.5 { 0.0 } else { distance };
                assert!((judge.excess_at(&p) - expected).abs() < 1e-12, "{p:?}: winding {exact}, excess {} against {expected}", judge.excess_at(&p));
            }
            assert!(checked > 2500);
            let share = by_pseudo_normals as f64 / 3000.0;
            assert!((0.5..0.95).contains(&share), "{share} of the points judged by pseudo-normals: both ways are tried");
        }
        // Where they differ: above a box without its lid, the walls' pseudo-normals say inside
        // (behind the walls' outward normals), the winding number outside (below ½).
        let mut lidless = shapes::box_mesh(0.1, 0.1, 0.1);
        lidless.triangles.retain(|t| !t.iter().all(|&i| lidless.vertices[i as usize][2] > 0.099));
        let judge = Judge::new(&lidless).unwrap();
        for height in [0.102, 0.105, 0.11, 0.12] {
            let p = Vector3::new(0.0, 0.0, height);
            assert!(judge.winding.as_ref().unwrap().exact_at(&p) < 0.5);
            assert!(judge.surface.project_local_point(PVector::new(p.x, p.y, p.z), false).is_inside, "the pseudo-normals' answer");
            assert!(judge.excess_at(&p) > 0.04, "{height}: {}", judge.excess_at(&p));
        }
    }

    #[test]
    fn a_convex_mesh_is_one_exact_part() {
        let cube = shapes::box_mesh(0.04, 0.05, 0.06);
        let parts = decompose(&cube, &CutsParams::default()).unwrap();
        assert_eq!(parts.len(), 1);
        let error = surface_error(&cube, &parts);
        assert!(error.excess.max_mm < 1e-6 && error.missing.max_mm < 1e-6, "{error:?}");
    }

    #[test]
    fn a_mug_is_cut_until_its_parts_hug_it_and_none_misses_surface() {
        let mug = shapes::mug(0.04, 0.1, 0.004);
        let whole = surface_error(&mug, std::slice::from_ref(&mug.vertices));
        let parts = decompose(&mug, &CutsParams::default()).unwrap();
        let error = surface_error(&mug, &parts);
        assert!(whole.excess.p95_mm > 10.0, "the mug's hull fills its cavity: {whole:?}");
        assert!(error.excess.p95_mm < 1.5 && parts.len() <= 64, "{} parts, {error:?}", parts.len());
        assert!(error.missing.max_mm < 1e-6, "every part holds the solid it was cut from: {error:?}");
    }

    #[test]
    fn a_bottles_neck_is_cut_out_of_its_shoulders_cone() {
        // As calibration bottle 1578: a punted base, a domed shoulder and a narrow neck, where a
        // part whose p95 passes can hold the neck inside a cone 11 mm wider than it.
        let profile = [(0.0, 0.012), (0.055, 0.0), (0.064, 0.004), (0.064, 0.2), (0.055, 0.235), (0.035, 0.255), (0.015, 0.262), (0.015, 0.33), (0.0, 0.33)];
        let bottle = shapes::revolve(&profile);
        let unbounded = CutsParams { max_excess_mm: 1e3, ..CutsParams::default() };
        let [loose, bounded] = [unbounded, CutsParams::default()].map(|params| surface_error(&bottle, &decompose(&bottle, &params).unwrap()));
        assert!(loose.excess.max_mm > 8.0, "without the bound, a part sticks out far: {loose:?}");
        assert!(bounded.excess.max_mm < 4.0 && bounded.excess.p95_mm < loose.excess.p95_mm, "{bounded:?} against {loose:?}");
    }

    #[test]
    fn pieces_that_one_part_fits_as_well_are_merged_into_it() {
        let cube = shapes::box_mesh(0.04, 0.05, 0.06);
        let judge = Judge::new(&cube).unwrap();
        let triangles: Vec<Triangle> = cube.triangles.iter().map(|t| t.map(|i| Vector3::from(cube.vertices[i as usize]))).collect();
        let (below, above) = clip(&triangles, &Vector3::x(), 0.0);
        let (left, right) = clip(&above, &Vector3::y(), 0.0);
        let pieces = [below, left, right].map(|t| judge.piece(t).unwrap()).into();
        let merged = merge(pieces, &judge, Tolerance { p95: 1e-3, worst: 3e-3 });
        assert_eq!(merged.len(), 1);
        assert!(merged[0].excess < 1e-9 && holds(&TriMesh::convex_hull(&merged[0].hull), &cube.vertices));
    }

    #[test]
    fn a_hull_holds_its_points_and_nothing_beyond_them() {
        let cube = shapes::box_mesh(0.04, 0.05, 0.06);
        let hull = TriMesh::convex_hull(&cube.vertices);
        assert!(holds(&hull, &cube.vertices));
        let beyond = [cube.vertices[0][0] * 1.05, cube.vertices[0][1], cube.vertices[0][2]];
        assert!(!holds(&hull, &[beyond]));
    }

    #[test]
    fn among_many_points_the_one_beyond_the_slack_is_found_and_one_within_it_passes() {
        // A bottle's vertices fill many clusters, whose boxes clear most planes.
        let bottle = shapes::bottle(0.04, 0.2, 0.012);
        let hull = TriMesh::convex_hull(&bottle.vertices);
        let mut points = bottle.vertices.clone();
        assert!(points.len() > 10 * CLUSTER_POINTS && holds(&hull, &points), "{} points", points.len());
        let radial = |[x, y, _]: &[f64; 3]| (x * x + y * y).sqrt();
        let [x, y, z] = *hull.vertices.iter().max_by(|a, b| radial(a).total_cmp(&radial(b))).unwrap();
        let radial = (x * x + y * y).sqrt();
        let pushed = |by: f64| [x * (1.0 + by / radial), y * (1.0 + by / radial), z];
        points.insert(points.len() / 2, pushed(0.5 * HOLD_SLACK));
        assert!(holds(&hull, &points), "within the slack");
        points.insert(points.len() / 3, pushed(3.0 * HOLD_SLACK));
        assert!(!holds(&hull, &points), "beyond it");
    }

    #[test]
    fn the_part_budget_holds_and_the_parts_repeat_exactly() {
        let mug = shapes::mug(0.04, 0.1, 0.004);
        let params = CutsParams { tolerance_mm: 0.01, max_excess_mm: 0.01, max_hulls: 12 };
        let parts = decompose(&mug, &params).unwrap();
        assert_eq!(parts.len(), 12);
        assert!(surface_error(&mug, &parts).missing.max_mm < 1e-6, "a tight budget leaves excess, never missing surface");
        assert_eq!(parts, decompose(&mug, &params).unwrap());
    }

    #[test]
    fn the_parts_do_not_depend_on_the_threads_that_measure_them() {
        let mug = shapes::mug(0.04, 0.1, 0.004);
        let on = |threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| decompose(&mug, &CutsParams::default()).unwrap());
        assert_eq!(on(1), on(3));
    }

    #[test]
    fn a_mesh_wound_inwards_is_cut_as_its_outward_twin() {
        let mug = shapes::mug(0.04, 0.1, 0.004);
        let inwards = TriMesh { triangles: mug.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(), ..mug.clone() };
        // Summed in another order, the principal axes differ in their last bits, and so may the cuts.
        let (out, inw) = [&mug, &inwards].map(|m| decompose(m, &CutsParams::default()).unwrap()).into();
        let (out_error, in_error) = (surface_error(&mug, &out), surface_error(&mug, &inw));
        assert!(inw.len() > 1 && (in_error.excess.p95_mm - out_error.excess.p95_mm).abs() < 0.3, "{in_error:?} against {out_error:?}");
    }
}
