//! Rigid poses (SE(3)) and their validation. Grasp files store 4×4 homogeneous matrices; a
//! matrix is accepted when it is finite, its bottom row is [0 0 0 1] and its rotation block R
//! satisfies max|RᵀR − I| ≤ [`ORTHONORMAL_TOLERANCE`] with det R > 0. Accepted rotations are
//! projected onto SO(3) (nearest rotation), which only removes rounding noise of that size.

use anyhow::{Result, bail};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

pub type Pose = Isometry3<f64>;

/// Largest entry of |RᵀR − I| accepted (float32 exports reach ~1e-6; 1e-3 is ~0.06°).
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-3;

/// Builds poses from a flat row-major buffer of shape `[N, 4, 4]`.
pub fn poses_from_rows(values: &[f64], shape: &[usize]) -> Result<Vec<Pose>> {
    if shape.len() != 3 || shape[1] != 4 || shape[2] != 4 {
        bail!("expected shape [N, 4, 4], found {shape:?}");
    }
    if values.len() != shape[0] * 16 {
        bail!("shape {shape:?} does not match {} values", values.len());
    }
    values.chunks_exact(16).enumerate().map(|(i, m)| pose_from_matrix(&Matrix4::from_row_slice(m)).map_err(|e| anyhow::anyhow!("grasp {i}: {e}"))).collect()
}

/// Validates a homogeneous matrix and turns it into a pose.
pub fn pose_from_matrix(m: &Matrix4<f64>) -> Result<Pose> {
    if m.iter().any(|v| !v.is_finite()) {
        bail!("matrix has NaN or infinite entries");
    }
    let bottom = m.fixed_view::<1, 4>(3, 0);
    if (bottom - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).abs().max() > 1e-6 {
        let row = format!("[{} {} {} {}]", bottom[0], bottom[1], bottom[2], bottom[3]);
        let last_column_is_homogeneous = (0..3).all(|i| m[(i, 3)].abs() <= 1e-6) && (m[(3, 3)] - 1.0).abs() <= 1e-6;
        if last_column_is_homogeneous {
            bail!("bottom row is {row}, expected [0 0 0 1]: is the matrix transposed (translation in the bottom row, as column-major writers store it)?");
        }
        bail!("bottom row is {row}, expected [0 0 0 1]");
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
    let deviation = (r.transpose() * r - Matrix3::identity()).abs().max();
    if deviation > ORTHONORMAL_TOLERANCE {
        bail!("rotation is not orthonormal (max |RᵀR − I| = {deviation:.2e}, det = {:.3}; tolerance {ORTHONORMAL_TOLERANCE:.0e})", r.determinant());
    }
    if r.determinant() <= 0.0 {
        bail!(
            "rotation is a reflection (det = {:.3}): a left-handed frame, one axis flipped; a gripper pose needs det +1 (flip one axis back)",
            r.determinant()
        );
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&nearest_rotation(&r));
    let t = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Isometry3::from_parts(Translation3::from(t), rotation))
}

/// The rotation nearest to `r` (its polar factor U·Vᵀ; det r > 0). nalgebra's
/// `Rotation3::from_matrix` iterates from the identity and stays there for an exact half-turn
/// (a symmetric R), which ACRONYM stores for about one grasp in eighty.
fn nearest_rotation(r: &Matrix3<f64>) -> Rotation3<f64> {
    let svd = r.svd(true, true);
    let (u, v_t) = (svd.u.expect("computed"), svd.v_t.expect("computed"));
    Rotation3::from_matrix_unchecked(u * v_t)
}

/// Position and rotation error between two poses: (metres, radians).
pub fn pose_difference(a: &Pose, b: &Pose) -> (f64, f64) {
    let delta = a.inverse() * b;
    (delta.translation.vector.norm(), delta.rotation.angle())
}

/// MuJoCo's quaternion order (w, x, y, z).
pub fn mj_quat(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// A pose from a MuJoCo position and (w, x, y, z) quaternion.
pub fn pose_from_mj(pos: &[f64; 3], quat: &[f64; 4]) -> Pose {
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(quat[0], quat[1], quat[2], quat[3]));
    Isometry3::from_parts(Translation3::new(pos[0], pos[1], pos[2]), q)
}

pub trait RowMajor {
    fn to_row_major(&self) -> [f64; 16];
}

impl RowMajor for Pose {
    fn to_row_major(&self) -> [f64; 16] {
        let m = self.to_homogeneous();
        let mut out = [0.0; 16];
        for r in 0..4 {
            for c in 0..4 {
                out[r * 4 + c] = m[(r, c)];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_rounded_rotation_and_rejects_shear() {
        let mut m = Matrix4::identity();
        m[(0, 1)] = 1e-5;
        assert!(pose_from_matrix(&m).is_ok());
        m[(0, 1)] = 0.1;
        let err = pose_from_matrix(&m).unwrap_err().to_string();
        assert!(err.contains("not orthonormal"), "{err}");
    }

    #[test]
    fn rejects_nan_and_bad_shape_and_names_reflections_and_transposes() {
        let mut m = Matrix4::identity();
        m[(1, 3)] = f64::NAN;
        assert!(pose_from_matrix(&m).unwrap_err().to_string().contains("NaN"));
        let mut m = Matrix4::identity();
        m[(2, 2)] = -1.0;
        assert!(pose_from_matrix(&m).unwrap_err().to_string().starts_with("rotation is a reflection (det = -1.000)"));
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<1, 3>(3, 0).copy_from(&nalgebra::RowVector3::new(0.1, 0.0, 0.2));
        let e = pose_from_matrix(&m).unwrap_err().to_string();
        assert!(e.contains("bottom row is [0.1 0 0.2 1], expected [0 0 0 1]: is the matrix transposed"), "{e}");
        assert!(poses_from_rows(&[0.0; 12], &[1, 3, 4]).unwrap_err().to_string().contains("[N, 4, 4]"));
    }

    #[test]
    fn half_turns_keep_their_orientation() {
        // A half-turn about n is 2nnᵀ − I, an exactly symmetric matrix, as ACRONYM stores some;
        // the old conversion left about one in eight of them at the identity.
        for i in 0..200 {
            let (a, b) = (0.1 * i as f64, 0.37 * i as f64);
            let n = Vector3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos());
            let r: Matrix3<f64> = 2.0 * n * n.transpose() - Matrix3::identity();
            let mut m = Matrix4::identity();
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
            let pose = pose_from_matrix(&m).unwrap();
            assert!((pose.rotation.to_rotation_matrix().into_inner() - r).abs().max() < 1e-9, "half-turn about {n}");
        }
    }

    #[test]
    fn row_major_round_trip() {
        let pose = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.3, 0.2, -0.1));
        let rows = pose.to_row_major();
        let back = poses_from_rows(&rows, &[1, 4, 4]).unwrap()[0];
        let (dp, da) = pose_difference(&pose, &back);
        assert!(dp < 1e-12 && da < 1e-9);
    }
}
