//! Every kind of stage does what it says: each runs after a close on a 4 cm box held from above,
//! traced step by step, and its effect on the hand, the fingers or the object is measured. A
//! stage that returned at once, or ran without its motion, fails here (the batch tests cannot
//! see it: a later `hold_until` makes up the steps, and robust ≤ success holds either way).

use mjgrasp::engine::{Command, Engine, EngineKind, FingerState, HandContact, HandPart, Layout, ObjectWorld};
use mjgrasp::geometry::decomposition::Decomposition;
use mjgrasp::geometry::mass::MassProperties;
use mjgrasp::geometry::pose::Pose;
use mjgrasp::metrics::quality::{ContactSource, QualityParams};
use mjgrasp::protocol::physics::FingerDrive;
use mjgrasp::protocol::{AxisFrame, Centre, FailedAt, Phase, Pivot, Protocol, Running, Stage, StageId, SuccessRule};
use mjgrasp::scene::ObjectModel;
use mjgrasp::scene::gripper::Gripper;
use mjgrasp::sim::trial::{Frame, TrialOutcome, run_trial_traced};
use nalgebra::{Matrix3, Point3, Vector3};

const HALF: [f64; 3] = [0.02, 0.03, 0.03];
const MASS: f64 = 0.1;

/// A trial on the box, and the frames of the stage watched.
struct Run {
    outcome: TrialOutcome,
    frames: Vec<Frame>,
    protocol: Protocol,
    /// The TCP's height in the hand's frame, m: the hand holds the box's centre there.
    tcp: f64,
}

/// `full`'s physics with [close, `stage`] as its trial, run on the box; the frames of `stage`.
fn run(stage: Stage) -> Run {
    run_stages("full", vec![stage], 1)
}

/// `preset`'s physics with [close, `stages`…] as its trial; the frames of the stage at position
/// `watched` (close is 0). The protocol must pass the checks a protocol file would.
fn run_stages(preset: &str, stages: Vec<Stage>, watched: usize) -> Run {
    run_protocol(protocol_of(preset, stages), watched)
}

/// `protocol` on the box; the frames of its trial's stage at position `watched`.
fn run_protocol(protocol: Protocol, watched: usize) -> Run {
    let mut tcp = 0.0;
    let (outcome, frames) = trial_on_box(
        &protocol,
        HALF,
        MASS,
        |at| {
            tcp = at;
            from_above(at, Vector3::zeros())
        },
        1_000_000,
    );
    assert!(outcome.failure.is_none(), "the box stays held: {outcome:?}");
    let id = StageId { phase: Phase::Trial, index: watched };
    let frames = frames.into_iter().filter(|f| f.running == Running::Stage(id)).collect();
    Run { outcome, frames, protocol, tcp }
}

/// `preset`'s physics with [close, `stages`…] as its trial and nothing after it.
fn protocol_of(preset: &str, stages: Vec<Stage>) -> Protocol {
    protocol_with(preset, std::iter::once(Stage::Close { max_time: 0.8, settle_speed: 0.002, settle_time: 0.04 }).chain(stages).collect())
}

/// `preset`'s physics with `stages` as its trial and nothing after it.
fn protocol_with(preset: &str, stages: Vec<Stage>) -> Protocol {
    let mut protocol = Protocol::preset(preset).unwrap();
    protocol.stages = stages;
    protocol.robustness.clear();
    protocol.quality = None;
    protocol.perturbation_scale = None;
    protocol.check_contact_each_stage = false;
    protocol.check().unwrap();
    protocol
}

