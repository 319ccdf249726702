//! The bundled default data set: procedural objects written as OBJ meshes plus ACRONYM-layout
//! h5 files (`grasps/<Class>_<id>_<scale>.h5`, `meshes/<Class>/<id>.obj`) whose grasps come
//! from [`sampler`]. They carry no labels: they are candidates for mjgrasp to judge.

pub mod models;
pub mod sampler;
pub mod shapes;

use std::path::Path;

use anyhow::{Context, Result};
use rand::SeedableRng;

use crate::geometry::mass::{ACRONYM_DENSITY, mesh_mass_properties};
use crate::inputs::acronym::{AcronymFileContents, write_acronym_h5};
use crate::inputs::mesh::TriMesh;

/// (class, id, mesh) of every demo object.
pub fn demo_objects() -> Vec<(&'static str, &'static str, TriMesh)> {
    vec![
        ("Box", "demo_box", shapes::box_mesh(0.05, 0.06, 0.10)),
        ("Cylinder", "demo_cylinder", shapes::cylinder(0.03, 0.12)),
        ("Bottle", "demo_bottle", shapes::bottle(0.032, 0.2, 0.013)),
        ("Bowl", "demo_bowl", shapes::vessel(0.035, 0.07, 0.06, 0.004)),
        ("Mug", "demo_mug", shapes::mug(0.04, 0.1, 0.005)),
    ]
}

/// Writes the demo data set under `root` with `grasps_per_object` sampled grasps each.
pub fn write_demo_dataset(root: &Path, grasps_per_object: usize, seed: u64) -> Result<Vec<std::path::PathBuf>> {
    write_demo_dataset_labelled(root, grasps_per_object, seed, &std::collections::HashMap::new())
}

/// The same data set, with `labels` (by object stem) written as `object_in_gripper`.
pub fn write_demo_dataset_labelled(
    root: &Path,
    grasps_per_object: usize,
    seed: u64,
    labels: &std::collections::HashMap<String, Vec<bool>>,
) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    for (k, (class, id, mesh)) in demo_objects().into_iter().enumerate() {
        let mesh_rel = format!("meshes/{class}/{id}.obj");
        let mesh_path = root.join(&mesh_rel);
        std::fs::create_dir_all(mesh_path.parent().expect("mesh path has a folder"))
            .with_context(|| format!("{}: cannot create", root.display()))?;
        mesh.write_obj(&mesh_path)?;
        let (volume, mass) = mesh_mass_properties(&mesh, ACRONYM_DENSITY)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_add(k as u64));
        let grasps = sampler::sample_grasps(&mesh, grasps_per_object, &mut rng);
        let stem = format!("{class}_{id}_1.0");
        let h5 = root.join("grasps").join(format!("{stem}.h5"));
        std::fs::create_dir_all(h5.parent().expect("h5 path has a folder"))?;
        write_acronym_h5(
            &h5,
            &AcronymFileContents {
                mesh_file: &mesh_rel,
                scale: 1.0,
                mass_properties: &mass,
                volume,
                density: ACRONYM_DENSITY,
                friction: 1.0,
                grasps: &grasps,
                labels: labels.get(&stem).map(Vec::as_slice),
            },
        )?;
        written.push(h5);
    }
    Ok(written)
}
