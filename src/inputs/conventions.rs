//! Grasp layouts of generators other than ACRONYM's `[N,4,4]`, each a named preset that turns its
//! rows into poses of the ACRONYM hand frame (origin at the flange, +z approach, fingers on ±x):
//! - `graspldm`: `[N,6]` rows `[tx, ty, tz, p1, p2, p3]`, p the modified Rodrigues parameters of
//!   the rotation (GraspLDM), already in the ACRONYM frame;
//! - `graspnet`: `[N,17]` GraspNet-1Billion rows `[score, width, height, depth, R (9, row-major),
//!   t (3), object_id]`. Its gripper frame has +x approach and the fingers on ±y, and t lies
//!   `depth` behind the fingertips; the flange is 0.1122 m (ACRONYM's fingertip) behind them;
//! - `graspgen`: GraspGen's `isaac_grasp` YAML (`grasps: {name: {position: [x, y, z],
//!   orientation: {w, xyz: [x, y, z]}, confidence}}`), in the ACRONYM frame (GraspGen's Franka
//!   convention); the confidence is kept as the score;
//! - `pose-quat`: `[N,7]` or `[N,8]` rows `[x, y, z, qw, qx, qy, qz (, score)]` in the ACRONYM frame
//!   (`.csv` with an optional header line, `.json` list of rows, or `.npy`).
//!
//! Every pose is validated as [`crate::geometry::pose::pose_from_matrix`] does.

use anyhow::{Result, bail};
use nalgebra::{Matrix3, Matrix4, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::pose::{Pose, pose_from_matrix};

/// How the rows of a grasp file map to ACRONYM hand poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GraspFormat {
    /// `[N,4,4]` homogeneous matrices in the ACRONYM frame (SE(3)-DiffusionFields, CGDF, GraspLDM's matrices).
    Acronym,
    /// `[N,6]` rows of translation and modified Rodrigues parameters.
    Graspldm,
    /// `[N,17]` GraspNet-1Billion rows.
    Graspnet,
    /// GraspGen's `isaac_grasp` YAML.
    Graspgen,
    /// `[N,7|8]` rows of position, quaternion (w first) and an optional score.
    PoseQuat,
}

/// Converts `rows` (`values` row-major, `width` per row) into poses and optional scores; GraspNet
/// rows are placed by the gripper's `fingertip_depth` along the approach axis.
pub fn convert_rows(format: GraspFormat, values: &[f64], shape: &[usize], fingertip_depth: f64) -> Result<(Vec<Pose>, Option<Vec<f64>>)> {
    let width = match (format, shape) {
        (GraspFormat::Graspldm, [_, 6]) => 6,
        (GraspFormat::Graspnet, [_, 17]) => 17,
        (GraspFormat::PoseQuat, [_, w @ (7 | 8)]) => *w,
        (GraspFormat::Acronym | GraspFormat::Graspgen, _) => bail!("internal: {} is not a row layout", format.name()),
        _ => bail!("format {} expects {}, found shape {shape:?}", format.name(), format.expected_shape()),
    };
    let mut poses = Vec::with_capacity(values.len() / width);
    let mut scores = Vec::new();
    for (i, row) in values.chunks_exact(width).enumerate() {
        if row.iter().any(|v| !v.is_finite()) {
            bail!("grasp {i}: NaN or infinite entries");
        }
        let (matrix, score) = match format {
            GraspFormat::Graspldm => (graspldm(row), None),
            GraspFormat::Graspnet => (graspnet(row, fingertip_depth), Some(row[0])),
            GraspFormat::PoseQuat => (pose_quat(row).map_err(|e| anyhow::anyhow!("grasp {i}: {e}"))?, row.get(7).copied()),
            GraspFormat::Acronym | GraspFormat::Graspgen => unreachable!(),
        };
        poses.push(pose_from_matrix(&matrix).map_err(|e| anyhow::anyhow!("grasp {i}: {e}"))?);
        scores.extend(score);
    }
    Ok((poses, (!scores.is_empty()).then_some(scores)))
}

impl GraspFormat {
    pub fn name(self) -> &'static str {
        match self {
            GraspFormat::Acronym => "acronym",
            GraspFormat::Graspldm => "graspldm",
            GraspFormat::Graspnet => "graspnet",
            GraspFormat::Graspgen => "graspgen",
            GraspFormat::PoseQuat => "pose-quat",
        }
    }

    fn expected_shape(self) -> &'static str {
        match self {
            GraspFormat::Acronym => "[N,4,4]",
            GraspFormat::Graspldm => "[N,6] rows [t, MRP]",
            GraspFormat::Graspnet => "[N,17] GraspNet-1Billion rows",
            GraspFormat::Graspgen => "an isaac_grasp YAML file",
            GraspFormat::PoseQuat => "[N,7] or [N,8] rows [x,y,z,qw,qx,qy,qz(,score)]",
        }
    }
}

