//! Every generator layout read from a fixture file gives the poses it was written from; a file
//! of the wrong shape or convention is refused with a message naming it.

use mjgrasp::geometry::pose::Pose;
use mjgrasp::inputs::conventions::GraspFormat;
use mjgrasp::inputs::grasp_file::{read_grasp_file_as, write_npy};

/// The Franka hand's fingertip depth (GraspNet rows are placed by it).
const FRANKA_TIP: f64 = 0.1122;
use nalgebra::{Translation3, UnitQuaternion};

fn poses() -> Vec<Pose> {
    (0..5)
        .map(|i| {
            let f = i as f64;
            Pose::from_parts(Translation3::new(0.01 * f, -0.02, 0.1 + 0.005 * f), UnitQuaternion::from_euler_angles(0.3 * f, -0.2, 0.1 + 0.4 * f))
        })
        .collect()
}

fn assert_same(read: &[Pose], expected: &[Pose]) {
    assert_eq!(read.len(), expected.len());
    for (a, b) in read.iter().zip(expected) {
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-9, "{a} vs {b}");
        assert!(a.rotation.angle_to(&b.rotation) < 1e-9, "{a} vs {b}");
    }
}

fn write_rows_npy(path: &std::path::Path, rows: &[Vec<f64>]) {
    let array = ndarray::Array2::from_shape_vec((rows.len(), rows[0].len()), rows.concat()).unwrap();
    ndarray_npy::write_npy(path, &array).unwrap();
}

#[test]
fn graspldm_translation_and_mrp_rows() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<Vec<f64>> = poses()
        .iter()
        .map(|p| {
            let q = p.rotation.into_inner();
            let q = if q.w < 0.0 { -q } else { q };
            let t = p.translation.vector;
            vec![t.x, t.y, t.z, q.i / (1.0 + q.w), q.j / (1.0 + q.w), q.k / (1.0 + q.w)]
        })
        .collect();
    let path = dir.path().join("graspldm.npy");
    write_rows_npy(&path, &rows);
    assert_same(&read_grasp_file_as(&path, GraspFormat::Graspldm, FRANKA_TIP).unwrap().poses, &poses());
}

#[test]
fn graspnet_rows_change_frame_and_keep_scores() {
    let dir = tempfile::tempdir().unwrap();
    let depth = 0.03;
    let rows: Vec<Vec<f64>> = poses()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let r = p.rotation.to_rotation_matrix().into_inner();
            // GraspNet: x = approach (ACRONYM z), y = closing (ACRONYM x), z = ACRONYM y.
            let (x, y, z) = (r.column(2), r.column(0), r.column(1));
            let centre = p.translation.vector + r.column(2) * (0.1122 - depth);
            let mut row = vec![0.5 + 0.1 * i as f64, 0.08, 0.02, depth];
            for k in 0..3 {
                row.extend([x[k], y[k], z[k]]);
            }
            row.extend([centre.x, centre.y, centre.z, 7.0]);
            row
        })
        .collect();
    let path = dir.path().join("graspnet.npy");
    write_rows_npy(&path, &rows);
    let set = read_grasp_file_as(&path, GraspFormat::Graspnet, FRANKA_TIP).unwrap();
    assert_same(&set.poses, &poses());
    assert_eq!(set.scores.unwrap()[2], 0.7);
}

#[test]
fn pose_quat_csv_with_header_and_json_rows() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<Vec<f64>> = poses()
        .iter()
        .map(|p| {
            let (t, q) = (p.translation.vector, p.rotation.into_inner());
            vec![t.x, t.y, t.z, q.w, q.i, q.j, q.k, 0.9]
        })
        .collect();
    let csv = dir.path().join("grasps.csv");
    let body: Vec<String> = rows.iter().map(|r| r.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(",")).collect();
    std::fs::write(&csv, format!("x,y,z,qw,qx,qy,qz,score\n{}\n", body.join("\n"))).unwrap();
    let set = read_grasp_file_as(&csv, GraspFormat::PoseQuat, FRANKA_TIP).unwrap();
    assert_same(&set.poses, &poses());
    assert_eq!(set.scores.unwrap(), vec![0.9; 5]);
    let json = dir.path().join("grasps.json");
    std::fs::write(&json, serde_json::to_string(&rows).unwrap()).unwrap();
    assert_same(&read_grasp_file_as(&json, GraspFormat::PoseQuat, FRANKA_TIP).unwrap().poses, &poses());
}

#[test]
fn csv_rows_with_a_bad_value_or_width_are_refused_by_line() {
    let dir = tempfile::tempdir().unwrap();
    let (row, file) = ("0,0,0.1,1,0,0,0", dir.path().join("g.csv"));
    std::fs::write(&file, format!("\"x\", y,z,qw,qx,qy,qz\n{row}\n0,0,0.1,1,0,zero,0\n")).unwrap();
    let err = format!("{:#}", read_grasp_file_as(&file, GraspFormat::PoseQuat, FRANKA_TIP).unwrap_err());
    assert!(err.contains("g.csv") && err.contains("line 3") && err.contains("invalid float"), "{err}");
    std::fs::write(&file, format!("{row}\n{row}\n0,0,0.1,1,0,0\n")).unwrap();
    let err = format!("{:#}", read_grasp_file_as(&file, GraspFormat::PoseQuat, FRANKA_TIP).unwrap_err());
    assert!(err.contains("g.csv") && err.contains("row 2 has 6 values, the first has 7"), "{err}");
    std::fs::write(&file, format!(" {row} \r\n\n{row}\r\n")).unwrap();
    assert_eq!(read_grasp_file_as(&file, GraspFormat::PoseQuat, FRANKA_TIP).unwrap().poses.len(), 2, "CRLF, blank lines and padding");
}

