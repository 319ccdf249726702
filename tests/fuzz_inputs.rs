//! Mutation fuzzing of every input reader: valid files, truncated, bit-flipped, overwritten and
//! spliced, thousands of times from a fixed seed. A reader may reject a file but never panic.
//! `MJGRASP_FUZZ_ITERATIONS` (default 400 per format) runs longer campaigns.

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use mjgrasp::inputs::acronym::read_acronym;
use mjgrasp::inputs::conventions::GraspFormat;
use mjgrasp::inputs::grasp_file::{read_grasp_file, read_grasp_file_as, write_npy};

/// The Franka hand's fingertip depth (GraspNet rows are placed by it).
const FRANKA_TIP: f64 = 0.1122;
use mjgrasp::geometry::mesh::TriMesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn iterations() -> usize {
    std::env::var("MJGRASP_FUZZ_ITERATIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(400)
}

fn mutate(original: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut bytes = original.to_vec();
    for _ in 0..rng.random_range(1..=3) {
        if bytes.is_empty() {
            break;
        }
        let at = rng.random_range(0..bytes.len());
        match rng.random_range(0..5) {
            0 => bytes.truncate(at),
            1 => {
                for _ in 0..rng.random_range(1..=8) {
                    let i = rng.random_range(0..bytes.len());
                    bytes[i] ^= 1 << rng.random_range(0..8);
                }
            }
            2 => {
                let end = (at + rng.random_range(1..64)).min(bytes.len());
                rng.fill(&mut bytes[at..end]);
            }
            3 => {
                let end = (at + rng.random_range(1..256)).min(bytes.len());
                let chunk = bytes[at..end].to_vec();
                let to = rng.random_range(0..bytes.len());
                bytes.splice(to..to, chunk);
            }
            _ => {
                // Numbers that often break parsers: huge sizes, negative lengths, NaN.
                let value: [u8; 8] = [u64::MAX.to_le_bytes(), 0x7ff8_0000_0000_0001u64.to_le_bytes(), (1u64 << 40).to_le_bytes()][rng.random_range(0..3)];
                let end = (at + 8).min(bytes.len());
                bytes[at..end].copy_from_slice(&value[..end - at]);
            }
        }
    }
    bytes
}

/// Feeds `iterations()` mutants of `original` to `read` (through a file named `name`);
/// returns (accepted, rejected) counts and fails on any panic.
fn fuzz(original: &[u8], dir: &Path, name: &str, seed: u64, read: impl Fn(&Path) -> bool) -> (usize, usize) {
    let path = dir.join(name);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut accepted, mut rejected) = (0, 0);
    for i in 0..iterations() {
        let mutant = mutate(original, &mut rng);
        std::fs::write(&path, &mutant).unwrap();
        match catch_unwind(AssertUnwindSafe(|| read(&path))) {
            Ok(true) => accepted += 1,
            Ok(false) => rejected += 1,
            Err(_) => {
                let kept = dir.join(format!("panic-{i}-{name}"));
                std::fs::copy(&path, &kept).unwrap();
                panic!("{name}: reader panicked on mutant {i} (kept as {})", kept.display());
            }
        }
    }
    eprintln!("{name}: {accepted} mutants accepted, {rejected} rejected, no panic");
    (accepted, rejected)
}

#[test]
fn acronym_h5_reader_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let root = common::demo_dataset(dir.path(), 8);
    let original = std::fs::read(root.join("grasps/Mug_demo_mug_1.0.h5")).unwrap();
    let (_, rejected) = fuzz(&original, &root.join("grasps"), "Mug_fuzz_1.0.h5", 1, |p| read_acronym(p, &root).is_ok());
    assert!(rejected > 0, "no mutant was rejected: the mutations do not reach the reader");
    // A real ACRONYM file too (gzip-chunked datasets, variable-length strings), when present.
    if let Some(acronym) = common::acronym_root() {
        let real = std::fs::read(acronym.join("grasps").join(format!("{}.h5", common::MUG))).unwrap();
        fuzz(&real, &root.join("grasps"), "Mug_real_fuzz_1.0.h5", 10, |p| read_acronym(p, &acronym).is_ok());
    }
}

