//! The `lift` protocol against Coulomb friction: a box of mass m and friction μ squeezed with F
//! per finger stays when m·g < 2μF and slips when m·g > 2μF. The test runs the protocol's own
//! physics and stages up to the static hold after gravity comes on (the later lift and shake
//! add their accelerations to g), bisects m, and compares the boundary with 2μF/g — on MuJoCo and
//! on rapier, the same scene.

use mjgrasp::engine::{EngineKind, ObjectWorld};
use mjgrasp::geometry::decomposition::Decomposition;
use mjgrasp::geometry::mass::MassProperties;
use mjgrasp::geometry::pose::Pose;
use mjgrasp::protocol::{FailedAt, Phase, Protocol, Stage, StageId};
use mjgrasp::scene::ObjectModel;
use mjgrasp::scene::gripper::Gripper;
use mjgrasp::sim::trial::{TrialOutcome, run_trial};
use nalgebra::{Matrix3, Vector3};

const HALF: [f64; 3] = [0.02, 0.03, 0.03];

fn box_trial(mass: f64, friction: f64, protocol: &Protocol, engine: EngineKind) -> TrialOutcome {
    box_trial_with(mass, friction, protocol, &Gripper::default(), engine)
}

fn box_trial_with(mass: f64, friction: f64, protocol: &Protocol, gripper: &Gripper, engine: EngineKind) -> TrialOutcome {
    let corners: Vec<[f64; 3]> = (0..8).map(|i| [0, 1, 2].map(|a| if i >> a & 1 == 0 { -HALF[a] } else { HALF[a] })).collect();
    let [x, y, z] = HALF.map(|h| 2.0 * h);
    let inertia = Matrix3::from_diagonal(&Vector3::new(y * y + z * z, x * x + z * z, x * x + y * y)) * (mass / 12.0);
    let hulls = Decomposition { hulls: vec![corners] };
    let mass_properties = MassProperties { mass, com: [0.0; 3], inertia };
    let object = ObjectModel { name: "box", hulls: &hulls, mass: &mass_properties, volume: x * y * z, friction, visual_mesh_file: None };
    let mut engine = ObjectWorld::build(&object, protocol, gripper, engine).unwrap().instance();
    // From above (approach −z, so the palm cannot carry the box), fingers closing along x
    // across the 4 cm side, the pads' centre (the TCP) on the box's centre; the Franka's palm
    // bar is then 4 mm above the box, the Robotiq housings farther.
    let grasp = Pose::new(Vector3::new(0.0, 0.0, engine.layout().tcp.z), Vector3::new(std::f64::consts::PI, 0.0, 0.0));
    run_trial(engine.as_mut(), protocol, &grasp, 0, u64::MAX)
}

fn box_holds(mass: f64, friction: f64, protocol: &Protocol, gripper: &Gripper, engine: EngineKind) -> bool {
    let outcome = box_trial_with(mass, friction, protocol, gripper, engine);
    let at = outcome.failure.as_ref().map(|f| f.at);
    assert!(!matches!(at, Some(FailedAt::SimError | FailedAt::StartPenetration | FailedAt::NothingGrasped)), "{outcome:?}");
    outcome.success
}

/// The `lift` preset cut after its first hold with gravity on, held `hold_time` seconds.
fn static_lift(grip_force: f64, hold_time: f64) -> Protocol {
    let mut protocol = Protocol::preset("lift").unwrap();
    let hold = protocol.stages.iter().position(|s| matches!(s, Stage::Hold { .. })).unwrap();
    protocol.stages.truncate(hold + 1);
    protocol.stages[hold] = Stage::Hold { duration: hold_time };
    protocol.grip_force = grip_force;
    protocol
}