#[test]
fn wrong_shapes_and_conventions_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let matrices = dir.path().join("matrices.npy");
    write_npy(&matrices, &poses()).unwrap();
    let err = format!("{:#}", read_grasp_file_as(&matrices, GraspFormat::Graspldm, FRANKA_TIP).unwrap_err());
    assert!(err.contains("matrices.npy") && err.contains("graspldm expects [N,6]") && err.contains("[5, 4, 4]"), "{err}");

    // Quaternions written x, y, z, w by mistake: the "w" column is not a unit quaternion's.
    let xyzw = dir.path().join("xyzw.csv");
    std::fs::write(&xyzw, "0,0,0.1,0.5,0.5,0.5,0.6\n").unwrap();
    let err = format!("{:#}", read_grasp_file_as(&xyzw, GraspFormat::PoseQuat, FRANKA_TIP).unwrap_err());
    assert!(err.contains("xyzw.csv") && err.contains("grasp 0") && err.contains("order is w, x, y, z"), "{err}");

    // A GraspNet row whose rotation is not orthonormal.
    let mut row = vec![1.0, 0.08, 0.02, 0.02, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 0.0];
    let bad = dir.path().join("graspnet.npy");
    write_rows_npy(&bad, &[row.clone()]);
    let err = format!("{:#}", read_grasp_file_as(&bad, GraspFormat::Graspnet, FRANKA_TIP).unwrap_err());
    assert!(err.contains("graspnet.npy") && err.contains("not orthonormal"), "{err}");
    row.truncate(16);
    write_rows_npy(&bad, &[row]);
    let err = format!("{:#}", read_grasp_file_as(&bad, GraspFormat::Graspnet, FRANKA_TIP).unwrap_err());
    assert!(err.contains("expects [N,17]"), "{err}");
}

fn isaac_grasp_yaml(poses: &[Pose]) -> String {
    let mut text = String::from("format: isaac_grasp\nformat_version: 1.0\nobject_file: mug.obj\nobject_scale: 1.0\ngripper_file: franka.yml\ngrasps:\n");
    for (i, p) in poses.iter().enumerate() {
        let (t, q) = (p.translation.vector, p.rotation.into_inner());
        text.push_str(&format!(
            "  grasp_{i}:\n    confidence: {}\n    position: [{:.17e}, {:.17e}, {:.17e}]\n    orientation:\n      w: {:.17e}\n      xyz: [{:.17e}, {:.17e}, {:.17e}]\n",
            0.1 * i as f64, t.x, t.y, t.z, q.w, q.i, q.j, q.k
        ));
    }
    text
}

#[test]
fn graspgen_isaac_grasp_yaml_keeps_order_and_confidence() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grasps.yaml");
    std::fs::write(&path, isaac_grasp_yaml(&poses())).unwrap();
    let set = read_grasp_file_as(&path, GraspFormat::Graspgen, FRANKA_TIP).unwrap();
    assert_same(&set.poses, &poses());
    assert_eq!(set.scores.unwrap()[3], 0.30000000000000004);
    std::fs::write(&path, "grasps:\n  g0:\n    position: [0, 0]\n    orientation: {w: 1, xyz: [0, 0, 0]}\n").unwrap();
    let err = format!("{:#}", read_grasp_file_as(&path, GraspFormat::Graspgen, FRANKA_TIP).unwrap_err());
    assert!(err.contains("grasps.yaml") && err.contains("grasp g0: `position` is not [x, y, z]"), "{err}");
}

/// A generator whose gripper frame has +x approach and its origin 3 cm behind ACRONYM's flange:
/// a convention file maps its poses onto the ACRONYM ones; a non-rotation is refused.
#[test]
fn a_frame_convention_file_maps_another_gripper_frame() {
    use mjgrasp::inputs::conventions::FrameConvention;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robotiq-like.json");
    // Columns: ACRONYM x (closing) = generator y, ACRONYM y = generator z, ACRONYM z (approach) = generator x.
    std::fs::write(&path, r#"{"name": "x-approach", "rotation": [[0,0,1],[1,0,0],[0,1,0]], "translation": [0.03, 0, 0]}"#).unwrap();
    let convention = FrameConvention::read(&path).unwrap();
    let offset = {
        let m = nalgebra::Matrix4::new(0.0, 0.0, 1.0, 0.03, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        mjgrasp::geometry::pose::pose_from_matrix(&m).unwrap()
    };
    let mut generator: Vec<Pose> = poses().iter().map(|p| p * offset.inverse()).collect();
    convention.apply(&mut generator).unwrap();
    assert_same(&generator, &poses());

    std::fs::write(&path, r#"{"name": "sheared", "rotation": [[1,0.3,0],[0,1,0],[0,0,1]], "translation": [0, 0, 0]}"#).unwrap();
    let err = format!("{:#}", FrameConvention::read(&path).unwrap_err());
    assert!(err.contains("robotiq-like.json") && err.contains("not orthonormal"), "{err}");
}
