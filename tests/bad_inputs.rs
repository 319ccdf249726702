//! Bad inputs end in a clear error that names the file and the problem, never a panic.

mod common;

use std::path::Path;

use common::{demo_dataset, mjgrasp, stderr};
use mjgrasp::geometry::pose::Pose;
use mjgrasp::inputs::grasp_file::{read_grasp_file, write_npy};

fn eval_error(dataset: &Path, extra: &[&str]) -> String {
    let out_dir = tempfile::tempdir().unwrap();
    let mut args = vec!["eval", "--dataset", dataset.to_str().unwrap(), "--out", out_dir.path().to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let out = mjgrasp(&args);
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn corrupt_hdf5_is_named_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("grasps").join("Mug_broken_1.0.h5");
    std::fs::create_dir_all(bad.parent().unwrap()).unwrap();
    std::fs::write(&bad, b"this is not HDF5").unwrap();
    let err = eval_error(dir.path(), &[]);
    assert!(err.contains("Mug_broken_1.0.h5") && err.contains("not a readable HDF5"), "{err}");
}

#[test]
fn missing_mesh_is_reported_with_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let root = demo_dataset(dir.path(), 2);
    std::fs::remove_file(root.join("meshes/Box/demo_box.obj")).unwrap();
    let err = eval_error(&root, &[root.join("grasps/Box_demo_box_1.0.h5").to_str().unwrap()]);
    assert!(err.contains("demo_box.obj: mesh file not found"), "{err}");
}

#[test]
fn flat_mesh_is_rejected_as_degenerate() {
    let dir = tempfile::tempdir().unwrap();
    let root = demo_dataset(dir.path(), 2);
    std::fs::write(root.join("meshes/Box/demo_box.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n").unwrap();
    let err = eval_error(&root, &[root.join("grasps/Box_demo_box_1.0.h5").to_str().unwrap()]);
    assert!(err.contains("demo_box.obj: degenerate mesh") && err.contains("flat or tiny"), "{err}");
}

#[test]
fn missing_object_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let root = demo_dataset(dir.path(), 2);
    let err = eval_error(&root, &["/nonexistent/Mug_x_1.0.h5"]);
    assert!(err.contains("/nonexistent/Mug_x_1.0.h5: no such file"), "{err}");
}

fn grasp_file_error(name: &str, contents: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, contents).unwrap();
    let err = format!("{:#}", read_grasp_file(&path).unwrap_err());
    assert!(err.contains(name), "error does not name the file: {err}");
    err
}

fn json_matrix(m: [[f64; 4]; 4]) -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({ "grasps": [m] })).unwrap()
}

#[test]
fn nan_pose_is_rejected() {
    let mut m = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    m[0][3] = f64::NAN;
    // JSON has no NaN: write it as an .npy instead.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.npy");
    let mut values = vec![0.0f64; 16];
    for r in 0..4 {
        for c in 0..4 {
            values[r * 4 + c] = m[r][c];
        }
    }
    let array = ndarray::Array3::from_shape_vec((1, 4, 4), values).unwrap();
    ndarray_npy::write_npy(&path, &array).unwrap();
    let err = format!("{:#}", read_grasp_file(&path).unwrap_err());
    assert!(err.contains("nan.npy") && err.contains("grasp 0") && err.contains("NaN"), "{err}");
}

#[test]
fn sheared_rotation_is_rejected() {
    let m = [[1.0, 0.2, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let err = grasp_file_error("sheared.json", &json_matrix(m));
    assert!(err.contains("not orthonormal"), "{err}");
}

#[test]
fn wrong_shape_npy_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.npy");
    ndarray_npy::write_npy(&path, &ndarray::Array3::<f64>::zeros((5, 3, 4))).unwrap();
    let err = format!("{:#}", read_grasp_file(&path).unwrap_err());
    assert!(err.contains("short.npy") && err.contains("expected shape [N, 4, 4], found [5, 3, 4]"), "{err}");
}

#[test]
fn malformed_json_and_missing_file_are_named() {
    let err = grasp_file_error("broken.json", b"{\"grasps\": [[1, 2]]}");
    assert!(err.contains("4×4"), "{err}");
    let err = format!("{:#}", read_grasp_file(Path::new("/nonexistent/g.npy")).unwrap_err());
    assert!(err.contains("/nonexistent/g.npy: grasp file not found"), "{err}");
}

#[test]
fn valid_grasp_files_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let poses = vec![Pose::translation(0.1, 0.0, 0.2), Pose::rotation(nalgebra::Vector3::new(0.0, 0.3, 0.0))];
    let path = dir.path().join("ok.npy");
    write_npy(&path, &poses).unwrap();
    let read = read_grasp_file(&path).unwrap();
    assert_eq!(read.poses.len(), 2);
    assert!((read.poses[1].rotation.angle() - 0.3).abs() < 1e-12);
}
