//! rapier (`rapier3d-f64`, enhanced determinism): a rapier world built from the engine-neutral
//! description of the MuJoCo scene ([`NeutralScene`]), so that both engines collide the same
//! shapes with the same masses and friction.
//!
//! How the scene maps (docs/engines.md): the hand is a kinematic body that follows the protocol's
//! hand target as a critically damped spring of the weld's time constant (MuJoCo's hand follows
//! its target through that soft weld); each finger is a dynamic body on a prismatic impulse joint
//! of the hand, with the joint's limits, its damping as a velocity motor, and the protocol's
//! finger drive (a force along the axis for `motor`, a force-limited position motor for
//! `force_limited_position`); the object is a dynamic body of convex parts with the scene's mass
//! and inertia and CCD on. Gravity is zero, as in the MJCF; the protocol's gravity reaches the
//! object as a force at its COM. Friction is Coulomb with the larger of two coefficients (MuJoCo's
//! rule), sleeping off, contact recycling and clustering off (their tolerances are the size of a
//! pad), contacts as stiff as MuJoCo's from `solref` and `solimp`.

use std::sync::Arc;

use anyhow::{Result, bail};
use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude as rp;
use serde::{Deserialize, Serialize};

use super::{Command, DIVERGING_SPEED, Engine, FingerState, HandContact, HandPart, Layout};
use crate::geometry::pose::Pose;
use crate::protocol::Protocol;
use crate::protocol::physics::FingerDrive;
use crate::protocol::rapier::RapierPhysics;
use crate::scene::neutral::{Body, Finger, NeutralScene, ShapeKind};

/// The rapier settings a run uses, recorded in its summary. They are derived from the protocol
/// (timestep, softness, condim, and its `rapier` block) by [`RapierSettings::for_protocol`]; the
/// fixed ones are chosen for a two-finger squeeze (docs/engines.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RapierSettings {
    /// Integration step, s (the protocol's).
    pub timestep: f64,
    /// rapier's length unit, m: its slop (0.005), prediction distance (0.02) and maximum
    /// corrective speed scale with it.
    pub length_unit: f64,
    pub solver_iterations: usize,
    pub internal_pgs_iterations: usize,
    pub friction_in_bias_pass: bool,
    /// `coulomb` (a friction cone per contact point) or `simplified` (one per manifold, with a
    /// twist row: the analogue of MuJoCo's torsional friction, condim 4).
    pub friction_model: String,
    /// Contact softness: the spring's natural frequency (Hz, from `solref`'s time constant) and
    /// damping ratio.
    pub contact_natural_frequency: f64,
    pub contact_damping_ratio: f64,
    pub contact_recycling: bool,
    pub contact_clustering: bool,
    pub object_ccd: bool,
    pub sleeping: bool,
    /// How two shapes' friction coefficients combine.
    pub friction_combine: String,
    /// Every shape's sliding friction times this (the protocol's `rapier` block; 1 but where a
    /// preset's verdicts rest on MuJoCo's soft friction).
    #[serde(default = "crate::protocol::rapier::unscaled")]
    pub friction_scale: f64,
    /// The hand follows its target as a critically damped spring of this time constant, s
    /// (MuJoCo's soft weld to the mocap target, `weld_solref`).
    pub hand_follow_time_constant: f64,
    /// Where the solver values came from: `protocol` (its `rapier` block) or `calibrated` (the
    /// protocol has none).
    pub values_from: String,
}

