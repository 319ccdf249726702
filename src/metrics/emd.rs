//! Earth Mover's Distance between grasp sets (notes §3c, SE(3)-DiffusionFields' measure): the mean
//! cost of an exact one-to-one assignment, cost = w_t‖p_a − p_b‖ + w_r(1 − cos θ), θ the angle of
//! R_aᵀR_b. The published code indexed its translation and rotation matrices transposed to each
//! other; here both are cost[a][b]. Against a dataset it is bootstrapped: each episode draws as
//! many dataset grasps (with replacement) as the set has.

use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::pose::Pose;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmdParams {
    /// Weight of the translation term, per metre.
    pub translation_weight: f64,
    /// Weight of the rotation term 1 − cos θ.
    pub rotation_weight: f64,
    /// Count a grasp and its 180° turn about the approach axis (z) as the same grasp (a parallel
    /// jaw is symmetric).
    pub symmetric: bool,
    /// Bootstrap episodes.
    pub episodes: usize,
}

impl Default for EmdParams {
    fn default() -> Self {
        EmdParams { translation_weight: 1.0, rotation_weight: 1.0, symmetric: false, episodes: 1000 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmdStats {
    pub mean: f64,
    pub std: f64,
    pub episodes: usize,
    /// Grasps per side in each episode.
    pub grasps: usize,
}

/// Cost of matching grasp `a` to grasp `b`.
pub fn grasp_cost(a: &Pose, b: &Pose, params: &EmdParams) -> f64 {
    let cost = |b: &Pose| {
        let translation = (a.translation.vector - b.translation.vector).norm();
        let angle = (a.rotation.inverse() * b.rotation).angle();
        params.translation_weight * translation + params.rotation_weight * (1.0 - angle.cos())
    };
    if params.symmetric {
        let flipped = b * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        cost(b).min(cost(&flipped))
    } else {
        cost(b)
    }
}

/// Mean matched cost of the exact assignment between two sets of equal size.
pub fn emd(a: &[Pose], b: &[Pose], params: &EmdParams) -> Result<f64, String> {
    if a.len() != b.len() || a.is_empty() {
        return Err(format!("EMD needs two non-empty sets of one size ({} and {})", a.len(), b.len()));
    }
    let n = a.len();
    let cost: Vec<f64> = a.iter().flat_map(|x| b.iter().map(move |y| (x, y))).map(|(x, y)| grasp_cost(x, y, params)).collect();
    let total = lsap::get_assigned_cost(n, n, &cost, false).map_err(|e| format!("assignment failed: {e}"))?;
    Ok(total / n as f64)
}

/// EMD of `set` against `dataset` over `params.episodes` bootstrap draws of `set.len()` dataset
/// grasps each.
pub fn emd_to_dataset(set: &[Pose], dataset: &[Pose], params: &EmdParams, rng: &mut impl Rng) -> Result<EmdStats, String> {
    if dataset.is_empty() {
        return Err("the dataset side has no grasps".into());
    }
    let values = (0..params.episodes)
        .map(|_| {
            let draw: Vec<Pose> = (0..set.len()).map(|_| dataset[rng.random_range(0..dataset.len())]).collect();
            emd(set, &draw, params)
        })
        .collect::<Result<Vec<f64>, String>>()?;
    Ok(stats(&values, set.len()))
}

/// The "EMD-DD" baseline: one fixed draw of `n` dataset grasps against fresh draws.
pub fn emd_dataset_baseline(dataset: &[Pose], n: usize, params: &EmdParams, rng: &mut impl Rng) -> Result<EmdStats, String> {
    if dataset.is_empty() || n == 0 {
        return Err("the dataset side has no grasps".into());
    }
    let fixed: Vec<Pose> = (0..n).map(|_| dataset[rng.random_range(0..dataset.len())]).collect();
    emd_to_dataset(&fixed, dataset, params, rng)
}

fn stats(values: &[f64], grasps: usize) -> EmdStats {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
    EmdStats { mean, std: variance.sqrt(), episodes: values.len(), grasps }
}

#[cfg(test)]
mod tests {
    use nalgebra::Translation3;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn random_set(n: usize, seed: u64) -> Vec<Pose> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let t = Vector3::from_fn(|_, _| rng.random_range(-0.1..0.1));
                let r = UnitQuaternion::from_euler_angles(rng.random_range(-3.0..3.0), rng.random_range(-1.5..1.5), rng.random_range(-3.0..3.0));
                Pose::from_parts(Translation3::from(t), r)
            })
            .collect()
    }

    #[test]
    fn identical_sets_are_at_zero() {
        let set = random_set(40, 1);
        let mut shuffled = set.clone();
        shuffled.reverse();
        assert!(emd(&set, &shuffled, &EmdParams::default()).unwrap().abs() < 1e-12);
    }

    /// Shifted by 3 cm the optimal matching is the identity (for well-spread sets), so the EMD is
    /// exactly the shift; with a translation weight of 2 it doubles.
    #[test]
    fn a_shifted_set_is_at_the_shift() {
        let set: Vec<Pose> = (0..20).map(|i| Pose::translation(0.5 * i as f64, 0.0, 0.0)).collect();
        let shifted: Vec<Pose> = set.iter().map(|p| Translation3::new(0.0, 0.03, 0.0) * p).collect();
        assert!((emd(&set, &shifted, &EmdParams::default()).unwrap() - 0.03).abs() < 1e-12);
        let weighted = EmdParams { translation_weight: 2.0, ..EmdParams::default() };
        assert!((emd(&set, &shifted, &weighted).unwrap() - 0.06).abs() < 1e-12);
        // A quarter turn of every grasp costs 1 − cos 90° = 1 on top.
        let turned: Vec<Pose> = shifted.iter().map(|p| p * UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2)).collect();
        assert!((emd(&set, &turned, &EmdParams::default()).unwrap() - 1.03).abs() < 1e-12);
    }

    #[test]
    fn the_symmetric_option_maps_a_flipped_set_to_zero() {
        let set = random_set(30, 2);
        let flipped: Vec<Pose> = set.iter().map(|p| p * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)).collect();
        assert!(emd(&set, &flipped, &EmdParams::default()).unwrap() > 0.1, "without the option a flip is a 180° turn");
        let symmetric = EmdParams { symmetric: true, ..EmdParams::default() };
        assert!(emd(&set, &flipped, &symmetric).unwrap().abs() < 1e-12);
    }

    #[test]
    fn bootstrap_against_the_set_itself_is_small_and_seeded() {
        let dataset = random_set(200, 3);
        let params = EmdParams { episodes: 50, ..EmdParams::default() };
        let a = emd_to_dataset(&dataset[..20], &dataset, &params, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        let b = emd_to_dataset(&dataset[..20], &dataset, &params, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        assert_eq!(a, b);
        let far: Vec<Pose> = dataset[..20].iter().map(|p| Translation3::new(1.0, 0.0, 0.0) * p).collect();
        let c = emd_to_dataset(&far, &dataset, &params, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        assert!(c.mean > a.mean + 0.5, "{c:?} vs {a:?}");
    }
}