fn homogeneous(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(rotation);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(translation);
    m
}

/// q = ((1 − |p|²), 2p) / (1 + |p|²).
fn graspldm(row: &[f64]) -> Matrix4<f64> {
    let p = Vector3::new(row[3], row[4], row[5]);
    let n2 = p.norm_squared();
    let q = Quaternion::new(1.0 - n2, 2.0 * p.x, 2.0 * p.y, 2.0 * p.z) / (1.0 + n2);
    let rotation = UnitQuaternion::new_unchecked(q).to_rotation_matrix().into_inner();
    homogeneous(&rotation, &Vector3::new(row[0], row[1], row[2]))
}

/// ACRONYM axes from GraspNet's: x_A = y_G (closing), y_A = z_G, z_A = x_G (approach); the
/// frame's origin lies `fingertip_depth` behind the fingertips, which are `depth` past t.
fn graspnet(row: &[f64], fingertip_depth: f64) -> Matrix4<f64> {
    let r_g = Matrix3::from_row_slice(&row[4..13]);
    let t_g = Vector3::new(row[13], row[14], row[15]);
    let depth = row[3];
    let axes = Matrix3::from_columns(&[Vector3::y(), Vector3::z(), Vector3::x()]);
    let r_a = r_g * axes;
    let approach = r_g.column(0).into_owned();
    let flange = t_g + approach * (depth - fingertip_depth);
    homogeneous(&r_a, &flange)
}

fn pose_quat(row: &[f64]) -> Result<Matrix4<f64>> {
    let q = Quaternion::new(row[3], row[4], row[5], row[6]);
    let norm = q.norm();
    if (norm - 1.0).abs() > 1e-3 {
        bail!("quaternion norm {norm:.4} is not 1 (order is w, x, y, z)");
    }
    let pose = Pose::from_parts(Translation3::new(row[0], row[1], row[2]), UnitQuaternion::from_quaternion(q));
    Ok(pose.to_homogeneous())
}

/// The gripper an `isaac_grasp` YAML names at its top level (`gripper: robotiq_2f_140`), if any.
/// The format itself has only advisory frame names; GraspGen and mjgrasp's demo write `gripper`.
pub fn isaac_grasp_gripper(text: &str) -> Result<Option<String>> {
    use yaml_rust2::{Yaml, YamlLoader};
    let docs = YamlLoader::load_from_str(text).map_err(|e| anyhow::anyhow!("not YAML: {e}"))?;
    match docs.first().map(|d| &d["gripper"]) {
        None | Some(Yaml::BadValue) | Some(Yaml::Null) => Ok(None),
        Some(Yaml::String(name)) => Ok(Some(name.clone())),
        Some(other) => bail!("`gripper` is {other:?}, not a name"),
    }
}

/// GraspGen's `isaac_grasp` YAML as pose-quat rows `[x, y, z, qw, qx, qy, qz, confidence]`.
pub fn isaac_grasp_rows(text: &str) -> Result<Vec<Vec<f64>>> {
    use yaml_rust2::{Yaml, YamlLoader};
    let docs = YamlLoader::load_from_str(text).map_err(|e| anyhow::anyhow!("not YAML: {e}"))?;
    let Some(Yaml::Hash(grasps)) = docs.first().map(|d| &d["grasps"]) else {
        bail!("no `grasps` mapping (expected GraspGen's isaac_grasp layout)");
    };
    let number = |y: &Yaml| y.as_f64().or_else(|| y.as_i64().map(|i| i as f64));
    grasps
        .iter()
        .map(|(name, g)| {
            let label = name.as_str().map_or_else(|| format!("{name:?}"), str::to_string);
            let triple = |y: &Yaml| -> Option<[f64; 3]> {
                let v = y.as_vec()?;
                (v.len() == 3).then_some(())?;
                Some([number(&v[0])?, number(&v[1])?, number(&v[2])?])
            };
            let position = triple(&g["position"]).ok_or_else(|| anyhow::anyhow!("grasp {label}: `position` is not [x, y, z]"))?;
            let xyz = triple(&g["orientation"]["xyz"]).ok_or_else(|| anyhow::anyhow!("grasp {label}: `orientation.xyz` is not [x, y, z]"))?;
            let w = number(&g["orientation"]["w"]).ok_or_else(|| anyhow::anyhow!("grasp {label}: `orientation.w` missing"))?;
            let confidence = match &g["confidence"] {
                Yaml::BadValue => 1.0,
                c => number(c).ok_or_else(|| anyhow::anyhow!("grasp {label}: `confidence` is not a number"))?,
            };
            Ok(vec![position[0], position[1], position[2], w, xyz[0], xyz[1], xyz[2], confidence])
        })
        .collect()
}