/// A box of half extents `half` and `mass` at the origin, with the Franka hand, for `protocol`.
fn box_world(half: [f64; 3], mass: f64, protocol: &Protocol) -> Box<dyn Engine> {
    let corners: Vec<[f64; 3]> = (0..8).map(|i| [0, 1, 2].map(|a| if i >> a & 1 == 0 { -half[a] } else { half[a] })).collect();
    let [x, y, z] = half.map(|h| 2.0 * h);
    let inertia = Matrix3::from_diagonal(&Vector3::new(y * y + z * z, x * x + z * z, x * x + y * y)) * (mass / 12.0);
    let hulls = Decomposition { hulls: vec![corners] };
    let mass = MassProperties { mass, com: [0.0; 3], inertia };
    let object = ObjectModel { name: "box", hulls: &hulls, mass: &mass, volume: x * y * z, friction: 1.0, visual_mesh_file: None };
    ObjectWorld::build(&object, protocol, &Gripper::default(), EngineKind::Mujoco).unwrap().instance()
}

/// `protocol`'s trial on a box of half extents `half` and `mass`, the hand placed by `hand` from
/// the TCP's distance along its approach axis, within `budget` steps: its outcome and frames.
fn trial_on_box(protocol: &Protocol, half: [f64; 3], mass: f64, hand: impl FnOnce(f64) -> Pose, budget: u64) -> (TrialOutcome, Vec<Frame>) {
    let mut engine = box_world(half, mass, protocol);
    let tcp = engine.layout().tcp.z;
    run_trial_traced(engine.as_mut(), protocol, &hand(tcp), 7, budget, 1)
}

/// The hand from above (approaching along −z) with its TCP, `tcp` along its approach axis, at
/// `offset` from the box's centre.
fn from_above(tcp: f64, offset: Vector3<f64>) -> Pose {
    Pose::new(Vector3::new(0.0, 0.0, tcp) + offset, Vector3::new(std::f64::consts::PI, 0.0, 0.0))
}

/// The hand with its TCP at the box's centre, its approach turned `tilt` from straight down
/// about the fingers' axis (x): the box's orientation in the hand is then no half turn.
fn tilted(tcp: f64, tilt: f64) -> Pose {
    let turn = std::f64::consts::PI - tilt;
    Pose::new(-Vector3::new(0.0, -turn.sin(), turn.cos()) * tcp, Vector3::new(turn, 0.0, 0.0))
}

fn steps_of(seconds: f64, protocol: &Protocol) -> usize {
    (seconds / protocol.physics.control_dt()).round() as usize
}

/// Farthest the hand got from where it was at the stage's first step, m.
fn hand_travel(frames: &[Frame]) -> f64 {
    let start = frames[0].hand.translation.vector;
    frames.iter().map(|f| (f.hand.translation.vector - start).norm()).fold(0.0, f64::max)
}

/// Largest turn of the hand from its orientation at the stage's first step, rad.
fn hand_turn(frames: &[Frame]) -> f64 {
    let start = frames[0].hand.rotation;
    frames.iter().map(|f| start.angle_to(&f.hand.rotation)).fold(0.0, f64::max)
}

fn finger_opening(frame: &Frame) -> f64 {
    frame.fingers.iter().sum()
}

#[test]
fn close_brings_both_fingers_onto_the_box() {
    let Run { outcome, protocol, .. } = run(Stage::Hold { duration: 0.01 });
    let gap = outcome.measurements.closed_gap.unwrap();
    assert!((gap - 2.0 * HALF[0]).abs() < 2e-3, "closed to {gap} m on a {} m box", 2.0 * HALF[0]);
    assert!(outcome.measurements.contacts_after_close.unwrap() >= 2);
    assert_eq!(protocol.stage_names()[0], "close");
}

#[test]
fn hold_lasts_its_duration_and_keeps_the_hand_still() {
    let Run { frames, protocol, outcome, .. } = run(Stage::Hold { duration: 0.2 });
    assert_eq!(frames.len(), steps_of(0.2, &protocol));
    assert!(hand_travel(&frames) < 1e-3, "{}", hand_travel(&frames));
    // Frames are stamped with the trial's time, one control step apart, the last at its end.
    let dt = protocol.physics.control_dt();
    assert!(frames.windows(2).all(|w| (w[1].time - w[0].time - dt).abs() < 1e-12), "{dt} s apart");
    assert!((frames.last().unwrap().time - outcome.steps as f64 * dt).abs() < 1e-12);
    // The final measurements: the box stayed where the close put it, in both fingers.
    let m = &outcome.measurements;
    assert!(m.displacement.is_some_and(|d| (0.0..1e-3).contains(&d)), "{m:?}");
    assert!(m.rotation.is_some_and(|r| (0.0..0.02).contains(&r)), "{m:?}");
    assert!(m.contacts_final.is_some_and(|n| n >= 2), "{m:?}");
}

