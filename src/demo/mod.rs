//! The bundled default data set: procedural objects written as OBJ meshes plus ACRONYM-layout
//! h5 files (`grasps/<Class>_<id>_<scale>.h5`, `meshes/<Class>/<id>.obj`) whose grasps come
//! from [`sampler`]; and a mesh-only object (`mesh-only/`: an STL in millimetres, its object
//! spec, and a GraspGen `isaac_grasp` YAML for the Robotiq 2F-140). They carry no labels: they
//! are candidates for mjgrasp to judge.

pub mod models;
pub mod sampler;
pub mod shapes;

use std::path::Path;

use anyhow::{Context, Result};
use rand::SeedableRng;

use crate::geometry::mass::{ACRONYM_DENSITY, mesh_mass_properties};
use crate::geometry::mesh::TriMesh;
use crate::inputs::acronym::{AcronymFileContents, write_acronym_h5};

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

/// The mesh-only demo object: a canister 9 cm across, wider than the Franka hand opens.
pub const MESH_ONLY_STEM: &str = "canister";

/// Writes `root/mesh-only/`: `canister.stl` (millimetres), `canister.json` (its object spec) and
/// `canister.2f140.yaml` (`grasps` sampled for the Robotiq 2F-140, GraspGen's `isaac_grasp`
/// layout naming its gripper). Returns the spec and the grasp file.
pub fn write_mesh_only_object(root: &Path, grasps: usize, seed: u64) -> Result<(std::path::PathBuf, std::path::PathBuf)> {
    use crate::scene::gripper::{Gripper, Named};
    let dir = root.join("mesh-only");
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let mesh = shapes::cylinder(0.045, 0.16);
    let millimetres: Vec<stl_io::Triangle> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].map(|v| (v * 1000.0) as f32));
            let n = nalgebra::Vector3::from(b.map(f64::from)) - nalgebra::Vector3::from(a.map(f64::from));
            let m = nalgebra::Vector3::from(c.map(f64::from)) - nalgebra::Vector3::from(a.map(f64::from));
            let normal = n.cross(&m).normalize();
            stl_io::Triangle { normal: stl_io::Normal::new([normal.x as f32, normal.y as f32, normal.z as f32]), vertices: [a, b, c].map(stl_io::Vertex::new) }
        })
        .collect();
    let stl = dir.join(format!("{MESH_ONLY_STEM}.stl"));
    let mut file = std::fs::File::create(&stl).with_context(|| format!("{}: cannot write", stl.display()))?;
    stl_io::write_stl(&mut file, millimetres.iter()).with_context(|| format!("{}: cannot write", stl.display()))?;
    let spec = dir.join(format!("{MESH_ONLY_STEM}.json"));
    let spec_text =
        serde_json::json!({"mesh": format!("{MESH_ONLY_STEM}.stl"), "scale": 0.001, "density": 300.0, "friction": 0.8, "class": "Canister", "up": "+z"});
    std::fs::write(&spec, serde_json::to_vec_pretty(&spec_text)?).with_context(|| format!("{}: cannot write", spec.display()))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_add(100));
    let poses = sampler::sample_grasps(&mesh, grasps, &Gripper::Named(Named::Robotiq2f140), &mut rng);
    let yaml = dir.join(format!("{MESH_ONLY_STEM}.2f140.yaml"));
    std::fs::write(&yaml, isaac_grasp_yaml(&poses, "robotiq_2f_140")).with_context(|| format!("{}: cannot write", yaml.display()))?;
    Ok((spec, yaml))
}

/// Poses as GraspGen writes them (`save_to_isaac_grasp_format`), naming the gripper.
pub fn isaac_grasp_yaml(poses: &[crate::geometry::pose::Pose], gripper: &str) -> String {
    use std::fmt::Write;
    let mut text = format!("format: isaac_grasp\nformat_version: 1.0\ngripper: {gripper}\ngrasps:\n");
    for (k, pose) in poses.iter().enumerate() {
        let (t, q) = (pose.translation.vector, pose.rotation.quaternion());
        let _ = write!(
            text,
            "  grasp_{k}:\n    confidence: 1.0\n    position: [{}, {}, {}]\n    orientation:\n      w: {}\n      xyz: [{}, {}, {}]\n",
            t.x, t.y, t.z, q.w, q.i, q.j, q.k
        );
    }
    text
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
        std::fs::create_dir_all(mesh_path.parent().expect("mesh path has a folder")).with_context(|| format!("{}: cannot create", root.display()))?;
        mesh.write_obj(&mesh_path)?;
        let (volume, mass) = mesh_mass_properties(&mesh, ACRONYM_DENSITY)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_add(k as u64));
        let grasps = sampler::sample_grasps(&mesh, grasps_per_object, &crate::scene::gripper::Gripper::default(), &mut rng);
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
