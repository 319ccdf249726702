//! Mass properties of a closed triangle mesh by signed tetrahedra (exact for closed, consistently
//! oriented meshes), used when an h5 file carries no `object/mass|com|inertia`.

use anyhow::{Result, bail};
use nalgebra::{Matrix3, Vector3};

use crate::inputs::acronym::MassProperties;
use crate::inputs::mesh::TriMesh;

/// ACRONYM's object density, kg/m³.
pub const ACRONYM_DENSITY: f64 = 150.0;

/// Volume (m³) and mass properties at `density`.
pub fn mesh_mass_properties(mesh: &TriMesh, density: f64) -> Result<(f64, MassProperties)> {
    let mut volume = 0.0;
    let mut first = Vector3::zeros();
    // Second moments ∫ x_i x_j dV about the origin.
    let mut second = Matrix3::zeros();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i as usize]));
        let v = a.dot(&b.cross(&c)) / 6.0;
        volume += v;
        first += v * (a + b + c) / 4.0;
        // ∫ over the tetrahedron (0, a, b, c) of x xᵀ = v/20 (Σ p pᵀ + (Σ p)(Σ p)ᵀ).
        let s = a + b + c;
        second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
    if volume.abs() < 1e-12 {
        bail!("mesh encloses no volume ({volume:.3e} m³): it is open or flat");
    }
    if volume < 0.0 {
        // Inward-facing triangles: every moment flips sign together.
        volume = -volume;
        first = -first;
        second = -second;
    }
    let com = first / volume;
    let mass = density * volume;
    let second_about_com = density * (second - volume * com * com.transpose());
    let inertia = Matrix3::identity() * second_about_com.trace() - second_about_com;
    Ok((volume, MassProperties { mass, com: [com.x, com.y, com.z], inertia }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axis-aligned box mesh with corners `lo`, `hi`, outward triangles.
    pub fn box_mesh(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
        let v = |i: usize| [if i & 1 == 0 { lo[0] } else { hi[0] }, if i & 2 == 0 { lo[1] } else { hi[1] }, if i & 4 == 0 { lo[2] } else { hi[2] }];
        TriMesh {
            vertices: (0..8).map(v).collect(),
            triangles: vec![
                [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
            ],
        }
    }

    #[test]
    fn box_matches_closed_form() {
        let mesh = box_mesh([0.0, 0.0, 0.0], [0.1, 0.2, 0.3]);
        let (volume, mp) = mesh_mass_properties(&mesh, 1000.0).unwrap();
        assert!((volume - 0.006).abs() < 1e-12);
        assert!((mp.mass - 6.0).abs() < 1e-9);
        let com = Vector3::from(mp.com);
        assert!((com - Vector3::new(0.05, 0.1, 0.15)).norm() < 1e-12);
        let ixx = 6.0 / 12.0 * (0.2f64.powi(2) + 0.3f64.powi(2));
        assert!((mp.inertia[(0, 0)] - ixx).abs() < 1e-9);
        assert!(mp.inertia[(0, 1)].abs() < 1e-12);
    }
}