impl RapierSettings {
    pub fn for_protocol(protocol: &Protocol) -> Self {
        let p = &protocol.physics;
        let own = protocol.rapier.unwrap_or_else(RapierPhysics::calibrated);
        let [time_constant, damping_ratio] = p.solref;
        RapierSettings {
            timestep: p.timestep,
            length_unit: 0.1,
            solver_iterations: own.solver_iterations,
            internal_pgs_iterations: own.internal_pgs_iterations,
            friction_in_bias_pass: own.friction_in_bias_pass,
            friction_model: if p.condim >= 4 { "simplified" } else { "coulomb" }.into(),
            contact_natural_frequency: contact_frequency(time_constant, damping_ratio, p.solimp[1]),
            contact_damping_ratio: own.contact_damping_ratio,
            contact_recycling: false,
            contact_clustering: false,
            object_ccd: true,
            sleeping: false,
            friction_combine: "max".into(),
            friction_scale: own.friction_scale,
            hand_follow_time_constant: p.weld_solref[0],
            values_from: if protocol.rapier.is_some() { "protocol" } else { "calibrated" }.into(),
        }
    }

    fn integration_parameters(&self) -> rp::IntegrationParameters {
        let softness = rp::SpringCoefficients::new(self.contact_natural_frequency, self.contact_damping_ratio);
        rp::IntegrationParameters {
            dt: self.timestep,
            length_unit: self.length_unit,
            num_solver_iterations: self.solver_iterations,
            num_internal_pgs_iterations: self.internal_pgs_iterations,
            friction_in_bias_pass: self.friction_in_bias_pass,
            friction_model: if self.friction_model == "coulomb" { rp::FrictionModel::Coulomb } else { rp::FrictionModel::Simplified },
            contact_softness: softness,
            static_contact_softness: softness,
            contact_recycling: self.contact_recycling,
            contact_clustering: self.contact_clustering,
            ..rp::IntegrationParameters::default()
        }
    }
}

/// The natural frequency (Hz) of a rapier contact as stiff as MuJoCo's pressed-in one. MuJoCo's
/// `solref` is a mass-spring-damper of ω = 1 / (time constant · damping ratio) on the contact's
/// effective mass, and its impedance d (`solimp`'s second value, reached from its width inwards)
/// makes the constraint d / (1 − d) times stiffer than that spring; rapier's soft contact is the
/// spring alone, so its frequency is ω·√(d / (1 − d)). (With ω alone, 100 N of grip pushed the
/// fingers through a box.)
fn contact_frequency(time_constant: f64, damping_ratio: f64, impedance: f64) -> f64 {
    (impedance / (1.0 - impedance)).sqrt() / (std::f64::consts::TAU * time_constant * damping_ratio)
}

/// How the fingers are driven, as rapier applies it.
#[derive(Debug, Clone, Copy)]
enum Drive {
    /// A force along the joint, clamped to ±`max_force`.
    Force { max_force: f64 },
    /// A position motor of stiffness `kp`, its force clamped to ±`max_force`.
    Position { kp: f64, max_force: f64 },
}

/// Collider user data: which part a collider belongs to.
const PALM: u128 = 0;
const FINGER: [u128; 2] = [1, 2];
const OBJECT: u128 = 3;

/// One object's scene for rapier, shared by the workers: the shapes built once.
pub struct RapierWorld {
    prototype: Arc<Prototype>,
}

struct Prototype {
    scene: NeutralScene,
    settings: RapierSettings,
    drive: Drive,
    layout: Layout,
    /// Colliders of the hand, the fingers and the object, relative to their bodies.
    hand: Vec<rp::ColliderBuilder>,
    fingers: [Vec<rp::ColliderBuilder>; 2],
    object: Vec<rp::ColliderBuilder>,
}

