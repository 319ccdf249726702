//! Facets of the convex hull of points in six dimensions (wrench space), by incremental
//! beneath–beyond construction over simplicial facets. qhull would do this, but its Rust
//! binding generates bindings with libclang at build time, which this toolchain lacks.

use nalgebra::Vector6;

/// A hull facet as the half-space normal·x + offset ≤ 0 (normal unit, pointing out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet {
    pub normal: Vector6<f64>,
    pub offset: f64,
}

struct Simplex {
    vertices: [usize; 6],
    facet: Facet,
    /// Points above this facet that no other facet has claimed (Quickhull's outside set).
    outside: Vec<usize>,
}

impl Simplex {
    fn height(&self, point: &Vector6<f64>) -> f64 {
        self.facet.normal.dot(point) + self.facet.offset
    }
}

/// More facets than this means the input is pathological (the hull of 100 wrench points in
/// general position has a few thousand); stop rather than exhaust memory.
const MAX_FACETS: usize = 200_000;

/// The hull's facets, by Quickhull: each facet keeps the points above it, and the farthest of
/// them is added next, so points found inside are never looked at again. Points closer than a
/// relative tolerance to a facet's plane count as on it, so near-coplanar input (friction-cone
/// edges) neither fails nor creates slivers.
pub fn convex_hull(points: &[Vector6<f64>]) -> Result<Vec<Facet>, String> {
    let scale = points.iter().map(|p| p.amax()).fold(0.0, f64::max);
    let tolerance = 1e-9 * scale.max(f64::MIN_POSITIVE);
    let start = initial_simplex(points, tolerance)?;
    let interior = start.iter().map(|&i| points[i]).sum::<Vector6<f64>>() / 7.0;
    let mut simplices: Vec<Simplex> = (0..7)
        .map(|skip| {
            let mut vertices = [0; 6];
            let mut k = 0;
            for (j, &v) in start.iter().enumerate() {
                if j != skip {
                    vertices[k] = v;
                    k += 1;
                }
            }
            oriented(vertices, points, &interior)
        })
        .collect();
    let others: Vec<usize> = (0..points.len()).filter(|p| !start.contains(p)).collect();
    assign(&others, &mut simplices, points, tolerance);
    while let Some(claimed) = simplices.iter().position(|s| !s.outside.is_empty()) {
        let facet = &simplices[claimed];
        let apex = *facet.outside.iter().max_by(|&&a, &&b| facet.height(&points[a]).total_cmp(&facet.height(&points[b]))).expect("non-empty");
        let visible: Vec<bool> = simplices.iter().map(|s| s.height(&points[apex]) > tolerance).collect();
        let horizon = horizon_ridges(&simplices, &visible);
        // Remove the visible facets in place (from the back, so indices stay valid).
        let mut orphans = Vec::new();
        for i in (0..simplices.len()).rev().filter(|&i| visible[i]) {
            orphans.extend(simplices.swap_remove(i).outside.into_iter().filter(|&q| q != apex));
        }
        let first_new = simplices.len();
        for ridge in horizon {
            let mut vertices = [apex; 6];
            vertices[..5].copy_from_slice(&ridge);
            simplices.push(oriented(vertices, points, &interior));
        }
        assign(&orphans, &mut simplices[first_new..], points, tolerance);
        if simplices.len() > MAX_FACETS {
            return Err(format!("hull of {} points exceeds {MAX_FACETS} facets", points.len()));
        }
    }
    Ok(simplices.into_iter().map(|s| s.facet).collect())
}

/// Gives each point to the first facet it lies above; points above none are inside.
fn assign(candidates: &[usize], simplices: &mut [Simplex], points: &[Vector6<f64>], tolerance: f64) {
    for &q in candidates {
        if let Some(s) = simplices.iter_mut().find(|s| s.height(&points[q]) > tolerance) {
            s.outside.push(q);
        }
    }
}

/// Ridges (five vertices) of the visible facets that border a facet which is not visible: those
/// that only one visible facet has (sorted, so facets are made in a fixed order).
fn horizon_ridges(simplices: &[Simplex], visible: &[bool]) -> Vec<[usize; 5]> {
    let mut ridges: Vec<[usize; 5]> =
        simplices.iter().zip(visible).filter(|(_, v)| **v).flat_map(|(s, _)| (0..6).map(move |skip| ridge(&s.vertices, skip))).collect();
    ridges.sort_unstable();
    let mut horizon = Vec::new();
    let mut i = 0;
    while i < ridges.len() {
        let run = ridges[i..].iter().take_while(|r| **r == ridges[i]).count();
        if run == 1 {
            horizon.push(ridges[i]);
        }
        i += run;
    }
    horizon
}