#[test]
fn lift_raises_the_hand_by_its_height() {
    let Run { frames, protocol, .. } = run(Stage::Lift { height: 0.1, duration: 0.4 });
    assert_eq!(frames.len(), steps_of(0.4, &protocol));
    let risen = frames.last().unwrap().hand.translation.z - frames[0].hand.translation.z;
    assert!((risen - 0.1).abs() < 0.01, "rose {risen} m");
}

#[test]
fn gravity_pulls_the_box_down_in_the_hand() {
    // Below the friction the grip gives, the box only settles into the pads; the same hold
    // without gravity leaves it where it was.
    let sag = |stages: Vec<Stage>| {
        let Run { frames, .. } = run_stages("full", stages, 2);
        frames[0].object.translation.z - frames.last().unwrap().object.translation.z
    };
    let with_gravity = sag(vec![Stage::GravityOn { g: 9.81 }, Stage::Hold { duration: 0.2 }]);
    let without = sag(vec![Stage::GravityOn { g: 0.0 }, Stage::Hold { duration: 0.2 }]);
    // Measured: 6.7 µm with gravity, 1e-15 m without.
    assert!(with_gravity > 3e-6 && without.abs() < 1e-9, "sagged {with_gravity} m with gravity, {without} m without");
}

#[test]
fn translating_shakes_move_the_hand_by_their_amplitude() {
    let shake = Stage::ShakeTranslate { name: "shake".into(), axis: [0.0, 0.0, 1.0], frame: AxisFrame::Hand, amplitude: 0.01, frequency: 2.0, cycles: 1.0 };
    let Run { frames, protocol, .. } = run(shake);
    assert_eq!(frames.len(), steps_of(0.5, &protocol));
    let travel = hand_travel(&frames);
    assert!(travel > 0.007 && travel < 0.022, "moved {travel} m for a 10 mm shake");
    // At 2 Hz the hand is out at the quarter period and back through its start at the half.
    let from_start = |t: f64| (frames[steps_of(t, &protocol) - 1].hand.translation.vector - frames[0].hand.translation.vector).norm();
    assert!(from_start(0.125) > 0.007 && from_start(0.25) < 0.003, "{} m out at 1/8 s, {} m at 1/4 s", from_start(0.125), from_start(0.25));
}

#[test]
fn rotating_shakes_turn_the_hand_by_their_amplitude() {
    let shake = Stage::ShakeRotate { name: "shake".into(), axis: [1.0, 0.0, 0.0], amplitude: 0.2, frequency: 2.0, cycles: 1.0 };
    let Run { frames, protocol, .. } = run(shake);
    assert_eq!(frames.len(), steps_of(0.5, &protocol));
    let turn = hand_turn(&frames);
    assert!(turn > 0.15 && turn < 0.25, "turned {turn} rad for a 0.2 rad shake");
    // At 2 Hz the hand has turned the positive way about the axis (in its own frame) at the
    // quarter period and is back at the half.
    let from_start = |t: f64| (frames[0].hand.rotation.inverse() * frames[steps_of(t, &protocol) - 1].hand.rotation).scaled_axis().x;
    assert!(from_start(0.125) > 0.14 && from_start(0.25).abs() < 0.06, "{} rad out at 1/8 s, {} rad at 1/4 s", from_start(0.125), from_start(0.25));
}

