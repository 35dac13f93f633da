//! Motion control: from a target on the field to wheel speeds, avoiding other robots.
//!
//! [`MotionController::drive_to`] is the one way every skill moves a robot. It steers along the
//! direction to the target bent away from nearby obstacles (a potential field, as VSSS teams
//! use), turns the heading error into a turn rate with a PD law (the measured turn rate is the
//! derivative term, so the law needs no memory), scales the forward speed down while the robot
//! is not yet facing its path, and drives backwards when that needs less turning: a
//! differential-drive robot is symmetric, and a VSSS robot that always turns around first is
//! slow. Wheel speeds are saturated to the robot model's maximum.
//!
//! ```
//! use coach_core::field::Vec2;
//! use coach_core::motion::{MotionController, Target};
//! use coach_core::world::Robot;
//! let robot = Robot::at(Vec2::new(0.0, 0.0), 0.0);
//! let w = MotionController::default().drive_to(&robot, &Target::point(Vec2::new(0.5, 0.0)), &[]);
//! assert!(w.left > 0.0 && (w.left - w.right).abs() < 1e-3); // straight ahead
//! let w = MotionController::default().drive_to(&robot, &Target::point(Vec2::new(-0.5, 0.0)), &[]);
//! assert!(w.left < 0.0 && (w.left - w.right).abs() < 1e-3); // straight back, no U-turn
//! ```

use core::f32::consts::{FRAC_PI_2, PI};

use serde::{Deserialize, Serialize};

use crate::field::{Vec2, wrap_angle};
use crate::robot::{RobotModel, WheelSpeeds};
use crate::world::Robot;

/// Where a skill wants a robot to go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The point to reach.
    pub pos: Vec2,
    /// Speed to hold on the way, as a fraction of the robot's top speed (0..=1).
    pub speed: f32,
    /// Heading to turn to once there (radians), or `None` to just stop.
    pub final_heading: Option<f32>,
    /// Whether the robot may drive backwards toward it.
    pub allow_reverse: bool,
}

impl Target {
    /// A point to reach at full speed, forwards or backwards, with no final heading.
    pub fn point(pos: Vec2) -> Target {
        Target { pos, speed: 1.0, final_heading: None, allow_reverse: true }
    }
}

/// Gains and limits of the motion controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionController {
    /// The robot being driven.
    pub model: RobotModel,
    /// Turn rate per radian of heading error, 1/s.
    pub heading_kp: f32,
    /// Damping on the measured turn rate (the derivative term).
    pub heading_kd: f32,
    /// Forward speed per metre of distance left, 1/s (slows the robot on arrival).
    pub distance_kp: f32,
    /// Within this distance the robot counts as arrived, metres.
    pub arrive_radius: f32,
    /// Obstacles closer than this bend the path, metres.
    pub avoid_radius: f32,
    /// Strength of the bend at contact, relative to the pull of the target.
    pub avoid_gain: f32,
    /// Largest turn rate commanded, rad/s.
    pub max_turn_rate: f32,
}

impl Default for MotionController {
    fn default() -> Self {
        MotionController {
            model: RobotModel::FIRASIM,
            heading_kp: 12.0,
            heading_kd: 0.15,
            distance_kp: 6.0,
            arrive_radius: 0.012,
            avoid_radius: 0.14,
            avoid_gain: 1.6,
            max_turn_rate: 20.0,
        }
    }
}

/// The unit vector at `angle`.
pub fn unit(angle: f32) -> Vec2 {
    Vec2::new(libm::cosf(angle), libm::sinf(angle))
}

/// The angle of `v` (0 for the zero vector).
pub fn angle_of(v: Vec2) -> f32 {
    libm::atan2f(v.y, v.x)
}

impl MotionController {
    /// The direction to head from `from` toward `to`, bent away from `obstacles` that are close
    /// and ahead. The result is a unit vector (or zero when `from == to`).
    pub fn steer(&self, from: Vec2, to: Vec2, obstacles: &[Vec2]) -> Vec2 {
        let to_target = to - from;
        let distance = to_target.norm();
        if distance < 1e-6 {
            return Vec2::zeros();
        }
        let pull = to_target / distance;
        let mut dir = pull;
        for obstacle in obstacles {
            let away = from - *obstacle;
            let d = away.norm();
            let ahead = pull.dot(&(-away)) > 0.0;
            if d < self.avoid_radius && d > 1e-6 && ahead && d < distance {
                let strength = self.avoid_gain * (self.avoid_radius - d) / self.avoid_radius;
                // Push sideways (perpendicular to the path, on the side the robot already is),
                // so the robot goes round instead of stopping in front of the obstacle.
                let side = Vec2::new(-pull.y, pull.x);
                let sign = if side.dot(&away) >= 0.0 { 1.0 } else { -1.0 };
                dir += side * (sign * strength) + (away / d) * (0.5 * strength);
            }
        }
        let n = dir.norm();
        if n > 1e-6 { dir / n } else { pull }
    }

