//! One grasp trial: place the open hand at the grasp pose, run the protocol's stages
//! ([`stages`]), judge from what the simulation shows ([`observe`]).

mod observe;
mod stages;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use nalgebra::Vector3;

use crate::engine::{Command, Engine, Layout};
use crate::geometry::pose::Pose;
use crate::metrics::quality::{GraspQuality, assess};
use crate::protocol::physics::FingerDrive;
use crate::protocol::{FailedAt, Phase, Protocol, Running, Stage, StageId, SuccessRule};

/// Where and why a grasp failed; [`Protocol::failure_name`] names `at` for records.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub at: FailedAt,
    pub reason: String,
}

/// What a trial measured; absent values were not reached.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    /// Deepest hand–object overlap with the fingers open, m.
    pub start_penetration: f64,
    /// Distance between the finger pads after closing, m.
    pub closed_gap: Option<f64>,
    /// Finger–object contacts after closing.
    pub contacts_after_close: Option<u32>,
    /// How far the object turned (world frame) while the fingers closed, rad: the analogue of
    /// ACRONYM's `object_motion_during_closing_angular`.
    #[serde(default)]
    pub closing_rotation: Option<f64>,
    /// Finger–object contacts at the end of the trial.
    pub contacts_final: Option<u32>,
    /// How far the object's COM moved in the hand frame since closing, m.
    pub displacement: Option<f64>,
    /// How far the object turned in the hand frame since closing, rad.
    pub rotation: Option<f64>,
    /// Hand origin to object origin at the end, m.
    pub hand_object_distance: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    pub success: bool,
    pub failure: Option<Failure>,
    pub measurements: Measurements,
    pub steps: u64,
    /// The perturbation scale k drawn for this grasp, when the protocol perturbs.
    pub k: Option<f64>,
    /// Whether the success rule still held after the perturbations; `None` when they did not
    /// run (the grasp failed, or the protocol has none).
    pub robust: Option<bool>,
    /// Where the perturbations lost the object.
    pub robust_failure: Option<Failure>,
    /// Grasp analytics where success was judged, when the protocol asks and the trial got there.
    pub quality: Option<GraspQuality>,
    /// Wall time the analytics took (for benchmarks; never in records).
    pub analytics_seconds: f64,
}

/// Runs `protocol` for one grasp pose on a worker's own `engine`. `seed` drives everything
/// random in the trial (k, perturbation directions, test wrenches); a trial still running after
/// `step_budget` protocol steps ends as a simulation error.
pub fn run_trial(engine: &mut dyn Engine, protocol: &Protocol, grasp: &Pose, seed: u64, step_budget: u64) -> TrialOutcome {
    let mut sim = Sim::start(engine, protocol, grasp, seed);
    sim.step_budget = step_budget;
    finish(&mut sim, protocol)
}

/// One frame of a trial's trajectory, in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Seconds since the trial began.
    pub time: f64,
    /// What was running ([`Protocol::running_name`] names it).
    pub running: Running,
    pub hand: Pose,
    /// The object body's frame (its mesh's frame).
    pub object: Pose,
    /// Each finger's opening, m.
    pub fingers: [f64; 2],
    /// An MJCF gripper's bodies in the hand frame ([`Engine::hand_body_poses`]).
    pub bodies: Vec<Pose>,
    /// Contacts of each finger with the object.
    pub contacts: [u32; 2],
}

/// [`run_trial`], recording a [`Frame`] every `every` protocol steps (and at the start and end).
/// The recording only reads the simulation: the outcome is the untraced one.
pub fn run_trial_traced(engine: &mut dyn Engine, protocol: &Protocol, grasp: &Pose, seed: u64, step_budget: u64, every: u64) -> (TrialOutcome, Vec<Frame>) {
    let mut sim = Sim::start(engine, protocol, grasp, seed);
    sim.step_budget = step_budget;
    sim.trace = Some((every.max(1), Vec::new()));
    sim.record_frame();
    let outcome = finish(&mut sim, protocol);
    sim.running = Running::End;
    sim.record_frame();
    (outcome, sim.trace.take().map(|(_, frames)| frames).unwrap_or_default())
}

