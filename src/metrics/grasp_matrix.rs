//! The grasp matrix G: one column per primitive contact wrench [f; τ/L] about the object's COM,
//! and its singular values.

use nalgebra::{DMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::metrics::contact::Contact;

/// How contacts become wrench columns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MatrixForm {
    /// Coulomb cones linearised by `edges` unit-normal-force edges n + μ(cos θ t₁ + sin θ t₂),
    /// plus, when `torsion` is set and the contact has torsional friction γ, the two soft-finger
    /// wrenches [n; r×n ± γn]. The convex hull of these is an inner approximation of each cone.
    FrictionCone { edges: usize, torsion: bool },
    /// The thesis's frictionless form with its bugs corrected (notes §3b): per contact the three
    /// forces λ·nₖ·eₖ (λ the simulated normal force) with their true torques r × f, all in the
    /// object frame. Its columns sum to the contact's normal wrench.
    ThesisFrictionless,
}

/// Builds G (6 × columns); torques are divided by `torque_length` so that force and torque rows
/// have the same unit.
pub fn grasp_matrix(contacts: &[Contact], form: MatrixForm, torque_length: f64) -> DMatrix<f64> {
    let mut columns: Vec<Vector6<f64>> = Vec::new();
    let wrench = |r: &Vector3<f64>, force: Vector3<f64>, torque: Vector3<f64>| {
        let t = (r.cross(&force) + torque) / torque_length;
        Vector6::new(force.x, force.y, force.z, t.x, t.y, t.z)
    };
    for c in contacts {
        match form {
            MatrixForm::FrictionCone { edges, torsion } => {
                let (t1, t2) = tangent_basis(&c.normal);
                for j in 0..edges {
                    let angle = std::f64::consts::TAU * j as f64 / edges as f64;
                    let force = c.normal + c.friction * (t1 * angle.cos() + t2 * angle.sin());
                    columns.push(wrench(&c.position, force, Vector3::zeros()));
                }
                if torsion && c.torsional_friction > 0.0 {
                    for sign in [1.0, -1.0] {
                        columns.push(wrench(&c.position, c.normal, c.normal * (sign * c.torsional_friction)));
                    }
                }
            }
            MatrixForm::ThesisFrictionless => {
                for k in 0..3 {
                    let mut force = Vector3::zeros();
                    force[k] = c.normal_force * c.normal[k];
                    columns.push(wrench(&c.position, force, Vector3::zeros()));
                }
            }
        }
    }
    DMatrix::from_fn(6, columns.len(), |i, j| columns[j][i])
}

/// Two unit tangents completing the normal to a right-handed frame.
fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let least_aligned = if n.x.abs() < 0.6 { Vector3::x() } else { Vector3::y() };
    let t1 = n.cross(&least_aligned).normalize();
    (t1, n.cross(&t1))
}

/// The six singular values of G, largest first (zeros when G has fewer than six columns).
pub fn singular_values(g: &DMatrix<f64>) -> [f64; 6] {
    let mut sigma = [0.0; 6];
    if g.ncols() == 0 {
        return sigma;
    }
    let mut values: Vec<f64> = g.singular_values().iter().copied().collect();
    values.sort_by(|a, b| b.total_cmp(a));
    values.resize(6, 0.0);
    sigma.copy_from_slice(&values[..6]);
    sigma
}

/// Number of singular values above a relative tolerance of the largest.
pub fn rank(sigma: &[f64; 6]) -> usize {
    let tolerance = 1e-9 * sigma[0].max(f64::MIN_POSITIVE);
    sigma.iter().filter(|&&s| s > tolerance).count()
}
