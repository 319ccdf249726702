//! Facets of the convex hull of points in six dimensions (wrench space), by incremental
//! beneath–beyond construction over simplicial facets. qhull would do this, but its Rust
//! binding generates bindings with libclang at build time, which this toolchain lacks.

use std::collections::HashMap;

use nalgebra::{Matrix5, Vector6};

/// A hull facet as the half-space normal·x + offset ≤ 0 (normal unit, pointing out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet {
    pub normal: Vector6<f64>,
    pub offset: f64,
}

struct Simplex {
    vertices: [usize; 6],
    facet: Facet,
}

/// More facets than this means the input is pathological (the hull of 100 wrench points in
/// general position has a few thousand); stop rather than exhaust memory.
const MAX_FACETS: usize = 200_000;

/// The hull's facets. Points closer than a relative tolerance to a facet's plane count as on
/// it, so near-coplanar input (friction-cone edges) neither fails nor creates slivers.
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
    // Farthest points first: most later points then fall inside, and fewer facets are made
    // only to be replaced.
    let mut order: Vec<usize> = (0..points.len()).filter(|p| !start.contains(p)).collect();
    order.sort_by(|&a, &b| (points[b] - interior).norm().total_cmp(&(points[a] - interior).norm()));
    for p in order {
        let point = &points[p];
        let visible: Vec<bool> = simplices.iter().map(|s| s.facet.normal.dot(point) + s.facet.offset > tolerance).collect();
        if !visible.contains(&true) {
            continue;
        }
        let horizon = horizon_ridges(&simplices, &visible);
        let mut kept: Vec<Simplex> = simplices.into_iter().zip(&visible).filter(|(_, v)| !**v).map(|(s, _)| s).collect();
        for ridge in horizon {
            let mut vertices = [p; 6];
            vertices[..5].copy_from_slice(&ridge);
            kept.push(oriented(vertices, points, &interior));
        }
        simplices = kept;
        if simplices.len() > MAX_FACETS {
            return Err(format!("hull of {} points exceeds {MAX_FACETS} facets", points.len()));
        }
    }
    Ok(simplices.into_iter().map(|s| s.facet).collect())
}

/// Ridges (five vertices) of the visible facets that border a facet which is not visible.
fn horizon_ridges(simplices: &[Simplex], visible: &[bool]) -> Vec<[usize; 5]> {
    let mut count: HashMap<[usize; 5], u32> = HashMap::new();
    for s in simplices.iter().zip(visible).filter(|(_, v)| **v).map(|(s, _)| s) {
        for skip in 0..6 {
            *count.entry(ridge(&s.vertices, skip)).or_insert(0) += 1;
        }
    }
    let mut horizon: Vec<[usize; 5]> = count.into_iter().filter(|(_, n)| *n == 1).map(|(r, _)| r).collect();
    horizon.sort_unstable(); // deterministic facet order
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
    let edges: Vec<Vector6<f64>> = vertices[1..].iter().map(|&v| points[v] - origin).collect();
    // Generalised cross product: the normal's j-th entry is a signed 5×5 minor of the edges.
    let normal = Vector6::from_fn(|j, _| {
        let minor = Matrix5::from_fn(|r, c| edges[r][if c < j { c } else { c + 1 }]);
        if j % 2 == 0 { minor.determinant() } else { -minor.determinant() }
    })
    .normalize();
    let mut facet = Facet { normal, offset: -normal.dot(&origin) };
    if facet.normal.dot(interior) + facet.offset > 0.0 {
        facet = Facet { normal: -facet.normal, offset: -facet.offset };
    }
    Simplex { vertices, facet }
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
        let cube: Vec<Vector6<f64>> =
            (0..64).map(|bits: usize| Vector6::from_fn(|i, _| if bits >> i & 1 == 1 { 1.0 } else { -1.0 })).collect();
        assert!((epsilon(&convex_hull(&cube).unwrap()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flat_point_sets_are_refused() {
        let flat: Vec<Vector6<f64>> = (0..20).map(|k| Vector6::new(k as f64, (k * k) as f64, 1.0, 0.0, 2.0, 0.0)).collect();
        assert!(convex_hull(&flat).unwrap_err().contains("span only"));
    }
}
