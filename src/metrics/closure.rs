//! Force-closure tests on the wrench columns W (6 × N) of a grasp matrix: linear programs solved
//! with clarabel, and the hull's facets for the Ferrari–Canny ε.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT, ZeroConeT};
use nalgebra::{DMatrix, Vector6};

use crate::metrics::grasp_matrix::{rank, singular_values};
use crate::metrics::hull::{Facet, convex_hull};

/// Below this weight the origin counts as on the hull's boundary, not strictly inside.
const INTERIOR_WEIGHT: f64 = 1e-8;

/// Whether the origin lies strictly inside the convex hull of W's columns. The hull must be
/// six-dimensional (rank 6), and then the LP max t s.t. Wλ = 0, Σλ = 1, λᵢ ≥ t has t* > 0
/// exactly when the origin is a convex combination with every weight positive.
pub fn origin_strictly_inside(w: &DMatrix<f64>) -> Result<bool, String> {
    let n = w.ncols();
    if rank(&singular_values(w)) < 6 {
        return Ok(false);
    }
    // Variables [λ₁ … λₙ, t]; rows: Wλ = 0, Σλ = 1 (zero cone), then λᵢ − t ≥ 0.
    let mut triplets = Triplets::wrench_rows(w);
    for j in 0..n {
        triplets.push(6, j, 1.0);
        triplets.push(7 + j, j, -1.0);
        triplets.push(7 + j, n, 1.0);
    }
    let mut b = vec![0.0; 7 + n];
    b[6] = 1.0;
    let mut q = vec![0.0; n + 1];
    q[n] = -1.0;
    let cones = [ZeroConeT(7), NonnegativeConeT(n)];
    match solve(triplets.matrix(7 + n, n + 1), &q, &b, &cones)? {
        Some(x) => Ok(x[n] > INTERIOR_WEIGHT),
        None => Ok(false),
    }
}

/// Whether non-negative contact wrenches balance `wrench`: Wλ = wrench, λ ≥ 0 is feasible.
pub fn resists(w: &DMatrix<f64>, wrench: &Vector6<f64>) -> Result<bool, String> {
    let n = w.ncols();
    if n == 0 {
        return Ok(wrench.norm() == 0.0);
    }
    let mut triplets = Triplets::wrench_rows(w);
    for j in 0..n {
        triplets.push(6 + j, j, -1.0);
    }
    let mut b = vec![0.0; 6 + n];
    b[..6].copy_from_slice(wrench.as_slice());
    let cones = [ZeroConeT(6), NonnegativeConeT(n)];
    Ok(solve(triplets.matrix(6 + n, n), &vec![0.0; n], &b, &cones)?.is_some())
}

/// How many of `wrenches` non-negative contact forces balance, solving LPs only where needed:
/// with the origin strictly inside the hull the columns positively span R⁶ and every wrench is
/// balanced; a wrench outside the columns' span is balanced by no forces at all.
pub fn resisted_count(w: &DMatrix<f64>, wrenches: &[Vector6<f64>], strictly_inside: bool) -> Result<usize, String> {
    if strictly_inside {
        return Ok(wrenches.len());
    }
    let svd = (w.ncols() > 0).then(|| w.clone().svd(true, false));
    let mut count = 0;
    for wrench in wrenches {
        let in_span = svd.as_ref().is_some_and(|svd| {
            let u = svd.u.as_ref().expect("computed");
            let tolerance = 1e-9 * svd.singular_values.max().max(f64::MIN_POSITIVE);
            let basis: Vec<_> = (0..svd.singular_values.len()).filter(|&k| svd.singular_values[k] > tolerance).map(|k| u.column(k)).collect();
            let projected: Vector6<f64> = basis.iter().map(|c| c * c.dot(wrench)).fold(Vector6::zeros(), |a, b| a + b);
            (wrench - projected).norm() <= 1e-9 * wrench.norm().max(1.0)
        });
        if in_span && resists(w, wrench)? {
            count += 1;
        }
    }
    Ok(count)
}

/// The facets of the hull of W's columns.
pub fn hull_facets(w: &DMatrix<f64>) -> Result<Vec<Facet>, String> {
    let points: Vec<Vector6<f64>> = w.column_iter().map(|c| Vector6::from_iterator(c.iter().copied())).collect();
    convex_hull(&points)
}

/// Ferrari–Canny ε: the distance from the origin to the nearest facet (0 when outside).
pub fn epsilon(facets: &[Facet]) -> f64 {
    facets.iter().map(|f| -f.offset).fold(f64::INFINITY, f64::min).max(0.0)
}

/// Whether `point` satisfies every facet inequality within `tolerance`.
pub fn inside(facets: &[Facet], point: &Vector6<f64>, tolerance: f64) -> bool {
    facets.iter().all(|f| f.normal.dot(point) + f.offset <= tolerance)
}

/// Solves min qᵀx s.t. Ax + s = b, s ∈ cones: `Some(x)` when solved, `None` when infeasible.
fn solve(a: CscMatrix<f64>, q: &[f64], b: &[f64], cones: &[SupportedConeT<f64>]) -> Result<Option<Vec<f64>>, String> {
    let p = CscMatrix::zeros((q.len(), q.len()));
    let settings = DefaultSettingsBuilder::default().verbose(false).build().map_err(|e| e.to_string())?;
    let mut solver = DefaultSolver::new(&p, q, &a, b, cones, settings).map_err(|e| format!("LP set-up: {e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Some(solver.solution.x.clone())),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        other => Err(format!("LP solver stopped: {other:?}")),
    }
}

/// Sparse matrix entries, gathered in any order.
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
}

impl Triplets {
    /// The constraint rows shared by both LPs: W itself in rows 0–5, one column per λ.
    fn wrench_rows(w: &DMatrix<f64>) -> Triplets {
        let mut triplets = Triplets::default();
        for j in 0..w.ncols() {
            for i in 0..6 {
                triplets.push(i, j, w[(i, j)]);
            }
        }
        triplets
    }

    fn push(&mut self, row: usize, col: usize, value: f64) {
        if value != 0.0 {
            self.rows.push(row);
            self.cols.push(col);
            self.values.push(value);
        }
    }

    fn matrix(self, m: usize, n: usize) -> CscMatrix<f64> {
        CscMatrix::new_from_triplets(m, n, self.rows, self.cols, self.values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// W = [e₁, t·e₂] with t exactly at the rank tolerance (10⁻⁹ σ_max): `rank` counts one
    /// direction, so a wrench along e₂ is outside the span that `resisted_count` balances, although
    /// the second column alone would push that way. The two must draw the line at the same place.
    #[test]
    fn a_direction_at_the_rank_tolerance_is_outside_the_span() {
        let at_tolerance = 1e-9 * 1.0;
        let mut w = DMatrix::zeros(6, 2);
        w[(0, 0)] = 1.0;
        w[(1, 1)] = at_tolerance;
        assert_eq!(rank(&singular_values(&w)), 1);
        let along_e2 = Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        assert_eq!(resisted_count(&w, &[along_e2], false), Ok(0));
        // Just above the tolerance the direction counts, and the LP balances it.
        w[(1, 1)] = 2.0 * at_tolerance;
        assert_eq!(rank(&singular_values(&w)), 2);
        assert_eq!(resisted_count(&w, &[along_e2], false), Ok(1));
    }
}