#[test]
fn oscillations_move_the_hand_by_their_amplitude() {
    let oscillate = Stage::Oscillate {
        name: "oscillate".into(),
        axis: [1.0, 0.0, 0.0],
        amplitude_per_k: 0.01,
        time_constant_per_k: 0.05,
        oscillations: 2,
        centre: Centre::Fixed,
    };
    // Amplitude and time constant are per unit of the trial's k (1 without a perturbation
    // scale): k = 2 doubles both.
    for k in [1.0, 2.0] {
        let mut protocol = protocol_of("full", vec![oscillate.clone()]);
        protocol.perturbation_scale = (k != 1.0).then_some([k, k]);
        let Run { frames, protocol, .. } = run_protocol(protocol, 1);
        let period_steps = (std::f64::consts::TAU * 0.05 * k / protocol.physics.control_dt()).floor() as usize;
        assert_eq!(frames.len(), 2 * period_steps, "k = {k}");
        let travel = hand_travel(&frames);
        assert!(travel > 0.007 * k && travel < 0.022 * k, "moved {travel} m for a {} mm oscillation", 10.0 * k);
        // A quarter period in, the hand is out along +axis.
        let quarter = (std::f64::consts::FRAC_PI_2 * 0.05 * k / protocol.physics.control_dt()).round() as usize - 1;
        let out = frames[quarter].hand.translation.x - frames[0].hand.translation.x;
        assert!(out > 0.007 * k, "{out} m along the axis a quarter period in");
    }
}

#[test]
fn random_rotations_turn_the_hand_each_episode() {
    let rotations = Stage::RandomRotations { name: "rotate".into(), count: 3, move_time: 0.2, hold_time: 0.1, pivot: Pivot::Tcp };
    let Run { frames, protocol, tcp, .. } = run(rotations);
    assert_eq!(frames.len(), 3 * (steps_of(0.2, &protocol) + steps_of(0.1, &protocol)));
    assert!(hand_turn(&frames) > 0.3, "turned at most {} rad in three uniform rotations", hand_turn(&frames));
    // Each turn ends with the TCP where it was while the hand has swung around it (in between,
    // the hand's translation and turn are interpolated apart, so the TCP leaves its place).
    let tcp_at = |f: &Frame| f.hand * nalgebra::Point3::new(0.0, 0.0, tcp);
    let episode = frames.len() / 3;
    for end in (1..=3).map(|e| e * episode - 1) {
        let (tcp_shift, hand_shift) =
            ((tcp_at(&frames[end]) - tcp_at(&frames[0])).norm(), (frames[end].hand.translation.vector - frames[0].hand.translation.vector).norm());
        assert!(tcp_shift < 0.005 && hand_shift > 0.01, "after a turn the TCP is {tcp_shift} m from where it was, the hand {hand_shift} m");
    }
}

#[test]
fn random_rotate_translate_moves_the_hand_by_its_distance() {
    let mut episodes = Stage::RandomRotateTranslate {
        name: "rotate_translate".into(),
        count: 2,
        move_time: 0.2,
        hold_time: 0.1,
        distance_per_k: 0.03,
        pivot: Pivot::Tcp,
        drift: false,
    };
    // The distance is per unit of k: k = 2 doubles it.
    for k in [1.0, 2.0] {
        let mut protocol = protocol_of("full", vec![episodes.clone()]);
        protocol.perturbation_scale = (k != 1.0).then_some([k, k]);
        let Run { frames, protocol, .. } = run_protocol(protocol, 1);
        assert_eq!(frames.len(), 2 * (steps_of(0.2, &protocol) + steps_of(0.1, &protocol)));
        let tcp_travel = frames.iter().map(|f| (f.object.translation.vector - frames[0].object.translation.vector).norm()).fold(0.0, f64::max);
        assert!(tcp_travel > 0.02 * k && tcp_travel < 0.05 * k, "the held box moved {tcp_travel} m for {} mm moves", 30.0 * k);
    }
    // With the published drift, each episode chases a target one shift ahead of the hand for
    // its move and hold times together.
    let Stage::RandomRotateTranslate { drift, .. } = &mut episodes else { unreachable!() };
    *drift = true;
    let protocol = protocol_of("full", vec![episodes]);
    let (_, frames) = trial_on_box(&protocol, HALF, MASS, |tcp| from_above(tcp, Vector3::zeros()), 1_000_000);
    let drifting = frames.iter().filter(|f| f.running == Running::Stage(StageId { phase: Phase::Trial, index: 1 })).count();
    assert_eq!(drifting, 2 * steps_of(0.3, &protocol));
}