fn boundary(friction: f64, grip_force: f64, gripper: &Gripper, engine: EngineKind) -> f64 {
    let protocol = static_lift(grip_force, 1.0);
    let predicted = 2.0 * friction * grip_force / 9.81;
    let (mut lo, mut hi) = (0.5 * predicted, 1.5 * predicted);
    assert!(box_holds(lo, friction, &protocol, gripper, engine), "{engine} {}: half the limit mass slips", gripper.name());
    assert!(!box_holds(hi, friction, &protocol, gripper, engine), "{engine} {}: 1.5× the limit mass holds", gripper.name());
    for _ in 0..8 {
        let mid = 0.5 * (lo + hi);
        if box_holds(mid, friction, &protocol, gripper, engine) { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// The Franka at two settings; each Robotiq at a grip force inside its published range.
const SLIP_CASES: [(&str, f64, f64); 4] = [("franka", 0.5, 10.0), ("franka", 1.0, 5.0), ("robotiq-2f-85", 0.5, 20.0), ("robotiq-2f-140", 0.5, 20.0)];

fn slip_boundary_within_five_percent(engine: EngineKind, cases: &[(&str, f64, f64)]) {
    for &(name, friction, force) in cases {
        let gripper = Gripper::from_arg(name).unwrap();
        let predicted = 2.0 * friction * force / 9.81;
        let simulated = boundary(friction, force, &gripper, engine);
        let error = (simulated / predicted - 1.0).abs();
        eprintln!("{engine} {}: μ {friction}, F {force} N: slip at m = {simulated:.4} kg, 2μF/g = {predicted:.4} kg ({:.1} %)", gripper.name(), 100.0 * error);
        assert!(error < 0.05, "{engine} {}: boundary {simulated} kg vs {predicted} kg", gripper.name());
    }
}

#[test]
fn slip_boundary_matches_coulomb_within_five_percent_for_every_bundled_gripper() {
    slip_boundary_within_five_percent(EngineKind::Mujoco, &SLIP_CASES);
}

/// MuJoCo Menagerie's 2F-85 is a four-bar linkage, not a parallel jaw: a load pulling the object
/// along the approach axis turns its links and presses the pads harder, the more so the higher
/// the friction, so it holds more than 2μF/g (docs/grippers.md). It must never hold less: the
/// protocol's force reaches its pads.
#[test]
fn the_menagerie_2f85_holds_at_least_the_coulomb_limit_and_its_linkage_tightens_under_load() {
    let gripper = Gripper::from_arg("menagerie-robotiq-2f-85").unwrap();
    for (friction, force, most) in [(0.5, 60.0, 0.05), (0.5, 20.0, 0.10), (1.0, 40.0, 0.25)] {
        let predicted = 2.0 * friction * force / 9.81;
        let simulated = boundary(friction, force, &gripper, EngineKind::Mujoco);
        let excess = simulated / predicted - 1.0;
        eprintln!("menagerie-robotiq-2f-85: μ {friction}, F {force} N: slip at m = {simulated:.4} kg, 2μF/g = {predicted:.4} kg ({:+.1} %)", 100.0 * excess);
        assert!((-0.05..most).contains(&excess), "μ {friction}, F {force} N: boundary {simulated} kg vs {predicted} kg");
    }
}

#[test]
fn rapier_slip_boundary_matches_coulomb_within_five_percent_for_every_bundled_gripper() {
    slip_boundary_within_five_percent(EngineKind::Rapier, &SLIP_CASES);
}

#[test]
fn a_trial_ends_once_its_object_has_left_the_shut_fingers() {
    // Three times the mass the grip can carry falls out early in the hold, however long it is.
    let (friction, force) = (1.0, 5.0);
    let mass = 3.0 * 2.0 * friction * force / 9.81;
    for engine in EngineKind::ALL {
        let [short, long] = [1.0, 2.0].map(|hold| box_trial(mass, friction, &static_lift(force, hold), engine));
        for outcome in [&short, &long] {
            let failure = outcome.failure.as_ref().expect("the box falls");
            let hold = FailedAt::Stage(StageId { phase: Phase::Trial, index: 2 });
            assert_eq!((failure.at, failure.reason.as_str()), (hold, "the object left the hand"), "{engine}");
        }
        eprintln!("{engine}: dropped box ends after {} and {} steps", short.steps, long.steps);
        assert_eq!(short.steps, long.steps, "{engine}");
    }
}