    /// Wheel speeds that turn `robot` in place toward `heading`.
    pub fn turn_to(&self, robot: &Robot, heading: f32, allow_reverse: bool) -> WheelSpeeds {
        let mut error = wrap_angle(heading - robot.angle());
        if allow_reverse && libm::fabsf(error) > FRAC_PI_2 {
            error = wrap_angle(error + PI);
        }
        let omega = self.turn_rate(error, robot.omega);
        self.model.wheels_from_body(0.0, omega)
    }

    fn turn_rate(&self, error: f32, measured: f32) -> f32 {
        (self.heading_kp * error - self.heading_kd * measured).clamp(-self.max_turn_rate, self.max_turn_rate)
    }

    /// Wheel speeds that take `robot` toward `target`, around `obstacles`.
    pub fn drive_to(&self, robot: &Robot, target: &Target, obstacles: &[Vec2]) -> WheelSpeeds {
        let distance = (target.pos - robot.pos).norm();
        if !(distance.is_finite()) {
            return WheelSpeeds::STOP;
        }
        if distance < self.arrive_radius {
            return match target.final_heading {
                Some(h) => self.turn_to(robot, h, target.allow_reverse),
                None => WheelSpeeds::STOP,
            };
        }
        let dir = self.steer(robot.pos, target.pos, obstacles);
        let mut error = wrap_angle(angle_of(dir) - robot.angle());
        let mut sign = 1.0;
        if target.allow_reverse && libm::fabsf(error) > FRAC_PI_2 {
            error = wrap_angle(error + PI);
            sign = -1.0;
        }
        let top = self.model.max_speed() * target.speed.clamp(0.0, 1.0);
        let cruise = libm::fminf(top, self.distance_kp * distance);
        let alignment = libm::fmaxf(libm::cosf(error), 0.0);
        let v = sign * cruise * alignment * alignment;
        let omega = self.turn_rate(error, robot.omega);
        self.model.wheels_from_body(v, omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_target_to_the_left_turns_left() {
        let robot = Robot::at(Vec2::zeros(), 0.0);
        let w = MotionController::default().drive_to(&robot, &Target::point(Vec2::new(0.2, 0.2)), &[]);
        assert!(w.right > w.left);
    }

    #[test]
    fn forward_only_targets_behind_turn_around() {
        let robot = Robot::at(Vec2::zeros(), 0.0);
        let target = Target { allow_reverse: false, ..Target::point(Vec2::new(-0.5, 0.01)) };
        let w = MotionController::default().drive_to(&robot, &target, &[]);
        assert!((w.left + w.right).abs() < 1.0, "barely moves while turning");
        assert!(w.right > w.left);
    }

    #[test]
    fn arriving_stops_or_turns_to_the_final_heading() {
        let c = MotionController::default();
        let robot = Robot::at(Vec2::new(0.1, 0.1), 0.0);
        assert_eq!(c.drive_to(&robot, &Target::point(Vec2::new(0.1, 0.1)), &[]), WheelSpeeds::STOP);
        let turn = Target { final_heading: Some(1.0), allow_reverse: false, ..Target::point(robot.pos) };
        let w = c.drive_to(&robot, &turn, &[]);
        assert!(w.right > 0.0 && w.left < 0.0);
    }

    #[test]
    fn obstacles_ahead_bend_the_path_and_those_behind_do_not() {
        let c = MotionController::default();
        let ahead = c.steer(Vec2::zeros(), Vec2::new(0.5, 0.0), &[Vec2::new(0.08, 0.01)]);
        assert!(ahead.y < -0.2, "goes round on the free side: {ahead:?}");
        let behind = c.steer(Vec2::zeros(), Vec2::new(0.5, 0.0), &[Vec2::new(-0.05, 0.0)]);
        assert!((behind - Vec2::new(1.0, 0.0)).norm() < 1e-6);
    }

    #[test]
    fn commands_are_saturated_and_finite() {
        let c = MotionController::default();
        let robot = Robot { omega: f32::NAN, ..Robot::at(Vec2::zeros(), 0.3) };
        let w = c.drive_to(&robot, &Target::point(Vec2::new(1.0, -0.5)), &[]);
        assert!(w.left.is_finite() && w.right.is_finite());
        let bad = c.drive_to(&Robot::at(Vec2::zeros(), 0.0), &Target::point(Vec2::new(f32::NAN, 0.0)), &[]);
        assert_eq!(bad, WheelSpeeds::STOP);
    }
}
