//! Mass properties of a mesh, used when the object's file gives none: by signed tetrahedra for a
//! closed, consistently oriented mesh (exact), and for one that is not watertight by integrating
//! over a grid of the volume its generalized winding number encloses (inside where it is ≥ ½),
//! the same inside the surface error uses ([`crate::geometry::winding`]).

use anyhow::{Result, bail};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geometry::cache::HullCache;
use crate::geometry::mesh::TriMesh;
use crate::notice::{self, Stage};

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
/// The side, in cells, of the blocks the grid is cut into (a power of two; blocks run in parallel).
const TOP_BLOCK: usize = 16;
/// A block of cells is classified at once — all inside or all outside — when no triangle comes
/// within twice its half-diagonal and the winding number at its centre is farther than this from ½.
const UNIFORM_MARGIN: f64 = 0.25;

/// Volume (m³) and mass properties at `density` of the solid a mesh's winding number encloses,
/// integrated over cells of a grid with [`WINDING_GRID`] cells along the longest side (a cell is
/// inside where the winding number at its centre is ≥ ½). Blocks of cells far from every triangle
/// are classified from their centre alone and only the others are split in eight, down to single
/// cells — a few queries per cell near the surface instead of one per cell — and the blocks of
/// [`TOP_BLOCK`]³ cells run in parallel, summed in a fixed order so the result never depends on
/// the threads.
pub fn winding_mass_properties(mesh: &TriMesh, density: f64) -> Result<(f64, MassProperties)> {
    let winding = crate::geometry::winding::WindingNumber::new(mesh);
    let grid = Grid::around(mesh);
    let blocks: Vec<[usize; 3]> = (0..grid.cells[0])
        .step_by(TOP_BLOCK)
        .flat_map(|i| (0..grid.cells[1]).step_by(TOP_BLOCK).flat_map(move |j| (0..grid.cells[2]).step_by(TOP_BLOCK).map(move |k| [i, j, k])))
        .collect();
    let parts: Vec<Moments> = blocks
        .par_iter()
        .map(|&origin| {
            let mut moments = Moments::default();
            grid.integrate(&winding, origin, TOP_BLOCK, &mut moments);
            moments
        })
        .collect();
    let total = parts.iter().fold(Moments::default(), |sum, m| sum.plus(m));
    if total.volume <= 0.0 {
        bail!("its winding number encloses no volume: it is flat or inside out");
    }
    Ok((total.volume, from_moments(total.volume, total.first, total.second, density)))
}

/// [`winding_mass_properties`] at unit density, read from `cache` when a run stored it for this
/// mesh (the integral is the costly part of reading a large open mesh), else computed (with a
/// notice naming `object`) and stored.
pub fn cached_winding_mass_properties(mesh: &TriMesh, cache: &HullCache, object: &str) -> Result<(f64, MassProperties)> {
    // v2 (0.12): the winding number's second-order tree, whose cells near ½ may fall otherwise.
    let key = mesh.digest(b"mjgrasp-winding-mass-v2", &(WINDING_GRID as u64).to_le_bytes());
    if let Some(entry) = cache.read(&key).and_then(|bytes| serde_json::from_slice::<UnitMass>(&bytes).ok()) {
        return Ok(entry.properties());
    }
    let stage = Stage::start(object, &format!("mass by winding number ({} triangles, not watertight)", notice::count(mesh.triangles.len())));
    let (volume, unit) = winding_mass_properties(mesh, 1.0)?;
    stage.done("mass integrated");
    let entry = UnitMass { volume, com: unit.com, inertia: unit.inertia.as_slice().try_into().expect("3 × 3") };
    cache.write(&key, &serde_json::to_vec(&entry).expect("numbers serialise"));
    Ok((volume, unit))
}

/// A cache entry: volume (m³), centre of mass and inertia at unit density (column-major).
#[derive(Serialize, Deserialize)]
struct UnitMass {
    volume: f64,
    com: [f64; 3],
    inertia: [f64; 9],
}

impl UnitMass {
    fn properties(&self) -> (f64, MassProperties) {
        (self.volume, MassProperties { mass: self.volume, com: self.com, inertia: Matrix3::from_column_slice(&self.inertia) })
    }
}

/// The grid of cubes [`winding_mass_properties`] integrates over.
struct Grid {
    lo: Vector3<f64>,
    /// A cell's side.
    h: f64,
    cells: [usize; 3],
}

/// Volume, first moment ∫ x dV and second moments ∫ x xᵀ dV of the cells found inside.
#[derive(Clone, Copy)]
struct Moments {
    volume: f64,
    first: Vector3<f64>,
    second: Matrix3<f64>,
}

impl Default for Moments {
    fn default() -> Self {
        Moments { volume: 0.0, first: Vector3::zeros(), second: Matrix3::zeros() }
    }
}

impl Moments {
    fn plus(self, other: &Moments) -> Moments {
        Moments { volume: self.volume + other.volume, first: self.first + other.first, second: self.second + other.second }
    }
}