impl RapierWorld {
    pub fn new(scene: NeutralScene, protocol: &Protocol) -> Result<Self> {
        let settings = RapierSettings::for_protocol(protocol);
        let drive = match protocol.physics.finger_drive {
            FingerDrive::Motor => Drive::Force { max_force: protocol.physics.max_finger_force },
            FingerDrive::ForceLimitedPosition { kp, .. } => Drive::Position { kp, max_force: protocol.grip_force },
        };
        let hand_groups = rp::InteractionGroups::new(rp::Group::GROUP_1, rp::Group::GROUP_2, rp::InteractionTestMode::And);
        let object_groups = rp::InteractionGroups::new(rp::Group::GROUP_2, rp::Group::GROUP_1, rp::InteractionTestMode::And);
        let scale = settings.friction_scale;
        let hand = colliders(&scene.hand, PALM, hand_groups, scale)?;
        let fingers = [colliders(&scene.fingers[0].body, FINGER[0], hand_groups, scale)?, colliders(&scene.fingers[1].body, FINGER[1], hand_groups, scale)?];
        let object = colliders(&scene.object, OBJECT, object_groups, scale)?;
        let layout = scene.layout();
        Ok(RapierWorld { prototype: Arc::new(Prototype { scene, settings, drive, layout, hand, fingers, object }) })
    }

    pub fn instance(&self) -> RapierEngine {
        let mut engine = RapierEngine {
            prototype: Arc::clone(&self.prototype),
            world: rp::PhysicsWorld::new(),
            hand: rp::RigidBodyHandle::invalid(),
            fingers: [rp::RigidBodyHandle::invalid(); 2],
            joints: [rp::ImpulseJointHandle::invalid(); 2],
            object: rp::RigidBodyHandle::invalid(),
            hand_motion: HandMotion::at_rest(Pose::identity()),
        };
        engine.reset(&Pose::identity());
        engine
    }
}

/// The colliders of a body's shapes, massless (the body's inertial sets its mass), their friction
/// scaled by `friction_scale`.
fn colliders(body: &Body, part: u128, groups: rp::InteractionGroups, friction_scale: f64) -> Result<Vec<rp::ColliderBuilder>> {
    body.shapes
        .iter()
        .map(|shape| {
            let builder = match &shape.kind {
                ShapeKind::Box { half_extents: [x, y, z] } => rp::ColliderBuilder::cuboid(*x, *y, *z),
                ShapeKind::Sphere { radius } => rp::ColliderBuilder::ball(*radius),
                ShapeKind::Capsule { radius, half_length } => rp::ColliderBuilder::capsule_z(*half_length, *radius),
                // parry's cylinder runs along y; the scene's along z.
                ShapeKind::Cylinder { radius, half_length } => rp::ColliderBuilder::new(rp::SharedShape::cylinder(*half_length, *radius)),
                ShapeKind::ConvexHull { points } => {
                    let points: Vec<rp::Vector> = points.iter().map(|p| rp::Vector::new(p[0], p[1], p[2])).collect();
                    match rp::ColliderBuilder::convex_hull(&points) {
                        Some(builder) => builder,
                        None => bail!("shape {:?}: its {} points have no convex hull", shape.name, points.len()),
                    }
                }
            };
            let mut pose = to_rapier(&shape.pose.pose());
            if matches!(shape.kind, ShapeKind::Cylinder { .. }) {
                pose.rotation *= rp::Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2);
            }
            Ok(builder
                .position(pose)
                .density(0.0)
                .friction(shape.friction * friction_scale)
                .friction_combine_rule(rp::CoefficientCombineRule::Max)
                .restitution(0.0)
                .collision_groups(groups)
                .user_data(part))
        })
        .collect()
}

fn to_rapier(pose: &Pose) -> rp::Pose {
    let (t, q) = (pose.translation.vector, pose.rotation);
    rp::Pose::from_parts(rp::Vector::new(t.x, t.y, t.z), rp::Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize())
}

fn from_rapier(pose: &rp::Pose) -> Pose {
    let (t, q) = (pose.translation, pose.rotation);
    Pose::from_parts(Translation3::new(t.x, t.y, t.z), UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)))
}