#[test]
fn squeeze_and_ramp_press_the_fingers_harder() {
    // Harder pressing sinks the pads deeper into the box: the fingers' opening shrinks. Only the
    // motor drive takes a force schedule (`full`'s is refused with these stages), so `se3dif`'s.
    let squeezed = |force: f64| {
        let Run { frames, .. } = run_stages("se3dif", vec![Stage::Squeeze { steps: 100, force }], 1);
        assert_eq!(frames.len(), 100);
        finger_opening(frames.last().unwrap())
    };
    let (soft, hard) = (squeezed(5.0), squeezed(150.0));
    assert!(hard < soft - 1e-5, "opening {hard} m at 150 N, {soft} m at 5 N");

    let Run { frames, .. } = run_stages("se3dif", vec![Stage::RampForce { steps: 100, increment: 1.5 }], 1);
    assert_eq!(frames.len(), 100);
    let (first, last) = (finger_opening(&frames[0]), finger_opening(frames.last().unwrap()));
    assert!(last < first - 1e-5, "opening {first} m → {last} m over a 150 N ramp");
}

#[test]
fn attract_to_pulls_the_hand_toward_its_goal() {
    let Run { frames, .. } = run(Stage::AttractTo { steps: 200, goal: [0.0, 0.0, 0.3], fraction: 0.05, kp: 1000.0, kd: 20.0 });
    assert_eq!(frames.len(), 200);
    let distance = |f: &Frame| (f.hand.translation.vector - Vector3::new(0.0, 0.0, 0.3)).norm();
    let (before, after) = (distance(&frames[0]), distance(frames.last().unwrap()));
    assert!(after < 0.5 * before, "{before} m from the goal, then {after} m");
}

#[test]
fn hold_until_runs_to_its_step() {
    let Run { outcome, frames, .. } = run(Stage::HoldUntil { step: 1500 });
    assert_eq!(outcome.steps, 1500);
    assert!(!frames.is_empty() && hand_travel(&frames) < 1e-3);
}

/// How a trial on a box ends when the close cannot hold it: the failure's stage and reason.
fn failure_on(half: [f64; 3], mass: f64, offset: Vector3<f64>) -> (FailedAt, String, TrialOutcome) {
    let mut protocol = protocol_of("full", vec![Stage::Hold { duration: 0.05 }]);
    protocol.start_penetration_tolerance = Some(0.002);
    let (outcome, _) = trial_on_box(&protocol, half, mass, |tcp| from_above(tcp, offset), 1_000_000);
    let failure = outcome.failure.clone().unwrap_or_else(|| panic!("the trial fails: {outcome:?}"));
    (failure.at, failure.reason, outcome)
}

#[test]
fn an_open_hand_inside_the_box_fails_before_any_stage() {
    // 2.5 cm lower, the palm (58.5 mm below the flange) reaches 5 mm into the box's top.
    let (at, reason, outcome) = failure_on(HALF, MASS, Vector3::new(0.0, 0.0, -0.025));
    assert_eq!(at, FailedAt::StartPenetration, "{reason}");
    assert!(reason.starts_with("hand overlaps the object by"), "{reason}");
    assert!(outcome.measurements.start_penetration > 0.002, "{:?}", outcome.measurements);
    assert_eq!(outcome.measurements.closed_gap, None, "nothing ran");
}

