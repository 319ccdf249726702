//! The protocol stages: how each one moves the hand target and drives the fingers.

use std::f64::consts::TAU;

use nalgebra::{Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;

use super::{FingerHold, Sim, StageResult};
use crate::geometry::pose::Pose;
use crate::protocol::{AxisFrame, Centre, Pivot, Stage, StageId};

impl Sim<'_, '_> {
    pub(super) fn run_stage(&mut self, id: StageId, stage: &Stage) -> StageResult {
        let dt = self.protocol.physics.control_dt();
        let steps_for = |seconds: f64| steps_in(seconds, dt);
        let base = self.base;
        match stage {
            Stage::Close { max_time, settle_speed, settle_time } => {
                self.force = self.protocol.grip_force;
                self.close_started = Some(self.steps);
                let needed = steps_for(*settle_time).max(1);
                let mut settled = 0;
                for _ in 0..steps_for(*max_time) {
                    self.step(&base)?;
                    let moving = self.engine.fingers().iter().any(|f| f.speed.abs() >= *settle_speed);
                    settled = if moving { 0 } else { settled + 1 };
                    if settled >= needed {
                        break;
                    }
                }
                self.after_close(id)
            }
            Stage::GravityOn { g } => {
                self.gravity = *g;
                Ok(())
            }
            Stage::Hold { duration } => self.hold(*duration),
            Stage::Lift { height, duration } => {
                let n = steps_for(*duration);
                for k in 1..=n {
                    let s = min_jerk(k as f64 / n as f64);
                    self.step(&(Translation3::new(0.0, 0.0, height * s) * base))?;
                }
                self.base = Translation3::new(0.0, 0.0, *height) * base;
                Ok(())
            }
            Stage::ShakeTranslate { axis, frame, amplitude, frequency, cycles, .. } => {
                let axis = Vector3::from(*axis).normalize();
                for k in 1..=steps_for(cycles / frequency) {
                    let offset = axis * *amplitude * (std::f64::consts::TAU * frequency * k as f64 * dt).sin();
                    let target = match frame {
                        AxisFrame::Hand => base * Translation3::from(offset),
                        AxisFrame::World => Translation3::from(offset) * base,
                    };
                    self.step(&target)?;
                }
                Ok(())
            }
            Stage::ShakeRotate { axis, amplitude, frequency, cycles, .. } => {
                let axis = Unit::new_normalize(Vector3::from(*axis));
                let tcp = Translation3::from(self.layout.tcp);
                for k in 1..=steps_for(cycles / frequency) {
                    let angle = amplitude * (std::f64::consts::TAU * frequency * k as f64 * dt).sin();
                    let turn = UnitQuaternion::from_axis_angle(&axis, angle);
                    self.step(&(base * tcp * turn * tcp.inverse()))?;
                }
                Ok(())
            }
            Stage::Squeeze { steps, force } => {
                self.force = *force;
                (0..*steps).try_for_each(|_| self.step(&base))?;
                self.record_reference();
                Ok(())
            }
            Stage::RampForce { steps, increment } => {
                for _ in 0..*steps {
                    self.force += increment;
                    self.step(&base)?;
                }
                Ok(())
            }
            Stage::AttractTo { steps, goal, fraction, kp, kd } => {
                let target = self.engine.fingers().map(|f| f.opening);
                self.finger_hold = Some(FingerHold { target, kp: *kp, kd: *kd });
                let goal = Vector3::from(*goal);
                let mut pose = base;
                for _ in 0..*steps {
                    // As the published controller: a fraction of the way from where the hand is.
                    let p = self.hand_pose().translation.vector;
                    pose.translation.vector = p + (goal - p) * *fraction;
                    self.step(&pose)?;
                }
                self.base = pose;
                Ok(())
            }
            Stage::HoldUntil { step } => {
                while self.steps < *step {
                    self.step(&base)?;
                }
                Ok(())
            }
            Stage::Oscillate { axis, amplitude_per_k, time_constant_per_k, oscillations, centre, .. } => {
                let axis = Vector3::from(*axis).normalize();
                let (amplitude, tau) = (amplitude_per_k * self.k, time_constant_per_k * self.k);
                let steps = *oscillations as u64 * (TAU * tau / dt).floor() as u64;
                let mut target = base;
                for n in 1..=steps {
                    let origin = match centre {
                        Centre::Fixed => base.translation.vector,
                        Centre::CurrentHand => self.hand_pose().translation.vector,
                    };
                    let offset = axis * amplitude * (n as f64 * dt / tau).sin();
                    target = Pose::from_parts(Translation3::from(origin + offset), base.rotation);
                    self.step(&target)?;
                }
                if *centre == Centre::CurrentHand {
                    self.base = target;
                }
                Ok(())
            }
            Stage::RandomRotations { count, move_time, hold_time, pivot, .. } => {
                for _ in 0..*count {
                    let rotation = random_rotation(&mut self.rng);
                    let goal = self.turned(&self.base, rotation, *pivot);
                    self.move_to(goal, *move_time)?;
                    self.hold(*hold_time)?;
                }
                Ok(())
            }
            Stage::RandomRotateTranslate { count, move_time, hold_time, distance_per_k, pivot, drift, .. } => {
                let distance = distance_per_k * self.k;
                for _ in 0..*count {
                    let rotation = random_rotation(&mut self.rng);
                    let shift = random_axis(&mut self.rng) * distance;
                    let turned = self.turned(&base, rotation, *pivot);
                    if *drift {
                        for _ in 0..steps_for(move_time + hold_time) {
                            let hand = self.hand_pose().translation.vector;
                            self.base = Pose::from_parts(Translation3::from(hand + shift), turned.rotation);
                            self.step(&self.base.clone())?;
                        }
                    } else {
                        self.move_to(Translation3::from(shift) * turned, *move_time)?;
                        self.hold(*hold_time)?;
                    }
                }
                Ok(())
            }
        }
    }

    fn steps_for(&self, seconds: f64) -> u64 {
        steps_in(seconds, self.protocol.physics.control_dt())
    }

    pub(super) fn hold(&mut self, duration: f64) -> StageResult {
        let base = self.base;
        (0..self.steps_for(duration)).try_for_each(|_| self.step(&base))
    }

    /// Moves the hand target from the current base to `goal` with a minimum-jerk profile
    /// (position interpolated, orientation slerped); a zero duration jumps.
    pub(super) fn move_to(&mut self, goal: Pose, duration: f64) -> StageResult {
        let start = self.base;
        let steps = self.steps_for(duration);
        for n in 1..=steps {
            let s = min_jerk(n as f64 / steps as f64);
            let translation = start.translation.vector.lerp(&goal.translation.vector, s);
            let rotation = start.rotation.slerp(&goal.rotation, s);
            self.step(&Pose::from_parts(Translation3::from(translation), rotation))?;
        }
        self.base = goal;
        Ok(())
    }

    /// `pose` turned to the absolute orientation `rotation`, keeping `pivot` in place.
    pub(super) fn turned(&self, pose: &Pose, rotation: UnitQuaternion<f64>, pivot: Pivot) -> Pose {
        let translation = match pivot {
            Pivot::HandOrigin => pose.translation.vector,
            Pivot::Tcp => (pose * Point3::from(self.layout.tcp)).coords - rotation * self.layout.tcp,
        };
        Pose::from_parts(Translation3::from(translation), rotation)
    }
}

/// Control steps of length `dt` that make up `seconds`.
fn steps_in(seconds: f64, dt: f64) -> u64 {
    (seconds / dt).round() as u64
}

/// Minimum-jerk interpolation 10τ³ − 15τ⁴ + 6τ⁵ (zero speed and acceleration at both ends).
fn min_jerk(tau: f64) -> f64 {
    tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau)
}