/// A generator's own gripper frame: where the gripper's frame in mjgrasp (its `mjcf/` model's
/// `hand` frame) lies in the generator's. Each pose T read is turned into T · C,
/// C = (rotation, translation). Named presets (`--convention NAME`, docs/grippers.md) or a file:
///
/// ```json
/// {"name": "robotiq-like", "gripper": "robotiq-2f-85", "rotation": [[0,1,0],[0,0,1],[1,0,0]], "translation": [0, 0, -0.03]}
/// ```
/// `rotation` rows are row-major; its columns are the gripper frame's axes in the generator's.
/// `gripper`, when given, is the gripper the convention is for: a run with another is refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameConvention {
    pub name: String,
    #[serde(default)]
    pub gripper: Option<String>,
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
    /// The convention file it was read from (a named convention has none).
    #[serde(skip)]
    pub file: Option<std::path::PathBuf>,
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The named conventions: (name, gripper, rotation, translation, where it comes from).
/// A named convention: name, gripper, rotation, translation, where it comes from.
pub type ConventionPreset = (&'static str, &'static str, [[f64; 3]; 3], [f64; 3], &'static str);

pub const CONVENTION_PRESETS: [ConventionPreset; 5] = [
    ("acronym", "franka", IDENTITY, [0.0; 3], "ACRONYM's panda frame: origin at the flange, +z approach, fingers on ±x"),
    ("graspgen-franka-panda", "franka", IDENTITY, [0.0; 3], "GraspGen config/grippers/franka_panda.yaml: ACRONYM's frame (offset identity, depth 0.1053)"),
    (
        "graspgen-robotiq-2f-85",
        "robotiq-2f-85",
        IDENTITY,
        [0.0; 3],
        "GraspGen config/grippers/robotiq_2f_85.yaml: base frame, +z approach, closing along x, pads at z 0.1303",
    ),
    (
        "graspgen-robotiq-2f-140",
        "robotiq-2f-140",
        IDENTITY,
        [0.0; 3],
        "GraspGen config/grippers/robotiq_2f_140.yaml: base frame, +z approach, closing along x, pads at z 0.195",
    ),
    // CGDF's DA2 marker (se3dif/visualization/grasp_visualization.py, create_gripper_marker_da2):
    // fingers on ±x from the palm to 67.5 mm along +y, 85 mm apart. The 2F-85's axes in it:
    // x = x, y = −z, z (approach) = y; its origin 0.15615 − 0.0675 m behind the palm, so that the
    // fingertips meet.
    (
        "cgdf",
        "robotiq-2f-85",
        [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
        [0.0, -0.08865, 0.0],
        "CGDF's demo on DA2: approach +y, origin at the palm, 67.5 mm fingers, 85 mm opening",
    ),
];

impl FrameConvention {
    /// A named convention, or a convention file.
    pub fn resolve(text: &str) -> Result<FrameConvention> {
        match CONVENTION_PRESETS.iter().find(|p| p.0 == text) {
            Some(&(name, gripper, rotation, translation, _)) => {
                Ok(FrameConvention { name: name.into(), gripper: Some(gripper.into()), rotation, translation, file: None })
            }
            None if std::path::Path::new(text).is_file() => FrameConvention::read(std::path::Path::new(text)),
            None => bail!("{text}: neither a named convention ({}) nor a convention file", CONVENTION_PRESETS.map(|p| p.0).join(", ")),
        }
    }

    pub fn read(path: &std::path::Path) -> Result<FrameConvention> {
        use anyhow::Context;
        let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read convention", path.display()))?;
        let convention: FrameConvention =
            serde_json::from_str(&text).with_context(|| format!("{}: not a frame convention ({{name, rotation 3×3, translation}})", path.display()))?;
        convention.offset().with_context(|| format!("{}: convention {}", path.display(), convention.name))?;
        Ok(FrameConvention { file: Some(path.to_path_buf()), ..convention })
    }

    /// C as a pose; its rotation must be a proper rotation.
    fn offset(&self) -> Result<Pose> {
        let rotation = Matrix3::from_fn(|r, c| self.rotation[r][c]);
        pose_from_matrix(&homogeneous(&rotation, &Vector3::from(self.translation)))
    }

    pub fn apply(&self, poses: &mut [Pose]) -> Result<()> {
        let offset = self.offset()?;
        poses.iter_mut().for_each(|p| *p *= offset);
        Ok(())
    }
}
