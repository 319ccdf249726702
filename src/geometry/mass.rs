//! Mass properties of a mesh, used when the object's file gives none: by signed tetrahedra for a
//! closed, consistently oriented mesh (exact), and for one that is not watertight by integrating
//! over a grid of the volume its generalized winding number encloses (inside where it is ≥ ½),
//! the same inside the surface error uses ([`crate::geometry::winding`]).

use anyhow::{Result, bail};
use nalgebra::{Matrix3, Vector3};

use crate::geometry::mesh::TriMesh;

/// Mass properties of the object in the scaled mesh frame (inertia about the COM, mesh axes).
#[derive(Debug, Clone, PartialEq)]
pub struct MassProperties {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: Matrix3<f64>,
}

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
    Ok((volume, from_moments(volume, first, second, density)))
}

/// Mass properties at `density` of a solid of `volume` from its first moment ∫ x dV and second
/// moments ∫ x xᵀ dV about the origin.
fn from_moments(volume: f64, first: Vector3<f64>, second: Matrix3<f64>, density: f64) -> MassProperties {
    let com = first / volume;
    let second_about_com = density * (second - volume * com * com.transpose());
    let inertia = Matrix3::identity() * second_about_com.trace() - second_about_com;
    MassProperties { mass: density * volume, com: [com.x, com.y, com.z], inertia }
}

/// Grid cells along the bounding box's longest side for [`winding_mass_properties`].
pub const WINDING_GRID: usize = 96;

/// Volume (m³) and mass properties at `density` of the solid a mesh's winding number encloses,
/// integrated over cells of a grid with [`WINDING_GRID`] cells along the longest side.
pub fn winding_mass_properties(mesh: &TriMesh, density: f64) -> Result<(f64, MassProperties)> {
    let winding = crate::geometry::winding::WindingNumber::new(mesh);
    let (lo, hi) = mesh.bounds();
    let longest = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    let h = longest / WINDING_GRID as f64;
    let cells = [0, 1, 2].map(|i| (((hi[i] - lo[i]) / h).ceil() as usize).max(1));
    let (mut volume, mut first, mut second) = (0.0, Vector3::zeros(), Matrix3::zeros());
    let cell_volume = h * h * h;
    for i in 0..cells[0] {
        for j in 0..cells[1] {
            for k in 0..cells[2] {
                let p = Vector3::new(lo[0] + (i as f64 + 0.5) * h, lo[1] + (j as f64 + 0.5) * h, lo[2] + (k as f64 + 0.5) * h);
                if winding.at(&p) >= 0.5 {
                    volume += cell_volume;
                    first += cell_volume * p;
                    // A cube's own second moments about its centre: h²/12 per axis.
                    second += cell_volume * (p * p.transpose() + Matrix3::identity() * h * h / 12.0);
                }
            }
        }
    }
    if volume <= 0.0 {
        bail!("its winding number encloses no volume: it is flat or inside out");
    }
    Ok((volume, from_moments(volume, first, second, density)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axis-aligned box mesh with corners `lo`, `hi`, outward triangles.
    pub fn box_mesh(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
        let v = |i: usize| [if i & 1 == 0 { lo[0] } else { hi[0] }, if i & 2 == 0 { lo[1] } else { hi[1] }, if i & 4 == 0 { lo[2] } else { hi[2] }];
        TriMesh {
            vertices: (0..8).map(v).collect(),
            triangles: vec![[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]],
        }
    }

    #[test]
    fn an_open_box_integrates_to_the_closed_box_over_its_winding_number() {
        let closed = box_mesh([0.0, 0.0, 0.0], [0.1, 0.2, 0.3]);
        let mut open = closed.clone();
        open.triangles.truncate(10); // one face missing
        let (v, mp) = winding_mass_properties(&open, 1000.0).unwrap();
        let (v_exact, exact) = mesh_mass_properties(&closed, 1000.0).unwrap();
        assert!((v - v_exact).abs() / v_exact < 0.01, "{v} vs {v_exact}");
        assert!((Vector3::from(mp.com) - Vector3::from(exact.com)).norm() < 2e-3);
        assert!((mp.inertia[(0, 0)] - exact.inertia[(0, 0)]).abs() / exact.inertia[(0, 0)] < 0.03);
        // Signed tetrahedra cannot: the missing face takes its share of the volume with it.
        let (v_open, _) = mesh_mass_properties(&open, 1000.0).unwrap();
        assert!((v_open - v_exact).abs() / v_exact > 0.1);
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
