//! Procedural object meshes for the bundled demo: closed, outward-oriented triangle meshes in
//! metres with +z up and the base on z = 0.

use std::f64::consts::TAU;

use crate::geometry::mesh::TriMesh;

/// Radial segments of solids of revolution.
const SEGMENTS: usize = 48;

pub fn box_mesh(sx: f64, sy: f64, sz: f64) -> TriMesh {
    let v = |i: usize| [if i & 1 == 0 { -sx / 2.0 } else { sx / 2.0 }, if i & 2 == 0 { -sy / 2.0 } else { sy / 2.0 }, if i & 4 == 0 { 0.0 } else { sz }];
    let mesh = TriMesh {
        vertices: (0..8).map(v).collect(),
        triangles: vec![[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]],
    };
    outward(mesh)
}

/// Revolves a closed (r, z) polygon about the z axis; points with r = 0 stay single vertices.
pub fn revolve(profile: &[(f64, f64)]) -> TriMesh {
    let mut mesh = TriMesh { vertices: Vec::new(), triangles: Vec::new() };
    // Vertex ids of each profile point around the circle (one id on the axis).
    let rings: Vec<Vec<u32>> = profile
        .iter()
        .map(|&(r, z)| {
            let count = if r <= 1e-12 { 1 } else { SEGMENTS };
            (0..count)
                .map(|k| {
                    let a = TAU * k as f64 / SEGMENTS as f64;
                    mesh.vertices.push([r * a.cos(), r * a.sin(), z]);
                    (mesh.vertices.len() - 1) as u32
                })
                .collect()
        })
        .collect();
    let at = |ring: &Vec<u32>, k: usize| ring[k % ring.len()];
    for i in 0..profile.len() {
        let (a, b) = (&rings[i], &rings[(i + 1) % profile.len()]);
        for k in 0..SEGMENTS {
            let (a0, a1, b0, b1) = (at(a, k), at(a, k + 1), at(b, k), at(b, k + 1));
            if a0 != a1 {
                mesh.triangles.push([a0, a1, b1]);
            }
            if b0 != b1 {
                mesh.triangles.push([a0, b1, b0]);
            }
        }
    }
    outward(mesh)
}

pub fn cylinder(radius: f64, height: f64) -> TriMesh {
    revolve(&[(0.0, 0.0), (radius, 0.0), (radius, height), (0.0, height)])
}

pub fn bottle(radius: f64, height: f64, neck_radius: f64) -> TriMesh {
    let shoulder = 0.65 * height;
    revolve(&[(0.0, 0.0), (radius, 0.0), (radius, shoulder), (neck_radius, shoulder + 0.18 * height), (neck_radius, height), (0.0, height)])
}

/// An open vessel: outer wall, rim, inner wall and a solid floor of `wall` thickness.
pub fn vessel(bottom_radius: f64, top_radius: f64, height: f64, wall: f64) -> TriMesh {
    revolve(&[(0.0, 0.0), (bottom_radius, 0.0), (top_radius, height), (top_radius - wall, height), (bottom_radius - wall, wall), (0.0, wall)])
}

/// A mug: a straight vessel plus a rectangular-section handle bent in a half ring on +x.
pub fn mug(radius: f64, height: f64, wall: f64) -> TriMesh {
    let mut mesh = vessel(radius, radius, height, wall);
    let handle = handle(radius - 0.5 * wall, 0.5 * height, 0.3 * height, 0.012, 0.008);
    let base = mesh.vertices.len() as u32;
    mesh.vertices.extend(handle.vertices);
    mesh.triangles.extend(handle.triangles.iter().map(|t| t.map(|i| i + base)));
    mesh
}

/// Half ring in the xz plane centred at (x0 + ring, 0, zc), section width × thickness.
fn handle(x0: f64, zc: f64, ring: f64, width: f64, thickness: f64) -> TriMesh {
    let steps = 16;
    let mut vertices = Vec::new();
    for s in 0..=steps {
        let a = -TAU / 4.0 + TAU / 2.0 * s as f64 / steps as f64;
        let (c, sn) = (a.cos(), a.sin());
        for (dr, dy) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
            let r = ring + dr * thickness;
            vertices.push([x0 + r * c, dy * width, zc + r * sn]);
        }
    }
    let mut triangles = Vec::new();
    for s in 0..steps as u32 {
        for k in 0..4u32 {
            let (a0, a1) = (4 * s + k, 4 * s + (k + 1) % 4);
            let (b0, b1) = (a0 + 4, a1 + 4);
            triangles.push([a0, a1, b1]);
            triangles.push([a0, b1, b0]);
        }
    }
    let last = 4 * steps as u32;
    triangles.extend([[0, 2, 1], [0, 3, 2], [last, last + 1, last + 2], [last, last + 2, last + 3]]);
    outward(TriMesh { vertices, triangles })
}

/// Flips every triangle when the mesh's signed volume is negative.
fn outward(mut mesh: TriMesh) -> TriMesh {
    let signed: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| nalgebra::Vector3::from(mesh.vertices[i as usize]));
            a.dot(&b.cross(&c))
        })
        .sum();
    if signed < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mass::mesh_mass_properties;

    #[test]
    fn cylinder_volume_matches_closed_form() {
        let (volume, mp) = mesh_mass_properties(&cylinder(0.03, 0.1), 1000.0).unwrap();
        let exact = std::f64::consts::PI * 0.03f64.powi(2) * 0.1;
        // A 48-gon inscribed in the circle holds 0.29 % less area.
        assert!((volume / exact - 1.0).abs() < 0.004, "{volume} vs {exact}");
        assert!((mp.com[2] - 0.05).abs() < 1e-9);
    }

    #[test]
    fn vessel_is_lighter_than_its_solid() {
        let (hollow, _) = mesh_mass_properties(&vessel(0.04, 0.04, 0.1, 0.004), 1.0).unwrap();
        let (solid, _) = mesh_mass_properties(&cylinder(0.04, 0.1), 1.0).unwrap();
        assert!(hollow > 0.0 && hollow < 0.25 * solid);
    }
}