#[test]
fn grasp_file_readers_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let poses: Vec<_> =
        (0..6).map(|i| mjgrasp::geometry::pose::Pose::new(nalgebra::Vector3::new(0.01 * i as f64, 0.0, 0.1), nalgebra::Vector3::new(0.1, 0.2, 0.3))).collect();
    let npy = dir.path().join("valid.npy");
    write_npy(&npy, &poses).unwrap();
    let npy_bytes = std::fs::read(&npy).unwrap();
    fuzz(&npy_bytes, dir.path(), "fuzz.npy", 2, |p| read_grasp_file(p).is_ok());

    let npz = dir.path().join("valid.npz");
    {
        let array = ndarray::Array3::<f64>::from_shape_fn((6, 4, 4), |(i, r, c)| poses[i].to_homogeneous()[(r, c)]);
        let mut writer = ndarray_npy::NpzWriter::new(std::fs::File::create(&npz).unwrap());
        writer.add_array("grasps", &array).unwrap();
        writer.finish().unwrap();
    }
    fuzz(&std::fs::read(&npz).unwrap(), dir.path(), "fuzz.npz", 3, |p| read_grasp_file(p).is_ok());

    let json = serde_json::json!({
        "grasps": poses.iter().map(|p| { let m = p.to_homogeneous(); (0..4).map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>()).collect::<Vec<_>>() }).collect::<Vec<_>>(),
        "scores": [0.9, 0.8, 0.7, 0.6, 0.5, 0.4]
    });
    let json_bytes = serde_json::to_vec(&json).unwrap();
    std::fs::write(dir.path().join("valid.json"), &json_bytes).unwrap();
    assert!(read_grasp_file(&dir.path().join("valid.json")).is_ok(), "the JSON seed must be valid");
    fuzz(&json_bytes, dir.path(), "fuzz.json", 4, |p| read_grasp_file(p).is_ok());

    let mut yaml = String::from("format: isaac_grasp\ngrasps:\n");
    for (i, p) in poses.iter().enumerate() {
        let (t, q) = (p.translation.vector, p.rotation.into_inner());
        yaml.push_str(&format!(
            "  g{i}:\n    confidence: 0.5\n    position: [{}, {}, {}]\n    orientation: {{w: {}, xyz: [{}, {}, {}]}}\n",
            t.x, t.y, t.z, q.w, q.i, q.j, q.k
        ));
    }
    std::fs::write(dir.path().join("valid.yaml"), &yaml).unwrap();
    assert!(read_grasp_file_as(&dir.path().join("valid.yaml"), GraspFormat::Graspgen, FRANKA_TIP).is_ok(), "the YAML seed must be valid");
    fuzz(yaml.as_bytes(), dir.path(), "fuzz.yaml", 8, |p| read_grasp_file_as(p, GraspFormat::Graspgen, FRANKA_TIP).is_ok());
    let csv: String = poses
        .iter()
        .map(|p| {
            let (t, q) = (p.translation.vector, p.rotation.into_inner());
            format!("{},{},{},{},{},{},{}\n", t.x, t.y, t.z, q.w, q.i, q.j, q.k)
        })
        .collect();
    fuzz(csv.as_bytes(), dir.path(), "fuzz.csv", 9, |p| read_grasp_file_as(p, GraspFormat::PoseQuat, FRANKA_TIP).is_ok());
}

#[test]
fn mesh_readers_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let root = common::demo_dataset(dir.path(), 1);
    let obj = std::fs::read(root.join("meshes/Mug/demo_mug.obj")).unwrap();
    fuzz(&obj, dir.path(), "fuzz.obj", 5, |p| TriMesh::load(p, 1.0).is_ok());

    let mesh = TriMesh::load(&root.join("meshes/Box/demo_box.obj"), 1.0).unwrap();
    let triangles: Vec<stl_io::Triangle> = mesh
        .triangles
        .iter()
        .map(|t| {
            let v = t.map(|i| {
                let p = mesh.vertices[i as usize];
                stl_io::Vertex::new([p[0] as f32, p[1] as f32, p[2] as f32])
            });
            stl_io::Triangle { normal: stl_io::Normal::new([0.0, 0.0, 1.0]), vertices: v }
        })
        .collect();
    let mut stl = Vec::new();
    stl_io::write_stl(&mut stl, triangles.iter()).unwrap();
    fuzz(&stl, dir.path(), "fuzz.stl", 6, |p| TriMesh::load(p, 1.0).is_ok());
}