/// A rotation uniform on SO(3) (Shoemake's method).
fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::from_quaternion(Quaternion::new(b * (TAU * u3).cos(), a * (TAU * u2).sin(), a * (TAU * u2).cos(), b * (TAU * u3).sin()))
}

/// A direction uniform on the unit sphere.
fn random_axis(rng: &mut impl Rng) -> Vector3<f64> {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi = rng.random_range(0.0..TAU);
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn a_duration_is_the_nearest_whole_number_of_control_steps() {
        assert_eq!(steps_in(0.1, 0.002), 50);
        assert_eq!(steps_in(0.1009, 0.002), 50);
        assert_eq!(steps_in(0.1011, 0.002), 51);
        assert_eq!(steps_in(0.0, 0.002), 0);
    }

    #[test]
    fn minimum_jerk_starts_and_ends_at_rest_and_passes_half_way_at_half_time() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-15);
        // 10τ³ − 15τ⁴ + 6τ⁵ at τ = 0.25: 0.15625 − 0.05859375 + 0.005859375.
        assert!((min_jerk(0.25) - 0.103515625).abs() < 1e-15, "{}", min_jerk(0.25));
        let h = 1e-4;
        for end in [0.0, 1.0 - h] {
            let speed = (min_jerk(end + h) - min_jerk(end)) / h;
            assert!(speed.abs() < 1e-6, "speed {speed} at {end}");
        }
        // The peak speed, 15/8 of the mean, at half time.
        let speed = (min_jerk(0.5 + h / 2.0) - min_jerk(0.5 - h / 2.0)) / h;
        assert!((speed - 1.875).abs() < 1e-6, "{speed}");
    }

    #[test]
    fn random_rotations_are_uniform_on_so3() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let draws = 20_000;
        let (mut mean, mut angle) = (nalgebra::Matrix3::zeros(), 0.0);
        for _ in 0..draws {
            let rotation = random_rotation(&mut rng);
            assert!((rotation.quaternion().norm() - 1.0).abs() < 1e-12);
            mean += rotation.to_rotation_matrix().into_inner() / draws as f64;
            angle += rotation.angle() / draws as f64;
        }
        // Uniform on SO(3): every entry of the mean matrix is 0, and the angle's density is
        // (1 − cos θ)/π on [0, π], whose mean is π/2 + 2/π.
        assert!(mean.amax() < 0.02, "{mean}");
        let expected = std::f64::consts::FRAC_PI_2 + 2.0 / std::f64::consts::PI;
        assert!((angle - expected).abs() < 0.01, "mean angle {angle} against {expected}");
    }

    #[test]
    fn random_axes_are_uniform_on_the_sphere() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let draws = 20_000;
        let (mut mean, mut spread) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..draws {
            let axis = random_axis(&mut rng);
            assert!((axis.norm() - 1.0).abs() < 1e-12);
            mean += axis / draws as f64;
            spread += axis.component_mul(&axis) / draws as f64;
        }
        // Each coordinate has mean 0 and mean square 1/3.
        assert!(mean.amax() < 0.02, "{mean}");
        assert!(spread.iter().all(|s| (s - 1.0 / 3.0).abs() < 0.01), "{spread}");
    }
}