#[test]
fn closing_beside_the_box_grasps_nothing() {
    let (at, reason, outcome) = failure_on(HALF, MASS, Vector3::new(0.0, 0.2, 0.0));
    assert_eq!(at, FailedAt::NothingGrasped, "{reason}");
    assert!(reason.contains("without touching the object"), "{reason}");
    assert!(outcome.measurements.closed_gap.is_some_and(|gap| gap < 0.001), "{:?}", outcome.measurements);
}

#[test]
fn a_box_against_one_finger_fails_the_close() {
    // A heavy 1 cm box 3 cm off-centre along the fingers: the +x finger stops on it, the other
    // closes fully short of it.
    let (at, reason, outcome) = failure_on([0.005, 0.01, 0.01], 1000.0, Vector3::new(-0.03, 0.0, 0.0));
    assert_eq!(at, FailedAt::Stage(StageId { phase: Phase::Trial, index: 0 }), "{reason}");
    assert_eq!(reason, "the object touches only one finger after closing");
    assert!(outcome.measurements.contacts_after_close.is_some_and(|n| n > 0), "{:?}", outcome.measurements);
}

#[test]
fn a_box_sliding_down_the_pads_has_slipped() {
    // 10 kg under gravity weighs more than the friction `full`'s 20 N grip gives (2 × 1.0 × 20 N):
    // the box slides down between the pads, still touching both, farther than a 5 mm rule allows.
    // The approach is tilted so that a turn measured the wrong way round is no turn by chance.
    let mut protocol = protocol_of("full", vec![Stage::GravityOn { g: 9.81 }, Stage::Hold { duration: 0.05 }]);
    protocol.success = SuccessRule::HeldInHand { max_displacement: 0.005, max_rotation: Some(0.1) };
    let (outcome, _) = trial_on_box(&protocol, HALF, 10.0, |tcp| tilted(tcp, 0.2), 1_000_000);
    let failure = outcome.failure.clone().unwrap_or_else(|| panic!("the box slips: {outcome:?}"));
    assert_eq!(failure.at, FailedAt::Slipped, "{}", failure.reason);
    assert!(failure.reason.starts_with("the object moved") && failure.reason.ends_with("(limits 5.0 mm and 5.7°)"), "{}", failure.reason);
    let m = &outcome.measurements;
    assert!(m.displacement.is_some_and(|d| d > 0.005 && d < 0.03), "{m:?}");
    assert!(m.rotation.is_some_and(|r| r < 0.1) && m.contacts_final.is_some_and(|n| n >= 2), "{m:?}");
}

/// The box world showing what a test wants from engine step `from` on (`substeps` a protocol
/// step): the fingers' contact counts replaced by `contacts` where given, their openings by
/// `openings`, and `palm` among the contacts — a loss of grip or a touch exactly when and as
/// the test wants it.
struct Scripted {
    inner: Box<dyn Engine>,
    engine_steps: usize,
    from: usize,
    contacts: Option<[u32; 2]>,
    openings: Option<[f64; 2]>,
    palm: Option<HandContact>,
}

impl Scripted {
    fn new(inner: Box<dyn Engine>, from: usize) -> Scripted {
        Scripted { inner, engine_steps: 0, from, contacts: None, openings: None, palm: None }
    }

    fn scripted(&self) -> bool {
        self.engine_steps >= self.from
    }
}

impl Engine for Scripted {
    fn layout(&self) -> &Layout {
        self.inner.layout()
    }
    fn reset(&mut self, hand: &Pose) {
        self.engine_steps = 0;
        self.inner.reset(hand)
    }
    fn command(&mut self, command: &Command) {
        self.inner.command(command)
    }
    fn step(&mut self) {
        self.engine_steps += 1;
        self.inner.step()
    }
    fn hand_pose(&self) -> Pose {
        self.inner.hand_pose()
    }
    fn object_frame(&self) -> Pose {
        self.inner.object_frame()
    }
    fn object_com(&self) -> Point3<f64> {
        self.inner.object_com()
    }
    fn fingers(&self) -> [FingerState; 2] {
        match self.openings {
            Some(openings) if self.scripted() => openings.map(|opening| FingerState { opening, speed: 0.0 }),
            _ => self.inner.fingers(),
        }
    }
    fn hand_body_poses(&self) -> Vec<Pose> {
        self.inner.hand_body_poses()
    }
    fn contacts(&self) -> Vec<HandContact> {
        let palm = self.palm.filter(|_| self.scripted());
        self.inner.contacts().into_iter().chain(palm).collect()
    }
    fn finger_contacts(&self) -> [u32; 2] {
        match self.contacts {
            Some(contacts) if self.scripted() => contacts,
            _ => self.inner.finger_contacts(),
        }
    }
    fn max_penetration(&self) -> f64 {
        self.inner.max_penetration()
    }
    fn instability(&self) -> Option<String> {
        self.inner.instability()
    }
}