/// Up to `wanted` mutants of a demo mesh that the OBJ reader accepts, with their mutant number.
fn accepted_mesh_mutants(demo_mesh: &str, seed: u64, wanted: usize) -> Vec<(usize, TriMesh)> {
    let dir = tempfile::tempdir().unwrap();
    let root = common::demo_dataset(dir.path(), 1);
    let original = std::fs::read(root.join("meshes").join(demo_mesh)).unwrap();
    let path = dir.path().join("fuzz.obj");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut accepted = Vec::new();
    for tried in 1..=iterations() * 20 {
        if accepted.len() == wanted {
            break;
        }
        std::fs::write(&path, mutate(&original, &mut rng)).unwrap();
        if let Ok(mesh) = TriMesh::load(&path, 1.0) {
            accepted.push((tried, mesh));
        }
    }
    accepted
}

/// Meshes the OBJ reader accepts go on to mass properties and V-HACD, which must not panic either.
#[test]
fn accepted_broken_meshes_do_not_panic_the_geometry() {
    use mjgrasp::geometry::decomposition::{DecompositionParams, VhacdParams, decompose_and_measure};
    use mjgrasp::geometry::mass::mesh_mass_properties;
    let params = DecompositionParams::Vhacd(VhacdParams { resolution: 24, ..VhacdParams::default() });
    let mutants = accepted_mesh_mutants("Mug/demo_mug.obj", 7, iterations() / 20);
    for (tried, mesh) in &mutants {
        let result = catch_unwind(AssertUnwindSafe(|| {
            let _ = mesh_mass_properties(mesh, 150.0);
            let _ = decompose_and_measure(mesh, &params);
        }));
        assert!(result.is_ok(), "geometry panicked on an accepted mesh (mutant {tried})");
    }
    eprintln!("{} accepted broken meshes decomposed without a panic", mutants.len());
    assert!(!mutants.is_empty());
}

/// The one crash fuzzing found: mutant 18 730 (seed 10) of the real mug declares a dataset so
/// large that hdf5-pure's allocation aborted the process. It is now refused by name.
#[test]
fn the_corrupt_size_field_found_by_fuzzing_is_an_error() {
    let Some(acronym) = common::acronym_root() else {
        eprintln!("skipped: no ACRONYM dev set (set MJGRASP_ACRONYM)");
        return;
    };
    let real = std::fs::read(acronym.join("grasps").join(format!("{}.h5", common::MUG))).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let mutant = (0..=18_730).map(|_| mutate(&real, &mut rng)).last().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Mug_corrupt_1.0.h5");
    std::fs::write(&path, mutant).unwrap();
    let err = format!("{:#}", read_acronym(&path, &acronym).unwrap_err());
    assert!(err.contains("Mug_corrupt_1.0.h5") && err.contains("corrupt file"), "{err}");
}

/// Broken meshes the OBJ reader accepts go through CoACD (C++) in a child process: each gives
/// parts or an error, and none ends the caller.
#[test]
fn accepted_broken_meshes_through_coacd_never_end_the_caller() {
    use mjgrasp::geometry::decomposition::{CoacdParams, DecompositionParams, child};
    // Light settings: the point is what survives, not the quality of the parts.
    let params = DecompositionParams::Coacd(CoacdParams { preprocess_resolution: 20, sample_resolution: 300, mcts_iterations: 20, ..CoacdParams::default() });
    let program = Path::new(env!("CARGO_BIN_EXE_mjgrasp"));
    // A C++ run per mesh: half as many as the Rust geometry gets.
    let (mut decomposed, mut failed) = (0, 0);
    for (tried, mesh) in accepted_mesh_mutants("Cylinder/demo_cylinder.obj", 11, iterations() / 40) {
        match child::decompose(program, &[], &mesh, &params, 1) {
            Ok(Ok(parts)) => {
                assert!(!parts.hulls.hulls.is_empty());
                decomposed += 1;
            }
            Ok(Err(why)) => {
                eprintln!("mutant {tried}: CoACD failed: {why}");
                failed += 1;
            }
            Err(e) => {
                eprintln!("mutant {tried}: {e:#}");
                failed += 1;
            }
        }
    }
    eprintln!("{decomposed} accepted broken meshes decomposed by CoACD, {failed} refused, none ended the caller");
    assert!(decomposed > 0);
}