fn finish(sim: &mut Sim, protocol: &Protocol) -> TrialOutcome {
    let result = sim.run();
    let mut measurements = std::mem::take(&mut sim.measurements);
    measurements.hand_object_distance = Some(sim.hand_object_distance());
    let failure = result.err();
    let perturbs = !protocol.robustness.is_empty();
    let robust_result = (failure.is_none() && perturbs).then(|| sim.run_robustness());
    TrialOutcome {
        success: failure.is_none(),
        failure,
        measurements,
        steps: sim.steps,
        k: perturbs.then_some(sim.k),
        robust: robust_result.as_ref().map(Result::is_ok),
        robust_failure: robust_result.and_then(Result::err),
        quality: sim.quality.take(),
        analytics_seconds: sim.analytics_seconds,
    }
}

struct Sim<'w, 'e> {
    engine: &'e mut dyn Engine,
    /// The engine's hand and object facts (a copy: the engine is borrowed mutably).
    layout: Layout,
    protocol: &'w Protocol,
    /// Where the hand target is, before any oscillation of the current stage.
    base: Pose,
    /// Closing force per finger, N.
    force: f64,
    /// Extra finger force (PD), per finger, recomputed each step when set.
    finger_hold: Option<FingerHold>,
    gravity: f64,
    steps: u64,
    /// Step at which the fingers began to close.
    close_started: Option<u64>,
    /// Object pose in the hand frame at the end of closing.
    reference: Option<Pose>,
    measurements: Measurements,
    /// Perturbation scale of this grasp.
    k: f64,
    /// Draws perturbation directions; the analytics draw from their own stream.
    rng: ChaCha8Rng,
    quality_rng: ChaCha8Rng,
    quality: Option<GraspQuality>,
    analytics_seconds: f64,
    step_budget: u64,
    /// The running stage, when it must end with the object in both fingers: a trial whose
    /// object has left for good fails there at once instead of simulating the stage out.
    must_hold: Option<StageId>,
    /// What is running, for the trajectory.
    running: Running,
    /// Record a frame every so many steps, into these frames (replays only).
    trace: Option<(u64, Vec<Frame>)>,
}

#[derive(Clone, Copy)]
struct FingerHold {
    target: [f64; 2],
    kp: f64,
    kd: f64,
}

type StageResult = Result<(), Failure>;

fn fail(at: FailedAt, reason: impl Into<String>) -> Failure {
    Failure { at, reason: reason.into() }
}

/// Why closing found nothing, in words: a negative gap is the pads pressed into each other
/// (the fingers' boxes overlap when nothing stops them), not a gap.
fn closed_on_nothing(gap: f64) -> String {
    let mm = gap * 1e3;
    match mm {
        _ if mm <= -0.05 => format!("the fingers closed without touching the object (their pads pressed {:.1} mm into each other)", -mm),
        _ if mm < 0.05 => "the fingers closed fully without touching the object".to_string(),
        _ => format!("the fingers closed to a {mm:.1} mm gap without touching the object"),
    }
}

/// How far the object moved in the hand, against the rule's limits (a rule may have no
/// rotation limit).
fn moved_in_hand(moved: f64, turned: f64, max_displacement: f64, max_rotation: Option<f64>) -> String {
    let limits = match max_rotation {
        Some(limit) => format!("limits {:.1} mm and {:.1}°", max_displacement * 1e3, limit.to_degrees()),
        None => format!("limit {:.1} mm, no rotation limit", max_displacement * 1e3),
    };
    let turned = if turned.is_finite() { format!("{:.1}°", turned.to_degrees()) } else { "an unknown angle".to_string() };
    if moved.is_finite() {
        format!("the object moved {:.1} mm and turned {turned} in the hand ({limits})", moved * 1e3)
    } else {
        format!("the object's motion in the hand is unknown: no pose was recorded after closing ({limits})")
    }
}

impl<'w, 'e> Sim<'w, 'e> {
    fn start(engine: &'e mut dyn Engine, protocol: &'w Protocol, grasp: &Pose, seed: u64) -> Self {
        engine.reset(grasp);
        let layout = engine.layout().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut quality_rng = rng.clone();
        quality_rng.set_stream(1);
        // k = 1 when the protocol gives no range: `*_per_k` values are then plain values.
        let k = protocol.perturbation_scale.map_or(1.0, |[low, high]| rng.random_range(low..=high));
        Sim {
            engine,
            layout,
            protocol,
            base: *grasp,
            force: 0.0,
            finger_hold: None,
            gravity: 0.0,
            steps: 0,
            close_started: None,
            reference: None,
            measurements: Measurements::default(),
            k,
            rng,
            quality_rng,
            quality: None,
            analytics_seconds: 0.0,
            step_budget: u64::MAX,
            must_hold: None,
            running: Running::Start,
            trace: None,
        }
    }