/// How [close, hold 0.3 s] on the box with contact checked after each stage fails when the
/// fingers report `contacts` (and `openings`, where given) from 0.1 s into the hold on: the
/// failure's stage and reason, and whether the trial stopped before the hold's end.
fn losing_grip(contacts: [u32; 2], openings: Option<[f64; 2]>) -> (FailedAt, String, bool) {
    let mut protocol = protocol_of("full", vec![Stage::Hold { duration: 0.3 }]);
    protocol.check_contact_each_stage = true;
    let mut baseline = run_stages("full", vec![Stage::Hold { duration: 0.3 }], 0);
    let close_steps = std::mem::take(&mut baseline.frames).len();
    let from = (close_steps + steps_of(0.1, &protocol)) * protocol.physics.substeps as usize;
    let inner = box_world(HALF, MASS, &protocol);
    let tcp = inner.layout().tcp.z;
    let mut engine = Scripted { contacts: Some(contacts), openings, ..Scripted::new(inner, from) };
    let (outcome, _) = run_trial_traced(&mut engine, &protocol, &from_above(tcp, Vector3::zeros()), 7, 1_000_000, 1);
    let hold_end = (close_steps + steps_of(0.3, &protocol)) as u64;
    assert!(outcome.steps <= hold_end, "{} steps, the hold ends at {hold_end}", outcome.steps);
    let failure = outcome.failure.unwrap_or_else(|| panic!("the trial fails once the grip is lost"));
    (failure.at, failure.reason, outcome.steps < hold_end)
}

#[test]
fn a_grip_lost_during_a_stage_fails_that_stage_with_what_was_lost() {
    // With the fingers still apart, the loss is found at the stage's end.
    let hold = FailedAt::Stage(StageId { phase: Phase::Trial, index: 1 });
    let (left, one_finger) = ("the object left the hand".to_string(), "the object touches only one finger".to_string());
    assert_eq!(losing_grip([0, 0], None), (hold, left.clone(), false));
    assert_eq!(losing_grip([0, 3], None), (hold, one_finger.clone(), false));
    assert_eq!(losing_grip([2, 0], None), (hold, one_finger, false));
    // Fingers shut on nothing stop the stage at once; 1 mm apart (the bound) is not shut.
    assert_eq!(losing_grip([0, 0], Some([0.0003, 0.0003])), (hold, left.clone(), true));
    assert_eq!(losing_grip([0, 0], Some([0.0005, 0.0005])), (hold, left, false));
}

#[test]
fn the_analytics_take_the_contacts_of_the_hand_parts_they_name() {
    // A palm contact on the middle of the box's top: `fingers` leaves it out, `hand` counts it
    // (2 cm from the pads' faces, its normal across theirs: no pad contact merges with it).
    let contacts_seen = |source: ContactSource| {
        let mut protocol = protocol_of("full", vec![Stage::Hold { duration: 0.05 }]);
        protocol.quality = Protocol::preset("full").unwrap().quality.map(|quality| QualityParams { contacts: source, ..quality });
        let inner = box_world(HALF, MASS, &protocol);
        let tcp = inner.layout().tcp.z;
        let palm =
            HandContact { part: HandPart::Palm, position: Point3::new(0.0, 0.0, HALF[2]), normal: -Vector3::z(), normal_force: 1.0, friction: [1.0, 0.0] };
        let mut engine = Scripted { palm: Some(palm), ..Scripted::new(inner, 0) };
        let (outcome, _) = run_trial_traced(&mut engine, &protocol, &from_above(tcp, Vector3::zeros()), 7, 1_000_000, 1);
        assert!(outcome.failure.is_none(), "{outcome:?}");
        outcome.quality.expect("analysed").contacts
    };
    let (fingers, hand) = (contacts_seen(ContactSource::Fingers), contacts_seen(ContactSource::Hand));
    assert!(fingers >= 2 && hand == fingers + 1, "{fingers} finger contacts, {hand} of the hand");
}