fn ridge(vertices: &[usize; 6], skip: usize) -> [usize; 5] {
    let mut r = [0; 5];
    let mut k = 0;
    for (j, &v) in vertices.iter().enumerate() {
        if j != skip {
            r[k] = v;
            k += 1;
        }
    }
    r.sort_unstable();
    r
}

/// The facet through six points, its normal turned away from `interior`.
fn oriented(vertices: [usize; 6], points: &[Vector6<f64>], interior: &Vector6<f64>) -> Simplex {
    let origin = points[vertices[0]];
    let mut edges = [[0.0; 6]; 5];
    for (row, &v) in edges.iter_mut().zip(&vertices[1..]) {
        let d = points[v] - origin;
        row.copy_from_slice(d.as_slice());
    }
    let normal = null_vector(edges).normalize();
    let mut facet = Facet { normal, offset: -normal.dot(&origin) };
    if facet.normal.dot(interior) + facet.offset > 0.0 {
        facet = Facet { normal: -facet.normal, offset: -facet.offset };
    }
    Simplex { vertices, facet, outside: Vec::new() }
}

/// A vector orthogonal to the five rows: Gaussian elimination with full pivoting leaves one
/// column free; set it to 1 and substitute back.
fn null_vector(mut a: [[f64; 6]; 5]) -> Vector6<f64> {
    let mut columns = [0, 1, 2, 3, 4, 5];
    for k in 0..5 {
        let (mut best, mut row, mut col) = (-1.0, k, k);
        for (r, line) in a.iter().enumerate().skip(k) {
            for (c, &column) in columns.iter().enumerate().skip(k) {
                if line[column].abs() > best {
                    (best, row, col) = (line[column].abs(), r, c);
                }
            }
        }
        a.swap(k, row);
        columns.swap(k, col);
        let pivot = a[k][columns[k]];
        if pivot == 0.0 {
            continue;
        }
        for r in k + 1..5 {
            let factor = a[r][columns[k]] / pivot;
            for &c in &columns[k..] {
                a[r][c] -= factor * a[k][c];
            }
        }
    }
    let mut x = [0.0; 6];
    x[columns[5]] = 1.0;
    for k in (0..5).rev() {
        let pivot = a[k][columns[k]];
        if pivot == 0.0 {
            continue;
        }
        let sum: f64 = columns[k + 1..].iter().map(|&c| a[k][c] * x[c]).sum();
        x[columns[k]] = -sum / pivot;
    }
    Vector6::from(x)
}

/// Seven affinely independent points, each the farthest from the span of those before.
fn initial_simplex(points: &[Vector6<f64>], tolerance: f64) -> Result<[usize; 7], String> {
    if points.len() < 7 {
        return Err(format!("{} points cannot span six dimensions", points.len()));
    }
    let centroid = points.iter().sum::<Vector6<f64>>() / points.len() as f64;
    let first = farthest(points, |p| (p - centroid).norm());
    let mut chosen = vec![first];
    let mut basis: Vec<Vector6<f64>> = Vec::new();
    while chosen.len() < 7 {
        let residual = |p: &Vector6<f64>| {
            let mut r = p - points[first];
            for b in &basis {
                r -= b * b.dot(&r);
            }
            r
        };
        let next = farthest(points, |p| residual(p).norm());
        let r = residual(&points[next]);
        if r.norm() <= tolerance * 1e3 {
            return Err(format!("the points span only {} dimensions", basis.len()));
        }
        basis.push(r.normalize());
        chosen.push(next);
    }
    Ok(chosen.try_into().expect("seven points"))
}

fn farthest(points: &[Vector6<f64>], distance: impl Fn(&Vector6<f64>) -> f64) -> usize {
    (0..points.len()).max_by(|&a, &b| distance(&points[a]).total_cmp(&distance(&points[b]))).expect("points")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::closure::epsilon;

    #[test]
    fn cross_polytope_and_cube_have_their_known_inradius() {
        let cross: Vec<Vector6<f64>> = (0..12).map(|k| Vector6::ith(k % 6, if k < 6 { 1.0 } else { -1.0 })).collect();
        let facets = convex_hull(&cross).unwrap();
        assert_eq!(facets.len(), 64);
        assert!((epsilon(&facets) - 1.0 / 6f64.sqrt()).abs() < 1e-12);
        let cube: Vec<Vector6<f64>> = (0..64).map(|bits: usize| Vector6::from_fn(|i, _| if bits >> i & 1 == 1 { 1.0 } else { -1.0 })).collect();
        assert!((epsilon(&convex_hull(&cube).unwrap()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flat_point_sets_are_refused() {
        let flat: Vec<Vector6<f64>> = (0..20).map(|k| Vector6::new(k as f64, (k * k) as f64, 1.0, 0.0, 2.0, 0.0)).collect();
        assert!(convex_hull(&flat).unwrap_err().contains("span only"));
    }
}
