//! A model comparison that needs no data: the demo objects labelled by a protocol run, and three
//! "models" of known quality — the labelled-good grasps, the same with pose noise, and uniformly
//! random poses — written as `[N,4,4]` .npy files with a manifest for `eval --manifest`.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use anyhow::Result;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::batch::evaluate;
use crate::geometry::pose::Pose;
use crate::inputs::dataset::object_stem;
use crate::inputs::grasp_file::write_npy;
use crate::report::RESULTS_FILE;
use crate::spec::RunSpec;

/// Pose noise of the "noisy" model: σ of each translation component (m) and of the rotation angle (rad).
const NOISE: (f64, f64) = (0.02, 0.3);
/// Grasps per object and model.
const PER_MODEL: usize = 20;

/// Writes the demo data set labelled by the `lift` protocol under `root`, and the three models
/// under `root/models`; returns the manifest's path.
pub fn write_demo_models(root: &Path, grasps_per_object: usize, seed: u64, threads: usize, cache_dir: Option<PathBuf>) -> Result<PathBuf> {
    let objects = super::write_demo_dataset(root, grasps_per_object, seed)?;
    let labelling = root.join("labelling");
    let spec = RunSpec { dataset: Some(root.to_path_buf()), threads: Some(threads), seed, cache: cache_dir, quiet: true, ..RunSpec::new(&labelling) };
    for run in spec.runs()? {
        evaluate(&run)?;
    }
    let mut labels: HashMap<String, Vec<bool>> = HashMap::new();
    crate::report::jsonl::for_each_record(&labelling.join(RESULTS_FILE), |r, _| {
        let of_object = labels.entry(r.object.clone()).or_insert_with(|| vec![false; grasps_per_object]);
        of_object[r.grasp_index] = r.success;
        Ok(())
    })?;
    super::write_demo_dataset_labelled(root, grasps_per_object, seed, &labels)?;

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut manifest: BTreeMap<&str, BTreeMap<String, String>> = BTreeMap::new();
    for h5 in &objects {
        let object = crate::inputs::acronym::read_acronym(h5, root)?;
        let good: Vec<Pose> =
            object.grasps.iter().zip(object.labels.as_deref().unwrap_or(&[])).filter(|(_, ok)| **ok).map(|(g, _)| *g).take(PER_MODEL).collect();
        if good.is_empty() {
            continue;
        }
        let noisy: Vec<Pose> = good.iter().map(|g| perturbed(g, &mut rng)).collect();
        let centre = good.iter().map(|g| g.translation.vector).sum::<Vector3<f64>>() / good.len() as f64;
        let random: Vec<Pose> = (0..good.len()).map(|_| random_pose(&centre, &mut rng)).collect();
        for (model, poses) in [("good", &good), ("noisy", &noisy), ("random", &random)] {
            let file = format!("{model}/{}.npy", object_stem(h5));
            let path = root.join("models").join(&file);
            std::fs::create_dir_all(path.parent().expect("model folder"))?;
            write_npy(&path, poses)?;
            manifest.entry(model).or_default().insert(object_stem(h5), file);
        }
    }
    let json =
        serde_json::json!({ "models": manifest.iter().map(|(m, g)| (m.to_string(), serde_json::json!({ "grasps": g }))).collect::<serde_json::Map<_, _>>() });
    let path = root.join("models/manifest.json");
    crate::atomic::write_atomic(&path, &serde_json::to_vec_pretty(&json)?)?;
    Ok(path)
}

fn gaussian(rng: &mut impl Rng) -> f64 {
    // Box–Muller.
    let (u, v): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn perturbed(g: &Pose, rng: &mut impl Rng) -> Pose {
    let shift = Vector3::from_fn(|_, _| NOISE.0 * gaussian(rng));
    let axis = Vector3::from_fn(|_, _| gaussian(rng)).normalize();
    let turn = UnitQuaternion::from_scaled_axis(axis * NOISE.1 * gaussian(rng));
    Pose::from_parts(Translation3::from(g.translation.vector + shift), g.rotation * turn)
}

/// A hand pose uniform in orientation, its flange within 15 cm of `centre`.
fn random_pose(centre: &Vector3<f64>, rng: &mut impl Rng) -> Pose {
    let offset = Vector3::from_fn(|_, _| rng.random_range(-0.15..0.15));
    let q = nalgebra::Quaternion::new(gaussian(rng), gaussian(rng), gaussian(rng), gaussian(rng));
    Pose::from_parts(Translation3::from(centre + offset), UnitQuaternion::from_quaternion(q))
}