fn vector(v: rp::Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn mass_properties(body: &Body) -> rp::MassProperties {
    let inertial = &body.inertial;
    let frame = to_rapier(&inertial.frame.pose());
    let [ix, iy, iz] = inertial.principal_inertia;
    rp::MassProperties::with_principal_inertia_frame(frame.translation, inertial.mass, rp::Vector::new(ix, iy, iz), frame.rotation)
}

/// A worker's rapier world for one object, rebuilt from the shared shapes at every trial so that
/// no solver state (warm starts, contact caches) carries over from one grasp to the next.
pub struct RapierEngine {
    prototype: Arc<Prototype>,
    world: rp::PhysicsWorld,
    hand: rp::RigidBodyHandle,
    fingers: [rp::RigidBodyHandle; 2],
    joints: [rp::ImpulseJointHandle; 2],
    object: rp::RigidBodyHandle,
    hand_motion: HandMotion,
}

/// The kinematic hand's motion towards its target: a critically damped spring of natural
/// frequency ω per axis, in translation and in rotation, integrated semi-implicitly. MuJoCo's hand
/// is a free body welded softly to its target, so it lags the target in the same way; the
/// object's reaction on the hand, which moves MuJoCo's heavy hand by little, is left out.
#[derive(Debug, Clone, Copy)]
struct HandMotion {
    pose: Pose,
    target: Pose,
    velocity: Vector3<f64>,
    angular_velocity: Vector3<f64>,
}

impl HandMotion {
    fn at_rest(pose: Pose) -> Self {
        HandMotion { pose, target: pose, velocity: Vector3::zeros(), angular_velocity: Vector3::zeros() }
    }

    /// The pose after `dt` with natural frequency `omega`.
    fn advance(&mut self, dt: f64, omega: f64) -> Pose {
        let error = self.target.translation.vector - self.pose.translation.vector;
        let turn = (self.target.rotation * self.pose.rotation.inverse()).scaled_axis();
        self.velocity += dt * (omega * omega * error - 2.0 * omega * self.velocity);
        self.angular_velocity += dt * (omega * omega * turn - 2.0 * omega * self.angular_velocity);
        self.pose.translation.vector += dt * self.velocity;
        self.pose.rotation = UnitQuaternion::from_scaled_axis(dt * self.angular_velocity) * self.pose.rotation;
        self.pose
    }
}

impl RapierEngine {
    fn attach(&mut self, colliders: &[rp::ColliderBuilder], body: rp::RigidBodyHandle) {
        for collider in colliders {
            self.world.colliders.insert_with_parent(collider.clone(), body, &mut self.world.bodies);
        }
    }

    /// The prismatic joint of a finger: frames on the hand and on the finger that coincide at the
    /// joint's reference value, the slide along the frames' x axis.
    fn finger_joint(&self, finger: &Finger) -> rp::GenericJoint {
        let axis = Vector3::from(finger.axis).normalize();
        let to_axis =
            UnitQuaternion::rotation_between(&Vector3::x(), &axis).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
        let on_finger = Pose::from_parts(Translation3::identity(), to_axis);
        let on_hand = finger.frame_at_reference.pose() * on_finger;
        let mut joint = rp::GenericJointBuilder::new(rp::JointAxesMask::LOCKED_PRISMATIC_AXES)
            .local_frame1(to_rapier(&on_hand))
            .local_frame2(to_rapier(&on_finger))
            .limits(rp::JointAxis::LinX, [finger.range[0] - finger.reference, finger.range[1] - finger.reference])
            .contacts_enabled(false)
            .build();
        joint.set_motor_model(rp::JointAxis::LinX, rp::MotorModel::ForceBased);
        joint
    }

    fn finger_state(&self, i: usize) -> FingerState {
        let finger = &self.prototype.scene.fingers[i];
        let (hand, body) = (&self.world.bodies[self.hand], &self.world.bodies[self.fingers[i]]);
        let hand_pose = from_rapier(hand.position());
        let axis = from_rapier(body.position()).rotation * Vector3::from(finger.axis).normalize();
        let origin = hand_pose * Point3::from(Vector3::from(finger.frame_at_reference.position));
        let here = Point3::from(vector(body.position().translation));
        let r = here - Point3::from(hand_pose.translation.vector);
        let hand_velocity = vector(hand.linvel()) + vector(hand.angvel()).cross(&r);
        FingerState { opening: finger.reference + (here - origin).dot(&axis), speed: (vector(body.linvel()) - hand_velocity).dot(&axis) }
    }

    fn part(&self, collider: rp::ColliderHandle) -> u128 {
        self.world.colliders[collider].user_data
    }

    /// Each hand–object contact point, solved or speculative.
    fn contact_points(&self) -> Vec<ContactPoint> {
        let mut points = Vec::new();
        for pair in self.world.narrow_phase.contact_pairs() {
            let parts = [self.part(pair.collider1), self.part(pair.collider2)];
            let Some(object_side) = parts.iter().position(|&p| p == OBJECT) else { continue };
            let part = match parts[1 - object_side] {
                PALM => HandPart::Palm,
                p => HandPart::Finger(if p == FINGER[0] { 0 } else { 1 }),
            };
            let (one, two) = (&self.world.colliders[pair.collider1], &self.world.colliders[pair.collider2]);
            let first = from_rapier(one.position());
            let friction = one.friction().max(two.friction());
            // rapier's manifold normal points from the first collider to the second.
            let sign = if object_side == 1 { 1.0 } else { -1.0 };
            for manifold in pair.manifolds() {
                let normal = vector(manifold.data.normal) * sign;
                for point in &manifold.points {
                    let on_first = first * Point3::from(vector(point.local_p1));
                    let middle = on_first + vector(manifold.data.normal) * (0.5 * point.dist);
                    points.push(ContactPoint { part, position: middle, normal, impulse: point.data.impulse, separation: point.dist, friction });
                }
            }
        }
        points
    }
}

/// A hand–object contact point of rapier's manifolds.
struct ContactPoint {
    part: HandPart,
    /// Half-way between the two surfaces, world frame.
    position: Point3<f64>,
    /// Into the object.
    normal: Vector3<f64>,
    /// The normal impulse of the last step, N·s.
    impulse: f64,
    /// Negative when the shapes overlap, m.
    separation: f64,
    /// The combined (larger) sliding friction coefficient.
    friction: f64,
}

impl ContactPoint {
    /// Closed, or carrying force (a speculative point the solver used).
    fn touching(&self) -> bool {
        self.impulse > 0.0 || self.separation <= 0.0
    }
}

impl Engine for RapierEngine {
    fn layout(&self) -> &Layout {
        &self.prototype.layout
    }

    fn reset(&mut self, hand: &Pose) {
        let prototype = Arc::clone(&self.prototype);
        let scene = &prototype.scene;
        self.world = rp::PhysicsWorld::new();
        self.world.gravity = rp::Vector::ZERO;
        self.world.integration_parameters = prototype.settings.integration_parameters();
        let sleeping = prototype.settings.sleeping;
        self.hand_motion = HandMotion::at_rest(*hand);
        self.hand = self.world.bodies.insert(rp::RigidBodyBuilder::kinematic_position_based().pose(to_rapier(hand)).can_sleep(sleeping));
        self.attach(&prototype.hand, self.hand);
        for i in 0..2 {
            let finger = &scene.fingers[i];
            let pose = hand * finger.frame_at_reference.pose();
            let body = rp::RigidBodyBuilder::dynamic().pose(to_rapier(&pose)).additional_mass_properties(mass_properties(&finger.body)).can_sleep(sleeping);
            self.fingers[i] = self.world.bodies.insert(body);
            self.attach(&prototype.fingers[i], self.fingers[i]);
            let joint = self.finger_joint(finger);
            self.joints[i] = self.world.impulse_joints.insert(self.hand, self.fingers[i], joint, true);
        }
        let object = rp::RigidBodyBuilder::dynamic()
            .additional_mass_properties(mass_properties(&scene.object))
            .ccd_enabled(prototype.settings.object_ccd)
            .can_sleep(sleeping);
        self.object = self.world.bodies.insert(object);
        self.attach(&prototype.object, self.object);
        // A step of no time only updates collision detection: the start's contacts.
        let dt = self.world.integration_parameters.dt;
        self.world.integration_parameters.dt = 0.0;
        self.world.step();
        self.world.integration_parameters.dt = dt;
    }

    fn command(&mut self, command: &Command) {
        let prototype = Arc::clone(&self.prototype);
        self.hand_motion.target = command.hand_target;
        for i in 0..2 {
            let finger = &prototype.scene.fingers[i];
            let joint = &mut self.world.impulse_joints.get_mut(self.joints[i], true).expect("the finger's joint exists").data;
            let force = match prototype.drive {
                Drive::Force { max_force } => {
                    joint.set_motor(rp::JointAxis::LinX, 0.0, 0.0, 0.0, finger.damping);
                    command.fingers[i].clamp(-max_force, max_force)
                }
                Drive::Position { kp, max_force } => {
                    joint.set_motor(rp::JointAxis::LinX, command.fingers[i] - finger.reference, 0.0, kp, finger.damping);
                    joint.set_motor_max_force(rp::JointAxis::LinX, max_force);
                    0.0
                }
            };
            let body = &mut self.world.bodies[self.fingers[i]];
            let axis = body.position().rotation * rp::Vector::new(finger.axis[0], finger.axis[1], finger.axis[2]).normalize();
            body.reset_forces(true);
            body.add_force(axis * force, true);
        }
        let object = &mut self.world.bodies[self.object];
        object.reset_forces(true);
        let f = command.object_force;
        object.add_force(rp::Vector::new(f.x, f.y, f.z), true);
    }

    fn step(&mut self) {
        let settings = &self.prototype.settings;
        let next = self.hand_motion.advance(settings.timestep, 1.0 / settings.hand_follow_time_constant);
        self.world.bodies[self.hand].set_next_kinematic_position(to_rapier(&next));
        self.world.step();
    }

    fn hand_pose(&self) -> Pose {
        from_rapier(self.world.bodies[self.hand].position())
    }

    fn object_frame(&self) -> Pose {
        from_rapier(self.world.bodies[self.object].position())
    }

    fn object_com(&self) -> Point3<f64> {
        Point3::from(vector(self.world.bodies[self.object].center_of_mass()))
    }

    fn fingers(&self) -> [FingerState; 2] {
        [self.finger_state(0), self.finger_state(1)]
    }

    fn hand_body_poses(&self) -> Vec<Pose> {
        // The neutral scene has slide fingers only (MJCF grippers are refused on this engine).
        Vec::new()
    }

    fn contacts(&self) -> Vec<HandContact> {
        let dt = self.world.integration_parameters.dt;
        // rapier has no torsional friction: reported as 0.
        self.contact_points()
            .into_iter()
            .filter(ContactPoint::touching)
            .map(|p| HandContact { part: p.part, position: p.position, normal: p.normal, normal_force: p.impulse / dt, friction: [p.friction, 0.0] })
            .collect()
    }

    fn finger_contacts(&self) -> [u32; 2] {
        let mut count = [0; 2];
        for point in self.contact_points() {
            if let HandPart::Finger(i) = point.part
                && point.touching()
            {
                count[i] += 1;
            }
        }
        count
    }

    fn max_penetration(&self) -> f64 {
        self.contact_points().iter().map(|p| -p.separation).fold(0.0, f64::max)
    }

    fn instability(&self) -> Option<String> {
        for handle in [self.object, self.fingers[0], self.fingers[1]] {
            let body = &self.world.bodies[handle];
            let (t, v, w) = (body.position().translation, body.linvel(), body.angvel());
            if [t, v, w].iter().any(|x| !x.is_finite()) {
                return Some("non-finite state".into());
            }
            if let Some(speed) = [v.length(), w.length()].into_iter().find(|s| *s > DIVERGING_SPEED) {
                return Some(format!("diverging: a speed of {speed:.3e}"));
            }
        }
        None
    }
}