impl Grid {
    fn around(mesh: &TriMesh) -> Grid {
        let (lo, hi) = mesh.bounds();
        let longest = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
        let h = longest / WINDING_GRID as f64;
        let cells = [0, 1, 2].map(|i| (((hi[i] - lo[i]) / h).ceil() as usize).max(1));
        Grid { lo: Vector3::from(lo), h, cells }
    }

    /// The centre of the cell at `index`, or of the block of `size` cells from it.
    fn centre(&self, index: [usize; 3], size: usize) -> Vector3<f64> {
        self.lo + Vector3::from(index.map(|i| i as f64 + size as f64 / 2.0)) * self.h
    }

    /// Adds the inside cells of the block of `size` cells at `origin` (clipped to the grid).
    fn integrate(&self, winding: &crate::geometry::winding::WindingNumber, origin: [usize; 3], size: usize, moments: &mut Moments) {
        let end = [0, 1, 2].map(|a| (origin[a] + size).min(self.cells[a]));
        if (0..3).any(|a| origin[a] >= end[a]) {
            return;
        }
        if size == 1 {
            if winding.at(&self.centre(origin, 1)) >= 0.5 {
                self.add_cell(origin, moments);
            }
            return;
        }
        let centre = self.centre(origin, size);
        let half_diagonal = size as f64 * self.h * 3f64.sqrt() / 2.0;
        if winding.clear_of(&centre, half_diagonal) {
            let w = winding.at(&centre);
            if (w - 0.5).abs() > UNIFORM_MARGIN {
                if w > 0.5 {
                    for i in origin[0]..end[0] {
                        for j in origin[1]..end[1] {
                            for k in origin[2]..end[2] {
                                self.add_cell([i, j, k], moments);
                            }
                        }
                    }
                }
                return;
            }
        }
        let half = size / 2;
        for child in 0..8 {
            let offset = [child & 1, (child >> 1) & 1, (child >> 2) & 1];
            self.integrate(winding, [0, 1, 2].map(|a| origin[a] + offset[a] * half), half, moments);
        }
    }

    fn add_cell(&self, index: [usize; 3], moments: &mut Moments) {
        let p = self.centre(index, 1);
        let cell_volume = self.h.powi(3);
        moments.volume += cell_volume;
        moments.first += cell_volume * p;
        // A cube's own second moments about its centre: h²/12 per axis.
        moments.second += cell_volume * (p * p.transpose() + Matrix3::identity() * self.h * self.h / 12.0);
    }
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

    /// The grid's cells whose centre has a winding number of ½ or more, by `winding`.
    fn cells_inside(grid: &Grid, winding: impl Fn(&Vector3<f64>) -> f64) -> usize {
        let mut inside = 0;
        for i in 0..grid.cells[0] {
            for j in 0..grid.cells[1] {
                for k in 0..grid.cells[2] {
                    inside += (winding(&grid.centre([i, j, k], 1)) >= 0.5) as usize;
                }
            }
        }
        inside
    }

    #[test]
    fn blocks_classified_at_once_count_the_cells_one_query_per_cell_would() {
        // A shallow bowl with every 7th triangle gone: open, with holes the winding number spans.
        let mut mesh = crate::demo::shapes::vessel(0.05, 0.07, 0.025, 0.004);
        mesh.triangles = mesh.triangles.iter().enumerate().filter(|(i, _)| i % 7 != 3).map(|(_, t)| *t).collect();
        let (volume, _) = winding_mass_properties(&mesh, 1.0).unwrap();
        let winding = crate::geometry::winding::WindingNumber::new(&mesh);
        let grid = Grid::around(&mesh);
        let inside = cells_inside(&grid, |p| winding.at(p));
        assert!(inside > 1000);
        assert_eq!((volume / grid.h.powi(3)).round() as usize, inside);
    }

    #[test]
    fn an_open_meshs_volume_is_within_two_thousandths_of_the_exact_winding_numbers() {
        // The bowl with holes, and the same bowl's cells counted by every triangle's exact solid
        // angle (no tree, no expansion): the reference the fast integral answers to.
        let mut mesh = crate::demo::shapes::vessel(0.05, 0.07, 0.025, 0.004);
        mesh.triangles = mesh.triangles.iter().enumerate().filter(|(i, _)| i % 5 != 2).map(|(_, t)| *t).collect();
        let (volume, _) = winding_mass_properties(&mesh, 1.0).unwrap();
        let winding = crate::geometry::winding::WindingNumber::new(&mesh);
        let grid = Grid::around(&mesh);
        let inside = cells_inside(&grid, |p| winding.exact_at(p));
        let exact = inside as f64 * grid.h.powi(3);
        assert!(inside > 1000);
        // 0.15 % here: the cells the expansion moves across ½ lie along the holes.
        assert!((volume - exact).abs() / exact < 2e-3, "{volume} against {exact}");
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