    fn run(&mut self) -> StageResult {
        let penetration = self.max_penetration();
        self.measurements.start_penetration = penetration;
        if let Some(tolerance) = self.protocol.start_penetration_tolerance
            && penetration > tolerance
        {
            return Err(fail(FailedAt::StartPenetration, format!("hand overlaps the object by {:.1} mm with the fingers open", penetration * 1e3)));
        }
        for (index, stage) in self.protocol.stages.iter().enumerate() {
            let id = StageId { phase: Phase::Trial, index };
            let checked = self.protocol.check_contact_each_stage && !matches!(stage, Stage::Close { .. });
            self.must_hold = (checked && self.reference.is_some()).then_some(id);
            self.running = Running::Stage(id);
            self.run_stage(id, stage)?;
            if checked {
                self.check_held(FailedAt::Stage(id))?;
            }
        }
        self.must_hold = None;
        self.measure_final();
        if let Some(params) = &self.protocol.quality {
            let started = std::time::Instant::now();
            let contacts = self.contacts(params.contacts);
            self.quality = Some(assess(&contacts, params, self.layout.object_radius, &mut self.quality_rng));
            self.analytics_seconds = started.elapsed().as_secs_f64();
        }
        self.check_rule(None)
    }

    /// The perturbation stages after a success. Protocols that check contact after every stage
    /// stop at the first loss; the others are judged at the end only (as the published code),
    /// with the first stage after which the rule failed named as where the object was lost.
    fn run_robustness(&mut self) -> StageResult {
        let mut first_lost: Option<Failure> = None;
        for (index, stage) in self.protocol.robustness.iter().enumerate() {
            let id = StageId { phase: Phase::Robustness, index };
            self.must_hold = self.protocol.check_contact_each_stage.then_some(id);
            self.running = Running::Stage(id);
            self.run_stage(id, stage)?;
            if let Err(lost) = self.check_rule(Some(FailedAt::Stage(id))) {
                if self.protocol.check_contact_each_stage {
                    return Err(lost);
                }
                first_lost.get_or_insert(lost);
            }
        }
        self.check_rule(Some(FailedAt::Final)).map_err(|f| first_lost.unwrap_or(f))
    }

    /// After closing: classify a miss, record the gap, contacts and the reference pose.
    fn after_close(&mut self, id: StageId) -> StageResult {
        let gap = self.finger_gap();
        self.measurements.closed_gap = Some(gap);
        let touching = self.finger_contacts();
        self.measurements.contacts_after_close = Some(touching.iter().sum());
        // The object starts at the world frame (engine::mujoco::scene), so its orientation is the turn since.
        self.measurements.closing_rotation = Some(self.object_com_pose().rotation.angle());
        self.record_reference();
        match touching {
            [0, 0] => Err(fail(FailedAt::NothingGrasped, closed_on_nothing(gap))),
            [0, _] | [_, 0] => Err(fail(FailedAt::Stage(id), "the object touches only one finger after closing")),
            _ => Ok(()),
        }
    }

    fn record_reference(&mut self) {
        self.reference = Some(self.hand_pose().inverse() * self.object_com_pose());
    }

    fn check_held(&self, at: FailedAt) -> StageResult {
        match self.finger_contacts() {
            [0, 0] => Err(fail(at, "the object left the hand")),
            [0, _] | [_, 0] => Err(fail(at, "the object touches only one finger")),
            _ => Ok(()),
        }
    }

    fn measure_final(&mut self) {
        self.measurements.contacts_final = Some(self.finger_contacts().iter().sum());
        if let Some((moved, turned)) = self.motion_in_hand() {
            self.measurements.displacement = Some(moved);
            self.measurements.rotation = Some(turned);
        }
    }

    /// How far the object moved and turned in the hand since the reference pose.
    fn motion_in_hand(&self) -> Option<(f64, f64)> {
        let reference = self.reference?;
        let now = self.hand_pose().inverse() * self.object_com_pose();
        Some(((now.translation.vector - reference.translation.vector).norm(), (reference.rotation.inverse() * now.rotation).angle()))
    }

