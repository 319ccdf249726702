//! mjgrasp's grasp analytics against an independent numpy/scipy implementation
//! (scripts/dev/grasp_quality_reference.py) on 200 random contact sets.

use mjgrasp::metrics::closure::{epsilon, hull_facets, origin_strictly_inside, resisted_count, resists};
use mjgrasp::metrics::contact::Contact;
use mjgrasp::metrics::grasp_matrix::{MatrixForm, grasp_matrix, singular_values};
use nalgebra::{Vector3, Vector6};
use serde_json::Value;

fn vector3(v: &Value) -> Vector3<f64> {
    Vector3::from_iterator(v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
}

#[test]
fn analytics_agree_with_scipy_on_200_random_contact_sets() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/grasp_quality_scipy.json")).unwrap();
    let fixture: Value = serde_json::from_str(&text).unwrap();
    let cases = fixture["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 200);
    let (mut inside_count, mut worst_sigma, mut worst_epsilon) = (0, 0f64, 0f64);
    for (k, case) in cases.iter().enumerate() {
        let contacts: Vec<Contact> = case["contacts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| Contact {
                position: vector3(&c["position"]),
                normal: vector3(&c["normal"]),
                friction: c["friction"].as_f64().unwrap(),
                torsional_friction: c["torsional_friction"].as_f64().unwrap(),
                normal_force: 1.0,
            })
            .collect();
        let form = MatrixForm::FrictionCone { edges: case["edges"].as_u64().unwrap() as usize, torsion: case["torsion"].as_bool().unwrap() };
        let g = grasp_matrix(&contacts, form, case["torque_length"].as_f64().unwrap());
        let expected = &case["expected"];

        let sigma = singular_values(&g);
        for (s, e) in sigma.iter().zip(expected["singular_values"].as_array().unwrap()) {
            worst_sigma = worst_sigma.max((s - e.as_f64().unwrap()).abs());
        }
        let inside = origin_strictly_inside(&g).unwrap();
        assert_eq!(inside, expected["strictly_inside"].as_bool().unwrap(), "case {k}: origin inside");
        if inside {
            inside_count += 1;
            let eps = epsilon(&hull_facets(&g).unwrap());
            let reference = expected["epsilon"].as_f64().unwrap();
            worst_epsilon = worst_epsilon.max((eps - reference).abs() / reference);
        }
        let wrenches: Vec<Vector6<f64>> =
            case["wrenches"].as_array().unwrap().iter().map(|w| Vector6::from_iterator(w.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))).collect();
        let reference: Vec<bool> = expected["resisted"].as_array().unwrap().iter().map(|r| r.as_bool().unwrap()).collect();
        for (j, (w, r)) in wrenches.iter().zip(&reference).enumerate() {
            assert_eq!(resists(&g, w).unwrap(), *r, "case {k}, wrench {j}");
        }
        // The shortcuts (interior ⇒ all; outside the span ⇒ none) count the same.
        assert_eq!(resisted_count(&g, &wrenches, inside).unwrap(), reference.iter().filter(|r| **r).count(), "case {k}");
    }
    println!("{inside_count} of 200 sets in closure; largest σ difference {worst_sigma:.2e}, largest relative ε difference {worst_epsilon:.2e}");
    assert!(inside_count > 20 && inside_count < 180, "the fixture should mix both outcomes");
    assert!(worst_sigma < 1e-9);
    assert!(worst_epsilon < 1e-6);
}
