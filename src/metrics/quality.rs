//! Per-grasp quality: singular values of G, force closure by the thesis's three tests done
//! right, the published counting rule kept apart, and the Ferrari–Canny ε.

use nalgebra::Vector6;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::metrics::closure::{epsilon, hull_facets, inside, origin_strictly_inside, resisted_count};
use crate::metrics::contact::{Contact, merge_nearby};
use crate::metrics::grasp_matrix::{MatrixForm, grasp_matrix, rank, singular_values};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QualityParams {
    pub matrix: MatrixForm,
    /// Which contacts count.
    pub contacts: ContactSource,
    /// Contacts closer than this (m), with normals within `merge_angle` (rad), count as one.
    pub merge_distance: f64,
    pub merge_angle: f64,
    /// Torques are divided by this length.
    pub torque_length: TorqueLength,
    /// Test (a): the origin must lie this far inside the hull (ε ≥ margin).
    pub hull_margin: f64,
    /// Test (b): σ_min of G at least this.
    pub min_singular_value: f64,
    /// Test (c): this many random wrenches U[−1, 1]⁶ must each be balanced by λ ≥ 0.
    pub random_wrenches: usize,
    /// The published hull check also wants this many random points of [−box, box]⁶ inside.
    pub published_hull_points: usize,
    pub published_hull_box: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactSource {
    /// Finger–object contacts only.
    Fingers,
    /// Every hand–object contact, palm included (the thesis takes all contacts unfiltered).
    Hand,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TorqueLength {
    /// The radius of the object's bounding sphere about its COM (torques become forces at the
    /// object's far edge, the usual Ferrari–Canny scaling).
    ObjectRadius,
    /// A fixed length; 1 m leaves torques in N·m, as the thesis does.
    Fixed { metres: f64 },
}

/// What the analytics found for one grasp. With no contacts every value is 0 and every flag
/// false ("no grasp"), never NaN.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspQuality {
    /// Contacts as the simulation reported them.
    pub raw_contacts: u32,
    /// Contacts after merging near-duplicates: the ones G is built from.
    pub contacts: u32,
    /// Sum of the contacts' normal forces, N.
    pub normal_force: f64,
    /// The length torques were divided by, m.
    pub torque_length: f64,
    /// Singular values of G, largest first.
    pub singular_values: [f64; 6],
    pub sigma_min: f64,
    /// Product of the singular values.
    pub wrench_space_volume: f64,
    /// σ_min / σ_max.
    pub isotropy: f64,
    pub rank: u32,
    /// Rank 6 and the origin strictly inside the hull of G's columns (LP).
    pub origin_strictly_inside: bool,
    /// Ferrari–Canny ε (L1: unit total normal force): distance from the origin to the hull's boundary.
    pub epsilon: f64,
    pub random_wrenches: u32,
    pub random_wrenches_resisted: u32,
    /// (a) origin strictly inside with ε ≥ margin, (b) σ_min ≥ threshold, (c) every random wrench resisted.
    pub force_closure: bool,
    /// The published hull flag: origin and random points of a small box inside the hull.
    pub published_hull: bool,
    /// The thesis's reported counting rule: ¬published_hull ∧ rank 6 ∧ (c).
    pub force_closure_published: bool,
    /// An LP or hull computation that failed; the flags it decides are then false.
    pub error: Option<String>,
}

/// Analyses `contacts` (object frame, about the COM). `rng` draws the random wrenches and points.
pub fn assess(raw_contacts: &[Contact], params: &QualityParams, object_radius: f64, rng: &mut impl Rng) -> GraspQuality {
    let contacts = &merge_nearby(raw_contacts, params.merge_distance, params.merge_angle);
    let torque_length = match params.torque_length {
        TorqueLength::ObjectRadius => object_radius,
        TorqueLength::Fixed { metres } => metres,
    };
    let wrenches: Vec<Vector6<f64>> = (0..params.random_wrenches).map(|_| Vector6::from_fn(|_, _| rng.random_range(-1.0..=1.0))).collect();
    let box_size = params.published_hull_box;
    let points: Vec<Vector6<f64>> = (0..params.published_hull_points).map(|_| Vector6::from_fn(|_, _| rng.random_range(-box_size..=box_size))).collect();

    let g = grasp_matrix(contacts, params.matrix, torque_length);
    let sigma = singular_values(&g);
    let rank = rank(&sigma);
    let mut errors = Vec::new();
    let mut note = |e: String| errors.push(e);

    let strictly_inside = origin_strictly_inside(&g).unwrap_or_else(|e| {
        note(e);
        false
    });
    let (epsilon, published_hull) = if strictly_inside {
        match hull_facets(&g) {
            Ok(facets) => (epsilon(&facets), points.iter().all(|p| inside(&facets, p, 1e-6))),
            Err(e) => {
                note(e);
                (0.0, false)
            }
        }
    } else {
        (0.0, false)
    };
    let resisted = resisted_count(&g, &wrenches, strictly_inside).unwrap_or_else(|e| {
        note(e);
        0
    });

    let all_resisted = resisted == wrenches.len();
    let sigma_min = sigma[5];
    GraspQuality {
        raw_contacts: raw_contacts.len() as u32,
        contacts: contacts.len() as u32,
        normal_force: contacts.iter().map(|c| c.normal_force).sum(),
        torque_length,
        singular_values: sigma,
        sigma_min,
        wrench_space_volume: sigma.iter().product(),
        isotropy: if sigma[0] > 0.0 { sigma_min / sigma[0] } else { 0.0 },
        rank: rank as u32,
        origin_strictly_inside: strictly_inside,
        epsilon,
        random_wrenches: wrenches.len() as u32,
        random_wrenches_resisted: resisted as u32,
        force_closure: epsilon >= params.hull_margin && sigma_min >= params.min_singular_value && all_resisted,
        published_hull,
        force_closure_published: !published_hull && rank == 6 && all_resisted,
        error: if errors.is_empty() { None } else { Some(errors.join("; ")) },
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    const HALF_SIDE: f64 = 0.05;

    fn params(matrix: MatrixForm) -> QualityParams {
        QualityParams {
            matrix,
            contacts: ContactSource::Fingers,
            merge_distance: 0.001,
            merge_angle: 0.1,
            torque_length: TorqueLength::Fixed { metres: HALF_SIDE },
            hull_margin: 0.001,
            min_singular_value: 0.1,
            random_wrenches: 10,
            published_hull_points: 10,
            published_hull_box: 0.001,
        }
    }

    /// Two pads pressing the centres of opposite faces of a cube of side 2·HALF_SIDE.
    fn antipodal(friction: f64, torsion: f64) -> Vec<Contact> {
        [1.0, -1.0]
            .map(|side| Contact {
                position: Vector3::new(side * HALF_SIDE, 0.0, 0.0),
                normal: Vector3::new(-side, 0.0, 0.0),
                friction,
                torsional_friction: torsion,
                normal_force: 10.0,
            })
            .to_vec()
    }

    fn assess_seeded(contacts: &[Contact], p: &QualityParams) -> GraspQuality {
        assess(contacts, p, 1.0, &mut ChaCha8Rng::seed_from_u64(7))
    }

    const CONE: MatrixForm = MatrixForm::FrictionCone { edges: 8, torsion: true };

    #[test]
    fn frictional_antipodal_contacts_with_torsion_are_in_force_closure() {
        let q = assess_seeded(&antipodal(0.5, 0.01), &params(CONE));
        assert_eq!(q.rank, 6);
        assert!(q.origin_strictly_inside && q.force_closure, "{q:?}");
        assert_eq!(q.random_wrenches_resisted, 10);
        assert!(!q.force_closure_published, "the published rule negates the hull flag");
    }

    #[test]
    fn frictionless_or_torsionless_antipodal_contacts_are_not() {
        let frictionless = assess_seeded(&antipodal(0.0, 0.0), &params(CONE));
        assert!(frictionless.rank <= 2 && !frictionless.force_closure);
        let no_torsion = assess_seeded(&antipodal(0.5, 0.01), &params(MatrixForm::FrictionCone { edges: 8, torsion: false }));
        assert_eq!(no_torsion.rank, 5, "nothing resists a torque about the grasp axis");
        assert!(!no_torsion.force_closure && no_torsion.epsilon == 0.0);
    }

    /// With torques divided by the half side, G·Gᵀ = diag(20, 8μ², 8μ², 4(γ/L)², 8μ², 8μ²) and
    /// the hull is the join of, at x = ∓1, a torsion segment of half-length γ/L and a regular
    /// octagon of radius μ√2: ε = 1/√(L²/γ² + 2/(μ√2·cos π/8)²).
    #[test]
    fn singular_values_and_epsilon_match_the_hand_derivation() {
        let (mu, gamma) = (0.5, 0.01);
        let q = assess_seeded(&antipodal(mu, gamma), &params(CONE));
        let g = gamma / HALF_SIDE;
        let mut expected = [20f64.sqrt(), 8f64.sqrt() * mu, 8f64.sqrt() * mu, 8f64.sqrt() * mu, 8f64.sqrt() * mu, 2.0 * g];
        expected.sort_by(|a, b| b.total_cmp(a));
        for (s, e) in q.singular_values.iter().zip(expected) {
            assert!((s - e).abs() < 1e-12, "{:?} vs {expected:?}", q.singular_values);
        }
        let octagon = mu * 2f64.sqrt() * (std::f64::consts::PI / 8.0).cos();
        let epsilon = 1.0 / (1.0 / (g * g) + 2.0 / (octagon * octagon)).sqrt();
        assert!((q.epsilon - epsilon).abs() < 1e-9, "ε {} vs {epsilon}", q.epsilon);
        assert!((q.wrench_space_volume - expected.iter().product::<f64>()).abs() < 1e-9);
    }

    #[test]
    fn no_contacts_is_no_grasp_not_nan() {
        let q = assess_seeded(&[], &params(CONE));
        assert_eq!((q.raw_contacts, q.contacts, q.rank, q.force_closure, q.force_closure_published), (0, 0, 0, false, false));
        assert_eq!((q.sigma_min, q.epsilon, q.isotropy, q.wrench_space_volume), (0.0, 0.0, 0.0, 0.0));
        assert!(q.error.is_none());
    }

    /// Contacts taken from the world with the object and grasp turned and moved together give
    /// the same metrics: they are expressed in the object frame about the COM.
    #[test]
    fn turning_object_and_grasp_together_changes_nothing() {
        let local = [
            Contact { position: Vector3::new(0.03, 0.01, -0.02), normal: Vector3::new(-1.0, 0.2, 0.1).normalize(), ..antipodal(0.6, 0.005)[0] },
            Contact { position: Vector3::new(-0.03, 0.0, 0.01), normal: Vector3::new(1.0, 0.1, -0.3).normalize(), ..antipodal(0.6, 0.005)[0] },
            Contact { position: Vector3::new(0.0, 0.04, 0.0), normal: Vector3::new(0.1, -1.0, 0.0).normalize(), ..antipodal(0.6, 0.005)[0] },
        ];
        let com_local = Vector3::new(0.002, -0.01, 0.005);
        let in_world = |pose: Isometry3<f64>| -> Vec<Contact> {
            let com = pose * Point3::from(com_local);
            local
                .iter()
                .map(|c| {
                    let point = pose * Point3::from(c.position + com_local);
                    Contact::from_world(point, pose.rotation * c.normal, &pose, com, [c.friction, c.torsional_friction], c.normal_force)
                })
                .collect()
        };
        let p = params(CONE);
        let reference = assess_seeded(&in_world(Isometry3::identity()), &p);
        let turned = Isometry3::from_parts(Translation3::new(0.3, -1.2, 0.9), UnitQuaternion::from_euler_angles(0.7, -1.1, 2.3));
        let moved = assess_seeded(&in_world(turned), &p);
        assert_eq!(reference.force_closure, moved.force_closure);
        assert!((reference.epsilon - moved.epsilon).abs() < 1e-9);
        for (a, b) in reference.singular_values.iter().zip(moved.singular_values) {
            assert!((a - b).abs() < 1e-9);
        }
    }
}