#[test]
fn a_box_held_off_its_centre_turns_in_the_hand() {
    // Held 25 mm from its centre of mass, a 3 kg box's weight turns it about the fingers' axis
    // (measured: 0.088 rad in 0.2 s): the rule's rotation limit fails it while its centre has
    // moved far less than the distance limit.
    let mut protocol = protocol_of("full", vec![Stage::GravityOn { g: 9.81 }, Stage::Hold { duration: 0.2 }]);
    protocol.success = SuccessRule::HeldInHand { max_displacement: 0.1, max_rotation: Some(0.05) };
    let (outcome, _) = trial_on_box(&protocol, HALF, 3.0, |tcp| from_above(tcp, Vector3::new(0.0, 0.025, 0.0)), 1_000_000);
    let failure = outcome.failure.clone().unwrap_or_else(|| panic!("the box turns: {outcome:?}"));
    assert_eq!(failure.at, FailedAt::Slipped, "{}", failure.reason);
    let m = &outcome.measurements;
    assert!(m.rotation.is_some_and(|r| r >= 0.05) && m.displacement.is_some_and(|d| d < 0.1), "{m:?}");
}

#[test]
fn close_moves_each_finger_at_the_drives_speed() {
    // `full`'s force-limited position drive moves each finger's target at `speed` from the
    // moment the close begins, here after a 0.1 s hold; the 4 cm box is 2 cm from each open pad.
    let close = Stage::Close { max_time: 0.8, settle_speed: 0.002, settle_time: 0.04 };
    let protocol = protocol_with("full", vec![Stage::Hold { duration: 0.1 }, close, Stage::Hold { duration: 0.01 }]);
    let FingerDrive::ForceLimitedPosition { speed, .. } = protocol.physics.finger_drive else { panic!("full's drive") };
    let (outcome, frames) = trial_on_box(&protocol, HALF, MASS, |tcp| from_above(tcp, Vector3::zeros()), 1_000_000);
    assert!(outcome.failure.is_none(), "{outcome:?}");
    let closing: Vec<&Frame> = frames.iter().filter(|f| f.running == Running::Stage(StageId { phase: Phase::Trial, index: 1 })).collect();
    let travel = finger_opening(closing[0]) - finger_opening(closing[steps_of(0.1, &protocol)]);
    assert!((travel - 2.0 * speed * 0.1).abs() < 0.004, "the fingers closed {travel} m in 0.1 s at {speed} m/s each");
    // The close ends once the fingers have been still for its 0.04 s, not at its 0.8 s limit.
    assert!(closing.len() < steps_of(0.5, &protocol), "the close ran {} steps", closing.len());
}

#[test]
fn the_step_budget_stops_a_trial_after_its_last_step() {
    let protocol = protocol_of("full", vec![Stage::HoldUntil { step: 1500 }]);
    let ends = |budget: u64| trial_on_box(&protocol, HALF, MASS, |tcp| from_above(tcp, Vector3::zeros()), budget).0.failure;
    assert_eq!(ends(1500), None, "1500 steps fit a budget of 1500");
    let over = ends(1499).expect("1500 steps exceed a budget of 1499");
    assert_eq!((over.at, over.reason.as_str()), (FailedAt::SimError, "step budget of 1499 steps exceeded"));
}