    /// Checks the success rule now. Failures are attributed to `at`, or, when `None`, to
    /// `final` (contact lost), `slipped` or `too_far`.
    fn check_rule(&self, at: Option<FailedAt>) -> StageResult {
        match self.protocol.success {
            SuccessRule::HeldInHand { max_displacement, max_rotation } => {
                self.check_held(at.unwrap_or(FailedAt::Final))?;
                let (moved, turned) = self.motion_in_hand().unwrap_or((f64::INFINITY, f64::INFINITY));
                if moved >= max_displacement || max_rotation.is_some_and(|limit| turned >= limit) {
                    return Err(fail(at.unwrap_or(FailedAt::Slipped), moved_in_hand(moved, turned, max_displacement, max_rotation)));
                }
                Ok(())
            }
            SuccessRule::HandObjectDistance { max_distance } => {
                let d = self.hand_object_distance();
                if d >= max_distance {
                    return Err(fail(at.unwrap_or(FailedAt::TooFar), format!("hand origin {d:.3} m from the object origin (limit {max_distance} m)")));
                }
                Ok(())
            }
        }
    }

    /// One protocol step (`substeps` engine steps) with the hand target at `target`.
    fn step(&mut self, target: &Pose) -> StageResult {
        let fingers = self.engine.fingers();
        let hold = self.finger_hold.map(|h| [0, 1].map(|i| h.kp * (h.target[i] - fingers[i].opening) - h.kd * fingers[i].speed));
        let command = match self.protocol.physics.finger_drive {
            FingerDrive::Motor => -self.force,
            FingerDrive::ForceLimitedPosition { speed, overshoot, .. } => match self.close_started {
                Some(start) => {
                    let elapsed = (self.steps - start) as f64 * self.protocol.physics.control_dt();
                    (self.layout.open_width - speed * elapsed).max(-overshoot)
                }
                None => self.layout.open_width,
            },
        };
        self.engine.command(&Command {
            hand_target: *target,
            fingers: [0, 1].map(|i| command + hold.map_or(0.0, |h| h[i])),
            object_force: Vector3::new(0.0, 0.0, -self.layout.object_mass * self.gravity),
        });
        for _ in 0..self.protocol.physics.substeps {
            self.engine.step();
        }
        self.steps += 1;
        if self.trace.as_ref().is_some_and(|(every, _)| self.steps.is_multiple_of(*every)) {
            self.record_frame();
        }
        if self.steps > self.step_budget {
            return Err(fail(FailedAt::SimError, format!("step budget of {} steps exceeded", self.step_budget)));
        }
        if let Some(why) = self.engine.instability() {
            return Err(fail(FailedAt::SimError, format!("{why} at step {}", self.steps)));
        }
        match self.must_hold {
            Some(id) if self.object_gone() => Err(fail(FailedAt::Stage(id), "the object left the hand")),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_negative_gap_reads_as_pads_pressed_together() {
        assert_eq!(closed_on_nothing(-0.0012), "the fingers closed without touching the object (their pads pressed 1.2 mm into each other)");
        assert_eq!(closed_on_nothing(-0.00002), "the fingers closed fully without touching the object");
        assert_eq!(closed_on_nothing(0.0123), "the fingers closed to a 12.3 mm gap without touching the object");
        // The bounds of "fully": ±0.05 mm, the first a gap, the second pads pressed together.
        assert!(closed_on_nothing(0.00005).contains("mm gap"), "{}", closed_on_nothing(0.00005));
        assert!(closed_on_nothing(-0.00005).contains("pressed"), "{}", closed_on_nothing(-0.00005));
    }

    #[test]
    fn a_rule_without_a_rotation_limit_says_so() {
        assert_eq!(moved_in_hand(0.0234, 0.1, 0.02, None), "the object moved 23.4 mm and turned 5.7° in the hand (limit 20.0 mm, no rotation limit)");
        assert_eq!(moved_in_hand(0.001, 0.6, 0.02, Some(0.5)), "the object moved 1.0 mm and turned 34.4° in the hand (limits 20.0 mm and 28.6°)");
        let unknown = moved_in_hand(f64::INFINITY, f64::INFINITY, 0.02, None);
        assert!(!unknown.contains("inf"), "{unknown}");
    }
}
